"""The thesis's reward terms (thesis ch. 4), one pure array function each.

``l`` is the landable fraction of the camera image, ``h = z / height_scale`` the normalised
height, ``s`` the episode's step count. All functions take and return NumPy arrays (or floats).
The continuous task adds two terms the thesis does not have (:func:`continuous_terms`): a
touchdown-speed penalty and an action-smoothness penalty.
"""

from __future__ import annotations

import numpy as np

from safeland.config import RewardConfig, TaskConfig
from safeland.sim.task import Outcome

__all__ = [
    "fov_reward",
    "height_penalty",
    "step_penalty",
    "has_landed",
    "reward_terms",
    "touchdown_speed_penalty",
    "action_smoothness_penalty",
    "continuous_terms",
]


def fov_reward(l: np.ndarray) -> np.ndarray:  # noqa: E741 - the thesis's symbol
    """Field-of-view reward, thesis eq. 4.1, unitless, in about [-1.32, 0.99] for l in [0, 1].

    R_FOV(l) = tanh((2 pi l - pi) / 9) + tanh((2 pi l - 1.5 pi) / 2)
    """
    l = np.asarray(l, dtype=np.float64)  # noqa: E741
    return np.tanh((2.0 * np.pi * l - np.pi) / 9.0) + np.tanh((2.0 * np.pi * l - 1.5 * np.pi) / 2.0)


def height_penalty(h: np.ndarray) -> np.ndarray:
    """Height term, thesis eq. 4.2: R_Height(h) = tanh(h), h = z / z_scale (unitless).

    It enters the total reward with a minus sign (the thesis's code: -max(0, 300 tanh(h))).
    """
    return np.tanh(np.maximum(np.asarray(h, dtype=np.float64), 0.0))


def step_penalty(s: np.ndarray) -> np.ndarray:
    """Step penalty, thesis eq. 4.3: R_Step(s) = -s, s the episode's step count."""
    return -np.asarray(s, dtype=np.float64)


def has_landed(outcome: np.ndarray, config: RewardConfig) -> np.ndarray:
    """Terminal reward hasLanded (thesis 4.2.3) per outcome code, values of the thesis's code.

    +landed_reward on success; -unsafe_landing_penalty on an unsafe touchdown;
    -collision_penalty on a collision; -crash_penalty on a crash (a too-fast touchdown of
    the continuous task); -timeout_penalty at the time limit; -early_stop_penalty when early
    termination ends the episode; 0 while the episode runs.
    """
    table = np.zeros(len(Outcome), dtype=np.float64)
    table[Outcome.SUCCESS] = config.landed_reward
    table[Outcome.UNSAFE_LANDING] = -config.unsafe_landing_penalty
    table[Outcome.COLLISION] = -config.collision_penalty
    table[Outcome.TIMEOUT] = -config.timeout_penalty
    table[Outcome.EARLY_STOP] = -config.early_stop_penalty
    table[Outcome.CRASH] = -config.crash_penalty
    return table[np.asarray(outcome, dtype=np.int64)]


def reward_terms(
    l: np.ndarray,  # noqa: E741
    z: np.ndarray,
    steps: np.ndarray,
    outcome: np.ndarray,
    config: RewardConfig,
    collided: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """Every weighted term of thesis eq. 4.4 / 5.5 and their sum, each ``(N,)``.

    R = c_FOV R_FOV(l) - c_Height tanh(z / height_scale) + hasLanded + c_Step R_Step(s)

    ``collided`` (``(N,)`` bool, or None) marks moves that also collided: an unsafe landing
    among them pays ``collision_penalty`` in hasLanded as well, as the thesis's code adds its
    -500 for a collision to the -500 of the unsafe touchdown (``unrealcv_landing_base.py``
    ``_step``; with :attr:`~safeland.config.TaskConfig.touchdown_over_collision`).
    """
    fov = config.c_fov * fov_reward(l)
    height = -config.c_height * height_penalty(np.asarray(z) / config.height_scale)
    step = config.c_step * step_penalty(steps)
    landed = has_landed(outcome, config)
    if collided is not None:
        both = np.asarray(collided, dtype=bool) & (np.asarray(outcome) == Outcome.UNSAFE_LANDING)
        landed = landed - config.collision_penalty * both
    return {
        "reward_fov": fov,
        "reward_height": height,
        "reward_step": step,
        "reward_landed": landed,
        "reward": fov + height + step + landed,
    }


def touchdown_speed_penalty(
    velocity: np.ndarray, touchdown: np.ndarray, task: TaskConfig
) -> np.ndarray:
    """Touchdown-speed term of the continuous task (not in the thesis), unitless, ``(N,)``:
    ``(v_down / v_z,max)^2 + (v_h / v_h,max)^2`` where ``touchdown`` is set, else 0.

    ``velocity`` ``(N, 3)`` m/s (z up), ``v_down = max(0, -v_z)`` the descent speed, ``v_h``
    the horizontal speed, the limits :class:`~safeland.config.TaskConfig`'s
    ``max_touchdown_vertical_speed`` and ``max_touchdown_horizontal_speed``: 1 or more means
    at least one limit is broken
    (a crash). It enters the reward with a minus sign, scaled by ``c_touchdown``.
    """
    v = np.asarray(velocity, dtype=np.float64)
    down = np.maximum(-v[:, 2], 0.0) / task.max_touchdown_vertical_speed
    side = np.hypot(v[:, 0], v[:, 1]) / task.max_touchdown_horizontal_speed
    return np.where(touchdown, down * down + side * side, 0.0)


def action_smoothness_penalty(action: np.ndarray, previous: np.ndarray) -> np.ndarray:
    """Action-smoothness term of the continuous task (not in the thesis), unitless, ``(N,)``:
    ``||a_t - a_(t-1)||^2`` of the normalised actions ``(N, 4)`` in ``[-1, 1]`` (at most 16;
    the episode's first action is compared with the hover action 0). It enters the reward
    with a minus sign, scaled by ``c_smooth``."""
    diff = np.asarray(action, dtype=np.float64) - np.asarray(previous, dtype=np.float64)
    return np.sum(diff * diff, axis=1)


def continuous_terms(
    velocity: np.ndarray,
    touchdown: np.ndarray,
    action: np.ndarray,
    previous: np.ndarray,
    config: RewardConfig,
    task: TaskConfig,
) -> dict[str, np.ndarray]:
    """The continuous task's weighted terms, each ``(N,)``, added to eq. 4.4's total:
    ``-c_touchdown`` :func:`touchdown_speed_penalty` and ``-c_smooth``
    :func:`action_smoothness_penalty`."""
    return {
        "reward_touchdown": -config.c_touchdown
        * touchdown_speed_penalty(velocity, touchdown, task),
        "reward_smoothness": -config.c_smooth * action_smoothness_penalty(action, previous),
    }
