"""The unrealcv backend end to end over real sockets against the loopback UnrealCV server."""

from __future__ import annotations

import socket
import time

import numpy as np
import pytest

from safeland.backends.connection import BackendConnectionError
from safeland.backends.loopback import Fault, LoopbackUnrealCV
from safeland.backends.unrealcv import UnrealCVCommandError
from safeland.config import EnvConfig
from safeland.envs.landing import LandingEnv
from safeland.sim.motion import DOWN_ACTION, action_index

pytest.importorskip("unrealcv")

TIMEOUT = 1.0
ATTEMPTS = 3
BACKOFF = 0.05
# Worst case of one request: each try may wait for the dial's handshake and for the reply.
BOUND = ATTEMPTS * 2 * TIMEOUT + BACKOFF * (2**ATTEMPTS)
# Tests that count connections inject no fault: a reply late on a loaded machine (a shared
# 2-core CI runner) must not time out, or the retry's second dial fails the count.
STEADY_TIMEOUT = 10.0


def options(server: LoopbackUnrealCV, **more) -> dict:
    # The built-in walls report any move beyond them; 1e-5 m stands in for "any" here.
    kw = dict(port=server.port, timeout=TIMEOUT, attempts=ATTEMPTS, backoff=BACKOFF,
              collision_tolerance=1e-5)  # fmt: skip
    kw.update(more)
    return kw


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def server():
    with LoopbackUnrealCV(lifetime=50) as srv:
        yield srv


def pair(server, config=None, **more):
    config = config or EnvConfig()
    env = LandingEnv(config, backend="unrealcv", backend_kwargs=options(server, **more))
    return env, LandingEnv(config)


# -- whole episodes equal the built-in backend ---------------------------------------------
def test_episodes_equal_builtin_for_every_outcome(
    server, down_actions, compare_episode, random_actions
):
    env, ref = pair(server, timeout=STEADY_TIMEOUT)
    outcomes = compare_episode(env, ref, 3, random_actions(0))
    # Straight down onto the safe corner cell (-15..-10, -15..-10) and onto its unsafe neighbour.
    outcomes += compare_episode(env, ref, 0, down_actions, pose=(-12.5, -12.5, 3.07, 0.3))
    outcomes += compare_episode(env, ref, 0, down_actions, pose=(-7.5, -12.5, 3.07, 1.0))
    # Right in the image at yaw 0 is world +x: into the east wall.
    outcomes += compare_episode(env, ref, 0, [action_index(1, 0, 0)] * 5, pose=(14.9, 0, 9, 0))
    assert outcomes == ["timeout", "success", "unsafe-landing", "collision"]
    assert server.connections == 1 and env.backend.connections[0].dials == 1
    env.close()


def test_world_frame_and_early_termination_equal_builtin(server, compare_episode, random_actions):
    cfg = EnvConfig().replace(motion__action_frame="world", task__early_termination=True)
    env, ref = pair(server, cfg)
    outcomes = compare_episode(env, ref, 11, random_actions(5))
    assert outcomes == ["early-stop"]
    env.close()


def test_commands_on_the_wire_are_the_thesis_commands(server):
    env, _ = pair(server)
    env.reset(seed=1)
    server.requests.clear()
    env.step(DOWN_ACTION)
    kinds = [" ".join(r.split()[:2]) for r in server.requests]
    assert kinds == ["vset /camera/0/moveto", "vget /camera/0/location",
                     "vget /camera/0/lit", "vget /camera/0/object_mask"]  # fmt: skip
    x, y, z = (float(v) for v in server.requests[0].split()[2:])
    position = env.unwrapped.backend.poses()[0][0]
    # Centimetres, Unreal's y = -north.
    assert (x, y) == pytest.approx((position[0] * 100, -position[1] * 100), abs=1e-6)
    env.close()


