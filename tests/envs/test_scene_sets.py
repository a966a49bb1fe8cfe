"""Envs over scene sets and with domain randomisation: the vector env equals N single envs."""

import gymnasium as gym
import numpy as np
import pytest

import safeland  # noqa: F401  (registers the ids)
from safeland.config import ConfigError
from safeland.envs import LandingEnv, LandingVectorEnv
from safeland.sim.camera import render

SET = dict(scene__name="urban:0-2,meadow:0-1", scene__texels_per_metre=5.0)
DR = dict(randomize__exposure=0.5, randomize__colour=0.1, randomize__noise=4.0,
          randomize__blur=1.0)  # fmt: skip


def _run_vector(n, steps, seed, **kw):
    env = LandingVectorEnv(n, **kw)
    obs, info = env.reset(seed=seed)
    acts = np.random.default_rng(1).integers(0, 27, (steps, n))
    images, scenes, rewards, outcomes = [obs["image"]], [info["scene"]], [], []
    for a in acts:
        obs, r, term, trunc, info = env.step(a)
        images.append(obs["image"])
        scenes.append(info["scene"])
        rewards.append(r)
        outcomes.append(info["outcome"])
    return acts, np.array(images), np.array(scenes), np.array(rewards), np.array(outcomes)


def _check_vector_equals_single_envs(n: int, steps: int, **kw) -> np.ndarray:
    """Sub-env i of a vector env seeded 10 equals a single env seeded 10 + i, step by step
    across autoresets; returns the vector env's outcomes ``(steps, n)``."""
    acts, images, scenes, rewards, outcomes = _run_vector(n, steps, 10, **kw)
    for i in range(n):
        env = LandingEnv(**kw)
        obs, info = env.reset(seed=10 + i)
        assert info["scene"] == scenes[0][i]
        assert np.array_equal(obs["image"], images[0][i])
        for t, a in enumerate(acts[:, i]):
            obs, r, term, trunc, info = env.step(int(a))
            assert info["scene"] == scenes[t + 1][i]
            assert r == rewards[t][i]
            if term or trunc:
                obs, info = env.reset()
            assert np.array_equal(obs["image"], images[t + 1][i]), (i, t)
    return outcomes


TONE = dict(DR, randomize__gamma=0.5, randomize__saturation=0.5, randomize__contrast=0.3)


@pytest.mark.parametrize("extra", [{}, DR, TONE], ids=["plain", "randomised", "toned"])
def test_vector_env_equals_single_envs(extra):
    _check_vector_equals_single_envs(4, 40, **SET, **extra)


def test_vector_env_equals_single_envs_with_walls_per_scene(tmp_path, past_the_walls_writer):
    """Two scene files with walls of their own (+-0.5 m, so moves hit them, and a wide
    rectangle) and the checkerboard with the motion config's +-15 m."""
    small = past_the_walls_writer(tmp_path / "small", 2.0, walls=0.5)
    wide = past_the_walls_writer(tmp_path / "wide", 2.0, walls=[[-25, 25], [-10, 10]])
    spec = f"{small},{wide},checkerboard"
    kw = dict(scene__name=spec, scene__texels_per_metre=5.0, task__max_steps=30)
    outcomes = _check_vector_equals_single_envs(6, 60, **kw)
    assert (outcomes == "collision").sum() >= 3  # at the +-0.5 m walls
    env = LandingVectorEnv(6, **kw)
    env.reset(seed=0, options={"scenes": [str(small), str(wide), "checkerboard"] * 2})
    np.testing.assert_array_equal(
        env.core.walls, [[-0.5, 0.5, -0.5, 0.5], [-25, 25, -10, 10], [-15, 15, -15, 15]] * 2
    )


def test_each_reset_draws_a_scene_from_the_set():
    env = LandingEnv(**SET)
    drawn = {env.reset(seed=s)[1]["scene"] for s in range(40)}
    assert drawn == {"urban:0", "urban:1", "urban:2", "meadow:0", "meadow:1"}


def test_grouped_render_equals_per_scene_render():
    env = LandingVectorEnv(6, **SET)
    env.reset(seed=3)
    be = env.backend
    image, safe = be.render()
    pos, yaw = be.poses()
    for i in range(6):
        im, sf = render(be.scene_of(i), pos[i : i + 1], yaw[i : i + 1], env.config.camera)
        assert np.array_equal(image[i], im[0]) and np.array_equal(safe[i], sf[0])
    sub_img, _ = be.render(np.array([4, 1]))
    assert np.array_equal(sub_img[0], image[4]) and np.array_equal(sub_img[1], image[1])


def test_reset_option_picks_the_scene():
    env = LandingEnv(**SET)
    _, info = env.reset(seed=0, options={"scene": "meadow:1"})
    assert info["scene"] == "meadow:1" and env.backend.scene.name == "meadow:1"
    with pytest.raises(ConfigError, match="urban:7"):
        env.reset(options={"scene": "urban:7"})
    venv = LandingVectorEnv(2, **SET)
    _, info = venv.reset(seed=0, options={"scenes": ["urban:2", 3]})
    assert list(info["scene"]) == ["urban:2", "meadow:0"]


def test_randomisation_changes_image_not_safety():
    plain, rand = LandingEnv(), LandingEnv(**DR)
    o1, i1 = plain.reset(seed=5)
    o2, i2 = rand.reset(seed=5)
    assert i1["position"].tolist() == i2["position"].tolist()  # pose drawn first
    assert i1["landable_fraction"] == i2["landable_fraction"]
    assert not np.array_equal(o1["image"], o2["image"])


def test_single_scene_path_unchanged():
    env = LandingVectorEnv(3)
    obs, info = env.reset(seed=0)
    assert env.backend.num_scenes == 1 and list(info["scene"]) == ["checkerboard"] * 3
    pos, yaw = env.backend.poses()
    im, _ = render(env.backend.scene, pos, yaw, env.config.camera)
    assert np.array_equal(obs["image"], im)


@pytest.mark.parametrize(
    "env_id",
    ["safeland/Urban-v0", "safeland/Glacier-v0", "safeland/Farmland-v0", "safeland/Coast-v0"],
)
def test_family_ids_registered(env_id):
    env = gym.make(env_id, scene__texels_per_metre=4.0)
    _, info = env.reset(seed=0)
    family = env_id.split("/")[1].split("-")[0].lower()
    assert info["scene"].startswith(f"{family}:") and int(info["scene"].split(":")[1]) < 100
