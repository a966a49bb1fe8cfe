"""``meadow``: open grass on rolling ground.

Safe: mown grass, dirt paths and cast shadows on either, where the ground is flat enough.
Unsafe: tall grass and shrubs (green, like the safe grass, but streaked), tree crowns, ponds
and their muddy shores, rocks, and grass on slopes steeper than the footprint criterion allows.
"""

from __future__ import annotations

import numpy as np

from safeland.sim.scenes.canvas import (
    Canvas,
    fill,
    fractal_noise,
    hillshade,
    tree,
)
from safeland.sim.scenes.family import FamilyParams, FamilyScene, Layers

DESCRIPTION = "grass safe; tall grass, trees, ponds, rocks and steep slopes unsafe"
SAFE_BAND = (0.3, 0.9)


def _lawn(rng: np.random.Generator, canvas: Canvas) -> Layers:
    """Rolling ground under grass: two greens mixed at large scale, fine blade noise, mown
    stripes in some scenes."""
    n = canvas.n
    xs, ys = canvas.coords()
    height = rng.uniform(0.35, 0.8) * fractal_noise(rng, canvas, feature=16.0, octaves=2)
    height += 0.004 * fractal_noise(rng, canvas, feature=0.4, octaves=2)
    mix = np.clip(0.5 + 0.4 * fractal_noise(rng, canvas, feature=7.0, octaves=3), 0, 1)
    green_a = np.array(rng.uniform([55, 110, 35], [80, 140, 55]), dtype=np.float32)
    green_b = np.array(rng.uniform([100, 140, 50], [135, 165, 75]), dtype=np.float32)
    rgb = green_a * mix[..., None] + green_b * (1 - mix[..., None])
    blades = fractal_noise(rng, canvas, feature=0.25, octaves=2)
    rgb += 12.0 * blades[..., None]
    if rng.random() < 0.5:
        ang = rng.uniform(0, np.pi)
        stripe = np.sign(np.sin((xs * np.cos(ang) + ys * np.sin(ang)) * np.pi / rng.uniform(1, 2)))
        rgb *= (1.0 + 0.05 * stripe)[..., None]
    return Layers(canvas, rgb, np.zeros((n, n), dtype=bool), height, xs, ys, blades)


def _path(rng: np.random.Generator, m: Layers) -> None:
    """On most meadows a dirt path crossing it (safe, flat-ish)."""
    if rng.random() >= 0.7:
        return
    k = 6
    t = np.linspace(-m.canvas.size / 2, m.canvas.size / 2, k)
    off = rng.uniform(-12, 12) + np.cumsum(rng.normal(0, 2.5, k))
    pts = np.stack([t, off], 1) if rng.random() < 0.5 else np.stack([off, t], 1)
    width = rng.uniform(1.4, 2.6)
    rs, cs, d = m.canvas.polyline_distance(pts, width)
    path = d < width / 2
    grain = 10 * rng.standard_normal((int(path.sum()), 1)).astype(np.float32)
    m.rgb[rs, cs][path] = np.array([140, 115, 82], np.float32) + grain


def _tall_grass(rng: np.random.Generator, m: Layers) -> None:
    """Tall grass and shrub patches: green like the lawn but streaked and darker."""
    streak_ang = rng.uniform(0, np.pi)
    for _ in range(rng.integers(2, 7)):
        cx, cy = rng.uniform(-18, 18, 2)
        shp = m.canvas.blob(rng, cx, cy, rng.uniform(1.8, 5.0), wobble=0.5)
        if shp is None:
            continue
        rs, cs, inside = shp
        wx, wy = m.xs[:, cs], m.ys[rs, :]
        streak = np.sin((wx * np.cos(streak_ang) + wy * np.sin(streak_ang)) * 2 * np.pi / 0.35)
        tone = np.array(rng.uniform([40, 85, 25], [70, 115, 45]), np.float32)
        patch = tone * (1.0 + 0.25 * streak)[..., None]
        m.rgb[rs, cs][inside] = patch[inside]
        m.unsafe[rs, cs] |= inside


def _ponds(rng: np.random.Generator, m: Layers) -> None:
    """Ponds with a muddy shore."""
    for _ in range(rng.integers(0, 3)):
        cx, cy = rng.uniform(-16, 16, 2)
        r = rng.uniform(2.5, 7.0)
        shape = int(rng.integers(2**32))  # the same outline for the water and its shore
        shore = m.canvas.blob(np.random.default_rng(shape), cx, cy, r + 0.7, 0.35)
        water = m.canvas.blob(np.random.default_rng(shape), cx, cy, r, 0.35)
        fill(m.rgb, shore, np.array([95, 80, 55], np.float32))
        fill(m.unsafe, shore, True)
        if water is not None:
            rs, cs, inside = water
            ripple = 8 * np.sin(m.ys[rs, :] * 9.0 + 2 * np.cos(m.xs[:, cs] * 5.0))
            blue = np.array([40, 75, 95], np.float32) + ripple[..., None] * np.float32(0.5)
            m.rgb[rs, cs][inside] = np.broadcast_to(blue, inside.shape + (3,))[inside]


def _rocks(rng: np.random.Generator, m: Layers) -> None:
    """Rocks: grey domes that also roughen the heightmap."""
    xs, ys = m.xs, m.ys
    for _ in range(rng.integers(15, 50)):
        cx, cy = rng.uniform(-19, 19, 2)
        r = rng.uniform(0.2, 1.1)
        shp = m.canvas.blob(rng, cx, cy, r, wobble=0.4)
        if shp is None:
            continue
        rs, cs, inside = shp
        dome = np.sqrt(np.clip(1 - ((xs[:, cs] - cx) ** 2 + (ys[rs, :] - cy) ** 2) / r**2, 0, 1))
        m.height[rs, cs] += np.where(inside, 0.6 * r * dome, 0.0).astype(np.float32)
        grey = rng.uniform(105, 150)
        fill(m.rgb, shp, np.array([grey, grey * 0.98, grey * 0.93], np.float32))
        fill(m.unsafe, shp, True)


def _trees(rng: np.random.Generator, m: Layers) -> None:
    """Trees: a shadow on the ground (still safe ground), then the crown (unsafe)."""
    sun = np.array([-0.55, 0.55])  # shadows fall to the south-east of a north-west sun
    for _ in range(rng.integers(4, 14)):
        cx, cy = rng.uniform(-19, 19, 2)
        r = rng.uniform(1.3, 3.8)
        tree(
            rng, m.canvas, m.rgb, m.unsafe, m.xs, m.ys, cx, cy, r, sun, wobble=(0.25, 0.35),
            clump=(0.25, 11.0, 9.0, 12.0), tone=([25, 60, 25], [50, 95, 45]),
        )  # fmt: skip


def _flowers(rng: np.random.Generator, m: Layers) -> None:
    """Flowers: sparse bright dots on the grass (safe clutter)."""
    n = m.canvas.n
    dots = rng.random((n, n)) < 0.004 * np.clip(fractal_noise(rng, m.canvas, 5.0, 2), 0, 2)
    dots &= ~m.unsafe
    palette = np.array([[235, 215, 60], [240, 240, 235], [170, 90, 190]], np.float32)
    m.rgb[dots] = palette[rng.integers(0, 3, int(dots.sum()))]


def generate(rng: np.random.Generator, canvas: Canvas, params: FamilyParams) -> FamilyScene:
    m = _lawn(rng, canvas)
    for step in (_path, _tall_grass, _ponds, _rocks, _trees, _flowers):
        step(rng, m)
    return m.finish(params, hillshade(m.height, canvas, elevation_deg=40.0), ambient=0.45)