def test_default_collision_tolerance_is_ten_centimetres(server):
    env = LandingEnv(backend="unrealcv", backend_kwargs=options(server, collision_tolerance=0.1))
    east = action_index(1, 0, 0)
    env.reset(options={"pose": (14.95, 0.0, 9.0, 0.0)})  # target 15.15, stopped 15 cm short
    assert env.step(east)[4]["outcome"] == "collision"
    env.reset(options={"pose": (14.85, 0.0, 9.0, 0.0)})  # target 15.05, stopped 5 cm short
    obs, reward, term, trunc, info = env.step(east)
    assert info["outcome"] == "running" and info["position"][0] == pytest.approx(15.0)
    env.close()


def test_engine_resolution_is_resized_to_the_camera():
    cfg = EnvConfig()
    with LoopbackUnrealCV(cfg, resolution=(128, 128), mask_scale=1, lifetime=30) as srv:
        env = LandingEnv(cfg, backend="unrealcv", backend_kwargs=options(srv))
        ref = LandingEnv(cfg)
        obs, info = env.reset(seed=2)
        obs_ref, info_ref = ref.reset(seed=2)
        assert obs["image"].shape == (3, 64, 64)
        diff = np.abs(obs["image"].astype(int) - obs_ref["image"].astype(int))
        assert diff.mean() < 3.0  # 2 x 2 area means of a finer render
        assert abs(info["landable_fraction"] - info_ref["landable_fraction"]) < 0.02
        env.close()


# -- faults: each ends in a re-dial (same episode as the built-in) or a clear error ----------
@pytest.mark.parametrize(
    "fault",
    [
        Fault("close", match="lit png", skip=4),
        Fault("delay", match="location", skip=3, delay=3 * TIMEOUT),
        Fault("bad_magic", match="object_mask", skip=2),
        Fault("truncate", match="lit png", skip=2),
        Fault("garbage", match="location", skip=5),
        Fault("duplicate", match="location", skip=4),
    ],
    ids=lambda f: f.kind,
)
def test_fault_mid_episode_redials_and_never_uses_a_stale_answer(
    fault, down_actions, compare_episode
):
    with LoopbackUnrealCV(faults=[fault], lifetime=50) as srv:
        env, ref = pair(srv)
        outcomes = compare_episode(env, ref, 0, down_actions, pose=(-12.5, -12.5, 3.07, 0.3))
        assert outcomes == ["success"]
        assert srv.plan.fired and srv.plan.fired[0][0] == fault.kind
        assert env.backend.connections[0].dials == 2
        assert srv.connections == 2
        env.close()


@pytest.mark.filterwarnings("ignore:The connected UnrealCV server is too old")
@pytest.mark.filterwarnings("ignore::pytest.PytestUnhandledThreadExceptionWarning")
def test_the_plain_client_takes_a_late_reply_as_the_next_answer():
    """Why the backend re-dials: unrealcv.Client returns the stale reply to the next request."""
    import unrealcv

    with LoopbackUnrealCV(faults=[Fault("delay", match="location", delay=0.6)]) as srv:
        client = unrealcv.Client((srv.host, srv.port))
        client.RECONNECT_ATTEMPTS = 0  # its reader thread gives up at once when we hang up
        assert client.connect()
        with pytest.raises(TimeoutError):
            client.request("vget /camera/0/location", timeout=0.3)
        time.sleep(0.5)
        stale = client.request("vget /object/FloorGood/color", timeout=2)
        assert stale == "0.0 0.0 2500.0"  # the location, not the colour
        client.disconnect()
        # The client's reader thread raises ConnectionError as it finds the socket closed;
        # wait for it here, so that its exception is this test's and no later test's.
        client.t.join(timeout=5)
        assert not client.t.is_alive()


def test_persistent_fault_raises_naming_backend_host_and_port():
    with LoopbackUnrealCV(faults=[Fault("close", match="lit png", times=99)]) as srv:
        t0 = time.monotonic()
        with pytest.raises(BackendConnectionError) as err:
            LandingEnv(backend="unrealcv", backend_kwargs=options(srv)).reset(seed=0)
        assert time.monotonic() - t0 < BOUND + 0.5
        assert f"unrealcv backend at 127.0.0.1:{srv.port}" in str(err.value)
        assert "lit png" in str(err.value) and "3 time(s)" in str(err.value)


