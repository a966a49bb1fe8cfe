"""Helpers shared across the test folders."""

from __future__ import annotations

import pytest

from safeland.backends.base import Backend
from safeland.backends.builtin import BuiltinBackend
from safeland.config import EnvConfig
from safeland.sim.scenes.make import make_scenes


class EngineDouble(Backend):
    """An engine stand-in: the builtin simulator behind only the interface's abstract
    methods, so every scene query takes the interface's default (one scene, no names, no
    :class:`~safeland.sim.scene.Scene`)."""

    name = "engine-double"

    def __init__(self, config: EnvConfig, num_envs: int):
        self._sim = BuiltinBackend(make_scenes(config.scene), config.camera, config.motion,
                                   num_envs)  # fmt: skip
        self.num_envs, self.camera = num_envs, config.camera

    def set_poses(self, index, position, yaw):
        self._sim.set_poses(index, position, yaw)

    def move(self, delta):
        return self._sim.move(delta)

    def poses(self):
        return self._sim.poses()

    def render(self, index=None):
        return self._sim.render(index)


@pytest.fixture
def engine_double() -> type[EngineDouble]:
    """The :class:`EngineDouble` class: ``engine_double(config, num_envs)``."""
    return EngineDouble
