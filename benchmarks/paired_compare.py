"""Paired comparison of evaluations that flew the same episodes: is one agent better?

    python benchmarks/paired_compare.py THIS BASELINE [THIS BASELINE ...]

Each THIS / BASELINE is a ``safeland evaluate`` output folder, or a folder of them (one per
family, matched by name). The episodes of every pair are joined on scene and episode seed
(the same ``--seed`` and scenes give the same starts) and pooled over the pairs, so three
training seeds' evaluations give one verdict. It prints, per pair and pooled, the successes,
the episodes only one of the two landed, the difference of the success rates with its paired
95 % interval (Newcombe 1998, method 10) and the exact McNemar p-value: on the same starts
much narrower than two Wilson intervals side by side. Nothing is re-flown.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from safeland.evaluation.compare import paired_comparison
from safeland.evaluation.results import evaluation_dirs, read_result


def pairs_of(this: Path, baseline: Path) -> list[tuple]:
    """The results of ``this`` and ``baseline`` paired folder by folder (by name)."""
    a, b = evaluation_dirs(this), evaluation_dirs(baseline)
    if [d.name for d in a] != [d.name for d in b] and not (len(a) == len(b) == 1):
        raise ValueError(
            f"{str(this)!r} and {str(baseline)!r} hold different evaluations: "
            f"{[d.name for d in a]} against {[d.name for d in b]}"
        )
    return [(read_result(x), read_result(y)) for x, y in zip(a, b, strict=True)]


def line(label: str, result: dict) -> str:
    lo, hi = result["ci95"]
    wins = result["both"] + result["only_this"]
    base = result["both"] + result["only_baseline"]
    return (
        f"| {label} | {wins} | {base} | {result['episodes']} | {result['only_this']} | "
        f"{result['only_baseline']} | {100 * result['difference']:+.1f} "
        f"[{100 * lo:+.1f}, {100 * hi:+.1f}] | {result['mcnemar_p']:.3g} |"
    )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folders", nargs="+", type=Path, help="THIS BASELINE [THIS BASELINE ...]")
    args = p.parse_args(argv)
    if len(args.folders) % 2:
        p.error("give the folders in pairs: THIS BASELINE [THIS BASELINE ...]")
    pairs = [pairs_of(args.folders[i], args.folders[i + 1]) for i in range(0, len(args.folders), 2)]
    print("| pair | this | baseline | episodes | only this | only baseline | "
          "difference, points [paired 95 % CI] | McNemar p |")  # fmt: skip
    print("|---|---:|---:|---:|---:|---:|---|---:|")
    for i, group in enumerate(pairs):
        label = f"{args.folders[2 * i]} vs {args.folders[2 * i + 1]}"
        print(line(label, paired_comparison(group)))
    if len(pairs) > 1:
        print(line("pooled", paired_comparison([x for g in pairs for x in g])))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
