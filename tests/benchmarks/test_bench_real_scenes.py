"""benchmarks/bench_real_scenes.py and make_real_scenes.py: the shipped real orthophoto
scenes load as file scenes, keep the rule they were cut by, and the study reuses what it
recorded."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from safeland.config import ConfigError, SceneConfig
from safeland.sim.scenes.make import make_scene

_ROOT = Path(__file__).resolve().parents[2] / "benchmarks"


def _load(name):
    spec = importlib.util.spec_from_file_location(name, _ROOT / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


bench = _load("bench_real_scenes")
maker = _load("make_real_scenes")


def test_the_shipped_scenes_load_and_keep_their_rule():
    scenes = bench.scene_files(bench.SCENES)
    assert len(scenes) == 11
    for path in scenes:
        descriptor = json.loads(path.read_text())
        metres = descriptor["metres"]
        assert metres in ([60.0, 60.0], [40.0, 40.0])
        scene = make_scene(SceneConfig(name=str(path)))
        # The safe mask, at 10 px/m, is what make_real_scenes cut: less than 90 % of the
        # flight area safe, and some of it safe.
        safe = np.asarray(scene.safe)
        n = safe.shape[0]
        assert safe.shape == (int(metres[0] * 10), int(metres[1] * 10))
        inside = safe[n // 2 - 150 : n // 2 + 150, n // 2 - 150 : n // 2 + 150]
        assert 0.3 < inside.mean() < maker.MAX_SAFE_INSIDE
        assert not safe[:5].any()  # fenced off beyond the walls, as any file scene


def test_crown_boxes_are_unsafe_and_the_rest_safe(tmp_path):
    xml = tmp_path / "t.xml"
    xml.write_text(
        "<annotation><object><name>Tree</name><bndbox><xmin>1</xmin><ymin>2</ymin>"
        "<xmax>3.0</xmax><ymax>4</ymax></bndbox></object></annotation>"
    )
    boxes = maker.crown_boxes(xml)
    assert boxes == [(1, 2, 3, 4)]
    safe = maker.safe_mask((6, 6), boxes)
    assert (~safe).sum() == 9 and not safe[2:5, 1:4].any() and safe[5].all()


def test_the_maker_cuts_and_keeps_scenes_by_the_rule(tmp_path, monkeypatch):
    from PIL import Image

    data, out = tmp_path / "data", tmp_path / "out"
    data.mkdir()
    rgb = np.random.default_rng(0).integers(0, 255, (400, 800, 3), dtype=np.uint8)
    Image.fromarray(rgb).save(data / "T.png")
    # A crown box over the middle of the left half; the right half has none.
    (data / "T.xml").write_text(
        "<annotation><object><bndbox><xmin>100</xmin><ymin>100</ymin><xmax>299</xmax>"
        "<ymax>299</ymax></bndbox></object></annotation>"
    )
    monkeypatch.setattr(maker, "TILES", (("T", "t", 400),))
    monkeypatch.setattr("sys.argv", ["make", "--data", str(data), "--out", str(out)])
    maker.main()
    assert sorted(p.name for p in out.iterdir()) == ["t-00-safe.png", "t-00.jpg", "t-00.json"]
    assert json.loads((out / "t-00.json").read_text())["metres"] == [40.0, 40.0]
    safe = np.asarray(Image.open(out / "t-00-safe.png")) > 0
    assert not safe[100:300, 100:300].any() and safe[:100].all()


def test_the_study_tabulates_and_reuses_its_evaluations(tmp_path, past_the_walls_writer):
    scenes = tmp_path / "scenes"
    past_the_walls_writer(scenes, texels_per_metre=5.0)
    argv = ["--out", str(tmp_path / "out"), "--scenes", str(scenes), "--episodes", "4",
            "--agents", "explicit-lsd,just-land"]  # fmt: skip
    text = bench.main(argv)
    assert "| explicit-lsd | 4 | 4/4 = 100% [51%, 100%] | 0 | 0 | 0 |" in text
    assert "| just-land | 0 |" in text
    assert (tmp_path / "out" / "real_scenes.md").read_text() == text
    summary = tmp_path / "out" / "explicit-lsd" / "scene" / "summary.json"
    stamp = summary.stat().st_mtime_ns
    assert bench.main(argv) == text and summary.stat().st_mtime_ns == stamp  # reused
    assert bench.main([*argv[:-1], "explicit-lsd", "just-land"]) == text  # space-separated
    with pytest.raises(ConfigError, match="choose another --out"):
        bench.main([*argv[:-4], "--episodes", "5", *argv[-2:]])
    with pytest.raises(ConfigError, match="patience"):  # recorded without a bound
        bench.main([*argv, "--patience", "3"])
    bounded = bench.main(["--out", str(tmp_path / "p"), *argv[2:], "--patience", "3"])
    assert "patience bounded at 3 steps" in bounded and "| explicit-lsd |" in bounded
    recorded = json.loads((tmp_path / "p" / "just-land" / "scene" / "summary.json").read_text())
    assert recorded["patience"] == 3
    off = bench.main(["--out", str(tmp_path / "off"), *argv[2:], "--patience", "off"])
    assert "every agent's patience unbounded" in off and "| explicit-lsd | 4 |" in off


def test_a_deployed_bound_is_named_in_its_row(tmp_path, past_the_walls_writer):
    from importlib.resources import files

    scenes = tmp_path / "scenes"
    past_the_walls_writer(scenes, texels_per_metre=5.0)
    policy = str(files("safeland") / "data" / "segmenter-copy-ppo-64.zip")
    argv = ["--out", str(tmp_path / "out"), "--scenes", str(scenes), "--episodes", "1",
            "--agents", policy, "--env", "task__max_steps=70"]  # fmt: skip
    assert "| segmenter-copy-ppo-64 (patience 60) |" in bench.main(argv)
    assert bench.main(argv) == bench.main(argv)  # reused with its deployed bound
    off = bench.main(["--out", str(tmp_path / "off"), *argv[2:], "--patience", "off"])
    assert "| segmenter-copy-ppo-64 |" in off


def test_bad_input_fails_clearly(tmp_path, capsys):
    with pytest.raises(SystemExit):
        bench.parse_args(["--out", str(tmp_path), "--scenes", str(tmp_path / "none")])
    assert "is not a folder" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="no scene file"):
        bench.scene_files(tmp_path)
    with pytest.raises(ValueError, match="agent must be one of"):
        bench.main(["--out", str(tmp_path / "o"), "--agents", "just-land,nope"])
    with pytest.raises(ValueError, match="lattice agents"):
        bench.main(["--out", str(tmp_path / "o"), "--agents", "just-land", "--patience", "5",
                    "--env", "motion__action_space=continuous"])  # fmt: skip
    assert not (tmp_path / "o").exists()  # refused before anything flew
    assert bench.agent_name("explicit-learned:/a/seg.pt") == "explicit-learned-seg"
    assert bench.agent_name("/a/b/policy.zip") == "policy" and bench.agent_name("just-land")


def test_reuse_checks_the_model_file_and_the_env_config(tmp_path, past_the_walls_writer):
    import hashlib
    import os
    import shutil
    from importlib.resources import files

    scenes = tmp_path / "scenes"
    past_the_walls_writer(scenes, texels_per_metre=5.0)
    data = files("safeland") / "data"
    models = {}
    for name in ("fast-scenes-64", "fast-checkerboard-64"):  # two files of one stem, both old
        path = tmp_path / name / "model.zip"
        path.parent.mkdir()
        shutil.copy(data / f"{name}.zip", path)
        os.utime(path, (0, 0))
        models[name] = (path, hashlib.sha256(path.read_bytes()).hexdigest())
    argv = ["--out", str(tmp_path / "out"), "--scenes", str(scenes), "--episodes", "2",
            "--env", "task__max_steps=40"]  # fmt: skip
    summary = tmp_path / "out" / "model" / "scene" / "summary.json"
    for name, (path, sha) in models.items():
        bench.main([*argv, "--agents", str(path)])
        assert json.loads(summary.read_text())["model_sha256"] == sha, name  # flown anew
    path = str(models["fast-checkerboard-64"][0])
    stamp = summary.stat().st_mtime_ns
    bench.main([*argv, "--agents", path])
    assert summary.stat().st_mtime_ns == stamp  # the same file: reused
    with pytest.raises(ConfigError, match="another env config.*task.max_steps = 40, not 30"):
        bench.main([*argv[:-1], "task__max_steps=30", "--agents", path])
    assert summary.stat().st_mtime_ns == stamp  # nothing lost
