"""``safeland sweep``: a multi-run study (a grid of trainings, each evaluated) as Ray Tune
trials, on this machine or a Ray cluster; ``--report`` rebuilds its summary table."""

from __future__ import annotations

import argparse

from safeland.cli._evaluation_args import int_at_least


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "spec",
        nargs="?",
        default=None,
        metavar="SPEC.yaml",
        help="sweep file: base train command, axes, evaluation (README, Sweeps)",
    )
    parser.add_argument("--out", default=None, help="sweep directory (new, or with --resume)")
    parser.add_argument(
        "--address",
        default=None,
        help="join the Ray cluster at this address (e.g. auto, or HEAD_IP:6379) instead of "
        "starting Ray on this machine",
    )
    parser.add_argument(
        "--resume",
        action="store_true",
        help="continue the sweep in --out (Tune's restore): finished trials are kept, the "
        "others resume from their checkpoints",
    )
    parser.add_argument(
        "--cpus",
        type=int_at_least(1, "--cpus"),
        default=None,
        help="CPUs of the local Ray (default: all of this machine's)",
    )
    parser.add_argument(
        "--report",
        default=None,
        metavar="DIR",
        help="rebuild the summary table of the sweep in DIR from its trials' files",
    )
    parser.add_argument(
        "--scene-store",
        default=None,
        metavar="DIR",
        help="folder that keeps generated family scenes, shared by the trials (and by any "
        "other command given the same folder): a trial reads each scene another stored "
        "under the same settings and code instead of generating it "
        "(about 5 MB a scene; created if missing; on a cluster, a folder every machine mounts)",
    )


def run(args: argparse.Namespace) -> int:
    from safeland.config import ConfigError

    if args.report is not None:
        if args.spec is not None or args.out is not None or args.resume:
            raise ConfigError("--report DIR takes no sweep file, --out or --resume")
        if args.scene_store is not None:
            raise ConfigError("--report DIR trains nothing and takes no --scene-store")
        from safeland.train.sweep import write_table

        path, text = write_table(args.report)
        print(text, end="")
        print(f"table: {path}")
        return 0
    if args.spec is None or args.out is None:
        raise ConfigError("safeland sweep needs SPEC.yaml and --out DIR (or --report DIR)")
    from safeland.train.sweep import run_sweep

    outcome = run_sweep(args.spec, args.out, address=args.address, resume=args.resume,
                        num_cpus=args.cpus, scene_store=args.scene_store)  # fmt: skip
    from pathlib import Path

    path = Path(args.out) / "table.md"
    print(path.read_text(), end="")
    print(f"table: {path}; TensorBoard: tensorboard --logdir {args.out}/runs")
    for name, error in outcome.failed.items():
        print(f"safeland sweep: trial {name} failed: {error}")
    if outcome.failed:
        print(f"{len(outcome.failed)} trials failed; rerun with --resume to retry them")
        return 1
    return 0
