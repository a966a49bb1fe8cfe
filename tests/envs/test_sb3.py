import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import VecMonitor  # noqa: E402

from safeland.envs import LandingEnv, LandingVectorEnv  # noqa: E402
from safeland.envs.sb3 import SB3VecEnv  # noqa: E402
from safeland.sim.motion import DOWN_ACTION, STATIONARY_ACTION  # noqa: E402


def test_terminal_observation_and_timelimit_flags():
    venv = SB3VecEnv(LandingVectorEnv(2, task__max_steps=130))
    venv.seed(3)
    obs = venv.reset()
    assert obs["image"].shape == (2, 3, 64, 64)
    single = LandingEnv(task__max_steps=130)
    single_obs, _ = single.reset(seed=4)  # sub-env 1 gets seed 3 + 1
    np.testing.assert_array_equal(obs["image"][1], single_obs["image"])
    seen = {}
    for _ in range(200):
        actions = np.array([DOWN_ACTION, STATIONARY_ACTION])
        obs, rewards, dones, infos = venv.step(actions)
        assert rewards.dtype == np.float32 and dones.dtype == bool
        for i in np.flatnonzero(dones):
            seen.setdefault(i, infos[i])
        if len(seen) == 2:
            break
    land, hover = seen[0], seen[1]
    assert land["outcome"] in ("success", "unsafe-landing")
    assert land["TimeLimit.truncated"] is False
    assert land["terminal_observation"]["altitude"][0] < 0.6
    assert hover["outcome"] == "timeout" and hover["TimeLimit.truncated"] is True
    assert hover["is_success"] is False and hover["steps"] == 130


def test_vecmonitor_episode_stats():
    venv = VecMonitor(SB3VecEnv(LandingVectorEnv(4, task__max_steps=30)))
    venv.reset()
    episodes = []
    for _ in range(31):
        _, _, dones, infos = venv.step(np.full(4, STATIONARY_ACTION))
        episodes += [info["episode"] for info, d in zip(infos, dones, strict=True) if d]
    assert len(episodes) == 4 and all(e["l"] == 30 for e in episodes)
    assert venv.get_attr("render_mode") == [None] * 4
