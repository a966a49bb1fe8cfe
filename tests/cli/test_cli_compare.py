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


def test_compare_rejects_an_unknown_agent_before_running(tmp_path, capsys):
    code = main(["compare", "--agents", "just-land", "hover", "--out", str(tmp_path / "c")])
    assert code == 2 and "got 'hover'" in capsys.readouterr().err
    assert not (tmp_path / "c").exists()
