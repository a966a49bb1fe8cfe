"""Every default of safeland, in one place.

Configs are frozen dataclasses with a docstring comment per field. Each validates itself in
``__post_init__`` and raises :class:`ConfigError`, naming the field and what is allowed.
The ``checkerboard`` defaults are the values fixed by the thesis's public code
(``nanaimi/LSD_RL``, package ``real_lsd``; Unreal centimetres converted to metres), see
``SPEC.md`` "What the thesis's own code fixes".

This module imports nothing else of safeland.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "ConfigError",
    "require",
    "SceneConfig",
    "CameraConfig",
    "MotionConfig",
    "TaskConfig",
    "RewardConfig",
    "EnvConfig",
    "REWARD_PRESETS",
    "reward_preset",
    "ACTION_FRAMES",
    "EvaluationConfig",
    "RandomizationConfig",
    "value_like",
    "parse_env_overrides",
    "TEST_ACTIONS",
    "Protocol",
    "PROTOCOLS",
    "protocol",
]


class ConfigError(ValueError):
    """A configuration value is out of its allowed range; the message names the field."""


def require(ok: bool, field_name: str, allowed: str, value: Any) -> None:
    """Unless ``ok``, raise :class:`ConfigError` ``"<field_name> must be <allowed>, got
    <value!r>"``: the check every config and options dataclass validates its fields with."""
    if not ok:
        raise ConfigError(f"{field_name} must be {allowed}, got {value!r}")


_require = require


def value_like(sample: Any, text: str, label: str) -> Any:
    """``text`` (from a command line) as a value of ``sample``'s type, for field ``label``.

    bool: ``true``/``false``; int (``1_000`` allowed); float; tuple: comma-separated items of
    its first item's type; None (an unset optional path): the text, or None for ``none``;
    anything else: the text. A value that does not parse raises :class:`ConfigError` naming
    ``label`` and the expected form.
    """
    text = text.strip()
    if isinstance(sample, tuple):
        item = sample[0] if sample else 0.0
        parts = [t for t in text.split(",") if t.strip()]
        try:
            return tuple(value_like(item, t, label) for t in parts)
        except ConfigError:
            kind = "integers" if isinstance(item, int) else "numbers"
            raise ConfigError(
                f"{label} must be a comma-separated list of {kind}, got {text!r}"
            ) from None
    try:
        if isinstance(sample, bool):
            if text.lower() not in ("true", "false"):
                raise ValueError(text)
            return text.lower() == "true"
        if isinstance(sample, int):
            return int(text.replace("_", ""))
        if isinstance(sample, float):
            return float(text.replace("_", ""))
    except ValueError:
        raise ConfigError(f"{label} must be {type(sample).__name__}, got {text!r}") from None
    if sample is None and text.lower() == "none":
        return None
    return text


def parse_env_overrides(items: list[str] | tuple[str, ...], base: EnvConfig | None = None) -> dict:
    """``["section__field=VALUE", ...]`` (the CLI's ``--env``) -> keyword arguments of
    :meth:`EnvConfig.replace`, each value converted to the type the field has in ``base``
    (default ``EnvConfig()``), e.g. ``scene__cache_size=512`` or ``randomize__noise=4``.

    A malformed item, an unknown section or field, or a value of the wrong type raises
    :class:`ConfigError` naming it and what is allowed.
    """
    base = base if base is not None else EnvConfig()
    sections = [f.name for f in dataclasses.fields(EnvConfig)]
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        section, _, name = key.partition("__")
        if not sep or not name or not text.strip():
            raise ConfigError(f"--env takes SECTION__FIELD=VALUE (e.g. scene__cache_size=512), "
                              f"got {item!r}")  # fmt: skip
        if section not in sections:
            raise ConfigError(f"--env section must be one of {sections}, got {section!r}")
        sub = getattr(base, section)
        valid = sorted(f.name for f in dataclasses.fields(sub))
        if name not in valid:
            raise ConfigError(f"--env: {type(sub).__name__} has no field {name!r}; fields are "
                              f"{valid}")  # fmt: skip
        out[key] = value_like(getattr(sub, name), text, f"--env {key}")
    return out


ACTION_FRAMES = ("body", "world")


