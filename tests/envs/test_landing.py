import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import safeland  # noqa: F401 - registers the ids
from safeland.config import ConfigError
from safeland.envs import LandingEnv
from safeland.envs.core import STEP_INFO_KEYS
from safeland.sim.motion import DOWN_ACTION, STATIONARY_ACTION, action_index


def test_gymnasium_check_env():
    check_env(gym.make("safeland/Checkerboard-v0").unwrapped)
    check_env(LandingEnv(observe_safe_mask=True), skip_render_check=True)


def test_sb3_check_env():
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    sb3_checker.check_env(LandingEnv(), warn=True)


def test_spaces():
    env = LandingEnv(camera__width=32, camera__height=24)
    assert env.observation_space["image"].shape == (3, 24, 32)
    assert env.observation_space["image"].dtype == np.uint8
    assert env.observation_space["altitude"].shape == (1,)
    assert env.observation_space["altitude"].dtype == np.float32
    assert env.action_space == gym.spaces.Discrete(27)
    obs, _ = env.reset(seed=0)
    assert obs in env.observation_space


def _rollout(env, seed, actions):
    obs, info = env.reset(seed=seed)
    traj = [(obs["image"].copy(), float(obs["altitude"][0]), tuple(info["position"]))]
    for a in actions:
        obs, r, te, tr, info = env.step(int(a))
        traj.append((obs["image"].copy(), r, te, tr, info["outcome"], tuple(info["position"])))
        if te or tr:
            break
    return traj


def _same(t1, t2):
    assert len(t1) == len(t2)
    for a, b in zip(t1, t2, strict=True):
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:] == b[1:]


def test_one_seed_one_trajectory():
    actions = np.random.default_rng(0).integers(0, 27, 300)
    _same(_rollout(LandingEnv(), 42, actions), _rollout(LandingEnv(), 42, actions))
    t3 = _rollout(LandingEnv(), 43, actions)
    assert t3[0][2] != _rollout(LandingEnv(), 42, actions)[0][2]


def test_info_carries_every_term():
    env = LandingEnv()
    env.reset(seed=1)
    _, reward, _, _, info = env.step(DOWN_ACTION)
    assert set(STEP_INFO_KEYS) <= set(info)
    total = info["reward_fov"] + info["reward_height"] + info["reward_step"]
    assert reward == pytest.approx(total + info["reward_landed"])
    assert info["outcome"] == "running" and info["steps"] == 1
    assert 0.0 <= info["landable_fraction"] <= 1.0
    assert info["position"].shape == (3,)


def test_touchdown_success_and_unsafe():
    env = LandingEnv()
    # Centre of the safe lower-left cell (-12.5, -12.5), 1.1 m up: touchdown after 3 steps.
    env.reset(options={"pose": (-12.5, -12.5, 1.1, 0.0)})
    for _ in range(2):
        assert not env.step(DOWN_ACTION)[2]
    _, reward, terminated, truncated, info = env.step(DOWN_ACTION)
    assert terminated and not truncated and info["outcome"] == "success"
    assert info["reward_landed"] == 500 and info["is_success"]
    assert info["position"][2] == pytest.approx(0.5)
    env.reset(options={"pose": (-7.5, -12.5, 0.7, 0.3)})  # red cell
    _, _, terminated, _, info = env.step(DOWN_ACTION)
    assert terminated and info["outcome"] == "unsafe-landing" and info["reward_landed"] == -500


def test_collision_with_wall_and_ceiling():
    env = LandingEnv()
    env.reset(options={"pose": (14.9, 0.0, 10.0, 0.0)})
    _, _, terminated, _, info = env.step(action_index(1, 0, 0))  # body +x = east at yaw 0
    assert terminated and info["outcome"] == "collision" and info["reward_landed"] == -500
    env.reset(options={"pose": (0.0, 0.0, 24.9, 1.0)})
    _, _, terminated, _, info = env.step(action_index(0, 0, 1))
    assert terminated and info["outcome"] == "collision"


