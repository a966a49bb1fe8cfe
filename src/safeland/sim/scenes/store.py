"""A folder of generated family scenes that later runs read back instead of generating them.

A recipe of several stages (a detector, a distilled student, PPO) trains every stage on the
same scene set, and each stage used to generate all its scenes again: about 0.2-0.3 s a
family scene, 2-3 minutes for the six families' 480 training scenes. A :class:`SceneStore`
keeps each generated family scene as one uncompressed ``.npz`` file (texture, safe mask,
relief, extent and name) and reads it back in milliseconds.

- A file's name is the SHA-256 of everything that decides the scene: its name, the
  :class:`~safeland.config.SceneConfig` fields, NumPy's version (the random streams) and the
  source of the generators (every module of :mod:`safeland.sim.scenes`). A changed setting
  or generator never reads an old file; it writes a new one beside it.
- Only family scenes are stored: the checkerboard is cheaper to draw than to read, and file
  scenes are read from their own files.
- A store is a folder the user names (``--scene-store DIR``); nothing is written anywhere
  else. Writes go through a temporary file and ``os.replace``, so two processes that fill one
  store at once, or one that is killed, leave whole files.
- A stored file is read as untrusted: no pickle, and each array's header (dtype, shape, at
  most ``SceneConfig.max_image_pixels`` texels) is checked before its data is read. A file
  that fails any check, or holds another scene's name, is generated again and replaced, with
  a warning.
- Each file records the generator it was made with, so :meth:`SceneStore.prune` (``safeland
  scenes --store DIR --prune``) can remove the files no run of this code reads any more: those
  of another generator (an older or newer safeland, another NumPy), and the temporary files a
  killed process left. It touches nothing in the folder but the store's own files.

:func:`use_scene_store` makes a store the active one for a block of code; every
:class:`~safeland.sim.scenes.make.SceneCollection` built inside it uses it.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import json
import os
import re
import tempfile
import threading
import time
import warnings
import zipfile
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

from safeland.config import ConfigError, SceneConfig, open_zip
from safeland.sim.scene import Scene

__all__ = [
    "SceneStore",
    "StoreSurvey",
    "use_scene_store",
    "active_scene_store",
    "generator_version",
]

_UNKEYED_FIELDS = ("name", "cache_size", "max_scenes")
"""SceneConfig fields that do not change a generated scene (the name enters the key as the
one scene's name; the cache and the set's size limit only bound memory)."""


@functools.lru_cache(maxsize=1)
def generator_version() -> str:
    """SHA-256 (hex) of NumPy's version and of the source of every module of
    :mod:`safeland.sim.scenes`: what a stored scene must have been generated with."""
    digest = hashlib.sha256(f"numpy {np.__version__}\n".encode())
    for path in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(path.name.encode() + b"\n")
        digest.update(path.read_bytes())
    return digest.hexdigest()


def scene_key(name: str, config: SceneConfig) -> str:
    """The stored file's name (without suffix) for scene ``name`` under ``config``."""
    fields = {k: v for k, v in dataclasses.asdict(config).items() if k not in _UNKEYED_FIELDS}
    doc = {"scene": name, "config": fields, "generator": generator_version()}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()


_STORED = re.compile(r"[0-9a-f]{64}\.npz")
"""A stored scene's file name (its key and suffix); nothing else in the folder is the store's."""
_TEMPORARY = re.compile(r"\.tmp-[A-Za-z0-9_]+\.npz")
"""A file being written (``tempfile.mkstemp`` names), or left by a process killed meanwhile."""
TEMPORARY_AGE_S = 3600.0
"""A temporary file older than this (seconds since its last write) is a killed process's."""


@dataclasses.dataclass
class StoreSurvey:
    """What a store's folder holds (:meth:`SceneStore.survey`) or what was removed from it
    (:meth:`SceneStore.prune`): file counts and their bytes."""

    current: int = 0
    """Scenes of this code's generator (``generator_version()``): what runs read."""
    current_bytes: int = 0
    stale: int = 0
    """Scenes of another generator, or unreadable, or written before files recorded theirs:
    no run of this code reads them."""
    stale_bytes: int = 0
    temporary: int = 0
    """Temporary files older than :data:`TEMPORARY_AGE_S` (killed writers)."""
    temporary_bytes: int = 0

    def line(self) -> str:
        mb = 1e6
        return (f"{self.current} scenes of this generator ({self.current_bytes / mb:,.0f} MB), "
                f"{self.stale} of another ({self.stale_bytes / mb:,.0f} MB), "
                f"{self.temporary} temporary files left by killed runs "
                f"({self.temporary_bytes / mb:,.0f} MB)")  # fmt: skip


