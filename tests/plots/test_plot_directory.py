import pytest

from safeland.agents import JustLandAgent, RandomAgent
from safeland.config import EnvConfig, EvaluationConfig
from safeland.evaluation import compare, evaluate, write_result
from safeland.plots import FIGURE_FILES, plot_directory

pytest.importorskip("matplotlib")

CFG = EnvConfig().replace(task__max_steps=20)
EV = EvaluationConfig(episodes=3, seed=1)


def test_every_figure_of_an_evaluation_directory(tmp_path):
    out = write_result(evaluate(JustLandAgent(), CFG, EV, progress=False), tmp_path / "run")
    paths = plot_directory(out)
    assert sorted(p.name for p in paths) == sorted(FIGURE_FILES.values())
    for p in paths:
        assert p.parent == out / "figures" and p.stat().st_size > 1000


def test_comparison_directory_gets_one_bar_chart_and_per_agent_figures(tmp_path):
    compare([RandomAgent(), JustLandAgent()], tmp_path / "cmp", CFG, EV, progress=False)
    paths = plot_directory(tmp_path / "cmp", episode=1, video=False)
    names = sorted(str(p.relative_to(tmp_path / "cmp")) for p in paths)
    assert names == sorted(
        ["figures/success.png"]
        + [f"{a}/figures/{f}" for a in ("random", "just-land")
           for f in ("reward_surface.png", "reward_per_step.png", "success.png")]
    )  # fmt: skip
    with pytest.raises(ValueError, match="episode must be in \\[0, 3\\)"):
        plot_directory(tmp_path / "cmp", episode=3)


@pytest.mark.parametrize(
    "text, why",
    [
        ("[{", "is not JSON"),
        ('{"agent": "x"}', "is not a comparison"),
        ("[]", "is not a comparison"),
        ('[{"agent": "x"}]', "is not a comparison"),
        ('[{"agent": "x", "successes": 1, "episodes": 2, "ci95": "wide"}]', "is not a comparison"),
        (None, "must be at most 16777216 bytes"),
    ],
)
def test_a_bad_comparison_table_is_one_line_naming_it(tmp_path, text, why):
    compare([JustLandAgent()], tmp_path / "cmp", CFG, EV, progress=False)
    table = tmp_path / "cmp" / "comparison.json"
    if text is None:  # over the size limit, sparse
        with open(table, "r+b") as fh:
            fh.truncate((16 << 20) + 1)
    else:
        table.write_text(text)
    with pytest.raises(ValueError, match=rf"^result file '.*comparison\.json' {why}") as info:
        plot_directory(tmp_path / "cmp", video=False)
    assert "\n" not in str(info.value)
    assert not (tmp_path / "cmp" / "figures").exists()
