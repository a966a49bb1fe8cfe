import json

import pytest

pytest.importorskip("stable_baselines3")

from safeland.cli import main  # noqa: E402


def test_train_rejects_unknown_scene_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["train", "--scene", "moon:1", "--out", str(out), "--total-steps", "64"]) == 2
    err = capsys.readouterr().err
    assert "moon:1" in err and "meadow" in err
    assert not out.exists()


def test_train_on_a_scene_set_records_it(tmp_path):
    out = tmp_path / "run"
    code = main(["train", "--scene", "meadow:0-1", "--out", str(out), "--total-steps", "64",
                 "--no-progress"])  # fmt: skip
    assert code == 0
    record = json.loads((out / "run.json").read_text())
    assert record["env_config"]["scene"]["name"] == "meadow:0-1"
    assert (out / "model.zip").is_file()


def test_train_env_overrides_are_recorded_and_checked(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["train", "--out", str(out), "--total-steps", "64", "--no-progress",
                 "--hp", "num_envs=4", "--hp", "n_steps=16", "--hp", "batch_size=32",
                 "--env", "scene__cache_size=8", "--env", "randomize__noise=4",
                 "--scene", "meadow:0-1"])  # fmt: skip
    assert code == 0
    assert "keeps them all" not in capsys.readouterr().err  # 2 scenes, a cache of 8
    record = json.loads((out / "run.json").read_text())
    assert record["env_config"]["scene"]["cache_size"] == 8
    assert record["env_config"]["randomize"]["noise"] == 4.0
    assert record["env_config"]["scene"]["name"] == "meadow:0-1"
    bad = tmp_path / "bad"
    assert main(["train", "--out", str(bad), "--env", "scene__cache_size=0"]) == 2
    assert "SceneConfig.cache_size" in capsys.readouterr().err
    assert main(["train", "--out", str(out), "--resume", "--env", "randomize__noise=1"]) == 2
    assert "--env cannot change a run being resumed" in capsys.readouterr().err
    assert not bad.exists()


def test_train_the_continuous_preset_in_wind(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["train", "--preset", "fast-continuous", "--out", str(out), "--total-steps",
                 "64", "--no-progress", "--hp", "num_envs=4", "--hp", "n_steps=16",
                 "--hp", "batch_size=32", "--env", "wind__max_steady_speed=3"])  # fmt: skip
    assert code == 0
    record = json.loads((out / "run.json").read_text())
    assert record["env_config"]["motion"]["action_space"] == "continuous"
    assert record["env_config"]["wind"]["max_steady_speed"] == 3.0
    assert record["reward"] == "continuous" and (out / "model.zip").is_file()
    assert (out / "best.zip").is_file() and record["selection"]["every"] == 50_000
    best = record["selection"]["best"]
    assert (f"selected: {out / 'best.zip'} ({best['successes']}/50 greedy selection episodes "
            f"at {best['steps']:,} steps)") in capsys.readouterr().out  # fmt: skip


def test_train_notes_a_scene_cache_smaller_than_its_scene_set(tmp_path, capsys):
    code = main(["train", "--out", str(tmp_path / "run"), "--total-steps", "64",
                 "--no-progress", "--hp", "num_envs=4", "--hp", "n_steps=16", "--hp",
                 "batch_size=32", "--env", "scene__cache_size=1", "--env",
                 "scene__texels_per_metre=4", "--scene", "meadow:0-2"])  # fmt: skip
    assert code == 0
    err = capsys.readouterr().err
    assert "the scene set names 3 scenes but scene.cache_size keeps 1" in err
    assert "--env scene__cache_size=3" in err
