from safeland.cli import main


def test_plot_redraws_from_files(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["evaluate", "--agent", "random-down", "--episodes", "2", "--out", str(out),
                 "--no-progress"]) == 0  # fmt: skip
    capsys.readouterr()
    assert main(["plot", str(out), "--episode", "1", "--no-video"]) == 0
    printed = capsys.readouterr().out.split()
    assert str(out / "figures" / "reward_surface.png") in printed
    assert not (out / "figures" / "episode.gif").exists()


def test_plot_errors_name_the_directory(tmp_path, capsys):
    assert main(["plot", str(tmp_path / "none")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["plot", str(tmp_path)]) == 2
    assert "summary.json" in capsys.readouterr().err


def test_plot_of_a_scene_set_result(tmp_path, capsys):
    out = tmp_path / "set"
    assert main(["evaluate", "--agent", "just-land", "--scene", "urban:1000-1004", "--episodes",
                 "5", "--env", "scene__texels_per_metre=4", "--env", "task__max_steps=30",
                 "--out", str(out), "--no-progress"]) == 0  # fmt: skip
    capsys.readouterr()
    assert main(["plot", str(out)]) == 0
    printed = capsys.readouterr().out.split()
    assert str(out / "figures" / "episode.gif") in printed
