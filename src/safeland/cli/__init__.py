"""The ``safeland`` command line: argument parsing and exit codes, no logic of its own.

Each subcommand lives in its own module ``safeland.cli.<name>`` exposing
``add_arguments(parser)`` and ``run(args) -> int``; :data:`COMMANDS` lists them. Library
errors (``ConfigError`` and every ``ValueError``, ``OSError`` such as ``FileNotFoundError``,
``FileExistsError`` or ``PermissionError``, ``ImportError``) and refused arguments become a
one-line message on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import typing
import warnings

__all__ = ["main", "COMMANDS"]

COMMANDS: dict[str, str] = {
    # name: one-line help. Module safeland.cli.<name with - as _> implements it.
    "info": "print the version, the reward presets and the default configuration",
    "evaluate": "evaluate one agent on the fixed evaluation episodes; write result files",
    "compare": "evaluate several agents on the same episodes; write one comparison table",
    "plot": "draw the figures of an evaluation or comparison directory from its files",
    "check-backend": "fly JustLand episodes through an engine backend from a settings file",
    "scenes": "list the procedural scene families (name first), optionally draw their images",
    "train": "train PPO (Stable-Baselines3) on the landing task into a run directory",
    "train-segmenter": "train a learned landing-site detector on rendered views and masks",
    "distill": "teacher-student training (DAgger) of an image-only policy from a planner",
    "reproduce": "train and evaluate the thesis's four reward configurations; write a report",
    "sweep": "a grid of trainings, each evaluated, as Ray Tune trials (local or a cluster)",
}


SCENE_STORE_COMMANDS = ("evaluate", "compare", "train", "train-segmenter", "distill")
"""Commands that generate family scenes and so take ``--scene-store DIR``."""


class UsageError(Exception):
    """A command line argparse refused; the message is the one line to print."""


class _Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are one line (``PROG: error: ...``, exit code 2)
    raised as :class:`UsageError` instead of a usage block and ``sys.exit``."""

    def error(self, message: str) -> typing.NoReturn:
        raise UsageError(f"{self.prog}: error: {message} (see {self.prog} --help)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="safeland", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, help_text in COMMANDS.items():
        module = importlib.import_module(f"safeland.cli.{name.replace('-', '_')}")
        p = sub.add_parser(name, help=help_text, description=help_text)
        module.add_arguments(p)
        if name in SCENE_STORE_COMMANDS:
            p.add_argument(
                "--scene-store",
                default=None,
                metavar="DIR",
                help="folder that keeps generated family scenes for later runs: each scene is "
                "read from it when an earlier run (any of train-segmenter, distill, train, "
                "evaluate, compare, sweep) stored it under the same settings and code, else "
                "generated and stored (about 5 MB a scene; created if missing)",
            )
        p.set_defaults(_module=module)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except UsageError as exc:
        print(exc, file=sys.stderr)
        return 2
    shown = warnings.showwarning
    warnings.showwarning = _one_line_warning(args.command)
    try:
        # (a sweep hands its --scene-store to its trials once its file is checked)
        if args.command not in SCENE_STORE_COMMANDS or args.scene_store is None:
            return int(args._module.run(args) or 0)
        from safeland.sim.scenes.store import use_scene_store

        with use_scene_store(args.scene_store):
            return int(args._module.run(args) or 0)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except (ValueError, OSError, ImportError) as exc:  # OSError: a file that cannot be read
        message = " ".join(str(exc).split())  # one line, whatever the library wrote
        print(f"safeland {args.command}: error: {message}", file=sys.stderr)
        return 2
    finally:
        warnings.showwarning = shown


def _one_line_warning(command: str):
    """A ``warnings.showwarning`` that prints a library warning as one line on stderr, as
    errors are, without the source line Python's default shows, and each text once."""
    seen: set[str] = set()

    def show(message, category, filename, lineno, file=None, line=None) -> None:
        text = " ".join(str(message).split())
        if text not in seen:
            seen.add(text)
            print(f"safeland {command}: warning: {text}", file=sys.stderr)

    return show


if __name__ == "__main__":
    sys.exit(main())
