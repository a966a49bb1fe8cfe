"""Engine settings files (YAML or JSON) in the spirit of gym-unrealcv's, and backend options.

A settings file names the engine (``backend: unrealcv`` or ``airsim``), how to reach it (host,
port, timeouts, optionally a binary to launch with a map, port and window resolution), the
camera, the objects that count as safe ground, and the task's sizes in the engine's units
(gym-unrealcv keys: ``reset_area``, ``stepscale``, ``done_th``, ``success_th``, ``maxsteps``,
``collision_th``; centimetres for UnrealCV, metres for AirSim). :meth:`EngineSettings.env_config`
maps the task sizes onto :class:`~safeland.config.EnvConfig`; :meth:`EngineSettings.backend_kwargs`
gives the options of the backend. The defaults of every backend option live in the two
dataclasses below (engine options are not part of :class:`~safeland.config.EnvConfig`, which
describes the task whatever engine runs it).
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from safeland.config import (
    ConfigError,
    EnvConfig,
    check_fields,
    read_user_document,
    replace_fields,
    require,
)

__all__ = [
    "UnrealCVOptions",
    "AirSimOptions",
    "EngineSettings",
    "load_settings",
    "BACKEND_OPTIONS",
    "backend_options",
    "GYM_UNREALCV_IGNORED_KEYS",
]


def _require_retries(options: Any) -> None:
    """Check ``attempts``, ``backoff`` and ``backoff_max``, the retry fields of every options
    dataclass (see :func:`~safeland.backends.connection.backoff_delays`)."""
    name = type(options).__name__
    require(
        isinstance(options.attempts, int) and options.attempts >= 1,
        f"{name}.attempts",
        "an integer >= 1",
        options.attempts,
    )
    require(options.backoff >= 0, f"{name}.backoff", ">= 0 seconds", options.backoff)
    require(
        options.backoff_max >= options.backoff,
        f"{name}.backoff_max",
        f">= backoff ({options.backoff})",
        options.backoff_max,
    )


@dataclass(frozen=True)
class UnrealCVOptions:
    """How the ``unrealcv`` backend reaches an Unreal build with the UnrealCV plugin."""

    host: str = "127.0.0.1"
    """Host of the UnrealCV server."""
    port: int | tuple[int, ...] = 9000
    """UnrealCV port (``unrealcv.ini``), or one port per env for several engine instances."""
    cam_id: int = 0
    """UnrealCV camera id of the downward camera."""
    safe_objects: tuple[str, ...] = ("FloorGood",)
    """Names of the objects whose object-mask colour counts as safe ground."""
    timeout: float = 10.0
    """Seconds to wait for the handshake and for each reply."""
    attempts: int = 3
    """Tries per request; each failed try drops the connection and re-dials."""
    backoff: float = 0.25
    """Seconds before the first retry; doubled for each further retry."""
    backoff_max: float = 4.0
    """Longest wait between retries, seconds."""
    collision_tolerance: float = 0.1
    """A ``moveto`` that ends more than this many metres from its target collided (10 cm)."""
    color_tolerance: int = 3
    """Per-channel tolerance when matching object-mask colours (gym-unrealcv uses 3)."""
    env_bin: str | None = None
    """Path of the packaged Unreal binary to launch; ``None`` connects to a running one. This
    file is **executed** (with ``env_map``, ``-ResX``/``-ResY`` and ``launch_args``) and
    ``unrealcv.ini`` is written beside it: a settings file naming one is a program to run,
    to be trusted as such."""
    env_map: str | None = None
    """Map to open when launching (passed as the first argument)."""
    resolution: tuple[int, int] = (320, 240)
    """Window width and height written to ``unrealcv.ini`` when launching."""
    launch_args: tuple[str, ...] = ("-windowed",)
    """Extra command-line arguments of the launched binary."""
    launch_wait: float = 30.0
    """Seconds to wait for a launched binary to accept the connection."""
    max_frame_bytes: int | None = None
    """Largest reply frame read from the engine, bytes; None: 16 bytes a pixel of the larger
    of the camera and ``resolution``, plus 1 MiB. A header announcing more drops the
    connection before the payload is read."""

    def __post_init__(self) -> None:
        check_fields(self)
        ports = self.port if isinstance(self.port, tuple) else (self.port,)
        require(
            len(ports) >= 1 and all(isinstance(p, int) and 0 < p < 65536 for p in ports),
            "UnrealCVOptions.port",
            "a TCP port in 1..65535 or a list of them",
            self.port,
        )
        require(self.timeout > 0, "UnrealCVOptions.timeout", "> 0 seconds", self.timeout)
        require(
            self.max_frame_bytes is None or self.max_frame_bytes >= 1024,
            "UnrealCVOptions.max_frame_bytes",
            "None or >= 1024 bytes",
            self.max_frame_bytes,
        )
        _require_retries(self)
        require(
            len(self.safe_objects) >= 1 and all(isinstance(s, str) for s in self.safe_objects),
            "UnrealCVOptions.safe_objects",
            "a non-empty list of object names",
            self.safe_objects,
        )
        require(
            self.collision_tolerance > 0,
            "UnrealCVOptions.collision_tolerance",
            "> 0 metres",
            self.collision_tolerance,
        )
        require(
            0 <= self.color_tolerance <= 255,
            "UnrealCVOptions.color_tolerance",
            "in 0..255",
            self.color_tolerance,
        )

    @property
    def ports(self) -> tuple[int, ...]:
        """One port per env."""
        return self.port if isinstance(self.port, tuple) else (self.port,)


@dataclass(frozen=True)
class AirSimOptions:
    """How the ``airsim`` backend reaches an AirSim (Cosys-AirSim) multirotor simulation."""

    host: str = "127.0.0.1"
    """Host of the AirSim RPC server."""
    port: int = 41451
    """AirSim RPC port."""
    vehicles: tuple[str, ...] = ("",)
    """Vehicle name per env (``""`` is the default vehicle of ``settings.json``)."""
    camera: str = "bottom_center"
    """Name of the downward camera."""
    safe_meshes: tuple[str, ...] = ("FloorGood.*",)
    """Regular expressions of the meshes that count as safe ground."""
    safe_segmentation_id: int = 42
    """Segmentation id given to the safe meshes (every other mesh gets 0)."""
    safe_color: tuple[int, int, int] | None = None
    """Segmentation colour of ``safe_segmentation_id``; ``None`` reads the client's colour
    map (``colormap.npy`` shipped with the client)."""
    origin_ned: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """NED position (metres) of safeland's origin, the floor point below the world origin."""
    velocity: float = 1.0
    """Speed of a ``moveToPosition`` move, metres per second."""
    timeout: int = 10
    """Seconds per RPC call (msgpack-rpc counts whole seconds; the wait is up to one more)."""
    attempts: int = 3
    """Tries per call; each failed try drops the connection and re-dials."""
    backoff: float = 0.25
    """Seconds before the first retry; doubled for each further retry."""
    backoff_max: float = 4.0
    """Longest wait between retries, seconds."""
    collision_tolerance: float = 0.1
    """A move ending more than this many metres from its target collided."""
    color_tolerance: int = 0
    """Per-channel tolerance when matching segmentation colours."""
    bgr: bool = False
    """Whether uncompressed images arrive as BGR (some AirSim builds) rather than RGB."""
    continuous_control: str = "pose"
    """The continuous task: ``pose`` flies the pose safeland's dynamics integrated
    (``moveToPosition``, then the heading by ``simSetVehiclePose``), so episodes equal the
    built-in backend's; ``velocity`` hands each control period's set-point to AirSim's own
    flight controller, ``moveByVelocityBodyFrameAsync`` for one period with the simulation
    unpaused for it and paused again after (``simPause``), and takes position, heading and
    the period's mean velocity from AirSim."""

    def __post_init__(self) -> None:
        check_fields(self)
        require(0 < self.port < 65536, "AirSimOptions.port", "a TCP port in 1..65535", self.port)
        require(
            self.continuous_control in ("pose", "velocity"),
            "AirSimOptions.continuous_control",
            "one of ('pose', 'velocity')",
            self.continuous_control,
        )
        require(
            isinstance(self.timeout, int) and self.timeout >= 1,
            "AirSimOptions.timeout",
            "an integer >= 1 (msgpack-rpc counts whole seconds)",
            self.timeout,
        )
        _require_retries(self)
        require(self.velocity > 0, "AirSimOptions.velocity", "> 0 m/s", self.velocity)
        require(
            len(self.vehicles) >= 1, "AirSimOptions.vehicles", "a non-empty list", self.vehicles
        )
        require(
            0 <= self.safe_segmentation_id <= 255,
            "AirSimOptions.safe_segmentation_id",
            "in 0..255",
            self.safe_segmentation_id,
        )


