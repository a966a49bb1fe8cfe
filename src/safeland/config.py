"""Every default of safeland, in one place.

Configs are frozen dataclasses with a docstring comment per field. Each validates itself in
``__post_init__`` and raises :class:`ConfigError`, naming the field and what is allowed:
first :func:`check_fields` checks every field's type against its annotation (finite floats,
booleans only ``True``/``False``), then the field's range. :func:`replace_fields` and
:func:`from_mapping` build them from changes and from files, refusing unknown fields. Fields
named ``max_*`` bound the memory an input may ask for, checked before anything is allocated.
The ``checkerboard`` defaults are the values fixed by the thesis's public code
(``nanaimi/LSD_RL``: ``real_lsd/envs/settings/landing/cpptest.json``,
``real_lsd/envs/unrealcv_landing_base.py``, ``real_lsd/envs/landing/reward.py``; Unreal
centimetres converted to metres), listed in ``docs/thesis-code.md``.

This module imports nothing else of safeland.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import numbers
import os
import struct
import types
import typing
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "ConfigError",
    "require",
    "named",
    "SceneConfig",
    "CameraConfig",
    "MotionConfig",
    "DynamicsConfig",
    "WindConfig",
    "WIND_PRESETS",
    "wind_preset",
    "FlareConfig",
    "TaskConfig",
    "RewardConfig",
    "EnvConfig",
    "REWARD_PRESETS",
    "reward_preset",
    "ACTION_FRAMES",
    "WALL_CONTACTS",
    "ACTION_SPACES",
    "MAX_MODEL_BYTES",
    "MAX_ZIP_ENTRIES",
    "MAX_TEXT_FILE_BYTES",
    "MAX_RECORD_BYTES",
    "MAX_ZIP_DIRECTORY_BYTES",
    "MAX_RECORDED_STEPS",
    "MAX_ROLLOUT_BYTES",
    "NO_PATIENCE",
    "EvaluationConfig",
    "RandomizationConfig",
    "check_fields",
    "field_types",
    "replace_fields",
    "from_mapping",
    "check_unpacked_size",
    "check_zip_entries",
    "open_zip",
    "bound_torch_file",
    "load_json",
    "load_yaml",
    "read_user_text",
    "read_user_document",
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


def is_patience(value: Any) -> bool:
    """Whether ``value`` is a bound on the steps an agent may go without descending: an
    integer >= 0 (:attr:`EvaluationConfig.patience`, :mod:`safeland.agents.patience`)."""
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def is_safe_level(value: Any) -> bool:
    """Whether ``value`` is a planner's safe level: a number in (0, 1], the fraction of a cell
    from which it counts as safe (``safe_level`` of the explicit planners, a teacher's level,
    an evaluation's record of it)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and 0 < value <= 1


NO_PATIENCE = "off"
"""The patience setting that flies every agent unbounded: a model's deployed bound and the
explicit planners' own are lifted (:attr:`EvaluationConfig.patience`)."""


def is_patience_setting(value: Any) -> bool:
    """Whether ``value`` is an :attr:`EvaluationConfig.patience`: None (each agent as it is
    built), :data:`NO_PATIENCE` or a bound (:func:`is_patience`)."""
    return value is None or value == NO_PATIENCE or is_patience(value)


def read_user_text(
    path: str | os.PathLike, max_bytes: int, what: str, error: type[ValueError] = ConfigError
) -> str:
    """The UTF-8 text of the file ``path`` a user passes in, refused (``error``: ``"<what>
    '<path>' must be at most <max_bytes> bytes, got <size>"``) over ``max_bytes`` before it is
    read: parsing JSON or YAML costs 10 to 20 times the text's size in memory. At most
    ``max_bytes + 1`` bytes are read, so a file that grows meanwhile, or is no regular file,
    is refused as well. ``OSError`` and ``UnicodeDecodeError`` as reading raises them."""
    size = os.stat(path).st_size
    if size <= max_bytes:
        with open(path, "rb") as fh:
            data = fh.read(max_bytes + 1)
        size = max(size, len(data))
    if size > max_bytes:
        raise error(f"{what} {str(path)!r} must be at most {max_bytes} bytes, got {size}")
    return data.decode("utf-8")


def load_json(text: str | bytes) -> Any:
    """``json.loads(text)`` of a file a user passes in. A document nested past Python's
    recursion limit (json raises ``RecursionError``) raises :class:`json.JSONDecodeError`, as
    any other text that does not decode does."""
    try:
        return json.loads(text)
    except RecursionError:
        doc = text if isinstance(text, str) else ""
        raise json.JSONDecodeError("nested too deeply", doc, 0) from None


def load_yaml(text: str) -> Any:
    """``yaml.safe_load(text)`` of a file a user passes in, without aliases (``*name``): an
    alias stands for its anchor's whole value wherever the reader walks it, so a few hundred
    bytes of nested aliases stand for billions of items. An alias, and a document nested past
    Python's recursion limit, raise :class:`yaml.YAMLError` naming the reason."""
    import yaml

    class _NoAliases(yaml.SafeLoader):
        def compose_node(self, parent: Any, index: Any) -> Any:
            if self.check_event(yaml.AliasEvent):
                event = self.peek_event()
                raise yaml.composer.ComposerError(
                    None, None, f"alias *{event.anchor} found: aliases are not allowed",
                    event.start_mark,
                )  # fmt: skip
            return super().compose_node(parent, index)

    try:
        return yaml.load(text, Loader=_NoAliases)  # noqa: S506 - a SafeLoader
    except RecursionError:
        raise yaml.YAMLError("nested too deeply") from None


def read_user_document(
    path: str | os.PathLike, what: str, install: str, max_bytes: int | None = None
) -> Any:
    """The JSON or YAML document (YAML for ``.yaml`` / ``.yml``, JSON otherwise) of the file
    ``path`` a user passes in: at most ``max_bytes`` (default :data:`MAX_TEXT_FILE_BYTES`;
    :func:`read_user_text`), parsed by :func:`load_json` or :func:`load_yaml`. Every failure
    is one :class:`ConfigError` line naming ``"<what> file '<path>'"``, but a missing PyYAML:
    an ImportError naming the extra to install (``install``, e.g. ``safeland[scenes]``)."""
    p = str(path)
    where = f"{what} file {p!r}"
    if not os.path.isfile(p):
        raise ConfigError(f"{where} does not exist")
    limit = MAX_TEXT_FILE_BYTES if max_bytes is None else max_bytes
    try:
        text = read_user_text(p, limit, f"{what} file")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{where} is not UTF-8 text: {exc}") from None
    except OSError as exc:
        raise ConfigError(f"{where} cannot be read: {exc}") from None
    if p.lower().endswith((".yaml", ".yml")):
        try:
            import yaml
        except ImportError:
            raise ImportError(f"reading {where} needs PyYAML: pip install '{install}'") from None
        try:
            return load_yaml(text)
        except yaml.YAMLError as exc:
            reason = " ".join(str(exc).split())  # yaml's marks span lines: one line here
            raise ConfigError(f"{where} is not valid YAML: {reason}") from None
    try:
        return load_json(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{where} is not valid JSON: {exc}") from None


def check_unpacked_size(
    zf: Any,
    where: str,
    max_bytes: int,
    error: type[ValueError] = ConfigError,
    before: int = 0,
) -> int:
    """``before`` plus what the members of the :class:`zipfile.ZipFile` ``zf`` declare they
    unpack to; refused (``error`` naming ``where``) over ``max_bytes``: zipfile and torch
    allocate what a member declares, and a deflated member may declare a thousand times its
    packed size (a decompression bomb)."""
    unpacked = before + sum(i.file_size for i in zf.infolist())
    if unpacked > max_bytes:
        more = " with the members before it" if before else ""
        raise error(f"{where} unpacks to {unpacked} bytes{more}, over {max_bytes}")
    return unpacked


_EOCD = struct.Struct("<4s4H2LH")
"""End of central directory record (APPNOTE 4.3.16): signature, disk numbers, entries on
this disk and in all, directory size and offset, comment length; 22 bytes."""
_ZIP64_LOCATOR = struct.Struct("<4sLQL")
"""ZIP64 end of central directory locator (APPNOTE 4.3.15), just before the record above."""
_ZIP64_EOCD = struct.Struct("<4sQ2H2L4Q")
"""ZIP64 end of central directory record (APPNOTE 4.3.14), its fixed 56 bytes."""


def _zip_end_records(f: Any) -> list[tuple[int, int]] | None:
    """``(entries, directory bytes)`` of every end record of the seekable binary file ``f``
    (the plain one and, when a ZIP64 locator precedes it, the ZIP64 record, read both where
    the locator points and just before it); None when ``f`` has no end record."""
    size = f.seek(0, 2)
    start = max(0, size - _EOCD.size - 0xFFFF)  # the record, then a comment of at most 64 KiB
    f.seek(start)
    tail = f.read()
    at = len(tail) - _EOCD.size
    if at < 0 or tail[at : at + 4] != b"PK\x05\x06" or tail[-2:] != b"\0\0":
        at = tail.rfind(b"PK\x05\x06")
    if at < 0 or at + _EOCD.size > len(tail):
        return None
    _, _, _, here, total, directory, _, _ = _EOCD.unpack_from(tail, at)
    end = start + at
    records = []
    if end >= _ZIP64_LOCATOR.size:
        f.seek(end - _ZIP64_LOCATOR.size)
        sig, _, offset, _ = _ZIP64_LOCATOR.unpack(f.read(_ZIP64_LOCATOR.size))
        if sig == b"PK\x06\x07":
            for pos in {offset, end - _ZIP64_LOCATOR.size - _ZIP64_EOCD.size}:
                if 0 <= pos <= size - _ZIP64_EOCD.size:
                    f.seek(pos)
                    sig, *_, here, total, directory, _ = _ZIP64_EOCD.unpack(
                        f.read(_ZIP64_EOCD.size)
                    )
                    if sig == b"PK\x06\x06":
                        records.append((max(here, total), directory))
    if records:  # the plain record's all-ones fields defer to the ZIP64 record's
        here, total = (0 if n == 0xFFFF else n for n in (here, total))
        directory = 0 if directory == 0xFFFFFFFF else directory
    return [(max(here, total), directory), *records]


def check_zip_entries(f: Any, where: str, error: type[ValueError] = ConfigError) -> int:
    """The number of entries the zip in the seekable binary file ``f`` declares, read from
    its end records before :class:`zipfile.ZipFile` (or torch) parses its central directory
    and builds a record of every entry; refused (``error`` naming ``where``) over
    :data:`MAX_ZIP_ENTRIES`, with a directory over :data:`MAX_ZIP_DIRECTORY_BYTES` (zipfile
    reads as many entries as the directory's bytes hold, whatever the count says); without
    an end record, :class:`zipfile.BadZipFile`, as zipfile raises. ``f`` is left at its
    start."""
    records = _zip_end_records(f)
    f.seek(0)
    if records is None:  # the reader's own message for a file that is not a zip
        raise zipfile.BadZipFile(f"{where} has no end-of-central-directory record")
    for entries, directory in records:
        if entries > MAX_ZIP_ENTRIES:
            raise error(f"{where} declares {entries} zip entries, over {MAX_ZIP_ENTRIES}")
        if directory > MAX_ZIP_DIRECTORY_BYTES:
            raise error(f"{where} declares a zip directory of {directory} bytes, over "
                        f"{MAX_ZIP_DIRECTORY_BYTES}")  # fmt: skip
    return max(entries for entries, _ in records)


def open_zip(f: Any, where: str, error: type[ValueError] = ConfigError) -> zipfile.ZipFile:
    """:class:`zipfile.ZipFile` over the seekable binary file ``f`` a user passes in, opened
    only once :func:`check_zip_entries` has bounded the entries it declares (``error`` naming
    ``where`` otherwise): the one way such a zip is opened."""
    check_zip_entries(f, where, error)
    return zipfile.ZipFile(f)


def bound_torch_file(
    path: str | os.PathLike, where: str, max_bytes: int, error: type[ValueError], not_zip: str
) -> None:
    """Bound a torch file a user passes in before ``torch.load`` reads it: at most
    ``max_bytes`` on disk and as its zip members declare they unpack (torch allocates what a
    deflated record declares), its entries bounded by :func:`open_zip`. Raises ``error``
    naming ``where``; a file that is not a zip gets ``"<where> <not_zip> (<reason>)"``."""
    if os.stat(path).st_size > max_bytes:
        raise error(f"{where} is larger than {max_bytes} bytes")
    try:
        with open(path, "rb") as f, open_zip(f, where, error) as zf:
            check_unpacked_size(zf, where, max_bytes, error)
    except (zipfile.BadZipFile, OSError) as exc:
        raise error(f"{where} {not_zip} ({type(exc).__name__})") from None


@functools.cache
def field_types(cls: type) -> dict[str, Any]:
    """The evaluated type annotation of each field of dataclass ``cls``."""
    return typing.get_type_hints(cls)


def _describe(hint: Any) -> str:
    """``hint`` in words, as an error message says what a field allows."""
    args = typing.get_args(hint)
    if hint is bool:
        return "true or false"
    if hint is int:
        return "an integer"
    if hint is float:
        return "a finite number"
    if hint is str:
        return "a string"
    if hint is type(None):
        return "null (None)"
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        return " or ".join(_describe(a) for a in args)
    if typing.get_origin(hint) is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of ({_describe(args[0])})"
        return f"a list of {len(args)} ({', '.join(_describe(a) for a in args)})"
    if dataclasses.is_dataclass(hint):
        return f"a {hint.__name__} (a mapping of its fields)"
    return getattr(hint, "__name__", str(hint))


_WRONG = object()


def _checked(value: Any, hint: Any) -> Any:
    """``value`` as a value of type ``hint`` (int as float, a list as a tuple), or ``_WRONG``."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is bool:
        return value if isinstance(value, bool) else _WRONG
    if hint is int:
        ok = isinstance(value, numbers.Integral) and not isinstance(value, bool)
        return int(value) if ok else _WRONG
    if hint is float:
        ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
        return float(value) if ok and math.isfinite(value) else _WRONG
    if hint is str:
        return value if isinstance(value, str) else _WRONG
    if hint is type(None):
        return None if value is None else _WRONG
    if isinstance(hint, types.UnionType) or origin is typing.Union:
        for arm in sorted(args, key=lambda a: a is not type(None)):
            got = _checked(value, arm)
            if got is not _WRONG:
                return got
        return _WRONG
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            return _WRONG
        items = args[:1] * len(value) if len(args) == 2 and args[1] is Ellipsis else args
        if len(items) != len(value):
            return _WRONG
        got = tuple(_checked(v, h) for v, h in zip(value, items, strict=True))
        return _WRONG if any(g is _WRONG for g in got) else got
    if dataclasses.is_dataclass(hint):
        return value if isinstance(value, hint) else _WRONG
    return value


def check_fields(obj: Any) -> None:
    """Check every field of the frozen dataclass ``obj`` against its annotation and normalise
    it (an integer given for a float becomes a float, a list a tuple): booleans are only
    ``True``/``False``, numbers never booleans, floats finite (no NaN, no infinity). Raises
    :class:`ConfigError` naming the field, what it allows and the value. Every config and
    options dataclass calls it first in ``__post_init__``."""
    cls = type(obj)
    hints = field_types(cls)
    for f in dataclasses.fields(cls):
        value = getattr(obj, f.name)
        got = _checked(value, hints[f.name])
        require(got is not _WRONG, f"{cls.__name__}.{f.name}", _describe(hints[f.name]), value)
        if got is not value:
            object.__setattr__(obj, f.name, got)


def replace_fields(obj: Any, changes: Mapping[str, Any]) -> Any:
    """``dataclasses.replace(obj, **changes)``; a field ``obj`` does not have raises
    :class:`ConfigError` naming it and the fields there are."""
    valid = sorted(f.name for f in dataclasses.fields(obj))
    unknown = sorted(set(changes) - set(valid))
    if unknown:
        raise ConfigError(f"{type(obj).__name__} has no field {unknown[0]!r}; fields are {valid}")
    return dataclasses.replace(obj, **changes)


def from_mapping(cls: type, data: Any, label: str | None = None) -> Any:
    """``cls(**data)`` for a mapping read from a file or a record: a value that is not a
    mapping, an unknown or missing field, or a wrong value raises :class:`ConfigError` naming
    the field; a field whose type is a dataclass is built from a nested mapping."""
    if not isinstance(data, Mapping):
        raise ConfigError(
            f"{label or cls.__name__} must be a mapping of {cls.__name__} fields, got {data!r}"
        )
    hints = field_types(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ConfigError(f"{cls.__name__} has no field {unknown[0]!r}; fields are {sorted(names)}")
    kwargs = {
        k: from_mapping(hints[k], v, f"{cls.__name__}.{k}")
        if dataclasses.is_dataclass(hints[k])
        else v
        for k, v in data.items()
    }
    missing = sorted(
        f.name for f in dataclasses.fields(cls)
        if f.name not in kwargs and f.default is dataclasses.MISSING
        and f.default_factory is dataclasses.MISSING
    )  # fmt: skip
    if missing:
        raise ConfigError(f"{cls.__name__} lacks field {missing[0]!r}")
    return cls(**kwargs)


ACTION_FRAMES = ("body", "world")
WALL_CONTACTS = ("slide", "stop")
"""How a lattice move blocked by a wall or the ceiling ends (:attr:`MotionConfig.wall_contact`)."""
ACTION_SPACES = ("lattice", "continuous")
"""``lattice``: the thesis's ``Discrete(27)`` moves; ``continuous``: velocity set-points
flown through :class:`DynamicsConfig` (the thesis's future work, 6.2)."""

MAX_RECORDED_STEPS = 20_000_000
"""Most steps one evaluation records (episodes x ``TaskConfig.max_steps``, at 88 bytes a
step: under 2 GB), checked before any episode runs; the 50 thesis episodes of 300 steps
record at most 15,000."""

MAX_ROLLOUT_BYTES = 1 << 31
"""Most bytes of the observations one PPO rollout buffer holds (``n_steps`` x ``num_envs``
samples, stored as float32 by Stable-Baselines3), checked before training starts: 2 GiB,
the ``fast`` preset's 2,048 samples of a 64 x 64 camera take 100 MB."""

MAX_MODEL_BYTES = 1 << 30
"""Largest model ``.zip`` loaded (and the most its members may unpack to), bytes: 1 GiB, well
above a thesis-preset policy with its frozen MobileNetV2 (about 30 MB)."""

MAX_ZIP_ENTRIES = 4096
"""Most entries a zip file read (a model zip, each ``.pth`` member inside it, a segmenter
file) may declare, checked on its end record before the zip is opened: opening one builds a
record of every entry, and 1 GiB of empty members is 13 M of them (several GB). An SB3 model
zip has 6, a torch file one per tensor and a few more (a few hundred with MobileNetV2)."""

MAX_TEXT_FILE_BYTES = 1 << 20
"""Largest JSON or YAML file a user writes that is read (a scene descriptor, a classes file,
a backend settings file, a ``--config`` file), bytes: 1 MiB, parsed in 10 to 20 MiB; the
project's own are a few kilobytes (an evaluation's ``config.json``: about 3 kB)."""

MAX_RECORD_BYTES = 1 << 24
"""Largest record safeland writes and reads back (``run.json``, ``checkpoint.json``, an
evaluation's ``summary.json`` and ``config.json``, ``comparison.json``, a sweep's record),
bytes: 16 MiB, parsed in at most a few hundred MB. Real ones are 1 to 10 kB (a ``run.json``
with its segments about 9 kB, a summary about 1 kB a family); they grow with resumed segments,
compared agents and a sweep's trials (at most 512), not with episodes."""

MAX_ZIP_DIRECTORY_BYTES = 1 << 21
"""Most bytes of a zip file's central directory (:data:`MAX_ZIP_ENTRIES` entries of 512
bytes, the 46 of a record and a long name): 2 MiB, at most 45,000 minimal records (tens of
MB) however many entries the end record claims. Real files hold about 65 bytes an entry."""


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
    """Half-width in metres of the flight area of a procedural or file scene that has no walls
    of its own (match ``MotionConfig``'s walls; a scene file's ``walls`` replace it): ground
    beyond it is fenced off, drawn dimmed behind a fence line and unsafe, as the
    checkerboard's grey margin is; None leaves the whole ground as generated or photographed
    (the env still counts ground beyond the walls as unsafe, since it cannot be reached)."""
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
    max_scenes: int = 100_000
    """Most scenes one scene set may name (checked on the spec's ranges before any list of
    names is built: ``urban:0-99999999`` is refused at once)."""
    max_image_pixels: int = 50_000_000
    """Most pixels (width x height) of a file scene's image, mask or label image, read from
    the file's header before anything is decoded (50 megapixels: about 3 GB at the peak of
    loading, about 58 bytes a pixel, and 10 bytes a pixel kept; measured with tracemalloc on
    a 4-megapixel image and mask)."""

    def __post_init__(self) -> None:
        check_fields(self)
        require(
            isinstance(self.name, str) and self.name.strip() != "",
            "SceneConfig.name",
            "a non-empty string",
            self.name,
        )
        require(self.size > 0, "SceneConfig.size", "> 0 metres", self.size)
        require(self.footprint > 0, "SceneConfig.footprint", "> 0 metres", self.footprint)
        require(
            self.fence is None or self.fence > 0, "SceneConfig.fence", "None or > 0 m", self.fence
        )
        require(
            0 < self.max_slope_deg < 90,
            "SceneConfig.max_slope_deg",
            "in (0, 90) degrees",
            self.max_slope_deg,
        )
        require(self.max_roughness > 0, "SceneConfig.max_roughness", "> 0 m", self.max_roughness)
        require(self.cache_size >= 1, "SceneConfig.cache_size", ">= 1", self.cache_size)
        require(self.max_scenes >= 1, "SceneConfig.max_scenes", ">= 1", self.max_scenes)
        require(
            self.max_image_pixels >= 1,
            "SceneConfig.max_image_pixels",
            ">= 1",
            self.max_image_pixels,
        )
        if self.metres is not None:
            m = self.metres
            ok = (
                isinstance(m, (tuple, list))
                and len(m) == 2
                and all(isinstance(v, (int, float)) and v > 0 for v in m)
            )
            require(ok, "SceneConfig.metres", "(width, height) in metres, both > 0", m)
            object.__setattr__(self, "metres", (float(m[0]), float(m[1])))
        require(self.cells >= 1, "SceneConfig.cells", "an integer >= 1", self.cells)
        require(self.cell_size > 0, "SceneConfig.cell_size", "> 0 metres", self.cell_size)
        require(
            self.texels_per_metre > 0,
            "SceneConfig.texels_per_metre",
            "> 0",
            self.texels_per_metre,
        )
        require(self.margin >= 0, "SceneConfig.margin", ">= 0 metres", self.margin)
        side = max(self.size, self.cells * self.cell_size + 2 * self.margin)
        per_side = side * self.texels_per_metre
        texels = per_side * per_side  # inf, not OverflowError, for an absurd size
        require(
            texels <= self.max_image_pixels,
            "SceneConfig.texels_per_metre x ground side",
            f"at most max_image_pixels = {self.max_image_pixels} texels",
            f"({side} m x {self.texels_per_metre})^2 = {texels:.0f}",
        )


@dataclass(frozen=True)
class CameraConfig:
    """The downward pinhole camera: image plane parallel to the floor, yaw only (thesis 3.4)."""

    fov_deg: float = 90.0
    """Horizontal field of view in degrees, in (0, 180). Unreal's default is 90."""
    width: int = 64
    """Image width in pixels."""
    height: int = 64
    """Image height in pixels. Pixels are square: the vertical FOV follows the aspect ratio."""
    max_pixels: int = 1 << 20
    """Most pixels (width x height) of one camera image: 1024 x 1024 (one env holds about
    30 bytes per pixel in its buffers)."""
    max_batch_pixels: int = 1 << 25
    """Most pixels of all images of one batched env together (num_envs x width x height,
    about 1 GB of buffers), checked before any is allocated."""
    relief: bool = False
    """Draw the scene's relief (:attr:`~safeland.sim.scene.Scene.elevation`): each pixel's
    ray meets the heightfield, so near ground looks larger than far ground and a slope shows
    as a texture-scale gradient across the view. The MAV's altitude is then its height above
    the ground directly below it (as an altitude hold on a downward range finder keeps it).
    False (the thesis's camera and every shipped model): the floor is drawn flat and the
    relief only shades the texture. Scenes without elevation look the same either way."""

    def __post_init__(self) -> None:
        check_fields(self)
        require(
            0.0 < self.fov_deg < 180.0,
            "CameraConfig.fov_deg",
            "in the open interval (0, 180) degrees",
            self.fov_deg,
        )
        require(
            isinstance(self.width, int) and self.width >= 1,
            "CameraConfig.width",
            "an integer >= 1 pixels",
            self.width,
        )
        require(
            isinstance(self.height, int) and self.height >= 1,
            "CameraConfig.height",
            "an integer >= 1 pixels",
            self.height,
        )
        require(
            self.width * self.height <= self.max_pixels,
            "CameraConfig.width x height",
            f"at most max_pixels = {self.max_pixels} pixels",
            f"{self.width} x {self.height}",
        )

    def check_batch(self, num_envs: int) -> None:
        """Refuse ``num_envs`` images of this size above :attr:`max_batch_pixels`."""
        pixels = num_envs * self.width * self.height
        require(
            pixels <= self.max_batch_pixels,
            "num_envs x CameraConfig.width x height",
            f"at most CameraConfig.max_batch_pixels = {self.max_batch_pixels} (fewer envs at "
            "once, e.g. --num-envs, or a smaller camera)",
            f"{num_envs} x {self.width} x {self.height} = {pixels}",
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
    ceiling: float | None = 25.0
    """Altitude of the invisible ceiling, metres; flying above it is a collision. None: no
    ceiling, as in the thesis's scene (``real_lsd`` has only walls); see :attr:`top`."""
    collision_tolerance: float = 0.0
    """A move collides when it ends more than this many metres from its target. 0: any move
    that a wall or the ceiling stops; the thesis's code: 0.1 (``interaction.py`` ``move_3d``:
    ``error < 10`` cm is no collision)."""
    wall_contact: str = "slide"
    """How a lattice move that meets a wall or the ceiling ends: ``slide``, each axis stopped
    at the boundary it crosses while the others move on; ``stop``, the whole move halted on its
    straight path where it first meets one, as the thesis's code moved (``interaction.py``
    ``move_3d`` sends ``vset /camera/0/moveto``, UnrealCV's swept ``SetActorLocation``, which
    stops short of the target when blocked). One of :data:`WALL_CONTACTS`."""
    reset_probe: tuple[float, float, float] | None = None
    """World-frame probe move (dx, dy, dz) in metres tried from each drawn start pose: a start
    whose probe collides is drawn again. None: no probe; the thesis's code: (0.4, 0.4, -0.2)
    (``unrealcv_landing_base.py`` ``_reset``: ``move_3d(cam_id, 40, 40, -20)``)."""
    yaw_integer_degrees: bool = True
    """Reset yaw as a uniform integer number of degrees in [0, 360), as the thesis's code
    draws integer degrees (its ``random.randint(0, 360)`` includes 360, the same heading as 0,
    which is so twice as likely there as any other: left, a 1/361 difference); ``False`` draws
    it uniform in [0, 2 pi)."""
    action_space: str = "lattice"
    """``lattice``: ``Discrete(27)`` moves of :attr:`step` (thesis 3.4); ``continuous``:
    ``Box(-1, 1, (4,))`` body-frame velocity set-points and a yaw rate, flown by the dynamics
    of :class:`DynamicsConfig` (thesis 6.2's future work). One of :data:`ACTION_SPACES`."""

    def __post_init__(self) -> None:
        check_fields(self)
        require(self.step > 0, "MotionConfig.step", "> 0 metres", self.step)
        require(
            self.action_space in ACTION_SPACES,
            "MotionConfig.action_space",
            f"one of {ACTION_SPACES}",
            self.action_space,
        )
        require(
            self.action_frame in ACTION_FRAMES,
            "MotionConfig.action_frame",
            f"one of {ACTION_FRAMES}",
            self.action_frame,
        )
        require(
            self.wall_contact in WALL_CONTACTS,
            "MotionConfig.wall_contact",
            f"one of {WALL_CONTACTS}",
            self.wall_contact,
        )
        for name in ("x_range", "y_range", "z_range"):
            lo, hi = getattr(self, name)
            require(lo < hi, f"MotionConfig.{name}", "(low, high) with low < high", (lo, hi))
        require(
            self.z_range[0] > 0, "MotionConfig.z_range", "above the floor (low > 0)", self.z_range
        )
        require(
            self.ceiling is None or self.ceiling >= self.z_range[1],
            "MotionConfig.ceiling",
            f"None or >= the top of z_range ({self.z_range[1]})",
            self.ceiling,
        )
        require(
            self.collision_tolerance >= 0,
            "MotionConfig.collision_tolerance",
            ">= 0 metres",
            self.collision_tolerance,
        )

    @property
    def top(self) -> float:
        """The ceiling's altitude in metres, ``inf`` without a ceiling."""
        return math.inf if self.ceiling is None else self.ceiling


@dataclass(frozen=True)
class DynamicsConfig:
    """Flight dynamics of the continuous task (``MotionConfig.action_space="continuous"``).

    An action ``a`` in ``[-1, 1]^4`` is a set-point held for one control period: body-frame
    velocity ``(a0, a1) * max_horizontal_speed`` (image right, image up), vertical velocity
    ``a2 * max_vertical_speed`` and yaw rate ``a3 * max_yaw_rate_deg``. A velocity
    controller tracks it as a first-order lag of :attr:`time_constant`, its acceleration
    limited to :attr:`max_horizontal_acceleration` (norm of x, y) and
    :attr:`max_vertical_acceleration`, against a linear drag on the air-relative velocity
    (:attr:`drag`, wind from :class:`WindConfig`); :mod:`safeland.sim.dynamics` integrates it
    exactly over :attr:`substeps` fixed sub-steps of each period. The camera is
    gimbal-stabilised (straight down, roll and pitch never show), so the image model of the
    lattice task stays valid. The thesis has no dynamics (its moves teleport, thesis 3.4);
    the values are the project's, sources named per field.
    """

    control_rate: float = 10.0
    """Control steps per second, Hz (one env step is one control period, 0.1 s; a common
    rate of velocity commands to a multicopter autopilot's offboard interface)."""
    substeps: int = 10
    """Fixed integration sub-steps per control period (10: 10 ms each, under a tenth of
    :attr:`time_constant`)."""
    max_horizontal_speed: float = 3.0
    """Horizontal speed of a full set-point, m/s (the project's choice: fast enough to cross
    the 30 m flight area in 10 s, slow enough for a 64-pixel camera to follow the ground)."""
    max_vertical_speed: float = 2.0
    """Vertical speed of a full set-point, m/s (the project's choice: 25 m of altitude in
    12.5 s, the lattice's 0.2 m per step at 10 Hz)."""
    max_yaw_rate_deg: float = 90.0
    """Yaw rate of a full set-point, degrees per second (the project's choice)."""
    time_constant: float = 0.3
    """Time constant of the velocity response, seconds (the project's choice: the order of
    a small multicopter's closed velocity loop)."""
    yaw_time_constant: float = 0.1
    """Time constant of the yaw-rate response, seconds (the project's choice)."""
    max_horizontal_acceleration: float = 5.0
    """Largest horizontal acceleration, m/s^2, norm over x and y (the order of PX4's
    multicopter limit ``MPC_ACC_HOR_MAX``, mc_pos_control parameters)."""
    max_vertical_acceleration: float = 4.0
    """Largest vertical acceleration, m/s^2, up or down (the order of PX4's
    ``MPC_ACC_UP_MAX``)."""
    drag: float = 0.3
    """Linear drag coefficient per unit mass on the air-relative velocity, 1/s (the order of
    the rotor-drag coefficients identified for small quadrotors, Faessler, Franchi and
    Scaramuzza, RA-L 2018). With wind ``w`` and no acceleration limit hit, the velocity
    settles at ``(v_set + time_constant * drag * w) / (1 + time_constant * drag)``."""
    stationary_threshold: float = 0.05
    """Under early termination (thesis 5.3), an action whose components are all below this
    in magnitude counts as the stationary "trigger"."""

    def __post_init__(self) -> None:
        check_fields(self)
        positive = ("control_rate", "max_horizontal_speed", "max_vertical_speed",
                    "max_yaw_rate_deg", "time_constant", "yaw_time_constant",
                    "max_horizontal_acceleration", "max_vertical_acceleration")  # fmt: skip
        for name in positive:
            require(getattr(self, name) > 0, f"DynamicsConfig.{name}", "> 0", getattr(self, name))
        require(
            1 <= self.substeps <= 1000,
            "DynamicsConfig.substeps",
            "an integer in [1, 1000]",
            self.substeps,
        )
        require(self.drag >= 0, "DynamicsConfig.drag", ">= 0 (1/s)", self.drag)
        require(
            0 <= self.stationary_threshold < 1,
            "DynamicsConfig.stationary_threshold",
            "in [0, 1)",
            self.stationary_threshold,
        )

    @property
    def period(self) -> float:
        """One control period, seconds."""
        return 1.0 / self.control_rate


@dataclass(frozen=True)
class WindConfig:
    """Wind of the continuous task: a steady component plus Ornstein-Uhlenbeck gusts, all
    off (0) by default; :data:`WIND_PRESETS` names settings.

    Each episode draws a steady horizontal wind, speed uniform in ``[0, max_steady_speed]``
    and direction uniform, from its env's generator after the pose, and a key for its gusts.
    Each gust component is a stationary Ornstein-Uhlenbeck process of correlation time
    :attr:`gust_time_constant` (the exponential autocorrelation of the Dryden model's
    simplest form), stepped exactly once per control period from normals that depend only on
    the key and the step (so the vector env equals single envs). Wind acts through
    :attr:`DynamicsConfig.drag`; the lattice task has none.
    """

    name: str = "calm"
    """Preset name this config came from (informational)."""
    max_steady_speed: float = 0.0
    """Largest steady horizontal wind speed an episode draws, m/s."""
    gust_std: float = 0.0
    """Standard deviation of each horizontal gust component, m/s (MIL-F-8785C's low-altitude
    turbulence has sigma_w = 0.1 W20, W20 the wind at 20 ft: 0.5 m/s for a 5 m/s wind)."""
    vertical_gust_std: float = 0.0
    """Standard deviation of the vertical gust component, m/s."""
    gust_time_constant: float = 2.0
    """Correlation time of the gusts, seconds (the project's choice: the order of L / V of
    the Dryden model for a 10 m scale at 5 m/s)."""

    def __post_init__(self) -> None:
        check_fields(self)
        for name in ("max_steady_speed", "gust_std", "vertical_gust_std"):
            value = getattr(self, name)
            require(0.0 <= value <= 30.0, f"WindConfig.{name}", "in [0, 30] m/s", value)
        require(
            self.gust_time_constant > 0,
            "WindConfig.gust_time_constant",
            "> 0 seconds",
            self.gust_time_constant,
        )

    @property
    def enabled(self) -> bool:
        """Whether any wind blows."""
        return any(v > 0 for v in (self.max_steady_speed, self.gust_std, self.vertical_gust_std))


WIND_PRESETS: dict[str, WindConfig] = {
    "calm": WindConfig(),
    # A light breeze: up to 3 m/s steady, 0.5 m/s gusts (MIL-F-8785C light turbulence,
    # sigma = 0.1 W20 at W20 = 5 m/s), a third of that vertically.
    "breeze": WindConfig(
        name="breeze",
        max_steady_speed=3.0,
        gust_std=0.5,
        vertical_gust_std=0.15,
        gust_time_constant=2.0,
    ),
}
"""Wind settings by name: ``calm`` (the default, no wind) and ``breeze``."""


def named(table: dict[str, Any], name: str, what: str) -> Any:
    """``table[name]``; raises :class:`ConfigError` "``what`` must be one of [...], got
    ``name``" when the table has no such entry (the one lookup of every preset table)."""
    try:
        return table[name]
    except KeyError:
        raise ConfigError(f"{what} must be one of {sorted(table)}, got {name!r}") from None


def wind_preset(name: str) -> WindConfig:
    """The wind setting called ``name``; raises :class:`ConfigError` naming the allowed ones."""
    return named(WIND_PRESETS, name, "wind preset")


@dataclass(frozen=True)
class FlareConfig:
    """The scripted descent of the continuous baselines (``just-land``, ``explicit-lsd``):
    full descent, then a flare to a soft touchdown (the project's choice, sized for the
    default :class:`DynamicsConfig` and touchdown limits)."""

    descent_speed: float = 2.0
    """Descent speed above the flare, m/s."""
    flare_altitude: float = 2.0
    """Altitude below which the descent slows to :attr:`flare_speed`, metres (a first-order
    lag of 0.3 s slows from 2 to 0.55 m/s within 1 s and about 1 m)."""
    flare_speed: float = 0.5
    """Descent speed below the flare altitude, m/s (half the 1 m/s touchdown limit)."""
    position_gain: float = 1.0
    """explicit-lsd: horizontal speed set-point per metre of offset to the target, 1/s."""
    flare_horizontal_speed: float = 0.3
    """explicit-lsd: largest horizontal set-point below the flare altitude, m/s (under the
    0.5 m/s touchdown limit)."""

    def __post_init__(self) -> None:
        check_fields(self)
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            require(value > 0, f"FlareConfig.{f.name}", "> 0", value)


@dataclass(frozen=True)
class TaskConfig:
    """Episode rules: touchdown, success, time limit, early termination (thesis 5.3), and
    what the MAV observes besides its camera image and altitude."""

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
    touchdown_over_collision: bool = False
    """A move that collides and ends below :attr:`touchdown_height` counts as the touchdown
    (success or unsafe landing), and an unsafe one pays the collision penalty on top of the
    unsafe-landing penalty. The thesis's code (``unrealcv_landing_base.py`` ``_step``):
    ``reward_mask_height`` decides the touchdown, then a collision adds -500 and ends the
    episode only ``and not info['Success']``. False (the project's rule): a collision,
    whatever the altitude."""
    observe_geofence: bool = False
    """Add ``geofence`` to the observation: x and y normalised to the flight area's walls
    (in [-1, 1]) and the heading (cos yaw, sin yaw), as GPS, a compass and a geofence tell a
    MAV. Not in the thesis, whose observation is the image and the altitude."""
    max_touchdown_vertical_speed: float = 1.0
    """Continuous task: a touchdown descending faster than this, m/s, is a ``crash``
    whatever the ground (the project's choice; PX4's default landing speed
    ``MPC_LAND_SPEED`` is 0.7 m/s)."""
    max_touchdown_horizontal_speed: float = 0.5
    """Continuous task: a touchdown moving sideways faster than this, m/s, is a ``crash``
    (the project's choice: skids tip a multicopter over)."""
    observe_vertical_speed: bool = False
    """Continuous task: add ``vertical_speed`` (m/s, up positive) to the observation, as a
    barometer or an IMU gives it. Not in the thesis."""

    def __post_init__(self) -> None:
        check_fields(self)
        for name in ("max_touchdown_vertical_speed", "max_touchdown_horizontal_speed"):
            require(getattr(self, name) > 0, f"TaskConfig.{name}", "> 0 m/s", getattr(self, name))
        require(
            self.touchdown_height > 0,
            "TaskConfig.touchdown_height",
            "> 0 metres",
            self.touchdown_height,
        )
        require(
            0.0 <= self.success_threshold < 1.0,
            "TaskConfig.success_threshold",
            "in [0, 1)",
            self.success_threshold,
        )
        require(
            1 <= self.max_steps <= 10_000,
            "TaskConfig.max_steps",
            "an integer in [1, 10000]",
            self.max_steps,
        )
        require(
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
    crash_penalty: float = 500.0
    """Continuous task: subtracted at a touchdown faster than the limits (a crash; as a
    failed landing in the thesis's scale)."""
    train_with_early_termination: bool = False
    """Whether the thesis trained this configuration with early termination (thesis 5.3).
    Training switches :attr:`TaskConfig.early_termination` on from it; evaluation turns it
    off unless :attr:`EvaluationConfig.early_termination` keeps it."""
    c_touchdown: float = 0.0
    """Continuous task (not in the thesis): scale of the touchdown-speed penalty, paid at
    touchdown, ``(v_z / v_z,max)^2 + (v_h / v_h,max)^2`` with the limits of
    :class:`TaskConfig` (:func:`~safeland.sim.rewards.touchdown_speed_penalty`)."""
    c_smooth: float = 0.0
    """Continuous task (not in the thesis): scale of the action-smoothness penalty, paid every
    step, ``||a_t - a_(t-1)||^2`` of the normalised actions
    (:func:`~safeland.sim.rewards.action_smoothness_penalty`)."""

    def __post_init__(self) -> None:
        check_fields(self)
        require(self.height_scale > 0, "RewardConfig.height_scale", "> 0 metres", self.height_scale)
        for name in (
            "landed_reward",
            "unsafe_landing_penalty",
            "collision_penalty",
            "timeout_penalty",
            "early_stop_penalty",
            "crash_penalty",
            "c_touchdown",
            "c_smooth",
        ):
            require(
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
    # The project's reward for the ``fast`` training preset (not in the thesis): eq. 4.4's
    # terms, the shaping scaled down against the terminal reward (why: docs/rewards.md).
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
    # The project's reward for the continuous task (not in the thesis): ``fast`` plus a
    # touchdown-speed and an action-smoothness term (train/incentives.py: a descent with a
    # soft flare pays most). Walls and the ceiling cost 30: at 3 m/s they are seconds away,
    # and at 10 PPO learnt to end every episode there (README, continuous control).
    "continuous": RewardConfig(
        name="continuous",
        c_fov=0.02,
        c_height=0.06,
        c_step=0.0,
        landed_reward=10.0,
        unsafe_landing_penalty=10.0,
        collision_penalty=30.0,
        timeout_penalty=10.0,
        early_stop_penalty=10.0,
        crash_penalty=10.0,
        c_touchdown=1.0,
        c_smooth=0.01,
    ),
}
"""The four reward configurations of thesis ch. 5 (5.2.1, 5.2.2, 5.3), the project's
``fast`` reward and its ``continuous`` reward, by name."""


def reward_preset(name: str) -> RewardConfig:
    """The reward configuration called ``name``; raises :class:`ConfigError` if unknown."""
    return named(REWARD_PRESETS, name, "reward preset")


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
    gamma: float = 0.0
    """Tone curve, after the noise (a camera's processing): each episode raises the image
    (scaled to 0..1) to the power 2**g, g uniform in [-gamma, gamma]: shade deeper or
    lighter against sunlit ground."""
    saturation: float = 0.0
    """Colour saturation, after the tone curve: each episode scales each pixel's departure
    from its grey (the mean of its channels) by a factor uniform in
    [1 - saturation, 1 + saturation]."""
    contrast: float = 0.0
    """Contrast, last: each episode scales the image's departure from its mean by a factor
    uniform in [1 - contrast, 1 + contrast]."""

    def __post_init__(self) -> None:
        check_fields(self)
        for name, hi in (("exposure", 4.0), ("colour", 1.0), ("noise", 128.0), ("blur", 8.0),
                         ("gamma", 2.0), ("saturation", 1.0), ("contrast", 1.0)):  # fmt: skip
            value = getattr(self, name)
            require(0.0 <= value <= hi, f"RandomizationConfig.{name}", f"in [0, {hi}]", value)

    @property
    def tone_enabled(self) -> bool:
        """Whether the tone curve, saturation or contrast is randomised."""
        return any(v > 0 for v in (self.gamma, self.saturation, self.contrast))

    @property
    def enabled(self) -> bool:
        """Whether any randomisation is on."""
        return self.tone_enabled or any(
            v > 0 for v in (self.exposure, self.colour, self.noise, self.blur)
        )


@dataclass(frozen=True)
class EnvConfig:
    """Everything a :class:`~safeland.envs.LandingEnv` needs."""

    scene: SceneConfig = field(default_factory=SceneConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    motion: MotionConfig = field(default_factory=MotionConfig)
    task: TaskConfig = field(default_factory=TaskConfig)
    reward: RewardConfig = field(default_factory=lambda: REWARD_PRESETS["early-termination"])
    randomize: RandomizationConfig = field(default_factory=RandomizationConfig)
    dynamics: DynamicsConfig = field(default_factory=DynamicsConfig)
    wind: WindConfig = field(default_factory=WindConfig)

    def __post_init__(self) -> None:
        check_fields(self)
        continuous = self.motion.action_space == "continuous"
        require(
            continuous or not self.task.observe_vertical_speed,
            "TaskConfig.observe_vertical_speed",
            'false unless MotionConfig.action_space is "continuous" (lattice moves have no speed)',
            self.task.observe_vertical_speed,
        )
        require(
            continuous or not self.wind.enabled,
            "WindConfig (wind on)",
            'off unless MotionConfig.action_space is "continuous" (lattice moves feel no wind)',
            self.wind.name,
        )

    @property
    def continuous(self) -> bool:
        """Whether this is the continuous-control task (``motion.action_space``)."""
        return self.motion.action_space == "continuous"

    def replace(self, **changes: Any) -> EnvConfig:
        """A copy with fields changed; nested fields by ``section__field=value``.

        ``cfg.replace(camera__fov_deg=60, reward="fov-height-100-300")`` changes the camera's
        field of view and swaps the reward preset by name; ``wind="breeze"`` swaps the wind.
        """
        top: dict[str, Any] = {}
        nested: dict[str, dict[str, Any]] = {}
        for key, value in changes.items():
            section, sep, sub = key.partition("__")
            if sep:
                nested.setdefault(section, {})[sub] = value
            else:
                top[key] = value
        if isinstance(top.get("reward"), str):
            top["reward"] = reward_preset(top["reward"])
        if isinstance(top.get("wind"), str):
            top["wind"] = wind_preset(top["wind"])
        sections = [f.name for f in dataclasses.fields(self)]
        for section, subs in nested.items():
            if section not in sections:
                raise ConfigError(f"EnvConfig section must be one of {sections}, got {section!r}")
            top[section] = replace_fields(top.get(section, getattr(self, section)), subs)
        return replace_fields(self, top)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-serialisable dict of the whole configuration."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Any) -> EnvConfig:
        """Inverse of :meth:`to_dict`: a mapping of sections, each a mapping of fields (missing
        ones take their defaults); anything else raises :class:`ConfigError` naming it."""
        return from_mapping(cls, data)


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
    patience: int | str | None = None
    """Bound every lattice agent's patience at test: once it has not descended on this many
    steps of an episode, each of its actions descends, keeping its horizontal move
    (:mod:`safeland.agents.patience`; the explicit planners' own ``patience`` is set to it).
    None flies each agent as it is built: the explicit planners with their own 60, a trained
    policy with the bound its model's record deploys it with (``deploy.patience`` of the
    ``.json`` beside the ``.zip``, :func:`safeland.agents.deployed_patience`) and otherwise
    unbounded, as the thesis tested it. :data:`NO_PATIENCE` (``"off"``) flies every agent
    unbounded."""

    def __post_init__(self) -> None:
        check_fields(self)
        require(
            isinstance(self.episodes, int) and self.episodes >= 1,
            "EvaluationConfig.episodes",
            "an integer >= 1 (at most EVALUATION_SEED_STRIDE, see safeland.evaluation.seeds)",
            self.episodes,
        )
        require(
            isinstance(self.seed, int) and self.seed >= 0,
            "EvaluationConfig.seed",
            "an integer >= 0",
            self.seed,
        )
        require(
            isinstance(self.num_envs, int) and self.num_envs >= 1,
            "EvaluationConfig.num_envs",
            "an integer >= 1",
            self.num_envs,
        )
        require(
            is_patience_setting(self.patience),
            "EvaluationConfig.patience",
            f"an integer >= 0 (steps without descending), {NO_PATIENCE!r} or None",
            self.patience,
        )

    def check_steps(self, max_steps: int) -> None:
        """Refuse an evaluation that could record more than :data:`MAX_RECORDED_STEPS` steps
        (``episodes`` x ``max_steps``) before any episode runs."""
        require(
            self.episodes * max_steps <= MAX_RECORDED_STEPS,
            "EvaluationConfig.episodes x TaskConfig.max_steps",
            f"at most MAX_RECORDED_STEPS = {MAX_RECORDED_STEPS} recorded steps",
            f"{self.episodes} x {max_steps}",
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
        check_fields(self)
        require(
            bool(self.test_actions) and all(a in TEST_ACTIONS for a in self.test_actions),
            "Protocol.test_actions",
            f"a non-empty tuple of {TEST_ACTIONS}",
            self.test_actions,
        )
        for reward, _ in self.actor_activation:
            require(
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
            ("motion__ceiling", None),
            ("motion__collision_tolerance", 0.1),
            # moveto is a swept SetActorLocation: a blocked move stops on its path where it
            # first meets a wall, it does not slide along it.
            ("motion__wall_contact", "stop"),
            # unrealcv_landing_base.py _reset redraws a start whose move (40, 40, -20) cm
            # collides.
            ("motion__reset_probe", (0.4, 0.4, -0.2)),
            # gym's TimeLimit (real_lsd/__init__.py max_episode_steps=200) ends the episode
            # before the env's own 300-step limit and its -500 are reached.
            ("task__max_steps", 200),
            ("reward__timeout_penalty", 0.0),
            # unrealcv_landing_base.py _step: "# info['Reward']+= -500" at the third trigger.
            ("reward__early_stop_penalty", 0.0),
            # unrealcv_landing_base.py _step: the touchdown decides a move that also collided;
            # the collision's -500 is added unless the landing succeeded.
            ("task__touchdown_over_collision", True),
        ),
        # lander.py tests in the training env; the baselines ran in that env too.
        test_early_termination=True,
        # lander.py test loop: action = dist.sample().
        test_actions=("sampled", "greedy"),
        # model.py at 4cebfbd (dataset 16, reward.py scale=100): ReLU in the actor. Dataset 15
        # (c969f3d) had the ReLU with scale 300, but the 100/300 run examples/replay.py replays
        # is dataset 14 (LeakyReLU).
        actor_activation=(("fov-height-100-100", "relu"),),
        # unrealcv_landing_base.py: resolution=(320, 240).
        mobilenet_camera=(320, 240),
    ),
}
"""Study protocols by name."""


def protocol(name: str) -> Protocol:
    """The protocol called ``name``; raises :class:`ConfigError` naming the allowed names."""
    return named(PROTOCOLS, name, "--protocol")
