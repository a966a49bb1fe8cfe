"""``coast``: a sandy beach between the sea and the dunes.

Safe: dry sand (wind-rippled), the firm wet sand of the lower beach and the wrack line of
dried seaweed on it, including the shadows of umbrellas and driftwood, where the ground is
flat enough. Unsafe: the sea and its surf, the swash zone (wet sand the waves still run up,
the same colour as the firm wet sand beyond it, told apart only by its distance from the
water and the thin foam lace on it), the dune faces (the beach's own sand, unsafe by slope
and roughness; a dune's flat top is safe) and their marram grass, rocks and tide pools,
driftwood logs, and beach umbrellas and towels (some white, like the foam).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from safeland.sim.scenes.canvas import (
    Canvas,
    cast_shadow,
    fill,
    fractal_noise,
    hillshade,
)
from safeland.sim.scenes.family import FamilyParams, FamilyScene, Layers

DESCRIPTION = (
    "dry sand, firm wet sand and wrack safe; sea, surf, swash zone, dune faces, marram grass, "
    "rocks, tide pools, driftwood, umbrellas and towels unsafe"
)
SAFE_BAND = (0.2, 0.75)

BEACH_SLOPE = 0.035
"""Rise of the beach in metres per metre landward of the waterline (2 degrees)."""

_UMBRELLAS = np.array(
    [[235, 235, 230], [210, 40, 40], [40, 90, 170], [240, 200, 40], [40, 150, 90]], np.float32
)
_SUN = np.array([-0.6, 0.6])
"""Direction towards the sun in the ground plane; shadows fall the other way."""


@dataclass(frozen=True)
class Shore:
    """Where the zones of the beach lie, in metres landward of the waterline."""

    swash: float
    """Landward edge of the swash zone (the waves' run-up)."""
    wet: float
    """Landward edge of the firm wet sand."""
    toe: float
    """Foot of the dunes."""


def beach_height(s: np.ndarray, shore: Shore, dune: float, ramp: float) -> np.ndarray:
    """Height in metres across the shore at ``s`` m landward of the waterline: the sea floor
    falling gently below 0, the beach rising at :data:`BEACH_SLOPE`, and the dune front rising
    ``dune`` m over ``ramp`` m from the dune toe (a smoothstep)."""
    beach = np.where(s < 0, 0.05 * s, BEACH_SLOPE * s)
    t = np.clip((s - shore.toe) / ramp, 0.0, 1.0)
    return (beach + dune * t * t * (3.0 - 2.0 * t)).astype(np.float32)


def _sea_and_sand(rng: np.random.Generator, g: Layers, s: np.ndarray, shore: Shore) -> None:
    """Colour the sea (deepening away from the shore, foam in the surf), the swash zone
    with its foam lace, the wet sand drying landward, and the rippled dry sand."""
    c, sea, land = g.canvas, s < 0, s >= 0
    dry = np.array(rng.uniform([205, 185, 145], [230, 210, 170]), np.float32)
    wet = dry * np.float32(rng.uniform(0.62, 0.72))
    wind = rng.uniform(0.0, np.pi)
    warp = fractal_noise(rng, c, 3.0, 2)
    along = (g.xs * math.cos(wind) + g.ys * math.sin(wind)).astype(np.float32)[land]
    ripple = np.sin((along + 0.6 * warp[land]) * np.float32(2 * np.pi / rng.uniform(0.3, 0.6)))
    damp = np.clip((s[land] - shore.wet) / 1.5, 0.0, 1.0)
    g.rgb[land] = (
        wet + damp[:, None] * (dry - wet) + (6 * g.fine[land] + 3 * damp * ripple)[:, None]
    )
    shallow = np.array(rng.uniform([85, 165, 165], [120, 190, 185]), np.float32)
    depth = np.clip(-s[sea] / 10.0, 0.0, 1.0)[:, None] ** 0.7
    deep = np.array([25, 75, 110], np.float32)
    g.rgb[sea] = shallow + depth * (deep - shallow) + 4 * g.fine[sea][:, None]
    breakup = fractal_noise(rng, c, 1.5, 2)
    wave = np.float32(2 * np.pi / rng.uniform(3.0, 6.0))
    surf = (s < -0.3) & (s > -rng.uniform(5.0, 9.0)) & (breakup > -0.3)
    foam = np.abs(s + 0.1 + 0.1 * breakup) < 0.18
    foam[surf] |= np.sin((s[surf] + 0.8 * warp[surf]) * wave) > 0.75
    swash = (s > 0.0) & (s < shore.swash) & (breakup > -0.5)
    lace = np.zeros(int(swash.sum()), bool)
    for at in rng.uniform(0.3, shore.swash, int(rng.integers(1, 4))):
        lace |= np.abs(s[swash] - at + 0.3 * breakup[swash]) < 0.06
    foam[swash] |= lace
    g.rgb[foam] = (235, 240, 238)
    g.unsafe[s < shore.swash] = True


def _dune_grass(rng: np.random.Generator, g: Layers, s: np.ndarray, shore: Shore) -> None:
    """Marram grass in tufts on the dunes, denser landward; unsafe."""
    dense = np.clip((s - shore.toe + 1.0) / 6.0, 0.0, 1.0)
    tufts = fractal_noise(rng, g.canvas, 0.8, 2) + 1.6 * dense > rng.uniform(1.3, 1.8)
    tufts &= dense > 0
    row, col = np.nonzero(tufts)
    x, y = g.xs[0, col].astype(np.float32), g.ys[row, 0].astype(np.float32)
    blades = np.sin((x * 0.7 + y) * np.float32(2 * np.pi / 0.2) + 3 * g.fine[tufts])
    tone = np.array(rng.uniform([120, 135, 80], [150, 160, 100]), np.float32)
    g.rgb[tufts] = tone * (1.0 + 0.15 * blades)[:, None]
    g.unsafe[tufts] = True


def _rocks(rng: np.random.Generator, g: Layers, at) -> None:
    """A group of rocks at the waterline (``at(s, t)`` places a point ``s`` m landward of the
    water, ``t`` m along it), with tide pools among them; rough and unsafe."""
    c = g.canvas
    gx, gy = at(rng.uniform(-3.0, 3.0), rng.uniform(-12.0, 12.0))
    for _ in range(int(rng.integers(4, 13))):
        cx, cy = gx + rng.uniform(-5.0, 5.0), gy + rng.uniform(-5.0, 5.0)
        r = rng.uniform(0.4, 2.2)
        rock = c.blob(rng, cx, cy, r, 0.45)
        if rock is None:
            continue
        rs, cs, inside = rock
        dome = np.sqrt(
            np.clip(1 - ((g.xs[:, cs] - cx) ** 2 + (g.ys[rs, :] - cy) ** 2) / r**2, 0, 1)
        )
        g.height[rs, cs] += np.where(inside, 0.5 * r * dome + 0.05 * g.fine[rs, cs], 0.0)
        tone = np.float32(rng.uniform(65, 110)) * np.array([1.0, 0.96, 0.9], np.float32)
        g.rgb[rs, cs][inside] = (tone + 20 * g.fine[rs, cs][..., None])[inside]
        g.unsafe[rs, cs] |= inside
    for _ in range(int(rng.integers(0, 4))):
        pool = c.blob(rng, gx + rng.uniform(-4, 4), gy + rng.uniform(-4, 4), rng.uniform(0.4, 1.2))
        fill(g.rgb, pool, np.array([70, 125, 135], np.float32))
        fill(g.unsafe, pool, True)


def _log(rng: np.random.Generator, g: Layers, cx: float, cy: float) -> None:
    """A driftwood log with its shadow: grey-brown, grained along its length, 0.3 m high."""
    length, width, angle = rng.uniform(1.5, 5.0), rng.uniform(0.25, 0.5), rng.uniform(0, np.pi)
    cast_shadow(g.rgb, g.unsafe, g.canvas.rect(cx - 0.4 * _SUN[0], cy - 0.4 * _SUN[1],
                                               length, width, angle))  # fmt: skip
    log = g.canvas.rect(cx, cy, length, width, angle)
    if log is None:
        return
    rs, cs, inside, _, v = log
    tone = np.array(rng.uniform([140, 125, 105], [175, 160, 140]), np.float32)
    grain = 1.0 + 0.12 * np.sin(v * 2 * np.pi / 0.07) + 0.05 * g.fine[rs, cs]
    g.rgb[rs, cs][inside] = (tone * grain[..., None])[inside]
    g.height[rs, cs] += np.where(inside, 0.3, 0.0).astype(np.float32)
    g.unsafe[rs, cs] |= inside


def _umbrella(rng: np.random.Generator, g: Layers, cx: float, cy: float) -> None:
    """A beach umbrella (striped sectors, one colour often white) and a towel beside it,
    with the umbrella's shadow on the sand; unsafe (people)."""
    c, r = g.canvas, rng.uniform(0.9, 1.3)
    cast_shadow(g.rgb, g.unsafe, c.disc(cx - 1.5 * _SUN[0], cy - 1.5 * _SUN[1], r), 0.55)
    towel = c.rect(
        cx + rng.uniform(-2, 2), cy + rng.uniform(-2, 2), 1.8, 0.9, rng.uniform(0, np.pi)
    )
    if towel is not None:
        rs, cs, inside, u, _ = towel
        a, b = _UMBRELLAS[rng.choice(len(_UMBRELLAS), 2, replace=False)]
        g.rgb[rs, cs][inside] = np.where((np.mod(u, 0.4) < 0.2)[..., None], a, b)[inside]
        g.unsafe[rs, cs] |= inside
    canopy = c.disc(cx, cy, r)
    if canopy is None:
        return
    rs, cs, inside = canopy
    a, b = _UMBRELLAS[rng.choice(len(_UMBRELLAS), 2, replace=False)]
    sector = np.mod(np.arctan2(g.ys[rs, :] - cy, g.xs[:, cs] - cx) * 4 / np.pi, 2.0) < 1.0
    g.rgb[rs, cs][inside] = np.where(sector[..., None], a, b)[inside]
    g.unsafe[rs, cs] |= inside


def generate(rng: np.random.Generator, canvas: Canvas, params: FamilyParams) -> FamilyScene:
    n = canvas.n
    xs, ys = canvas.coords()
    land = rng.uniform(0.0, 2 * np.pi)  # direction from the sea towards the dunes
    ca, sa = math.cos(land), math.sin(land)
    water = rng.uniform(3.0, 12.0)  # the waterline lies this far seaward of the centre
    s = (xs * ca + ys * sa + water).astype(np.float32) + 1.2 * fractal_noise(rng, canvas, 12.0, 2)
    swash = rng.uniform(1.5, 3.5)
    wet = swash + rng.uniform(2.5, 6.0)
    shore = Shore(swash, wet, wet + rng.uniform(5.0, 14.0))
    fine = fractal_noise(rng, canvas, 0.3, 1)
    height = beach_height(s, shore, rng.uniform(1.5, 3.5), rng.uniform(3.0, 6.0))
    bumps = rng.uniform(0.3, 0.7) * fractal_noise(rng, canvas, 4.0, 2)
    height += np.clip((s - shore.toe) / 3.0, 0.0, 1.0) * bumps + 0.003 * fine
    g = Layers(canvas, np.zeros((n, n, 3), np.float32), np.zeros((n, n), bool), height, xs, ys,
               fine)  # fmt: skip

    def at(across: float, along: float) -> tuple[float, float]:
        return (across - water) * ca - along * sa, (across - water) * sa + along * ca

    _sea_and_sand(rng, g, s, shore)
    wrack = (np.abs(s - wet - rng.uniform(0.0, 1.5) + 0.5 * fractal_noise(rng, canvas, 2.0, 2))
             < 0.5) & (fine > 0.3) & ~g.unsafe  # fmt: skip
    g.rgb[wrack] = np.array([70, 65, 40], np.float32) + 10 * fine[wrack][:, None]
    _dune_grass(rng, g, s, shore)
    if rng.random() < 0.6:
        _rocks(rng, g, at)
    for _ in range(int(rng.integers(0, 5))):
        _log(rng, g, *at(rng.uniform(wet - 1.0, wet + 3.0), rng.uniform(-18.0, 18.0)))
    for _ in range(int(rng.integers(0, 7))):
        _umbrella(rng, g, *at(rng.uniform(wet + 1.0, shore.toe - 1.0), rng.uniform(-18, 18)))

    return g.finish(params, hillshade(height, canvas, rng.uniform(200, 340), 35.0), ambient=0.5)
