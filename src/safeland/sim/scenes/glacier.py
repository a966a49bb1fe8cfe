"""``glacier``: a snow-covered glacier under a low sun.

Safe: flat snow, wind-rippled or dusty. Unsafe: crevasses and their lips (some half hidden
under snow bridges, nearly as white as the safe snow), serac fields (white and blue ice
blocks), rock outcrops and moraine bands, and snow steeper than the footprint criterion
allows (white, like the flat snow, told apart by its shading).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from safeland.sim.scenes.canvas import (
    Canvas,
    fractal_noise,
    hillshade,
)
from safeland.sim.scenes.family import FamilyParams, FamilyScene, Layers

DESCRIPTION = "flat snow safe; crevasses, seracs, rock, moraine and steep snow unsafe"
SAFE_BAND = (0.1, 0.97)


@dataclass(frozen=True, kw_only=True)
class _Glacier(Layers):
    """The glacier as the steps of :func:`generate` draw it."""

    warp: np.ndarray
    """The noise that bends the wind ripples, and the serac blocks' rows."""
    base: np.ndarray
    """The snow colour, RGB."""


def _snow(rng: np.random.Generator, canvas: Canvas) -> _Glacier:
    """Bluish white snow: large soft variations, sastrugi (wind ripples) along the wind, and
    dust or soot, darker but flat, so safe."""
    n = canvas.n
    xs, ys = canvas.coords()
    height = rng.uniform(0.4, 0.9) * fractal_noise(rng, canvas, feature=18.0, octaves=2)
    fine = fractal_noise(rng, canvas, 0.3, 1)
    height += 0.003 * fine
    wind = rng.uniform(0, np.pi)
    along = xs * math.cos(wind) + ys * math.sin(wind)
    warp = fractal_noise(rng, canvas, 3.0, 2)
    ripple = np.sin((along + 0.8 * warp) * 2 * np.pi / rng.uniform(0.4, 0.9))
    base = np.array(rng.uniform([225, 232, 240], [240, 244, 252]), np.float32)
    rgb = base + (6 * fractal_noise(rng, canvas, 6.0, 2) + 4 * ripple + 3 * fine)[..., None]
    dust = np.clip(fractal_noise(rng, canvas, 8.0, 2) - 0.6, 0, 1) * rng.uniform(0, 60)
    rgb -= dust[..., None] * np.array([0.8, 0.9, 1.0], np.float32)
    unsafe = np.zeros((n, n), dtype=bool)
    return _Glacier(canvas, rgb, unsafe, height, xs, ys, fine, warp=warp, base=base)


def _crevasses(rng: np.random.Generator, g: _Glacier) -> None:
    """Crevasse fields: sets of parallel, gently bent cracks; unsafe with a lip on each side."""
    xs, ys, rgb, unsafe = g.xs, g.ys, g.rgb, g.unsafe
    for _ in range(rng.integers(1, 4)):
        fx, fy = rng.uniform(-15, 15, 2)
        ang = rng.uniform(0, np.pi)
        d = np.array([math.cos(ang), math.sin(ang)])
        nrm = np.array([-d[1], d[0]])
        spacing = rng.uniform(2.0, 5.0)
        for k in range(int(rng.integers(3, 9))):
            length = rng.uniform(6.0, 22.0)
            t = np.linspace(-length / 2, length / 2, 8)
            bend = rng.uniform(-1.5, 1.5) * (1 - (2 * t / length) ** 2)
            centre = np.array([fx, fy]) + nrm * (k - 3) * spacing + d * rng.uniform(-3, 3)
            pts = centre + t[:, None] * d + bend[:, None] * nrm
            width = rng.uniform(0.3, 1.6)
            lip = width / 2 + 0.6
            got = g.canvas.polyline_distance(pts, lip)
            if got is None:
                continue
            rs, cs, dist = got
            # Taper towards the crack's ends: the local half-width shrinks to 0.
            proj = (xs[:, cs] - centre[0]) * d[0] + (ys[rs, :] - centre[1]) * d[1]
            half = width / 2 * np.sqrt(np.clip(1 - (2 * proj / length) ** 2, 0, 1))
            crack = dist < half
            depth = np.clip(1 - dist / np.maximum(half, 1e-3), 0, 1)
            blue = np.array([185, 215, 240], np.float32) - depth[..., None] * np.array(
                [150, 135, 110], np.float32
            )
            bridged = rng.random() < 0.3
            if bridged:  # a snow bridge: almost snow-white, still unsafe
                blue = 0.3 * blue + 0.7 * g.base
            rgb[rs, cs][crack] = blue[crack]
            unsafe[rs, cs] |= (dist < half + 0.6) & (half > 0.02)


