"""The batched landing task over any backend: the one implementation behind every env.

:class:`LandingCore` holds the episode state of ``N`` MAVs (step counts, early-termination
triggers, the last observation) and turns lattice actions into observations, the thesis's
reward terms and outcomes. :class:`~safeland.envs.LandingEnv` is this core with N = 1 and
:class:`~safeland.envs.LandingVectorEnv` with N > 1.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from safeland.backends.base import Backend
from safeland.backends.builtin import BuiltinBackend
from safeland.config import ConfigError, EnvConfig
from safeland.sim.camera import clear_beyond_walls, landable_fraction
from safeland.sim.dynamics import ACTION_DIM, integrate_period, velocity_setpoints
from safeland.sim.motion import (
    NUM_ACTIONS,
    STATIONARY_ACTION,
    flight_area,
    geofence_position,
    lattice_delta,
    sample_reset_pose,
)
from safeland.sim.randomization import (
    counter_normals,
    randomize_images,
    sample_episode_randomization,
    sample_episode_tone,
    tone_images,
)
from safeland.sim.rewards import continuous_terms, reward_terms
from safeland.sim.scene import Scene
from safeland.sim.scenes.make import make_scenes
from safeland.sim.task import (
    OUTCOME_NAMES,
    TERMINAL_OUTCOMES,
    TOUCHDOWN_OUTCOMES,
    Outcome,
    classify_outcome,
    touchdown_too_fast,
)
from safeland.sim.wind import gust_std, ou_decay, ou_step, sample_episode_wind

__all__ = [
    "LandingCore",
    "build_core",
    "check_render_mode",
    "make_backend",
    "resolve_config",
    "STEP_INFO_KEYS",
    "CONTINUOUS_INFO_KEYS",
    "VERTICAL_SPEED_BOUND",
]

STEP_INFO_KEYS = (
    "reward_fov",
    "reward_height",
    "reward_step",
    "reward_landed",
    "landable_fraction",
    "position",
    "yaw",
    "steps",
    "outcome",
    "is_success",
    "scene",
)
"""Keys every step's ``info`` carries (arrays in the vector env)."""

CONTINUOUS_INFO_KEYS = ("reward_touchdown", "reward_smoothness", "velocity", "wind")
"""Keys a continuous-task step's ``info`` carries besides :data:`STEP_INFO_KEYS`: the two
terms of :func:`~safeland.sim.rewards.continuous_terms`, the velocity ``(3,)`` m/s after the
step and the wind ``(3,)`` m/s it flew in (world frame, z up)."""

VERTICAL_SPEED_BOUND = 2.0
"""The ``vertical_speed`` observation is clipped to this many times
``DynamicsConfig.max_vertical_speed`` (gusts and drag may push past the set-point limit)."""

_TERMINAL_CODES = np.array([int(o) for o in TERMINAL_OUTCOMES])
_TOUCHDOWN_CODES = np.array([int(o) for o in TOUCHDOWN_OUTCOMES])


def resolve_config(
    config: EnvConfig | None = None,
    reward: Any = None,
    **overrides: Any,
) -> EnvConfig:
    """An :class:`EnvConfig` from a base config, a reward preset name and ``section__field``
    overrides (e.g. ``camera__width=32``, ``motion__action_frame="world"``)."""
    cfg = config if config is not None else EnvConfig()
    if not isinstance(cfg, EnvConfig):
        raise ConfigError(f"config must be an EnvConfig, got {type(cfg).__name__}")
    if reward is not None:
        overrides["reward"] = reward
    return cfg.replace(**overrides) if overrides else cfg


