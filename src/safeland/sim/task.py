"""Episode outcomes: touchdown, success, collision, time limit and early stop.

Touchdown below 0.6 m with success at l > 0.8, a collision, and the 300-step limit are the
thesis's code's (``nanaimi/LSD_RL``, ``real_lsd/envs/unrealcv_landing_base.py`` and its
``cpptest.json`` settings); the early stop at the third trigger is thesis 5.3's, as coded
there. The ``crash`` of a too-fast touchdown belongs to the continuous task (not in the
thesis, whose moves have no speed).
"""

from __future__ import annotations

import enum

import numpy as np

from safeland.config import TaskConfig

__all__ = ["Outcome", "OUTCOME_NAMES", "classify_outcome", "touchdown_too_fast"]


class Outcome(enum.IntEnum):
    """How a step left the episode. Codes index :data:`OUTCOME_NAMES`."""

    RUNNING = 0
    SUCCESS = 1
    UNSAFE_LANDING = 2
    COLLISION = 3
    TIMEOUT = 4
    EARLY_STOP = 5
    CRASH = 6


OUTCOME_NAMES = np.array([o.name.lower().replace("_", "-") for o in Outcome])
"""``running``, ``success``, ``unsafe-landing``, ``collision``, ``timeout``, ``early-stop``,
``crash``."""


def touchdown_too_fast(velocity: np.ndarray, task: TaskConfig) -> np.ndarray:
    """Whether velocities ``(N, 3)`` m/s (z up) exceed a touchdown limit ``(N,)``: descending
    faster than ``max_touchdown_vertical_speed`` or moving sideways faster than
    ``max_touchdown_horizontal_speed``."""
    v = np.asarray(velocity, dtype=np.float64)
    down = -v[:, 2] > task.max_touchdown_vertical_speed
    sideways = np.hypot(v[:, 0], v[:, 1]) > task.max_touchdown_horizontal_speed
    return down | sideways


def classify_outcome(
    z: np.ndarray,
    collided: np.ndarray,
    landable: np.ndarray,
    steps: np.ndarray,
    triggers: np.ndarray,
    task: TaskConfig,
    too_fast: np.ndarray | None = None,
) -> np.ndarray:
    """Outcome code per env after a step, by precedence.

    Collision first (a swept move that hit a wall or the ceiling; with
    ``task.touchdown_over_collision``, as in the thesis's code, only one that did not touch
    down), then a crash (a touchdown with ``too_fast`` set, :func:`touchdown_too_fast`:
    whatever the ground; the continuous task only, ``None`` for lattice moves), then
    touchdown (z < touchdown height: success when l > success threshold, else unsafe), then
    early stop (the ``trigger_limit``-th stationary action, when early termination is on),
    then the time limit (steps >= max_steps). Otherwise the episode runs on.
    """
    out = np.full(np.shape(z), Outcome.RUNNING, dtype=np.int64)
    out[steps >= task.max_steps] = Outcome.TIMEOUT
    if task.early_termination:
        out[triggers >= task.trigger_limit] = Outcome.EARLY_STOP
    touchdown = z < task.touchdown_height
    out[touchdown & (landable > task.success_threshold)] = Outcome.SUCCESS
    out[touchdown & ~(landable > task.success_threshold)] = Outcome.UNSAFE_LANDING
    if too_fast is not None:
        out[touchdown & too_fast] = Outcome.CRASH
    if task.touchdown_over_collision:
        collided = collided & ~touchdown
    out[collided] = Outcome.COLLISION
    return out


TERMINAL_OUTCOMES = (
    Outcome.SUCCESS,
    Outcome.UNSAFE_LANDING,
    Outcome.COLLISION,
    Outcome.EARLY_STOP,
    Outcome.CRASH,
)
"""Outcomes that terminate (``terminated``); TIMEOUT truncates instead."""

TOUCHDOWN_OUTCOMES = (Outcome.SUCCESS, Outcome.UNSAFE_LANDING, Outcome.CRASH)
"""Outcomes of an episode that ended on the ground."""
