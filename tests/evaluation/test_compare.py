import json

import numpy as np
import pytest

from safeland.agents import JustLandAgent, RandomAgent
from safeland.config import EnvConfig, EvaluationConfig
from safeland.evaluation import compare, evaluate, read_result
from safeland.evaluation.compare import agent_labels, paired_comparison
from safeland.evaluation.results import PAIRED_CSV_FIELDS, read_comparison


def test_same_episodes_for_every_agent_and_one_table(tmp_path):
    cfg = EnvConfig().replace(task__max_steps=25)
    results, paths = compare([RandomAgent(), JustLandAgent()], tmp_path / "cmp", cfg,
                             EvaluationConfig(episodes=5, seed=9), progress=False)  # fmt: skip
    a, b = results
    for f in ("seed", "start_x", "start_y", "start_z", "start_yaw"):
        np.testing.assert_array_equal(a.episodes[f], b.episodes[f])
    assert [p.name for p in paths] == ["comparison.md", "comparison.csv", "comparison.json"]
    table = json.loads(paths[2].read_text())
    assert [t["agent"] for t in table] == ["random", "just-land"]
    assert [t["successes"] for t in table] == [r.summary()["successes"] for r in results]
    md = paths[0].read_text().splitlines()
    assert len(md) == 4 and md[2].startswith("| random |") and md[3].startswith("| just-land |")
    assert read_result(tmp_path / "cmp" / "just-land").summary() == b.summary()


def test_dir_names_are_unique():
    assert agent_labels(["a", "b", "a", "a"]) == ["a", "b", "a-2", "a-3"]
    assert agent_labels(["..", ".", "", "a/b", "A", "figures", "a-2", "a"]) == [
        "agent", "agent-2", "agent-3", "a-b", "A", "figures-2", "a-2", "a-3"
    ]  # fmt: skip


def test_each_agent_after_the_first_is_paired_with_it_on_the_same_episodes(tmp_path):
    cfg = EnvConfig().replace(task__max_steps=25)
    agents = [JustLandAgent(), RandomAgent(), JustLandAgent()]
    ev = EvaluationConfig(episodes=12, seed=3)
    results, paths = compare(agents, tmp_path / "c", cfg, ev, progress=False)
    table = json.loads(paths[2].read_text())
    assert "paired" not in table[0]
    won = [r.episodes["outcome"] == "success" for r in results]
    pair = table[1]["paired"]
    assert pair["against"] == "just-land" and pair["episodes"] == 12
    assert pair["only_this"] == int(np.sum(won[1] & ~won[0]))
    assert pair["only_baseline"] == int(np.sum(~won[1] & won[0]))
    assert pair["both"] + pair["only_this"] == table[1]["successes"]
    lo, hi = pair["ci95"]
    assert lo <= pair["difference"] <= hi
    same = table[2]["paired"]  # the same agent again: identical episodes, no difference
    assert same["only_this"] == same["only_baseline"] == 0 and same["mcnemar_p"] == 1.0
    md = paths[0].read_text().splitlines()
    assert "vs just-land, same episodes" in md[0] and md[2].endswith("| - |")
    assert "+0.0 points" in md[4]
    header = paths[1].read_text().splitlines()[0].split(",")
    assert header[-6:] == list(PAIRED_CSV_FIELDS)
    assert read_comparison(paths[2])[1]["paired"] == pair


def test_paired_comparison_pools_pairs_and_refuses_different_episodes(tmp_path):
    cfg = EnvConfig().replace(task__max_steps=25)
    ev = EvaluationConfig(episodes=6, seed=1)
    a, b = (evaluate(agent, cfg, ev, progress=False) for agent in (RandomAgent(), JustLandAgent()))
    one = paired_comparison([(a, b)])
    two = paired_comparison([(a, b), (a, b)])
    assert two["episodes"] == 12 and two["only_this"] == 2 * one["only_this"]
    assert two["difference"] == pytest.approx(one["difference"])
    other = evaluate(JustLandAgent(), cfg, EvaluationConfig(episodes=6, seed=2), progress=False)
    with pytest.raises(ValueError, match="did not fly the same episodes"):
        paired_comparison([(a, other)])
    with pytest.raises(ValueError, match="at least one"):
        paired_comparison([])
