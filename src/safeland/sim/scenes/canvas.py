"""Raster tools shared by the procedural scene families: NumPy and one numba kernel, metres
in, texels out.

A :class:`Canvas` is a square of ground ``size`` metres wide centred on the origin, sampled at
``texels_per_metre``; row 0 is the northern edge (max y), as every :class:`~safeland.sim.scene
.Scene` texture is. Shapes are given in world metres and painted into windowed slices only, so
a scene with hundreds of objects stays fast.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

__all__ = [
    "Canvas",
    "fractal_noise",
    "box_filter",
    "hillshade",
    "slope_degrees",
    "roughness",
    "footprint_unsafe",
    "footprint_slope",
    "dilate",
    "shade",
    "fill",
    "cast_shadow",
    "tree",
]


@dataclass(frozen=True)
class Canvas:
    """Texel grid of a square scene: ``n`` x ``n`` texels over ``[-size/2, size/2]^2`` m."""

    size: float
    """Side of the ground in metres."""
    texels_per_metre: float
    """Texels per metre."""

    @property
    def n(self) -> int:
        return max(2, int(round(self.size * self.texels_per_metre)))

    @property
    def texel(self) -> float:
        """Side of one texel in metres."""
        return self.size / self.n

    @property
    def extent(self) -> tuple[float, float, float, float]:
        h = self.size / 2.0
        return (-h, h, -h, h)

    def window(
        self, cx: float, cy: float, radius: float
    ) -> tuple[slice, slice, np.ndarray, np.ndarray] | None:
        """Slices of the texels within ``radius`` m (a square) of (cx, cy), with the world x
        ``(1, w)`` and y ``(h, 1)`` of their centres; None when the square misses the canvas."""
        n, t, h = self.n, self.texel, self.size / 2.0
        c0 = max(0, int(math.floor((cx - radius + h) / t)))
        c1 = min(n, int(math.ceil((cx + radius + h) / t)) + 1)
        r0 = max(0, int(math.floor((h - (cy + radius)) / t)))
        r1 = min(n, int(math.ceil((h - (cy - radius)) / t)) + 1)
        if c0 >= c1 or r0 >= r1:
            return None
        xs = (-h + (np.arange(c0, c1) + 0.5) * t)[None, :]
        ys = (h - (np.arange(r0, r1) + 0.5) * t)[:, None]
        return slice(r0, r1), slice(c0, c1), xs, ys

    def index(self, x: float, y: float) -> tuple[int, int]:
        """Row and column of the texel holding the point (x, y) m, clamped to the canvas."""
        n, t, h = self.n, self.texel, self.size / 2.0
        row = min(n - 1, max(0, int((h - y) / t)))
        col = min(n - 1, max(0, int((x + h) / t)))
        return row, col

    def coords(self) -> tuple[np.ndarray, np.ndarray]:
        """World x ``(1, n)`` and y ``(n, 1)`` of every texel centre."""
        h, t = self.size / 2.0, self.texel
        centres = -h + (np.arange(self.n) + 0.5) * t
        return centres[None, :], centres[::-1][:, None]

    # -- shapes: each returns (rows, cols, inside-mask) of a window, or None ---------------
    def disc(self, cx: float, cy: float, r: float):
        w = self.window(cx, cy, r)
        if w is None:
            return None
        rs, cs, xs, ys = w
        return rs, cs, (xs - cx) ** 2 + (ys - cy) ** 2 <= r * r

    def blob(self, rng: np.random.Generator, cx: float, cy: float, r: float, wobble: float = 0.3):
        """An irregular round shape: a disc whose radius varies with angle by up to
        ``wobble`` (a fraction), from four random Fourier harmonics."""
        w = self.window(cx, cy, r * (1.0 + wobble))
        if w is None:
            return None
        rs, cs, xs, ys = w
        ang = np.arctan2(ys - cy, xs - cx)
        rad = np.ones_like(ang)
        amps = rng.uniform(0.0, wobble / 2.0, 4)
        phases = rng.uniform(0.0, 2 * np.pi, 4)
        for k in range(4):
            rad = rad + amps[k] * np.sin((k + 2) * ang + phases[k])
        return rs, cs, np.hypot(xs - cx, ys - cy) <= r * rad

    def rect(self, cx: float, cy: float, w: float, h: float, angle: float = 0.0):
        """A ``w`` x ``h`` m rectangle centred on (cx, cy), turned ``angle`` rad CCW; the mask
        and the rectangle-frame coordinates (u along w, v along h) of its texels."""
        win = self.window(cx, cy, 0.5 * math.hypot(w, h))
        if win is None:
            return None
        rs, cs, xs, ys = win
        c, s = math.cos(angle), math.sin(angle)
        u = (xs - cx) * c + (ys - cy) * s
        v = -(xs - cx) * s + (ys - cy) * c
        return rs, cs, (np.abs(u) <= w / 2) & (np.abs(v) <= h / 2), u, v

    def box(self, x0: float, x1: float, y0: float, y1: float):
        """Slices of the texels whose centres may lie in ``[x0, x1] x [y0, y1]`` m, with their
        world x ``(1, w)`` and y ``(h, 1)``; None when the box misses the canvas."""
        n, t, h = self.n, self.texel, self.size / 2.0
        c0 = max(0, int(math.floor((x0 + h) / t)))
        c1 = min(n, int(math.ceil((x1 + h) / t)) + 1)
        r0 = max(0, int(math.floor((h - y1) / t)))
        r1 = min(n, int(math.ceil((h - y0) / t)) + 1)
        if c0 >= c1 or r0 >= r1:
            return None
        xs = (-h + (np.arange(c0, c1) + 0.5) * t)[None, :]
        ys = (h - (np.arange(r0, r1) + 0.5) * t)[:, None]
        return slice(r0, r1), slice(c0, c1), xs, ys

    def polyline_distance(self, points: np.ndarray, reach: float):
        """Distance in metres from texels to the polyline ``points`` ``(K, 2)``, exact within
        ``reach`` m of it (farther texels may hold ``inf``): (rows, cols, distance) over the
        polyline's bounding box grown by ``reach``."""
        points = np.asarray(points, dtype=np.float64)
        lo, hi = points.min(axis=0) - reach, points.max(axis=0) + reach
        win = self.box(lo[0], hi[0], lo[1], hi[1])
        if win is None:
            return None
        rs, cs, _, _ = win
        dist = np.full((rs.stop - rs.start, cs.stop - cs.start), np.inf, dtype=np.float32)
        for (x0, y0), (x1, y1) in zip(points[:-1], points[1:], strict=True):
            seg_win = self.box(
                min(x0, x1) - reach, max(x0, x1) + reach, min(y0, y1) - reach, max(y0, y1) + reach
            )
            if seg_win is None:
                continue
            srs, scs, xs, ys = seg_win
            xs, ys = xs.astype(np.float32), ys.astype(np.float32)
            dx, dy = x1 - x0, y1 - y0
            seg = max(dx * dx + dy * dy, 1e-12)
            t = np.clip(((xs - x0) * dx + (ys - y0) * dy) * np.float32(1.0 / seg), 0.0, 1.0)
            d = np.hypot(xs - x0 - t * np.float32(dx), ys - y0 - t * np.float32(dy))
            sub = dist[srs.start - rs.start : srs.stop - rs.start,
                       scs.start - cs.start : scs.stop - cs.start]  # fmt: skip
            np.minimum(sub, d, out=sub)
        return rs, cs, dist


