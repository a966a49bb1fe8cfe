"""Scene names and scene sets: the one parser, and the held-out check of the generalisation
protocol.

A *scene name* is one of: ``checkerboard``; ``family:seed`` (``urban:17``); ``file`` (the
orthophoto fields of :class:`~safeland.config.SceneConfig`); or the path of a scene file
(``*.json``, ``*.yaml``, ``*.yml``). A *scene set* is a comma-separated list of entries, each
a scene name or ``family:first-last`` for an inclusive seed range:
``urban:0-99,meadow:0-49,checkerboard``. Training takes a set; evaluation takes a set that
must share no scene with training's (:func:`check_disjoint`).
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass

from safeland.config import ConfigError, SceneConfig
from safeland.sim.scenes import family_names
from safeland.sim.scenes.files import DESCRIPTOR_SUFFIXES

__all__ = [
    "SceneName",
    "SceneSet",
    "parse_scene_name",
    "parse_scene_set",
    "check_disjoint",
    "DESCRIPTOR_SUFFIXES",
]

BUILTIN_NAMES = ("checkerboard", "file")
"""Scene names that are neither a family nor a file path."""


@dataclass(frozen=True)
class SceneName:
    """One parsed scene name."""

    name: str
    """The name as scenes and records carry it: ``urban:17``, ``checkerboard``, ``file``, or
    the normalised path of a scene file."""
    kind: str
    """``checkerboard``, ``family``, ``file`` (the orthophoto fields) or ``scene-file``."""
    family: str
    """The procedural family (``urban`` for ``urban:17``), else :attr:`name` itself."""
    seed: int | None = None
    """The family seed; None unless :attr:`kind` is ``family``."""


def _allowed() -> str:
    return (
        f"'checkerboard', 'file', a scene file ({', '.join(DESCRIPTOR_SUFFIXES)}), or "
        f"FAMILY:SEED / FAMILY:FIRST-LAST with FAMILY one of {family_names()}"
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


def _parse_entry(entry: str, room: int | None = None, spec: str | None = None) -> list[SceneName]:
    """The scenes one entry of a set names (a seed range names several), refusing a range of
    more than ``room`` seeds (default :attr:`SceneConfig.max_scenes`'s default) before any
    list of names is built."""
    entry = entry.strip()
    if not entry:
        raise ConfigError(f"scene set has an empty entry; a set looks like {_allowed()}")
    if entry in BUILTIN_NAMES:
        return [SceneName(entry, entry, entry)]
    if entry.lower().endswith(DESCRIPTOR_SUFFIXES):
        path = os.path.normpath(entry)
        return [SceneName(path, "scene-file", path)]
    family, sep, seeds = entry.partition(":")
    if sep and family in family_names():
        seed_range = _parse_seeds(entry, seeds)
        if len(seed_range) > (SceneConfig().max_scenes if room is None else room):
            raise ConfigError(
                f"scene set {spec or entry!r} names more than SceneConfig.max_scenes scenes "
                f"(entry {entry!r} alone has {len(seed_range)}); name fewer or raise the limit"
            )
        return [SceneName(f"{family}:{s}", "family", family, s) for s in seed_range]
    raise ConfigError(f"SceneConfig.name must be one of {_allowed()}, got {entry!r}")


def parse_scene_name(name: str) -> SceneName:
    """The one scene ``name`` names; ConfigError naming the allowed forms, or naming the set
    for a name of several scenes (``urban:0-9``: see :func:`parse_scene_set`)."""
    if not isinstance(name, str) or "," in name:
        names = parse_scene_set(name).names
    else:
        parsed = _parse_entry(name)
        if len(parsed) == 1:
            return parsed[0]
        names = tuple(p.name for p in parsed)
    raise ConfigError(
        f"SceneConfig.name {name!r} names a set of {len(names)} scenes; "
        f"use make_scenes (or one scene such as {names[0]!r})"
    )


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
            parsed = parse_scene_name(name)
            seeds = out.setdefault(parsed.family, [])
            if parsed.seed is not None:
                seeds.append(parsed.seed)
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
        for parsed in _parse_entry(entry, limit - len(seen), spec):
            seen.setdefault(parsed.name, None)
    return SceneSet(tuple(seen), spec)


def check_disjoint(train: str | SceneSet, evaluation: str | SceneSet) -> None:
    """Raise ConfigError if evaluation shares any scene with training (held-out protocol).

    Families absent from training (a left-out family) are allowed; so are other seeds of a
    trained family. Scene files compare by their normalised absolute path.
    """
    tr, ev = parse_scene_set(train), parse_scene_set(evaluation)

    def key(name: str) -> str:
        return os.path.abspath(name) if parse_scene_name(name).kind == "scene-file" else name

    train_keys = {key(n) for n in tr}
    shared = [n for n in ev if key(n) in train_keys]
    if shared:
        shown = ", ".join(shared[:5]) + (", ..." if len(shared) > 5 else "")
        raise ConfigError(
            f"evaluation scenes must be disjoint from training scenes: {len(shared)} of "
            f"{len(ev)} evaluation scenes ({shown}) are in the training set "
            f"{tr.spec or ','.join(tr.names)!r}"
        )
