"""The one interface every simulator backend implements.

The environment, rewards, wrappers, agents and evaluation talk to a backend only through
:class:`Backend`: reset envs to poses, move them by world-frame displacements (reporting
collisions), read the camera image and the safe mask of the view, and say which scene each
MAV flies over. Touchdown is decided by the environment from the backend's reported altitude.
"""

from __future__ import annotations

import abc
from collections.abc import Sequence

import numpy as np

from safeland.config import CameraConfig, ConfigError
from safeland.sim.scene import Scene

__all__ = ["Backend"]


class Backend(abc.ABC):
    """A batch of ``num_envs`` MAVs with downward cameras in some simulator.

    Poses are world-frame metres: x east, y north, z up (altitude above the floor), and yaw in
    radians counter-clockwise from +x. Backends convert to their engine's units at the
    boundary.

    The scene queries (:attr:`num_scenes`, :meth:`scene_names`, :meth:`scene_of`,
    :meth:`set_scenes`) default to an engine's answers: one scene (the level the engine has
    loaded), no names of its own and no :class:`~safeland.sim.scene.Scene` to draw or measure.
    """

    name: str = "engine"
    """Backend name that result files record (``builtin``, ``unrealcv``, ``airsim``)."""
    num_envs: int
    """Number of MAVs this backend simulates."""
    camera: CameraConfig
    """Camera resolution and field of view of every MAV."""

    @abc.abstractmethod
    def set_poses(self, index: np.ndarray, position: np.ndarray, yaw: np.ndarray) -> None:
        """Teleport MAVs ``index`` ``(K,)`` to ``position`` ``(K, 3)`` and ``yaw`` ``(K,)``."""

    @abc.abstractmethod
    def move(self, delta: np.ndarray) -> np.ndarray:
        """Move every MAV by world-frame ``delta`` ``(N, 3)``; return ``collided`` ``(N,)``.

        A move that hits a wall or the ceiling stops there and reports a collision.
        """

    def fly(
        self,
        delta: np.ndarray,
        yaw: np.ndarray,
        setpoint: np.ndarray,
        duration: float,
        wind: np.ndarray | None = None,
    ) -> np.ndarray:
        """One control period of the continuous task: move every MAV by the world-frame
        ``delta`` ``(N, 3)`` the dynamics integrated (swept as :meth:`move`) and turn it to
        ``yaw`` ``(N,)``; return ``collided`` ``(N,)``.

        ``setpoint`` ``(N, 4)`` is the period's command (body-frame vx, vy, vz in m/s, yaw
        rate in rad/s), ``duration`` its length in seconds and ``wind`` ``(N, 3)`` the
        world-frame wind of the period in m/s (None when the wind is off), for an engine that
        flies the command itself; the default moves (``delta`` already holds the wind's
        effect), then sets the yaw with :meth:`set_poses`.
        """
        collided = self.move(delta)
        position, _ = self.poses()
        self.set_poses(np.arange(self.num_envs), np.array(position), np.asarray(yaw))
        return collided

    def velocities(self) -> np.ndarray | None:
        """World-frame velocities ``(N, 3)`` m/s the engine flew in the last :meth:`fly`,
        when its own flight controller flew the set-points; None (the default): safeland's
        dynamics integrated the motion, and their velocity holds."""
        return None

    @abc.abstractmethod
    def poses(self) -> tuple[np.ndarray, np.ndarray]:
        """Current positions ``(N, 3)`` and yaws ``(N,)`` (copies or read-only views)."""

    @abc.abstractmethod
    def render(self, index: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Camera images ``(K, 3, H, W)`` uint8 and safe masks ``(K, H, W)`` float32 in [0, 1]
        of MAVs ``index`` (default all)."""

    @property
    def num_scenes(self) -> int:
        """How many scenes each episode's scene is drawn from (1: every episode has the same)."""
        return 1

    def scene_names(self) -> Sequence[str] | None:
        """Names of the :attr:`num_scenes` scenes, or None when the backend has none (an
        engine: the env then names its scene after ``config.scene.name``)."""
        return None

    def scene_of(self, i: int) -> Scene | None:
        """The :class:`~safeland.sim.scene.Scene` MAV ``i`` flies over, or None when its ground
        is not one (an engine's level)."""
        return None

    def set_scenes(self, index: np.ndarray, scene_index: np.ndarray) -> None:
        """Put MAVs ``index`` ``(K,)`` over scenes ``scene_index`` ``(K,)`` (in
        ``[0, num_scenes)``). A one-scene backend only accepts scene 0."""
        scene_index = np.atleast_1d(scene_index)
        if np.any(scene_index != 0):
            raise ConfigError(
                f"scene index must be 0 for a backend with one scene, got {scene_index.tolist()}"
            )

    def walls(self) -> np.ndarray | None:
        """Flight area ``(N, 4)`` of each MAV as ``(x_min, x_max, y_min, y_max)`` metres, when
        it depends on the MAV's scene; None (the default): the motion config's x and y ranges
        for every MAV."""
        return None

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release engine connections or processes."""
