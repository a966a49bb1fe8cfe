"""What each reward preset pays for: returns of scripted policies on fixed starts.

PPO maximises the return of its reward, so before blaming training, ask what the reward pays
for. :func:`incentive_table` flies five scripted policies from the same fixed starts under
each reward preset, in the preset's training conditions (early termination on where the thesis
trained with it), and reports each policy's mean return, mean discounted return and success
rate:

- ``trigger``: the stationary action every step (ends the episode at the third trigger
  under early termination; otherwise hovers in place until the time limit);
- ``wall``: flies body +x until it hits a wall;
- ``just-land``: straight down (the JustLand baseline);
- ``explicit-lsd``: the explicit distance-transform lander
  (:class:`~safeland.agents.ExplicitLSDAgent`), which reads the privileged ``safe_mask``
  observation and lands at the safe point farthest from unsafe ground;
- ``hover``: the same lander, but it stops just above the touchdown height and bobs there
  (down, up, ...) until the time limit, never triggering early termination.

Needs only numpy, the envs and the agents.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from safeland.agents.explicit_lsd import ExplicitLSDAgent
from safeland.config import REWARD_PRESETS, EnvConfig, Protocol, reward_preset
from safeland.envs.vector import LandingVectorEnv
from safeland.sim.motion import DOWN_ACTION, STATIONARY_ACTION, action_index, sample_reset_pose

__all__ = [
    "SCRIPTED_POLICIES",
    "IncentiveRow",
    "fixed_starts",
    "incentive_table",
    "format_incentive_table",
]

Policy = Callable[[dict[str, np.ndarray], np.ndarray], np.ndarray]


def fixed_starts(n: int, seed: int, config: EnvConfig | None = None) -> list[tuple]:
    """``n`` reset poses ``(x, y, z, yaw)`` drawn as the env draws them, from ``seed``."""
    motion = (config or EnvConfig()).motion
    rng = np.random.default_rng(seed)
    starts = []
    for _ in range(n):
        position, yaw = sample_reset_pose(rng, motion)
        starts.append((*position.tolist(), float(yaw)))
    return starts


def _trigger(obs: dict, step: np.ndarray) -> np.ndarray:
    return np.full(len(step), STATIONARY_ACTION)


def _wall(obs: dict, step: np.ndarray) -> np.ndarray:
    return np.full(len(step), action_index(1, 0, 0))


def _just_land(obs: dict, step: np.ndarray) -> np.ndarray:
    return np.full(len(step), DOWN_ACTION)


_LANDER = ExplicitLSDAgent()


def _explicit(obs: dict, step: np.ndarray) -> np.ndarray:
    return _LANDER.predict(obs)[0]


HOVER_ALTITUDE = 1.0
"""Altitude in metres (above the 0.6 m touchdown height) below which ``hover`` bobs."""


def _hover(obs: dict, step: np.ndarray) -> np.ndarray:
    # Above HOVER_ALTITUDE: the explicit lander. Below it: up when under HOVER_ALTITUDE - 0.2
    # (so one step never reaches the touchdown height), down otherwise.
    altitude = obs["altitude"][:, 0]
    actions = _explicit(obs, step)
    bob = np.where(altitude < HOVER_ALTITUDE - 0.2, action_index(0, 0, 1), DOWN_ACTION)
    return np.where(altitude < HOVER_ALTITUDE, bob, actions)


SCRIPTED_POLICIES: dict[str, Policy] = {
    "trigger": _trigger,
    "wall": _wall,
    "just-land": _just_land,
    "explicit-lsd": _explicit,
    "hover": _hover,
}
"""The scripted policies of the incentive table, by name: ``f(obs, steps) -> actions``."""


@dataclass(frozen=True)
class IncentiveRow:
    """One policy under one reward preset, over the fixed starts."""

    reward: str
    """Reward preset name."""
    policy: str
    """Scripted policy name (a key of :data:`SCRIPTED_POLICIES`)."""
    mean_return: float
    """Mean undiscounted episode return."""
    mean_discounted_return: float
    """Mean episode return discounted with ``gamma``."""
    success_rate: float
    """Fraction of episodes that ended in a safe landing."""
    mean_steps: float
    """Mean episode length in steps."""
    outcomes: dict[str, int]
    """How the episodes ended: outcome name -> count."""


def run_policy(
    policy: Policy,
    reward: str,
    starts: list[tuple],
    gamma: float = 0.99,
    config=None,
    protocol: Protocol | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Fly ``policy`` once from every start under reward preset ``reward`` in its training
    conditions (``protocol``'s, when given); returns per-start (return, discounted return,
    success, steps, outcome)."""
    if protocol is not None:
        cfg = protocol.env_config(reward, config)
    else:
        rc = reward_preset(reward)
        cfg = (config or EnvConfig()).replace(
            reward=rc, task__early_termination=rc.train_with_early_termination
        )
    n = len(starts)
    env = LandingVectorEnv(n, config=cfg, observe_safe_mask=True)
    obs, _ = env.reset(seed=0, options={"poses": starts})
    ret = np.zeros(n)
    dret = np.zeros(n)
    done = np.zeros(n, dtype=bool)
    success = np.zeros(n, dtype=bool)
    steps = np.zeros(n, dtype=np.int64)
    outcomes = np.empty(n, dtype=object)
    t = 0
    while not done.all():
        actions = policy(obs, steps)
        obs, r, term, trunc, info = env.step(actions)
        live = ~done
        ret[live] += r[live]
        dret[live] += (gamma**t) * r[live]
        ended = live & (term | trunc)
        success[ended] = info["is_success"][ended]
        steps[ended] = info["steps"][ended]
        outcomes[ended] = info["outcome"][ended]
        done |= ended
        t += 1
    env.close()
    return ret, dret, success, steps, outcomes