@contextlib.contextmanager
def _open_stored(path: Path) -> Iterator[zipfile.ZipFile]:
    """The stored file at ``path`` as a zip, opened only once the entries and directory its
    end records declare are bounded (:func:`~safeland.config.open_zip`; ValueError if not)."""
    with open(path, "rb") as f, open_zip(f, str(path), ValueError) as zf:
        yield zf


def stored_generator(path: Path) -> str | None:
    """The generator version recorded in the stored scene at ``path``; None if the file
    records none or cannot be read."""
    try:
        with _open_stored(path) as zf:
            if "generator.npy" not in zf.namelist():
                return None
            dtype, ndim, _ = _MEMBERS["generator"]
            data = _read_member(zf, "generator.npy", dtype, ndim, _MAX_GENERATOR_BYTES)
    except (ValueError, OSError, zipfile.BadZipFile):
        return None
    return data.tobytes().decode("ascii", errors="replace")


class SceneStore:
    """Generated family scenes kept as files in the folder ``root`` (created if missing)."""

    SUFFIX = ".npz"

    def __init__(self, root: str | os.PathLike):
        self.root = Path(root)
        if self.root.exists() and not self.root.is_dir():
            raise ConfigError(f"scene store {str(self.root)!r} exists and is not a folder")
        self.root.mkdir(parents=True, exist_ok=True)
        self._count = threading.Lock()  # materialise's threads share a store
        self.reads = 0
        """Scenes read back from files (a process's count, for reports and tests)."""
        self.writes = 0
        """Scenes written to files."""

    def __repr__(self) -> str:
        return f"SceneStore({str(self.root)!r})"

    def path(self, name: str, config: SceneConfig) -> Path:
        """Where scene ``name`` under ``config`` is (or will be) kept."""
        return self.root / f"{scene_key(name, config)}{self.SUFFIX}"

    def get(self, name: str, config: SceneConfig, make: Callable[[], Scene]) -> Scene:
        """The stored scene ``name``, or ``make()``'s, stored for the next run."""
        path = self.path(name, config)
        if path.exists():
            try:
                scene = read_scene(path, name, config.max_image_pixels)
            except (ValueError, OSError, zipfile.BadZipFile) as exc:
                warnings.warn(
                    f"scene store: {path} cannot be used ({' '.join(str(exc).split())}); "
                    f"generating {name} again",
                    stacklevel=2,
                )
            else:
                with self._count:
                    self.reads += 1
                return scene
        scene = make()
        self.put(scene, config)
        return scene

    def put(self, scene: Scene, config: SceneConfig) -> Path:
        """Write ``scene`` (generated under ``config``) to its file, atomically."""
        path = self.path(scene.name, config)
        arrays = {
            "texture": scene.texture,
            "safe": scene.safe,
            "extent": np.asarray(scene.extent, dtype=np.float64),
            "name": np.frombuffer(scene.name.encode(), dtype=np.uint8),
            "generator": np.frombuffer(generator_version().encode(), dtype=np.uint8),
        }
        if scene.elevation is not None:
            arrays["elevation"] = scene.elevation
        if scene.walls is not None:
            arrays["walls"] = np.asarray(scene.walls, dtype=np.float64)
        fd, tmp = tempfile.mkstemp(dir=self.root, prefix=".tmp-", suffix=self.SUFFIX)
        try:
            with os.fdopen(fd, "wb") as f:
                np.savez(f, **arrays)
            os.replace(tmp, path)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise
        with self._count:
            self.writes += 1
        return path

    def _sorted(self) -> tuple[list[Path], list[Path], list[Path]]:
        """The store's current scenes, stale scenes and old temporary files."""
        now = time.time()
        current, stale, temporary = [], [], []
        version = generator_version()
        for path in sorted(self.root.iterdir()):
            if not path.is_file() or path.is_symlink():
                continue
            if _STORED.fullmatch(path.name):
                (current if stored_generator(path) == version else stale).append(path)
            elif _TEMPORARY.fullmatch(path.name):
                with contextlib.suppress(OSError):
                    if now - path.stat().st_mtime > TEMPORARY_AGE_S:
                        temporary.append(path)
        return current, stale, temporary

    def survey(self) -> StoreSurvey:
        """Count the folder's stored scenes (this generator's and others') and the temporary
        files killed runs left."""
        current, stale, temporary = self._sorted()
        return StoreSurvey(len(current), _bytes(current), len(stale), _bytes(stale),
                           len(temporary), _bytes(temporary))  # fmt: skip

    def prune(self) -> StoreSurvey:
        """Remove the stale scenes and old temporary files (:meth:`survey`'s); returns what
        was removed. Files that are not the store's own are never touched."""
        _, stale, temporary = self._sorted()
        gone_stale, gone_temporary = _unlink(stale), _unlink(temporary)
        return StoreSurvey(stale=len(gone_stale), stale_bytes=sum(gone_stale),
                           temporary=len(gone_temporary),
                           temporary_bytes=sum(gone_temporary))  # fmt: skip