def test_server_that_never_answers_the_handshake():
    with LoopbackUnrealCV(handshake=False, lifetime=20) as srv:
        t0 = time.monotonic()
        with pytest.raises(BackendConnectionError, match=f"127.0.0.1:{srv.port}") as err:
            LandingEnv(backend="unrealcv", backend_kwargs=options(srv))
        elapsed = time.monotonic() - t0
        assert ATTEMPTS * TIMEOUT <= elapsed < BOUND + 0.5
        assert "no UnrealCV handshake within 1 s" in str(err.value)
        assert srv.connections == ATTEMPTS


def test_port_closed():
    port = free_port()
    t0 = time.monotonic()
    with pytest.raises(BackendConnectionError, match=f"unrealcv backend at 127.0.0.1:{port}"):
        LandingEnv(
            backend="unrealcv",
            backend_kwargs=dict(port=port, timeout=TIMEOUT, attempts=ATTEMPTS, backoff=BACKOFF),
        )
    assert time.monotonic() - t0 < BOUND


def test_error_reply_is_raised_at_once_not_retried(server):
    with pytest.raises(UnrealCVCommandError, match="Nope"):
        LandingEnv(
            backend="unrealcv",
            backend_kwargs=options(server, safe_objects=["Nope"], timeout=STEADY_TIMEOUT),
        )
    assert server.connections == 1


def test_one_port_per_env_in_the_vector_env():
    from safeland.envs.vector import LandingVectorEnv

    with LoopbackUnrealCV(lifetime=30) as a, LoopbackUnrealCV(lifetime=30) as b:
        venv = LandingVectorEnv(2, backend="unrealcv",
                                backend_kwargs=options(a, port=[a.port, b.port],
                                                       timeout=STEADY_TIMEOUT))  # fmt: skip
        ref = LandingVectorEnv(2)
        obs, _ = venv.reset(seed=4)
        obs_ref, _ = ref.reset(seed=4)
        for _ in range(5):
            obs, reward, *_ = venv.step(np.array([DOWN_ACTION, 0]))
            obs_ref, reward_ref, *_ = ref.step(np.array([DOWN_ACTION, 0]))
            assert np.array_equal(obs["image"], obs_ref["image"])
            np.testing.assert_allclose(reward, reward_ref, atol=0.01)
        assert a.connections == 1 and b.connections == 1
        venv.close()


def test_launches_the_binary_with_port_map_and_resolution(tmp_path):
    """A stand-in "binary" that reads the unrealcv.ini written beside it and serves that port."""
    import sys
    from pathlib import Path

    src = Path(__file__).resolve().parents[2] / "src"
    binary = tmp_path / "Binaries" / "Linux" / "cpptest"
    binary.parent.mkdir(parents=True)
    binary.write_text(
        f"#!{sys.executable}\n"
        "import configparser, pathlib, sys, time\n"
        f"sys.path.insert(0, {str(src)!r})\n"
        "here = pathlib.Path(__file__).parent\n"
        "(here / 'argv.txt').write_text(' '.join(sys.argv[1:]))\n"
        "ini = configparser.ConfigParser(); ini.read(here / 'unrealcv.ini')\n"
        "from safeland.backends.loopback import LoopbackUnrealCV\n"
        "srv = LoopbackUnrealCV(port=int(ini['UnrealCV.Core']['Port']), lifetime=30)\n"
        "srv._stop.wait(30)\n"
    )
    binary.chmod(0o755)
    port = free_port()
    env = LandingEnv(backend="unrealcv", backend_kwargs=dict(
        port=port, timeout=2.0, env_bin=str(binary), env_map="/Game/Maps/cpptest",
        resolution=[160, 120], launch_wait=20.0))  # fmt: skip
    try:
        process = env.backend._process
        assert process is not None and process.poll() is None
        ini = (binary.parent / "unrealcv.ini").read_text()
        assert f"Port={port}" in ini and "Width=160" in ini and "Height=120" in ini
        argv = (binary.parent / "argv.txt").read_text()
        assert argv == "/Game/Maps/cpptest -ResX=160 -ResY=120 -windowed"
        obs, _ = env.reset(seed=0)
        assert obs["image"].shape == (3, 64, 64)
    finally:
        env.close()
    assert process.poll() is not None  # close() ended the engine


