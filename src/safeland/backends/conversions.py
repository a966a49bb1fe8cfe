"""Unit and axis conversions at the engine boundary, as small pure functions.

safeland's world frame: metres, x east, y north, z up (altitude above the floor), right-handed;
yaw in radians counter-clockwise about +z from +x. The downward camera's image right is body
+x and image up is body +y (see :mod:`safeland.sim.camera`).

Unreal Engine (UnrealCV): centimetres, left-handed, x forward, y right, z up; rotations are
``(pitch, yaw, roll)`` in degrees, yaw clockwise seen from above. A camera pitched -90 degrees
looks straight down with its forward axis at the top of the image, so safeland's image up
(body +y) must be the camera's forward axis: ``unreal_yaw = -90 - degrees(yaw)``.

AirSim: metres, NED (x north, y east, z down) relative to an origin; yaw clockwise from north.
The ``bottom_center`` camera's image top is the vehicle's nose, so the nose points along body
+y: ``ned_yaw = -yaw``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "CM_PER_M",
    "DOWNWARD_PITCH_DEG",
    "world_to_unreal_location",
    "unreal_to_world_location",
    "world_yaw_to_unreal_rotation",
    "unreal_rotation_to_world_yaw",
    "world_to_ned",
    "ned_to_world",
    "vector_to_ned",
    "world_yaw_to_ned_yaw",
    "ned_yaw_to_world_yaw",
    "yaw_to_quaternion_wxyz",
    "quaternion_wxyz_to_yaw",
    "wrap_angle",
]

CM_PER_M = 100.0
"""Unreal units are centimetres."""
DOWNWARD_PITCH_DEG = -90.0
"""Unreal pitch of a camera looking straight down (thesis: ``pitch -90``)."""


def wrap_angle(angle: float) -> float:
    """``angle`` in radians wrapped to [0, 2 pi)."""
    return float(angle % (2.0 * math.pi))


def world_to_unreal_location(position: np.ndarray) -> np.ndarray:
    """safeland metres ``(..., 3)`` (x east, y north, z up) to Unreal centimetres (x, -y, z)."""
    p = np.asarray(position, dtype=np.float64)
    return np.stack([p[..., 0], -p[..., 1], p[..., 2]], axis=-1) * CM_PER_M


def unreal_to_world_location(location_cm: np.ndarray) -> np.ndarray:
    """Inverse of :func:`world_to_unreal_location`: Unreal centimetres to safeland metres."""
    u = np.asarray(location_cm, dtype=np.float64) / CM_PER_M
    return np.stack([u[..., 0], -u[..., 1], u[..., 2]], axis=-1)


def world_yaw_to_unreal_rotation(yaw: float) -> tuple[float, float, float]:
    """Unreal ``(pitch, yaw, roll)`` degrees of the downward camera at safeland ``yaw``.

    Pitch -90 (straight down), roll 0, and the camera's forward axis (image top) along body
    +y, i.e. ``unreal_yaw = -90 - degrees(yaw)``, wrapped to (-180, 180].
    """
    u = -90.0 - math.degrees(yaw)
    u = (u + 180.0) % 360.0 - 180.0
    if u == -180.0:
        u = 180.0
    return (DOWNWARD_PITCH_DEG, u, 0.0)


def unreal_rotation_to_world_yaw(unreal_yaw_deg: float) -> float:
    """Inverse of :func:`world_yaw_to_unreal_rotation` for the yaw: radians in [0, 2 pi)."""
    return wrap_angle(math.radians(-90.0 - unreal_yaw_deg))


def vector_to_ned(vector: np.ndarray) -> np.ndarray:
    """A safeland world-frame vector ``(..., 3)`` (x east, y north, z up), e.g. a velocity or
    the wind in m/s, in AirSim's NED axes: (y, x, -z). The swap is its own inverse, so it also
    takes an NED vector back to safeland's axes."""
    v = np.asarray(vector, dtype=np.float64)
    return np.stack([v[..., 1], v[..., 0], -v[..., 2]], axis=-1)


def world_to_ned(position: np.ndarray, origin_ned: tuple[float, float, float]) -> np.ndarray:
    """safeland metres ``(..., 3)`` to AirSim NED metres: (y, x, -z) plus the NED position of
    safeland's origin (the floor point below it)."""
    return vector_to_ned(position) + np.asarray(origin_ned, dtype=np.float64)


def ned_to_world(ned: np.ndarray, origin_ned: tuple[float, float, float]) -> np.ndarray:
    """Inverse of :func:`world_to_ned`."""
    return vector_to_ned(np.asarray(ned, dtype=np.float64) - np.asarray(origin_ned, np.float64))


def world_yaw_to_ned_yaw(yaw: float) -> float:
    """AirSim yaw (radians, clockwise from north) that points the nose along body +y."""
    return -float(yaw)


def ned_yaw_to_world_yaw(ned_yaw: float) -> float:
    """Inverse of :func:`world_yaw_to_ned_yaw`, wrapped to [0, 2 pi)."""
    return wrap_angle(-ned_yaw)


def yaw_to_quaternion_wxyz(ned_yaw: float) -> tuple[float, float, float, float]:
    """Unit quaternion ``(w, x, y, z)`` of a rotation by ``ned_yaw`` about NED +z (down)."""
    return (math.cos(ned_yaw / 2.0), 0.0, 0.0, math.sin(ned_yaw / 2.0))


def quaternion_wxyz_to_yaw(w: float, x: float, y: float, z: float) -> float:
    """Yaw (radians, about NED +z) of a quaternion ``(w, x, y, z)``, in (-pi, pi]."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
