"""``safeland scenes``: list the procedural scene families; optionally draw their images, or
survey and prune a scene store."""

from __future__ import annotations

import argparse
import os

from safeland.config import SceneConfig


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--images",
        metavar="DIR",
        help="also write DIR/<family>.png per family: texture beside texture with the safe "
        "mask overlaid (green safe, red unsafe), one row per seed (needs Pillow)",
    )
    parser.add_argument(
        "--seeds",
        default="0,1",
        help="comma-separated seeds drawn in --images (default: 0,1)",
    )
    parser.add_argument(
        "--size",
        type=int,
        default=360,
        help="side in pixels of each drawn panel, area-averaged from the scene's texture "
        "(default: %(default)s)",
    )
    parser.add_argument(
        "--store",
        metavar="DIR",
        help="survey the scene store in DIR (a --scene-store folder): its scenes of this "
        "safeland's generator, those of another (no run of this code reads them) and the "
        "temporary files killed runs left",
    )
    parser.add_argument(
        "--prune",
        action="store_true",
        help="with --store: remove the scenes of another generator and the temporary files "
        "older than an hour (nothing else in DIR is touched)",
    )


def run(args: argparse.Namespace) -> int:
    from safeland.sim.scenes import FAMILIES

    if args.prune and args.store is None:
        raise ValueError("--prune needs --store DIR (the scene store to prune)")
    if args.store is not None:
        return _survey_store(args.store, args.prune)
    seeds = _image_seeds(args) if args.images else None  # bad arguments refused first
    for fam in FAMILIES.values():
        lo, hi = fam.safe_band
        print(f"{fam.name}\tsafe {lo:.0%}-{hi:.0%} of the flyable area\t{fam.description}")
    if args.images:
        _write_images(args, seeds)
    return 0


def _image_seeds(args: argparse.Namespace) -> list[int]:
    """The seeds ``--images`` draws, ``--seeds`` and ``--size`` checked."""
    try:
        seeds = [int(s) for s in args.seeds.split(",")]
    except ValueError:
        raise ValueError(f"--seeds must be comma-separated integers, got {args.seeds!r}") from None
    if not 16 <= args.size <= 2048:
        raise ValueError(f"--size must be in [16, 2048] pixels, got {args.size}")
    if not 1 <= len(seeds) <= 16:
        raise ValueError(f"--seeds must name 1 to 16 seeds, got {len(seeds)}")
    return seeds


def _write_images(args: argparse.Namespace, seeds: list[int]) -> None:
    import numpy as np

    try:
        from PIL import Image
    except ImportError:
        raise ImportError(
            "safeland scenes --images needs Pillow: pip install 'safeland[scenes]'"
        ) from None
    from safeland.sim.scenes import FAMILIES, family_scene, safe_overlay

    os.makedirs(args.images, exist_ok=True)

    def panel(rgb: np.ndarray) -> np.ndarray:
        small = Image.fromarray(rgb).resize((args.size, args.size), Image.Resampling.BOX)
        return np.asarray(small)

    for name in FAMILIES:
        rows = []
        for seed in seeds:
            scene = family_scene(name, seed, SceneConfig())
            gap = np.full((args.size, 6, 3), 255, np.uint8)
            rows.append(
                np.concatenate([panel(scene.texture), gap, panel(safe_overlay(scene))], axis=1)
            )
        sep = np.full((6, rows[0].shape[1], 3), 255, np.uint8)
        picture = np.concatenate([r for row in rows for r in (row, sep)][:-1], axis=0)
        path = os.path.join(args.images, f"{name}.png")
        Image.fromarray(picture).quantize(256, dither=Image.Dither.NONE).save(path, optimize=True)
        print(f"wrote {path}")


def _survey_store(folder: str, prune: bool) -> int:
    from safeland.sim.scenes.store import SceneStore

    if not os.path.isdir(folder):
        raise ValueError(f"--store {folder!r} is not a folder (a --scene-store DIR)")
    store = SceneStore(folder)
    print(f"scene store {folder}: {store.survey().line()}")
    if prune:
        removed = store.prune()
        mb = (removed.stale_bytes + removed.temporary_bytes) / 1e6
        print(f"removed {removed.stale} scenes of another generator and {removed.temporary} "
              f"temporary files ({mb:,.0f} MB)")  # fmt: skip
    return 0
