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
- ``explicit-lander``: the explicit distance-transform lander below, which reads the
  privileged ``safe_mask`` observation and lands at the safe point farthest from unsafe ground;
- ``hover``: the same lander, but it stops just above the touchdown height and bobs there
  (down, up, ...) until the time limit, never triggering early termination.

Needs only numpy and the envs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from safeland.config import REWARD_PRESETS, EnvConfig, reward_preset
from safeland.envs.vector import LandingVectorEnv
from safeland.sim.motion import DOWN_ACTION, STATIONARY_ACTION, action_index, sample_reset_pose

__all__ = [
    "SCRIPTED_POLICIES",
    "IncentiveRow",
    "fixed_starts",
    "safe_distance",
    "explicit_lander_actions",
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


def safe_distance(safe: np.ndarray, threshold: float = 0.5) -> np.ndarray:
    """Chessboard distance transform: for each pixel of ``safe`` ``(N, H, W)``, the number of
    3 x 3 erosions it survives, i.e. its distance in pixels to the nearest unsafe pixel (safe
    fraction <= ``threshold``) or to the outside of the image; 0 on unsafe pixels.

    Treating the outside as unsafe makes the farthest point of an all-safe view its centre and
    that of a half-safe view the middle of the safe half.
    """
    current = np.asarray(safe) > threshold
    dist = np.zeros(current.shape, dtype=np.int32)
    while current.any():
        dist += current
        rows = current.copy()  # 3 x 1 erosion, then 1 x 3: together one 3 x 3 erosion
        rows[:, 1:] &= current[:, :-1]
        rows[:, :-1] &= current[:, 1:]
        rows[:, [0, -1]] = False
        eroded = rows.copy()
        eroded[:, :, 1:] &= rows[:, :, :-1]
        eroded[:, :, :-1] &= rows[:, :, 1:]
        eroded[:, :, [0, -1]] = False
        current = eroded
    return dist


def explicit_lander_actions(safe: np.ndarray) -> np.ndarray:
    """Actions of the explicit distance-transform lander for views ``safe`` ``(N, H, W)``.

    It steers (in the body frame: image right = +x, image up = +y) towards the pixel farthest
    from unsafe ground, less a quarter of its distance from the image centre, and descends while the
    image centre is at least half as far from unsafe ground as that pixel or a quarter of the
    image from it; otherwise it holds its altitude while it steers.
    """
    n, h, w = safe.shape
    dist = safe_distance(safe)
    rows, cols = np.mgrid[0:h, 0:w]
    cy, cx = (h - 1) / 2.0, (w - 1) / 2.0
    centre_d2 = (rows - cy) ** 2 + (cols - cx) ** 2
    # depth minus a quarter of the distance from the centre: of two equally deep safe
    # regions the nearer wins, and moving towards it keeps it the winner (no dithering)
    score = dist.reshape(n, -1) - 0.25 * np.sqrt(centre_d2).reshape(1, -1)
    best = score.argmax(axis=1)
    ty, tx = best // w, best % w
    off_x, off_y = tx - cx, cy - ty  # image up = +y
    dx = np.where(np.abs(off_x) > 1.0, np.sign(off_x), 0).astype(np.int64)
    dy = np.where(np.abs(off_y) > 1.0, np.sign(off_y), 0).astype(np.int64)
    centre = dist[:, int(cy) : int(cy) + 2, int(cx) : int(cx) + 2].min(axis=(1, 2))
    descend = (centre * 2 >= dist.reshape(n, -1).max(axis=1)) | (centre >= min(h, w) // 4)
    dz = np.where(descend, -1, 0).astype(np.int64)
    return 9 * (dx + 1) + 3 * (dy + 1) + (dz + 1)  # action_index, vectorised


def _trigger(obs: dict, step: np.ndarray) -> np.ndarray:
    return np.full(len(step), STATIONARY_ACTION)


def _wall(obs: dict, step: np.ndarray) -> np.ndarray:
    return np.full(len(step), action_index(1, 0, 0))


def _just_land(obs: dict, step: np.ndarray) -> np.ndarray:
    return np.full(len(step), DOWN_ACTION)


def _explicit(obs: dict, step: np.ndarray) -> np.ndarray:
    return explicit_lander_actions(obs["safe_mask"])


HOVER_ALTITUDE = 1.0
"""Altitude in metres (above the 0.6 m touchdown height) below which ``hover`` bobs."""


def _hover(obs: dict, step: np.ndarray) -> np.ndarray:
    # Above HOVER_ALTITUDE: the explicit lander. Below it: up when under HOVER_ALTITUDE - 0.2
    # (so one step never reaches the touchdown height), down otherwise.
    altitude = obs["altitude"][:, 0]
    actions = explicit_lander_actions(obs["safe_mask"])
    bob = np.where(altitude < HOVER_ALTITUDE - 0.2, action_index(0, 0, 1), DOWN_ACTION)
    return np.where(altitude < HOVER_ALTITUDE, bob, actions)


SCRIPTED_POLICIES: dict[str, Policy] = {
    "trigger": _trigger,
    "wall": _wall,
    "just-land": _just_land,
    "explicit-lander": _explicit,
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
    policy: Policy, reward: str, starts: list[tuple], gamma: float = 0.99, config=None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Fly ``policy`` once from every start under reward preset ``reward`` in its training
    conditions; returns per-start (return, discounted return, success, steps, outcome)."""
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
) -> list[IncentiveRow]:
    """Every scripted policy under every reward preset (default: all) from ``n_starts``
    fixed starts drawn with ``seed``."""
    rewards = list(REWARD_PRESETS) if rewards is None else rewards
    policies = list(SCRIPTED_POLICIES) if policies is None else policies
    for name in policies:
        if name not in SCRIPTED_POLICIES:
            raise ValueError(f"policy must be one of {sorted(SCRIPTED_POLICIES)}, got {name!r}")
    starts = fixed_starts(n_starts, seed, config)
    rows = []
    for reward in rewards:
        for name in policies:
            ret, dret, success, steps, outcomes = run_policy(
                SCRIPTED_POLICIES[name], reward, starts, gamma, config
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