def _seracs(rng: np.random.Generator, g: _Glacier) -> None:
    """On some glaciers a serac field: blocks of ice at different heights, shaded by the
    relief below."""
    if rng.random() >= 0.6:
        return
    cx, cy = rng.uniform(-14, 14, 2)
    r = rng.uniform(4.0, 9.0)
    field = g.canvas.blob(rng, cx, cy, r, 0.4)
    if field is None:
        return
    rs, cs, inside = field
    cell = rng.uniform(1.5, 3.0)
    a = rng.uniform(0, np.pi)
    # Warped block coordinates: irregular, not a tiled grid.
    warp2 = fractal_noise(rng, g.canvas, 4.0, 1)[rs, cs]
    qu = (g.xs[:, cs] * math.cos(a) + g.ys[rs, :] * math.sin(a)) / cell + 0.6 * g.warp[rs, cs]
    qv = (-g.xs[:, cs] * math.sin(a) + g.ys[rs, :] * math.cos(a)) / cell + 0.6 * warp2
    bu, bv = np.floor(qu), np.floor(qv)
    fu, fv = qu - bu, qv - bv

    def cell_hash(k: float) -> np.ndarray:
        h = np.sin(bu * 12.9898 + bv * 78.233 + k) * 43758.5453
        return h - np.floor(h)

    # Each block a tilted slab of ice between dark blue gaps.
    top = rng.uniform(1.0, 3.0) * cell_hash(0.0)
    tilt = (cell_hash(1.0) - 0.5) * fu + (cell_hash(2.0) - 0.5) * fv
    gap = (fu < 0.12) | (fv < 0.12)
    lift = np.where(gap, 0.0, top + 1.5 * cell * tilt)
    g.height[rs, cs] += np.where(inside, lift, 0.0).astype(np.float32)
    ice = np.array([180, 212, 236], np.float32) + (25 * cell_hash(3.0) - 10)[..., None]
    ice = np.where(gap[..., None], np.array([40, 80, 130], np.float32), ice)
    g.rgb[rs, cs][inside] = ice[inside]
    g.unsafe[rs, cs] |= inside


def _rocks(rng: np.random.Generator, g: _Glacier) -> None:
    """Rock outcrops, and on some glaciers a moraine band of gravel and ice."""
    fine = g.fine
    for _ in range(rng.integers(0, 4)):
        cx, cy = rng.uniform(-18, 18, 2)
        rock = g.canvas.blob(rng, cx, cy, rng.uniform(1.5, 5.0), 0.5)
        if rock is None:
            continue
        rs, cs, inside = rock
        tone = np.array(rng.uniform([70, 65, 60], [110, 100, 95]), np.float32)
        tex = tone + 25 * fine[rs, cs][..., None]
        g.rgb[rs, cs][inside] = tex[inside]
        g.height[rs, cs] += np.where(inside, 0.15 * fine[rs, cs] + 0.4, 0.0).astype(np.float32)
        g.unsafe[rs, cs] |= inside
    if rng.random() < 0.5:
        t = np.linspace(-25, 25, 6)
        off = rng.uniform(-10, 10) + np.cumsum(rng.normal(0, 1.5, 6))
        pts = np.stack([t, off], 1) if rng.random() < 0.5 else np.stack([off, t], 1)
        w = rng.uniform(1.5, 4.0)
        got = g.canvas.polyline_distance(pts, w)
        if got is not None:
            rs, cs, dist = got
            band = dist < w / 2
            gravel = rng.random(band.sum()) < 0.6
            stones = np.where(gravel[:, None], [[105, 100, 95]], [[200, 205, 212]])
            g.rgb[rs, cs][band] = stones + 20 * fine[rs, cs][band][:, None]
            g.unsafe[rs, cs] |= band


def generate(rng: np.random.Generator, canvas: Canvas, params: FamilyParams) -> FamilyScene:
    g = _snow(rng, canvas)
    for step in (_crevasses, _seracs, _rocks):
        step(rng, g)
    relief = hillshade(g.height, canvas, rng.uniform(200, 340), 25.0)
    return g.finish(params, relief, ambient=0.55)
