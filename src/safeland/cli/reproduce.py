"""``safeland reproduce``: train the thesis's four reward configurations under a protocol,
evaluate them and the baselines on the same episodes, and write a Markdown report."""

from __future__ import annotations

import argparse

from safeland.cli._evaluation_args import int_at_least
from safeland.config import PROTOCOLS
from safeland.train.presets import TRAIN_PRESETS


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", required=True, help="reproduction directory (reruns resume)")
    parser.add_argument(
        "--protocol",
        default="project",
        help=f"one of {', '.join(PROTOCOLS)}: the project's rules, or the thesis's code as its "
        "chapter-5 runs had it (default: project)",
    )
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
        "--long-factor",
        type=int_at_least(0, "--long-factor"),
        default=10,
        help="longer arm: one seed per configuration with this many times the budget (0: none)",
    )
    parser.add_argument(
        "--long-envs",
        type=int_at_least(1, "--long-envs"),
        default=8,
        help="batched envs of the longer arm (its only change)",
    )
    parser.add_argument(
        "--preset",
        default=None,
        help=f"training preset, one of {', '.join(TRAIN_PRESETS)} (default: the protocol's)",
    )
    parser.add_argument(
        "--episodes",
        type=int_at_least(1, "--episodes"),
        default=50,
        help="evaluation episodes per agent",
    )
    parser.add_argument(
        "--mobilenet-weights",
        default=None,
        help="torchvision's ImageNet mobilenet_v2 state dict file (mobilenet_v2-b0353104.pth)",
    )
    parser.add_argument(
        "--thesis-quirks",
        action="store_true",
        help="reproduce the thesis actor's bugs: a ReLU before the LogSoftmax, and the "
        "LogSoftmax over the batch axis in updates",
    )
    parser.add_argument(
        "--jobs",
        type=int_at_least(1, "--jobs"),
        default=None,
        help="training runs at once, each in its own process (default: as many as the cores "
        "hold at the preset's threads; 1: one after the other). Results do not depend on it",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def run(args: argparse.Namespace) -> int:
    from safeland.train.reproduce import reproduce

    report = reproduce(
        args.out,
        protocol=args.protocol,
        preset=args.preset,
        budget=args.budget,
        seeds=args.seeds,
        long_factor=args.long_factor,
        long_envs=args.long_envs,
        episodes=args.episodes,
        mobilenet_weights=args.mobilenet_weights,
        thesis_quirks=args.thesis_quirks,
        progress=not args.no_progress,
        jobs=args.jobs,
    )
    print(report.read_text())
    print(f"report: {report}")
    return 0
