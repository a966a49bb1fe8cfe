"""benchmarks/diagnose_touchdowns.py: an unsafe landing is put down to relief or to the
family's semantics by the scene generated without the elevation criterion."""

import csv
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from safeland.config import SceneConfig
from safeland.sim.scenes import family_scene

_PATH = Path(__file__).resolve().parents[2] / "benchmarks" / "diagnose_touchdowns.py"
_spec = importlib.util.spec_from_file_location("diagnose_touchdowns", _PATH)
diag = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(diag)

FIELDS = ["episode", "seed", "scene", "outcome", "touchdown_x", "touchdown_y"]


def _world(scene, mask):
    """World (x, y) of the centre of the first texel inside the walls where ``mask`` holds."""
    x0, x1, y0, y1 = scene.extent
    h, w = mask.shape
    xs = x0 + (np.arange(w) + 0.5) * (x1 - x0) / w
    ys = y1 - (np.arange(h) + 0.5) * (y1 - y0) / h
    inside = (np.abs(ys)[:, None] < 14) & (np.abs(xs)[None, :] < 14)
    i, j = np.argwhere(mask & inside)[0]
    return float(xs[j]), float(ys[i])


def test_relief_and_semantic_landings_are_told_apart_and_successes_only_counted(tmp_path):
    scene = family_scene("glacier", 2000)
    semantic = family_scene("glacier", 2000, diag.NO_CRITERION)
    relief_xy = _world(scene, semantic.safe & ~scene.safe)
    semantic_xy = _world(scene, ~semantic.safe)
    rows = [
        (0, 1, "glacier:2000", "unsafe-landing", *relief_xy),
        (1, 2, "glacier:2000", "unsafe-landing", *semantic_xy),
        (2, 3, "glacier:2000", "success", 0.0, 0.0),
        (3, 4, "checkerboard", "unsafe-landing", 0.0, 0.0),  # not a family: skipped
    ]
    run = tmp_path / "glacier"
    run.mkdir()
    (run / "summary.json").write_text("{}")  # what marks an evaluation folder
    with (run / "episodes.csv").open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(FIELDS)
        writer.writerows(rows)
    result = diag.diagnose(diag.episode_files(tmp_path), SceneConfig())
    g = result["glacier"]
    assert (g["episodes"], g["relief"], g["semantic"]) == (3, 1, 1)
    assert len(g["means"]) == 1 and "| glacier | 3 | 2 | 1 | 1 |" in diag.table(result)
    assert diag.each_table(result).count("| glacier:2000 |") == 1  # the semantic one
    with pytest.raises(FileNotFoundError, match="holds no evaluation"):
        diag.episode_files(tmp_path / "glacier" / "none")
