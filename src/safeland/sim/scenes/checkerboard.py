"""The thesis's checkerboard scene (thesis 3.3)."""

from __future__ import annotations

import numpy as np

from safeland.config import SceneConfig
from safeland.sim.scene import Scene

__all__ = ["checkerboard_scene", "SAFE_GREEN", "UNSAFE_RED", "OUTSIDE_GREY"]

SAFE_GREEN = (46, 160, 67)
"""Colour of safe checkerboard cells."""
UNSAFE_RED = (200, 40, 40)
"""Colour of unsafe checkerboard cells."""
OUTSIDE_GREY = (110, 110, 110)
"""Colour of the unsafe ground around the board."""


def checkerboard_scene(config: SceneConfig | None = None) -> Scene:
    """The thesis's checkerboard (thesis 3.3): green safe cells, red unsafe, grey outside."""
    cfg = config or SceneConfig()
    half = cfg.cells * cfg.cell_size / 2.0
    size = half + cfg.margin
    n = max(2, int(round(2 * size * cfg.texels_per_metre)))
    centres = -size + (np.arange(n) + 0.5) * (2 * size / n)
    xs = centres[None, :]
    ys = centres[::-1][:, None]  # row 0 is max y
    inside = (np.abs(xs) < half) & (np.abs(ys) < half)
    ix = np.floor((xs + half) / cfg.cell_size).astype(np.int64)
    iy = np.floor((ys + half) / cfg.cell_size).astype(np.int64)
    parity = ((ix + iy) % 2 == 0) == cfg.safe_first
    safe = inside & parity
    texture = np.empty((n, n, 3), dtype=np.uint8)
    texture[:] = OUTSIDE_GREY
    texture[inside & parity] = SAFE_GREEN
    texture[inside & ~parity] = UNSAFE_RED
    return Scene(texture=texture, safe=safe, extent=(-size, size, -size, size), name=cfg.name)
