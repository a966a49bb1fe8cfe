"""The 27-action lattice, walls and ceiling, and the reset distribution (thesis 3.4).

Action ``a`` in ``Discrete(27)`` moves to lattice vertex
``(dx, dy, dz) = (a // 9 - 1, (a // 3) % 3 - 1, a % 3 - 1)`` times the step size. No action
changes yaw. Action 13 is stationary (the thesis's early-termination "trigger"), action 12 is
straight down (JustLand).
"""

from __future__ import annotations

import math

import numpy as np

from safeland.config import MotionConfig

__all__ = [
    "NUM_ACTIONS",
    "LATTICE",
    "STATIONARY_ACTION",
    "DOWN_ACTION",
    "action_index",
    "body_to_world",
    "lattice_delta",
    "apply_move",
    "probe_collides",
    "sample_reset_pose",
    "flight_area",
    "geofence_position",
]

NUM_ACTIONS = 27
LATTICE = np.array(
    [(a // 9 - 1, (a // 3) % 3 - 1, a % 3 - 1) for a in range(NUM_ACTIONS)], dtype=np.int64
)
"""``(27, 3)`` unit moves (dx, dy, dz) of each action, each component in {-1, 0, +1}."""


def action_index(dx: int, dy: int, dz: int) -> int:
    """The action that moves by the unit lattice vector ``(dx, dy, dz)``."""
    for name, value in (("dx", dx), ("dy", dy), ("dz", dz)):
        if value not in (-1, 0, 1):
            raise ValueError(f"{name} must be one of -1, 0, 1, got {value!r}")
    return 9 * (dx + 1) + 3 * (dy + 1) + (dz + 1)


STATIONARY_ACTION = action_index(0, 0, 0)
DOWN_ACTION = action_index(0, 0, -1)


def body_to_world(bx: np.ndarray, by: np.ndarray, yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Body-frame horizontal vectors (x image right, y image up) turned by ``yaw`` (rad,
    counter-clockwise from world +x) into world x, y, each ``(N,)``."""
    c, s = np.cos(yaw), np.sin(yaw)
    return c * bx - s * by, s * bx + c * by


def lattice_delta(
    actions: np.ndarray, yaw: np.ndarray, step: float, frame: str = "body"
) -> np.ndarray:
    """World-frame displacement ``(N, 3)`` of lattice actions ``(N,)`` at yaws ``(N,)``.

    In the ``body`` frame, dx is image right and dy image up, rotated by yaw into the world;
    in the ``world`` frame (the thesis's code) they are world x and y.
    """
    unit = LATTICE[np.asarray(actions, dtype=np.int64)].astype(np.float64)
    if frame == "body":
        unit[:, 0], unit[:, 1] = body_to_world(unit[:, 0].copy(), unit[:, 1].copy(), yaw)
    elif frame != "world":
        raise ValueError(f"frame must be 'body' or 'world', got {frame!r}")
    return unit * step


def flight_area(motion: MotionConfig, walls=None) -> np.ndarray:
    """The walls ``(x_min, x_max, y_min, y_max)`` in metres as a float64 ``(4,)`` array:
    ``walls`` when given (a scene's own flight area), else ``motion``'s x and y ranges."""
    if walls is None:
        walls = (*motion.x_range, *motion.y_range)
    return np.asarray(walls, dtype=np.float64).reshape(4)


def apply_move(
    position: np.ndarray, delta: np.ndarray, motion: MotionConfig, walls: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Move and sweep against the walls and the ceiling.

    ``walls`` is each MAV's flight area ``(N, 4)`` (or one ``(4,)`` for all) as
    ``(x_min, x_max, y_min, y_max)``; by default ``motion``'s x and y ranges. Returns the new
    positions ``(N, 3)``, stopped at the boundary they hit, and whether each move collided
    ``(N,)``: it ended more than ``motion.collision_tolerance`` metres from its target (0: any
    move a wall or the ceiling stopped; the thesis's code, ``interaction.py`` ``move_3d``:
    10 cm). With ``motion.wall_contact="slide"`` each axis stops at the boundary it crosses
    and the others move on; with ``"stop"`` the whole move halts on its straight path where it
    first meets a wall or the ceiling (the thesis's code: UnrealCV's swept ``moveto``). The
    floor is not a wall: reaching it is a touchdown, and the position is kept at or above
    z = 0.
    """
    target = position + delta
    w = flight_area(motion) if walls is None else np.asarray(walls, dtype=np.float64)
    x0, x1, y0, y1 = (w[..., k] for k in range(4))  # scalars, or (N,) per MAV
    x, y, z = target[:, 0], target[:, 1], target[:, 2]
    reached = target
    if motion.wall_contact == "stop":
        t = _free_fraction(position, delta, (x0, x1, y0, y1), motion.top)
        reached = position + t[:, None] * delta
    clipped = np.empty_like(target)
    np.clip(reached[:, 0], x0, x1, out=clipped[:, 0])
    np.clip(reached[:, 1], y0, y1, out=clipped[:, 1])
    np.minimum(reached[:, 2], motion.top, out=clipped[:, 2])
    if motion.collision_tolerance > 0:
        collided = np.linalg.norm(clipped - target, axis=1) > motion.collision_tolerance
    else:
        collided = (x < x0) | (x > x1) | (y < y0) | (y > y1) | (z > motion.top)
    np.maximum(clipped[:, 2], 0.0, out=clipped[:, 2])
    return clipped, collided


def _free_fraction(position: np.ndarray, delta: np.ndarray, walls: tuple, top: float) -> np.ndarray:
    """Fraction in [0, 1] of each move ``delta`` ``(N, 3)`` from ``position`` made before it
    first meets a wall (``walls``: x_min, x_max, y_min, y_max) or the ceiling ``top``."""
    bounds = ((walls[0], walls[1]), (walls[2], walls[3]), (-np.inf, top))
    t = np.ones(position.shape[0])
    with np.errstate(divide="ignore", invalid="ignore"):
        for axis, (lo, hi) in enumerate(bounds):
            p, d = position[:, axis], delta[:, axis]
            t = np.minimum(t, np.where(d > 0, (hi - p) / d, np.where(d < 0, (lo - p) / d, 1.0)))
    return np.clip(t, 0.0, 1.0)


def probe_collides(position: np.ndarray, motion: MotionConfig, walls=None) -> bool:
    """Whether the world-frame probe move ``motion.reset_probe`` from ``position`` (3,)
    collides (False without a probe): the thesis's code redraws such a start pose
    (``unrealcv_landing_base.py`` ``_reset``)."""
    if motion.reset_probe is None:
        return False
    probe = np.asarray([motion.reset_probe])
    _, collided = apply_move(position[None, :], probe, motion, walls)
    return bool(collided[0])


def geofence_position(position: np.ndarray, walls: np.ndarray) -> np.ndarray:
    """x, y of positions ``(N, 3)`` normalised to their flight areas ``(N, 4)``: -1 at the
    x_min / y_min wall, +1 at the x_max / y_max wall, ``(N, 2)``."""
    w = np.asarray(walls, dtype=np.float64)
    x = (2.0 * position[:, 0] - (w[:, 0] + w[:, 1])) / (w[:, 1] - w[:, 0])
    y = (2.0 * position[:, 1] - (w[:, 2] + w[:, 3])) / (w[:, 3] - w[:, 2])
    return np.stack([x, y], axis=1)


def sample_reset_pose(
    rng: np.random.Generator, motion: MotionConfig, walls=None
) -> tuple[np.ndarray, float]:
    """One reset pose: x, y uniform in the flight area (``walls``, by default ``motion``'s x
    and y ranges), z uniform in the reset altitudes, yaw as the thesis's code draws it.

    The draws are made in a fixed order (x, y, z, yaw) so that one seed gives one pose. A
    pose whose probe move collides (:func:`probe_collides`) is drawn again.
    """
    x0, x1, y0, y1 = flight_area(motion, walls)
    while True:
        x = rng.uniform(x0, x1)
        y = rng.uniform(y0, y1)
        z = rng.uniform(*motion.z_range)
        if motion.yaw_integer_degrees:
            yaw = math.radians(int(rng.integers(0, 360)))
        else:
            yaw = float(rng.uniform(0.0, 2.0 * math.pi))
        position = np.array([x, y, z])
        if not probe_collides(position, motion, walls):
            return position, yaw