BACKEND_OPTIONS: dict[str, type] = {"unrealcv": UnrealCVOptions, "airsim": AirSimOptions}
"""The options dataclass of each engine backend, by name."""


def backend_options(backend: str, options: Any = None, /, **fields: Any) -> Any:
    """``options`` (default: the defaults of ``BACKEND_OPTIONS[backend]``) with ``fields``
    replaced, lists given as tuples; an unknown field is a :class:`ConfigError` naming it and
    every option."""
    opts = options or BACKEND_OPTIONS[backend]()
    return replace_fields(opts, fields) if fields else opts


# Task keys of a settings file, gym-unrealcv spelling -> (EnvConfig field, unit kind).
_TASK_KEYS = {
    "stepscale": ("motion__step", "length"),
    "done_th": ("task__touchdown_height", "length"),
    "success_th": ("task__success_threshold", "plain"),
    "maxsteps": ("task__max_steps", "plain"),
    "ceiling": ("motion__ceiling", "length"),
    "fov": ("camera__fov_deg", "plain"),
    "action_frame": ("motion__action_frame", "plain"),
}
_UNIT_SCALE = {"unrealcv": 0.01, "airsim": 1.0}  # engine length unit -> metres
_DESCRIPTIVE_KEYS = {"backend", "env_name", "targets", "target_object", "reset_area"}
GYM_UNREALCV_IGNORED_KEYS = frozenset({
    "pitch", "trigger_th", "reward_th", "reward_factor", "waypoint_th", "test_xyz",
    "discrete_actions", "continous_actions", "continuous_actions",
})  # fmt: skip
"""Keys of gym-unrealcv / real_lsd settings files that safeland reads past: the camera always
looks straight down, the 27-action lattice and early termination are safeland's own, and the
reward comes from :class:`~safeland.config.RewardConfig`."""


