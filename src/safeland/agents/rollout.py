"""The one episode loop: fly an agent in a batched env until every slot's episode has ended.

Both the evaluation runner (:func:`~safeland.evaluation.evaluate`) and the incentive table
(:mod:`safeland.train.incentives`) fly their episodes through :func:`fly_batch`, one
``predict`` call per step for the whole batch, recording every step.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from safeland.agents.base import AgentProtocol
from safeland.envs import LandingVectorEnv

__all__ = [
    "STEP_FIELDS",
    "VELOCITY_FIELDS",
    "FlownBatch",
    "fly_batch",
    "observation_keys",
    "step_fields",
]

STEP_FIELDS = (
    "action",
    "reward",
    "reward_fov",
    "reward_height",
    "reward_step",
    "reward_landed",
    "landable_fraction",
    "x",
    "y",
    "z",
    "yaw",
)
"""Per-step trajectory columns: the action taken, the reward and its terms, and the state after
the move (l of the new view, position in metres, yaw in radians). In the continuous task
``action`` holds the ``(4,)`` set-point of each step."""

VELOCITY_FIELDS = ("vx", "vy", "vz")
"""Per-step columns the continuous task adds: the world-frame velocity after the step, m/s
(at an episode's last step of a touchdown, its touchdown velocity)."""


def step_fields(continuous: bool) -> tuple[str, ...]:
    """The per-step columns of a task: :data:`STEP_FIELDS`, and :data:`VELOCITY_FIELDS` for
    the continuous one."""
    return STEP_FIELDS + VELOCITY_FIELDS if continuous else STEP_FIELDS


@dataclass
class FlownBatch:
    """The episodes of a batch's slots, each recorded until it ended."""

    steps: dict[str, np.ndarray]
    """:func:`step_fields` -> ``(max_steps, batch)`` (``action`` ``(max_steps, batch, 4)``
    in the continuous task); slot ``j``'s episode is rows ``:length[j]`` of column ``j``."""
    length: np.ndarray
    """``(batch,)`` steps of each slot's episode (0 for an idle slot)."""
    outcome: np.ndarray
    """``(batch,)`` outcome name each slot's episode ended with (None for an idle slot)."""

    def column(self, field: str, j: int) -> np.ndarray:
        """Slot ``j``'s episode's steps of ``field``."""
        return self.steps[field][: int(self.length[j]), j]


def observation_keys(agent: AgentProtocol, env: LandingVectorEnv) -> tuple[str, ...]:
    """The observation keys to hand ``agent``; checks a trained model's observation space."""
    given = env.single_observation_space.spaces
    if agent.observation_space is None:
        return tuple(given)
    wanted = agent.observation_space.spaces
    for key, sub in wanted.items():
        if key not in given:
            raise ValueError(
                f"the agent expects observation key {key!r}, the env gives {sorted(given)}"
            )
        if tuple(sub.shape) != tuple(given[key].shape):
            raise ValueError(
                f"the agent expects observation {key!r} of shape {tuple(sub.shape)}, the env "
                f"gives {tuple(given[key].shape)}: evaluate with the configuration it was "
                "trained with"
            )
    return tuple(wanted)


def _record_step(buf: dict[str, np.ndarray], t: int, actions, reward, info) -> None:
    buf["action"][t] = actions
    buf["reward"][t] = reward
    for f in ("reward_fov", "reward_height", "reward_step", "reward_landed"):
        buf[f][t] = info[f]
    buf["landable_fraction"][t] = info["landable_fraction"]
    buf["x"][t], buf["y"][t], buf["z"][t] = info["position"].T
    buf["yaw"][t] = info["yaw"]
    if "vx" in buf:
        buf["vx"][t], buf["vy"][t], buf["vz"][t] = info["velocity"].T


def fly_batch(
    env: LandingVectorEnv,
    agent: AgentProtocol,
    obs: dict[str, np.ndarray],
    active: int,
    keys: Sequence[str],
    deterministic: bool = True,
    on_end: Callable[[int], None] | None = None,
) -> FlownBatch:
    """Step ``env`` from observation ``obs`` (just reset) with ``agent``'s actions until the
    episodes of slots ``0 .. active - 1`` have ended; the other slots idle along. ``keys``
    are the observation keys the agent gets; ``on_end(k)`` hears of ``k`` episodes ending."""
    batch, max_steps = env.num_envs, env.config.task.max_steps
    buf = {f: np.zeros((max_steps, batch)) for f in step_fields(env.config.continuous)}
    shape = tuple(env.single_action_space.shape or ())
    dtype = np.float64 if shape else np.int64
    buf["action"] = np.zeros((max_steps, batch, *shape), dtype=dtype)
    running = np.arange(batch) < active
    length = np.zeros(batch, dtype=np.int64)
    outcome = np.empty(batch, dtype=object)
    state, episode_start, t = None, np.ones(batch, dtype=bool), 0
    while running.any():
        actions, state = agent.predict(
            {k: obs[k] for k in keys},
            state=state,
            episode_start=episode_start,
            deterministic=deterministic,
        )
        actions = np.asarray(actions).reshape(batch, *shape)
        obs, reward, terminated, truncated, info = env.step(actions)
        _record_step(buf, t, actions, reward, info)
        ended = (terminated | truncated) & running
        length[ended] = t + 1
        outcome[ended] = info["outcome"][ended]
        running &= ~ended
        episode_start = terminated | truncated
        t += 1
        if on_end is not None:
            on_end(int(ended.sum()))
    return FlownBatch(buf, length, outcome)
