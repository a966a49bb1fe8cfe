import numpy as np
import pytest

from safeland.agents import JustLandAgent
from safeland.config import EnvConfig, EvaluationConfig
from safeland.evaluation import evaluate
from safeland.evaluation.geometry import (
    ClearanceMap,
    just_land_success_rate,
    just_land_touchdown_altitude,
)
from safeland.sim.scenes.checkerboard import checkerboard_scene


def test_clearance_on_the_checkerboard():
    m = ClearanceMap(checkerboard_scene())
    # Centre of the safe corner cell (-15..-10 m): 2.5 m to the red neighbours and the grey rim.
    d = m(np.array([-12.5, -12.5, -10.5, -7.5]), np.array([-12.5, -11.0, -12.5, -12.5]))
    assert d.tolist() == pytest.approx([2.5, 1.0, 0.5, 0.0], abs=0.051)  # one 5 cm texel


def test_touchdown_altitude():
    z = just_land_touchdown_altitude(np.array([5.0, 0.7, 24.93]), EnvConfig())
    np.testing.assert_allclose(z, [0.4, 0.5, 0.53], atol=1e-9)
    assert np.all(z < 0.6) and np.all(z > 0.4 - 1e-9)


def test_measured_just_land_agrees_with_scene_geometry():
    """50 evaluation episodes: the geometric rate lies inside the measured Wilson interval."""
    cfg = EnvConfig()
    rate, se = just_land_success_rate(cfg, checkerboard_scene(cfg.scene), starts=20_000)
    assert se < 0.004 and 0.3 < rate < 0.5
    s = evaluate(JustLandAgent(), cfg, EvaluationConfig(episodes=50), progress=False).summary()
    assert s["ci95"][0] <= rate <= s["ci95"][1]
