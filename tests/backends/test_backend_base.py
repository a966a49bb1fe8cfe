"""The Backend interface's scene queries: an engine's defaults, the builtin's answers."""

import numpy as np
import pytest

from safeland.backends.builtin import BuiltinBackend
from safeland.config import ConfigError, EnvConfig
from safeland.envs import LandingEnv, LandingVectorEnv
from safeland.sim.scenes.make import make_scenes


def test_engine_defaults_one_unnamed_scene_and_no_scene_object(engine_double):
    be = engine_double(EnvConfig(), 2)
    assert be.num_scenes == 1 and be.scene_names() is None
    assert be.scene_of(0) is None and be.scene_of(1) is None
    be.set_scenes(np.array([0, 1]), np.array([0, 0]))
    with pytest.raises(ConfigError, match="scene index must be 0"):
        be.set_scenes(np.array([0]), np.array([1]))


def test_builtin_answers_for_a_scene_set_without_generating_it(monkeypatch):
    from safeland.sim.scenes import make

    made = []
    generate = make.family_scene
    monkeypatch.setattr(make, "family_scene", lambda *a: made.append(a[:2]) or generate(*a))
    cfg = EnvConfig().replace(scene__name="urban:0-2,meadow:4", scene__texels_per_metre=4.0)
    be = BuiltinBackend(make_scenes(cfg.scene), cfg.camera, cfg.motion, 3)
    assert be.name == "builtin" and be.num_scenes == 4
    assert tuple(be.scene_names()) == ("urban:0", "urban:1", "urban:2", "meadow:4")
    assert made == [("urban", 0)]  # only the first scene, which every MAV starts over
    be.set_scenes(np.array([0, 2]), np.array([3, 1]))
    assert [be.scene_of(i).name for i in range(3)] == ["meadow:4", "urban:0", "urban:1"]


def test_env_over_an_engine_names_its_scene_after_the_config_and_renders_the_camera(
    engine_double,
):
    cfg = EnvConfig().replace(scene__name="meadow:3", scene__texels_per_metre=4.0)
    env = LandingEnv(cfg, backend=engine_double(cfg, 1), render_mode="rgb_array")
    obs, info = env.reset(seed=5)
    assert info["scene"] == "meadow:3"
    np.testing.assert_array_equal(env.render(), np.transpose(obs["image"], (1, 2, 0)))
    venv = LandingVectorEnv(2, cfg, backend=engine_double(cfg, 2), render_mode="rgb_array")
    obs, info = venv.reset(seed=5)
    assert list(info["scene"]) == ["meadow:3"] * 2
    for frame, image in zip(venv.render(), obs["image"], strict=True):
        np.testing.assert_array_equal(frame, np.transpose(image, (1, 2, 0)))
