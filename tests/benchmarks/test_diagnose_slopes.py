"""benchmarks/diagnose_slopes.py: the cells it bins are the slopes the elevation criterion
rejects, and it counts a detector's calls on them."""

import importlib.util
from pathlib import Path

import numpy as np

from safeland.config import CameraConfig
from safeland.sim.scenes import family_scene

_PATH = Path(__file__).resolve().parents[2] / "benchmarks" / "diagnose_slopes.py"
_spec = importlib.util.spec_from_file_location("diagnose_slopes", _PATH)
diag = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(diag)


def test_without_the_criterion_a_scene_keeps_its_semantics_and_loses_no_safe_ground():
    scene = family_scene("glacier", 2000)
    semantic = family_scene("glacier", 2000, diag.NO_CRITERION)
    np.testing.assert_array_equal(scene.texture, semantic.texture)
    assert (semantic.safe | ~scene.safe).all()  # safe stays safe
    assert (semantic.safe & ~scene.safe).mean() > 0.02  # glacier's slopes: 4.5 % of it


def test_the_cells_it_bins_are_slopes_past_the_limit_and_every_call_is_counted(constant_detector):
    steep, called = diag.slope_cells("glacier", 2000, 16, constant_detector(0.9), CameraConfig())
    assert len(steep) > 100 and called.all()
    assert (steep >= 15.0).mean() > 0.9  # glacier's rejected ground is slopes, not roughness
    _, none = diag.slope_cells("glacier", 2000, 16, constant_detector(0.5), CameraConfig())
    assert not none.any()