def test_body_frame_and_world_frame_moves():
    body = LandingEnv()
    body.reset(options={"pose": (0.0, 0.0, 10.0, math.pi / 2)})
    info = body.step(action_index(1, 0, 0))[4]
    np.testing.assert_allclose(info["position"], [0.0, 0.2, 10.0], atol=1e-12)
    world = LandingEnv(motion__action_frame="world")
    world.reset(options={"pose": (0.0, 0.0, 10.0, math.pi / 2)})
    info = world.step(action_index(1, 0, 0))[4]
    np.testing.assert_allclose(info["position"], [0.2, 0.0, 10.0], atol=1e-12)


def test_time_limit_truncates():
    env = LandingEnv(task__max_steps=20)
    env.reset(seed=0)
    for k in range(20):
        _, reward, terminated, truncated, info = env.step(STATIONARY_ACTION)
        assert not terminated
        if k < 19:
            assert not truncated
    assert truncated and info["outcome"] == "timeout" and info["reward_landed"] == -500


def test_early_termination_on_third_trigger():
    env = LandingEnv(task__early_termination=True)
    env.reset(seed=0)
    outcomes = []
    for a in (STATIONARY_ACTION, DOWN_ACTION, STATIONARY_ACTION, STATIONARY_ACTION):
        _, _, terminated, _, info = env.step(a)
        outcomes.append((terminated, info["outcome"]))
    assert outcomes[:3] == [(False, "running")] * 3
    assert outcomes[3] == (True, "early-stop") and info["reward_landed"] == -500
    off = LandingEnv()
    off.reset(seed=0)
    for _ in range(3):
        assert not off.step(STATIONARY_ACTION)[2]


def test_step_penalty_counts_steps():
    env = LandingEnv(reward="fov-height-step")
    env.reset(seed=0)
    for s in range(1, 4):
        info = env.step(STATIONARY_ACTION)[4]
        assert info["reward_step"] == -10 * s


@pytest.mark.parametrize("bad", [27, -1, 3.5, "up", [1, 2]])
def test_action_outside_space_is_rejected(bad):
    env = LandingEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must .*\[0, 27\)"):
        env.step(bad)


def test_bad_pose_and_render_mode():
    env = LandingEnv()
    with pytest.raises(ValueError, match=r"options\['pose'\] must lie in the flyable volume"):
        env.reset(options={"pose": (30.0, 0.0, 5.0, 0.0)})
    with pytest.raises(ValueError, match="render_mode must be None or one of"):
        LandingEnv(render_mode="human")


def test_render_top_down():
    env = gym.make("safeland/Checkerboard-v0", render_mode="rgb_array")
    env.reset(options={"pose": (0.0, 0.0, 10.0, 0.0)})
    for _ in range(30):
        env.step(action_index(1, 0, -1))  # 6 m east while descending
    frame = env.render()
    assert frame.shape == (256, 256, 3) and frame.dtype == np.uint8
    assert (np.all(frame == (30, 144, 255), axis=2)).sum() > 10  # the MAV is drawn
    track = np.nonzero(np.all(frame == (255, 255, 0), axis=2))
    assert len(track[1]) > 10  # its track, a horizontal line west of the MAV
    assert track[1].max() - track[1].min() > 20 and track[0].max() - track[0].min() <= 1


def test_geofence_observation_at_known_poses():
    assert "geofence" not in LandingEnv().observation_space.spaces  # off by default
    env = LandingEnv(task__observe_geofence=True)
    assert env.observation_space["geofence"] == gym.spaces.Box(-1, 1, (4,), np.float32)
    obs, _ = env.reset(options={"pose": (7.5, -15.0, 10.0, math.pi / 2)})
    np.testing.assert_allclose(obs["geofence"], [0.5, -1.0, 0.0, 1.0], atol=1e-7)
    assert env.observation_space.contains(obs)
    obs = env.step(action_index(1, 0, 0))[0]  # body +x is world +y at yaw pi / 2
    np.testing.assert_allclose(obs["geofence"], [0.5, -1.0 + 0.2 / 15, 0.0, 1.0], atol=1e-6)
    obs, _ = env.reset(options={"pose": (-15.0, 0.0, 10.0, math.pi)})
    np.testing.assert_allclose(obs["geofence"], [-1.0, 0.0, -1.0, 0.0], atol=1e-7)
    check_env(LandingEnv(task__observe_geofence=True), skip_render_check=True)


