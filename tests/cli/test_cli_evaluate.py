import json

import pytest

from safeland.cli import main


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_evaluate_writes_results_and_refuses_to_overwrite(tmp_path, capsys):
    out = tmp_path / "jl"
    code, text, _ = _run(capsys, "evaluate", "--agent", "just-land", "--episodes", "4",
                         "--seed", "2", "--out", str(out), "--no-progress")  # fmt: skip
    assert code == 0 and "| just-land | 4 |" in text and str(out) in text
    summary = json.loads((out / "summary.json").read_text())
    assert summary["episodes"] == 4 and summary["seed"] == 2
    assert summary["episode_seeds"] == [1_002_000_000, 1_002_000_003]
    before = (out / "summary.json").read_bytes()
    code, _, err = _run(capsys, "evaluate", "--agent", "random", "--episodes", "4",
                        "--out", str(out), "--no-progress")  # fmt: skip
    assert code == 2 and str(out) in err and "--overwrite" in err
    assert (out / "summary.json").read_bytes() == before
    code, _, _ = _run(capsys, "evaluate", "--agent", "random", "--episodes", "4",
                      "--out", str(out), "--no-progress", "--overwrite")  # fmt: skip
    assert code == 0 and json.loads((out / "summary.json").read_text())["agent"] == "random"


