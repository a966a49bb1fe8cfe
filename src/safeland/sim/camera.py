"""The downward pinhole camera: batched, anti-aliased rendering of image and safe mask.

The image plane is parallel to the floor (thesis 3.4), so every pixel of one frame covers the
same ground area: a square of side :func:`pixel_ground_size`. The kernel picks, per frame, the
mip level whose texels are closest to that size and samples it bilinearly, so a pixel shows
the area average of the ground it covers instead of a shimmering nearest sample.

With ``CameraConfig.relief`` the scene's elevation is drawn too: each pixel's ray is
followed to the heightfield (:data:`RELIEF_ITERATIONS` fixed-point steps, no occlusion) and
sampled at the mip level of the ground size it shows there, so near ground looks larger and a
slope shows as a gradient of texture scale across the view. The MAV's altitude is then its
height above the ground directly below it. :func:`pixel_world_coordinates` and the walls'
clearing keep the flat floor's geometry (their pixels lie where a flat floor would put them).

Image axes: column ``u`` grows to the right, row ``v`` downwards. In the body frame, image
right is body +x and image up is body +y; at yaw 0 they are world +x and +y (a north-up map),
and yaw turns the body frame counter-clockwise about world +z.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from safeland.config import CameraConfig
from safeland.sim.scene import Scene

__all__ = [
    "footprint_width",
    "pixel_ground_size",
    "pixel_world_coordinates",
    "beyond_walls",
    "clear_beyond_walls",
    "render",
    "landable_fraction",
]


def footprint_width(z: np.ndarray | float, fov_deg: float) -> np.ndarray | float:
    """Width in metres of the ground the image spans at altitude ``z``: 2 z tan(fov / 2)."""
    return 2.0 * np.asarray(z) * math.tan(math.radians(fov_deg) / 2.0)


def pixel_ground_size(z: np.ndarray | float, camera: CameraConfig) -> np.ndarray | float:
    """Side in metres of the ground square one pixel covers at altitude ``z``."""
    return footprint_width(z, camera.fov_deg) / camera.width


def pixel_world_coordinates(
    position: np.ndarray, yaw: np.ndarray, camera: CameraConfig
) -> tuple[np.ndarray, np.ndarray]:
    """World (x, y) of every pixel centre, each ``(N, H, W)``, for poses ``(N, 3)``, ``(N,)``.

    The reference geometry of the render kernel, in plain NumPy.
    """
    position = np.atleast_2d(np.asarray(position, dtype=np.float64))
    yaw = np.atleast_1d(np.asarray(yaw, dtype=np.float64))
    s = pixel_ground_size(position[:, 2], camera)[:, None, None]
    u = np.arange(camera.width) + 0.5 - camera.width / 2.0
    v = camera.height / 2.0 - (np.arange(camera.height) + 0.5)
    bx = u[None, None, :] * s
    by = v[None, :, None] * s
    c, sn = np.cos(yaw)[:, None, None], np.sin(yaw)[:, None, None]
    x = position[:, 0, None, None] + c * bx - sn * by
    y = position[:, 1, None, None] + sn * bx + c * by
    return x, y


WALL_TOLERANCE = 1e-6
"""Metres a pixel centre may lie past a wall and still count as inside it."""


@numba.njit(cache=True)
def _clear_beyond_walls_kernel(frames, position, yaw, walls, half_tan):
    """Zero the pixels of ``frames`` ``(K, H, W)`` whose centres lie beyond their frame's
    walls, in place; the geometry of :func:`pixel_world_coordinates`, term for term."""
    k, height, width = frames.shape
    half_diagonal = 0.5 * math.sqrt(width * width + height * height)
    for j in range(k):
        x, y, z = position[j, 0], position[j, 1], position[j, 2]
        s = 2.0 * z * half_tan / width
        x0, x1 = walls[j, 0] - WALL_TOLERANCE, walls[j, 1] + WALL_TOLERANCE
        y0, y1 = walls[j, 2] - WALL_TOLERANCE, walls[j, 3] + WALL_TOLERANCE
        reach = s * half_diagonal  # the footprint's corners, from its centre
        if x - reach >= x0 and x + reach <= x1 and y - reach >= y0 and y + reach <= y1:
            continue
        c, sn = math.cos(yaw[j]), math.sin(yaw[j])
        for v in range(height):
            by = (height / 2.0 - (v + 0.5)) * s
            for u in range(width):
                bx = (u + 0.5 - width / 2.0) * s
                px = x + c * bx - sn * by
                py = y + sn * bx + c * by
                if px < x0 or px > x1 or py < y0 or py > y1:
                    frames[j, v, u] = 0


def clear_beyond_walls(
    frames: np.ndarray,
    position: np.ndarray,
    yaw: np.ndarray,
    camera: CameraConfig,
    walls: np.ndarray,
) -> np.ndarray:
    """Zero, in place, the pixels of ``frames`` ``(N, H, W)`` (e.g. safe masks) that show
    ground beyond the walls, for poses ``(N, 3)``, ``(N,)`` and flight areas ``walls``
    ``(N, 4)`` = ``(x_min, x_max, y_min, y_max)``; returns ``frames``.

    A pixel lies beyond the walls when its centre (:func:`pixel_world_coordinates`) does by
    more than :data:`WALL_TOLERANCE` (a centre on the wall, as at 45 degrees of yaw with the
    MAV against it, stays inside whatever the last bits of the pose). Frames whose footprint
    stays inside their walls are left as they are.
    """
    position = np.ascontiguousarray(position, dtype=np.float64).reshape(-1, 3)
    yaw = np.ascontiguousarray(yaw, dtype=np.float64).reshape(-1)
    walls = np.ascontiguousarray(walls, dtype=np.float64)
    if walls.shape != (len(position), 4):
        walls = np.ascontiguousarray(np.broadcast_to(walls, (len(position), 4)))
    _clear_beyond_walls_kernel(frames, position, yaw, walls, camera.half_tan)
    return frames


def beyond_walls(
    position: np.ndarray, yaw: np.ndarray, camera: CameraConfig, walls: np.ndarray
) -> np.ndarray:
    """Which pixels show ground beyond the walls, ``(N, H, W)`` bool (see
    :func:`clear_beyond_walls`)."""
    inside = np.ones((len(np.atleast_2d(position)), camera.height, camera.width), dtype=np.bool_)
    return ~clear_beyond_walls(inside, position, yaw, camera, walls)


@numba.njit(cache=True, fastmath=True, inline="always")
def _bilinear(data, off, w, h, row, col):
    """Bilinear sample (R, G, B, safe) of one padded mip level at texel coordinates.

    Texel centres sit at .5; coordinates beyond the level repeat its edge.
    """
    r = min(max(row - 0.5, 0.0), h - 1.0)
    c = min(max(col - 0.5, 0.0), w - 1.0)
    r0 = int(r)
    c0 = int(c)
    fr = np.float32(r - r0)
    fc = np.float32(c - c0)
    stride = w + 1
    i0 = off + r0 * stride + c0
    p00 = data[i0]
    p01 = data[i0 + 1]
    p10 = data[i0 + stride]
    p11 = data[i0 + stride + 1]
    one = np.float32(1.0)
    w00 = (one - fr) * (one - fc)
    w01 = (one - fr) * fc
    w10 = fr * (one - fc)
    w11 = fr * fc
    s0 = (
        w00 * np.float32(p00 & 255) + w01 * np.float32(p01 & 255)
        + w10 * np.float32(p10 & 255) + w11 * np.float32(p11 & 255)
    )  # fmt: skip
    s1 = (
        w00 * np.float32((p00 >> 8) & 255) + w01 * np.float32((p01 >> 8) & 255)
        + w10 * np.float32((p10 >> 8) & 255) + w11 * np.float32((p11 >> 8) & 255)
    )  # fmt: skip
    s2 = (
        w00 * np.float32((p00 >> 16) & 255) + w01 * np.float32((p01 >> 16) & 255)
        + w10 * np.float32((p10 >> 16) & 255) + w11 * np.float32((p11 >> 16) & 255)
    )  # fmt: skip
    s3 = (
        w00 * np.float32(p00 >> 24) + w01 * np.float32(p01 >> 24)
        + w10 * np.float32(p10 >> 24) + w11 * np.float32(p11 >> 24)
    )  # fmt: skip
    return s0, s1, s2, s3


@numba.njit(cache=True, fastmath=True, inline="always")
def _store(out_image, out_safe, j, v, u, r, g, b, safe):
    """Write one pixel's sampled colour (rounded) and safe fraction (at most 1)."""
    out_image[j, 0, v, u] = np.int32(r + np.float32(0.5))
    out_image[j, 1, v, u] = np.int32(g + np.float32(0.5))
    out_image[j, 2, v, u] = np.int32(b + np.float32(0.5))
    out_safe[j, v, u] = min(safe * np.float32(1.0 / 255.0), np.float32(1.0))


