import gymnasium as gym
import numpy as np
import pytest

import safeland  # noqa: F401
from safeland.config import EnvConfig
from safeland.envs import LandingEnv, LandingVectorEnv
from safeland.sim.camera import pixel_world_coordinates
from safeland.sim.motion import DOWN_ACTION
from safeland.sim.scenes.checkerboard import checkerboard_scene


def test_make_vec_vector_entry_point():
    venv = gym.make_vec(
        "safeland/Checkerboard-v0", num_envs=3, vectorization_mode="vector_entry_point"
    )
    assert isinstance(venv.unwrapped, LandingVectorEnv)
    obs, _ = venv.reset(seed=0)
    assert obs["image"].shape == (3, 3, 64, 64) and obs["altitude"].shape == (3, 1)
    assert venv.single_action_space == gym.spaces.Discrete(27)
    venv.close()


def test_vector_equals_single_envs_with_the_same_seeds():
    """Sub-env i follows exactly the single env seeded with seed + i, across autoresets."""
    n, steps, seed = 6, 260, 100
    cfg = EnvConfig().replace(task__max_steps=60)  # several episodes each, all outcomes
    actions = np.random.default_rng(7).integers(0, 27, (steps, n))
    actions[:, 0] = DOWN_ACTION
    venv = LandingVectorEnv(n, cfg)
    vobs, _ = venv.reset(seed=seed)
    singles = [LandingEnv(cfg) for _ in range(n)]
    sobs = [e.reset(seed=seed + i)[0] for i, e in enumerate(singles)]
    for i in range(n):
        np.testing.assert_array_equal(vobs["image"][i], sobs[i]["image"])
    episodes = 0
    for t in range(steps):
        vobs, vrew, vterm, vtrunc, vinfo = venv.step(actions[t])
        for i, env in enumerate(singles):
            obs, rew, term, trunc, info = env.step(int(actions[t, i]))
            assert rew == vrew[i] and term == vterm[i] and trunc == vtrunc[i]
            assert info["outcome"] == vinfo["outcome"][i]
            np.testing.assert_array_equal(info["position"], vinfo["position"][i])
            if term or trunc:
                episodes += 1
                np.testing.assert_array_equal(obs["image"], vinfo["final_obs"][i]["image"])
                assert vinfo["_final_obs"][i]
                obs, _ = env.reset()
            np.testing.assert_array_equal(obs["image"], vobs["image"][i])
            np.testing.assert_array_equal(obs["altitude"], vobs["altitude"][i])
    assert episodes >= 2 * n


def test_seed_list_and_reproducibility():
    a = LandingVectorEnv(3)
    b = LandingVectorEnv(3)
    oa, ia = a.reset(seed=[5, 9, 11])
    ob, ib = b.reset(seed=[5, 9, 11])
    np.testing.assert_array_equal(ia["position"], ib["position"])
    single = LandingEnv()
    _, info = single.reset(seed=9)
    np.testing.assert_array_equal(info["position"], ia["position"][1])
    with pytest.raises(ValueError, match="a list of 3 seeds"):
        a.reset(seed=[1, 2])


def test_bad_actions_and_num_envs():
    venv = LandingVectorEnv(2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must have shape \(2,\)"):
        venv.step(np.array([1, 2, 3]))
    with pytest.raises(ValueError, match=r"integer in \[0, 27\)"):
        venv.step(np.array([1, 30]))
    with pytest.raises(ValueError, match="num_envs must be an integer >= 1"):
        LandingVectorEnv(0)


def _touchdown_view_safe_fraction(scene, pose, cfg, samples=96):
    """Safe fraction of the ground JustLand's camera sees at touchdown, from the scene's mask.

    Independent of the env and of the renderer's filtering: the footprint at the touchdown
    altitude is supersampled on a ``samples`` x ``samples`` grid of nearest mask texels.
    """
    x, y, z0, yaw = pose
    step, td = cfg.motion.step, cfg.task.touchdown_height
    k = int(np.floor((z0 - td) / step + 1e-9)) + 1  # first k with z0 - k step < td
    z = z0 - k * step
    cam = cfg.camera.__class__(fov_deg=cfg.camera.fov_deg, width=samples, height=samples)
    gx, gy = pixel_world_coordinates(np.array([[x, y, z]]), np.array([yaw]), cam)
    return scene.safe_at(gx[0], gy[0]).mean(), k


def test_just_land_success_rate_matches_scene_geometry():
    """JustLand succeeds exactly when its touchdown view is more than 80 % safe."""
    n = 400
    cfg = EnvConfig()
    venv = LandingVectorEnv(n, cfg)
    _, info = venv.reset(seed=12345)
    starts = np.c_[info["position"], info["yaw"]]
    outcome = np.full(n, "", dtype=object)
    steps = np.zeros(n, dtype=int)
    for _ in range(cfg.task.max_steps):
        _, _, term, trunc, info = venv.step(np.full(n, DOWN_ACTION))
        new = (term | trunc) & (outcome == "")
        outcome[new] = info["outcome"][new]
        steps[new] = info["steps"][new]
        if np.all(outcome != ""):
            break
    scene = checkerboard_scene(cfg.scene)
    geo = [_touchdown_view_safe_fraction(scene, p, cfg) for p in starts]
    fraction = np.array([g[0] for g in geo])
    np.testing.assert_array_equal(steps, [g[1] for g in geo])
    assert set(outcome) <= {"success", "unsafe-landing"}
    success = outcome == "success"
    predicted = fraction > cfg.task.success_threshold
    # The renderer's filtering only matters within a hair of the threshold.
    clear = np.abs(fraction - cfg.task.success_threshold) > 0.02
    np.testing.assert_array_equal(success[clear], predicted[clear])
    p = predicted.mean()
    sigma = np.sqrt(p * (1 - p) / n)
    assert abs(success.mean() - p) <= 2 * sigma
    assert 0.15 < p < 0.5  # a non-trivial share of starts, on this board
