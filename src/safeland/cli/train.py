"""``safeland train``: train PPO (Stable-Baselines3) on the landing task into a run directory."""

from __future__ import annotations

import argparse
import sys

from safeland.cli._assignments import parse_env_overrides, parse_hp_overrides
from safeland.config import REWARD_PRESETS, ConfigError
from safeland.train.presets import TRAIN_PRESETS, train_preset


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--preset",
        default="fast",
        help=f"training preset, one of {', '.join(TRAIN_PRESETS)} (default fast)",
    )
    parser.add_argument(
        "--reward",
        default=None,
        help=f"reward preset, one of {', '.join(REWARD_PRESETS)} (default: the preset's)",
    )
    parser.add_argument(
        "--scene",
        default=None,
        help="scene or scene set to train on, e.g. checkerboard, urban:17 or "
        "meadow:0-49,urban:0-49 (default checkerboard); each episode draws one",
    )
    parser.add_argument("--seed", type=int, default=0, help="training seed (default 0)")
    parser.add_argument("--out", required=True, help="run directory (created; must not hold a run)")
    parser.add_argument(
        "--total-steps", type=int, default=None, help="env steps to train (overrides the preset)"
    )
    parser.add_argument(
        "--resume",
        action="store_true",
        help="continue the interrupted run in --out from its last checkpoint",
    )
    parser.add_argument(
        "--hp",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="override one field of the preset, e.g. --hp lr_schedule=linear --hp "
        "ent_coef=0.005 --hp cnn_channels=32,64,64 (repeatable; recorded in run.json)",
    )
    parser.add_argument(
        "--env",
        action="append",
        default=[],
        metavar="SECTION__FIELD=VALUE",
        help="set one env config field, e.g. --env scene__cache_size=512 --env "
        "randomize__noise=4 (repeatable; recorded in run.json)",
    )
    parser.add_argument(
        "--init-from",
        default=None,
        metavar="MODEL.zip",
        help="start from the weights of a saved model of the same architecture "
        "(fine-tuning) instead of a random initialisation",
    )
    parser.add_argument(
        "--mobilenet-weights",
        default=None,
        help="state_dict file of torchvision's mobilenet_v2 ImageNet weights (thesis preset)",
    )
    parser.add_argument(
        "--segmenter",
        default=None,
        metavar="FILE.pt",
        help="learned landing-site detector (from safeland train-segmenter) that encoder "
        "'segmenter' freezes under its trainable head",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    preset = train_preset(args.preset)
    if args.hp:
        if args.resume:
            raise ConfigError("--hp cannot change a run being resumed (its preset is recorded)")
        preset = preset.replace(**parse_hp_overrides(args.hp))
    if args.reward is not None and args.reward not in REWARD_PRESETS:
        raise ConfigError(f"--reward must be one of {sorted(REWARD_PRESETS)}, got {args.reward!r}")
    if args.total_steps is not None and args.total_steps < 1:
        raise ConfigError(f"--total-steps must be an integer >= 1, got {args.total_steps}")
    if args.env and args.resume:
        raise ConfigError("--env cannot change a run being resumed (its config is recorded)")
    config = None
    if args.scene is not None or args.env:
        from safeland.config import EnvConfig
        from safeland.sim.scenes.spec import parse_scene_set

        changes = parse_env_overrides(args.env)
        if args.scene is not None:
            parse_scene_set(args.scene)  # raises naming the allowed forms
            changes["scene__name"] = args.scene
        # on the preset's own env settings (the continuous task's, which wind needs)
        config = EnvConfig().replace(**{**dict(preset.env), **changes})
    from safeland.train.run import train

    result = train(
        preset,
        args.out,
        reward=args.reward,
        seed=args.seed,
        total_steps=args.total_steps,
        resume=args.resume,
        config=config,
        mobilenet_weights=args.mobilenet_weights,
        segmenter=args.segmenter,
        init_from=args.init_from,
        progress=not args.no_progress,
        command=["safeland", "train", *sys.argv[2:]] if sys.argv[1:2] == ["train"] else None,
    )
    print(
        f"trained {result.num_timesteps:,} steps in {result.wall_s:.1f} s "
        f"({result.steps_per_s:,.0f} steps/s, encoder {result.encoder}); model: {result.model_path}"
    )
    if result.best is not None:
        b = result.best
        print(
            f"selected: {result.best_path} ({b['successes']}/{b['episodes']} greedy selection "
            f"episodes at {b['steps']:,} steps)"
        )
    return 0
