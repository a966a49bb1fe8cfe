"""``safeland distill``: teacher-student training (DAgger) of an image-only policy."""

from __future__ import annotations

import argparse
import sys

from safeland.cli._assignments import parse_hp_overrides
from safeland.train.distill import TEACHERS
from safeland.train.presets import TRAIN_PRESETS, train_preset


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--preset",
        default="fast",
        help=f"network and threads of the student, one of {', '.join(TRAIN_PRESETS)} "
        "(default fast; its num_envs envs fly together)",
    )
    parser.add_argument(
        "--scene", default=None, help="scene or scene set to train on (default checkerboard)"
    )
    parser.add_argument("--seed", type=int, default=0, help="training seed (default 0)")
    parser.add_argument("--out", required=True, help="run directory (created; must be empty)")
    parser.add_argument(
        "--segmenter",
        default=None,
        metavar="FILE.pt",
        help="frozen learned landing-site detector as the student's encoder (sets the "
        "preset's encoder to 'segmenter')",
    )
    parser.add_argument(
        "--teacher",
        default="explicit-lsd",
        choices=TEACHERS,
        help="the planner copied: on the ground-truth mask (explicit-lsd, the default), or on "
        "the --segmenter file's predicted mask (explicit-learned: images and altitude only, "
        "so the student can match it)",
    )
    parser.add_argument(
        "--teacher-level",
        type=float,
        default=None,
        metavar="LEVEL",
        help="the teacher planner's safe level in (0, 1]: a cell counts as safe from this "
        "fraction (default: the planner's own, 0.5 of the true mask for explicit-lsd, 0.7 "
        "of the predicted one for explicit-learned)",
    )
    parser.add_argument("--iterations", type=int, default=None, help="DAgger rounds (24)")
    parser.add_argument(
        "--steps-per-iteration", type=int, default=None, help="steps of every env per round (128)"
    )
    parser.add_argument(
        "--epochs", type=float, default=None, help="fit size per round in data-set passes (2)"
    )
    parser.add_argument(
        "--symmetry",
        action="store_true",
        help="fit each stored state in a random one of the eight turns and mirror images of "
        "its view, the teacher's action turned to match (needs --segmenter, body-frame "
        "lattice moves)",
    )
    parser.add_argument(
        "--hp", action="append", default=[], metavar="FIELD=VALUE", help="preset field"
    )
    parser.add_argument(
        "--env", action="append", default=[], metavar="SECTION__FIELD=VALUE", help="env field"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress lines")


def run(args: argparse.Namespace) -> int:
    from safeland.cli._assignments import parse_env_overrides
    from safeland.config import EnvConfig
    from safeland.sim.scenes.spec import parse_scene_set
    from safeland.train.distill import DistillConfig, distill

    preset = train_preset(args.preset)
    overrides = parse_hp_overrides(args.hp)
    if args.segmenter is not None:
        overrides.setdefault("encoder", "segmenter")
    if overrides:
        preset = preset.replace(**overrides)
    changes = parse_env_overrides(args.env)
    if args.scene is not None:
        parse_scene_set(args.scene)
        changes["scene__name"] = args.scene
    config = EnvConfig().replace(**changes)
    schedule = {
        k: v
        for k, v in (
            ("iterations", args.iterations),
            ("steps_per_iteration", args.steps_per_iteration),
            ("epochs", args.epochs),
        )
        if v is not None
    }
    if args.symmetry:
        schedule["symmetry"] = True
    result = distill(
        preset,
        args.out,
        config=config,
        seed=args.seed,
        schedule=DistillConfig(**schedule),
        segmenter=args.segmenter,
        teacher=args.teacher,
        teacher_level=args.teacher_level,
        progress=not args.no_progress,
        command=["safeland", "distill", *sys.argv[2:]],
    )
    print(
        f"distilled {result.states:,} labelled states in {result.wall_s:.0f} s (student = "
        f"teacher on {result.agreement:.1%} of the last round); model: {result.model_path}"
    )
    return 0