@dataclass(frozen=True)
class SceneConfig:
    """The ground the MAV flies over.

    ``name`` picks it: ``checkerboard`` (thesis 3.3, the default), a procedural family and
    seed such as ``urban:17``, a scene set such as ``urban:0-99,meadow:0-49`` (each episode
    draws one of them), ``file`` (an orthophoto named by the ``image`` fields below), or the
    path of a JSON/YAML file holding those fields (``*.json``, ``*.yaml``, ``*.yml``).

    The checkerboard is a board of ``cells`` x ``cells`` square cells of ``cell_size``
    metres, centred on the origin, green cells safe and red cells unsafe. Outside the board
    lies unsafe grey ground up to ``margin`` metres, so that a camera at the ceiling sees
    defined ground everywhere.
    """

    name: str = "checkerboard"
    """Scene name; ``checkerboard`` is the thesis's scene, see the class docstring."""
    cells: int = 6
    """Cells per side of the board."""
    cell_size: float = 5.0
    """Side of one cell in metres (6 x 5 m covers the 30 m x 30 m reset area)."""
    texels_per_metre: float = 20.0
    """Texture resolution of the finest mip level (20 -> 5 cm texels)."""
    margin: float = 5.0
    """Width in metres of unsafe grey ground drawn around the board; beyond it the camera
    sees the texture's edge repeated, i.e. more of the same grey."""
    safe_first: bool = True
    """Whether the cell at the board's lower-left corner (min x, min y) is safe (green)."""
    size: float = 40.0
    """Side in metres of a procedural family's square ground, centred on the origin (40 m:
    the 30 m reset area with 5 m on every side, as the checkerboard's margin frames it)."""
    fence: float | None = 15.0
    """Half-width in metres of a procedural scene's flyable area (match ``MotionConfig``'s
    walls): ground beyond it is fenced off, drawn dimmed behind a fence line and unsafe, as the
    checkerboard's grey margin is; None leaves the whole ground as generated."""
    footprint: float = 1.0
    """Side in metres of the touchdown footprint over which a family's elevation criterion
    (Forster et al., thesis 1.2) averages slope and roughness (the image spans 1.2 m at the
    0.6 m touchdown height with a 90 degree FOV)."""
    max_slope_deg: float = 15.0
    """Steepest mean slope within the footprint that is still safe ground, degrees."""
    max_roughness: float = 0.05
    """Largest standard deviation of the height within the footprint that is safe, metres."""
    image: str | None = None
    """``file`` scenes: the orthophoto (PNG, JPEG or TIFF), row 0 the northern edge."""
    safe_mask: str | None = None
    """``file`` scenes: a mask image of the orthophoto's size, non-zero where safe."""
    labels: str | None = None
    """``file`` scenes: a label image of the orthophoto's size (instead of ``safe_mask``);
    its values are class ids mapped to safe/unsafe by ``classes``."""
    classes: str | None = None
    """``file`` scenes: JSON or YAML file mapping each class id of ``labels`` to whether it is
    safe, e.g. ``{"0": false, "1": true}`` or ``{"grass": {"id": 1, "safe": true}}``."""
    metres: tuple[float, float] | None = None
    """``file`` scenes: ground size (width, height) in metres the orthophoto covers, centred
    on the origin."""
    cache_size: int = 256
    """Scene sets: how many generated scenes are kept in memory (about 6 MB each at 40 m and
    20 texels per metre); the others are regenerated when drawn again."""

    def __post_init__(self) -> None:
        _require(
            isinstance(self.name, str) and self.name.strip() != "",
            "SceneConfig.name",
            "a non-empty string",
            self.name,
        )
        _require(self.size > 0, "SceneConfig.size", "> 0 metres", self.size)
        _require(self.footprint > 0, "SceneConfig.footprint", "> 0 metres", self.footprint)
        _require(
            self.fence is None or self.fence > 0, "SceneConfig.fence", "None or > 0 m", self.fence
        )
        _require(
            0 < self.max_slope_deg < 90,
            "SceneConfig.max_slope_deg",
            "in (0, 90) degrees",
            self.max_slope_deg,
        )
        _require(self.max_roughness > 0, "SceneConfig.max_roughness", "> 0 m", self.max_roughness)
        _require(self.cache_size >= 1, "SceneConfig.cache_size", ">= 1", self.cache_size)
        if self.metres is not None:
            m = self.metres
            ok = (
                isinstance(m, (tuple, list))
                and len(m) == 2
                and all(isinstance(v, (int, float)) and v > 0 for v in m)
            )
            _require(ok, "SceneConfig.metres", "(width, height) in metres, both > 0", m)
            object.__setattr__(self, "metres", (float(m[0]), float(m[1])))
        _require(self.cells >= 1, "SceneConfig.cells", "an integer >= 1", self.cells)
        _require(self.cell_size > 0, "SceneConfig.cell_size", "> 0 metres", self.cell_size)
        _require(
            self.texels_per_metre > 0,
            "SceneConfig.texels_per_metre",
            "> 0",
            self.texels_per_metre,
        )
        _require(self.margin >= 0, "SceneConfig.margin", ">= 0 metres", self.margin)