def _render_rows(
    data, offsets, widths, heights, texel_x, texel_y, x_min, y_max,
    position, yaw, index, half_tan, out_image, out_safe,
):  # fmt: skip
    n = index.shape[0]
    height = out_image.shape[2]
    width = out_image.shape[3]
    levels = offsets.shape[0]
    for job in numba.prange(n * height):
        j = job // height
        v = job - j * height
        b = index[j]
        z = max(position[b, 2], 1e-6)
        s = 2.0 * z * half_tan / width
        # Level of detail: the mip level whose texels are closest in size to one pixel
        # (log2 rounded to nearest), sampled bilinearly: an area average of the pixel.
        lod = math.log2(max(s / max(texel_x, texel_y), 1e-12))
        lvl = min(max(int(math.floor(lod + 0.5)), 0), levels - 1)
        scale = 1.0 / (1 << lvl)
        cy = math.cos(yaw[b])
        sy = math.sin(yaw[b])
        by = (height / 2.0 - (v + 0.5)) * s
        bx0 = (0.5 - width / 2.0) * s
        # Texel coordinates of the row's first pixel and per-column steps at this level.
        gx0 = (position[b, 0] + cy * bx0 - sy * by - x_min) / texel_x * scale
        gy0 = (y_max - (position[b, 1] + sy * bx0 + cy * by)) / texel_y * scale
        dgx = cy * s / texel_x * scale
        dgy = -sy * s / texel_y * scale
        off, w, h = offsets[lvl], widths[lvl], heights[lvl]
        for u in range(width):
            a0, a1, a2, a3 = _bilinear(data, off, w, h, gy0 + u * dgy, gx0 + u * dgx)
            _store(out_image, out_safe, j, v, u, a0, a1, a2, a3)


