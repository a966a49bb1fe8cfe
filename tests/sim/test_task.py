import numpy as np

from safeland.config import TaskConfig
from safeland.sim.task import OUTCOME_NAMES, Outcome, classify_outcome, touchdown_too_fast


def _classify(z, collided, landable, too_fast, task=None):
    n = len(z)
    return classify_outcome(
        np.array(z), np.array(collided), np.array(landable), np.ones(n, np.int64),
        np.zeros(n, np.int64), task or TaskConfig(), np.array(too_fast),
    )  # fmt: skip


def test_too_fast_touchdown_is_a_crash_whatever_the_ground():
    out = _classify([0.5, 0.5, 0.5, 3.0], [False] * 4, [0.9, 0.1, 0.9, 0.9],
                    [True, True, False, True])  # fmt: skip
    assert out.tolist() == [Outcome.CRASH, Outcome.CRASH, Outcome.SUCCESS, Outcome.RUNNING]
    assert OUTCOME_NAMES[Outcome.CRASH] == "crash"


def test_collision_comes_before_a_crash():
    assert _classify([0.5], [True], [0.9], [True]).tolist() == [Outcome.COLLISION]


def test_touchdown_speed_limits():
    task = TaskConfig()  # 1 m/s down, 0.5 m/s sideways
    v = np.array([[0.0, 0.0, -0.99], [0.0, 0.0, -1.01], [0.3, 0.4, 0.0], [0.3, 0.41, 0.0],
                  [0.0, 0.0, 2.0]])  # fmt: skip
    assert touchdown_too_fast(v, task).tolist() == [False, True, False, True, False]


def test_without_speeds_the_lattice_rules_are_unchanged():
    task = TaskConfig()
    args = (np.array([0.5, 0.5]), np.array([False, False]), np.array([0.9, 0.1]),
            np.ones(2, np.int64), np.zeros(2, np.int64), task)  # fmt: skip
    assert classify_outcome(*args).tolist() == [Outcome.SUCCESS, Outcome.UNSAFE_LANDING]


def test_a_colliding_touchdown_is_a_touchdown_when_touchdown_comes_first():
    # unrealcv_landing_base.py _step: reward_mask_height decides success at z < 60 cm, and a
    # collision ends the episode as a failure only "and not info['Success']".
    z, collided, landable = [0.5, 0.5, 3.0], [True, True, True], [0.9, 0.1, 0.9]
    first = TaskConfig(touchdown_over_collision=True)
    assert TaskConfig().touchdown_over_collision is False
    assert _classify(z, collided, landable, [False] * 3, first).tolist() == [
        Outcome.SUCCESS, Outcome.UNSAFE_LANDING, Outcome.COLLISION,
    ]  # fmt: skip
    assert _classify(z, collided, landable, [False] * 3).tolist() == [Outcome.COLLISION] * 3