@dataclass(frozen=True)
class CameraConfig:
    """The downward pinhole camera: image plane parallel to the floor, yaw only (thesis 3.4)."""

    fov_deg: float = 90.0
    """Horizontal field of view in degrees, in (0, 180). Unreal's default is 90."""
    width: int = 64
    """Image width in pixels."""
    height: int = 64
    """Image height in pixels. Pixels are square: the vertical FOV follows the aspect ratio."""

    def __post_init__(self) -> None:
        _require(
            0.0 < self.fov_deg < 180.0,
            "CameraConfig.fov_deg",
            "in the open interval (0, 180) degrees",
            self.fov_deg,
        )
        _require(
            isinstance(self.width, int) and self.width >= 1,
            "CameraConfig.width",
            "an integer >= 1 pixels",
            self.width,
        )
        _require(
            isinstance(self.height, int) and self.height >= 1,
            "CameraConfig.height",
            "an integer >= 1 pixels",
            self.height,
        )

    @property
    def half_tan(self) -> float:
        """tan(fov / 2) of the horizontal field of view."""
        return math.tan(math.radians(self.fov_deg) / 2.0)


@dataclass(frozen=True)
class MotionConfig:
    """The 27-action lattice, the flyable volume and the reset distribution (thesis 3.4)."""

    step: float = 0.2
    """Length in metres of one lattice move along each axis (stepscale 20 cm)."""
    action_frame: str = "body"
    """``body``: moves in the camera's frame ("right in the image" is one action);
    ``world``: added to the world position as the thesis's code does."""
    x_range: tuple[float, float] = (-15.0, 15.0)
    """Reset area and walls along x, metres."""
    y_range: tuple[float, float] = (-15.0, 15.0)
    """Reset area and walls along y, metres."""
    z_range: tuple[float, float] = (5.0, 25.0)
    """Reset altitude range, metres."""
    ceiling: float = 25.0
    """Altitude of the invisible ceiling, metres; flying above it is a collision. ``inf``: no
    ceiling, as in the thesis's scene (``real_lsd`` has only walls)."""
    collision_tolerance: float = 0.0
    """A move collides when it ends more than this many metres from its target. 0: any move
    that a wall or the ceiling stops; the thesis's code: 0.1 (``interaction.py`` ``move_3d``:
    ``error < 10`` cm is no collision)."""
    reset_probe: tuple[float, float, float] | None = None
    """World-frame probe move (dx, dy, dz) in metres tried from each drawn start pose: a start
    whose probe collides is drawn again. None: no probe; the thesis's code: (0.4, 0.4, -0.2)
    (``unrealcv_landing_base.py`` ``_reset``: ``move_3d(cam_id, 40, 40, -20)``)."""
    yaw_integer_degrees: bool = True
    """Reset yaw as a uniform integer number of degrees in [0, 360) as the thesis's code does;
    ``False`` draws it uniform in [0, 2 pi)."""

    def __post_init__(self) -> None:
        _require(self.step > 0, "MotionConfig.step", "> 0 metres", self.step)
        _require(
            self.action_frame in ACTION_FRAMES,
            "MotionConfig.action_frame",
            f"one of {ACTION_FRAMES}",
            self.action_frame,
        )
        for name in ("x_range", "y_range", "z_range"):
            lo, hi = getattr(self, name)
            _require(lo < hi, f"MotionConfig.{name}", "(low, high) with low < high", (lo, hi))
        _require(
            self.z_range[0] > 0, "MotionConfig.z_range", "above the floor (low > 0)", self.z_range
        )
        _require(
            self.ceiling >= self.z_range[1],
            "MotionConfig.ceiling",
            f">= the top of z_range ({self.z_range[1]})",
            self.ceiling,
        )
        _require(
            self.collision_tolerance >= 0,
            "MotionConfig.collision_tolerance",
            ">= 0 metres",
            self.collision_tolerance,
        )
        if self.reset_probe is not None:
            probe = self.reset_probe
            ok = isinstance(probe, (tuple, list)) and len(probe) == 3
            _require(ok, "MotionConfig.reset_probe", "None or (dx, dy, dz) in metres", probe)
            object.__setattr__(self, "reset_probe", tuple(float(v) for v in probe))


