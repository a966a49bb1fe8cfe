import numpy as np
import pytest

from safeland.agents import ExplicitLSDAgent, make_agent
from safeland.config import EnvConfig, EvaluationConfig
from safeland.evaluation import evaluate
from safeland.evaluation.smoothness import mean_squared_jerk, path_length, smoothness_summary


def test_path_length_and_jerk_by_hand():
    line = np.array([[0, 0, 0], [3, 4, 0], [3, 4, 2]], dtype=float)
    assert path_length(line) == pytest.approx(7.0)
    t = np.arange(6) * 0.1
    cubic = np.stack([t**3, np.zeros(6), np.zeros(6)], axis=1)  # jerk 6 m/s^3 everywhere
    assert mean_squared_jerk(cubic, 0.1) == pytest.approx(36.0)
    straight = np.stack([2 * t, t, -t], axis=1)  # constant velocity: no jerk
    assert mean_squared_jerk(straight, 0.1) == pytest.approx(0.0, abs=1e-6)
    assert np.isnan(mean_squared_jerk(line, 0.1))


def test_the_continuous_lander_flies_smoother_than_the_lattice_one():
    ev = EvaluationConfig(episodes=6, num_envs=6)
    lattice = evaluate(ExplicitLSDAgent(), EnvConfig(), ev, progress=False)
    cfg = EnvConfig().replace(motion__action_space="continuous")
    continuous = evaluate(make_agent("explicit-lsd", cfg), cfg, ev, progress=False)
    a, b = smoothness_summary(lattice, 0.1), smoothness_summary(continuous, 0.1)
    assert a["episodes"] == b["episodes"] == 6
    assert b["mean_squared_jerk_median"] < a["mean_squared_jerk_median"]
