"""``safeland evaluate``: fly one agent through the fixed evaluation episodes."""

from __future__ import annotations

import argparse

from safeland.cli._evaluation_args import (
    add_episode_arguments,
    env_config,
    evaluation_config,
    note_deployed_patience,
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--agent",
        required=True,
        help="random, random-down, just-land, explicit-lsd, explicit-learned:FILE.pt (the planner "
        "on a detector from safeland train-segmenter), or PATH.zip of a saved SB3 model",
    )
    add_episode_arguments(parser)


def run(args: argparse.Namespace) -> int:
    from safeland.agents import make_agent
    from safeland.evaluation import evaluate, write_result
    from safeland.evaluation.results import family_table, markdown_table, prepare_output_dir

    cfg = env_config(args)
    ev = evaluation_config(args)
    prepare_output_dir(args.out, args.overwrite)
    agent = make_agent(args.agent, cfg, algorithm=args.algo)
    note_deployed_patience(agent, ev)
    result = evaluate(agent, cfg, ev, progress=not args.no_progress)
    out = write_result(result, args.out, overwrite=args.overwrite)
    summary = result.summary()
    print(markdown_table([summary]), end="")
    if len(summary["families"]) > 1:
        print(family_table(summary), end="")
    print(f"{ev.episodes} episodes in {result.elapsed_s:.1f} s; results in {out}")
    timeouts = summary["outcomes"].get("timeout", 0)
    bounded = summary["patience"] is not None or getattr(agent, "patience", None) is not None
    if timeouts and not bounded and not cfg.continuous:  # (the planners have their own 60)
        print(f"note: {timeouts} of {ev.episodes} episodes ran out of time; --patience 60 makes "
              "an agent that has not descended on 60 steps descend (see README, Evaluating "
              "agents)")  # fmt: skip
    if args.plot:
        from safeland.plots import plot_directory

        for path in plot_directory(out):
            print(f"figure: {path}")
    return 0
