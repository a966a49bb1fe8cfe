import math

import numpy as np
import pytest

from safeland.config import TaskConfig, reward_preset
from safeland.sim.rewards import (
    action_smoothness_penalty,
    continuous_terms,
    fov_reward,
    has_landed,
    height_penalty,
    reward_terms,
    step_penalty,
    touchdown_speed_penalty,
)
from safeland.sim.task import Outcome


@pytest.mark.parametrize(
    ("l", "expected"),
    [
        # tanh((2 pi l - pi) / 9) + tanh((2 pi l - 1.5 pi) / 2), by hand
        (0.0, math.tanh(-math.pi / 9) + math.tanh(-0.75 * math.pi)),  # -1.31774
        (0.5, 0.0 + math.tanh(-0.25 * math.pi)),  # -0.65579
        (0.75, math.tanh(0.5 * math.pi / 9) + 0.0),  # 0.17271
        (1.0, math.tanh(math.pi / 9) + math.tanh(0.25 * math.pi)),  # 0.99134
    ],
)
def test_fov_reward_eq_4_1(l, expected):
    assert fov_reward(l) == pytest.approx(expected, abs=1e-12)


def test_fov_reward_known_decimals():
    assert fov_reward(0.0) == pytest.approx(-1.317740, abs=1e-5)
    assert fov_reward(1.0) == pytest.approx(0.991341, abs=1e-5)
    assert np.all(np.diff(fov_reward(np.linspace(0, 1, 101))) > 0)  # increasing in l


def test_height_penalty_eq_4_2():
    assert height_penalty(0.0) == 0.0
    assert height_penalty(25 / 30) == pytest.approx(math.tanh(25 / 30))  # 0.68230
    assert height_penalty(-1.0) == 0.0  # the code's max(0, .)


def test_step_penalty_eq_4_3():
    np.testing.assert_array_equal(step_penalty(np.array([0, 1, 7])), [0.0, -1.0, -7.0])


def test_has_landed_values_of_the_thesis_code():
    cfg = reward_preset("early-termination")
    got = has_landed(np.array([int(o) for o in Outcome]), cfg)
    # running, success, unsafe-landing, collision, timeout, early-stop, and the continuous
    # task's crash
    np.testing.assert_array_equal(got, [0, 500, -500, -500, -500, -500, -500])


def test_total_reward_eq_5_5():
    cfg = reward_preset("fov-height-step")  # 100, 300, 10
    terms = reward_terms(
        np.array([1.0, 0.5]),
        np.array([0.5, 25.0]),
        np.array([3, 4]),
        np.array([Outcome.SUCCESS, Outcome.RUNNING]),
        cfg,
    )
    fov0 = 100 * (math.tanh(math.pi / 9) + math.tanh(math.pi / 4))
    h0 = -300 * math.tanh(0.5 / 30)
    assert terms["reward"][0] == pytest.approx(fov0 + h0 - 30 + 500)
    fov1 = 100 * math.tanh(-math.pi / 4)
    h1 = -300 * math.tanh(25 / 30)  # -204.68
    assert terms["reward"][1] == pytest.approx(fov1 + h1 - 40)
    assert terms["reward_height"][1] == pytest.approx(-204.6785, abs=1e-3)


def test_an_unsafe_touchdown_that_also_collided_pays_both_penalties():
    # unrealcv_landing_base.py _step: -500 from reward_mask_height at an unsafe touchdown,
    # then -500 more for the collision; a successful one pays nothing for its collision.
    cfg = reward_preset("early-termination")
    outcome = np.array([Outcome.UNSAFE_LANDING, Outcome.SUCCESS, Outcome.UNSAFE_LANDING])
    args = (np.zeros(3), np.full(3, 0.5), np.ones(3, np.int64), outcome, cfg)
    terms = reward_terms(*args, collided=np.array([True, True, False]))
    np.testing.assert_array_equal(terms["reward_landed"], [-1000, 500, -500])
    np.testing.assert_array_equal(reward_terms(*args)["reward_landed"], [-500, 500, -500])


def test_crash_pays_its_own_penalty():
    cfg = reward_preset("continuous")
    assert has_landed(np.array([Outcome.CRASH]), cfg)[0] == -cfg.crash_penalty == -10.0
    assert has_landed(np.array([Outcome.COLLISION]), cfg)[0] == -30.0


def test_touchdown_speed_penalty_by_hand():
    v = np.array([[0.3, 0.4, -0.5], [0.0, 0.0, 1.0], [3.0, 0.0, -2.0]])
    got = touchdown_speed_penalty(v, np.array([True, True, False]), TaskConfig())
    # (0.5 / 1)^2 + (0.5 / 0.5)^2; climbing pays no descent; no touchdown pays nothing
    np.testing.assert_allclose(got, [0.25 + 1.0, 0.0, 0.0])


def test_action_smoothness_penalty_by_hand():
    a = np.array([[1.0, 0.0, -1.0, 0.5], [0.0, 0.0, 0.0, 0.0]])
    prev = np.array([[0.0, 0.0, -1.0, -0.5], [0.0, 0.0, 0.0, 0.0]])
    np.testing.assert_allclose(action_smoothness_penalty(a, prev), [2.0, 0.0])


def test_continuous_terms_are_weighted_and_negative():
    cfg = reward_preset("continuous")
    v = np.array([[0.0, 0.0, -2.0]])
    a, prev = np.array([[1.0, 1.0, 1.0, 1.0]]), np.zeros((1, 4))
    terms = continuous_terms(v, np.array([True]), a, prev, cfg, TaskConfig())
    assert terms["reward_touchdown"][0] == -cfg.c_touchdown * 4.0
    assert terms["reward_smoothness"][0] == -cfg.c_smooth * 4.0
    zero = continuous_terms(v, np.array([True]), a, prev, reward_preset("fast"), TaskConfig())
    assert zero["reward_touchdown"][0] == 0.0 and zero["reward_smoothness"][0] == 0.0
