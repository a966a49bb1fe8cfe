"""Scenes beyond the checkerboard: procedural families addressed as ``family:seed``, scenes
loaded from files, and scene sets for training on many scenes and evaluating on others.

Every family generator is NumPy (two raster steps are numba kernels that reproduce NumPy's
arithmetic to the bit), seeded only through the ``np.random.Generator`` that
:func:`family_scene` builds from the seed, so one name and seed give one scene bit for bit.
In every family colour alone does not decide safety: the same green, grey, white, brown or
sand colour appears on safe and on unsafe ground, told apart by texture, shape, context or
relief.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType

import numba
import numpy as np

from safeland.config import ConfigError, SceneConfig
from safeland.sim.scene import Scene, check_walls
from safeland.sim.scenes import coast, construction, farmland, glacier, meadow, urban
from safeland.sim.scenes.canvas import Canvas
from safeland.sim.scenes.family import FamilyParams

__all__ = [
    "Family",
    "FAMILIES",
    "family_names",
    "family_scene",
    "fence_off",
    "safe_overlay",
    "flyable_safe_fraction",
]


@dataclass(frozen=True)
class Family:
    """A procedural scene family."""

    name: str
    description: str
    """What is safe and what is not, in one line."""
    safe_band: tuple[float, float]
    """Documented range of :func:`flyable_safe_fraction` of a generated scene (tests check
    it over seeds)."""
    module: ModuleType
    """The module whose ``generate(rng, canvas, params)`` draws a scene."""


FAMILIES: dict[str, Family] = {
    m.__name__.rsplit(".", 1)[1]: Family(
        m.__name__.rsplit(".", 1)[1], m.DESCRIPTION, m.SAFE_BAND, m
    )
    for m in (meadow, urban, glacier, construction, farmland, coast)
}
"""The procedural families by name."""


def family_names() -> list[str]:
    """Names of the procedural families, in listing order."""
    return list(FAMILIES)


def family_scene(family: str, seed: int, config: SceneConfig | None = None) -> Scene:
    """The scene ``family:seed``: a square of ``config.size`` metres centred on the origin at
    ``config.texels_per_metre``, its safe mask from the family's semantics and from the
    elevation criterion with ``config``'s footprint, slope and roughness limits."""
    cfg = config or SceneConfig()
    try:
        fam = FAMILIES[family]
    except KeyError:
        raise ConfigError(f"scene family must be one of {family_names()}, got {family!r}") from None
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ConfigError(f"scene seed must be an integer >= 0, got {seed!r}")
    canvas = Canvas(cfg.size, cfg.texels_per_metre)
    params = FamilyParams(cfg.footprint, cfg.max_slope_deg, cfg.max_roughness)
    # The family name enters the seed so urban:3 and meadow:3 share no random stream.
    key = [int(seed), *(ord(c) for c in family)]
    out = fam.module.generate(np.random.default_rng(key), canvas, params)
    rgb, safe = out.rgb, np.asarray(out.safe, dtype=bool)
    if cfg.fence is not None:
        rgb, safe = fence_off(rgb, safe, *canvas.coords(), check_walls(cfg.fence, "fence"))
    texture = np.clip(np.rint(rgb), 0, 255).astype(np.uint8)
    return Scene(
        texture=texture,
        safe=safe,
        extent=canvas.extent,
        name=f"{family}:{int(seed)}",
        elevation=out.height,
    )


def fence_off(
    rgb: np.ndarray,
    safe: np.ndarray,
    xs: np.ndarray,
    ys: np.ndarray,
    walls: tuple[float, float, float, float],
) -> tuple[np.ndarray, np.ndarray]:
    """Ground beyond the walls ``(x_min, x_max, y_min, y_max)`` dimmed, greyed and unsafe,
    behind a dark fence line with posts every 2 m: the flight area's walls made visible, so
    that no safe ground lies where the MAV cannot reach it (the checkerboard's grey margin
    does the same). ``rgb`` ``(H, W, 3)`` float and ``safe`` ``(H, W)`` bool are texels whose
    centres have world x ``xs`` ``(1, W)`` and y ``ys`` ``(H, 1)``."""
    x0, x1, y0, y1 = walls
    across_x = np.maximum(x0 - xs, xs - x1)  # > 0 beyond an x wall, minus the distance inside
    across_y = np.maximum(y0 - ys, ys - y1)
    edge = np.maximum(across_x, across_y)  # signed (Chebyshev) distance beyond the walls
    outside = edge > 0.0
    near = np.abs(edge)
    line = near < 0.12
    along = np.where(across_x >= across_y, ys, xs)  # position along the nearest wall
    post = (near < 0.2) & (np.mod(along + 1.0, 2.0) < 0.25)
    out = rgb.copy()
    kind = out.dtype.type  # the kernel computes in the texture's float type, as NumPy would
    _dim_beyond_walls(out, outside, kind(0.5), kind(0.55), kind(3.0))
    out[line] = (60.0, 60.0, 60.0)
    out[post] = (30.0, 30.0, 30.0)
    return out, safe & ~outside & ~line & ~post


@numba.njit(cache=True)
def _dim_beyond_walls(rgb, outside, half, dim, three) -> None:  # pragma: no cover - numba
    """In place, the texels ``outside``: ``dim`` x (``half`` their colour + ``half`` its grey,
    the mean of the three channels), in ``rgb``'s float type (the scalars are of it), in one
    pass: the values NumPy's whole-array expression gives."""
    h, w = outside.shape
    for i in range(h):
        for j in range(w):
            if outside[i, j]:
                r, g, b = rgb[i, j, 0], rgb[i, j, 1], rgb[i, j, 2]
                grey = half * ((r + g + b) / three)
                rgb[i, j, 0] = dim * (half * r + grey)
                rgb[i, j, 1] = dim * (half * g + grey)
                rgb[i, j, 2] = dim * (half * b + grey)


def flyable_safe_fraction(scene: Scene, half: float = 15.0) -> float:
    """Fraction of the ground within ``|x|, |y| <= half`` metres (the walls) that is safe:
    the share of the reachable ground a landing may use."""
    x0, x1, y0, y1 = scene.extent
    h, w = scene.safe.shape
    xs = x0 + (np.arange(w) + 0.5) * (x1 - x0) / w
    ys = y1 - (np.arange(h) + 0.5) * (y1 - y0) / h
    inside = (np.abs(ys)[:, None] <= half) & (np.abs(xs)[None, :] <= half)
    return float(scene.safe[inside].mean())


def safe_overlay(scene: Scene, alpha: float = 0.45) -> np.ndarray:
    """The texture ``(H, W, 3)`` uint8 with unsafe ground tinted red and safe ground green."""
    tex = scene.texture.astype(np.float32)
    tint = np.where(scene.safe[..., None], (40.0, 200.0, 60.0), (230.0, 30.0, 30.0))
    return np.clip(np.rint((1 - alpha) * tex + alpha * tint), 0, 255).astype(np.uint8)