_render_kernel = numba.njit(cache=True, fastmath=True, parallel=True, nogil=True)(_render_rows)

RELIEF_ITERATIONS = 4
"""Fixed-point steps by which a pixel's ray finds where it meets the heightfield: each moves
the ground point to where the ray is at the height found under the last one. Measured on 40
views (0.7-12 m up) of one scene per family, four steps put all but 0.1 % (meadow, farmland)
to 2.5 % (glacier: crevasse walls) of the pixels within one pixel of where 30 steps put
them; one step leaves 2-13 % off. Steep walls (crevasses, kerbs, objects' sides) are drawn
approximately: no ray marching, no occlusion."""
RELIEF_MIN_DEPTH = 0.05
"""Least height in metres of the camera above the ground a ray meets: ground that rises to
the camera is drawn as if just below it."""


@numba.njit(cache=True, fastmath=True, inline="always")
def _height_at(elev, row, col):
    """Bilinear height of the ``(H, W)`` elevation at texel coordinates (centres at .5; the
    edge repeated beyond it)."""
    h, w = elev.shape
    r = min(max(row - 0.5, 0.0), h - 1.0)
    c = min(max(col - 0.5, 0.0), w - 1.0)
    r0 = min(int(r), h - 2) if h > 1 else 0
    c0 = min(int(c), w - 2) if w > 1 else 0
    fr = r - r0
    fc = c - c0
    r1 = r0 + 1 if h > 1 else 0
    c1 = c0 + 1 if w > 1 else 0
    top = (1.0 - fc) * elev[r0, c0] + fc * elev[r0, c1]
    bottom = (1.0 - fc) * elev[r1, c0] + fc * elev[r1, c1]
    return (1.0 - fr) * top + fr * bottom


def _render_relief_rows(
    data, offsets, widths, heights, texel_x, texel_y, x_min, y_max, elev,
    position, yaw, index, half_tan, out_image, out_safe,
):  # fmt: skip
    """:func:`_render_rows` with the relief drawn: each pixel's ray is followed to where it
    meets the heightfield ``elev`` (relative to the ground below the MAV, which lies at the
    MAV's altitude under it), and sampled at the mip level of the ground size it shows there."""
    n = index.shape[0]
    height = out_image.shape[2]
    width = out_image.shape[3]
    levels = offsets.shape[0]
    texel = max(texel_x, texel_y)
    for job in numba.prange(n * height):
        j = job // height
        v = job - j * height
        b = index[j]
        px = position[b, 0]
        py = position[b, 1]
        z = max(position[b, 2], 1e-6)
        k = 2.0 * half_tan / width  # ground size of one pixel per metre of depth
        cy = math.cos(yaw[b])
        sy = math.sin(yaw[b])
        below = _height_at(elev, (y_max - py) / texel_y, (px - x_min) / texel_x)
        uy = (height / 2.0 - (v + 0.5)) * k
        for u in range(width):
            ux = (u + 0.5 - width / 2.0) * k
            wx = cy * ux - sy * uy  # world offset of the ray per metre of depth
            wy = sy * ux + cy * uy
            depth = z
            for _ in range(RELIEF_ITERATIONS):
                gx = px + wx * depth
                gy = py + wy * depth
                rise = _height_at(elev, (y_max - gy) / texel_y, (gx - x_min) / texel_x) - below
                depth = max(z - rise, RELIEF_MIN_DEPTH)
            gx = px + wx * depth
            gy = py + wy * depth
            lod = math.log2(max(depth * k / texel, 1e-12))
            lvl = min(max(int(math.floor(lod + 0.5)), 0), levels - 1)
            scale = 1.0 / (1 << lvl)
            off, w, h = offsets[lvl], widths[lvl], heights[lvl]
            a0, a1, a2, a3 = _bilinear(
                data, off, w, h, (y_max - gy) / texel_y * scale, (gx - x_min) / texel_x * scale
            )
            _store(out_image, out_safe, j, v, u, a0, a1, a2, a3)