@dataclass(frozen=True)
class TaskConfig:
    """Episode rules: touchdown, success, time limit, early termination (thesis 5.3)."""

    touchdown_height: float = 0.6
    """Touchdown when the altitude falls below this, metres (z < 60 cm)."""
    success_threshold: float = 0.8
    """Success when the landable fraction l of the image exceeds this at touchdown."""
    max_steps: int = 300
    """Time limit in steps; reaching it truncates the episode."""
    early_termination: bool = False
    """Cut the episode when the stationary action is chosen ``trigger_limit`` times."""
    trigger_limit: int = 3
    """Stationary actions in one episode that end it under early termination."""

    def __post_init__(self) -> None:
        _require(
            self.touchdown_height > 0,
            "TaskConfig.touchdown_height",
            "> 0 metres",
            self.touchdown_height,
        )
        _require(
            0.0 <= self.success_threshold < 1.0,
            "TaskConfig.success_threshold",
            "in [0, 1)",
            self.success_threshold,
        )
        _require(self.max_steps >= 1, "TaskConfig.max_steps", "an integer >= 1", self.max_steps)
        _require(
            self.trigger_limit >= 1,
            "TaskConfig.trigger_limit",
            "an integer >= 1",
            self.trigger_limit,
        )


@dataclass(frozen=True)
class RewardConfig:
    """Coefficients of the thesis's reward, eq. 4.4 / 5.5.

    ``R = c_fov R_FOV(l) - c_height tanh(z / height_scale) + hasLanded + c_step R_Step(s)``
    """

    name: str = "early-termination"
    """Preset name this config came from (informational)."""
    c_fov: float = 100.0
    """Scale of the field-of-view term, eq. 4.1."""
    c_height: float = 300.0
    """Scale of the height penalty, eq. 4.2."""
    c_step: float = 0.0
    """Scale of the step penalty, eq. 4.3 (R_Step(s) = -s)."""
    height_scale: float = 30.0
    """h = z / height_scale; the thesis's code uses 3000 cm."""
    landed_reward: float = 500.0
    """hasLanded at a touchdown with l above the success threshold."""
    unsafe_landing_penalty: float = 500.0
    """Subtracted at a touchdown with l at or below the success threshold."""
    collision_penalty: float = 500.0
    """Subtracted when the MAV hits a wall or the ceiling."""
    timeout_penalty: float = 500.0
    """Subtracted when the time limit ends the episode without success."""
    early_stop_penalty: float = 500.0
    """Subtracted when early termination ends the episode."""
    train_with_early_termination: bool = False
    """Whether the thesis trained this configuration with early termination (thesis 5.3).
    Training switches :attr:`TaskConfig.early_termination` on from it; evaluation turns it
    off unless :attr:`EvaluationConfig.early_termination` keeps it."""

    def __post_init__(self) -> None:
        _require(
            self.height_scale > 0, "RewardConfig.height_scale", "> 0 metres", self.height_scale
        )
        for name in (
            "landed_reward",
            "unsafe_landing_penalty",
            "collision_penalty",
            "timeout_penalty",
            "early_stop_penalty",
        ):
            _require(
                getattr(self, name) >= 0,
                f"RewardConfig.{name}",
                ">= 0 (a magnitude)",
                getattr(self, name),
            )


