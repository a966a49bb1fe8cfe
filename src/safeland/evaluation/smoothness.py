"""How smoothly episodes fly: path length and mean squared jerk of their trajectories.

The thesis asks for continuous actions "for smoother behaviour" (thesis 6.2); these measure
it on recorded trajectories only (result files, never the env). Positions are sampled once per
step; the continuous task's step is one control period (``DynamicsConfig.period``, 0.1 s),
and a lattice move is taken to last the same, so both tasks are measured on one time base.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["path_length", "mean_squared_jerk", "smoothness_summary"]


def path_length(path: np.ndarray) -> float:
    """Length in metres of the polyline through positions ``(T, 3)``."""
    p = np.asarray(path, dtype=np.float64)
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


def mean_squared_jerk(path: np.ndarray, dt: float) -> float:
    """Mean over the path of ``|d^3 p / dt^3|^2``, (m/s^3)^2, by third finite differences of
    positions ``(T, 3)`` sampled every ``dt`` seconds; NaN for fewer than 4 positions."""
    p = np.asarray(path, dtype=np.float64)
    if len(p) < 4:
        return float("nan")
    jerk = np.diff(p, n=3, axis=0) / dt**3
    return float(np.mean(np.sum(jerk * jerk, axis=1)))


def smoothness_summary(result: Any, dt: float) -> dict[str, Any]:
    """Over the successful episodes of an evaluation result (each path from its start to its
    touchdown): their count, median path length (m) and median of the episodes' mean squared
    jerk ((m/s^3)^2), with ``dt`` seconds per step."""
    ok = np.flatnonzero(np.asarray(result.episodes["outcome"]) == "success")
    lengths = [path_length(result.path(int(k))) for k in ok]
    jerks = [mean_squared_jerk(result.path(int(k)), dt) for k in ok]
    jerks = [j for j in jerks if np.isfinite(j)]
    return {
        "episodes": int(ok.size),
        "path_length_median": float(np.median(lengths)) if lengths else None,
        "mean_squared_jerk_median": float(np.median(jerks)) if jerks else None,
    }