def _interp_weights(n_out: int, n_grid: int, offset: float) -> tuple[np.ndarray, np.ndarray]:
    """Indices ``(n_out,)`` of the coarse grid node below each texel and the smoothstep
    weight ``(n_out,)`` of the node above it."""
    pos = (np.arange(n_out) + 0.5) / n_out * (n_grid - 1 - 1e-9) * (1 - offset) + offset * 0.5
    i0 = np.floor(pos).astype(np.int64)
    f = (pos - i0).astype(np.float32)
    return i0, f * f * (3.0 - 2.0 * f)


def _upsample(grid: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """A coarse ``(g, g)`` grid interpolated smoothly onto ``(n, n)`` texels, separably and
    without BLAS (whose threads thrash on a busy machine)."""
    g = grid.shape[0]
    r0, fr = _interp_weights(n, g, rng.uniform(0.0, 1.0) / g)
    c0, fc = _interp_weights(n, g, rng.uniform(0.0, 1.0) / g)
    r1, c1 = np.minimum(r0 + 1, g - 1), np.minimum(c0 + 1, g - 1)
    rows = grid[r0] * (1.0 - fr)[:, None] + grid[r1] * fr[:, None]  # (n, g)
    return rows[:, c0] * (1.0 - fc) + rows[:, c1] * fc


def fractal_noise(
    rng: np.random.Generator,
    canvas: Canvas,
    feature: float,
    octaves: int = 4,
    persistence: float = 0.5,
) -> np.ndarray:
    """Smooth value noise, ``(n, n)`` float32 of roughly unit standard deviation.

    The first octave has features about ``feature`` metres across; each further octave halves
    the size and scales the amplitude by ``persistence``.
    """
    n = canvas.n
    out = np.zeros((n, n), dtype=np.float32)
    amp, total = 1.0, 0.0
    cells = canvas.size / feature
    for _ in range(octaves):
        g = max(2, int(math.ceil(cells)) + 2)
        grid = rng.standard_normal((g, g), dtype=np.float32)
        out += np.float32(amp) * _upsample(grid, n, rng)
        total += amp * amp
        amp *= persistence
        cells *= 2.0
        if canvas.size / cells < 2.0 * canvas.texel:
            break
    out *= np.float32(1.0 / (math.sqrt(total) * 0.6))
    return out


@numba.njit(cache=True)
def _box_filter_kernel(a: np.ndarray, radius: int) -> np.ndarray:  # pragma: no cover - numba
    """:func:`box_filter` of float64 ``a``: the edge-padded array's column-wise running sums,
    their differences ``k`` rows apart, the same along rows, divided by ``k * k``. The sums
    run in the order NumPy's ``cumsum`` takes, so the result is NumPy's to the bit."""
    h, w = a.shape
    k = 2 * radius + 1
    hp, wp = h + 2 * radius, w + 2 * radius
    col = np.empty((hp, wp))
    for i in range(hp):
        ai = min(max(i - radius, 0), h - 1)
        for j in range(wp):
            v = a[ai, min(max(j - radius, 0), w - 1)]
            col[i, j] = v if i == 0 else col[i - 1, j] + v
    out = np.empty((h, w))
    run = np.empty(wp)
    kk = k * k
    for i in range(h):
        for j in range(wp):
            v = col[i + k - 1, j] - (col[i - 1, j] if i > 0 else 0.0)
            run[j] = v if j == 0 else run[j - 1] + v
        for j in range(w):
            out[i, j] = (run[j + k - 1] - (run[j - 1] if j > 0 else 0.0)) / kk
    return out


def box_filter(a: np.ndarray, radius: int) -> np.ndarray:
    """Mean over the ``(2 radius + 1)`` square around each element (edges repeated), as
    float64 for float64 ``a`` and float32 otherwise."""
    if radius <= 0:
        return a.astype(np.float32, copy=True)
    out = _box_filter_kernel(np.ascontiguousarray(a, dtype=np.float64), int(radius))
    return out if a.dtype == np.float64 else out.astype(np.float32)


def dilate(mask: np.ndarray, radius: float, canvas: Canvas) -> np.ndarray:
    """``mask`` grown by ``radius`` metres (a square structuring element)."""
    r = int(math.ceil(radius / canvas.texel))
    if r <= 0:
        return mask.copy()
    return box_filter(mask.astype(np.float32), r) > 1e-6


def _gradient(height: np.ndarray, texel: float) -> tuple[np.ndarray, np.ndarray]:
    """dz/dx and dz/dy of a heightmap (row 0 north, so +y is up the rows)."""
    gy, gx = np.gradient(height.astype(np.float32), texel)
    return gx, -gy


def slope_degrees(height: np.ndarray, canvas: Canvas) -> np.ndarray:
    """Slope of the ground in degrees from a heightmap in metres."""
    gx, gy = _gradient(height, canvas.texel)
    return np.degrees(np.arctan(np.hypot(gx, gy)))


def roughness(height: np.ndarray, canvas: Canvas, footprint: float) -> np.ndarray:
    """Standard deviation in metres of the height about its best plane within a
    ``footprint``-wide square: the roughness cost of Forster et al.'s elevation-map
    landing-site detection (thesis 1.2). A tilted plane alone has roughness 0.

    The plane's share of the variance is ``|grad|^2 L^2 / 12`` for a square of side ``L``
    with the window's mean gradient ``grad``.
    """
    r = max(1, int(round(footprint / canvas.texel / 2.0)))
    side = (2 * r + 1) * canvas.texel
    h64 = height.astype(np.float64)
    mean = box_filter(h64, r).astype(np.float64)
    var = box_filter(h64 * h64, r) - mean * mean
    gx, gy = _gradient(height, canvas.texel)
    gx, gy = box_filter(gx, r), box_filter(gy, r)
    plane = (gx.astype(np.float64) ** 2 + gy.astype(np.float64) ** 2) * side * side / 12.0
    return np.sqrt(np.maximum(var - plane, 0.0)).astype(np.float32)


def footprint_unsafe(
    height: np.ndarray, canvas: Canvas, footprint: float, max_slope_deg: float, max_rough: float
) -> np.ndarray:
    """Ground unsafe by the elevation criterion (Forster et al., thesis 1.2): the mean slope
    over the touchdown footprint exceeds ``max_slope_deg`` or the height's standard deviation
    within it exceeds ``max_rough`` metres."""
    slope = footprint_slope(height, canvas, footprint)
    return (slope > max_slope_deg) | (roughness(height, canvas, footprint) > max_rough)


def footprint_slope(height: np.ndarray, canvas: Canvas, footprint: float) -> np.ndarray:
    """Mean slope in degrees over the ``footprint``-wide square around each texel: what the
    elevation criterion (:func:`footprint_unsafe`) compares with its limit."""
    r = max(1, int(round(footprint / canvas.texel / 2.0)))
    return box_filter(slope_degrees(height, canvas), r)


def hillshade(
    height: np.ndarray, canvas: Canvas, azimuth_deg: float = 315.0, elevation_deg: float = 45.0
) -> np.ndarray:
    """Lambertian shading of a heightmap lit from ``azimuth`` (degrees clockwise from north)
    and ``elevation`` above the horizon, relative to flat ground (flat ground gets 1)."""
    gx, gy = _gradient(height, canvas.texel)
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    lx, ly, lz = math.sin(az) * math.cos(el), math.cos(az) * math.cos(el), math.sin(el)
    norm = np.sqrt(gx * gx + gy * gy + 1.0)
    lit = np.clip((-gx * lx - gy * ly + lz) / norm, 0.0, 1.0) / lz
    return lit.astype(np.float32)


def shade(rgb: np.ndarray, light: np.ndarray, ambient: float = 0.35) -> np.ndarray:
    """Float RGB ``(n, n, 3)`` lit by ``light`` ``(n, n)`` (1 = flat ground, as
    :func:`hillshade` gives it), with ``ambient`` the share of light that needs no sun."""
    gain = ambient + (1.0 - ambient) * light
    return rgb * gain[..., None]


def fill(layer: np.ndarray, shape, value) -> None:
    """Set ``layer`` to ``value`` inside ``shape`` (a window as the Canvas shapes return)."""
    if shape is None:
        return
    rs, cs, inside = shape[0], shape[1], shape[2]
    layer[rs, cs][inside] = value


def cast_shadow(rgb: np.ndarray, unsafe: np.ndarray, shape, darken: float = 0.6) -> None:
    """Darken ``rgb`` by ``darken`` inside ``shape`` (a window as the Canvas shapes return,
    already shifted away from the sun) where the ground is not yet unsafe: the shadow an
    object casts on the ground beside it, which stays safe ground."""
    if shape is None:
        return
    rs, cs, inside = shape[0], shape[1], shape[2]
    rgb[rs, cs][inside & ~unsafe[rs, cs]] *= np.float32(darken)


def tree(
    rng: np.random.Generator,
    canvas: Canvas,
    rgb: np.ndarray,
    unsafe: np.ndarray,
    xs: np.ndarray,
    ys: np.ndarray,
    cx: float,
    cy: float,
    r: float,
    sun: np.ndarray,
    wobble: tuple[float, float],
    clump: tuple[float, float, float, float],
    tone: tuple[list[float], list[float]],
) -> None:
    """Draw a tree at ``(cx, cy)`` of crown radius ``r``: first its shadow on the ground,
    away from ``sun`` (darkened, still safe ground), then its sunlit crown (unsafe).

    ``wobble`` is the (shadow, crown) outline wobble of :meth:`Canvas.blob`; ``clump``
    ``(amplitude, fx, fy, fz)`` the foliage ripple ``1 + a sin(fx dx + 3 cos(fy dy))
    cos(fz dy)``; ``tone`` the (low, high) RGB range the crown's colour is drawn from.
    """
    shadow = canvas.blob(rng, cx - sun[0] * r, cy - sun[1] * r, r, wobble[0])
    if shadow is not None:
        rs, cs, inside = shadow
        rgb[rs, cs][inside] *= np.float32(0.55)
    crown = canvas.blob(rng, cx, cy, r, wobble[1])
    if crown is None:
        return
    rs, cs, inside = crown
    dx, dy = (xs[:, cs] - cx) / r, (ys[rs, :] - cy) / r
    lit = np.clip(0.75 + 0.35 * (dx * sun[0] + dy * sun[1]), 0.3, 1.2)
    a, fx, fy, fz = clump
    ripple = 1.0 + a * np.sin(dx * fx + 3 * np.cos(dy * fy)) * np.cos(dy * fz)
    colour = np.array(rng.uniform(tone[0], tone[1]), np.float32)
    rgb[rs, cs][inside] = (colour * (lit * ripple)[..., None])[inside]
    unsafe[rs, cs] |= inside