def test_evaluate_help_names_every_kind_of_agent(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "1000")  # argparse wraps at hyphens on narrow terminals
    with pytest.raises(SystemExit) as exit_:
        main(["evaluate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert exit_.value.code == 0
    kinds = ("random-down", "just-land", "explicit-lsd", "explicit-learned:FILE.pt", "PATH.zip")
    for agent in kinds:
        assert agent in text


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--agent", "fly"], "agent must be one of ['explicit-lsd', 'just-land', 'random'"),
        (["--agent", "nope.zip"], "'nope.zip' does not exist"),
        (["--agent", "random", "--scene", "moon"], "SceneConfig.name must be one of"),
        (["--agent", "random", "--config", "missing.json"], "--config file 'missing.json'"),
        (["--agent", "random", "--env", "camera__fov_deg=200"], "CameraConfig.fov_deg"),
        (["--agent", "random", "--env", "camera__fov=60"], "CameraConfig has no field 'fov'"),
    ],
)
def test_bad_input_exits_2_naming_it_and_writes_nothing(tmp_path, capsys, argv, message):
    out = tmp_path / "x"
    code, _, err = _run(capsys, "evaluate", *argv, "--out", str(out))
    assert code == 2 and message in err and not out.exists()


@pytest.mark.parametrize("episodes", ["0", "-3", "ten"])
def test_episodes_validated_by_the_parser(tmp_path, capsys, episodes):
    code = main(["evaluate", "--agent", "random", "--episodes", episodes, "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and "--episodes must be an integer" in err and len(err.splitlines()) == 1


def test_config_file_from_a_previous_evaluation(tmp_path, capsys):
    first = tmp_path / "a"
    _run(capsys, "evaluate", "--agent", "just-land", "--episodes", "2", "--out", str(first),
         "--reward", "fov-height-100-100", "--no-progress")  # fmt: skip
    code, _, _ = _run(capsys, "evaluate", "--agent", "just-land", "--episodes", "2",
                      "--out", str(tmp_path / "b"), "--config", str(first / "config.json"),
                      "--no-progress")  # fmt: skip
    assert code == 0
    assert json.loads((tmp_path / "b" / "summary.json").read_text())["reward"] == (
        "fov-height-100-100"
    )


def test_env_override_applies_after_the_config_file(tmp_path, capsys):
    first = tmp_path / "a"
    _run(capsys, "evaluate", "--agent", "just-land", "--episodes", "2", "--out", str(first),
         "--env", "randomize__noise=4", "--no-progress")  # fmt: skip
    config = json.loads((first / "config.json").read_text())
    assert config["env"]["randomize"]["noise"] == 4.0
    code, _, _ = _run(capsys, "evaluate", "--agent", "just-land", "--episodes", "2",
                      "--out", str(tmp_path / "b"), "--config", str(first / "config.json"),
                      "--env", "randomize__blur=1.5", "--no-progress")  # fmt: skip
    assert code == 0
    randomize = json.loads((tmp_path / "b" / "config.json").read_text())["env"]["randomize"]
    assert randomize["noise"] == 4.0 and randomize["blur"] == 1.5


def test_patience_is_recorded_and_checked(tmp_path, capsys):
    out = tmp_path / "p"
    code, text, _ = _run(capsys, "evaluate", "--agent", "random", "--episodes", "2",
                         "--patience", "5", "--out", str(out), "--no-progress")  # fmt: skip
    assert code == 0 and json.loads((out / "summary.json").read_text())["patience"] == 5
    assert "--patience 60" not in text
    assert json.loads((out / "config.json").read_text())["evaluation"]["patience"] == 5
    code, _, err = _run(capsys, "evaluate", "--agent", "random", "--patience", "-2",
                        "--out", str(tmp_path / "q"))  # fmt: skip
    assert code == 2 and "--patience must be an integer >= 0" in err
    code, _, err = _run(capsys, "evaluate", "--agent", "just-land", "--patience", "5",
                        "--env", "motion__action_space=continuous",
                        "--out", str(tmp_path / "c"), "--no-progress")  # fmt: skip
    assert code == 2 and "lattice agents" in err and not (tmp_path / "c").exists()


def test_patience_off_flies_every_agent_unbounded(tmp_path, capsys):
    out = tmp_path / "off"
    code, _, _ = _run(capsys, "evaluate", "--agent", "explicit-lsd", "--episodes", "2",
                      "--patience", "off", "--out", str(out), "--no-progress")  # fmt: skip
    assert code == 0 and json.loads((out / "summary.json").read_text())["patience"] == "off"
    code, _, err = _run(capsys, "evaluate", "--agent", "random", "--patience", "soon",
                        "--out", str(tmp_path / "s"))  # fmt: skip
    assert code == 2 and "--patience must be an integer >= 0" in err and "'off'" in err
    assert not (tmp_path / "s").exists()


def test_the_shipped_policy_flies_with_its_deployed_patience(tmp_path, capsys):
    from importlib.resources import files

    policy = str(files("safeland") / "data" / "segmenter-copy-ppo-64.zip")
    argv = ["evaluate", "--agent", policy, "--episodes", "1", "--env", "task__max_steps=70",
            "--no-progress"]  # fmt: skip
    code, text, _ = _run(capsys, *argv, "--out", str(tmp_path / "d"))
    assert code == 0 and "flies with the patience its model's record deploys: after 60" in text
    assert json.loads((tmp_path / "d" / "summary.json").read_text())["patience"] == 60
    code, text, _ = _run(capsys, *argv, "--patience", "off", "--out", str(tmp_path / "o"))
    assert code == 0 and "record deploys" not in text
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["patience"] == "off"


def test_timeouts_point_to_patience(tmp_path, capsys):
    # Three steps are too few for random to land from the reset altitudes.
    code, text, _ = _run(capsys, "evaluate", "--agent", "random", "--episodes", "2",
                         "--env", "task__max_steps=3", "--out", str(tmp_path / "r"),
                         "--no-progress")  # fmt: skip
    assert code == 0 and "note: 2 of 2 episodes ran out of time; --patience 60" in text


@pytest.mark.parametrize(
    "assignment, message",
    [
        ("scene__fence=maybe", "--env scene__fence must be a number or none, got 'maybe'"),
        ("task__early_termination=yes", "must be true or false, got 'yes'"),
        ("task__max_steps=many", "--env task__max_steps must be an integer, got 'many'"),
    ],
)
def test_env_values_name_the_values_a_field_takes(tmp_path, capsys, assignment, message):
    code, _, err = _run(capsys, "evaluate", "--agent", "just-land", "--env", assignment,
                        "--out", str(tmp_path / "e"))  # fmt: skip
    assert code == 2 and message in err and not (tmp_path / "e").exists()


def test_an_empty_segmenter_spec_is_named(tmp_path, capsys):
    code, _, err = _run(capsys, "evaluate", "--agent", "explicit-learned:",
                        "--out", str(tmp_path / "e"))  # fmt: skip
    assert code == 2 and "names no segmenter: explicit-learned:FILE.pt" in err


def test_warnings_are_one_line_each(tmp_path, capsys, ortho_small):
    code, _, err = _run(capsys, "evaluate", "--agent", "just-land", "--episodes", "2",
                        "--scene", str(ortho_small), "--out", str(tmp_path / "w"),
                        "--no-progress")  # fmt: skip
    lines = [x for x in err.splitlines() if "warning" in x]
    assert code == 0 and len(lines) == 1
    assert (
        lines[0].startswith("safeland evaluate: warning: file scene") and "reaches past" in lines[0]
    )


@pytest.fixture()
def ortho_small(tmp_path):
    """A 4 m x 4 m photo, smaller than the default +-15 m flight area."""
    import numpy as np
    from PIL import Image

    Image.fromarray(np.full((40, 40, 3), 90, np.uint8)).save(tmp_path / "o.png")
    Image.fromarray(np.full((40, 40), 255, np.uint8)).save(tmp_path / "m.png")
    path = tmp_path / "small.json"
    path.write_text(json.dumps({"image": "o.png", "safe_mask": "m.png", "metres": [4, 4]}))
    return path


def test_a_planner_that_times_out_gets_no_patience_note(tmp_path, capsys):
    code, text, _ = _run(capsys, "evaluate", "--agent", "explicit-lsd", "--episodes", "2",
                         "--env", "task__max_steps=3", "--out", str(tmp_path / "p"),
                         "--no-progress")  # fmt: skip
    summary = json.loads((tmp_path / "p" / "summary.json").read_text())
    assert code == 0 and summary["outcomes"]["timeout"] == 2 and "ran out of time" not in text
