"""The one interface every simulator backend implements.

The environment, rewards, wrappers, agents and evaluation talk to a backend only through
:class:`Backend`: reset envs to poses, move them by world-frame displacements (reporting
collisions), and read the camera image and the safe mask of the view. Touchdown is decided
by the environment from the backend's reported altitude.
"""

from __future__ import annotations

import abc

import numpy as np

from safeland.config import CameraConfig

__all__ = ["Backend"]


class Backend(abc.ABC):
    """A batch of ``num_envs`` MAVs with downward cameras in some simulator.

    Poses are world-frame metres: x east, y north, z up (altitude above the floor), and yaw in
    radians counter-clockwise from +x. Backends convert to their engine's units at the
    boundary.
    """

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

    @abc.abstractmethod
    def poses(self) -> tuple[np.ndarray, np.ndarray]:
        """Current positions ``(N, 3)`` and yaws ``(N,)`` (copies or read-only views)."""

    @abc.abstractmethod
    def render(self, index: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Camera images ``(K, 3, H, W)`` uint8 and safe masks ``(K, H, W)`` float32 in [0, 1]
        of MAVs ``index`` (default all)."""

    def walls(self) -> np.ndarray | None:
        """Flight area ``(N, 4)`` of each MAV as ``(x_min, x_max, y_min, y_max)`` metres, when
        it depends on the MAV's scene; None (the default): the motion config's x and y ranges
        for every MAV."""
        return None

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release engine connections or processes."""
