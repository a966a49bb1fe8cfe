"""``construction``: a building site on compacted earth.

Safe: compacted earth and gravel pads with tyre tracks, and poured concrete slabs. Unsafe:
rubble piles (the same earth, brick and concrete colours as the safe ground, but rough), rebar
mats laid on the slabs (grey, like the slab), an excavation pit with steep walls, puddles,
machinery, containers and stacks of material.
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
    "compacted earth, gravel and concrete slabs safe; rubble, rebar, pits, puddles, "
    "machinery, containers and stacks unsafe"
)
SAFE_BAND = (0.4, 0.9)

_CONTAINERS = np.array(
    [[40, 80, 150], [160, 45, 35], [40, 110, 60], [150, 90, 40], [200, 200, 195]], np.float32
)
_SUN = np.array([-0.6, 0.6])


def _shadow(canvas, rgb, unsafe, cx, cy, w, h, angle, tall):
    shadow = canvas.rect(cx - _SUN[0] * tall, cy - _SUN[1] * tall, w, h, angle)
    cast_shadow(rgb, unsafe, shadow)


@dataclass(frozen=True, kw_only=True)
class _Site(Layers):
    """The building site as the steps of :func:`generate` draw it."""

    speckle: np.ndarray
    """Uniform per-texel noise of gravel and rubble."""
    earth: np.ndarray
    """The earth colour, RGB."""
    angle: float
    """The site's grid orientation (slabs, pits, containers, stacks), radians."""


def _ground(rng: np.random.Generator, canvas: Canvas) -> _Site:
    """Compacted earth with gravel pads, tyre tracks along a few curves; the site's grid."""
    n = canvas.n
    xs, ys = canvas.coords()
    fine = fractal_noise(rng, canvas, 0.3, 1)
    height = rng.uniform(0.1, 0.4) * fractal_noise(rng, canvas, feature=15.0, octaves=2)
    height += 0.003 * fine
    earth = np.array(rng.uniform([135, 110, 80], [165, 135, 100]), np.float32)
    rgb = earth + (10 * fractal_noise(rng, canvas, 4.0, 2) + 8 * fine)[..., None]
    pads = fractal_noise(rng, canvas, 10.0, 2) > rng.uniform(0.2, 0.8)
    speckle = rng.random((n, n), dtype=np.float32)
    gravel = np.float32(rng.uniform(125, 150)) + 40 * (speckle - 0.5)
    rgb[pads] = np.stack([gravel, gravel * 0.98, gravel * 0.93], -1)[pads]
    for _ in range(rng.integers(1, 4)):
        t = np.linspace(-25, 25, 7)
        off = rng.uniform(-15, 15) + np.cumsum(rng.normal(0, 2.0, 7))
        pts = np.stack([t, off], 1) if rng.random() < 0.5 else np.stack([off, t], 1)
        got = canvas.polyline_distance(pts, 1.5)
        if got is not None:
            rs, cs, d = got
            tread = np.mod(xs[:, cs] + ys[rs, :], 0.3) < 0.2
            track = (np.abs(d - 0.9) < 0.2) & tread
            rgb[rs, cs][track] *= np.float32(0.8)
    unsafe = np.zeros((n, n), dtype=bool)
    angle = rng.uniform(0, np.pi / 2)
    return _Site(canvas, rgb, unsafe, height, xs, ys, fine, speckle=speckle, earth=earth,
                 angle=angle)  # fmt: skip


