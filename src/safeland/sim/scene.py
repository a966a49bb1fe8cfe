"""Scenes: an RGB texture, its safe-ground mask, and the metric extent they cover.

Texture convention (that of an orthophoto): row 0 is the northern edge (largest y), column 0
the western edge (smallest x). Beyond the texture the ground repeats its edge texels, so a
scene should be framed by unsafe ground (the built-in ones are).

A :class:`Scene` carries an area-averaged mip pyramid of texture and safe mask, so the
camera can show the mean of the ground a pixel covers at any altitude. The scenes themselves
(the checkerboard, the procedural families, scene files) and the names that pick them are
:mod:`safeland.sim.scenes`'.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba
import numpy as np

from safeland.config import ConfigError

__all__ = ["Scene", "MipPyramid", "build_mip_pyramid", "check_walls"]


@dataclass(frozen=True, eq=False)
class MipPyramid:
    """All mip levels of a scene packed into one flat buffer for the render kernel.

    Each texel is one little-endian uint32 holding R, G, B and the safe fraction x 255.
    Level ``k`` has texels ``2**k`` times the size of level 0's; odd sizes are padded by
    repeating the edge, so a level's extent can exceed the scene's by one coarse texel. Each
    stored level carries one extra row and column (the edge repeated) so that the bilinear
    kernel needs no second clamp.
    """

    data: np.ndarray
    """Flat uint32 buffer holding every level, row-major, ``(heights+1) x (widths+1)`` each."""
    offsets: np.ndarray
    """Start of each level in ``data`` (int64, one per level)."""
    widths: np.ndarray
    """Texels per row of each level, without the padding column (int64)."""
    heights: np.ndarray
    """Rows of each level, without the padding row (int64)."""

    @property
    def levels(self) -> int:
        return len(self.offsets)

    def level(self, k: int) -> np.ndarray:
        """Level ``k`` as an ``(H, W, 4)`` uint8 array (R, G, B, safe x 255)."""
        h, w = int(self.heights[k]), int(self.widths[k])
        start = int(self.offsets[k])
        packed = self.data[start : start + (h + 1) * (w + 1)].reshape(h + 1, w + 1)[:h, :w]
        return np.ascontiguousarray(packed).view(np.uint8).reshape(h, w, 4)


def mip_level_sizes(height: int, width: int) -> list[tuple[int, int]]:
    """(rows, texels per row) of each mip level of an ``height x width`` texture, level 0
    first, halving (odd sizes rounded up) down to one texel."""
    sizes = [(height, width)]
    while height > 1 or width > 1:
        height, width = (height + 1) // 2, (width + 1) // 2
        sizes.append((height, width))
    return sizes


@numba.njit(cache=True, nogil=True, inline="always")
def _pack_texel(r, g, b, a):  # pragma: no cover
    """R, G, B and the safe fraction x 255 (each already in 0-255) as one uint32."""
    return np.uint32(r) | (np.uint32(g) << 8) | (np.uint32(b) << 16) | (np.uint32(a) << 24)


@numba.njit(cache=True, nogil=True, inline="always")
def _rounded(v):  # pragma: no cover
    """A level's float32 value stored as a byte: rounded half to even, clipped to 0-255."""
    return np.uint8(min(max(np.rint(v), np.float32(0.0)), np.float32(255.0)))


