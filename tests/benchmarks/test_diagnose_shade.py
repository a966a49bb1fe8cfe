"""benchmarks/diagnose_shade.py: cells are classed by safety and shade, and their colour,
texture and the detector's calls are measured on what was rendered."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from safeland.config import ConfigError

pytest.importorskip("torch")

_PATH = Path(__file__).resolve().parents[2] / "benchmarks" / "diagnose_shade.py"
_spec = importlib.util.spec_from_file_location("diagnose_shade", _PATH)
diag = importlib.util.module_from_spec(_spec)
# run as a script, it imports its sibling bench_real_scenes from its own folder
sys.path.insert(0, str(_PATH.parent))
try:
    _spec.loader.exec_module(diag)
finally:
    sys.path.remove(str(_PATH.parent))


def test_cells_are_classed_by_safety_and_shade_and_edges_left_out():
    image = np.full((1, 3, 8, 8), 200, np.uint8)
    image[:, :, :4, :] = 50  # the top row of cells in shade
    target = np.array([[[1.0, 0.0], [1.0, 0.5]]], np.float32)
    lum = diag.cell_luminance(image)
    np.testing.assert_allclose(lum, [[[50 / 255, 50 / 255], [200 / 255, 200 / 255]]], rtol=1e-6)
    np.testing.assert_array_equal(diag.cell_classes(lum, target), [[[0, 2], [1, -1]]])


def test_statistics_describe_the_rendered_cells_and_every_call(constant_detector):
    from safeland.sim.scenes.checkerboard import checkerboard_scene

    rows = diag.view_statistics([checkerboard_scene()], 16, constant_detector(0.9))
    assert {r["class"] for r in rows} <= set(diag.CLASSES) and rows
    for r in rows:
        assert r["cells"] > 0 and r["p"] == pytest.approx(0.9) and r["called_safe"] == 1.0
        assert 0.0 <= r["luminance"] <= 1.0 and r["texture"] >= 0.0
        assert (
            r["luminance"] < diag.SHADE if "shade" in r["class"] else r["luminance"] >= diag.SHADE
        )
    assert (
        diag.view_statistics([checkerboard_scene()], 16, constant_detector(0.5))[0]["called_safe"]
        == 0
    )


def test_real_scenes_load_and_bad_arguments_are_refused(tmp_path, capsys):
    assert len(diag.real_scenes(_PATH.parent / "real_scenes")) == 11
    for argv, message in (
        (["--segmenter", str(tmp_path / "none.pt")], "does not exist"),
        (["--scenes", "meadow:x"], "seeds must be an integer"),
        (["--real", str(tmp_path)], "--real: no scene file"),
    ):
        with pytest.raises(SystemExit) as exit_:
            diag.main(argv)
        assert exit_.value.code == 2
        assert message in capsys.readouterr().err
    with pytest.raises(ConfigError, match="--real: no scene file"):
        diag.real_scenes(tmp_path)
    with pytest.raises(SystemExit, match="not a family scene"):
        diag.family_sets("checkerboard")
    assert set(diag.family_sets("meadow:0-1,coast:3")) == {"meadow", "coast"}
