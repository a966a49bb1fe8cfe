"""``safeland sweep``: Ray stays out of every other command; arguments and sweep files are
checked before anything runs; ``--report`` rebuilds the table without Ray."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

import safeland
from safeland.cli import main

SRC = str(Path(safeland.__file__).resolve().parents[1])


def _modules_after(code: str) -> set[str]:
    probe = f"{code}\nimport sys, json\nprint(json.dumps(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         env={"PYTHONPATH": SRC, "PATH": "/usr/bin:/bin"}, check=True)  # fmt: skip
    return set(json.loads(out.stdout.splitlines()[-1]))


def test_import_safeland_and_train_help_load_no_ray():
    loaded = _modules_after("import safeland")
    assert "safeland" in loaded and not {m for m in loaded if m.split(".")[0] == "ray"}
    code = (
        "from safeland.cli import main\nimport contextlib, io\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n        main(['train', '--help'])\n    except SystemExit:\n        pass"
    )
    loaded = _modules_after(code)
    assert "safeland.cli.train" in loaded and "safeland.cli.sweep" in loaded
    assert not {m for m in loaded if m.split(".")[0] == "ray"}


def test_sweep_arguments_are_checked(tmp_path, capsys):
    assert main(["sweep", "--out", str(tmp_path / "s")]) == 2
    assert "needs SPEC.yaml and --out DIR" in capsys.readouterr().err
    spec = tmp_path / "s.yaml"
    spec.write_text("train: {preset: fast, reward: best}\n")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err
    assert "train.reward must be one of" in err and "s.yaml" in err
    assert not (tmp_path / "s").exists()
    assert main(["sweep", str(spec), "--report", str(tmp_path)]) == 2
    assert "--report DIR takes no sweep file" in capsys.readouterr().err
    assert main(["sweep", "--report", str(tmp_path)]) == 2
    assert "is not a sweep directory" in capsys.readouterr().err
    store = tmp_path / "scenes"
    assert main(["sweep", "--report", str(tmp_path), "--scene-store", str(store)]) == 2
    assert "takes no --scene-store" in capsys.readouterr().err
    assert (
        main(["sweep", str(spec), "--out", str(tmp_path / "s"), "--scene-store", str(store)]) == 2
    )
    assert "train.reward must be one of" in capsys.readouterr().err
    assert not store.exists()  # nothing made for a command refused


def test_report_rebuilds_the_table(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")  # atomic writes
    from safeland.train.sweep import SweepDir, parse_sweep

    sweep = parse_sweep({"axes": {"seed": 2}})
    where = SweepDir(tmp_path)
    where.prepare(sweep, resume=False)
    for trial in sweep.trials:
        where.run_dir(trial).mkdir(parents=True)
        (where.run_dir(trial) / "run.json").write_text(
            json.dumps({"finished": {"num_timesteps": 10, "wall_s": 2.0}})
        )
        where.eval_dir(trial).mkdir(parents=True)
        (where.eval_dir(trial) / "summary.json").write_text(
            json.dumps({"agent": trial.name, "successes": 1, "episodes": 2, "success_rate": 0.5})
        )
    assert main(["sweep", "--report", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "| base | 2/2 | 2/4 | 0.50 [" in out and (tmp_path / "table.md").is_file()
