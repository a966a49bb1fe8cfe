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
