"""benchmarks/paired_compare.py: evaluations already on disk, paired folder by folder and
pooled over pairs, without flying anything again."""

import importlib.util
from pathlib import Path

import pytest

from safeland.agents import JustLandAgent, RandomAgent
from safeland.config import EnvConfig, EvaluationConfig
from safeland.evaluation import evaluate
from safeland.evaluation.compare import paired_comparison
from safeland.evaluation.results import write_result

_PATH = Path(__file__).resolve().parents[2] / "benchmarks" / "paired_compare.py"
_spec = importlib.util.spec_from_file_location("paired_compare", _PATH)
paired = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(paired)


def test_folders_of_family_evaluations_are_paired_by_name_and_pooled(tmp_path, capsys):
    cfg = EnvConfig().replace(task__max_steps=25)
    results = {}
    for family, seed in (("one", 1), ("two", 2)):
        ev = EvaluationConfig(episodes=6, seed=seed)
        for label, agent in (("this", RandomAgent()), ("base", JustLandAgent())):
            result = evaluate(agent, cfg, ev, progress=False)
            write_result(result, tmp_path / label / family)
            results[label, family] = result
    assert paired.main([str(tmp_path / "this"), str(tmp_path / "base")] * 2) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 2 + 2 + 1 and out[-1].startswith("| pooled |")
    expected = paired_comparison([(results["this", f], results["base", f]) for f in ("one", "two")])
    assert f"| {expected['only_this']} | {expected['only_baseline']} |" in out[2]
    assert out[2].split("|")[4].strip() == "12"  # both families' episodes in one pair
    with pytest.raises(ValueError, match="hold different evaluations"):
        paired.pairs_of(tmp_path / "this", tmp_path / "base" / "one")
    with pytest.raises(SystemExit):
        paired.main([str(tmp_path / "this")])
