"""Evaluation over scene sets: per-episode scenes, per-family summaries, held-out check."""

import json

import numpy as np
import pytest

from safeland.agents import make_agent
from safeland.cli import main
from safeland.config import EnvConfig, EvaluationConfig
from safeland.evaluation import evaluate
from safeland.evaluation.geometry import ClearanceMap
from safeland.sim.scenes.make import make_scene
from safeland.sim.scenes.spec import parse_scene_set

SET = "urban:1000-1002,glacier:1000-1001"


def test_per_episode_scene_and_family_summary():
    cfg = EnvConfig().replace(scene__name=SET, scene__texels_per_metre=5.0)
    agent = make_agent("just-land", cfg)
    res = evaluate(agent, cfg, EvaluationConfig(episodes=12, num_envs=6), progress=False)
    scenes = res.episodes["scene"]
    assert set(scenes) <= set(parse_scene_set(SET).names)
    fams = res.summary()["families"]
    assert set(fams) <= {"urban", "glacier"}
    assert sum(f["episodes"] for f in fams.values()) == 12
    for name, f in fams.items():
        sel = np.char.startswith(scenes, name + ":")
        assert f["successes"] == int(np.sum(res.episodes["outcome"][sel] == "success"))
        assert f["ci95"][0] <= f["success_rate"] <= f["ci95"][1]
    # Clearance comes from each episode's own scene.
    for k in np.flatnonzero(~np.isnan(res.episodes["touchdown_clearance"]))[:3]:
        sc = make_scene(cfg.scene, name=str(scenes[k]))
        x, y = res.episodes["touchdown_x"][k], res.episodes["touchdown_y"][k]
        assert res.episodes["touchdown_clearance"][k] == ClearanceMap(sc)(x, y)


def test_episodes_repeat_their_scenes_from_their_seeds():
    cfg = EnvConfig().replace(scene__name=SET, scene__texels_per_metre=5.0)
    a = evaluate(make_agent("just-land", cfg), cfg, EvaluationConfig(episodes=6, num_envs=6),
                 progress=False)  # fmt: skip
    b = evaluate(make_agent("just-land", cfg), cfg, EvaluationConfig(episodes=6, num_envs=2),
                 progress=False)  # fmt: skip
    assert a.episodes["scene"].tolist() == b.episodes["scene"].tolist()
    assert a.episodes["return"].tolist() == b.episodes["return"].tolist()


def test_cli_refuses_training_scenes(tmp_path, capsys):
    out = tmp_path / "ev"
    code = main(["evaluate", "--agent", "just-land", "--episodes", "2", "--scene", "urban:95-104",
                 "--train-scenes", "urban:0-99,meadow:0-99", "--out", str(out)])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and "disjoint" in err and "urban:95" in err and not out.exists()
    code = main(["evaluate", "--agent", "just-land", "--episodes", "2", "--scene",
                 "glacier:0-1", "--train-scenes", "urban:0-99", "--out", str(out),
                 "--no-progress"])  # fmt: skip
    assert code == 0
    assert set(json.loads((out / "summary.json").read_text())["families"]) == {"glacier"}


@pytest.mark.slow
def test_past_the_walls_scene_explicit_lsd_and_the_shipped_policy(tmp_path, past_the_walls_writer):
    """The measurement of the README's past-the-walls table, fenced (the default): 50
    episodes, seed 0, at 10 texels per metre."""
    from importlib.resources import files

    cfg = EnvConfig().replace(scene__name=str(past_the_walls_writer(tmp_path)))
    ev = EvaluationConfig(episodes=50, seed=0)
    lsd = evaluate(make_agent("explicit-lsd", cfg), cfg, ev, progress=False).summary()
    assert lsd["outcomes"]["collision"] == 0 and lsd["successes"] == 50
    shipped = str(files("safeland") / "data" / "fast-scenes-64.zip")
    ppo = evaluate(make_agent(shipped, cfg), cfg, ev, progress=False).summary()
    assert ppo["outcomes"]["collision"] <= 1  # <= 2 % of the episodes