REWARD_PRESETS: dict[str, RewardConfig] = {
    "fov-height-100-100": RewardConfig(name="fov-height-100-100", c_fov=100.0, c_height=100.0),
    "fov-height-100-300": RewardConfig(name="fov-height-100-300", c_fov=100.0, c_height=300.0),
    "fov-height-step": RewardConfig(
        name="fov-height-step",
        c_fov=100.0,
        c_height=300.0,
        c_step=10.0,
        train_with_early_termination=True,
    ),
    "early-termination": RewardConfig(
        name="early-termination", c_fov=100.0, c_height=300.0, train_with_early_termination=True
    ),
    # The project's reward for the ``fast`` training preset (not in the thesis). Same terms,
    # eq. 4.4, with the per-step shaping scaled down against the terminal reward so that a safe
    # landing is worth more than any way of ending early or hovering. Under the thesis's
    # coefficients a step of hovering low over safe ground pays up to about +119 while the
    # time-limit penalty is 500, so 300 steps of hovering (about +35,000) beat landing, and with
    # early termination ending at once (-500) beats a landing after a long descent, whose
    # height penalties sum to thousands. Here the terminal reward is +-10 and one step of
    # shaping at most 0.024 (FOV) and -0.041 (height at the ceiling): 300 steps of the best
    # hovering sum to about +7, less than the -10 of the time limit it ends in, and any
    # descent's height penalties (> -4) cost less than the gap between landing (+10) and
    # failing (-10). No early termination: the trigger would only be a cheap exit.
    # See safeland.train.incentives for the returns of scripted policies under each preset.
    "fast": RewardConfig(
        name="fast",
        c_fov=0.02,
        c_height=0.06,
        c_step=0.0,
        landed_reward=10.0,
        unsafe_landing_penalty=10.0,
        collision_penalty=10.0,
        timeout_penalty=10.0,
        early_stop_penalty=10.0,
    ),
}
"""The four reward configurations of thesis ch. 5 (SPEC table) and the project's ``fast``
reward, by name."""


def reward_preset(name: str) -> RewardConfig:
    """The reward configuration called ``name``; raises :class:`ConfigError` if unknown."""
    try:
        return REWARD_PRESETS[name]
    except KeyError:
        raise ConfigError(
            f"reward preset must be one of {sorted(REWARD_PRESETS)}, got {name!r}"
        ) from None


@dataclass(frozen=True)
class RandomizationConfig:
    """Domain randomisation of the camera image, all off (0) by default.

    Applied to every rendered frame after rendering, before the agent sees it; the safe mask
    and the landable fraction l are not changed. Exposure, colour and blur are drawn once per
    episode from the env's generator, the noise anew for every frame.
    """

    exposure: float = 0.0
    """Lighting and exposure: each episode scales the image by 2**e, e uniform in
    [-exposure, exposure] stops."""
    colour: float = 0.0
    """Colour shift: each episode scales each channel by a factor uniform in
    [1 - colour, 1 + colour]."""
    noise: float = 0.0
    """Sensor noise: standard deviation, in grey levels of 0..255, of Gaussian noise added to
    each pixel of each frame."""
    blur: float = 0.0
    """Defocus and motion blur: each episode blurs with a Gaussian whose standard deviation
    in pixels is uniform in [0, blur]."""

    def __post_init__(self) -> None:
        for name, hi in (("exposure", 4.0), ("colour", 1.0), ("noise", 128.0), ("blur", 8.0)):
            value = getattr(self, name)
            _require(0.0 <= value <= hi, f"RandomizationConfig.{name}", f"in [0, {hi}]", value)

    @property
    def enabled(self) -> bool:
        """Whether any randomisation is on."""
        return any(v > 0 for v in (self.exposure, self.colour, self.noise, self.blur))


