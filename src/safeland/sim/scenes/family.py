"""What every procedural family generator takes and returns, and the drawing its steps share.

A family module defines ``DESCRIPTION`` (what is safe and what is not, in one line),
``SAFE_BAND`` (the documented band of the safe share of the flyable area,
``flyable_safe_fraction``, which tests check over seeds 0-29 at the default resolution) and
``generate(rng, canvas, params) -> FamilyScene``, its steps painting one :class:`Layers`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from safeland.sim.scenes.canvas import Canvas, footprint_unsafe, shade

__all__ = ["FamilyParams", "FamilyScene", "Layers"]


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


@dataclass(frozen=True)
class Layers:
    """The rasters a generator paints in place, with the texel coordinates and the fine noise
    its drawing steps share (so each step takes one argument, not seven)."""

    canvas: Canvas
    rgb: np.ndarray
    """``(n, n, 3)`` float32 RGB being painted."""
    unsafe: np.ndarray
    """``(n, n)`` bool, True where the family's semantics make the ground unsafe."""
    height: np.ndarray
    """``(n, n)`` float32 elevation in metres."""
    xs: np.ndarray
    """World x ``(1, n)`` of the texel centres."""
    ys: np.ndarray
    """World y ``(n, 1)`` of the texel centres."""
    fine: np.ndarray
    """``(n, n)`` float32 texel-scale noise of unit spread (grain, blades, clods)."""

    def finish(self, params: FamilyParams, light: np.ndarray, ambient: float) -> FamilyScene:
        """The scene lit by ``light`` (a hillshade of :attr:`height`), with ground the
        elevation criterion rejects (``params``) unsafe too."""
        rgb = shade(self.rgb, light, ambient=ambient)
        unsafe = self.unsafe | footprint_unsafe(
            self.height, self.canvas, params.footprint, params.max_slope_deg,
            params.max_roughness,
        )  # fmt: skip
        return FamilyScene(rgb, ~unsafe, self.height)
