import json

import numpy as np

from safeland.agents import JustLandAgent, RandomAgent
from safeland.config import EnvConfig, EvaluationConfig
from safeland.evaluation import compare, read_result
from safeland.evaluation.compare import agent_labels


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
