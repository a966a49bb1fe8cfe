"""``urban``: a block of a town on a turned street grid.

Safe: flat roofs (grey concrete, gravel, dark membrane, white, or green), lawns and paved
plazas, including the shadows buildings cast on them. Unsafe: roads (grey asphalt, like many
roofs), sidewalks (paved, like the plazas), parking lots, cars, street and park trees
(green, like the lawns), pitched roofs, the parapet band along every roof edge, rooftop
plant (vents, air-conditioning units) and fountains.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from safeland.sim.scenes.canvas import Canvas, cast_shadow, fill, fractal_noise, tree
from safeland.sim.scenes.family import FamilyParams, FamilyScene, Layers

DESCRIPTION = (
    "flat roofs, lawns and plazas safe; roads, sidewalks, parking, cars, trees, "
    "pitched roofs and roof edges unsafe"
)
SAFE_BAND = (0.05, 0.75)

_FLAT_ROOFS = np.array(
    [[150, 150, 148], [122, 118, 110], [72, 74, 78], [205, 205, 198], [95, 125, 65]],
    dtype=np.float32,
)
_PITCHED_ROOFS = np.array([[150, 72, 52], [85, 85, 95], [120, 90, 70]], dtype=np.float32)
_CAR_COLOURS = np.array(
    [[200, 200, 205], [30, 30, 35], [150, 20, 25], [40, 60, 130], [120, 120, 125]],
    dtype=np.float32,
)
_SUN = np.array([-0.6, 0.6])
"""Unit-ish direction towards the sun in the ground plane; shadows fall the other way."""


def _grass(rng, fine):
    """Lawn: a random green with blade-scale noise ``fine``."""
    tone = np.array(rng.uniform([60, 115, 40], [90, 150, 60]), np.float32)
    return tone + 10 * fine[..., None]


def _tree(rng, canvas, rgb, unsafe, xs, ys, cx, cy, r):
    """A street or park tree: :func:`~safeland.sim.scenes.canvas.tree` in urban style."""
    tree(
        rng, canvas, rgb, unsafe, xs, ys, cx, cy, r, _SUN, wobble=(0.2, 0.3),
        clump=(0.2, 10.0, 8.0, 11.0), tone=([30, 65, 28], [55, 100, 50]),
    )  # fmt: skip


def _car(rng, canvas, rgb, unsafe, cx, cy, angle):
    body = canvas.rect(cx, cy, 4.4, 1.85, angle)
    if body is None:
        return
    rs, cs, inside, u, v = body
    colour = _CAR_COLOURS[rng.integers(len(_CAR_COLOURS))]
    glass = (np.abs(u) < 1.2) & (np.abs(v) < 0.75)
    shade = np.where(glass, 0.35, 1.0 + 0.15 * (v / 0.9))
    rgb[rs, cs][inside] = (colour * shade[..., None])[inside]
    unsafe[rs, cs] |= inside


@dataclass(frozen=True, kw_only=True)
class _Town(Layers):
    """The town as the steps of :func:`generate` draw it (flat ground: ``height`` is None),
    with the street frame (u along the grid turned by ``theta``, v across it)."""

    u: np.ndarray
    v: np.ndarray
    theta: float

    def world(self, pu: float, pv: float) -> tuple[float, float]:
        """World (x, y) of street-frame point (pu, pv)."""
        ct, st = math.cos(self.theta), math.sin(self.theta)
        return pu * ct - pv * st, pu * st + pv * ct


def _parking(rng, town: _Town, block, uc, vc, hu, hv) -> None:
    """A parking lot: bays painted on asphalt, cars in most of them."""
    rs, cs, inside = block[:3]
    lot = rng.uniform(75, 100) + 6 * town.fine[rs, cs]
    bay = np.mod(town.u[rs, cs], 2.6) < 0.1
    town.rgb[rs, cs][inside] = np.where(bay[inside], 220.0, lot[inside])[:, None]
    town.unsafe[rs, cs] |= inside
    rows = np.arange(-hv + 2.5, hv - 2.0, 5.5)
    for row in rows:
        for k in np.arange(-hu + 1.3, hu - 1.3, 2.6):
            if rng.random() < 0.65:
                pu = (math.floor((uc + k) / 2.6) + 0.5) * 2.6
                pv = vc + row
                _car(rng, town.canvas, town.rgb, town.unsafe, *town.world(pu, pv),
                     town.theta + math.pi / 2)  # fmt: skip


def _roof_plant(rng, town: _Town, pu, pv, bw, bh) -> None:
    """Vents and air-conditioning units on a flat roof."""
    for _ in range(rng.integers(0, 5)):
        qu = pu + rng.uniform(-1.0, 1.0) * (bw / 2 - 1.5)
        qv = pv + rng.uniform(-1.0, 1.0) * (bh / 2 - 1.5)
        unit = town.canvas.rect(*town.world(qu, qv), rng.uniform(0.8, 2.5),
                                rng.uniform(0.8, 2.5), town.theta)  # fmt: skip
        if unit is not None:
            urs, ucs, uin, uu, uv = unit
            fins = 1.0 + 0.15 * np.sign(np.sin(uu * 2 * np.pi / 0.25))
            metal = np.float32(rng.uniform(150, 200))
            town.rgb[urs, ucs][uin] = (metal * fins)[uin][:, None]
            town.unsafe[urs, ucs] |= uin


def _building(rng, town: _Town, pu0, vc, w_u, hv) -> None:
    """One building of a lot (in a slot ``w_u`` m wide around ``pu0``), with its shadow: a
    pitched roof (unsafe), or a flat roof with a parapet band and rooftop plant."""
    canvas, rgb, unsafe, theta = town.canvas, town.rgb, town.unsafe, town.theta
    bw = w_u - rng.uniform(1.5, 4.0)
    bh = 2 * hv - rng.uniform(1.5, 5.0)
    if min(bw, bh) < 4.0:
        return
    pu, pv = pu0 + rng.uniform(-0.5, 0.5), vc + rng.uniform(-1.0, 1.0)
    bx, by = town.world(pu, pv)
    tall = rng.uniform(1.0, 4.0)
    cast_shadow(rgb, unsafe, canvas.rect(bx - _SUN[0] * tall, by - _SUN[1] * tall, bw, bh, theta))
    roof = canvas.rect(bx, by, bw, bh, theta)
    if roof is None:
        return
    rrs, rcs, rin, ru, rv = roof
    if rng.random() < 0.15:  # pitched: two shaded halves and tile courses
        along_u = bw > bh
        across = rv if along_u else ru
        tone = _PITCHED_ROOFS[rng.integers(len(_PITCHED_ROOFS))]
        lit = np.where(across > 0, 1.1, 0.7) * (1.0 + 0.08 * np.sin(across * 2 * np.pi / 0.35))
        rgb[rrs, rcs][rin] = (tone * lit[..., None])[rin]
        unsafe[rrs, rcs] |= rin
        return
    tone = _FLAT_ROOFS[rng.integers(len(_FLAT_ROOFS))]
    tex = tone + 7 * town.fine[rrs, rcs][..., None]
    edge_w = rng.uniform(0.5, 0.9)
    edge = rin & ((np.abs(ru) > bw / 2 - edge_w) | (np.abs(rv) > bh / 2 - edge_w))
    tex[edge] = tone * 1.25 + 10
    rgb[rrs, rcs][rin] = tex[rin]
    unsafe[rrs, rcs] |= edge
    _roof_plant(rng, town, pu, pv, bw, bh)


def _lot(rng, town: _Town, uc, vc, hu, hv) -> None:
    """One lot of a block, ``2 hu`` x ``2 hv`` m around (uc, vc) in the street frame:
    buildings, a plaza, a park or a parking lot."""
    canvas, rgb, unsafe = town.canvas, town.rgb, town.unsafe
    cx, cy = town.world(uc, vc)
    block = canvas.rect(cx, cy, 2 * hu, 2 * hv, town.theta)
    if block is None:
        return
    rs, cs, inside = block[:3]
    kind = rng.choice(["buildings", "plaza", "park", "parking"], p=[0.5, 0.15, 0.2, 0.15])
    if kind == "parking":
        _parking(rng, town, block, uc, vc, hu, hv)
        return
    paved = kind == "plaza" or (kind == "buildings" and rng.random() < 0.5)
    if paved:
        tone = np.array(rng.uniform([160, 150, 130], [200, 190, 170]), np.float32)
        size = rng.uniform(0.4, 1.0)
        joint = (np.mod(town.u[rs, cs], size) < 0.04) | (np.mod(town.v[rs, cs], size) < 0.04)
        ground = tone * np.where(joint, 0.8, 1.0)[..., None]
    else:
        ground = _grass(rng, town.fine[rs, cs])
    rgb[rs, cs][inside] = ground[inside]
    if kind == "buildings":
        parts = 1 if rng.random() < 0.5 else 2
        for p in range(parts):
            w_u = 2 * hu / parts
            _building(rng, town, uc - hu + (p + 0.5) * w_u, vc, w_u, hv)
    elif kind == "plaza" and rng.random() < 0.6:  # a fountain
        r = rng.uniform(1.5, 3.0)
        rim = canvas.disc(cx, cy, r + 0.4)
        fill(rgb, rim, np.array([200, 200, 195], np.float32))
        fill(unsafe, rim, True)
        fill(rgb, canvas.disc(cx, cy, r), np.array([70, 120, 160], np.float32))
    trees = rng.integers(0, 4) if kind == "plaza" else rng.integers(2, 8) * (kind == "park")
    for _ in range(int(trees)):
        tu, tv = uc + rng.uniform(-hu, hu), vc + rng.uniform(-hv, hv)
        _tree(rng, canvas, rgb, unsafe, town.xs, town.ys, *town.world(tu, tv),
              rng.uniform(1.5, 3.5))  # fmt: skip


def generate(rng: np.random.Generator, canvas: Canvas, params: FamilyParams) -> FamilyScene:
    n = canvas.n
    xs, ys = canvas.coords()
    theta = rng.uniform(0.0, math.pi / 2)
    ct, st = math.cos(theta), math.sin(theta)
    u = (xs * ct + ys * st).astype(np.float32)
    v = (-xs * st + ys * ct).astype(np.float32)
    su, sv = rng.uniform(30.0, 44.0, 2)
    ou, ov = rng.uniform(0.0, su), rng.uniform(0.0, sv)
    road_w, walk = rng.uniform(5.0, 7.5), rng.uniform(1.0, 1.8)
    du = np.abs(np.mod(u - ou + su / 2, su) - su / 2)  # distance to the nearest u-road axis
    dv = np.abs(np.mod(v - ov + sv / 2, sv) - sv / 2)
    road = (du < road_w / 2) | (dv < road_w / 2)
    sidewalk = ((du < road_w / 2 + walk) | (dv < road_w / 2 + walk)) & ~road

    # Asphalt with a dashed centre line; sidewalks of light slabs.
    grey = rng.uniform(70.0, 100.0)
    rgb = np.empty((n, n, 3), np.float32)
    rgb[:] = grey
    fine = fractal_noise(rng, canvas, 0.3, 1)
    rgb += 6 * fractal_noise(rng, canvas, 2.0, 2)[..., None] + 5 * fine[..., None]
    crossing = (du < road_w / 2) & (dv < road_w / 2)
    dash_u = (np.abs(du) < 0.08) & (np.mod(v, 6.0) < 3.0)
    dash_v = (np.abs(dv) < 0.08) & (np.mod(u, 6.0) < 3.0)
    rgb[(dash_u | dash_v) & ~crossing] = (230, 230, 220)
    slab = (np.mod(u, 1.2) < 0.05) | (np.mod(v, 1.2) < 0.05)
    walk_tone = rng.uniform(160, 190)
    rgb[sidewalk] = np.where(slab[sidewalk, None], walk_tone - 35, walk_tone)
    unsafe = road | sidewalk

    ku = np.floor((u - ou) / su).astype(np.int64)
    kv = np.floor((v - ov) / sv).astype(np.int64)
    hu, hv = su / 2 - road_w / 2 - walk, sv / 2 - road_w / 2 - walk
    blocks = sorted(
        {
            (int(a), int(b))
            for a, b in zip(ku[::20, ::20].ravel(), kv[::20, ::20].ravel(), strict=True)
        }
    )
    town = _Town(canvas, rgb, unsafe, None, xs, ys, fine, u=u, v=v, theta=theta)
    for bu, bv in blocks:
        buc, bvc = ou + (bu + 0.5) * su, ov + (bv + 0.5) * sv
        nu, nv = int(rng.integers(1, 4)), int(rng.integers(1, 4))
        for iu in range(nu):
            for iv in range(nv):
                uc = buc - hu + (2 * iu + 1) * hu / nu
                vc = bvc - hv + (2 * iv + 1) * hv / nv
                _lot(rng, town, uc, vc, hu / nu, hv / nv)
    # Traffic and street trees.
    for _ in range(rng.integers(4, 14)):
        if rng.random() < 0.5:  # a car on a u-road (running along v)
            k = math.floor(rng.uniform(-30, 30) / su)
            pu = ou + k * su + rng.choice([-1, 1]) * road_w / 4
            pv, ang = rng.uniform(-28, 28), theta + math.pi / 2
        else:
            k = math.floor(rng.uniform(-30, 30) / sv)
            pv = ov + k * sv + rng.choice([-1, 1]) * road_w / 4
            pu, ang = rng.uniform(-28, 28), theta
        _car(rng, canvas, rgb, unsafe, pu * ct - pv * st, pu * st + pv * ct, ang)
    for _ in range(rng.integers(3, 12)):
        k = math.floor(rng.uniform(-30, 30) / su)
        pu = ou + k * su + rng.choice([-1, 1]) * (road_w / 2 + walk / 2)
        pv = rng.uniform(-28, 28)
        _tree(rng, canvas, rgb, unsafe, xs, ys, pu * ct - pv * st, pu * st + pv * ct,
              rng.uniform(1.5, 3.0))  # fmt: skip
    return FamilyScene(rgb, ~unsafe, None)
