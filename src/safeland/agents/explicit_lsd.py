"""``explicit-lsd``: the classical landing-site detection pipeline the thesis compares to.

Forster et al. (thesis 1.2) land at the safe point farthest from unsafe ground, found by a
distance transform of a map of safe ground. This agent applies that rule to what its camera
sees now, re-planning every step: it is given the ground-truth safe mask of the current view
(``observe_safe_mask=True``; never the scene's map), so it is an upper reference for a policy
that must detect safe ground from pixels. The env's safe mask already counts ground beyond
the flight area's walls as unsafe (it cannot be reached), so the planner never targets it.

In the ``world`` action frame (the thesis's code) a move is along world axes while the image
turns with the yaw, so the planner must know its heading to turn an image offset into a
move: it then reads the heading from the ``geofence`` observation (cos yaw, sin yaw, as a
compass gives it; ``needs_geofence``), which the evaluation switches on for it.

In the continuous task (:class:`ContinuousExplicitLSDAgent`) the same planner drives a
velocity controller: a horizontal set-point proportional to the target's offset, the
descent of JustLand with its flare (:func:`~safeland.agents.baselines.flare_descent`).
"""

from __future__ import annotations

import numpy as np

from safeland.agents.base import Agent
from safeland.agents.baselines import flare_descent
from safeland.agents.patience import bound_patience, check_patience
from safeland.config import (
    CameraConfig,
    DynamicsConfig,
    EnvConfig,
    FlareConfig,
    MotionConfig,
    is_safe_level,
)
from safeland.sim.distance import distance_to_unsafe
from safeland.sim.dynamics import ACTION_DIM

__all__ = ["ExplicitLSDAgent", "ContinuousExplicitLSDAgent", "landing_target"]