def make_backend(
    backend: str | Backend,
    config: EnvConfig,
    num_envs: int,
    scene: Scene | Sequence[Scene] | None = None,
    **backend_kwargs: Any,
) -> Backend:
    """The backend named ``backend`` (or ``backend`` itself if it is one) for ``num_envs``.

    The builtin backend flies over ``scene`` (one scene or a sequence, each episode drawing
    one), by default the scene or scene set ``config.scene`` names."""
    if isinstance(backend, Backend):
        if backend.num_envs != num_envs:
            raise ConfigError(
                f"backend.num_envs must equal num_envs={num_envs}, got {backend.num_envs}"
            )
        return backend
    if backend == "builtin":
        if backend_kwargs:
            raise ConfigError(
                f"the builtin backend takes no backend options, got {sorted(backend_kwargs)}"
            )
        scenes = make_scenes(config.scene) if scene is None else scene
        return BuiltinBackend(scenes, config.camera, config.motion, num_envs)
    from safeland.backends import registry

    return registry.create(backend, config, num_envs, **backend_kwargs)


def check_render_mode(render_mode: str | None, metadata: dict[str, Any]) -> str | None:
    """``render_mode`` if it is None or one of ``metadata["render_modes"]``, else ValueError."""
    modes = metadata["render_modes"]
    if render_mode not in (None, *modes):
        raise ValueError(f"render_mode must be None or one of {modes}, got {render_mode!r}")
    return render_mode


def build_core(
    num_envs: int,
    config: EnvConfig | None = None,
    *,
    reward: Any = None,
    backend: str | Backend = "builtin",
    scene: Scene | Sequence[Scene] | None = None,
    backend_kwargs: dict[str, Any] | None = None,
    observe_safe_mask: bool = False,
    action_space: str | None = None,
    **overrides: Any,
) -> LandingCore:
    """The core behind :class:`LandingEnv` (N = 1) and :class:`LandingVectorEnv` (N > 1),
    from the keyword arguments both take (see :class:`~safeland.envs.LandingEnv`).

    Checks ``num_envs``, resolves the config (:func:`resolve_config`; ``action_space`` is
    ``motion__action_space``) and builds the backend (:func:`make_backend`).
    """
    if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
        raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
    if action_space is not None:
        overrides["motion__action_space"] = action_space
    cfg = resolve_config(config, reward, **overrides)
    cfg.camera.check_batch(int(num_envs))  # before any buffer is allocated
    engine = make_backend(backend, cfg, int(num_envs), scene=scene, **(backend_kwargs or {}))
    return LandingCore(cfg, engine, observe_safe_mask)


