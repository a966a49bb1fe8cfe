"""The airsim backend end to end over real sockets against the loopback msgpack-rpc server."""

from __future__ import annotations

import socket
import time

import numpy as np
import pytest

pytest.importorskip("cosysairsim")

from safeland.backends.airsim import decode_uncompressed  # noqa: E402
from safeland.backends.connection import BackendConnectionError  # noqa: E402
from safeland.backends.loopback import Fault, LoopbackAirSim  # noqa: E402
from safeland.config import ConfigError, EnvConfig  # noqa: E402
from safeland.envs.landing import LandingEnv  # noqa: E402
from safeland.sim.motion import DOWN_ACTION, action_index  # noqa: E402

TIMEOUT = 1  # msgpack-rpc counts whole seconds: a call times out after 1 to 2 s
STEADY_TIMEOUT = 10  # tests that count connections: no retry on a loaded machine
ORIGIN = (3.0, -2.0, 1.5)


def options(server: LoopbackAirSim, **more) -> dict:
    kw = dict(port=server.port, timeout=TIMEOUT, attempts=2, backoff=0.05,
              collision_tolerance=1e-5, origin_ned=ORIGIN)  # fmt: skip
    kw.update(more)
    return kw


@pytest.fixture
def server():
    with LoopbackAirSim(origin_ned=ORIGIN, lifetime=50) as srv:
        yield srv


def test_episodes_equal_builtin_for_every_outcome(server, compare_episode, random_actions,
                                                  down_actions):  # fmt: skip
    env = LandingEnv(backend="airsim", backend_kwargs=options(server, timeout=STEADY_TIMEOUT))
    ref = LandingEnv()
    outcomes = compare_episode(env, ref, 3, random_actions(0))
    outcomes += compare_episode(env, ref, 0, down_actions, pose=(-12.5, -12.5, 3.07, 0.3))
    outcomes += compare_episode(env, ref, 0, down_actions, pose=(-7.5, -12.5, 3.07, 1.0))
    outcomes += compare_episode(env, ref, 0, [action_index(1, 0, 0)] * 5, pose=(14.9, 0, 9, 0))
    assert outcomes == ["timeout", "success", "unsafe-landing", "collision"]
    assert server.connections == 1
    env.close()


def test_calls_on_the_wire(server):
    env = LandingEnv(backend="airsim", backend_kwargs=options(server))
    assert server.calls[:3] == ["ping", "enableApiControl", "armDisarm"]
    assert server.segmentation_ids == {"FloorGood_1": 42, "FloorBad_1": 0, "Walls": 0}
    env.reset(options={"pose": (1.0, 2.0, 10.0, 0.5)})
    # NED: north = y, east = x, down = -z, plus the origin.
    np.testing.assert_allclose(server.position, [2.0 + 3.0, 1.0 - 2.0, -10.0 + 1.5])
    server.calls.clear()
    env.step(DOWN_ACTION)
    assert server.calls == ["moveToPosition", "simGetVehiclePose", "simGetCollisionInfo",
                            "simGetImages"]  # fmt: skip
    env.close()


@pytest.mark.parametrize(
    "fault",
    [
        Fault("close", match="simGetImages", skip=3),
        Fault("delay", match="simGetVehiclePose", skip=3, delay=2.5),
        Fault("garbage", match="moveToPosition", skip=2),
        Fault("truncate", match="simGetImages", skip=2),
    ],
    ids=lambda f: f.kind,
)
def test_fault_mid_episode_redials_and_never_uses_a_stale_answer(fault, down_actions,
                                                                compare_episode):  # fmt: skip
    with LoopbackAirSim(origin_ned=ORIGIN, faults=[fault], lifetime=50) as srv:
        env = LandingEnv(backend="airsim", backend_kwargs=options(srv))
        outcomes = compare_episode(env, LandingEnv(), 0, down_actions, pose=(-12.5, -12.5, 3.07, 0))
        assert outcomes == ["success"]
        assert srv.plan.fired and srv.plan.fired[0][0] == fault.kind
        assert env.backend.connection.dials == 2
        # When its stream breaks, rpc-msgpack re-dials by itself, losing the call in flight
        # (it then times out); the backend's own re-dial is the connection that carries on.
        assert srv.connections in (2, 3)
        env.close()


def test_server_that_never_answers():
    with LoopbackAirSim(answer_ping=False, lifetime=20) as srv:
        t0 = time.monotonic()
        with pytest.raises(BackendConnectionError, match=f"airsim backend at 127.0.0.1:{srv.port}"):
            LandingEnv(backend="airsim", backend_kwargs=options(srv))
        # 2 tries of at most timeout + 1 s each.
        assert time.monotonic() - t0 < 2 * (TIMEOUT + 1) + 1.0
        assert srv.calls == ["ping", "ping"]


def test_port_closed():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    t0 = time.monotonic()
    with pytest.raises(BackendConnectionError, match=f"airsim backend at 127.0.0.1:{port}"):
        LandingEnv(backend="airsim", backend_kwargs=dict(port=port, timeout=1, attempts=2))
    assert time.monotonic() - t0 < 2 * (TIMEOUT + 1)