def _slabs(rng: np.random.Generator, site: _Site) -> None:
    """Concrete slabs, some with rebar mats laid out on them."""
    canvas, rgb, unsafe, angle = site.canvas, site.rgb, site.unsafe, site.angle
    for _ in range(rng.integers(1, 4)):
        cx, cy = rng.uniform(-12, 12, 2)
        w, h = rng.uniform(6.0, 14.0, 2)
        slab = canvas.rect(cx, cy, w, h, angle)
        if slab is None:
            continue
        rs, cs, inside, u, v = slab
        tone = np.float32(rng.uniform(160, 190))
        joint = (np.mod(u, 4.0) < 0.05) | (np.mod(v, 4.0) < 0.05)
        conc = tone * np.where(joint, 0.8, 1.0) + 6 * site.fine[rs, cs]
        rgb[rs, cs][inside] = np.stack([conc, conc, conc * 0.97], -1)[inside]
        site.height[rs, cs] = np.where(inside, site.height[rs, cs].mean(), site.height[rs, cs])
        if rng.random() < 0.6:
            mw, mh = rng.uniform(2.0, w * 0.6), rng.uniform(2.0, h * 0.6)
            mu, mv = rng.uniform(-1, 1, 2) * (np.array([w - mw, h - mh]) / 2)
            mx = cx + mu * math.cos(angle) - mv * math.sin(angle)
            my = cy + mu * math.sin(angle) + mv * math.cos(angle)
            mat = canvas.rect(mx, my, mw, mh, angle)
            if mat is not None:
                mrs, mcs, min_, mu_, mv_ = mat
                pitch = rng.uniform(0.15, 0.3)
                bars = (np.mod(mu_, pitch) < 0.03) | (np.mod(mv_, pitch) < 0.03)
                rgb[mrs, mcs][min_ & bars] = (95, 60, 40)
                unsafe[mrs, mcs] |= min_


def _pit(rng: np.random.Generator, site: _Site) -> None:
    """An excavation pit with steep walls, on some sites."""
    if rng.random() >= 0.6:
        return
    cx, cy = rng.uniform(-12, 12, 2)
    w, h = rng.uniform(6.0, 12.0, 2)
    depth = rng.uniform(1.5, 3.0)
    pit = site.canvas.rect(cx, cy, w, h, site.angle)
    if pit is not None:
        rs, cs, inside, u, v = pit
        edge = np.minimum(w / 2 - np.abs(u), h / 2 - np.abs(v))
        drop = depth * np.clip(edge / 1.2, 0, 1)
        site.height[rs, cs] -= np.where(inside, drop, 0.0).astype(np.float32)
        mud = np.array([95, 80, 60], np.float32) + 10 * site.fine[rs, cs][..., None]
        site.rgb[rs, cs][inside] = mud[inside]
        site.unsafe[rs, cs] |= inside


def _rubble(rng: np.random.Generator, site: _Site) -> None:
    """Rubble piles: same colours as the ground, but heaped and rough."""
    fine = site.fine
    for _ in range(rng.integers(3, 9)):
        cx, cy = rng.uniform(-18, 18, 2)
        r = rng.uniform(1.2, 4.0)
        pile = site.canvas.blob(rng, cx, cy, r, 0.5)
        if pile is None:
            continue
        rs, cs, inside = pile
        dist = np.hypot(site.xs[:, cs] - cx, site.ys[rs, :] - cy) / r
        heap = np.clip(1 - dist, 0, 1) * rng.uniform(0.5, 1.5) + 0.12 * fine[rs, cs]
        site.height[rs, cs] += np.where(inside, heap, 0.0).astype(np.float32)
        palette = np.array([site.earth, [150, 150, 145], [150, 75, 55], [110, 100, 90]],
                           np.float32)  # fmt: skip
        lumps = np.floor(np.mod((fine[rs, cs] + 3) * 7.3, 4)).astype(np.int64)
        lumpy = palette[lumps] * (0.8 + 0.4 * site.speckle[rs, cs])[..., None]
        site.rgb[rs, cs][inside] = lumpy[inside]
        site.unsafe[rs, cs] |= inside


def _puddles(rng: np.random.Generator, site: _Site) -> None:
    for _ in range(rng.integers(0, 4)):
        cx, cy = rng.uniform(-18, 18, 2)
        puddle = site.canvas.blob(rng, cx, cy, rng.uniform(0.5, 2.0), 0.5)
        fill(site.rgb, puddle, np.array([85, 95, 100], np.float32))
        fill(site.unsafe, puddle, True)


