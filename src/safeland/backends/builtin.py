"""The built-in backend: the batched NumPy/numba simulator of :mod:`safeland.sim`."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from safeland.backends.base import Backend
from safeland.config import CameraConfig, ConfigError, MotionConfig
from safeland.sim.camera import render
from safeland.sim.motion import apply_move, flight_area
from safeland.sim.scene import Scene
from safeland.sim.scenes.make import SceneCollection

__all__ = ["BuiltinBackend"]


class BuiltinBackend(Backend):
    """MAVs over a flat :class:`~safeland.sim.scene.Scene`, rendered by the numba kernel.

    ``scene`` may also be a sequence of scenes (e.g. a
    :class:`~safeland.sim.scenes.spec.SceneCollection`): each MAV then flies over the scene
    :meth:`set_scenes` gave it, and :meth:`render` renders each group of MAVs sharing a scene
    in one kernel call. Each MAV flies inside its scene's walls (:attr:`Scene.walls`, by
    default ``motion``'s x and y ranges).
    """

    name = "builtin"

    def __init__(
        self,
        scene: Scene | Sequence[Scene],
        camera: CameraConfig,
        motion: MotionConfig,
        num_envs: int,
    ):
        self.scenes: Sequence[Scene] = (scene,) if isinstance(scene, Scene) else scene
        if len(self.scenes) < 1:
            raise ConfigError("the builtin backend needs at least one scene, got none")
        self._names = (
            self.scenes.names
            if isinstance(self.scenes, SceneCollection)
            else tuple(s.name for s in self.scenes)
        )
        self.camera = camera
        self.motion = motion
        self.num_envs = int(num_envs)
        self._position = np.zeros((self.num_envs, 3), dtype=np.float64)
        self._position[:, 2] = motion.z_range[1]
        self._yaw = np.zeros(self.num_envs, dtype=np.float64)
        self._image = np.empty((self.num_envs, 3, camera.height, camera.width), dtype=np.uint8)
        self._safe = np.empty((self.num_envs, camera.height, camera.width), dtype=np.float32)
        self._scene_index = np.zeros(self.num_envs, dtype=np.int64)
        first = self.scenes[0]
        self._env_scene: list[Scene] = [first] * self.num_envs
        self._single = first if len(self.scenes) == 1 else None
        self._walls = np.tile(flight_area(motion, first.walls), (self.num_envs, 1))

    @property
    def num_scenes(self) -> int:
        return len(self.scenes)

    def scene_names(self) -> Sequence[str]:
        """Names of :attr:`scenes`, in order (a scene set's without generating its scenes)."""
        return self._names

    @property
    def scene(self) -> Scene:
        """The scene of MAV 0 (the only one of a single-scene backend)."""
        return self._env_scene[0]

    def scene_of(self, i: int) -> Scene:
        """The scene MAV ``i`` flies over."""
        return self._env_scene[int(i)]

    def set_scenes(self, index: np.ndarray, scene_index: np.ndarray) -> None:
        """Put MAVs ``index`` over scenes ``scene_index`` (positions in :attr:`scenes`)."""
        for i, k in zip(np.atleast_1d(index), np.atleast_1d(scene_index), strict=True):
            self._scene_index[i] = k
            self._env_scene[i] = self.scenes[int(k)]
            self._walls[i] = flight_area(self.motion, self._env_scene[i].walls)

    def set_poses(self, index: np.ndarray, position: np.ndarray, yaw: np.ndarray) -> None:
        self._position[index] = position
        self._yaw[index] = yaw

    def move(self, delta: np.ndarray) -> np.ndarray:
        self._position, collided = apply_move(self._position, delta, self.motion, self._walls)
        return collided

    def walls(self) -> np.ndarray:
        return self._walls

    def poses(self) -> tuple[np.ndarray, np.ndarray]:
        return self._position, self._yaw

    def render(self, index: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        if self._single is not None:
            if index is None:
                return render(
                    self._single, self._position, self._yaw, self.camera,
                    out_image=self._image, out_safe=self._safe,
                )  # fmt: skip
            return render(self._single, self._position, self._yaw, self.camera, index=index)
        return self._render_grouped(index)

    def _render_grouped(self, index: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """One kernel call per scene in use; rows in the order of ``index``."""
        idx = np.arange(self.num_envs) if index is None else np.asarray(index, dtype=np.int64)
        keys = self._scene_index[idx]
        order = np.argsort(keys, kind="stable")
        sorted_keys = keys[order]
        starts = np.flatnonzero(np.r_[True, sorted_keys[1:] != sorted_keys[:-1]])
        ends = np.r_[starts[1:], len(idx)]
        if index is None:
            image, safe = self._image, self._safe
        else:
            cam = self.camera
            image = np.empty((len(idx), 3, cam.height, cam.width), dtype=np.uint8)
            safe = np.empty((len(idx), cam.height, cam.width), dtype=np.float32)
        for a, b in zip(starts, ends, strict=True):
            rows = order[a:b]
            envs = idx[rows]
            im, sf = render(
                self._env_scene[int(envs[0])], self._position, self._yaw, self.camera, index=envs
            )
            image[rows] = im
            safe[rows] = sf
        return image, safe
