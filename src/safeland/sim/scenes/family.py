"""What every procedural family generator takes and returns."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["FamilyParams", "FamilyScene"]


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
