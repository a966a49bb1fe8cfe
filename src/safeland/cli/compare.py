"""``safeland compare``: evaluate several agents on the same episodes, one table."""

from __future__ import annotations

import argparse

from safeland.cli._evaluation_args import (
    add_episode_arguments,
    agent_specs,
    env_config,
    evaluation_config,
    note_deployed_patience,
)

BASELINES = ("random", "random-down", "just-land", "explicit-lsd")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--agents",
        nargs="+",
        default=list(BASELINES),
        metavar="AGENT",
        help="agent names or PATH.zip files, space- or comma-separated (default: "
        + " ".join(BASELINES)
        + ")",
    )
    add_episode_arguments(parser)


def run(args: argparse.Namespace) -> int:
    from safeland.agents import make_agent
    from safeland.evaluation import compare
    from safeland.evaluation.results import prepare_output_dir

    cfg = env_config(args)
    ev = evaluation_config(args)
    prepare_output_dir(args.out, args.overwrite)
    agents = [make_agent(a, cfg, algorithm=args.algo) for a in agent_specs(args.agents)]
    for agent in agents:
        note_deployed_patience(agent, ev)
    results, paths = compare(
        agents, args.out, cfg, ev, overwrite=args.overwrite, progress=not args.no_progress
    )
    print(paths[0].read_text(), end="")
    seconds = sum(r.elapsed_s for r in results)
    print(f"{len(results)} agents x {ev.episodes} episodes in {seconds:.1f} s")
    for path in paths:
        print(f"table: {path}")
    if args.plot:
        from safeland.plots import plot_directory

        for path in plot_directory(args.out):
            print(f"figure: {path}")
    return 0
