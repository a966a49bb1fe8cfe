"""Does a landing-site detector read a slope's steepness? Its calls on slopes, by steepness.

    python benchmarks/diagnose_slopes.py [--segmenter FILE.pt]
        [--scenes glacier:2000-2009,meadow:2000-2009] [--views 256]

For each family scene of ``--scenes``, ``--views`` views at poses drawn as the detector's
training draws them (:func:`~safeland.train.segmenter.sample_poses`): x, y in the walls, and
half of them at altitudes log-uniform between the touchdown height and 5 m, half in the reset
range. The cells (4 x 4 pixels) of ground unsafe by the elevation criterion
alone (safe by the family's semantics: the same scene generated without the criterion calls
them safe) are binned by their criterion slope (the footprint's mean slope,
:func:`~safeland.sim.scenes.canvas.footprint_slope`); printed per bin: the share the
detector calls safe with p >= 0.8, and of how many cells. A detector that reads steepness
calls fewer of them safe the steeper they are. The default detector is the shipped
``segmenter-scenes-64.pt``.
"""

from __future__ import annotations

import argparse
from importlib.resources import files

import numpy as np

from safeland.agents.detector import load_segmenter
from safeland.config import CameraConfig, MotionConfig, SceneConfig, TaskConfig
from safeland.sim.camera import render
from safeland.sim.scene import Scene
from safeland.sim.scenes import family_scene
from safeland.sim.scenes.canvas import Canvas, footprint_slope
from safeland.sim.scenes.spec import parse_scene_name, parse_scene_set
from safeland.train.segmenter import cell_targets, sample_poses

BINS = ((15.0, 17.5), (17.5, 20.0), (20.0, 25.0), (25.0, 35.0), (35.0, 90.0))
NO_CRITERION = SceneConfig(max_slope_deg=89.9, max_roughness=1e6)
"""A scene config whose elevation criterion rejects nothing: its safe mask is the family's
semantics (and the fence)."""


def slope_cells(family: str, seed: int, views: int, net, camera: CameraConfig):
    """``(criterion slope, called safe)`` of the cells of ``views`` views that lie (at least
    75 %) on ground unsafe by the elevation criterion alone."""
    config = SceneConfig()
    scene = family_scene(family, seed, config)
    semantic = family_scene(family, seed, NO_CRITERION)
    canvas = Canvas(config.size, config.texels_per_metre)
    slope = footprint_slope(scene.elevation, canvas, config.footprint)
    # One more scene over the same ground, its texture holding what each texel is: the
    # renderer then averages it over each pixel as it averages the image.
    aux = np.zeros((*scene.safe.shape, 3), np.uint8)
    aux[..., 0] = np.where(semantic.safe & ~scene.safe, 255, 0)
    aux[..., 1] = np.clip(np.rint(slope * 2.0), 0, 255)  # half-degree steps up to 127.5
    probe = Scene(texture=aux, safe=scene.safe, extent=scene.extent, name="probe")
    rng = np.random.default_rng((seed, 11))
    touchdown = TaskConfig().touchdown_height
    pos, yaw = sample_poses(rng, views, MotionConfig(), touchdown, low_share=0.5)
    image, _ = render(scene, pos, yaw, camera)
    what, _ = render(probe, pos, yaw, camera)
    p = net.predict_safe(image, pos[:, 2].astype(np.float32))
    alone = cell_targets(what[:, 0].astype(np.float32) / 255.0)
    steep = cell_targets(what[:, 1].astype(np.float32) / 2.0)
    keep = alone >= 0.75
    return steep[keep], p[keep] >= 0.8


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--segmenter", default=str(files("safeland") / "data/segmenter-scenes-64.pt"))
    ap.add_argument("--scenes", default="glacier:2000-2009,meadow:2000-2009")
    ap.add_argument("--views", type=int, default=256)
    args = ap.parse_args()
    net, _ = load_segmenter(args.segmenter)
    camera = CameraConfig()
    by_family: dict[str, list[int]] = {}
    for name in parse_scene_set(args.scenes).names:
        parsed = parse_scene_name(name)
        if parsed.kind != "family":
            raise SystemExit(f"--scenes: {name!r} is not a family scene (e.g. glacier:2000)")
        by_family.setdefault(parsed.family, []).append(int(parsed.seed))
    head = " | ".join(f"{lo:g}-{hi:g} deg" for lo, hi in BINS)
    print(f"cells unsafe by the elevation criterion alone, called safe (p >= 0.8), by criterion "
          f"slope; {args.views} views per scene")  # fmt: skip
    print(f"| family | scenes | cells | {head} |")
    for family, seeds in by_family.items():
        parts = [slope_cells(family, s, args.views, net, camera) for s in seeds]
        steep = np.concatenate([a for a, _ in parts])
        called = np.concatenate([b for _, b in parts])
        cols = []
        for lo, hi in BINS:
            m = (steep >= lo) & (steep < hi)
            cols.append(f"{called[m].mean():.1%} of {int(m.sum())}" if m.any() else "-")
        print(f"| {family} | {len(seeds)} | {len(steep)} | " + " | ".join(cols) + " |", flush=True)


if __name__ == "__main__":
    main()