def test_options_are_checked():
    with pytest.raises(ConfigError, match="AirSimOptions has no field .prot."):
        LandingEnv(backend="airsim", backend_kwargs={"prot": 1})
    with pytest.raises(ConfigError, match="AirSimOptions.timeout"):
        LandingEnv(backend="airsim", backend_kwargs={"timeout": 0.5})
    with pytest.raises(ConfigError, match="one vehicle per env"):
        from safeland.backends.airsim import create

        create(EnvConfig(), 2)


def test_decode_uncompressed_rejects_wrong_sizes():
    class Response:
        image_data_uint8 = bytes(range(6)) * 2
        width, height = 2, 2

    rgb = decode_uncompressed(Response())
    assert rgb.shape == (2, 2, 3) and rgb[0, 1].tolist() == [3, 4, 5]
    assert decode_uncompressed(Response(), bgr=True)[0, 1].tolist() == [5, 4, 3]
    Response.width = 3
    with pytest.raises(ValueError, match="expected 18 bytes, got 12"):
        decode_uncompressed(Response())


def _continuous(wind="breeze"):
    return EnvConfig().replace(motion__action_space="continuous", wind=wind)


def test_continuous_episodes_in_pose_mode_equal_builtin(server, compare_episode,
                                                        continuous_actions):  # fmt: skip
    cfg = _continuous()
    env = LandingEnv(cfg, backend="airsim", backend_kwargs=options(server))
    ref = LandingEnv(cfg)
    outcomes = compare_episode(env, ref, 5, continuous_actions(2))
    east = np.tile(np.float32([1.0, 0.0, 0.0, 0.3]), (30, 1))
    outcomes += compare_episode(env, ref, 0, east, pose=(13.0, 0.0, 9.0, 0.0))
    assert outcomes[1] == "collision" and len(outcomes) == 2
    env.close()


def test_velocity_mode_flies_the_set_point_for_one_period_while_unpaused(server):
    cfg = _continuous("calm")
    env = LandingEnv(cfg, backend="airsim",
                     backend_kwargs=options(server, continuous_control="velocity"))  # fmt: skip
    env.reset(options={"pose": (1.0, 2.0, 10.0, 0.0)})
    server.calls.clear()
    # image right (body +x) at 1.5 m/s and down at 1 m/s, turning at 45 deg/s
    _, _, _, _, info = env.step(np.float32([0.5, 0.0, -0.5, 0.5]))
    assert server.calls[:3] == ["simPause", "moveByVelocityBodyFrame", "simPause"]
    assert server.paused
    np.testing.assert_allclose(info["position"], [1.0 + 0.15, 2.0, 10.0 - 0.1], atol=1e-9)
    np.testing.assert_allclose(info["velocity"], [1.5, 0.0, -1.0], atol=1e-9)
    assert info["yaw"] == pytest.approx(np.radians(4.5), abs=1e-9)
    for _ in range(60):  # east at full speed: into the wall at x = 15
        _, _, term, _, info = env.step(np.float32([1.0, 0.0, 0.0, 0.0]))
        if term:
            break
    assert info["outcome"] == "collision"
    env.close()


def test_velocity_mode_sets_each_periods_wind_in_ned_before_flying(server):
    env = LandingEnv(_continuous("breeze"), backend="airsim",
                     backend_kwargs=options(server, continuous_control="velocity"))  # fmt: skip
    env.reset(seed=3, options={"pose": (1.0, 2.0, 10.0, 0.0)})
    server.calls.clear()
    _, _, _, _, info = env.step(np.float32([0.0, 0.0, 0.0, 0.0]))  # hover: the wind drifts it
    assert server.calls[:4] == ["simSetWind", "simPause", "moveByVelocityBodyFrame", "simPause"]
    wx, wy, wz = info["wind"]  # world frame, z up
    assert np.hypot(wx, wy) > 0.1
    np.testing.assert_allclose(server.winds[-1], [wy, wx, -wz], atol=1e-12)  # NED
    np.testing.assert_allclose(info["position"], np.array([1.0, 2.0, 10.0]) + 0.1 * info["wind"],
                               atol=1e-9)  # fmt: skip
    for _ in range(3):
        _, _, _, _, info = env.step(np.float32([0.0, 0.0, 0.0, 0.0]))
    assert len(server.winds) == 4 and np.allclose(
        server.winds[-1], info["wind"][[1, 0, 2]] * [1, 1, -1]
    )
    env.close()


def test_velocity_mode_leaves_the_engines_wind_alone_when_safelands_is_off(server):
    env = LandingEnv(_continuous("calm"), backend="airsim",
                     backend_kwargs=options(server, continuous_control="velocity"))  # fmt: skip
    env.reset(options={"pose": (1.0, 2.0, 10.0, 0.0)})
    env.step(np.float32([0.0, 0.0, 0.0, 0.0]))
    assert "simSetWind" not in server.calls
    env.close()


def test_velocity_mode_too_fast_touchdown_is_a_crash(server):
    env = LandingEnv(_continuous("calm"), backend="airsim",
                     backend_kwargs=options(server, continuous_control="velocity"))  # fmt: skip
    env.reset(options={"pose": (2.5, 2.5, 3.0, 0.0)})
    for _ in range(40):
        _, _, term, _, info = env.step(np.float32([0.0, 0.0, -1.0, 0.0]))
        if term:
            break
    assert info["outcome"] == "crash" and -info["velocity"][2] == pytest.approx(2.0)
    env.close()