@dataclass(frozen=True)
class EngineSettings:
    """A parsed settings file: the backend name, its options, and task overrides."""

    backend: str
    """``unrealcv`` or ``airsim``."""
    options: UnrealCVOptions | AirSimOptions
    """Backend options (connection, camera, safe objects, ...)."""
    overrides: dict[str, Any] = field(default_factory=dict)
    """``section__field`` overrides of :class:`EnvConfig`, in metres."""
    source: str = "<dict>"
    """Where the settings came from (for error messages)."""

    def env_config(self, base: EnvConfig | None = None) -> EnvConfig:
        """``base`` (default :class:`EnvConfig`) with the file's task sizes applied."""
        return (base or EnvConfig()).replace(**self.overrides)

    def backend_kwargs(self) -> dict[str, Any]:
        """Keyword arguments for ``LandingEnv(backend=..., backend_kwargs=...)``."""
        return {"options": self.options}


def _length(value: Any, key: str, source: str) -> float:
    """A settings file's length ``value`` of ``key``, a finite number (ConfigError naming it)."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if not ok:
        raise ConfigError(f"{source}: {key} must be a finite number, got {value!r}")
    return float(value)


def _tupled(value: Any) -> Any:
    if isinstance(value, list):
        return tuple(_tupled(v) for v in value)
    return value


def settings_from_dict(data: dict[str, Any], source: str = "<dict>",
                       base_dir: str | None = None) -> EngineSettings:  # fmt: skip
    """:class:`EngineSettings` of an already-parsed settings mapping."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: settings must be a mapping, got {type(data).__name__}")
    backend = data.get("backend", "unrealcv")
    if not isinstance(backend, str) or backend not in BACKEND_OPTIONS:
        raise ConfigError(
            f"{source}: backend must be one of {sorted(BACKEND_OPTIONS)}, got {backend!r}"
        )
    opt_cls = BACKEND_OPTIONS[backend]
    opt_fields = {f.name for f in dataclasses.fields(opt_cls)}
    scale = _UNIT_SCALE[backend]
    opts: dict[str, Any] = {}
    overrides: dict[str, Any] = {}
    for key, value in data.items():
        if key in _DESCRIPTIVE_KEYS or key in GYM_UNREALCV_IGNORED_KEYS:
            continue
        if key in _TASK_KEYS:
            target, kind = _TASK_KEYS[key]
            overrides[target] = _length(value, key, source) * scale if kind == "length" else value
        elif key == "collision_th":
            opts["collision_tolerance"] = _length(value, key, source) * scale
        elif key in opt_fields:
            opts[key] = _tupled(value)
        else:
            allowed = sorted(opt_fields | set(_TASK_KEYS) | _DESCRIPTIVE_KEYS | {"collision_th"})
            raise ConfigError(f"{source}: unknown settings key {key!r}; allowed keys: {allowed}")
    if "reset_area" in data:
        area = data["reset_area"]
        if not (isinstance(area, (list, tuple)) and len(area) == 6):
            raise ConfigError(
                f"{source}: reset_area must be [x_min, x_max, y_min, y_max, z_min, z_max], "
                f"got {area!r}"
            )
        x0, x1, y0, y1, z0, z1 = (_length(v, "reset_area", source) * scale for v in area)
        overrides["motion__x_range"] = (x0, x1)
        overrides["motion__y_range"] = (y0, y1)
        overrides["motion__z_range"] = (z0, z1)
        overrides.setdefault("motion__ceiling", z1)
    if "targets" in data and "safe_objects" not in data and backend == "unrealcv":
        # gym-unrealcv: targets maps a category to object names; the target_object's are safe.
        targets, target = data["targets"], data.get("target_object", "FloorGood")
        if not isinstance(targets, dict):
            raise ConfigError(f"{source}: targets must be a mapping of a category to object "
                              f"names, got {targets!r}")  # fmt: skip
        if not isinstance(target, str) or (target not in targets and "target_object" in data):
            raise ConfigError(f"{source}: target_object must be a key of targets "
                              f"{sorted(map(str, targets))}, got {target!r}")  # fmt: skip
        names = targets.get(target)
        if names is not None and not isinstance(names, list):
            raise ConfigError(f"{source}: targets[{target!r}] must be a list of object "
                              f"names, got {names!r}")  # fmt: skip
        if names:
            opts["safe_objects"] = tuple(names)
    if opts.get("env_bin") and base_dir and not os.path.isabs(opts["env_bin"]):
        opts["env_bin"] = os.path.join(base_dir, opts["env_bin"])
    try:
        options = opt_cls(**opts)
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from None
    settings = EngineSettings(backend, options, overrides, source)
    try:
        settings.env_config()
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from None
    return settings


def load_settings(path: str | os.PathLike) -> EngineSettings:
    """Read a ``.yaml``/``.yml`` or ``.json`` settings file.

    Relative ``env_bin`` paths are taken relative to the file's folder.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if p.is_file() and suffix not in (".yaml", ".yml", ".json"):
        raise ConfigError(
            f"settings file {str(p)!r} must end in .yaml, .yml or .json, got {suffix!r}"
        )
    data = read_user_document(p, "settings", "safeland[unrealcv]")
    return settings_from_dict(data, source=str(p), base_dir=str(p.parent))
