"""Scenes from their names: :func:`make_scene` for one, :func:`make_scenes` for a set.

Names are parsed by :mod:`safeland.sim.scenes.spec` (the one parser); this module builds what
they name: the checkerboard, a procedural family's scene, or a scene from files.
"""

from __future__ import annotations

import dataclasses
from collections import OrderedDict
from collections.abc import Sequence

from safeland.config import ConfigError, SceneConfig
from safeland.sim.scene import Scene
from safeland.sim.scenes import family_scene
from safeland.sim.scenes.checkerboard import checkerboard_scene
from safeland.sim.scenes.files import load_file_scene
from safeland.sim.scenes.spec import SceneSet, parse_scene_name, parse_scene_set

__all__ = ["make_scene", "make_scenes", "SceneCollection", "scene_cache_note"]


def make_scene(config: SceneConfig | None = None, name: str | None = None) -> Scene:
    """The one scene a :class:`SceneConfig` names (or ``name``, overriding ``config.name``):
    ``checkerboard``, ``family:seed`` (see :mod:`safeland.sim.scenes`), ``file``, or a scene
    file. A scene set (``urban:0-9``) is :func:`make_scenes`'s."""
    cfg = config or SceneConfig()
    parsed = parse_scene_name(cfg.name if name is None else name)
    if parsed.kind == "family":
        return family_scene(parsed.family, parsed.seed, cfg)
    if cfg.name != parsed.name:
        cfg = dataclasses.replace(cfg, name=parsed.name)
    if parsed.kind == "checkerboard":
        return checkerboard_scene(cfg)
    return load_file_scene(cfg)


def make_scenes(config: SceneConfig | None = None) -> Sequence[Scene]:
    """Every scene ``config.name`` names, one or a set (``urban:0-99,meadow:0-49``), as a
    sequence that generates each scene when first used (see :class:`SceneCollection`)."""
    cfg = config or SceneConfig()
    return SceneCollection(cfg.name, cfg)


class SceneCollection(Sequence):
    """The scenes of a :class:`~safeland.sim.scenes.spec.SceneSet`, generated when first drawn
    and kept in a least-recently-used cache of ``config.cache_size`` scenes."""

    def __init__(self, scenes: str | SceneSet, config: SceneConfig | None = None):
        self.config = config or SceneConfig()
        self.set = parse_scene_set(scenes, self.config.max_scenes)
        self._cache: OrderedDict[int, Scene] = OrderedDict()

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


def scene_cache_note(config: SceneConfig) -> str | None:
    """For training: a note when ``config.name`` names more scenes than its cache keeps
    (``cache_size``), so that scenes drawn again are generated again, one every reset at
    worst; None when the cache holds the whole set. (Scenes drawn uniformly, a cache of k of
    n scenes misses a share 1 - k/n of the draws: 47 % for 256 of the six families' 480
    training scenes.)"""
    n = len(parse_scene_set(config.name, config.max_scenes))
    if n <= config.cache_size:
        return None
    return (
        f"the scene set names {n} scenes but scene.cache_size keeps {config.cache_size}: a "
        f"scene drawn after it left the cache is generated again (a family scene: about 0.25 "
        f"s at the default size); --env scene__cache_size={n} keeps them all (about 6 MB "
        f"each at the default size)"
    )
