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

In the continuous task (``config.motion.action_space="continuous"``) the table flies
:data:`CONTINUOUS_SCRIPTED_POLICIES` instead: ``hover`` (the zero set-point until the time
limit), ``wall`` (full speed along body +x), ``dive`` (full descent, no flare: a crash),
``just-land`` (full descent with a flare), ``explicit-lsd`` (the velocity controller towards
the planner's target, with the flare) and ``lsd-dive`` (the same without the flare).

The episodes fly through the evaluation's episode loop
(:func:`~safeland.agents.rollout.fly_batch`), with agents built for the config in use. Needs
only numpy, the envs and the agents.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from safeland.agents.base import Agent, config_for
from safeland.agents.baselines import FlareLandAgent, JustLandAgent
from safeland.agents.explicit_lsd import ContinuousExplicitLSDAgent, ExplicitLSDAgent
from safeland.agents.rollout import fly_batch
from safeland.config import REWARD_PRESETS, EnvConfig, FlareConfig, Protocol
from safeland.envs.vector import LandingVectorEnv
from safeland.sim.motion import DOWN_ACTION, STATIONARY_ACTION, action_index, sample_reset_pose
from safeland.train.run import training_env_config

__all__ = [
    "SCRIPTED_POLICIES",
    "CONTINUOUS_SCRIPTED_POLICIES",
    "scripted_policies",
    "task_rewards",
    "HoverAgent",
    "IncentiveRow",
    "fixed_starts",
    "incentive_table",
    "format_incentive_table",
    "run_policy",
]


def fixed_starts(n: int, seed: int, config: EnvConfig | None = None) -> list[tuple]:
    """``n`` reset poses ``(x, y, z, yaw)`` drawn as the env draws them, from ``seed``."""
    motion = (config or EnvConfig()).motion
    rng = np.random.default_rng(seed)
    starts = []
    for _ in range(n):
        position, yaw = sample_reset_pose(rng, motion)
        starts.append((*position.tolist(), float(yaw)))
    return starts


class _ConstantAgent(Agent):
    """The same action every step."""

    def __init__(self, name: str, action: int):
        super().__init__()
        self.name, self.action = name, int(action)

    def act(self, observation, n):
        return np.full(n, self.action, dtype=np.int64)


HOVER_ALTITUDE = 1.0
"""Altitude in metres (above the 0.6 m touchdown height) below which ``hover`` bobs."""


class HoverAgent(Agent):
    """``lander`` above :data:`HOVER_ALTITUDE`; below it up when under
    ``HOVER_ALTITUDE - 0.2`` (so one step never reaches the touchdown height), down otherwise:
    it bobs above safe ground until the time limit, never triggering early termination."""

    name = "hover"
    needs_safe_mask = True

    def __init__(self, lander: Agent):
        super().__init__()
        self.lander = lander
        self.needs_geofence = lander.needs_geofence

    def act(self, observation, n):
        altitude = observation["altitude"][:, 0]
        actions = self.lander.act(observation, n)
        bob = np.where(altitude < HOVER_ALTITUDE - 0.2, action_index(0, 0, 1), DOWN_ACTION)
        return np.where(altitude < HOVER_ALTITUDE, bob, actions)


SCRIPTED_POLICIES: dict[str, Callable[[EnvConfig], Agent]] = {
    "trigger": lambda cfg: _ConstantAgent("trigger", STATIONARY_ACTION),
    "wall": lambda cfg: _ConstantAgent("wall", action_index(1, 0, 0)),
    "just-land": lambda cfg: JustLandAgent(),
    "explicit-lsd": ExplicitLSDAgent.from_config,
    "hover": lambda cfg: HoverAgent(ExplicitLSDAgent.from_config(cfg)),
}
"""The scripted policies of the incentive table, by name: ``f(config) -> agent`` for the env
config the episodes fly in (the landers' camera and motion are the config's)."""


class _ConstantSetpoint(Agent):
    """The same continuous set-point every step."""

    continuous = True

    def __init__(self, name: str, action: tuple[float, float, float, float]):
        super().__init__()
        self.name, self.action = name, np.asarray(action, dtype=np.float64)

    def act(self, observation, n):
        return np.tile(self.action, (n, 1))


def _no_flare(config: EnvConfig) -> FlareConfig:
    """A "flare" that keeps the full descent speed to the ground."""
    speed = FlareConfig().descent_speed
    return FlareConfig(descent_speed=speed, flare_speed=speed)


CONTINUOUS_SCRIPTED_POLICIES: dict[str, Callable[[EnvConfig], Agent]] = {
    "hover": lambda cfg: _ConstantSetpoint("hover", (0.0, 0.0, 0.0, 0.0)),
    "wall": lambda cfg: _ConstantSetpoint("wall", (1.0, 0.0, 0.0, 0.0)),
    "dive": lambda cfg: FlareLandAgent(cfg.dynamics, _no_flare(cfg)),
    "just-land": FlareLandAgent.from_config,
    "explicit-lsd": ContinuousExplicitLSDAgent.from_config,
    "lsd-dive": lambda cfg: ContinuousExplicitLSDAgent(
        cfg.camera, cfg.motion, cfg.dynamics, _no_flare(cfg)
    ),
}
"""The scripted policies of the continuous task's incentive table, by name."""


def task_rewards(config: EnvConfig | None) -> list[str]:
    """The reward presets whose terms ``config``'s task has: all of them for the continuous
    task; for the lattice task those without the continuous task's touchdown-speed and
    smoothness terms."""
    continuous = config is not None and config.continuous
    return [name for name, r in REWARD_PRESETS.items()
            if continuous or (r.c_touchdown == 0 and r.c_smooth == 0)]  # fmt: skip


def scripted_policies(config: EnvConfig | None) -> dict[str, Callable[[EnvConfig], Agent]]:
    """:data:`CONTINUOUS_SCRIPTED_POLICIES` for the continuous task, else
    :data:`SCRIPTED_POLICIES`."""
    continuous = config is not None and config.continuous
    return CONTINUOUS_SCRIPTED_POLICIES if continuous else SCRIPTED_POLICIES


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
    policy: str,
    reward: str,
    starts: list[tuple],
    gamma: float = 0.99,
    config=None,
    protocol: Protocol | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Fly scripted policy ``policy`` once from every start under reward preset ``reward`` in
    its training conditions (``protocol``'s, when given); returns per-start (return,
    discounted return, success, steps, outcome)."""
    if protocol is not None:
        cfg = protocol.env_config(reward, config)
    else:
        cfg = training_env_config(config, reward)
    agent = scripted_policies(cfg)[policy](cfg)
    cfg = config_for(agent, cfg)
    n = len(starts)
    env = LandingVectorEnv(n, config=cfg, observe_safe_mask=True)
    try:
        obs, _ = env.reset(seed=0, options={"poses": starts})
        flown = fly_batch(env, agent, obs, n, tuple(obs))
    finally:
        env.close()
    discount = np.array([gamma**t for t in range(cfg.task.max_steps)])
    rewards = [flown.column("reward", j) for j in range(n)]
    ret = np.array([np.cumsum(r)[-1] for r in rewards])
    dret = np.array([np.cumsum(discount[: len(r)] * r)[-1] for r in rewards])
    return ret, dret, flown.outcome == "success", flown.length, flown.outcome


def incentive_table(
    rewards: list[str] | None = None,
    policies: list[str] | None = None,
    n_starts: int = 50,
    seed: int = 2024,
    gamma: float = 0.99,
    config: EnvConfig | None = None,
    protocol: Protocol | None = None,
) -> list[IncentiveRow]:
    """Every scripted policy under every reward preset (default: all whose terms the task
    has, :func:`task_rewards`) from ``n_starts`` fixed starts drawn with ``seed``, in each
    preset's training conditions under ``protocol`` (default: the project's env rules)."""
    rewards = task_rewards(config) if rewards is None else rewards
    known = scripted_policies(config)
    policies = list(known) if policies is None else policies
    for name in policies:
        if name not in known:
            raise ValueError(f"policy must be one of {sorted(known)}, got {name!r}")
    motion_from = protocol.env_config(rewards[0], config) if protocol is not None else config
    starts = fixed_starts(n_starts, seed, motion_from)
    rows = []
    for reward in rewards:
        for name in policies:
            ret, dret, success, steps, outcomes = run_policy(
                name, reward, starts, gamma, config, protocol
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
