"""Top-down pictures of a scene with the MAV, its camera footprint and its track."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from safeland.backends.base import Backend
from safeland.config import CameraConfig, EnvConfig, MotionConfig
from safeland.sim.camera import footprint_width
from safeland.sim.motion import flight_area
from safeland.sim.scene import Scene

__all__ = ["top_down_view", "footprint_corners", "render_frames"]

_TRACK = (255, 255, 0)
_FOOTPRINT = (255, 255, 255)
_MAV = (30, 144, 255)
_WALL = (0, 0, 0)


def footprint_corners(position: np.ndarray, yaw: float, camera: CameraConfig) -> np.ndarray:
    """World (x, y) of the four corners ``(4, 2)`` of the ground the camera sees."""
    half_w = footprint_width(position[2], camera.fov_deg) / 2.0
    half_h = half_w * camera.height / camera.width
    body = np.array([[-half_w, -half_h], [half_w, -half_h], [half_w, half_h], [-half_w, half_h]])
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    return position[:2] + body @ rot.T


def _draw_line(img, p0, p1, colour, to_px) -> None:
    (r0, c0), (r1, c1) = to_px(p0), to_px(p1)
    n = int(max(abs(r1 - r0), abs(c1 - c0))) + 1
    rr = np.rint(np.linspace(r0, r1, n)).astype(int)
    cc = np.rint(np.linspace(c0, c1, n)).astype(int)
    ok = (rr >= 0) & (rr < img.shape[0]) & (cc >= 0) & (cc < img.shape[1])
    img[rr[ok], cc[ok]] = colour


def top_down_view(
    scene: Scene,
    motion: MotionConfig,
    camera: CameraConfig,
    track: np.ndarray,
    yaw: float,
    size: int = 256,
    margin: float = 5.0,
) -> np.ndarray:
    """An ``(size, size, 3)`` uint8 map of the flyable area seen from above: the scene's
    walls (its own, or ``motion``'s x and y ranges) and ``margin`` metres around them.

    ``track`` is the ``(T, 3)`` history of positions, the last one the MAV's current pose.
    Walls are drawn black, the track yellow, the camera footprint white and the MAV blue.
    """
    wx0, wx1, wy0, wy1 = flight_area(motion, scene.walls)
    x0, x1 = wx0 - margin, wx1 + margin
    y0, y1 = wy0 - margin, wy1 + margin
    span = max(x1 - x0, y1 - y0)
    metres_per_px = span / size
    cols = x0 + (np.arange(size) + 0.5) * metres_per_px
    rows = y0 + span - (np.arange(size) + 0.5) * metres_per_px
    # Sample the mip level whose texels match one map pixel.
    tx, ty = scene.texel_size
    level = int(
        np.clip(np.floor(np.log2(max(metres_per_px / max(tx, ty), 1.0))), 0, scene.mip.levels - 1)
    )
    tex = scene.mip.level(level)
    r, c = scene.world_to_texel(
        np.broadcast_to(cols[None, :], (size, size)), np.broadcast_to(rows[:, None], (size, size))
    )
    r = np.clip((r / 2**level).astype(int), 0, tex.shape[0] - 1)
    c = np.clip((c / 2**level).astype(int), 0, tex.shape[1] - 1)
    img = np.ascontiguousarray(tex[r, c, :3])

    def to_px(p):
        return (y0 + span - p[1]) / metres_per_px - 0.5, (p[0] - x0) / metres_per_px - 0.5

    corners = [(wx0, wy0), (wx1, wy0), (wx1, wy1), (wx0, wy1)]
    for k in range(4):
        _draw_line(img, corners[k], corners[(k + 1) % 4], _WALL, to_px)
    track = np.atleast_2d(np.asarray(track, dtype=np.float64))
    for k in range(len(track) - 1):
        _draw_line(img, track[k, :2], track[k + 1, :2], _TRACK, to_px)
    fp = footprint_corners(track[-1], yaw, camera)
    for k in range(4):
        _draw_line(img, fp[k], fp[(k + 1) % 4], _FOOTPRINT, to_px)
    pr, pc = to_px(track[-1, :2])
    rr, cc = np.mgrid[-3:4, -3:4]
    disk = rr**2 + cc**2 <= 9
    rr, cc = np.rint(pr).astype(int) + rr[disk], np.rint(pc).astype(int) + cc[disk]
    ok = (rr >= 0) & (rr < size) & (cc >= 0) & (cc < size)
    img[rr[ok], cc[ok]] = _MAV
    return img


def render_frames(
    backend: Backend, config: EnvConfig, images: np.ndarray, tracks: Sequence[np.ndarray]
) -> list[np.ndarray]:
    """One ``rgb_array`` frame per MAV of ``backend``: the top-down view of its scene with
    ``tracks[i]`` ``(T, 3)`` (its last row the current position), or its observed camera
    image ``images[i]`` ``(3, H, W)`` as ``(H, W, 3)`` when its ground is no scene (an
    engine)."""
    _, yaw = backend.poses()
    frames = []
    for i, track in enumerate(tracks):
        scene = backend.scene_of(i)
        if scene is None:
            frames.append(np.transpose(images[i], (1, 2, 0)).copy())
        else:
            frames.append(top_down_view(scene, config.motion, config.camera, track, float(yaw[i])))
    return frames