@dataclass(frozen=True)
class EnvConfig:
    """Everything a :class:`~safeland.envs.LandingEnv` needs."""

    scene: SceneConfig = field(default_factory=SceneConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    motion: MotionConfig = field(default_factory=MotionConfig)
    task: TaskConfig = field(default_factory=TaskConfig)
    reward: RewardConfig = field(default_factory=lambda: REWARD_PRESETS["early-termination"])
    randomize: RandomizationConfig = field(default_factory=RandomizationConfig)

    def __post_init__(self) -> None:
        for name, cls in (
            ("scene", SceneConfig),
            ("camera", CameraConfig),
            ("motion", MotionConfig),
            ("task", TaskConfig),
            ("reward", RewardConfig),
            ("randomize", RandomizationConfig),
        ):
            _require(
                isinstance(getattr(self, name), cls),
                f"EnvConfig.{name}",
                f"a {cls.__name__}",
                getattr(self, name),
            )

    def replace(self, **changes: Any) -> EnvConfig:
        """A copy with fields changed; nested fields by ``section__field=value``.

        ``cfg.replace(camera__fov_deg=60, reward="fov-height-100-300")`` changes the camera's
        field of view and swaps the reward preset by name.
        """
        top: dict[str, Any] = {}
        nested: dict[str, dict[str, Any]] = {}
        for key, value in changes.items():
            if "__" in key:
                section, sub = key.split("__", 1)
                nested.setdefault(section, {})[sub] = value
            else:
                top[key] = value
        if isinstance(top.get("reward"), str):
            top["reward"] = reward_preset(top["reward"])
        for section, subs in nested.items():
            if section not in {f.name for f in dataclasses.fields(self)}:
                raise ConfigError(
                    f"EnvConfig section must be one of scene, camera, motion, task, reward, "
                    f"randomize; "
                    f"got {section!r}"
                )
            base = top.get(section, getattr(self, section))
            valid = {f.name for f in dataclasses.fields(base)}
            for sub in subs:
                if sub not in valid:
                    raise ConfigError(
                        f"{type(base).__name__} has no field {sub!r}; fields are {sorted(valid)}"
                    )
            top[section] = dataclasses.replace(base, **subs)
        return dataclasses.replace(self, **top)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-serialisable dict of the whole configuration."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> EnvConfig:
        """Inverse of :meth:`to_dict`; unknown keys raise :class:`ConfigError`."""
        sections = {
            "scene": SceneConfig,
            "camera": CameraConfig,
            "motion": MotionConfig,
            "task": TaskConfig,
            "reward": RewardConfig,
            "randomize": RandomizationConfig,
        }
        kwargs: dict[str, Any] = {}
        for key, value in data.items():
            if key not in sections:
                raise ConfigError(f"EnvConfig key must be one of {sorted(sections)}, got {key!r}")
            sub_cls = sections[key]
            valid = {f.name for f in dataclasses.fields(sub_cls)}
            unknown = set(value) - valid
            if unknown:
                raise ConfigError(
                    f"{sub_cls.__name__} has no field(s) {sorted(unknown)}; fields are "
                    f"{sorted(valid)}"
                )
            value = {k: tuple(v) if isinstance(v, list) else v for k, v in value.items()}
            kwargs[key] = sub_cls(**value)
        return cls(**kwargs)


@dataclass(frozen=True)
class EvaluationConfig:
    """How ``safeland evaluate`` judges an agent (thesis 5.4: 50 episodes per agent)."""

    episodes: int = 50
    """Episodes per agent."""
    seed: int = 0
    """Evaluation seed S >= 0; episode k is seeded
    ``EVALUATION_SEED_OFFSET + S * EVALUATION_SEED_STRIDE + k``
    (:mod:`safeland.evaluation.seeds`)."""
    num_envs: int = 50
    """Episodes flown side by side in one batched env. Episode k plays the same for any value
    (per-episode seeds for env and heuristic agents), except a stochastic trained policy."""
    deterministic: bool = True
    """Passed to ``predict``: trained policies act greedily, as SB3's ``evaluate_policy``;
    False samples their actions, as the thesis's test did (``lander.py``: ``dist.sample()``)."""
    early_termination: bool = False
    """Keep the env config's early termination on at test. False (the project's rule) turns
    it off, early termination being a training device (thesis 5.3); the thesis's code tested
    in its training env, so it stayed on there (``lander.py``)."""

    def __post_init__(self) -> None:
        _require(
            isinstance(self.episodes, int) and self.episodes >= 1,
            "EvaluationConfig.episodes",
            "an integer >= 1 (at most EVALUATION_SEED_STRIDE, see safeland.evaluation.seeds)",
            self.episodes,
        )
        _require(
            isinstance(self.seed, int) and self.seed >= 0,
            "EvaluationConfig.seed",
            "an integer >= 0",
            self.seed,
        )
        _require(
            isinstance(self.num_envs, int) and self.num_envs >= 1,
            "EvaluationConfig.num_envs",
            "an integer >= 1",
            self.num_envs,
        )


TEST_ACTIONS = ("sampled", "greedy")
"""How a trained policy acts at test: ``sampled`` from its distribution, or ``greedy``."""


@dataclass(frozen=True)
class Protocol:
    """How a study of the thesis's reward configurations is trained and tested
    (``safeland reproduce --protocol``): the env rules laid over every reward preset, the
    training preset, and the test rules. :data:`PROTOCOLS` holds ``project`` and ``thesis``.
    """

    name: str
    """Protocol name."""
    train_preset: str
    """Training preset, a key of ``safeland.train.presets.TRAIN_PRESETS``."""
    env: tuple[tuple[str, Any], ...] = ()
    """``(section__field, value)`` overrides of :meth:`EnvConfig.replace` applied on top of
    each reward preset, in training and at test alike."""
    test_early_termination: bool = False
    """:attr:`EvaluationConfig.early_termination` of every test: configurations trained with
    early termination keep it at test, and the baselines are tested with it on."""
    test_actions: tuple[str, ...] = ("greedy", "sampled")
    """Action modes (:data:`TEST_ACTIONS`) every trained agent is tested with, the
    protocol's own first."""
    actor_activation: tuple[tuple[str, str], ...] = ()
    """``(reward preset, activation)`` pairs: the actor activation of that configuration's
    training, overriding the training preset's."""
    mobilenet_camera: tuple[int, int] | None = None
    """Camera ``(width, height)`` when the frozen MobileNetV2 encoder runs; None keeps the
    env's camera. The trainable CNN always keeps the env's camera."""

    def __post_init__(self) -> None:
        _require(
            bool(self.test_actions) and all(a in TEST_ACTIONS for a in self.test_actions),
            "Protocol.test_actions",
            f"a non-empty tuple of {TEST_ACTIONS}",
            self.test_actions,
        )
        for reward, _ in self.actor_activation:
            _require(
                reward in REWARD_PRESETS,
                "Protocol.actor_activation",
                f"pairs whose reward is one of {sorted(REWARD_PRESETS)}",
                reward,
            )

    def env_config(self, reward: str, base: EnvConfig | None = None) -> EnvConfig:
        """``base`` (default ``EnvConfig()``) with reward preset ``reward``, this protocol's
        overrides, and early termination on exactly when the thesis trained ``reward`` with it
        (thesis 5.3)."""
        cfg = (base if base is not None else EnvConfig()).replace(reward=reward_preset(reward))
        cfg = cfg.replace(**dict(self.env))
        return cfg.replace(task__early_termination=cfg.reward.train_with_early_termination)

    def activation_for(self, reward: str, default: str) -> str:
        """The actor activation of configuration ``reward`` (``default``: the preset's)."""
        return dict(self.actor_activation).get(reward, default)


PROTOCOLS: dict[str, Protocol] = {
    # The project's own rules: body-frame moves, a ceiling, the env's 300-step limit with its
    # -500, early termination in training only, greedy test actions first.
    "project": Protocol(name="project", train_preset="thesis"),
    # The thesis's code as its chapter-5 runs had it (nanaimi/LSD_RL, commits of datasets
    # 14-18: e6ab91b, c969f3d, 4cebfbd, 07f1429, 1ee8159).
    "thesis": Protocol(
        name="thesis",
        train_preset="thesis-code",
        env=(
            # interaction.py move_3d adds the deltas to the world location.
            ("motion__action_frame", "world"),
            # The scene has walls only; moveto stops at them, and a move ending more than
            # 10 cm from its target is a collision (interaction.py move_3d).
            ("motion__ceiling", math.inf),
            ("motion__collision_tolerance", 0.1),
            # unrealcv_landing_base.py _reset redraws a start whose move (40, 40, -20) cm
            # collides.
            ("motion__reset_probe", (0.4, 0.4, -0.2)),
            # gym's TimeLimit (real_lsd/__init__.py max_episode_steps=200) ends the episode
            # before the env's own 300-step limit and its -500 are reached.
            ("task__max_steps", 200),
            ("reward__timeout_penalty", 0.0),
            # unrealcv_landing_base.py _step: "# info['Reward']+= -500" at the third trigger.
            ("reward__early_stop_penalty", 0.0),
        ),
        # lander.py tests in the training env; the baselines ran in that env too.
        test_early_termination=True,
        # lander.py test loop: action = dist.sample().
        test_actions=("sampled", "greedy"),
        # model.py at c969f3d / 4cebfbd (datasets 15, 16): ReLU in the actor.
        actor_activation=(("fov-height-100-100", "relu"),),
        # unrealcv_landing_base.py: resolution=(320, 240).
        mobilenet_camera=(320, 240),
    ),
}
"""Study protocols by name."""


def protocol(name: str) -> Protocol:
    """The protocol called ``name``; raises :class:`ConfigError` naming the allowed names."""
    try:
        return PROTOCOLS[name]
    except KeyError:
        raise ConfigError(f"--protocol must be one of {sorted(PROTOCOLS)}, got {name!r}") from None