def _unlink(paths: list[Path]) -> list[int]:
    """Remove ``paths``; the sizes of those removed (one another process removed or replaced
    meanwhile is skipped)."""
    sizes = []
    for path in paths:
        try:
            size = path.stat().st_size
            path.unlink()
        except FileNotFoundError:
            continue
        sizes.append(size)
    return sizes


def _bytes(paths: list[Path]) -> int:
    total = 0
    for path in paths:
        with contextlib.suppress(OSError):
            total += path.stat().st_size
    return total


# dtype, number of dimensions, and whether a stored scene must have it
_MEMBERS: dict[str, tuple[np.dtype, int, bool]] = {
    "texture": (np.dtype(np.uint8), 3, True),
    "safe": (np.dtype(np.bool_), 2, True),
    "extent": (np.dtype("<f8"), 1, True),
    "name": (np.dtype(np.uint8), 1, True),
    "elevation": (np.dtype("<f4"), 2, False),
    "walls": (np.dtype("<f8"), 1, False),
    "generator": (np.dtype(np.uint8), 1, False),
}
_MAX_NAME_BYTES = 4096
_MAX_GENERATOR_BYTES = 64


def _read_member(zf: zipfile.ZipFile, member: str, dtype: np.dtype, ndim: int, limit: int):
    """One ``.npy`` member, its header checked (dtype, dimensions, at most ``limit``
    elements) before its data is read; never unpickled."""
    with zf.open(member) as f:
        version = np.lib.format.read_magic(f)
        if version == (1, 0):
            shape, fortran, found = np.lib.format.read_array_header_1_0(f)
        elif version == (2, 0):
            shape, fortran, found = np.lib.format.read_array_header_2_0(f)
        else:
            raise ValueError(f"{member}: .npy format version {version} is not read")
        if found != dtype or fortran or len(shape) != ndim:
            raise ValueError(
                f"{member}: expected a C-ordered {ndim}-d {dtype} array, got "
                f"{'Fortran-ordered ' if fortran else ''}{len(shape)}-d {found}"
            )
        count = int(np.prod(shape, dtype=np.int64))
        if count > limit:
            raise ValueError(f"{member}: {count:,} elements exceed the bound of {limit:,}")
        data = f.read(count * dtype.itemsize)
        if len(data) != count * dtype.itemsize:
            raise ValueError(f"{member}: the file ends before its {count:,} elements")
        return np.frombuffer(data, dtype=dtype).reshape(shape)


def read_scene(path: Path, name: str, max_pixels: int) -> Scene:
    """The scene stored at ``path``, which must be ``name``; ValueError naming what is wrong
    (a member missing or of the wrong kind, more than ``max_pixels`` texels, another name)."""
    with _open_stored(path) as zf:
        members = {m.removesuffix(".npy") for m in zf.namelist()}
        unknown = members - set(_MEMBERS)
        if unknown:
            raise ValueError(f"unexpected members {sorted(unknown)}")
        limits = {"texture": 3 * max_pixels, "safe": max_pixels, "elevation": max_pixels,
                  "extent": 4, "walls": 4, "name": _MAX_NAME_BYTES,
                  "generator": _MAX_GENERATOR_BYTES}  # fmt: skip
        arrays = {}
        for member, (dtype, ndim, required) in _MEMBERS.items():
            if member not in members:
                if required:
                    raise ValueError(f"member {member!r} is missing")
                continue
            arrays[member] = _read_member(zf, member + ".npy", dtype, ndim, limits[member])
    stored = arrays["name"].tobytes().decode("utf-8", errors="replace")
    if stored != name:
        raise ValueError(f"it holds scene {stored!r}, not {name!r}")
    walls = arrays.get("walls")
    # Scene checks the shapes against each other (texture (H, W, 3), mask and relief (H, W)).
    try:
        return Scene(
            texture=arrays["texture"],
            safe=arrays["safe"],
            extent=tuple(arrays["extent"]),
            name=name,
            elevation=arrays.get("elevation"),
            walls=None if walls is None else tuple(walls),
        )
    except ConfigError as exc:
        raise ValueError(str(exc)) from None


_ACTIVE: list[SceneStore] = []


def active_scene_store() -> SceneStore | None:
    """The store of the innermost :func:`use_scene_store` block, or None."""
    return _ACTIVE[-1] if _ACTIVE else None


@contextlib.contextmanager
def use_scene_store(root: str | os.PathLike | SceneStore | None) -> Iterator[SceneStore | None]:
    """Within the block, scene collections keep their family scenes in the store at ``root``
    (a folder, created if missing); ``None`` keeps whatever store is active."""
    if root is None:
        yield active_scene_store()
        return
    store = root if isinstance(root, SceneStore) else SceneStore(root)
    _ACTIVE.append(store)
    try:
        yield store
    finally:
        _ACTIVE.remove(store)
