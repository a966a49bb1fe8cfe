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
