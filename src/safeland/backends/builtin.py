"""The built-in backend: the batched NumPy/numba simulator of :mod:`safeland.sim`."""

from __future__ import annotations

import numpy as np

from safeland.backends.base import Backend
from safeland.config import CameraConfig, MotionConfig
from safeland.sim.camera import render
from safeland.sim.motion import apply_move
from safeland.sim.scene import Scene

__all__ = ["BuiltinBackend"]


class BuiltinBackend(Backend):
    """MAVs over a flat :class:`~safeland.sim.scene.Scene`, rendered by the numba kernel."""

    def __init__(self, scene: Scene, camera: CameraConfig, motion: MotionConfig, num_envs: int):
        self.scene = scene
        self.camera = camera
        self.motion = motion
        self.num_envs = int(num_envs)
        self._position = np.zeros((self.num_envs, 3), dtype=np.float64)
        self._position[:, 2] = motion.z_range[1]
        self._yaw = np.zeros(self.num_envs, dtype=np.float64)
        self._image = np.empty((self.num_envs, 3, camera.height, camera.width), dtype=np.uint8)
        self._safe = np.empty((self.num_envs, camera.height, camera.width), dtype=np.float32)

    def set_poses(self, index: np.ndarray, position: np.ndarray, yaw: np.ndarray) -> None:
        self._position[index] = position
        self._yaw[index] = yaw

    def move(self, delta: np.ndarray) -> np.ndarray:
        self._position, collided = apply_move(self._position, delta, self.motion)
        return collided

    def poses(self) -> tuple[np.ndarray, np.ndarray]:
        return self._position, self._yaw

    def render(self, index: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        if index is None:
            return render(
                self.scene, self._position, self._yaw, self.camera,
                out_image=self._image, out_safe=self._safe,
            )  # fmt: skip
        return render(self.scene, self._position, self._yaw, self.camera, index=index)
