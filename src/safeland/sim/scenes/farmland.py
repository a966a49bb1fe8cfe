"""``farmland``: the fields of a farm in summer, in strips along a turned grid.

Safe: mown pasture, harvested stubble, rolled seedbeds (bare, flat soil), grass verges and
farm tracks, including the shadows that bales, hedges and tractors cast on them, where the
ground is flat enough. Unsafe: standing crops (row crops, green like the pasture but in rows;
ripe cereal, golden like the stubble but smooth and crossed by tramlines), ploughed fields
(the seedbed's brown soil, told apart only by the furrows' relief and shading: unsafe by the
roughness criterion, not by their colour), ditches (their grassy banks green like the
pasture, unsafe by slope, and the water), hedgerows, round and wrapped bales (straw-coloured
like the stubble, or wrapped in green plastic on green grass), tractors with their
implements, and any field steeper than the footprint criterion allows.
"""

from __future__ import annotations

import math

import numpy as np

from safeland.sim.scenes.canvas import (
    Canvas,
    cast_shadow,
    fill,
    fractal_noise,
    hillshade,
    tree,
)
from safeland.sim.scenes.family import FamilyParams, FamilyScene, Layers

DESCRIPTION = (
    "pasture, stubble, rolled soil, verges and tracks safe; standing crops, ploughed "
    "furrows, ditches, hedges, bales and tractors unsafe"
)
SAFE_BAND = (0.1, 0.99)

FURROW_AMPLITUDE = (0.1, 0.16)
"""Range of the furrows' half height (ridge to mean) in metres: a sine of amplitude ``a``
has a standard deviation of ``a / sqrt(2)``, above the 5 cm roughness limit."""
FURROW_PERIOD = (0.6, 1.1)
"""Range of the furrows' spacing in metres (a plough's body width)."""

_KINDS = ("pasture", "stubble", "seedbed", "row_crop", "cereal", "ploughed")
_KIND_P = (0.22, 0.22, 0.14, 0.14, 0.14, 0.14)
_EDGES = ("verge", "track", "ditch", "hedge")
_EDGE_P = (0.35, 0.25, 0.2, 0.2)
_GRASS = ([70, 120, 45], [105, 150, 65])
_STRAW = ([185, 160, 95], [215, 190, 125])
_SOIL = ([105, 78, 52], [140, 108, 75])
_WRAP = np.array([[225, 228, 222], [30, 32, 30], [75, 115, 62]], np.float32)
_PAINT = np.array([[55, 115, 40], [170, 35, 30], [40, 70, 140], [200, 120, 30]], np.float32)
_SUN = np.array([-0.6, 0.6])
"""Direction towards the sun in the ground plane; shadows fall the other way."""


def furrows(across: np.ndarray, amplitude: float, period: float) -> np.ndarray:
    """Height in metres of ploughed furrows at ``across`` m (the coordinate across them): a
    sine ridge of ``amplitude`` m every ``period`` m."""
    return (amplitude * np.sin(across * (2.0 * np.pi / period))).astype(np.float32)


def _tone(rng: np.random.Generator, band) -> np.ndarray:
    return np.array(rng.uniform(band[0], band[1]), np.float32)


def _parcels(rng: np.random.Generator, u: np.ndarray, v: np.ndarray):
    """The fields: strips 7-16 m wide across ``u``, about half of them split in two at a
    random ``v``. Returns the strip edges (m along u) and each texel's field id ``(n, n)``."""
    bounds = [-30.0]
    while bounds[-1] < 30.0:
        bounds.append(bounds[-1] + float(rng.uniform(7.0, 16.0)))
    edges = np.array(bounds[1:-1], np.float32)
    strip = np.searchsorted(edges, u)
    k = len(bounds) - 1
    split = np.where(rng.random(k) < 0.5, rng.uniform(-12.0, 12.0, k), np.inf)
    return edges, 2 * strip + (v > split[strip])


