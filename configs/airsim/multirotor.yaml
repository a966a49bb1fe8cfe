# An AirSim (Cosys-AirSim) multirotor over a scene with safe floor meshes named FloorGood*.
# Lengths are metres. Use it with:
#
#   s = load_settings("configs/airsim/multirotor.yaml")
#   env = LandingEnv(s.env_config(), backend="airsim", backend_kwargs=s.backend_kwargs())
backend: airsim
host: 127.0.0.1
port: 41451
vehicles: [""]              # one vehicle per env; "" is settings.json's default vehicle
camera: bottom_center
safe_meshes: ["FloorGood.*"]   # regular expressions of the safe meshes
safe_segmentation_id: 42
origin_ned: [0.0, 0.0, 0.0]    # NED position of the floor point below safeland's origin
velocity: 1.0               # m/s of each moveToPosition
fov: 90
reset_area: [-15, 15, -15, 15, 5, 25]
stepscale: 0.2
done_th: 0.6
success_th: 0.8
maxsteps: 300
collision_th: 0.1
timeout: 10                 # whole seconds per call
attempts: 3
