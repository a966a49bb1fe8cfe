"""``safeland plot``: draw the figures of an evaluation or comparison directory."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("directory", type=Path, help="an evaluate or compare --out directory")
    parser.add_argument(
        "--episode",
        type=int,
        default=None,
        help="episode of the reward-surface figure and the video (default 0)",
    )
    parser.add_argument("--no-video", action="store_true", help="skip the episode GIF")


def run(args: argparse.Namespace) -> int:
    from safeland.plots import plot_directory

    if not args.directory.is_dir():
        raise FileNotFoundError(f"directory {str(args.directory)!r} does not exist")
    for path in plot_directory(args.directory, episode=args.episode, video=not args.no_video):
        print(f"figure: {path}")
    return 0
