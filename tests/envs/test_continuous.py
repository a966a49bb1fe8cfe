"""The continuous task in the single and vector envs (``action_space="continuous"``)."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import safeland  # noqa: F401
from safeland.config import ConfigError, EnvConfig
from safeland.envs import LandingEnv, LandingVectorEnv
from safeland.envs.core import CONTINUOUS_INFO_KEYS, STEP_INFO_KEYS
from safeland.envs.registration import CONTINUOUS_IDS, WINDY_ID

CONTINUOUS = EnvConfig().replace(motion__action_space="continuous")
WINDY = EnvConfig().replace(motion__action_space="continuous", wind="breeze")
DOWN = np.array([0.0, 0.0, -1.0, 0.0], dtype=np.float32)


def test_spaces_and_info():
    env = LandingEnv(action_space="continuous", task__observe_vertical_speed=True)
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (4,), dtype=np.float32)
    assert env.observation_space["vertical_speed"].shape == (1,)
    env.reset(seed=0)
    obs, _, _, _, info = env.step(DOWN)
    assert set(STEP_INFO_KEYS) | set(CONTINUOUS_INFO_KEYS) <= set(info)
    assert obs["vertical_speed"][0] < 0.0 and info["velocity"][2] < 0.0
    assert obs["vertical_speed"][0] == pytest.approx(info["velocity"][2], abs=1e-6)


def test_gymnasium_check_env():
    check_env(gym.make("safeland/CheckerboardContinuous-v0").unwrapped)
    check_env(LandingEnv(WINDY, task__observe_vertical_speed=True), skip_render_check=True)


def test_sb3_check_env():
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    sb3_checker.check_env(LandingEnv(WINDY, task__observe_vertical_speed=True), warn=True)


def test_registered_ids():
    for env_id in CONTINUOUS_IDS:
        spec = gym.spec(env_id)
        assert spec.kwargs["action_space"] == "continuous"
    env = gym.make(WINDY_ID).unwrapped
    assert env.config.continuous and env.config.wind.enabled
    assert gym.make("safeland/UrbanContinuous-v0").unwrapped.config.scene.name == "urban:0-99"


def test_wind_off_and_zero_action_hold_position():
    env = LandingEnv(CONTINUOUS)
    _, info = env.reset(seed=3)
    start = info["position"].copy()
    for _ in range(50):
        _, _, term, trunc, info = env.step(np.zeros(4, dtype=np.float32))
        assert not (term or trunc)
    np.testing.assert_array_equal(info["position"], start)
    np.testing.assert_array_equal(info["velocity"], 0.0)


def test_wind_moves_a_hovering_mav():
    env = LandingEnv(EnvConfig().replace(motion__action_space="continuous",
                                         wind__max_steady_speed=3.0))  # fmt: skip
    _, info = env.reset(seed=3, options={"pose": (0.0, 0.0, 10.0, 0.0)})
    for _ in range(20):
        _, _, _, _, info = env.step(np.zeros(4, dtype=np.float32))
    drift, wind = info["position"][:2], info["wind"][:2]
    assert np.hypot(*wind) > 0.0 and np.dot(drift, wind) > 0.0  # drifts downwind


def test_too_fast_touchdown_is_a_crash():
    env = LandingEnv(CONTINUOUS, reward="continuous")
    env.reset(seed=0, options={"pose": (2.5, 2.5, 3.0, 0.0)})  # above a cell's centre
    for _ in range(40):
        _, reward, term, _, info = env.step(DOWN)  # full descent, 2 m/s, no flare
        if term:
            break
    assert info["outcome"] == "crash" and not info["is_success"]
    assert -info["velocity"][2] > 1.0
    assert info["reward_touchdown"] < 0.0


def test_soft_touchdown_on_safe_ground_is_a_success():
    env = LandingEnv(CONTINUOUS)
    obs, _ = env.reset(seed=0, options={"pose": (2.5, 2.5, 3.0, 0.0)})
    for _ in range(100):
        z = obs["altitude"][0]
        action = np.array([0.0, 0.0, -1.0 if z > 2.0 else -0.25, 0.0], dtype=np.float32)
        obs, _, term, _, info = env.step(action)
        if term:
            break
    assert info["outcome"] == "success"
    assert -info["velocity"][2] <= 1.0


def test_flying_into_a_wall_is_a_collision():
    env = LandingEnv(CONTINUOUS)
    env.reset(seed=0, options={"pose": (14.0, 0.0, 10.0, 0.0)})
    for _ in range(20):
        _, _, term, _, info = env.step(np.array([1.0, 0.0, 0.0, 0.0], dtype=np.float32))
        if term:
            break
    assert info["outcome"] == "collision"
    assert info["position"][0] == 15.0


def test_yaw_rate_turns_the_mav():
    env = LandingEnv(CONTINUOUS)
    _, info = env.reset(seed=0, options={"pose": (0.0, 0.0, 10.0, 0.0)})
    for _ in range(10):  # 1 s at up to 90 deg/s
        _, _, _, _, info = env.step(np.array([0.0, 0.0, 0.0, 1.0], dtype=np.float32))
    assert 1.2 < info["yaw"] < np.pi / 2


@pytest.mark.parametrize("action", [np.zeros(3), np.full(4, 1.5), np.array([0, 0, np.nan, 0])])
def test_bad_actions_name_the_allowed_range(action):
    env = LandingEnv(CONTINUOUS)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"in \[-1, 1\]"):
        env.step(action)


def test_vector_equals_single_envs_with_wind_on():
    """Sub-env i follows exactly the single env seeded with seed + i, across autoresets, in
    wind (steady and gusts drawn per episode from the sub-env's generator)."""
    n, steps, seed = 5, 200, 40
    cfg = WINDY.replace(task__max_steps=50, task__observe_vertical_speed=True)
    rng = np.random.default_rng(3)
    actions = rng.uniform(-1, 1, (steps, n, 4)).astype(np.float32)
    actions[:, 0] = DOWN  # touchdowns (crashes) too
    venv = LandingVectorEnv(n, cfg)
    vobs, _ = venv.reset(seed=seed)
    singles = [LandingEnv(cfg) for _ in range(n)]
    for i, env in enumerate(singles):
        env.reset(seed=seed + i)
    episodes = 0
    for t in range(steps):
        vobs, vrew, vterm, vtrunc, vinfo = venv.step(actions[t])
        for i, env in enumerate(singles):
            obs, rew, term, trunc, info = env.step(actions[t, i])
            assert rew == vrew[i] and term == vterm[i] and trunc == vtrunc[i]
            assert info["outcome"] == vinfo["outcome"][i]
            np.testing.assert_array_equal(info["position"], vinfo["position"][i])
            np.testing.assert_array_equal(info["velocity"], vinfo["velocity"][i])
            np.testing.assert_array_equal(info["wind"], vinfo["wind"][i])
            if term or trunc:
                episodes += 1
                obs, _ = env.reset()
            np.testing.assert_array_equal(obs["image"], vobs["image"][i])
            np.testing.assert_array_equal(obs["vertical_speed"], vobs["vertical_speed"][i])
    assert episodes >= 2 * n


def test_continuous_only_settings_are_refused_for_the_lattice():
    with pytest.raises(ConfigError, match="TaskConfig.observe_vertical_speed"):
        EnvConfig().replace(task__observe_vertical_speed=True)
    with pytest.raises(ConfigError, match="WindConfig"):
        EnvConfig().replace(wind="breeze")
    with pytest.raises(ConfigError, match="MotionConfig.action_space"):
        EnvConfig().replace(motion__action_space="joystick")


def test_early_termination_counts_near_zero_set_points():
    env = LandingEnv(CONTINUOUS.replace(task__early_termination=True))
    env.reset(seed=0)
    outcomes = [env.step(np.full(4, 0.01, dtype=np.float32))[4]["outcome"] for _ in range(3)]
    assert outcomes == ["running", "running", "early-stop"]
