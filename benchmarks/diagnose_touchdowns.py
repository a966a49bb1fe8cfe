"""Where does an agent land when it lands on unsafe ground? Relief or semantics, per family.

    python benchmarks/diagnose_touchdowns.py EVAL_DIR [EVAL_DIR ...] [--each]

Each ``EVAL_DIR`` (one table each) is a ``safeland evaluate`` output on family scenes, or a
folder of them (one per family, as ``bench_heldout.py`` writes). For every unsafe landing
its touchdown point (``episodes.csv``) is looked up in the same scene generated with the
elevation criterion off (:data:`~diagnose_slopes.NO_CRITERION`: the family's semantics
alone, the texture bit for bit): ``relief`` where the semantics call that ground safe and
only the slope and roughness criterion forbids it, ``semantic`` where the semantics forbid
it. Printed per family: the unsafe landings of each kind, and the texture's mean colour and
standard deviation (grey levels, per channel, averaged over the landings) over the 1.2 m
touchdown footprint of the semantic ones: what the ground that fooled the agent looks like
(``--each``: every one of them, a line each).
Family scenes are generated with the default scene config (``--scene-store DIR`` reads or
keeps them).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import functools
import importlib.util
from collections import defaultdict
from pathlib import Path

import numpy as np

from safeland.config import SceneConfig
from safeland.evaluation.results import evaluation_dirs
from safeland.sim.scenes.make import SceneCollection
from safeland.sim.scenes.spec import parse_scene_name
from safeland.sim.scenes.store import use_scene_store

_spec = importlib.util.spec_from_file_location(
    "diagnose_slopes", Path(__file__).with_name("diagnose_slopes.py")
)
_slopes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_slopes)
NO_CRITERION = _slopes.NO_CRITERION


def episode_files(root: Path) -> list[Path]:
    """The ``episodes.csv`` of evaluation folder ``root`` or of its evaluation sub-folders."""
    return [d / "episodes.csv" for d in evaluation_dirs(root)]


@functools.lru_cache(maxsize=8)
def _scene(name: str, config: SceneConfig):
    return SceneCollection(name, config)[0]  # the active --scene-store's, when there is one


def classify(scene_name: str, x: float, y: float, config: SceneConfig) -> tuple[str, np.ndarray]:
    """``("relief" | "semantic", footprint texels (K, 3))`` for a touchdown at ``(x, y)`` m on
    family scene ``scene_name`` generated under ``config``."""
    scene = _scene(scene_name, config)
    off = dataclasses.replace(config, max_slope_deg=NO_CRITERION.max_slope_deg,
                              max_roughness=NO_CRITERION.max_roughness)  # fmt: skip
    semantic = _scene(scene_name, off)
    kind = "relief" if bool(semantic.safe_at(np.array([x]), np.array([y]))[0]) else "semantic"
    row, col = scene.world_to_texel(np.array([x]), np.array([y]))
    half = max(int(round(config.footprint / 2 * config.texels_per_metre)), 1)
    i, j = int(row[0]), int(col[0])
    patch = scene.texture[max(i - half, 0) : i + half, max(j - half, 0) : j + half]
    return kind, patch.reshape(-1, 3).astype(np.float64)


def diagnose(files: list[Path], config: SceneConfig) -> dict[str, dict]:
    """Per family: episodes, unsafe landings by kind, and the semantic ones' colour stats."""
    out: dict[str, dict] = defaultdict(lambda: {"episodes": 0, "relief": 0, "semantic": 0,
                                                "means": [], "stds": [], "each": []})  # fmt: skip
    for path in files:
        with path.open(newline="") as f:
            for row in csv.DictReader(f):
                parsed = parse_scene_name(row["scene"])
                if parsed.kind != "family":
                    continue
                fam = out[parsed.family]
                fam["episodes"] += 1
                if row["outcome"] != "unsafe-landing":
                    continue
                x, y = float(row["touchdown_x"]), float(row["touchdown_y"])
                kind, patch = classify(row["scene"], x, y, config)
                fam[kind] += 1
                if kind == "semantic":
                    fam["means"].append(patch.mean(axis=0))
                    fam["stds"].append(patch.std(axis=0))
                    fam["each"].append((row["scene"], x, y, fam["means"][-1], fam["stds"][-1]))
    return dict(out)


def each_table(result: dict[str, dict]) -> str:
    """One line per unsafe landing on semantics: scene, point, footprint colour and std."""
    lines = ["| scene | touchdown (m) | mean colour | std (grey levels) |", "|---|---|---|---|"]
    for r in result.values():
        for scene, x, y, mean, std in r["each"]:
            lines.append(f"| {scene} | ({x:.1f}, {y:.1f}) | {_rgb([mean])} | {_rgb([std])} |")
    return "\n".join(lines)


def _rgb(values: list[np.ndarray]) -> str:
    return "-" if not values else "(" + ", ".join(f"{v:.0f}" for v in np.mean(values, 0)) + ")"


def table(result: dict[str, dict]) -> str:
    lines = [
        "| family | episodes | unsafe landings | on relief | on semantics | semantic ones' "
        "mean colour | their std (grey levels) |",
        "|---|---|---|---|---|---|---|",
    ]
    for family, r in result.items():
        lines.append(
            f"| {family} | {r['episodes']} | {r['relief'] + r['semantic']} | {r['relief']} | "
            f"{r['semantic']} | {_rgb(r['means'])} | {_rgb(r['stds'])} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("eval_dirs", nargs="+", type=Path, help="safeland evaluate output folders")
    p.add_argument("--scene-store", default=None, metavar="DIR",
                   help="folder keeping generated scenes (safeland --scene-store)")  # fmt: skip
    p.add_argument(
        "--each",
        action="store_true",
        help="list every unsafe landing on semantics with its ground's colour",
    )
    args = p.parse_args(argv)
    with use_scene_store(args.scene_store):
        for root in args.eval_dirs:
            result = diagnose(episode_files(root), SceneConfig())
            print(f"\n{root}\n")
            print(table(result))
            if args.each:
                print()
                print(each_table(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
