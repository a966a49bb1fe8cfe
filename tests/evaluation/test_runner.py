import numpy as np
import pytest

from safeland.agents import ExplicitLSDAgent, JustLandAgent, RandomDownAgent
from safeland.config import (
    ConfigError,
    EnvConfig,
    EvaluationConfig,
)
from safeland.envs import LandingEnv
from safeland.evaluation import evaluate, evaluation_seeds
from safeland.evaluation.runner import EPISODE_FIELDS, OUTCOMES, STEP_FIELDS
from safeland.evaluation.seeds import EVALUATION_SEED_OFFSET, EVALUATION_SEED_STRIDE

FAST = EnvConfig().replace(task__max_steps=40)  # short episodes: some time out


def test_seeds_are_fixed_and_above_the_training_range():
    s = evaluation_seeds(3, 5)
    assert s.tolist() == [EVALUATION_SEED_OFFSET + 3 * EVALUATION_SEED_STRIDE + k for k in range(5)]
    assert s.tolist() == [1_003_000_000, 1_003_000_001, 1_003_000_002, 1_003_000_003, 1_003_000_004]
    assert not set(evaluation_seeds(2, 1000)) & set(evaluation_seeds(3, 1000))
    with pytest.raises(ConfigError, match="EvaluationConfig.episodes"):
        evaluation_seeds(0, 0)
    with pytest.raises(ConfigError, match="EvaluationConfig.episodes.*1000000"):
        evaluation_seeds(0, EVALUATION_SEED_STRIDE + 1)
    with pytest.raises(ConfigError, match="EvaluationConfig.seed"):
        evaluation_seeds(-1, 5)


def test_reproducible_bit_for_bit_and_independent_of_batch_size():
    ev = EvaluationConfig(episodes=9, seed=4, num_envs=9)
    a = evaluate(RandomDownAgent(), FAST, ev, progress=False)
    b = evaluate(RandomDownAgent(), FAST, ev, progress=False)
    c = evaluate(RandomDownAgent(), FAST, EvaluationConfig(episodes=9, seed=4, num_envs=4),
                 progress=False)  # fmt: skip
    for other in (b, c):
        for f in STEP_FIELDS:
            assert a.steps[f].tobytes() == other.steps[f].tobytes(), f
        for f in EPISODE_FIELDS:
            np.testing.assert_array_equal(a.episodes[f], other.episodes[f])
    assert a.summary() == b.summary()
    d = evaluate(RandomDownAgent(), FAST, EvaluationConfig(episodes=9, seed=5), progress=False)
    assert not np.array_equal(a.episodes["start_x"], d.episodes["start_x"])


def test_episode_k_is_the_single_env_seeded_with_its_seed():
    r = evaluate(JustLandAgent(), EnvConfig(), EvaluationConfig(episodes=3, seed=7),
                 progress=False)  # fmt: skip
    for k in range(3):
        env = LandingEnv()
        _, info = env.reset(seed=int(evaluation_seeds(7, 3)[k]))
        assert info["position"].tolist() == [r.episodes[f"start_{a}"][k] for a in "xyz"]
        rewards, done = [], False
        while not done:
            _, rew, term, trunc, info = env.step(12)
            rewards.append(rew)
            done = term or trunc
        t = r.trajectory(k)
        assert t["reward"].tolist() == rewards
        assert r.episodes["outcome"][k] == info["outcome"]
        assert r.episodes["steps"][k] == len(rewards) == info["steps"]
        assert r.episodes["return"][k] == pytest.approx(sum(rewards), rel=1e-12)
        assert (t["x"][-1], t["y"][-1], t["z"][-1]) == tuple(info["position"])
        np.testing.assert_allclose(
            t["reward"], t["reward_fov"] + t["reward_height"] + t["reward_step"]
            + t["reward_landed"], rtol=1e-12)  # fmt: skip


def test_records_and_summary():
    r = evaluate(RandomDownAgent(), FAST, EvaluationConfig(episodes=12, num_envs=5),
                 progress=False)  # fmt: skip
    s = r.summary()
    assert {"agent", "scene", "episodes", "successes", "success_rate", "ci95", "outcomes"} <= set(s)
    assert s["agent"] == "random-down" and s["scene"] == "checkerboard" and s["episodes"] == 12
    assert sum(s["outcomes"].values()) == 12 and set(s["outcomes"]) == set(OUTCOMES)
    assert s["successes"] == s["outcomes"]["success"]
    assert s["ci95"][0] <= s["success_rate"] <= s["ci95"][1]
    assert r.offsets[-1] == len(r.steps["reward"]) == r.episodes["steps"].sum()
    touched = np.isin(r.episodes["outcome"], ["success", "unsafe-landing"])
    assert np.all(np.isnan(r.episodes["touchdown_x"][~touched]))
    assert np.all(r.episodes["touchdown_clearance"][touched] >= 0)
    assert np.all(r.episodes["final_landable_fraction"] ==
                  r.steps["landable_fraction"][r.offsets[1:] - 1])  # fmt: skip
    assert s["outcomes"]["timeout"] > 0  # 40-step limit
    assert np.all(r.episodes["steps"][r.episodes["outcome"] == "timeout"] == 40)


def test_early_termination_is_off_in_evaluation():
    cfg = EnvConfig().replace(task__early_termination=True, task__trigger_limit=1)

    class Hover(JustLandAgent):
        def act(self, observation, n):
            return np.full(n, 13)

    r = evaluate(Hover(), cfg.replace(task__max_steps=5), EvaluationConfig(episodes=2),
                 progress=False)  # fmt: skip
    assert r.summary()["outcomes"]["timeout"] == 2 and not r.config.task.early_termination


def test_explicit_lsd_gets_the_safe_mask_and_lands_far_more_often_than_just_land():
    ev = EvaluationConfig(episodes=20, seed=1)
    lsd = evaluate(ExplicitLSDAgent(), EnvConfig(), ev, progress=False).summary()
    just = evaluate(JustLandAgent(), EnvConfig(), ev, progress=False).summary()
    assert lsd["successes"] >= 19 and lsd["ci95"][0] > just["ci95"][1]
