"""``safeland reproduce``: train the thesis's four reward configurations, evaluate them and
the baselines on the same episodes, and write a Markdown report."""

from __future__ import annotations

import argparse

from safeland.cli._evaluation_args import int_at_least
from safeland.train.presets import TRAIN_PRESETS


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", required=True, help="reproduction directory (reruns resume)")
    parser.add_argument(
        "--budget",
        type=int_at_least(1, "--budget"),
        default=None,
        help="env steps per training run (default: preset's)",
    )
    parser.add_argument(
        "--seeds", type=int_at_least(1, "--seeds"), default=3, help="training seeds per reward"
    )
    parser.add_argument(
        "--preset", default="thesis", help=f"training preset, one of {', '.join(TRAIN_PRESETS)}"
    )
    parser.add_argument(
        "--episodes",
        type=int_at_least(1, "--episodes"),
        default=50,
        help="evaluation episodes per agent",
    )
    parser.add_argument("--mobilenet-weights", default=None, help="MobileNetV2 weights file")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def run(args: argparse.Namespace) -> int:
    from safeland.reproduce import reproduce
    from safeland.train.presets import train_preset

    train_preset(args.preset)  # validate before any work
    report = reproduce(
        args.out,
        budget=args.budget,
        seeds=args.seeds,
        preset=args.preset,
        episodes=args.episodes,
        mobilenet_weights=args.mobilenet_weights,
        progress=not args.no_progress,
    )
    print(report.read_text())
    print(f"report: {report}")
    return 0
