"""Flight dynamics of the continuous task: velocity set-points, a first-order velocity
response with acceleration limits and linear drag, integrated exactly over fixed sub-steps.

The thesis's MAV teleports 0.2 m per lattice move (thesis 3.4); its future work (6.2) asks for
continuous actions in more realistic dynamics. Here an action ``a`` in ``[-1, 1]^4`` sets the
body-frame velocity (image right, image up, up) and the yaw rate for one control period; the
MAV's velocity ``v`` follows

    dv/dt = (v_set - v) / tau - k (v - w)

(a velocity loop of time constant ``tau`` against linear drag ``k`` on the air-relative
velocity, ``w`` the wind), with the mean acceleration of each sub-step limited. Without a
limit hit this is first order with time constant ``tau / (1 + tau k)`` towards
``(v_set + tau k w) / (1 + tau k)`` (:func:`first_order_response`), which each sub-step
applies exactly, so the response does not depend on the sub-step size. Roll and pitch are not
modelled: the camera is gimbal-stabilised and looks straight down, as the lattice task's.
All functions are pure and batched over ``N`` MAVs; constants come from
:class:`~safeland.config.DynamicsConfig`.
"""

from __future__ import annotations

import math

import numpy as np

from safeland.config import DynamicsConfig
from safeland.sim.motion import body_to_world

__all__ = [
    "ACTION_DIM",
    "velocity_setpoints",
    "first_order_response",
    "first_order_displacement",
    "limit_acceleration",
    "integrate_period",
]

ACTION_DIM = 4
"""Components of a continuous action: body vx, vy, vz set-points and the yaw rate."""


def velocity_setpoints(
    actions: np.ndarray, yaw: np.ndarray, dynamics: DynamicsConfig
) -> tuple[np.ndarray, np.ndarray]:
    """World-frame velocity set-points ``(N, 3)`` m/s and yaw-rate set-points ``(N,)`` rad/s
    of actions ``(N, 4)`` in ``[-1, 1]`` at yaws ``(N,)``.

    The body-frame set-point is turned into the world frame at the yaw the control period
    starts with and held for the period (as AirSim's ``moveByVelocityBodyFrameAsync`` does).
    """
    a = np.asarray(actions, dtype=np.float64)
    bx = a[:, 0] * dynamics.max_horizontal_speed
    by = a[:, 1] * dynamics.max_horizontal_speed
    v = np.empty((a.shape[0], 3))
    v[:, 0], v[:, 1] = body_to_world(bx, by, yaw)
    v[:, 2] = a[:, 2] * dynamics.max_vertical_speed
    return v, a[:, 3] * math.radians(dynamics.max_yaw_rate_deg)


def first_order_response(v0: np.ndarray, target: np.ndarray, tau: float, t: float) -> np.ndarray:
    """Closed-form first-order response: ``v(t) = target + (v0 - target) exp(-t / tau)``,
    the solution of ``dv/dt = (target - v) / tau`` from ``v(0) = v0`` (units of ``v0``)."""
    return target + (np.asarray(v0) - target) * math.exp(-t / tau)


def first_order_displacement(
    v0: np.ndarray, target: np.ndarray, tau: float, t: float
) -> np.ndarray:
    """Integral of :func:`first_order_response` over ``[0, t]``:
    ``target t + (v0 - target) tau (1 - exp(-t / tau))`` (metres for m/s)."""
    return target * t + (np.asarray(v0) - target) * tau * (1.0 - math.exp(-t / tau))


def limit_acceleration(
    accel: np.ndarray, max_horizontal: float, max_vertical: float
) -> tuple[np.ndarray, np.ndarray]:
    """Accelerations ``(N, 3)`` m/s^2 limited to a horizontal norm of ``max_horizontal`` and a
    vertical magnitude of ``max_vertical``; returns them and whether each was limited
    ``(N,)``."""
    out = accel.copy()
    horizontal = np.hypot(accel[:, 0], accel[:, 1])
    scale = np.minimum(1.0, max_horizontal / np.maximum(horizontal, 1e-300))
    out[:, 0] *= scale
    out[:, 1] *= scale
    np.clip(accel[:, 2], -max_vertical, max_vertical, out=out[:, 2])
    limited = (scale < 1.0) | (np.abs(accel[:, 2]) > max_vertical)
    return out, limited


def integrate_period(
    velocity: np.ndarray,
    yaw_rate: np.ndarray,
    v_set: np.ndarray,
    yaw_rate_set: np.ndarray,
    wind: np.ndarray,
    dynamics: DynamicsConfig,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One control period of ``dynamics.substeps`` fixed sub-steps.

    ``velocity`` ``(N, 3)`` m/s, ``yaw_rate`` ``(N,)`` rad/s, set-points ``v_set`` ``(N, 3)``
    and ``yaw_rate_set`` ``(N,)``, ``wind`` ``(N, 3)`` m/s (held over the period). Each
    sub-step of ``h`` seconds applies the exact first-order solution (module docstring); where
    its mean acceleration ``(v' - v) / h`` exceeds a limit, the limited acceleration is held
    constant over the sub-step instead. The yaw rate follows its own first-order lag
    (``yaw_time_constant``, no limit), exact over the whole period.

    Returns the world-frame displacement ``(N, 3)`` m, the new velocity ``(N, 3)``, the new
    yaw rate ``(N,)`` and the yaw change ``(N,)`` rad.
    """
    d = dynamics
    h = d.period / d.substeps
    k = d.drag
    tau_eff = d.time_constant / (1.0 + d.time_constant * k)
    target = (v_set + d.time_constant * k * wind) / (1.0 + d.time_constant * k)
    v = np.array(velocity, dtype=np.float64)
    displacement = np.zeros_like(v)
    for _ in range(d.substeps):
        free = first_order_response(v, target, tau_eff, h)
        accel, limited = limit_acceleration(
            (free - v) / h, d.max_horizontal_acceleration, d.max_vertical_acceleration
        )
        lim = limited[:, None]
        displacement += np.where(
            lim, v * h + 0.5 * accel * h * h, first_order_displacement(v, target, tau_eff, h)
        )
        v = np.where(lim, v + accel * h, free)
    tau_y = d.yaw_time_constant
    new_rate = first_order_response(yaw_rate, yaw_rate_set, tau_y, d.period)
    dyaw = first_order_displacement(yaw_rate, yaw_rate_set, tau_y, d.period)
    return displacement, v, new_rate, dyaw
