"""What every procedural family generator takes and returns, and the drawing its steps share.

A family module defines ``DESCRIPTION`` (what is safe and what is not, in one line),
``SAFE_BAND`` (the documented band of the safe share of the flyable area,
``flyable_safe_fraction``, which tests check over seeds 0-29 at the default resolution) and
``generate(rng, canvas, params) -> FamilyScene``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from safeland.sim.scenes.canvas import Canvas, footprint_unsafe, shade

__all__ = ["FamilyParams", "FamilyScene", "Drawing"]


@dataclass(frozen=True)
class FamilyParams:
    """The safety criteria a generator applies (from :class:`~safeland.config.SceneConfig`)."""

    footprint: float
    """Side in metres of the touchdown footprint the elevation criterion averages over."""
    max_slope_deg: float
    """Steepest mean slope within the footprint that is still safe, degrees."""
    max_roughness: float
    """Largest standard deviation of the height within the footprint that is safe, metres."""


@dataclass(frozen=True)
class FamilyScene:
    """A generator's output before it becomes a :class:`~safeland.sim.scene.Scene`."""

    rgb: np.ndarray
    """``(n, n, 3)`` float RGB in [0, 255] (clipped on conversion)."""
    safe: np.ndarray
    """``(n, n)`` bool ground-truth safe mask."""
    height: np.ndarray | None = None
    """``(n, n)`` float32 elevation in metres, or None for flat ground."""


@dataclass
class Drawing:
    """A scene as a generator's steps draw it, in place (families add their own layers)."""

    canvas: Canvas
    xs: np.ndarray
    """World x ``(1, n)`` of the texel centres."""
    ys: np.ndarray
    """World y ``(n, 1)`` of the texel centres."""
    rgb: np.ndarray
    """``(n, n, 3)`` float32 RGB so far."""
    unsafe: np.ndarray
    """``(n, n)`` bool, unsafe so far by the family's semantics."""
    height: np.ndarray | None
    """``(n, n)`` float32 elevation in metres, or None for flat ground."""

    def finish(self, params: FamilyParams, light: np.ndarray, ambient: float) -> FamilyScene:
        """The scene lit by ``light`` (a hillshade of :attr:`height`), with ground the
        elevation criterion rejects (``params``) unsafe too."""
        rgb = shade(self.rgb, light, ambient=ambient)
        unsafe = self.unsafe | footprint_unsafe(
            self.height, self.canvas, params.footprint, params.max_slope_deg,
            params.max_roughness,
        )  # fmt: skip
        return FamilyScene(rgb, ~unsafe, self.height)
