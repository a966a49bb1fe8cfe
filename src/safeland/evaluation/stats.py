"""Statistics of success counts."""

from __future__ import annotations

import math
from statistics import NormalDist

__all__ = [
    "wilson_interval",
    "rate_text",
    "difference_interval",
    "paired_difference_interval",
    "mcnemar_exact_p",
]


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (Wilson 1927; Newcombe 1998, method 3).

    With p = k / n and z the two-sided normal quantile of ``confidence``:
    centre = (p + z^2 / 2n) / (1 + z^2 / n),
    half-width = z sqrt(p (1 - p) / n + z^2 / 4n^2) / (1 + z^2 / n).
    Unlike the normal approximation it stays inside [0, 1] and is informative at 0 / n.
    """
    if not isinstance(n, int) or n < 1:
        raise ValueError(f"n must be an integer >= 1, got {n!r}")
    if not isinstance(successes, int) or not 0 <= successes <= n:
        raise ValueError(f"successes must be an integer in [0, {n}], got {successes!r}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in the open interval (0, 1), got {confidence!r}")
    z = NormalDist().inv_cdf(0.5 + confidence / 2.0)
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4 * n * n)) / denom
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return lo, hi


def rate_text(successes: int, n: int) -> str:
    """``k/n = rate [lo, hi]`` with the Wilson 95 % interval, in whole percent (tables)."""
    lo, hi = wilson_interval(successes, n)
    return f"{successes}/{n} = {successes / n:.0%} [{lo:.0%}, {hi:.0%}]"


def difference_interval(
    k1: int, n1: int, k2: int, n2: int, confidence: float = 0.95
) -> tuple[float, float, float]:
    """``(d, low, high)``: the difference d = k1/n1 - k2/n2 of two proportions and its
    interval from the two Wilson intervals (Newcombe 1998, method 10):
    low = d - sqrt((p1 - l1)^2 + (u2 - p2)^2), high = d + sqrt((u1 - p1)^2 + (p2 - l2)^2).

    It treats the two samples as independent; on paired episodes (the same starts) it errs
    on the wide side.
    """
    l1, u1 = wilson_interval(k1, n1, confidence)
    l2, u2 = wilson_interval(k2, n2, confidence)
    p1, p2 = k1 / n1, k2 / n2
    d = p1 - p2
    low = d - math.sqrt((p1 - l1) ** 2 + (u2 - p2) ** 2)
    high = d + math.sqrt((u1 - p1) ** 2 + (p2 - l2) ** 2)
    return d, low, high


def paired_difference_interval(
    both: int, first_only: int, second_only: int, neither: int, confidence: float = 0.95
) -> tuple[float, float, float]:
    """``(d, low, high)`` for two success rates measured on the same episodes (paired), from
    the 2 x 2 table of episodes: ``both`` succeeded, only the first, only the second,
    ``neither``. d = (first_only - second_only) / n, and its interval is Newcombe's square
    and add of the two Wilson intervals with the correlation of the pairs (Newcombe 1998,
    Statistics in Medicine 17:2635, method 10):
    low = d - sqrt((p1 - l1)^2 - 2 phi (p1 - l1)(u2 - p2) + (u2 - p2)^2),
    high = d + sqrt((p2 - l2)^2 - 2 phi (p2 - l2)(u1 - p1) + (u1 - p1)^2),
    with phi the table's phi coefficient, its numerator A = both x neither - first_only x
    second_only taken as A - n/2 when A > n/2, as 0 when 0 <= A <= n/2, and as A when A < 0.

    With uncorrelated pairs (phi = 0) it is :func:`difference_interval`; pairs that agree
    (the same starts flown by two agents that mostly agree) narrow it.
    """
    counts = (both, first_only, second_only, neither)
    if any(isinstance(c, bool) or not isinstance(c, int) or c < 0 for c in counts):
        raise ValueError(f"the paired table's counts must be integers >= 0, got {counts!r}")
    n = sum(counts)
    if n < 1:
        raise ValueError("the paired table holds no episode")
    k1, k2 = both + first_only, both + second_only
    l1, u1 = wilson_interval(k1, n, confidence)
    l2, u2 = wilson_interval(k2, n, confidence)
    p1, p2 = k1 / n, k2 / n
    margins = k1 * (n - k1) * k2 * (n - k2)
    phi = 0.0
    if margins > 0:
        a = both * neither - first_only * second_only
        corrected = a - n / 2.0 if a > n / 2.0 else (a if a < 0 else 0.0)
        phi = corrected / math.sqrt(margins)
    d = p1 - p2
    low = d - math.sqrt(max((p1 - l1) ** 2 - 2 * phi * (p1 - l1) * (u2 - p2) + (u2 - p2) ** 2, 0.0))
    high = d + math.sqrt(
        max((p2 - l2) ** 2 - 2 * phi * (p2 - l2) * (u1 - p1) + (u1 - p1) ** 2, 0.0)
    )
    return d, max(low, -1.0), min(high, 1.0)


def mcnemar_exact_p(first_only: int, second_only: int) -> float:
    """Two-sided exact McNemar p-value (McNemar 1947): under "both agents land equally
    often", each of the m = first_only + second_only episodes that only one of them landed
    is that one's with probability 1/2, so p = min(1, 2 P[Binomial(m, 1/2) <= min(b, c)]).
    1.0 when no episode tells them apart."""
    for v in (first_only, second_only):
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise ValueError(f"discordant counts must be integers >= 0, got {v!r}")
    m = first_only + second_only
    if m == 0:
        return 1.0
    k = min(first_only, second_only)
    tail = sum(math.comb(m, j) for j in range(k + 1)) / 2.0**m
    return min(1.0, 2.0 * tail)