_render_relief_kernel = numba.njit(cache=True, fastmath=True, parallel=True, nogil=True)(
    _render_relief_rows
)
PARALLEL_MIN_FRAMES = 8
"""Batches smaller than this render on the calling thread alone (numba threads set to 1):
waking worker threads costs more than a few 64 x 64 frames, and on a busy machine much more.
(A separate non-parallel compilation is not used: it ran 6x slower per frame, and a second
dispatcher over the same function would share its on-disk cache entry.)"""


def render(
    scene: Scene,
    position: np.ndarray,
    yaw: np.ndarray,
    camera: CameraConfig,
    index: np.ndarray | None = None,
    out_image: np.ndarray | None = None,
    out_safe: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Render camera images and safe masks for a batch of poses in one compiled call.

    Args:
        scene: the ground to look at.
        position: ``(N, 3)`` float64 world positions (x, y, z) in metres.
        yaw: ``(N,)`` yaw in radians.
        camera: field of view and resolution.
        index: which poses to render (default all); output row ``j`` is pose ``index[j]``.
        out_image, out_safe: optional preallocated outputs, written in place.

    Returns:
        ``image`` ``(K, 3, H, W)`` uint8 (channel-first) and ``safe`` ``(K, H, W)`` float32,
        the area-averaged safe fraction of each pixel in [0, 1].
    """
    position = np.ascontiguousarray(position, dtype=np.float64).reshape(-1, 3)
    yaw = np.ascontiguousarray(yaw, dtype=np.float64).reshape(-1)
    if index is None:
        index = np.arange(position.shape[0], dtype=np.int64)
    else:
        index = np.ascontiguousarray(index, dtype=np.int64).reshape(-1)
    k = index.shape[0]
    shape = (k, 3, camera.height, camera.width)
    if out_image is None:
        out_image = np.empty(shape, dtype=np.uint8)
    if out_safe is None:
        out_safe = np.empty((k, camera.height, camera.width), dtype=np.float32)
    if out_image.shape != shape or out_safe.shape != (k, camera.height, camera.width):
        raise ValueError(
            f"render outputs must have shapes {shape} and {(k, camera.height, camera.width)}, "
            f"got {out_image.shape} and {out_safe.shape}"
        )
    tx, ty = scene.texel_size
    mip = scene.mip
    threads = numba.get_num_threads()
    if k < PARALLEL_MIN_FRAMES and threads > 1:
        numba.set_num_threads(1)
    try:
        if camera.relief and scene.elevation is not None:
            _render_relief_kernel(
                mip.data, mip.offsets, mip.widths, mip.heights, float(tx), float(ty),
                scene.extent[0], scene.extent[3], scene.elevation, position, yaw, index,
                camera.half_tan, out_image, out_safe,
            )  # fmt: skip
        else:
            _render_kernel(
                mip.data, mip.offsets, mip.widths, mip.heights, float(tx), float(ty),
                scene.extent[0], scene.extent[3], position, yaw, index, camera.half_tan,
                out_image, out_safe,
            )  # fmt: skip
    finally:
        if numba.get_num_threads() != threads:
            numba.set_num_threads(threads)
    return out_image, out_safe


def landable_fraction(safe: np.ndarray) -> np.ndarray:
    """l (thesis 4.2.1): the fraction of the image that shows safe ground, per frame ``(N,)``."""
    l = safe.reshape(safe.shape[0], -1).mean(axis=1, dtype=np.float64)
    return np.clip(l, 0.0, 1.0)