@numba.njit(cache=True, nogil=True)
def _fill_mip_pyramid(texture, safe, data, offsets, widths, heights):  # pragma: no cover
    """Write every level into ``data`` (see :class:`MipPyramid`). A level's texel is the
    float32 mean ``0.25 * (a + b + c + d)`` of the previous level's unrounded 2 x 2 block
    (the last row or column repeated where a size is odd), stored rounded half to even."""
    h, w = texture.shape[0], texture.shape[1]
    for i in range(h + 1):  # level 0: the texture and mask as they are
        si = min(i, h - 1)
        for j in range(w + 1):
            sj = min(j, w - 1)
            alpha = 255 if safe[si, sj] else 0
            data[i * (w + 1) + j] = _pack_texel(
                texture[si, sj, 0], texture[si, sj, 1], texture[si, sj, 2], alpha
            )
    quarter = np.float32(0.25)
    previous = np.empty((1, 1, 4), dtype=np.float32)
    for k in range(1, len(offsets)):
        lh, lw, ph, pw = heights[k], widths[k], heights[k - 1], widths[k - 1]
        current = np.empty((lh, lw, 4), dtype=np.float32)
        for i in range(lh):
            i0, i1 = 2 * i, min(2 * i + 1, ph - 1)
            for j in range(lw):
                j0, j1 = 2 * j, min(2 * j + 1, pw - 1)
                for c in range(4):
                    if k == 1:  # level 0's values are the bytes (sums of four are exact)
                        if c < 3:
                            a, b = np.float32(texture[i0, j0, c]), np.float32(texture[i1, j0, c])
                            d, e = np.float32(texture[i0, j1, c]), np.float32(texture[i1, j1, c])
                        else:
                            a = np.float32(255.0) if safe[i0, j0] else np.float32(0.0)
                            b = np.float32(255.0) if safe[i1, j0] else np.float32(0.0)
                            d = np.float32(255.0) if safe[i0, j1] else np.float32(0.0)
                            e = np.float32(255.0) if safe[i1, j1] else np.float32(0.0)
                    else:
                        a, b = previous[i0, j0, c], previous[i1, j0, c]
                        d, e = previous[i0, j1, c], previous[i1, j1, c]
                    current[i, j, c] = quarter * (((a + b) + d) + e)
        start = offsets[k]
        for i in range(lh + 1):
            si = min(i, lh - 1)
            for j in range(lw + 1):
                sj = min(j, lw - 1)
                data[start + i * (lw + 1) + j] = _pack_texel(
                    _rounded(current[si, sj, 0]), _rounded(current[si, sj, 1]),
                    _rounded(current[si, sj, 2]), _rounded(current[si, sj, 3]),
                )  # fmt: skip
        previous = current


def build_mip_pyramid(texture: np.ndarray, safe: np.ndarray) -> MipPyramid:
    """The area-averaged mip pyramid of a texture and its safe mask, down to one texel."""
    sizes = mip_level_sizes(texture.shape[0], texture.shape[1])
    heights = np.array([lh for lh, _ in sizes], dtype=np.int64)
    widths = np.array([lw for _, lw in sizes], dtype=np.int64)
    stored = (heights + 1) * (widths + 1)
    offsets = np.concatenate([[0], np.cumsum(stored)[:-1]]).astype(np.int64)
    data = np.empty(int(stored.sum()), dtype=np.uint32)
    _fill_mip_pyramid(np.ascontiguousarray(texture, dtype=np.uint8),
                      np.ascontiguousarray(safe, dtype=np.bool_), data, offsets, widths,
                      heights)  # fmt: skip
    return MipPyramid(data=data, offsets=offsets, widths=widths, heights=heights)