def _field(rng: np.random.Generator, g: Layers, inside: np.ndarray, across, kind: str) -> None:
    """Paint one field of ``kind`` over the texels ``inside``; ``across`` holds their
    coordinate (m) across its rows, swaths, tramlines or furrows."""
    fine = g.fine[inside][:, None]
    wave = 2.0 * np.pi * across
    if kind == "pasture":  # mown in stripes
        gain = 1.0 + 0.06 * np.sign(np.sin(wave / (2.0 * rng.uniform(1.5, 3.0))))
        colour = _tone(rng, _GRASS) * gain[:, None] + 10 * fine
    elif kind == "stubble":  # straw, darker where the swaths lay
        pitch = rng.uniform(4.0, 7.0)
        swath = np.abs(np.mod(across, pitch) - pitch / 2) < 0.35
        colour = _tone(rng, _STRAW) * np.where(swath, 0.85, 1.0)[:, None] + 14 * fine
    elif kind == "cereal":  # standing, smooth, wind-waved, tramlines every 18-24 m
        sway = fractal_noise(rng, g.canvas, 3.0, 2)[inside][:, None]
        d = np.mod(across, rng.uniform(18.0, 24.0))
        tram = (np.abs(d - 1.0) < 0.22) | (np.abs(d - 2.8) < 0.22)
        colour = _tone(rng, _STRAW) * (1.0 + 0.05 * sway) + 5 * fine
        colour[tram] = _tone(rng, _SOIL) + 10 * fine[tram]
    elif kind == "row_crop":  # green rows over soil
        canopy = np.cos(wave / rng.uniform(0.5, 0.8)) + 0.4 * fine[:, 0] > rng.uniform(-0.5, 0.0)
        crop = _tone(rng, _GRASS) * (0.92 + 0.08 * fine)
        colour = np.where(canopy[:, None], crop, _tone(rng, _SOIL) + 10 * fine)
    else:  # seedbed (rolled, flat) or ploughed (furrowed): the same soil colours
        soil = _tone(rng, _SOIL)
        if kind == "ploughed":
            period, amplitude = rng.uniform(*FURROW_PERIOD), rng.uniform(*FURROW_AMPLITUDE)
            g.height[inside] += furrows(across, amplitude, period)
            gain = 1.0 + 0.08 * np.sin(wave / period)
        else:
            gain = 1.0 + 0.03 * np.sin(wave / 0.25)
        colour = soil * gain[:, None] + 12 * fine
    g.rgb[inside] = colour
    if kind in ("row_crop", "cereal"):
        g.unsafe[inside] = True


def _edge(rng: np.random.Generator, g: Layers, d: np.ndarray, line) -> None:
    """A field edge: a verge, track, ditch or hedge along a straight line, ``d`` ``(n, n)``
    each texel's distance in metres from it and ``line`` ``(point, direction)`` in metres."""
    kind = _EDGES[rng.choice(len(_EDGES), p=_EDGE_P)]
    if kind == "verge":  # a mown grass strip, safe
        m = d < rng.uniform(0.5, 1.0)
        g.rgb[m] = 0.9 * _tone(rng, _GRASS) + 10 * g.fine[m][:, None]
    elif kind == "track":  # two ruts and a grass centre strip, safe
        m = d < rng.uniform(1.4, 1.8)
        dirt = _tone(rng, ([140, 118, 85], [165, 140, 105])) + 12 * g.fine[m][:, None]
        dirt[np.abs(d[m] - 0.75) < 0.22] *= np.float32(0.85)
        dirt[d[m] < 0.3] = 0.9 * _tone(rng, _GRASS)
        g.rgb[m] = dirt
    elif kind == "ditch":  # steep grassy banks down to a strip of water, unsafe
        half, depth = rng.uniform(0.9, 1.4), rng.uniform(0.5, 0.9)
        m = d < half
        g.height[m] -= (depth * (1.0 - (d[m] / half) ** 2)).astype(np.float32)
        bank = _tone(rng, ([55, 90, 35], [85, 120, 55])) * (1.0 + 0.15 * g.fine[m][:, None])
        bank[d[m] < 0.3 * half] = (55, 62, 48)
        g.rgb[m] = bank
        g.unsafe[d < half + 0.2] = True
    else:  # a hedge: shrubs along the line under a row of trees, unsafe
        m = d < rng.uniform(0.6, 1.1)
        g.rgb[m] = _tone(rng, ([35, 65, 28], [55, 90, 40])) * (1.0 + 0.2 * g.fine[m][:, None])
        g.unsafe[m] = True
        (px, py), (dx, dy) = line
        for t in np.arange(-28.0, 28.0, rng.uniform(3.0, 6.0)):
            tree(
                rng, g.canvas, g.rgb, g.unsafe, g.xs, g.ys, px + t * dx, py + t * dy,
                rng.uniform(1.2, 2.4), _SUN, wobble=(0.2, 0.3),
                clump=(0.22, 10.0, 8.0, 11.0), tone=([30, 60, 25], [55, 95, 45]),
            )  # fmt: skip


def _bale(rng: np.random.Generator, g: Layers, cx: float, cy: float, angle: float) -> None:
    """A bale at (cx, cy): round on its side (a 1.5 x 1.2 m cylinder seen from above) or on
    its end (a disc), of straw or wrapped in plastic; its shadow, 1.2 m of height, unsafe."""
    c = g.canvas
    lying, r = rng.random() < 0.5, rng.uniform(0.65, 0.8)

    def shape(x, y):
        return c.rect(x, y, 1.5, 1.2, angle) if lying else c.disc(x, y, r)

    cast_shadow(g.rgb, g.unsafe, shape(cx - _SUN[0] * 1.2, cy - _SUN[1] * 1.2))
    body = shape(cx, cy)
    if body is None:
        return
    rs, cs, inside = body[:3]
    if lying:  # shaded across the cylinder's axis
        lit = 0.75 + 0.35 * np.cos(np.pi * body[4] / 1.2)
    else:  # the rolled layers as rings
        lit = 1.0 + 0.08 * np.sin(np.hypot(g.xs[:, cs] - cx, g.ys[rs, :] - cy) * 50.0)
    wrapped = rng.random() < 0.35
    colour = _WRAP[rng.integers(len(_WRAP))] if wrapped else _tone(rng, _STRAW)
    grain = 0.0 if wrapped else 12 * g.fine[rs, cs][..., None]
    g.rgb[rs, cs][inside] = (colour * lit[..., None] + grain)[inside]
    g.height[rs, cs] += np.where(inside, 1.2, 0.0).astype(np.float32)
    g.unsafe[rs, cs] |= inside