def landing_target(safe: np.ndarray, tie_pixels: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Pixel ``(row, col)`` per frame of the safe point farthest from unsafe ground.

    ``safe`` is ``(N, H, W)`` bool. Ground outside the view is unknown and counts as unsafe.
    Points within ``tie_pixels`` of the largest distance tie (the transform is quantised to
    pixels); among them the one nearest the image centre wins, so the target does not jump
    between equally good sites from one step to the next. Returns ``(N,)`` int arrays, or -1
    where a frame shows no safe pixel at all.
    """
    n, h, w = safe.shape
    dist = distance_to_unsafe(safe, border_unsafe=True)
    best = dist.reshape(n, -1).max(axis=1)
    rr, cc = np.mgrid[0:h, 0:w]
    centre_d2 = (rr + 0.5 - h / 2.0) ** 2 + (cc + 0.5 - w / 2.0) ** 2
    tied = (dist >= (best - tie_pixels)[:, None, None]) & (dist > 0)
    score = np.where(tied, centre_d2[None], np.inf).reshape(n, -1)
    flat = np.argmin(score, axis=1)
    row, col = np.divmod(flat, w)
    none = best <= 0
    row[none] = -1
    col[none] = -1
    return row, col


class ExplicitLSDAgent(Agent):
    """Fly toward the safest visible point while descending; climb when no safe ground shows.

    Each step: threshold the view's safe mask (a pixel is safe when at least ``safe_level``
    of it is), pick :func:`landing_target`, convert its pixel offset from the image centre to
    metres at the current altitude, and move one lattice step toward it along each axis of
    the action frame (body; or world, the offset turned by the observed heading) whose offset
    exceeds both half a step and one pixel. It descends while the target lies in
    the central half of the view (so the target stays in sight) and otherwise holds altitude.
    A view with no safe pixel makes it climb to see more ground, up to the ceiling.

    Its patience is bounded. On ground it cannot rate (a learned detector on unfamiliar
    imagery) the rule alone can cycle until the time limit: down a step, the site drops below
    ``safe_level``, up a step, down again; or to and fro between two sites, neither of them
    central. So the planner counts the steps it does not descend; after ``patience`` of them
    it commits to land: it descends every step, still steering toward its target, and while
    the view shows nothing at its level it lowers that level by ``relax_per_step`` a step
    (down to ``min_level``), so it lands on the ground it rates safest rather than not at
    all (:mod:`safeland.agents.patience`, which gives the same rule to any lattice agent). The
    count and level are the state :meth:`predict` returns and takes back (SB3's
    recurrent-policy protocol), reset at each ``episode_start``; :meth:`act` alone is the
    plain rule. ``patience=None`` keeps the plain rule throughout.
    """

    name = "explicit-lsd"
    needs_safe_mask = True

    def __init__(
        self,
        camera: CameraConfig | None = None,
        motion: MotionConfig | None = None,
        safe_level: float = 0.5,
        seed: int | None = None,
        patience: int | None = 60,
        relax_per_step: float = 0.05,
        min_level: float = 0.05,
    ):
        super().__init__(seed)
        self.camera = camera or CameraConfig()
        self.motion = motion or MotionConfig()
        if not is_safe_level(safe_level):
            raise ValueError(f"safe_level must be in (0, 1], got {safe_level!r}")
        if not 0.0 < min_level <= safe_level:
            raise ValueError(
                f"min_level must be in (0, safe_level={safe_level!r}], got {min_level!r}"
            )
        if not 0.0 <= relax_per_step <= 1.0:
            raise ValueError(f"relax_per_step must be in [0, 1], got {relax_per_step!r}")
        self.patience = check_patience(patience)
        self.safe_level = float(safe_level)
        self.relax_per_step = float(relax_per_step)
        self.min_level = float(min_level)
        self.world_frame = self.motion.action_frame == "world"
        self.needs_geofence = self.world_frame
        """World-frame moves need the heading, read from ``observation["geofence"]``."""

    @classmethod
    def from_config(cls, config: EnvConfig, seed: int | None = None) -> ExplicitLSDAgent:
        return cls(camera=config.camera, motion=config.motion, seed=seed)

    def safe_map(self, observation) -> np.ndarray:
        """The map the planner reads, ``(N, H, W)`` (or coarser) in [0, 1]: the observed
        ground-truth safe mask."""
        if "safe_mask" not in observation:
            raise ValueError(
                "explicit-lsd needs observation['safe_mask']: build the env with "
                "observe_safe_mask=True"
            )
        return np.asarray(observation["safe_mask"])

    def _plan(self, safe, observation, n, level):
        """``(bx, by, z, pixel, seen, central)`` per frame: the target's body-frame offset in
        metres (x image right, y image up), the altitude, metres per pixel, whether any
        pixel of ``safe`` reaches ``level`` (a scalar or one per frame), and whether the
        target lies in the central half of the view."""
        h, w = safe.shape[-2:]
        z = np.asarray(observation["altitude"], dtype=np.float64).reshape(n)
        level = np.broadcast_to(np.asarray(level, dtype=np.float64), (n,))
        row, col = landing_target(safe >= level[:, None, None])
        seen = row >= 0
        pixel = 2.0 * z * self.camera.half_tan / w  # metres per pixel at altitude z
        bx = np.where(seen, (col + 0.5 - w / 2.0) * pixel, 0.0)  # body x: image right
        by = np.where(seen, (h / 2.0 - (row + 0.5)) * pixel, 0.0)  # body y: image up
        central = np.hypot(bx, by) <= 0.5 * z * self.camera.half_tan
        return bx, by, z, pixel, seen, central

    def plan_actions(self, observation, n, safe, level):
        """``(actions, seen)`` of a batched observation planned on the map ``safe`` at
        ``level`` (a scalar or one per MAV): the lattice actions, and whether each view shows
        ground at its level."""
        bx, by, z, pixel, seen, central = self._plan(safe, observation, n, level)
        mx, my = self._in_action_frame(observation, bx, by)
        # Offsets under half a step, or under one pixel (the target's resolution), are reached.
        dead = np.maximum(self.motion.step / 2.0, pixel)
        dx = np.where(np.abs(mx) > dead, np.sign(mx), 0).astype(np.int64)
        dy = np.where(np.abs(my) > dead, np.sign(my), 0).astype(np.int64)
        can_climb = z + self.motion.step < self.motion.top
        dz = np.where(seen, np.where(central, -1, 0), np.where(can_climb, 1, 0)).astype(np.int64)
        return 9 * (dx + 1) + 3 * (dy + 1) + (dz + 1), seen

    def act(self, observation, n):
        return self.plan_actions(observation, n, self.safe_map(observation), self.safe_level)[0]

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        """SB3's ``predict``. ``state`` is ``(N, 2)``: each MAV's steps without descending so
        far and its current safe level (None: a fresh episode for all)."""
        if self.patience is None or self.continuous:
            return super().predict(observation, state, episode_start, deterministic)
        observation, n, batched = self._batched(observation)
        waited = np.zeros(n)
        level = np.full(n, self.safe_level)
        if state is not None:
            waited[:], level[:] = np.asarray(state, dtype=np.float64).reshape(n, 2).T
        if episode_start is not None:
            fresh = np.asarray(episode_start, dtype=bool).reshape(n)
            waited[fresh], level[fresh] = 0.0, self.safe_level
        safe = self.safe_map(observation)
        actions, seen = self.plan_actions(observation, n, safe, level)
        actions, committed, waited = bound_patience(actions, waited, self.patience)
        lowered = np.maximum(self.min_level, level - self.relax_per_step)
        level = np.where(committed & ~seen, lowered, level)
        return self._returned(actions, n, batched), np.stack([waited, level], axis=1)

    def _in_action_frame(self, observation, bx: np.ndarray, by: np.ndarray):
        """Body-frame offsets ``(N,)`` in the action frame: as they are for body-frame moves,
        turned by the heading (``geofence``'s cos yaw, sin yaw) into the world frame."""
        if not self.world_frame:
            return bx, by
        if "geofence" not in observation:
            raise ValueError(
                "explicit-lsd under motion.action_frame='world' needs its heading, "
                "observation['geofence']: set task.observe_geofence=True"
            )
        fence = np.asarray(observation["geofence"], dtype=np.float64).reshape(len(bx), 4)
        c, s = fence[:, 2], fence[:, 3]
        return c * bx - s * by, s * bx + c * by


class ContinuousExplicitLSDAgent(ExplicitLSDAgent):
    """explicit-lsd in the continuous task: the same target (:meth:`ExplicitLSDAgent._plan`),
    flown to by a velocity controller.

    Horizontal set-point ``position_gain`` x the target's body-frame offset, its norm capped
    at the horizontal speed limit, and at ``flare_horizontal_speed`` below the flare altitude
    (so the touchdown stays under the sideways limit); the descent of JustLand with its flare
    while the target lies in the central half of the view, else hold altitude; a view with
    no safe pixel makes it climb at full speed, up to the ceiling. No yaw. Its patience is
    not bounded: it plans each step on that step's view alone.
    """

    continuous = True

    def __init__(
        self,
        camera: CameraConfig | None = None,
        motion: MotionConfig | None = None,
        dynamics: DynamicsConfig | None = None,
        flare: FlareConfig | None = None,
        safe_level: float = 0.5,
        seed: int | None = None,
    ):
        super().__init__(camera, motion, safe_level, seed)
        self.dynamics = dynamics or DynamicsConfig()
        self.flare = flare or FlareConfig()
        self.world_frame = False  # set-points are body-frame: no heading needed
        self.needs_geofence = False

    @classmethod
    def from_config(cls, config: EnvConfig, seed: int | None = None) -> ContinuousExplicitLSDAgent:
        return cls(camera=config.camera, motion=config.motion, dynamics=config.dynamics, seed=seed)

    def plan_actions(self, observation, n, safe, level):
        bx, by, z, _, seen, central = self._plan(safe, observation, n, level)
        dyn, flare = self.dynamics, self.flare
        vx, vy = flare.position_gain * bx, flare.position_gain * by
        cap = np.where(z > flare.flare_altitude, dyn.max_horizontal_speed,
                       flare.flare_horizontal_speed)  # fmt: skip
        scale = np.minimum(1.0, cap / np.maximum(np.hypot(vx, vy), 1e-12))
        climb = np.where(z + dyn.max_vertical_speed * dyn.period < self.motion.top, 1.0, 0.0)
        descend = np.where(central, flare_descent(z, dyn, flare), 0.0)
        actions = np.zeros((n, ACTION_DIM))
        actions[:, 0] = vx * scale / dyn.max_horizontal_speed
        actions[:, 1] = vy * scale / dyn.max_horizontal_speed
        actions[:, 2] = np.where(seen, descend, climb)
        return actions, seen