@dataclass(frozen=True, eq=False)
class Scene:
    """A flat scene: what the ground looks like and where it is safe to land."""

    texture: np.ndarray
    """``(H, W, 3)`` uint8 RGB; row 0 is the northern (max y) edge."""
    safe: np.ndarray
    """``(H, W)`` bool, True where landing is safe; same pixels as ``texture``."""
    extent: tuple[float, float, float, float]
    """``(x_min, x_max, y_min, y_max)`` in metres covered by the texture."""
    name: str = "scene"
    """Human-readable name, e.g. ``checkerboard`` or ``urban:17``."""
    elevation: np.ndarray | None = None
    """Optional ``(H, W)`` float32 ground height in metres on the texture's texels (the
    relief a family's slope and roughness criterion used). The camera draws it with
    ``CameraConfig.relief``; otherwise it treats the floor as flat, and the relief only
    shades the texture."""
    walls: tuple[float, float, float, float] | None = None
    """The scene's own flight area ``(x_min, x_max, y_min, y_max)`` in metres (walls, reset
    area and fence), e.g. from a scene file's ``walls``; None: the motion config's x and y
    ranges (the thesis's +-15 m by default)."""
    mip: MipPyramid = field(init=False, repr=False)

    def __post_init__(self) -> None:
        tex, safe = np.asarray(self.texture), np.asarray(self.safe)
        if tex.ndim != 3 or tex.shape[2] != 3 or tex.dtype != np.uint8:
            raise ConfigError(
                f"Scene.texture must be an (H, W, 3) uint8 array, got shape {tex.shape} "
                f"dtype {tex.dtype}"
            )
        if safe.shape != tex.shape[:2]:
            raise ConfigError(
                f"Scene.safe must have the texture's size {tex.shape[:2]}, got {safe.shape}"
            )
        if safe.dtype != np.bool_:
            raise ConfigError(f"Scene.safe must be a bool array, got dtype {safe.dtype}")
        x0, x1, y0, y1 = (float(v) for v in self.extent)
        if not (x1 > x0 and y1 > y0):
            raise ConfigError(
                f"Scene.extent must be (x_min, x_max, y_min, y_max) with max > min, "
                f"got {self.extent}"
            )
        object.__setattr__(self, "texture", np.ascontiguousarray(tex))
        object.__setattr__(self, "safe", np.ascontiguousarray(safe))
        object.__setattr__(self, "extent", (x0, x1, y0, y1))
        if self.elevation is not None:
            elev = np.asarray(self.elevation, dtype=np.float32)
            if elev.shape != tex.shape[:2]:
                raise ConfigError(
                    f"Scene.elevation must have the texture's size {tex.shape[:2]}, "
                    f"got {elev.shape}"
                )
            object.__setattr__(self, "elevation", elev)
        if self.walls is not None:
            object.__setattr__(self, "walls", check_walls(self.walls, "Scene.walls"))
        object.__setattr__(self, "mip", build_mip_pyramid(tex, safe))

    @property
    def texel_size(self) -> tuple[float, float]:
        """Metres per texel along x and along y at mip level 0."""
        x0, x1, y0, y1 = self.extent
        return (x1 - x0) / self.texture.shape[1], (y1 - y0) / self.texture.shape[0]

    def world_to_texel(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Continuous (row, col) texel coordinates of world points; texel centres at +0.5."""
        x0, _, _, y1 = self.extent
        tx, ty = self.texel_size
        return (y1 - np.asarray(y)) / ty, (np.asarray(x) - x0) / tx

    def safe_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Whether the ground at world points is safe (nearest texel, edge repeated)."""
        row, col = self.world_to_texel(x, y)
        r = np.clip(np.floor(row).astype(np.int64), 0, self.safe.shape[0] - 1)
        c = np.clip(np.floor(col).astype(np.int64), 0, self.safe.shape[1] - 1)
        return self.safe[r, c]


def check_walls(walls, field_name: str) -> tuple[float, float, float, float]:
    """``walls`` as ``(x_min, x_max, y_min, y_max)`` floats. Accepts that tuple,
    ``[[x_min, x_max], [y_min, y_max]]`` or a half-width ``h`` (for ``[-h, h]`` on both axes);
    anything else raises :class:`ConfigError` naming ``field_name``."""
    allowed = (
        "[[x_min, x_max], [y_min, y_max]] in metres with min < max, or a half-width > 0 "
        "(walls at +-half-width)"
    )
    try:
        if isinstance(walls, bool):
            raise TypeError(walls)
        if isinstance(walls, (int, float)):
            h = float(walls)
            values = (-h, h, -h, h)
        else:
            flat = np.asarray(walls, dtype=np.float64).ravel()
            if flat.size != 4:
                raise ValueError(walls)
            values = tuple(float(v) for v in flat)
    except (TypeError, ValueError):
        raise ConfigError(f"{field_name} must be {allowed}, got {walls!r}") from None
    x0, x1, y0, y1 = values
    if not (np.isfinite(values).all() and x0 < x1 and y0 < y1):
        raise ConfigError(f"{field_name} must be {allowed}, got {walls!r}")
    return x0, x1, y0, y1
