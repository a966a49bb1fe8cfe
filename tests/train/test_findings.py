from safeland.evaluation.stats import difference_interval
from safeland.train.findings import compare, findings

REWARDS = ("fov-height-100-100", "fov-height-100-300", "fov-height-step", "early-termination")


def _summary(n=50, **outcomes):
    counts = {"success": 0, "unsafe-landing": 0, "collision": 0, "timeout": 0, "early-stop": 0}
    counts.update({k.replace("_", "-"): v for k, v in outcomes.items()})
    counts["timeout"] += n - sum(counts.values())
    return {"episodes": n, "successes": counts["success"], "outcomes": counts}


def _verdicts(trained, baselines):
    return [f.verdict for f in findings(trained, baselines)]


def test_newcombe_interval_matches_the_paper():
    # Newcombe 1998, table II, example (a): 56/70 - 48/80, method 10: 0.0524 to 0.3339
    d, lo, hi = difference_interval(56, 70, 48, 80)
    assert round(d, 4) == 0.2 and round(lo, 4) == 0.0524 and round(hi, 4) == 0.3339


def test_compare_has_three_verdicts():
    assert compare((40, 50), (10, 50))[0] == "agrees"
    assert compare((10, 50), (40, 50))[0] == "disagrees"
    assert compare((22, 50), (20, 50))[0] == "undecided"


def test_the_thesis_orderings_agree():
    trained = {
        "fov-height-100-100": [_summary(collision=45)] * 3,
        "fov-height-100-300": [_summary(collision=10, success=15)] * 3,
        "fov-height-step": [_summary(success=1, collision=20)] * 3,
        "early-termination": [_summary(success=40)] * 3,
    }
    baselines = {
        "random": _summary(success=1), "random-down": _summary(success=5),
        "just-land": _summary(success=20),
    }  # fmt: skip
    assert _verdicts(trained, baselines) == ["agrees"] * 4


def test_the_opposite_orderings_disagree():
    trained = {
        "fov-height-100-100": [_summary(collision=5)] * 3,
        "fov-height-100-300": [_summary(collision=45)] * 3,
        "fov-height-step": [_summary(success=40)] * 3,
        "early-termination": [_summary(success=0)] * 3,
    }
    baselines = {
        "random": _summary(success=0), "random-down": _summary(success=16),
        "just-land": _summary(success=20),
    }  # fmt: skip
    assert _verdicts(trained, baselines) == ["disagrees"] * 4


def test_too_few_episodes_leave_it_undecided():
    trained = {r: [_summary(n=6, collision=3, success=1)] for r in REWARDS}
    baselines = {b: _summary(n=6, success=1) for b in ("random", "random-down", "just-land")}
    assert _verdicts(trained, baselines) == ["undecided"] * 4
