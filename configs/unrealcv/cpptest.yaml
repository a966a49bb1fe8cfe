# The thesis's UnrealCV scene `cpptest` (nanaimi/LSD_RL, real_lsd/envs/settings/landing/
# cpptest.json) with the sizes SPEC.md fixes. Lengths are Unreal centimetres; safeland
# converts them to metres.  Use it with:
#
#   from safeland.backends.settings import load_settings
#   s = load_settings("configs/unrealcv/cpptest.yaml")
#   env = LandingEnv(s.env_config(), backend="unrealcv", backend_kwargs=s.backend_kwargs())
backend: unrealcv
env_name: cpptest
# Packaged Linux build, relative to this file (or absolute). Set to null to connect to an
# editor or a binary you started yourself.
env_bin: null               # e.g. cpptest/cpptest/Binaries/Linux/cpptest
env_map: null               # map to open when launching, e.g. /Game/Maps/cpptest
resolution: [320, 240]      # window written to unrealcv.ini when launching
host: 127.0.0.1
port: 9000                  # UnrealCV port (unrealcv.ini)
cam_id: 0
fov: 90                     # Unreal's default horizontal FOV, degrees
# Objects of the scene; the target_object's names are the safe ground.
targets:
  FloorGood: [FloorGood]
  FloorBad: [FloorBad]
target_object: FloorGood
# Task sizes (centimetres).
reset_area: [-1500, 1500, -1500, 1500, 500, 2500]   # x_min, x_max, y_min, y_max, z_min, z_max
stepscale: 20               # one lattice move
action_frame: body          # 'world' adds moves to the world position as the thesis's code does
done_th: 60                 # touchdown below this altitude
success_th: 0.8             # landable fraction needed at touchdown
maxsteps: 300
collision_th: 10            # a moveto ending farther than this from its target collided
# Connection robustness.
timeout: 10.0               # seconds for the handshake and each reply
attempts: 3                 # tries per request; each failed try re-dials
backoff: 0.25               # seconds before the first retry, doubled each retry