def test_a_scene_files_walls_move_the_collision_boundary(tmp_path, past_the_walls_writer):
    scene = str(past_the_walls_writer(tmp_path, 2.0, walls=[[-20, 20], [-20, 20]]))
    env = LandingEnv(scene__name=scene, task__observe_geofence=True)
    obs, _ = env.reset(options={"pose": (15.9, 0.0, 10.0, 0.0)})  # beyond the default walls
    np.testing.assert_allclose(obs["geofence"][:2], [15.9 / 20, 0.0], atol=1e-6)
    info = env.step(action_index(1, 0, 0))[4]
    assert info["outcome"] == "running" and info["position"][0] == pytest.approx(16.1)
    env.reset(options={"pose": (19.9, 0.0, 10.0, 0.0)})
    assert env.step(action_index(1, 0, 0))[4]["outcome"] == "collision"
    starts = np.array([env.reset(seed=s)[1]["position"] for s in range(200)])
    assert np.abs(starts[:, :2]).max() > 19 and np.abs(starts[:, :2]).max() <= 20
    with pytest.raises(ConfigError, match=r"x in \(-15.0, 15.0\)"):
        LandingEnv().reset(options={"pose": (15.9, 0.0, 10.0, 0.0)})


def test_ground_beyond_the_walls_is_unsafe_in_every_view(past_the_walls_scene):
    from safeland.sim.camera import beyond_walls, landable_fraction

    # The photo unfenced: its safe ground continues past the walls at x = 15 m.
    env = LandingEnv(scene__name=str(past_the_walls_scene), scene__fence=None,
                     observe_safe_mask=True)  # fmt: skip
    obs, info = env.reset(options={"pose": (13.0, 0.0, 4.0, 0.3)})
    raw = env.backend.render()[1]
    beyond = beyond_walls(env.backend.poses()[0], np.array([0.3]), env.config.camera,
                          env.core.walls)  # fmt: skip
    assert 0.1 < beyond.mean() < 0.5 and raw[beyond].mean() > 0.95  # safe in the photo
    assert not obs["safe_mask"][beyond[0]].any()
    np.testing.assert_array_equal(obs["safe_mask"][~beyond[0]], raw[0][~beyond[0]])
    assert info["landable_fraction"] == pytest.approx(landable_fraction(obs["safe_mask"][None])[0])
    assert info["landable_fraction"] < landable_fraction(raw)[0] - 0.1


def test_checkerboard_cells_beyond_narrowed_walls_are_unsafe_for_every_backend(engine_double):
    from safeland.config import EnvConfig

    # Walls at x = +-10 m cut the board: the safe cell (10..15, -10..-5) lies beyond them.
    cfg = EnvConfig().replace(motion__x_range=(-10.0, 10.0))
    pose = (9.5, -7.5, 2.0, 0.0)  # the view spans x 7.5..11.5: unsafe cell, then that one
    for backend in ("builtin", engine_double(cfg, 1)):
        env = LandingEnv(cfg, backend=backend, observe_safe_mask=True)
        obs, info = env.reset(options={"pose": pose})
        assert info["landable_fraction"] == 0.0 and not obs["safe_mask"].any()
    wide = LandingEnv(observe_safe_mask=True)  # the thesis's +-15 m: that cell is reachable
    assert wide.reset(options={"pose": pose})[1]["landable_fraction"] == pytest.approx(0.375)
