import numpy as np

from safeland.train.incentives import (
    explicit_lander_actions,
    format_incentive_table,
    incentive_table,
    safe_distance,
)


def test_safe_distance_by_hand():
    safe = np.zeros((1, 5, 7), dtype=np.float32)
    safe[0, :, :4] = 1.0  # left 4 columns safe; outside the image counts as unsafe
    d = safe_distance(safe)[0]
    np.testing.assert_array_equal(d[2], [1, 2, 2, 1, 0, 0, 0])
    np.testing.assert_array_equal(d[:, 1], [1, 2, 2, 2, 1])


def test_explicit_lander_steers_towards_safe_ground_and_descends_when_centred():
    safe = np.zeros((2, 9, 9), dtype=np.float32)
    safe[0, :, :3] = 1.0  # safe ground on the left: move -x (image left), hold altitude
    safe[1] = 1.0  # all safe: straight down (action 12)
    a = explicit_lander_actions(safe)
    assert a[0] == 9 * 0 + 3 * 1 + 1  # (dx, dy, dz) = (-1, 0, 0)
    assert a[1] == 12


def test_fast_reward_pays_a_safe_landing_most_and_thesis_reward_pays_the_trigger():
    rows = incentive_table(rewards=["fast", "early-termination"], n_starts=8, seed=7)
    by = {(r.reward, r.policy): r for r in rows}
    assert by["fast", "explicit-lander"].success_rate == 1.0
    for reward in ("fast",):
        best = max((r for r in rows if r.reward == reward), key=lambda r: r.mean_return)
        assert best.policy == "explicit-lander"
        best_disc = max(
            (r for r in rows if r.reward == reward), key=lambda r: r.mean_discounted_return
        )
        assert best_disc.policy == "explicit-lander"
    # why PPO learns 0 % success under the thesis's reward: ending at once through the
    # trigger, and hovering low until the time limit, both pay more than landing safely
    assert (
        by["early-termination", "trigger"].mean_return
        > by["early-termination", "explicit-lander"].mean_return
    )
    assert by["early-termination", "trigger"].outcomes == {"early-stop": 8}
    assert (
        by["early-termination", "hover"].mean_return
        > by["early-termination", "explicit-lander"].mean_return
    )
    table = format_incentive_table(rows)
    assert table.count("\n") == 1 + len(rows) and "**" in table
