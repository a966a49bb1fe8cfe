"""benchmarks/diagnose_ceiling.py: explicit-lsd on the semantic mask, its touchdowns scored on
the true mask by the env's own rule."""

import importlib.util
import sys
from pathlib import Path

import pytest

from safeland.agents.explicit_lsd import ExplicitLSDAgent
from safeland.config import EnvConfig, EvaluationConfig
from safeland.evaluation.runner import evaluate
from safeland.sim.scenes.make import SceneCollection

_PATH = Path(__file__).resolve().parents[2] / "benchmarks" / "diagnose_ceiling.py"
_spec = importlib.util.spec_from_file_location("diagnose_ceiling", _PATH)
diag = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = diag  # its dataclass looks its module up
_spec.loader.exec_module(diag)

EVALUATION = EvaluationConfig(episodes=6, seed=0, num_envs=6)


def test_the_rescoring_is_the_envs_touchdown_rule():
    config = EnvConfig().replace(scene__name="glacier:2000-2001")
    run = evaluate(ExplicitLSDAgent(config.camera, config.motion), config, EVALUATION,
                   progress=False)  # fmt: skip
    scenes = SceneCollection("glacier:2000-2001", config.scene)
    names = list(scenes.names)
    touchdowns = 0
    for k, outcome in enumerate(run.episodes["outcome"]):
        if outcome not in ("success", "unsafe-landing"):
            continue
        touchdowns += 1
        last = {f: v[-1] for f, v in run.trajectory(k).items()}
        scene = scenes[names.index(str(run.episodes["scene"][k]))]
        l = diag.landable_at(scene, config, last["x"], last["y"], last["z"], last["yaw"])
        assert l == last["landable_fraction"]
        assert (l > config.task.success_threshold) == (outcome == "success")
    assert touchdowns >= 4


def test_the_ceiling_flies_the_same_episodes_on_both_masks():
    row = diag.family_ceiling("glacier", "2000-2001", EVALUATION)
    assert row.family == "glacier" and row.episodes == 6
    assert row.worst_check == 0.0  # the touchdown pose reproduces the env's view
    assert 0 <= row.semantic <= 6 and 0 <= row.true_mask <= 6


def test_unknown_families_are_refused(capsys):
    with pytest.raises(SystemExit):
        diag.main(["--families", "meadow,moon"])
    assert "unknown ['moon']" in capsys.readouterr().err
