from safeland.train.incentives import format_incentive_table, incentive_table


def test_fast_reward_pays_a_safe_landing_most_and_thesis_reward_pays_the_trigger():
    rows = incentive_table(rewards=["fast", "early-termination"], n_starts=8, seed=7)
    by = {(r.reward, r.policy): r for r in rows}
    assert by["fast", "explicit-lsd"].success_rate == 1.0
    for reward in ("fast",):
        best = max((r for r in rows if r.reward == reward), key=lambda r: r.mean_return)
        assert best.policy == "explicit-lsd"
        best_disc = max(
            (r for r in rows if r.reward == reward), key=lambda r: r.mean_discounted_return
        )
        assert best_disc.policy == "explicit-lsd"
    # why PPO learns 0 % success under the thesis's reward: ending at once through the
    # trigger, and hovering low until the time limit, both pay more than landing safely
    assert (
        by["early-termination", "trigger"].mean_return
        > by["early-termination", "explicit-lsd"].mean_return
    )
    assert by["early-termination", "trigger"].outcomes == {"early-stop": 8}
    assert (
        by["early-termination", "hover"].mean_return
        > by["early-termination", "explicit-lsd"].mean_return
    )
    table = format_incentive_table(rows)
    assert table.count("\n") == 1 + len(rows) and "**" in table
