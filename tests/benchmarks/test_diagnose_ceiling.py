"""benchmarks/diagnose_ceiling.py: explicit-lsd on the semantic mask, its touchdowns scored on
the true mask by the env's own rule."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from safeland.agents.explicit_learned import ExplicitLearnedAgent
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


def test_the_relief_allowed_mask_is_the_criterion_alone():
    from safeland.config import SceneConfig
    from safeland.sim.scenes import family_scene

    config = SceneConfig(texels_per_metre=5.0)
    semantic_config = SceneConfig(texels_per_metre=5.0, max_slope_deg=89.9, max_roughness=1e6)
    true, semantic = family_scene("glacier", 3, config), family_scene("glacier", 3, semantic_config)
    allowed = diag.relief_allowed(true, semantic)
    assert (allowed.texture == true.texture).all() and allowed.name == true.name
    # The true mask is the semantics and the criterion: where the semantics allow the ground,
    # the criterion alone decides; where they forbid it, the criterion has nothing to say.
    assert (allowed.safe[semantic.safe] == true.safe[semantic.safe]).all()
    assert allowed.safe[~semantic.safe].all()
    assert (allowed.safe & semantic.safe == true.safe).all()
    assert (~allowed.safe).any()  # glacier has steep or rough ground


def test_relief_told_caps_each_cell_by_what_the_criterion_allows():
    from importlib.resources import files

    segmenter = str(files("safeland") / "data" / "segmenter-scenes-64.pt")
    config = EnvConfig()
    agent = diag.ReliefToldAgent(segmenter, config.camera, config.motion)
    rng = np.random.default_rng(0)
    obs = {"image": rng.integers(0, 256, (2, 3, 64, 64), dtype=np.uint8),
           "altitude": np.array([[10.0], [10.0]], dtype=np.float32),
           "safe_mask": np.ones((2, 64, 64), dtype=np.float32)}  # fmt: skip
    obs["safe_mask"][1] = 0.0  # the criterion forbids all the second view shows
    capped = agent.predicted_safe(obs)  # what the planner plans on (its safe_map)
    assert np.array_equal(agent.safe_map(obs), capped)
    predicted = ExplicitLearnedAgent.predicted_safe(agent, obs)  # the detector's own
    assert np.array_equal(capped[0], predicted[0])  # nothing forbidden: unchanged
    assert (predicted[1] > 0).any() and (capped[1] == 0).all()  # all forbidden: none left
