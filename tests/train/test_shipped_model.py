import json
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

import safeland  # noqa: E402
from safeland.agents import make_agent  # noqa: E402
from safeland.config import EnvConfig, EvaluationConfig  # noqa: E402
from safeland.evaluation.runner import evaluate  # noqa: E402

DATA = Path(safeland.__file__).parent / "data"


def test_shipped_fast_model_lands_and_records_its_provenance():
    meta = json.loads((DATA / "fast-checkerboard-64.json").read_text())
    assert {"command", "commit", "seed"} <= set(meta) and len(meta["commit"]) == 40
    agent = make_agent(DATA / meta["model"])
    result = evaluate(agent, EnvConfig(), EvaluationConfig(episodes=10, seed=1), progress=False)
    assert result.summary()["success_rate"] >= 0.9


def test_shipped_scenes_model_lands_on_held_out_urban_scenes():
    meta = json.loads((DATA / "fast-scenes-64.json").read_text())
    assert meta["train_scenes"] == "meadow:0-79,urban:0-79,construction:0-79"
    agent = make_agent(DATA / meta["model"])
    config = EnvConfig().replace(scene__name="urban:1000-1049")  # disjoint from training
    result = evaluate(agent, config, EvaluationConfig(episodes=10, seed=1), progress=False)
    assert result.summary()["success_rate"] >= 0.7  # 0.9 measured; just-land: 13 of 50


def test_shipped_segmenter_drives_explicit_learned_on_held_out_urban_scenes():
    meta = json.loads((DATA / "segmenter-scenes-64.json").read_text())
    assert meta["train_scenes"].startswith("meadow:0-79")
    from safeland.agents.detector import file_sha256

    assert file_sha256(DATA / meta["segmenter"]) == meta["sha256"]
    config = EnvConfig().replace(scene__name="urban:1000-1049")  # disjoint from training
    agent = make_agent(f"explicit-learned:{DATA / meta['segmenter']}", config)
    result = evaluate(agent, config, EvaluationConfig(episodes=10, seed=1), progress=False)
    assert result.summary()["success_rate"] >= 0.6  # 8 of 10 measured; just-land: 13 of 50


@pytest.mark.parametrize("name", ["segmenter-copy-ppo-64", "segmenter-copy-64"])
def test_shipped_detector_policy_records_its_detector_and_lands_on_held_out_urban_scenes(name):
    from safeland.agents import deployed_patience
    from safeland.agents.detector import file_sha256

    meta = json.loads((DATA / f"{name}.json").read_text())
    assert file_sha256(DATA / meta["model"]) == meta["sha256"]
    segmenter = json.loads((DATA / "segmenter-scenes-64.json").read_text())
    assert meta["segmenter_sha256"] == segmenter["sha256"]  # the shipped detector, inside
    assert meta["train_scenes"] == segmenter["train_scenes"]
    assert deployed_patience(DATA / meta["model"]) == 60
    agent = make_agent(DATA / meta["model"])
    config = EnvConfig().replace(scene__name="urban:1000-1049")  # disjoint from training
    result = evaluate(agent, config, EvaluationConfig(episodes=10, seed=1), progress=False)
    assert result.summary()["success_rate"] >= 0.7  # 9 of 10 measured for both; just-land: 13


def test_the_symmetric_copy_records_how_it_was_distilled():
    meta = json.loads((DATA / "segmenter-copy-64.json").read_text())
    assert "--symmetry" in meta["commands"][1] and meta["schedule"]["symmetry"] is True
    assert meta["teacher"] == "explicit-learned" and meta["teacher_safe_level"] == 0.7