def test_missing_binary_is_a_config_error():
    from safeland.config import ConfigError

    with pytest.raises(ConfigError, match="env_bin '/no/such/engine' does not exist"):
        LandingEnv(backend="unrealcv", backend_kwargs=dict(env_bin="/no/such/engine"))


def test_a_frame_larger_than_the_camera_allows_is_refused_before_it_is_read():
    import struct

    from safeland.backends.settings import UnrealCVOptions
    from safeland.backends.unrealcv import _FrameTooLarge, max_frame_bytes, read_frame
    from safeland.config import CameraConfig

    limit = max_frame_bytes(CameraConfig(), UnrealCVOptions())
    assert limit == 16 * 320 * 240 + (1 << 20)  # the window resolution is the larger
    a, b = socket.socketpair()
    with a, b:
        a.sendall(struct.pack("<II", 0x9E2B83C1, 5) + b"hello")
        assert read_frame(b, limit) == b"hello"
        a.sendall(struct.pack("<II", 0x9E2B83C1, 4_000_000_000))  # ~4 GB announced
        with pytest.raises(_FrameTooLarge, match="4000000000 bytes"):
            read_frame(b, limit)


@pytest.mark.parametrize("case", ["missing", "not-executable", "ini-symlink"])
def test_launch_refuses_a_bad_binary_before_writing(tmp_path, case):
    import os

    from safeland.backends.unrealcv import check_binary, write_unrealcv_ini
    from safeland.config import ConfigError

    binary = tmp_path / "Game.sh"
    victim = tmp_path / "elsewhere.txt"
    victim.write_text("precious")
    if case != "missing":
        binary.write_text("#!/bin/sh\n")
    if case == "ini-symlink":
        os.chmod(binary, 0o755)
        (tmp_path / "unrealcv.ini").symlink_to(victim)
        check_binary(str(binary))
        with pytest.raises(ConfigError, match="symbolic link"):
            write_unrealcv_ini(str(binary), 9000, 320, 240)
    else:
        with pytest.raises(ConfigError, match="does not exist" if case == "missing" else
                           "not executable"):  # fmt: skip
            check_binary(str(binary))
    assert victim.read_text() == "precious"
    assert not (tmp_path / "unrealcv.ini").exists() or case == "ini-symlink"


def test_continuous_episodes_fly_the_integrated_pose_with_moveto(server, compare_episode,
                                                                 continuous_actions):  # fmt: skip
    """The continuous task in wind: each control period sends the pose safeland's dynamics
    integrated as moveto, then the heading; episodes equal the built-in backend's."""
    cfg = EnvConfig().replace(motion__action_space="continuous", wind="breeze")
    env, ref = pair(server, cfg)
    outcomes = compare_episode(env, ref, 5, continuous_actions(1))
    east = np.tile(np.float32([1.0, 0.0, 0.0, 0.3]), (30, 1))  # turning, into the east wall
    outcomes += compare_episode(env, ref, 0, east, pose=(13.0, 0.0, 9.0, 0.0))
    flare = [np.float32([0, 0, -1.0 if z > 2 else -0.25, 0]) for z in np.linspace(3, 0, 40)]
    outcomes += compare_episode(env, ref, 0, flare, pose=(-12.5, -12.5, 3.0, 0.3))
    assert outcomes[1] == "collision" and len(outcomes) == 3
    server.requests.clear()
    env.step(np.zeros(4, dtype=np.float32))
    verbs = [r.split(" ")[1] for r in server.requests if r.startswith("vset")]
    assert verbs[:2] == ["/camera/0/moveto", "/camera/0/rotation"]
    env.close()
