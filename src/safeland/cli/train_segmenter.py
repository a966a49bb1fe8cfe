"""``safeland train-segmenter``: train a learned landing-site detector on rendered views."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--scene",
        required=True,
        help="training scene set, e.g. meadow:0-79,urban:0-79 (views are rendered from these)",
    )
    parser.add_argument("--out", required=True, help="segmenter file to write (.pt)")
    parser.add_argument("--steps", type=int, default=None, help="gradient steps (default 3000)")
    parser.add_argument("--batch-size", type=int, default=None, help="views per step (default 128)")
    parser.add_argument("--seed", type=int, default=0, help="training seed (default 0)")
    parser.add_argument(
        "--eval-scene",
        default=None,
        help="scene set to report cell accuracy on after training (must share no scene "
        "with --scene), e.g. urban:1000-1009",
    )
    parser.add_argument(
        "--env",
        action="append",
        default=[],
        metavar="SECTION__FIELD=VALUE",
        help="env config field for camera, motion and scene settings, e.g. "
        "camera__width=32 (repeatable)",
    )
    parser.add_argument(
        "--arch",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="detector shape (SegmenterArch): stem, width, dilations, inputs (rgb or relative: "
        "chromaticity and luminance against a window x window neighbourhood) or window, e.g. "
        "stem=32, dilations=1,2,4,8,1 or inputs=relative (repeatable; default stem=16 "
        "width=32 dilations=1,2,4,8 inputs=rgb window=9)",
    )
    parser.add_argument(
        "--train",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="a training field (SegmenterTraining) other than steps and batch size, e.g. "
        "low_share=0.6, learning_rate=1e-3, shadows=0.5, grain=0.2, or the view "
        "augmentation's augment__noise=2, augment__blur=0.5, augment__gamma=0.5 (repeatable; "
        "default low_share=0.3, no shadows or grain, augment exposure=0.7 colour=0.2 noise=6 "
        "blur=1.2, no gamma, saturation or contrast)",
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        help="threads generating the training scenes before training starts (default: the "
        "CPU cores this process may use)",
    )
    parser.add_argument("--overwrite", action="store_true", help="replace an existing --out")
    parser.add_argument("--no-progress", action="store_true", help="no progress line")


def run(args: argparse.Namespace) -> int:
    from safeland.cli._assignments import parse_assignments, parse_env_overrides
    from safeland.config import EnvConfig
    from safeland.sim.scenes.make import SceneCollection
    from safeland.sim.scenes.spec import check_disjoint, parse_scene_set
    from safeland.train.jobs import available_cores
    from safeland.train.run import git_commit
    from safeland.train.segmenter import (
        SegmenterArch,
        evaluate_segmenter,
        file_sha256,
        save_segmenter,
        train_segmenter,
    )

    out = Path(args.out)
    if out.exists() and not args.overwrite:
        raise FileExistsError(f"--out {str(out)!r} exists; pass --overwrite to replace it")
    if out.suffix != ".pt":
        raise ValueError(f"--out must name a .pt file, got {str(out)!r}")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    workers = args.workers if args.workers is not None else available_cores()
    changes = {}
    if args.steps is not None:
        changes["steps"] = args.steps
    if args.batch_size is not None:
        changes["batch_size"] = args.batch_size
    training = segmenter_training(args.train, changes)
    shape = parse_assignments(args.arch, SegmenterArch(), "--arch", "FIELD=VALUE (e.g. stem=32)",
                              exclude=("ceiling",))  # fmt: skip
    train_set = parse_scene_set(args.scene)
    if args.eval_scene is not None:
        check_disjoint(train_set, args.eval_scene)
    config = EnvConfig().replace(**parse_env_overrides(args.env))
    arch = SegmenterArch(ceiling=float(config.motion.ceiling), **shape)  # checked before work
    scene_config = config.scene
    scenes = SceneCollection(train_set, scene_config)
    materialised = scenes.materialise(workers=workers, progress=not args.no_progress)
    net, record = train_segmenter(
        materialised,
        camera=config.camera,
        motion=config.motion,
        arch=arch,
        training=training,
        seed=args.seed,
        progress=not args.no_progress,
    )
    record["train_scenes"] = train_set.spec or ",".join(train_set.names)
    record["camera"] = {
        "width": config.camera.width,
        "height": config.camera.height,
        "fov_deg": config.camera.fov_deg,
        "relief": config.camera.relief,
    }
    record["git"] = git_commit()
    record["command"] = ["safeland", "train-segmenter", *sys.argv[2:]]
    if args.eval_scene is not None:
        ev = SceneCollection(args.eval_scene, scene_config)
        record["evaluation"] = {
            "scenes": args.eval_scene,
            **evaluate_segmenter(
                net, ev.materialise(workers=workers), camera=config.camera, motion=config.motion
            ),
        }
    save_segmenter(net, out, record)
    ev_text = ""
    if "evaluation" in record:
        e = record["evaluation"]
        ev_text = f"; cell accuracy {e['cell_accuracy']:.3f} on {e['scenes']}"
    print(
        f"trained {record['steps']} steps ({record['views']:,} views) in {record['wall_s']:.0f} s"
        f"{ev_text}; segmenter: {out} (sha256 {file_sha256(out)[:12]})"
    )
    return 0


def segmenter_training(items: list[str], changes: dict | None = None, flag: str = "--train",
                       reserved: str = "set {key} with --{option}"):  # fmt: skip
    """The :class:`SegmenterTraining` of ``changes`` (its steps and batch size) and the
    ``flag FIELD=VALUE`` items, ``augment__FIELD`` setting a field of its augmentation; an
    item setting steps or batch size is refused, saying where they are set (``reserved``, a
    template of ``key`` and its ``option``)."""
    import dataclasses

    from safeland.cli._assignments import parse_assignments
    from safeland.config import ConfigError
    from safeland.train.segmenter import SegmenterTraining

    for item in items:
        key = item.partition("=")[0].strip()
        if key in ("steps", "batch_size"):
            hint = reserved.format(key=key, option=key.replace("_", "-"))
            raise ConfigError(f"{flag} {item!r}: {hint}")
    default = SegmenterTraining()
    fields = parse_assignments(items, default, flag,
                               "FIELD=VALUE (e.g. low_share=0.6 or augment__noise=2)",
                               exclude=("steps", "batch_size"))  # fmt: skip
    augment = {k.removeprefix("augment__"): v for k, v in fields.items() if "__" in k}
    plain = {k: v for k, v in fields.items() if "__" not in k}
    changes = changes or {}
    return SegmenterTraining(
        **plain, **changes, augment=dataclasses.replace(default.augment, **augment)
    )
