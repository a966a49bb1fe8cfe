"""What real shade looks like to a detector: colour, texture and calls by kind of cell.

    python benchmarks/diagnose_shade.py [--segmenter FILE.pt] [--real benchmarks/real_scenes]
        [--scenes meadow:0-7,urban:0-7,...] [--views 512]

Views are drawn as the detector's training draws them (:func:`~safeland.train.segmenter.
sample_views`, no augmentation): ``--views`` over the real orthophoto scenes of ``--real``
together, and ``--views`` over each family's scenes of ``--scenes`` (by default eight of the
training seeds of each). Each 4 x 4-pixel cell wholly safe or wholly unsafe is put in one of
four classes, safe or unsafe, in shade (mean luminance below 0.45) or in sun, and printed
per set and class: the cells, their luminance, their chromaticity (red, green, blue: each
channel less the pixel's mean channel over that mean, as ``SegmenterArch(inputs="relative")``
sees it; 0 for grey), their texture (the standard deviation of the log luminance less its
9 x 9 mean, within the cell) and the detector's mean safe probability with the share it
calls safe (p >= 0.8). Real ground whose colour or texture no family's safe ground has is
ground the detector has not learned to call safe. The default detector is the shipped
``segmenter-scenes-64.pt``.
"""

from __future__ import annotations

import argparse
from importlib.resources import files
from pathlib import Path

import numpy as np
import torch

from bench_real_scenes import (  # the real scenes, listed as that study lists them
    SCENES,
    scene_files,
)
from safeland.agents.detector import (
    CELL,
    SegmenterArch,
    SegmenterFileError,
    load_segmenter,
    relative_inputs,
)
from safeland.config import CameraConfig, ConfigError, MotionConfig, SceneConfig
from safeland.sim.scenes.make import make_scene
from safeland.sim.scenes.spec import parse_scene_name, parse_scene_set
from safeland.train.segmenter import cell_targets, sample_views

SHADE = 0.45
"""Mean cell luminance (of [0, 1]) below which a cell is in shade."""
CLASSES = ("safe, shade", "safe, sun", "unsafe, shade", "unsafe, sun")
FAMILIES = "meadow:0-7,urban:0-7,construction:0-7,glacier:0-7,farmland:0-7,coast:0-7"


def cell_means(x: np.ndarray) -> np.ndarray:
    """``(N, C, H, W)`` -> the mean of each 4 x 4-pixel cell ``(N, C, H/4, W/4)``, channel
    by channel as the segmenter's targets are averaged (:func:`cell_targets`)."""
    n, c, h, w = x.shape
    return cell_targets(np.asarray(x, np.float32).reshape(n * c, h, w)).reshape(
        n, c, h // CELL, w // CELL
    )


def cell_luminance(image: np.ndarray) -> np.ndarray:
    """Mean luminance in [0, 1] of each cell ``(N, H/4, W/4)`` of uint8 images."""
    return cell_means(image.astype(np.float32).mean(axis=1, keepdims=True) / 255.0)[:, 0]


def cell_classes(lum: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Class index of each cell ``(N, H/4, W/4)`` of cell luminance ``lum`` and safe fraction
    ``target``: 0-3 as :data:`CLASSES`, -1 for a cell on an edge between safe and unsafe
    ground."""
    out = np.full(target.shape, -1, np.int64)
    shade = lum < SHADE
    out[(target >= 0.99) & shade] = 0
    out[(target >= 0.99) & ~shade] = 1
    out[(target <= 0.01) & shade] = 2
    out[(target <= 0.01) & ~shade] = 3
    return out


def view_statistics(scenes, views: int, net, seed: int = 0) -> list[dict]:
    """One dict per class of the cells of ``views`` views of ``scenes``: cells, luminance,
    chromaticity, texture and the detector's calls (absent for a class with no cell)."""
    camera, motion = CameraConfig(), MotionConfig()
    image, z, target = sample_views(scenes, views, np.random.default_rng(seed), camera, motion)
    rel = relative_inputs(torch.from_numpy(image).float() / 255.0, SegmenterArch().window).numpy()
    chroma = cell_means(rel[:, :3])
    n, _, h, w = rel.shape
    texture = rel[:, 3].reshape(n, h // CELL, CELL, w // CELL, CELL).std(axis=(2, 4))
    lum = cell_luminance(image)
    p = net.predict_safe(image, z)
    kind = cell_classes(lum, target)
    rows = []
    for k, name in enumerate(CLASSES):
        m = kind == k
        if not m.any():
            continue
        rows.append({
            "class": name, "cells": int(m.sum()), "luminance": float(lum[m].mean()),
            "chroma": [float(chroma[:, c][m].mean()) for c in range(3)],
            "texture": float(texture[m].mean()), "p": float(p[m].mean()),
            "called_safe": float((p[m] >= 0.8).mean()),
        })  # fmt: skip
    return rows


def real_scenes(folder: Path) -> list:
    """The file scenes of ``folder`` (their descriptors, as the real-scene benchmark lists
    them), loaded as the env loads them."""
    return [make_scene(SceneConfig(name=str(p))) for p in scene_files(folder, "--real")]


def family_sets(spec: str) -> dict[str, list]:
    """The family scenes of the scene set ``spec``, grouped by family."""
    out: dict[str, list] = {}
    for name in parse_scene_set(spec).names:
        parsed = parse_scene_name(name)
        if parsed.kind != "family":
            raise SystemExit(f"--scenes: {name!r} is not a family scene (e.g. meadow:0)")
        out.setdefault(parsed.family, []).append(make_scene(SceneConfig(name=name)))
    return out


def table(sets: dict[str, list], views: int, net) -> str:
    lines = [
        "| scenes | cells | class | luminance | chroma r, g, b | texture | mean p | p >= 0.8 |",
        "|---|---:|---|---:|---|---:|---:|---:|",
    ]
    for label, scenes in sets.items():
        for r in view_statistics(scenes, views, net):
            c = ", ".join(f"{v:+.2f}" for v in r["chroma"])
            lines.append(
                f"| {label} | {r['cells']} | {r['class']} | {r['luminance']:.2f} | {c} | "
                f"{r['texture']:.3f} | {r['p']:.2f} | {r['called_safe']:.0%} |"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> str:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--segmenter", default=str(files("safeland") / "data/segmenter-scenes-64.pt"))
    ap.add_argument("--real", type=Path, default=SCENES, help="folder of real scene files")
    ap.add_argument("--scenes", default=FAMILIES, help=f"family scenes (default {FAMILIES})")
    ap.add_argument("--views", type=int, default=512, help="views per set (default 512)")
    args = ap.parse_args(argv)
    if args.views < 1:
        ap.error(f"--views must be >= 1, got {args.views}")
    if not args.real.is_dir():
        ap.error(f"--real: {str(args.real)!r} is not a folder")
    try:
        net, _ = load_segmenter(args.segmenter)
        sets = {"real": real_scenes(args.real), **family_sets(args.scenes)}
    except (ConfigError, SegmenterFileError) as err:
        ap.error(str(err))
    text = table(sets, args.views, net)
    print(text, flush=True)
    return text


if __name__ == "__main__":
    main()