class LandingCore:
    """Episode logic of ``num_envs`` landings, stepped together.

    Observations are written into preallocated buffers ``image`` ``(N, 3, H, W)`` uint8 and
    ``altitude`` ``(N, 1)`` float32. With ``config.task.observe_geofence`` they also hold
    ``geofence`` ``(N, 4)`` float32: x and y normalised to the flight area's walls (-1 at the
    low wall, +1 at the high one) and the heading as cos(yaw), sin(yaw), what a MAV with GPS,
    a compass and a geofence knows. With ``observe_safe_mask`` the observation also holds
    ``safe_mask`` ``(N, H, W)`` float32, the ground-truth safe fraction of each pixel (what
    the thesis reads from Unreal's object mask): privileged input for explicit baselines such
    as ``explicit-lsd``, never for the learning agent.

    Each env flies inside its flight area :attr:`walls` (its scene's own walls, or the motion
    config's x and y ranges). Ground beyond the walls cannot be reached, so whatever the
    backend and the scene, pixels showing it count as unsafe: in l, at touchdown and in
    ``safe_mask``.

    A backend with several scenes (``num_scenes > 1``, e.g. a scene set) gets a scene drawn
    for each env at each reset from that env's generator, before its pose. With domain
    randomisation on (``config.randomize``) each episode also draws its exposure, colour and
    blur after the pose, and every rendered image is randomised before it is observed.

    In the continuous task (``config.motion.action_space == "continuous"``) the core also
    holds each MAV's velocity ``(N, 3)`` and yaw rate ``(N,)`` (zero at reset), its last
    action, and with wind on its steady wind and gusts, drawn at reset after the pose and
    the randomisation from the env's generator; with ``task.observe_vertical_speed`` the
    observation holds ``vertical_speed`` ``(N, 1)`` float32 m/s.
    """

    def __init__(self, config: EnvConfig, backend: Backend, observe_safe_mask: bool = False):
        self.config = config
        self.observe_safe_mask = bool(observe_safe_mask)
        self.backend = backend
        self.num_envs = backend.num_envs
        n, cam = self.num_envs, config.camera
        self.image = np.zeros((n, 3, cam.height, cam.width), dtype=np.uint8)
        self.altitude = np.zeros((n, 1), dtype=np.float32)
        self.landable = np.zeros(n, dtype=np.float64)
        self.steps = np.zeros(n, dtype=np.int64)
        self.triggers = np.zeros(n, dtype=np.int64)
        self.safe_view = np.zeros((n, cam.height, cam.width), dtype=np.float32)
        self.num_scenes = backend.num_scenes
        names = backend.scene_names()
        self._scene_list = (
            tuple(names) if names is not None else (config.scene.name,) * self.num_scenes
        )
        """Name of each of the backend's scenes (an engine's after ``config.scene.name``)."""
        self._names = [self._scene_list[0]] * n
        self.geofence = np.zeros((n, 4), dtype=np.float32)
        self.walls = np.tile(flight_area(config.motion), (n, 1))
        """Flight area ``(x_min, x_max, y_min, y_max)`` of each env's scene, ``(N, 4)``."""
        self._refresh_walls()
        self.scene_name = np.array(self._names, dtype=str)
        """Name of each env's current scene, ``(N,)`` str."""
        self._randomize = config.randomize if config.randomize.enabled else None
        if self._randomize is not None:
            self._gain = np.ones((n, 3), dtype=np.float32)
            self._blur = np.zeros(n, dtype=np.float64)
            self._noise_key = np.zeros(n, dtype=np.uint64)
            self._tone = np.ones((n, 3), dtype=np.float64)
        self.continuous = config.continuous
        """Whether actions are continuous set-points (else lattice moves)."""
        self.velocity = np.zeros((n, 3))
        """World-frame velocity of each MAV, m/s (continuous task; zero for lattice moves)."""
        self.yaw_rate = np.zeros(n)
        self.last_action = np.zeros((n, ACTION_DIM))
        self.wind = np.zeros((n, 3))
        """Wind each MAV flew in during the last step (or at reset), m/s."""
        self.vertical_speed = np.zeros((n, 1), dtype=np.float32)
        self._wind = config.wind if (self.continuous and config.wind.enabled) else None
        if self._wind is not None:
            self._steady = np.zeros((n, 3))
            self._gust = np.zeros((n, 3))
            self._gust_key = np.zeros(n, dtype=np.uint64)
            self._gust_std = gust_std(self._wind)
            self._gust_decay = ou_decay(config.dynamics.period, self._wind.gust_time_constant)

    def _refresh_walls(self) -> None:
        walls = self.backend.walls()
        if walls is not None:
            self.walls[:] = walls

    def _scene_position(self, value: Any) -> int:
        """Position in the backend's scenes of a ``scene`` reset option (index or name)."""
        if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
            if not 0 <= int(value) < self.num_scenes:
                raise ConfigError(
                    f"options['scene'] must be in [0, {self.num_scenes}) or a scene name, "
                    f"got {value!r}"
                )
            return int(value)
        names = self._scene_list
        try:
            return names.index(str(value))
        except ValueError:
            shown = list(names[:5]) + (["..."] if len(names) > 5 else [])
            raise ConfigError(
                f"options['scene'] must name one of this env's {self.num_scenes} scenes "
                f"({', '.join(shown)}), got {value!r}"
            ) from None

    # -- observation -------------------------------------------------------------------
    def _observe(self, index: np.ndarray | None = None) -> None:
        image, safe = self.backend.render(index)
        position, yaw = self.backend.poses()
        sel = slice(None) if index is None else index
        if self._randomize is not None:
            image = randomize_images(
                image, self._gain[sel], self._blur[sel], self._randomize.noise,
                self._noise_key[sel], self.steps[sel],
            )  # fmt: skip
            if self._randomize.tone_enabled:
                image = tone_images(image, self._tone[sel])
        self.image[sel] = image
        walls = self.walls[sel]
        rows = self.safe_view if index is None else np.empty_like(safe, dtype=np.float32)
        rows[...] = safe
        clear_beyond_walls(rows, position[sel], yaw[sel], self.config.camera, walls)
        if index is not None:
            self.safe_view[index] = rows
        self.landable[sel] = landable_fraction(rows)
        self.altitude[sel, 0] = position[sel, 2]
        if self.config.task.observe_vertical_speed:
            bound = VERTICAL_SPEED_BOUND * self.config.dynamics.max_vertical_speed
            self.vertical_speed[sel, 0] = np.clip(self.velocity[sel, 2], -bound, bound)
        if self.config.task.observe_geofence:
            self.geofence[sel, :2] = np.clip(geofence_position(position[sel], walls), -1.0, 1.0)
            self.geofence[sel, 2] = np.cos(yaw[sel])
            self.geofence[sel, 3] = np.sin(yaw[sel])

    def observation(self, index: int | slice | None = None) -> dict[str, np.ndarray]:
        """A copy of the observation of env ``index`` (default all envs, batched)."""
        sel = slice(None) if index is None else index
        obs = {"image": self.image[sel].copy(), "altitude": self.altitude[sel].copy()}
        if self.config.task.observe_geofence:
            obs["geofence"] = self.geofence[sel].copy()
        if self.config.task.observe_vertical_speed:
            obs["vertical_speed"] = self.vertical_speed[sel].copy()
        if self.observe_safe_mask:
            obs["safe_mask"] = self.safe_view[sel].copy()
        return obs

    # -- reset -------------------------------------------------------------------------
    def reset(
        self,
        index: np.ndarray,
        rngs: list[np.random.Generator],
        poses: list[tuple[float, float, float, float] | None] | None = None,
        scenes: list[int | str | None] | None = None,
    ) -> None:
        """Start new episodes in envs ``index``, drawing each scene (with several) and then
        the pose inside that scene's walls from ``rngs[i]``.

        ``poses[j]``, when given, fixes env ``index[j]``'s start as ``(x, y, z, yaw)``;
        ``scenes[j]`` its scene, by position in the backend's scenes or by name.
        """
        index = np.asarray(index, dtype=np.int64)
        if index.size == 0:
            return
        self._reset_scenes(index, rngs, scenes)
        position = np.empty((index.size, 3))
        yaw = np.empty(index.size)
        for j, i in enumerate(index):
            fixed = poses[j] if poses is not None else None
            if fixed is None:
                position[j], yaw[j] = sample_reset_pose(rngs[i], self.config.motion, self.walls[i])
            else:
                position[j], yaw[j] = self._check_pose(fixed, self.walls[i])
            if self._randomize is not None:
                self._gain[i], self._blur[i], self._noise_key[i] = sample_episode_randomization(
                    rngs[i], self._randomize
                )
                self._tone[i] = sample_episode_tone(rngs[i], self._randomize)
            if self._wind is not None:
                self._steady[i], self._gust_key[i] = sample_episode_wind(rngs[i], self._wind)
        self.backend.set_poses(index, position, yaw)
        self.steps[index] = 0
        self.triggers[index] = 0
        self.velocity[index] = 0.0
        self.yaw_rate[index] = 0.0
        self.last_action[index] = 0.0
        if self._wind is not None:  # the stationary gust state, normals of step 0
            normals = counter_normals(self._gust_key[index], np.zeros(index.size, np.int64), 3)
            self._gust[index] = self._gust_std * normals
            self.wind[index] = self._steady[index] + self._gust[index]
        self._observe(None if index.size == self.num_envs else index)

    def _reset_scenes(
        self, index: np.ndarray, rngs: list[np.random.Generator], scenes: list | None
    ) -> None:
        """Put envs ``index`` over their next scenes (drawn from ``rngs[i]`` with several,
        or ``scenes[j]``) and take those scenes' walls."""
        many = self.num_scenes > 1
        choice = np.zeros(index.size, dtype=np.int64)
        for j, i in enumerate(index):
            wanted = scenes[j] if scenes is not None else None
            if wanted is not None:
                choice[j] = self._scene_position(wanted)
            elif many:
                choice[j] = rngs[i].integers(self.num_scenes)
        if many:
            self.backend.set_scenes(index, choice)
            for i, k in zip(index, choice, strict=True):
                self._names[i] = self._scene_list[int(k)]
            self.scene_name = np.array(self._names, dtype=str)
            self._refresh_walls()

    def _check_pose(self, pose: Any, walls: np.ndarray) -> tuple[np.ndarray, float]:
        m = self.config.motion
        x0, x1, y0, y1 = (float(v) for v in walls)
        try:
            x, y, z, yaw = (float(v) for v in pose)
        except (TypeError, ValueError):
            raise ConfigError(f"options['pose'] must be (x, y, z, yaw), got {pose!r}") from None
        if not (x0 <= x <= x1 and y0 <= y <= y1 and 0.0 < z <= m.top):
            raise ConfigError(
                f"options['pose'] must lie in the flyable volume x in {(x0, x1)}, y in "
                f"{(y0, y1)}, z in (0, {m.top}], got {pose!r}"
            )
        return np.array([x, y, z]), yaw

    # -- step --------------------------------------------------------------------------
    def check_actions(self, actions: Any) -> np.ndarray:
        """Actions as an ``(N,)`` int64 array (lattice) or an ``(N, 4)`` float64 array in
        ``[-1, 1]`` (continuous); raises ValueError naming the allowed range."""
        if self.continuous:
            return self._check_continuous(actions)
        a = np.asarray(actions)
        if a.shape not in ((self.num_envs,), ()) or (a.shape == () and self.num_envs != 1):
            raise ValueError(
                f"action must have shape ({self.num_envs},) of integers in [0, {NUM_ACTIONS}), "
                f"got shape {a.shape}"
            )
        if not np.issubdtype(a.dtype, np.integer):
            floating = np.issubdtype(a.dtype, np.floating)
            whole = floating and np.all((a >= 0) & (a < NUM_ACTIONS) & (a == np.round(a)))
            if whole:  # NaN and out-of-range floats fail here, before any cast
                a = a.astype(np.int64)
            else:
                raise ValueError(
                    f"action must be an integer in [0, {NUM_ACTIONS}), got {actions!r}"
                )
        a = a.reshape(self.num_envs).astype(np.int64)
        if np.any((a < 0) | (a >= NUM_ACTIONS)):
            raise ValueError(f"action must be an integer in [0, {NUM_ACTIONS}), got {actions!r}")
        return a

    def _check_continuous(self, actions: Any) -> np.ndarray:
        n, shape = self.num_envs, (self.num_envs, ACTION_DIM)
        allowed = f"finite numbers in [-1, 1] of shape {shape}"
        try:
            a = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"action must be {allowed}, got {actions!r}") from None
        if a.shape not in (shape, (ACTION_DIM,)) or (a.ndim == 1 and n != 1):
            raise ValueError(f"action must be {allowed}, got shape {a.shape}")
        if not np.all(np.isfinite(a) & (np.abs(a) <= 1.0)):
            raise ValueError(f"action must be {allowed}, got {actions!r}")
        return a.reshape(shape)

    def _fly(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One control period of continuous set-points: wind, dynamics, the backend's move.
        Returns ``(collided, trigger)``, each ``(N,)`` bool."""
        dyn = self.config.dynamics
        _, yaw = self.backend.poses()
        v_set, rate_set = velocity_setpoints(actions, yaw, dyn)
        if self._wind is not None:
            normals = counter_normals(self._gust_key, self.steps + 1, 3)
            self._gust = ou_step(self._gust, normals, self._gust_decay, self._gust_std)
            self.wind[:] = self._steady + self._gust
        delta, self.velocity, self.yaw_rate, dyaw = integrate_period(
            self.velocity, self.yaw_rate, v_set, rate_set, self.wind, dyn
        )
        setpoint = np.empty_like(actions)
        setpoint[:, :2] = actions[:, :2] * dyn.max_horizontal_speed
        setpoint[:, 2] = v_set[:, 2]
        setpoint[:, 3] = rate_set
        new_yaw = np.mod(yaw + dyaw, 2.0 * np.pi)
        wind = self.wind.copy() if self._wind is not None else None
        collided = self.backend.fly(delta, new_yaw, setpoint, dyn.period, wind)
        measured = self.backend.velocities()
        if measured is not None:  # an engine's controller flew the set-point
            self.velocity = np.array(measured, dtype=np.float64)
        trigger = np.all(np.abs(actions) < dyn.stationary_threshold, axis=1)
        return collided, trigger

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
        """Advance every env one lattice move, or one control period of continuous set-points.

        Returns ``reward`` ``(N,)``, ``terminated`` ``(N,)``, ``truncated`` ``(N,)`` and the
        step ``info`` as a dict of ``(N, ...)`` arrays with :data:`STEP_INFO_KEYS` (and
        :data:`CONTINUOUS_INFO_KEYS` in the continuous task).
        """
        cfg = self.config
        if self.continuous:
            collided, trigger = self._fly(actions)
        else:
            position, yaw = self.backend.poses()
            delta = lattice_delta(actions, yaw, cfg.motion.step, cfg.motion.action_frame)
            collided = self.backend.move(delta)
            trigger = actions == STATIONARY_ACTION
        self.steps += 1
        self.triggers += trigger
        self._observe()
        position, yaw = self.backend.poses()
        z = position[:, 2]
        too_fast = touchdown_too_fast(self.velocity, cfg.task) if self.continuous else None
        outcome = classify_outcome(
            z, collided, self.landable, self.steps, self.triggers, cfg.task, too_fast
        )
        both = collided if cfg.task.touchdown_over_collision else None
        terms = reward_terms(self.landable, z, self.steps, outcome, cfg.reward, both)
        terminated = np.isin(outcome, _TERMINAL_CODES)
        truncated = outcome == Outcome.TIMEOUT
        info = {
            "reward_fov": terms["reward_fov"],
            "reward_height": terms["reward_height"],
            "reward_step": terms["reward_step"],
            "reward_landed": terms["reward_landed"],
            "landable_fraction": self.landable.copy(),
            "position": position.copy(),
            "yaw": yaw.copy(),
            "steps": self.steps.copy(),
            "outcome": OUTCOME_NAMES[outcome],
            "is_success": outcome == Outcome.SUCCESS,
            "scene": self.scene_name.copy(),
        }
        reward = terms["reward"]
        if self.continuous:
            touchdown = np.isin(outcome, _TOUCHDOWN_CODES)
            extra = continuous_terms(
                self.velocity, touchdown, actions, self.last_action, cfg.reward, cfg.task
            )
            self.last_action[:] = actions
            reward = reward + extra["reward_touchdown"] + extra["reward_smoothness"]
            info.update(extra, velocity=self.velocity.copy(), wind=self.wind.copy())
        return reward, terminated, truncated, info
