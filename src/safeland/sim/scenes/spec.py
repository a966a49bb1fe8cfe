"""Scene names, scene sets and the held-out check of the generalisation protocol.

A *scene name* is one of: ``checkerboard``; ``family:seed`` (``urban:17``); ``file`` (the
orthophoto fields of :class:`~safeland.config.SceneConfig`); or the path of a scene file
(``*.json``, ``*.yaml``, ``*.yml``). A *scene set* is a comma-separated list of entries, each
a scene name or ``family:first-last`` for an inclusive seed range:
``urban:0-99,meadow:0-49,checkerboard``. Training takes a set; evaluation takes a set that
must share no scene with training's (:func:`check_disjoint`).
"""

from __future__ import annotations

import os
from collections import OrderedDict
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

from safeland.config import ConfigError, SceneConfig

__all__ = [
    "SceneSet",
    "parse_scene_set",
    "check_disjoint",
    "SceneCollection",
    "DESCRIPTOR_SUFFIXES",
]

DESCRIPTOR_SUFFIXES = (".json", ".yaml", ".yml")
"""File name endings of scene files (see :mod:`safeland.sim.scenes.files`)."""

_BUILTIN_NAMES = ("checkerboard", "file")


def _families() -> list[str]:
    from safeland.sim.scenes import family_names

    return family_names()


def _allowed() -> str:
    return (
        f"'checkerboard', 'file', a scene file ({', '.join(DESCRIPTOR_SUFFIXES)}), or "
        f"FAMILY:SEED / FAMILY:FIRST-LAST with FAMILY one of {_families()}"
    )


def _parse_seeds(entry: str, text: str) -> range:
    lo, sep, hi = text.partition("-")
    try:
        first = int(lo)
        last = int(hi) if sep else first
    except ValueError:
        raise ConfigError(
            f"scene {entry!r}: seeds must be an integer or FIRST-LAST (e.g. 0-99), got {text!r}"
        ) from None
    if first < 0 or last < first:
        raise ConfigError(
            f"scene {entry!r}: seed range must satisfy 0 <= first <= last, got {text!r}"
        )
    return range(first, last + 1)


def _entry_names(entry: str, room: int, spec: str) -> list[str]:
    """The names of one entry of a set, refusing a range of more than ``room`` seeds before
    any list of names is built."""
    entry = entry.strip()
    if not entry:
        raise ConfigError(f"scene set has an empty entry; a set looks like {_allowed()}")
    if entry in _BUILTIN_NAMES:
        return [entry]
    if entry.lower().endswith(DESCRIPTOR_SUFFIXES):
        return [os.path.normpath(entry)]
    family, sep, seeds = entry.partition(":")
    if sep and family in _families():
        seed_range = _parse_seeds(entry, seeds)
        if len(seed_range) > room:
            raise ConfigError(
                f"scene set {spec!r} names more than SceneConfig.max_scenes scenes (entry "
                f"{entry!r} alone has {len(seed_range)}); name fewer or raise the limit"
            )
        return [f"{family}:{s}" for s in seed_range]
    raise ConfigError(f"SceneConfig.name must be one of {_allowed()}, got {entry!r}")


@dataclass(frozen=True)
class SceneSet:
    """An ordered list of distinct scene names (duplicates in the spec are dropped)."""

    names: tuple[str, ...]
    spec: str = ""
    """The text it was parsed from."""

    def __len__(self) -> int:
        return len(self.names)

    def __iter__(self) -> Iterator[str]:
        return iter(self.names)

    def __contains__(self, name: object) -> bool:
        return name in set(self.names)

    @property
    def families(self) -> dict[str, list[int]]:
        """Seeds of each procedural family in the set, in order (other scenes under their
        own name with an empty list)."""
        out: dict[str, list[int]] = {}
        for name in self.names:
            family, sep, seed = name.partition(":")
            if sep and family in _families():
                out.setdefault(family, []).append(int(seed))
            else:
                out.setdefault(name, [])
        return out


def parse_scene_set(spec: str | SceneSet, max_scenes: int | None = None) -> SceneSet:
    """The scenes a spec such as ``urban:0-99,meadow:0-49`` names; raises ConfigError naming
    the bad entry and the allowed forms, or when it names more than ``max_scenes`` scenes
    (default :attr:`SceneConfig.max_scenes`'s default)."""
    if isinstance(spec, SceneSet):
        return spec
    if not isinstance(spec, str) or not spec.strip():
        raise ConfigError(f"scene set must be a non-empty string like {_allowed()}, got {spec!r}")
    limit = SceneConfig().max_scenes if max_scenes is None else max_scenes
    seen: dict[str, None] = {}
    for entry in spec.split(","):
        for name in _entry_names(entry, limit - len(seen), spec):
            seen.setdefault(name, None)
    return SceneSet(tuple(seen), spec)


def check_disjoint(train: str | SceneSet, evaluation: str | SceneSet) -> None:
    """Raise ConfigError if evaluation shares any scene with training (held-out protocol).

    Families absent from training (a left-out family) are allowed; so are other seeds of a
    trained family. Scene files compare by their normalised absolute path.
    """
    tr, ev = parse_scene_set(train), parse_scene_set(evaluation)

    def key(name: str) -> str:
        return os.path.abspath(name) if name.lower().endswith(DESCRIPTOR_SUFFIXES) else name

    train_keys = {key(n) for n in tr}
    shared = [n for n in ev if key(n) in train_keys]
    if shared:
        shown = ", ".join(shared[:5]) + (", ..." if len(shared) > 5 else "")
        raise ConfigError(
            f"evaluation scenes must be disjoint from training scenes: {len(shared)} of "
            f"{len(ev)} evaluation scenes ({shown}) are in the training set "
            f"{tr.spec or ','.join(tr.names)!r}"
        )


class SceneCollection(Sequence):
    """The scenes of a :class:`SceneSet`, generated when first drawn and kept in a
    least-recently-used cache of ``config.cache_size`` scenes."""

    def __init__(self, scenes: str | SceneSet, config: SceneConfig | None = None):
        self.config = config or SceneConfig()
        self.set = parse_scene_set(scenes, self.config.max_scenes)
        self._cache: OrderedDict[int, object] = OrderedDict()

    @property
    def names(self) -> tuple[str, ...]:
        return self.set.names

    def __len__(self) -> int:
        return len(self.set)

    def __getitem__(self, k):  # type: ignore[override]
        if isinstance(k, slice):
            return [self[i] for i in range(*k.indices(len(self)))]
        k = int(k)
        if k < 0:
            k += len(self)
        if not 0 <= k < len(self):
            raise IndexError(f"scene index must be in [0, {len(self)}), got {k}")
        scene = self._cache.get(k)
        if scene is None:
            from safeland.sim.scene import make_scene

            scene = make_scene(self.config, name=self.set.names[k])
            self._cache[k] = scene
            while len(self._cache) > self.config.cache_size:
                self._cache.popitem(last=False)
        else:
            self._cache.move_to_end(k)
        return scene

    def index(self, name: str, *args) -> int:  # type: ignore[override]
        """Position of the scene called ``name``; ConfigError if the set does not hold it."""
        try:
            return self.set.names.index(name)
        except ValueError:
            raise ConfigError(
                f"scene {name!r} is not in this env's scene set {self.set.spec!r}"
            ) from None
