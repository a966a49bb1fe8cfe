"""The thesis's four findings of chapter 5, judged on evaluation summaries at 95 %.

The thesis reports orderings, not success counts (figure 5.10 exists only as an image), so
each finding becomes a comparison of measured rates: ``agrees`` when the 95 % interval lies
on the thesis's side, ``disagrees`` when it lies on the other side, ``undecided`` otherwise.
Rates of one agent get Wilson intervals, differences between two agents Newcombe's interval
built from them (:func:`~safeland.evaluation.stats.difference_interval`).
"""

from __future__ import annotations

from dataclasses import dataclass

from safeland.evaluation.stats import difference_interval, rate_text, wilson_interval

__all__ = [
    "THESIS_REWARDS",
    "THESIS_BASELINES",
    "EQUIVALENCE_MARGIN",
    "Finding",
    "findings",
    "compare",
    "pooled",
]

THESIS_REWARDS = (
    "fov-height-100-100",
    "fov-height-100-300",
    "fov-height-step",
    "early-termination",
)
"""The reward configurations of thesis ch. 5, in the thesis's order."""
THESIS_BASELINES = ("random", "random-down", "just-land")
"""The thesis's random agents (thesis 5.4): Random, RandomDown, JustLand."""
EQUIVALENCE_MARGIN = 0.10
""""No better than Random" holds when the success difference is surely below this."""


@dataclass(frozen=True)
class Finding:
    """One of the thesis's findings against the measured rates."""

    reward: str
    """The configuration the finding is about."""
    thesis: str
    """What the thesis says, with its section and figures."""
    check: str
    """The comparison of rates that stands for it."""
    verdict: str
    """``agrees``, ``disagrees`` or ``undecided`` at 95 %."""
    measured: str
    """The rates and intervals behind the verdict."""


def pooled(summaries: list[dict], outcome: str = "success") -> tuple[int, int]:
    """``(count of outcome, episodes)`` over ``summaries`` (seeds pooled)."""
    n = sum(s["episodes"] for s in summaries)
    return sum(s["outcomes"].get(outcome, 0) for s in summaries), n


_count = pooled


def compare(a: tuple[int, int], b: tuple[int, int], margin: float = 0.0) -> tuple[str, str]:
    """Verdict on "rate a > rate b + margin" and the difference with its 95 % interval."""
    d, lo, hi = difference_interval(*a, *b)
    text = f"{d:+.0%} [{lo:+.0%}, {hi:+.0%}]"
    if lo > margin:
        return "agrees", text
    if hi < margin:
        return "disagrees", text
    return "undecided", text


def _walls(trained: dict[str, list[dict]]) -> Finding:
    a = "fov-height-100-100"
    k, n = _count(trained[a], "collision")
    lo, hi = wilson_interval(k, n)
    verdict = "agrees" if lo > 0.5 else "disagrees" if hi < 0.5 else "undecided"
    return Finding(
        a,
        "flat reward surface: drifts in a plane and ends in collisions (5.2.1, figs 5.1, 5.2)",
        "most episodes end in a collision (Wilson interval of the collision rate above 50 %)",
        verdict,
        f"collisions {rate_text(k, n)}",
    )


def _fewer_collisions(trained: dict[str, list[dict]]) -> Finding:
    a, b = "fov-height-100-100", "fov-height-100-300"
    ca, cb = _count(trained[a], "collision"), _count(trained[b], "collision")
    verdict, diff = compare(ca, cb)
    return Finding(
        b,
        "descends; fewer episodes end in a collision (5.2.1, figs 5.3, 5.4)",
        f"collision rate below that of {a} (difference {a} - {b} above 0)",
        verdict,
        f"collisions {rate_text(*cb)} vs {rate_text(*ca)}; difference {diff}",
    )


def _random_walk(trained: dict[str, list[dict]], baselines: dict[str, dict]) -> Finding:
    a = "fov-height-step"
    sa, sr = _count(trained[a], "success"), _count([baselines["random"]], "success")
    # "a <= random + margin" is "random + margin >= a": judge random's lead over a.
    verdict, diff = compare(sr, sa, -EQUIVALENCE_MARGIN)
    return Finding(
        a,
        "random-walk-like, no upward reward slope (5.2.2, figs 5.5, 5.6)",
        f"success no better than Random's (difference {a} - Random surely below "
        f"+{EQUIVALENCE_MARGIN:.0%})",
        verdict,
        f"success {rate_text(*sa)} vs Random {rate_text(*sr)}; Random - {a} {diff}",
    )


def _best(trained: dict[str, list[dict]], baselines: dict[str, dict]) -> Finding:
    a = "early-termination"
    sa = _count(trained[a], "success")
    others = {r: _count(s, "success") for r, s in trained.items() if r != a}
    others.update({b: _count([baselines[b]], "success") for b in THESIS_BASELINES})
    verdicts, parts = [], []
    for name, sb in others.items():
        v, diff = compare(sa, sb)
        verdicts.append(v)
        parts.append(f"{name} {sb[0]}/{sb[1]} ({diff})")
    verdict = (
        "disagrees" if "disagrees" in verdicts
        else "agrees" if all(v == "agrees" for v in verdicts) else "undecided"
    )  # fmt: skip
    return Finding(
        a,
        "lands most often of all agents, JustLand second (5.4, fig 5.10)",
        "success above every other configuration's and every random agent's (each "
        "difference above 0)",
        verdict,
        f"success {rate_text(*sa)}; others (difference to them): " + ", ".join(parts),
    )


def findings(trained: dict[str, list[dict]], baselines: dict[str, dict]) -> list[Finding]:
    """The four findings on ``trained[reward]`` (one summary per seed, pooled) and
    ``baselines[name]`` (summaries of at least the thesis's random agents)."""
    return [
        _walls(trained),
        _fewer_collisions(trained),
        _random_walk(trained, baselines),
        _best(trained, baselines),
    ]