def _bales(rng: np.random.Generator, g: Layers, kind_at) -> None:
    """Rows of bales left on stubble and pasture (``kind_at(x, y)`` names a point's field)."""
    for _ in range(rng.integers(0, 5)):
        cx, cy = rng.uniform(-17.0, 17.0, 2)
        if kind_at(cx, cy) not in ("stubble", "pasture"):
            continue
        angle = rng.uniform(0.0, np.pi)
        step = 1.6 if rng.random() < 0.4 else rng.uniform(3.0, 8.0)
        for k in range(int(rng.integers(1, 7))):
            bx, by = cx + k * step * math.cos(angle), cy + k * step * math.sin(angle)
            _bale(rng, g, bx, by, angle + math.pi / 2)


def _tractor(rng: np.random.Generator, g: Layers, cx: float, cy: float, angle: float) -> None:
    """A tractor heading ``angle`` with an implement behind: the shadow, then implement,
    wheels, bonnet, cab and roof; all unsafe."""
    ca, sa = math.cos(angle), math.sin(angle)
    paint = _PAINT[rng.integers(len(_PAINT))]
    width, depth = rng.uniform(3.0, 6.0), rng.uniform(1.0, 2.0)
    back = -2.6 - depth / 2

    def rect(du, dv, w, h, dx=0.0, dy=0.0):
        return g.canvas.rect(cx + du * ca - dv * sa + dx, cy + du * sa + dv * ca + dy, w, h, angle)

    sx, sy = -_SUN * 1.6
    cast_shadow(g.rgb, g.unsafe, rect(-0.3, 0.0, 4.4, 2.2, sx, sy))
    cast_shadow(g.rgb, g.unsafe, rect(back, 0.0, depth, width, 0.4 * sx, 0.4 * sy))
    implement = rect(back, 0.0, depth, width)
    if implement is not None:
        rs, cs, inside, _, v = implement
        tines = 1.0 + 0.2 * np.sign(np.sin(v * 2 * np.pi / 0.3))
        g.rgb[rs, cs][inside] = (rng.uniform(110, 150) * tines)[inside][:, None]
        g.unsafe[rs, cs] |= inside
    parts = [(-0.9, side, 1.6, 0.6, np.float32(35)) for side in (-1.0, 1.0)]
    parts += [(1.3, side, 1.0, 0.4, np.float32(35)) for side in (-0.85, 0.85)]
    parts += [(0.9, 0.0, 2.2, 1.1, paint), (-0.9, 0.0, 1.6, 1.6, 0.85 * paint)]
    parts.append((-0.9, 0.0, 1.3, 1.3, _WRAP[0] if rng.random() < 0.5 else 1.2 * paint))
    for du, dv, w, h, colour in parts:
        shape = rect(du, dv, w, h)
        fill(g.rgb, shape, colour)
        fill(g.unsafe, shape, True)


def generate(rng: np.random.Generator, canvas: Canvas, params: FamilyParams) -> FamilyScene:
    n = canvas.n
    xs, ys = canvas.coords()
    theta = rng.uniform(0.0, np.pi)
    ct, st = math.cos(theta), math.sin(theta)
    u = (xs * ct + ys * st).astype(np.float32)
    v = (-xs * st + ys * ct).astype(np.float32)
    height = rng.uniform(0.15, 0.45) * fractal_noise(rng, canvas, feature=20.0, octaves=2)
    fine = fractal_noise(rng, canvas, 0.3, 1)
    height += 0.003 * fine
    rgb, unsafe = np.zeros((n, n, 3), np.float32), np.zeros((n, n), dtype=bool)
    g = Layers(canvas, rgb, unsafe, height, xs, ys, fine)

    edges, fields = _parcels(rng, u, v)
    kinds: dict[int, str] = {}
    for f in range(2 * len(edges) + 2):
        inside = fields == f
        if not inside.any():
            continue
        kinds[f] = _KINDS[rng.choice(len(_KINDS), p=_KIND_P)]
        _field(rng, g, inside, (u if rng.random() < 0.5 else v)[inside], kinds[f])
    for b in edges:
        _edge(rng, g, np.abs(u - b), ((b * ct, b * st), (-st, ct)))
    _bales(rng, g, lambda x, y: kinds[int(fields[canvas.index(x, y)])])
    for _ in range(rng.integers(0, 3)):
        heading = theta + rng.integers(4) * np.pi / 2 + rng.normal(0.0, 0.05)
        _tractor(rng, g, *rng.uniform(-16.0, 16.0, 2), heading)

    return g.finish(params, hillshade(height, canvas, 315.0, 40.0), ambient=0.45)
