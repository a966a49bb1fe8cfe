import numpy as np

from safeland.agents import ExplicitLSDAgent
from safeland.config import EnvConfig
from safeland.sim.motion import action_index
from safeland.train.incentives import SCRIPTED_POLICIES, format_incentive_table, incentive_table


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


def test_the_landers_are_built_for_the_config_in_use():
    # A safe patch 0.3 m to the right of the view's centre at 1 m altitude: within half of a
    # 1 m lattice step (hold x, descend), beyond half of the default 0.2 m step (move right).
    cfg = EnvConfig().replace(motion__step=1.0)
    mask = np.zeros((1, 64, 64), np.float32)
    mask[0, 26:38, 35:47] = 1.0
    obs = {"image": np.zeros((1, 3, 64, 64), np.uint8), "altitude": np.array([[1.0]], np.float32),
           "safe_mask": mask}  # fmt: skip
    down, right_and_down = action_index(0, 0, -1), action_index(1, 0, -1)
    assert ExplicitLSDAgent().predict(obs)[0].tolist() == [right_and_down]
    for name in ("explicit-lsd", "hover"):
        assert SCRIPTED_POLICIES[name](cfg).predict(obs)[0].tolist() == [down], name


def test_world_frame_landers_observe_their_heading():
    from safeland.train.incentives import run_policy

    world = EnvConfig().replace(motion__action_frame="world")
    starts = [(-7.5, -12.5, 8.0, 0.3), (2.0, 4.0, 12.0, 2.5)]  # over a red cell, and another
    for name in ("explicit-lsd", "hover"):
        assert SCRIPTED_POLICIES[name](world).needs_geofence, name
    *_, outcome = run_policy("explicit-lsd", "fast", starts, config=world)
    assert outcome.tolist() == ["success", "success"]


def test_continuous_reward_pays_a_descent_with_a_soft_flare_most():
    from safeland.train.incentives import CONTINUOUS_SCRIPTED_POLICIES

    for wind in ("calm", "breeze"):
        cfg = EnvConfig().replace(motion__action_space="continuous", wind=wind)
        rows = incentive_table(rewards=["continuous"], n_starts=8, seed=7, config=cfg)
        assert {r.policy for r in rows} == set(CONTINUOUS_SCRIPTED_POLICIES)
        by = {r.policy: r for r in rows}
        best = max(rows, key=lambda r: r.mean_return)
        assert best.policy == "explicit-lsd" and best.success_rate == 1.0
        assert max(rows, key=lambda r: r.mean_discounted_return).policy == "explicit-lsd"
        # the same lander without its flare crashes, and pays less than a flared JustLand
        assert by["lsd-dive"].outcomes == {"crash": 8} and by["dive"].success_rate == 0.0
        assert by["just-land"].mean_return > by["dive"].mean_return
        assert by["explicit-lsd"].mean_return > by["lsd-dive"].mean_return


def test_the_lattice_table_leaves_out_the_continuous_reward():
    from safeland.train.incentives import task_rewards

    assert "continuous" not in task_rewards(None) and "fast" in task_rewards(None)
    assert "continuous" in task_rewards(EnvConfig().replace(motion__action_space="continuous"))