def incentive_table(
    rewards: list[str] | None = None,
    policies: list[str] | None = None,
    n_starts: int = 50,
    seed: int = 2024,
    gamma: float = 0.99,
    config: EnvConfig | None = None,
    protocol: Protocol | None = None,
) -> list[IncentiveRow]:
    """Every scripted policy under every reward preset (default: all) from ``n_starts``
    fixed starts drawn with ``seed``, in each preset's training conditions under
    ``protocol`` (default: the project's env rules)."""
    rewards = list(REWARD_PRESETS) if rewards is None else rewards
    policies = list(SCRIPTED_POLICIES) if policies is None else policies
    for name in policies:
        if name not in SCRIPTED_POLICIES:
            raise ValueError(f"policy must be one of {sorted(SCRIPTED_POLICIES)}, got {name!r}")
    motion_from = protocol.env_config(rewards[0], config) if protocol is not None else config
    starts = fixed_starts(n_starts, seed, motion_from)
    rows = []
    for reward in rewards:
        for name in policies:
            ret, dret, success, steps, outcomes = run_policy(
                SCRIPTED_POLICIES[name], reward, starts, gamma, config, protocol
            )
            counts: dict[str, int] = {}
            for o in outcomes:
                counts[str(o)] = counts.get(str(o), 0) + 1
            rows.append(
                IncentiveRow(
                    reward=reward,
                    policy=name,
                    mean_return=float(ret.mean()),
                    mean_discounted_return=float(dret.mean()),
                    success_rate=float(success.mean()),
                    mean_steps=float(steps.mean()),
                    outcomes=counts,
                )
            )
    return rows


def format_incentive_table(rows: list[IncentiveRow]) -> str:
    """A Markdown table: one row per (reward, policy), the best return per reward in bold."""
    best: dict[str, float] = {}
    for r in rows:
        best[r.reward] = max(best.get(r.reward, -np.inf), r.mean_return)
    lines = [
        "| reward preset | policy | mean return | discounted (gamma 0.99) | success | steps |",
        "|---|---|---:|---:|---:|---:|",
    ]
    for r in rows:
        ret = f"{r.mean_return:,.1f}"
        if r.mean_return == best[r.reward]:
            ret = f"**{ret}**"
        lines.append(
            f"| {r.reward} | {r.policy} | {ret} | {r.mean_discounted_return:,.1f} | "
            f"{r.success_rate:.0%} | {r.mean_steps:.0f} |"
        )
    return "\n".join(lines)
