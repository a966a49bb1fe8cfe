import json

from safeland.cli import main


def test_compare_writes_one_table_and_figures(tmp_path, capsys):
    out = tmp_path / "cmp"
    code = main(["compare", "--agents", "just-land", "explicit-lsd", "--episodes", "3",
                 "--out", str(out), "--no-progress", "--plot"])  # fmt: skip
    text = capsys.readouterr().out
    assert code == 0
    assert "| just-land | 3 |" in text and "| explicit-lsd | 3 |" in text
    table = json.loads((out / "comparison.json").read_text())
    assert [t["agent"] for t in table] == ["just-land", "explicit-lsd"]
    assert (out / "figures" / "success.png").stat().st_size > 1000
    assert (out / "just-land" / "figures" / "episode.gif").stat().st_size > 1000


def test_agents_may_be_given_space_or_comma_separated(tmp_path, capsys):
    from safeland.cli._evaluation_args import agent_specs

    assert agent_specs(["a,b", "c", "d,"]) == ["a", "b", "c", "d"]
    code = main(["compare", "--agents", "just-land,explicit-lsd", "--episodes", "1",
                 "--out", str(tmp_path / "c"), "--no-progress"])  # fmt: skip
    assert code == 0
    table = json.loads((tmp_path / "c" / "comparison.json").read_text())
    assert [t["agent"] for t in table] == ["just-land", "explicit-lsd"]


def test_compare_rejects_an_unknown_agent_before_running(tmp_path, capsys):
    code = main(["compare", "--agents", "just-land", "hover", "--out", str(tmp_path / "c")])
    assert code == 2 and "got 'hover'" in capsys.readouterr().err
    assert not (tmp_path / "c").exists()


def test_agent_folders_are_unique_labels_inside_out(tmp_path, capsys):
    import shutil
    from pathlib import Path

    import pytest

    pytest.importorskip("stable_baselines3")
    shipped = Path(__file__).parents[2] / "src/safeland/data/fast-checkerboard-64.zip"
    for rel in ("P/...zip", "P/a/m.zip", "P/b/m.zip"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(shipped, tmp_path / rel)
    out = tmp_path / "P" / "out"
    agents = [str(tmp_path / r) for r in ("P/...zip", "P/a/m.zip", "P/b/m.zip")]
    before = sorted(p for p in tmp_path.rglob("*"))
    code = main(["compare", "--agents", *agents, "just-land", "--episodes", "1", "--num-envs",
                 "1", "--out", str(out), "--no-progress"])  # fmt: skip
    assert code == 0
    after = sorted(p for p in tmp_path.rglob("*") if out not in p.parents and p != out)
    assert after == before  # nothing written outside --out
    table = json.loads((out / "comparison.json").read_text())
    assert [t["agent"] for t in table] == ["agent", "m", "m-2", "just-land"]
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == [
        "agent", "just-land", "m", "m-2"
    ]  # fmt: skip