def _machinery(rng: np.random.Generator, site: _Site) -> None:
    """Excavators and trucks (yellow bodies, dark cabs), with shadows."""
    canvas, rgb, unsafe = site.canvas, site.rgb, site.unsafe
    for _ in range(rng.integers(1, 4)):
        cx, cy = rng.uniform(-16, 16, 2)
        a = rng.uniform(0, 2 * np.pi)
        w, h = rng.uniform(5.0, 8.0), rng.uniform(2.4, 3.2)
        _shadow(canvas, rgb, unsafe, cx, cy, w, h, a, 1.5)
        body = canvas.rect(cx, cy, w, h, a)
        if body is None:
            continue
        rs, cs, inside, u, v = body
        yellow = np.array(rng.uniform([200, 150, 20], [240, 190, 50]), np.float32)
        cab = (u > w / 2 - 2.0) & (np.abs(v) < h / 2 - 0.3)
        tracks = np.abs(v) > h / 2 - 0.5
        colour = np.where(cab[..., None], yellow * 0.35, yellow)
        colour = np.where(tracks[..., None], np.float32(45), colour)
        rgb[rs, cs][inside] = colour[inside]
        unsafe[rs, cs] |= inside
        if rng.random() < 0.5:  # an excavator's arm
            ax = cx - math.cos(a) * w * 0.4
            ay = cy - math.sin(a) * w * 0.4
            arm = canvas.rect(ax - math.cos(a) * 2.5, ay - math.sin(a) * 2.5, 5.0, 0.6, a)
            fill(rgb, arm, yellow * 0.9)
            fill(unsafe, arm, True)


def _containers(rng: np.random.Generator, site: _Site) -> None:
    """Shipping containers with ribbed walls, with shadows."""
    canvas, rgb, unsafe = site.canvas, site.rgb, site.unsafe
    for _ in range(rng.integers(1, 5)):
        cx, cy = rng.uniform(-17, 17, 2)
        w = rng.choice([6.1, 12.2])
        _shadow(canvas, rgb, unsafe, cx, cy, w, 2.44, site.angle, 1.5)
        box = canvas.rect(cx, cy, w, 2.44, site.angle)
        if box is None:
            continue
        rs, cs, inside, u, _ = box
        ribs = 1.0 + 0.12 * np.sign(np.sin(u * 2 * np.pi / 0.3))
        colour = _CONTAINERS[rng.integers(len(_CONTAINERS))]
        rgb[rs, cs][inside] = (colour * ribs[..., None])[inside]
        unsafe[rs, cs] |= inside


def _stacks(rng: np.random.Generator, site: _Site) -> None:
    """Stacks of material: pallets of wood and pipes."""
    for _ in range(rng.integers(2, 7)):
        cx, cy = rng.uniform(-18, 18, 2)
        w, h = rng.uniform(1.0, 3.0, 2)
        stack = site.canvas.rect(cx, cy, w, h, site.angle + rng.uniform(-0.3, 0.3))
        if stack is None:
            continue
        rs, cs, inside, u, v = stack
        if rng.random() < 0.5:  # pallets of wood
            plank = np.mod(u, 0.15) < 0.11
            colour = np.where(plank, 170.0, 100.0)[..., None] * np.array([1.0, 0.8, 0.55])
        else:  # pipes
            colour = (120 + 60 * np.abs(np.sin(v * np.pi / 0.3)))[..., None] * np.ones(3)
        site.rgb[rs, cs][inside] = colour.astype(np.float32)[inside]
        site.unsafe[rs, cs] |= inside


def generate(rng: np.random.Generator, canvas: Canvas, params: FamilyParams) -> FamilyScene:
    site = _ground(rng, canvas)
    for step in (_slabs, _pit, _rubble, _puddles, _machinery, _containers, _stacks):
        step(rng, site)
    return site.finish(params, hillshade(site.height, canvas, 315.0, 40.0), ambient=0.45)
