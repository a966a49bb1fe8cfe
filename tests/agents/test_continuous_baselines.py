"""The continuous task's baselines: random, just-land with a flare, explicit-lsd through a
velocity controller, each through the evaluation runner."""

import numpy as np
import pytest

from safeland.agents import (
    AGENTS,
    CONTINUOUS_AGENTS,
    ContinuousExplicitLSDAgent,
    ContinuousRandomAgent,
    FlareLandAgent,
    make_agent,
)
from safeland.agents.baselines import flare_descent
from safeland.config import DynamicsConfig, EnvConfig, EvaluationConfig, FlareConfig
from safeland.evaluation import evaluate

CONTINUOUS = EnvConfig().replace(motion__action_space="continuous")


def _obs(n, z=10.0):
    return {"image": np.zeros((n, 3, 64, 64), np.uint8), "altitude": np.full((n, 1), z)}


def test_make_agent_picks_the_continuous_versions():
    for name, cls in CONTINUOUS_AGENTS.items():
        assert isinstance(make_agent(name, CONTINUOUS), cls)
        assert not isinstance(make_agent(name), cls)
    assert set(CONTINUOUS_AGENTS) <= set(AGENTS)
    with pytest.raises(ValueError, match="no continuous-control version"):
        make_agent("random-down", CONTINUOUS)


def test_random_set_points_are_uniform_in_the_box():
    agent = ContinuousRandomAgent()
    agent.seed(range(2000))
    actions, _ = agent.predict(_obs(2000))
    assert actions.shape == (2000, 4) and actions.dtype == np.float32
    assert np.all(np.abs(actions) <= 1.0)
    np.testing.assert_allclose(actions.mean(axis=0), 0.0, atol=0.05)
    single, _ = ContinuousRandomAgent(seed=0).predict({k: v[0] for k, v in _obs(1).items()})
    assert single.shape == (4,)


def test_flare_descent_by_hand():
    dyn, flare = DynamicsConfig(), FlareConfig()
    np.testing.assert_allclose(flare_descent(np.array([10.0, 2.0, 1.0]), dyn, flare),
                               [-1.0, -0.25, -0.25])  # fmt: skip
    action, _ = FlareLandAgent().predict(_obs(2, z=1.5))
    np.testing.assert_allclose(action, [[0, 0, -0.25, 0]] * 2)


def test_explicit_lsd_flies_towards_the_safe_target():
    agent = ContinuousExplicitLSDAgent()
    mask = np.zeros((1, 64, 64), np.float32)
    mask[0, 20:40, 44:64] = 1.0  # safe ground to the right of the image centre
    actions, _ = agent.predict({**_obs(1), "safe_mask": mask})
    assert actions[0, 0] > 0.0 and abs(actions[0, 1]) < 0.2 and actions[0, 3] == 0.0
    none, _ = agent.predict({**_obs(1), "safe_mask": np.zeros((1, 64, 64), np.float32)})
    assert none[0, 2] == 1.0  # no safe ground in view: climb


@pytest.mark.parametrize("wind", ["calm", "breeze"])
def test_baselines_through_the_evaluation_runner(wind):
    cfg = CONTINUOUS.replace(wind=wind, reward="continuous")
    ev = EvaluationConfig(episodes=10, num_envs=5)
    lsd = evaluate(make_agent("explicit-lsd", cfg), cfg, ev, progress=False).summary()
    land = evaluate(make_agent("just-land", cfg), cfg, ev, progress=False).summary()
    assert lsd["success_rate"] == 1.0 and lsd["outcomes"]["crash"] == 0
    assert land["outcomes"]["crash"] == 0 and land["touchdown_speed"]["vertical_p95"] < 1.0
    speeds = lsd["touchdown_speed"]
    assert speeds["touchdowns"] == 10 and speeds["horizontal_p95"] < 0.5
