"""Euclidean distance to the nearest unsafe ground, on a pixel or texel grid.

The exact Euclidean distance transform of Felzenszwalb & Huttenlocher (2012), "Distance
Transforms of Sampled Functions": a squared-distance lower envelope of parabolas along every
row, then along every column. Compiled with numba and batched over frames, so the
``explicit-lsd`` agent (Forster et al.'s "land at the safe point farthest from unsafe ground",
thesis 1.2) and the evaluation's touchdown distances need neither SciPy nor a Python loop.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["distance_to_unsafe"]

_FAR = 1e20
"""Squared distance standing for "no unsafe pixel in this line" (finite, so no inf - inf)."""


@numba.njit(cache=True, inline="always")
def _envelope_1d(f, n, out, v, z):
    """Squared distance transform of one sampled line ``f`` (0 at sites, _FAR elsewhere)."""
    k = 0
    v[0] = 0
    z[0] = -np.inf
    z[1] = np.inf
    for q in range(1, n):
        p = v[k]
        s = ((f[q] + q * q) - (f[p] + p * p)) / (2.0 * q - 2.0 * p)
        while s <= z[k]:  # z[0] = -inf ends the loop
            k -= 1
            p = v[k]
            s = ((f[q] + q * q) - (f[p] + p * p)) / (2.0 * q - 2.0 * p)
        k += 1
        v[k] = q
        z[k] = s
        z[k + 1] = np.inf
    k = 0
    for q in range(n):
        while z[k + 1] < q:
            k += 1
        d = q - v[k]
        out[q] = d * d + f[v[k]]


@numba.njit(cache=True)
def _squared_edt(unsafe):
    # Serial: a line costs microseconds, so threads would cost more than they save.
    n, h, w = unsafe.shape
    dist = np.empty((n, h, w), dtype=np.float64)
    m = max(h, w)
    f = np.empty(m)
    line = np.empty(m)
    v = np.empty(m + 1, dtype=np.int64)
    z = np.empty(m + 2)
    for j in range(n):
        for r in range(h):
            for c in range(w):
                f[c] = 0.0 if unsafe[j, r, c] else _FAR
            _envelope_1d(f, w, line, v, z)
            for c in range(w):
                dist[j, r, c] = line[c]
        for c in range(w):
            for r in range(h):
                f[r] = dist[j, r, c]
            _envelope_1d(f, h, line, v, z)
            for r in range(h):
                dist[j, r, c] = line[r]
    return dist


def distance_to_unsafe(
    safe: np.ndarray, spacing: float = 1.0, border_unsafe: bool = False
) -> np.ndarray:
    """Distance from every cell centre to the centre of the nearest unsafe cell.

    Args:
        safe: ``(H, W)`` or ``(N, H, W)`` bool, True where the ground is safe.
        spacing: size of one cell (metres per texel, or 1 for pixels).
        border_unsafe: count the ring just outside the grid as unsafe (what lies beyond a
            camera view is unknown, so a cautious lander treats it as unsafe).

    Returns:
        float64 distances of ``safe``'s shape, 0 on unsafe cells and ``inf`` where no unsafe
        cell exists (the same values as ``scipy.ndimage.distance_transform_edt(safe)``
        times ``spacing``).
    """
    safe = np.asarray(safe, dtype=bool)
    if safe.ndim not in (2, 3):
        raise ValueError(f"safe must be an (H, W) or (N, H, W) mask, got shape {safe.shape}")
    batch = safe if safe.ndim == 3 else safe[None]
    if border_unsafe:
        batch = np.pad(batch, ((0, 0), (1, 1), (1, 1)), constant_values=False)
    sq = _squared_edt(np.ascontiguousarray(~batch))
    if border_unsafe:
        sq = sq[:, 1:-1, 1:-1]
    dist = np.where(sq >= _FAR / 2, np.inf, np.sqrt(sq)) * spacing
    return dist if safe.ndim == 3 else dist[0]
