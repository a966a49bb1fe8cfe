"""Shared helpers for the engine-backend tests: run an engine env beside the built-in one."""

from __future__ import annotations

import numpy as np
import pytest

from safeland.envs.landing import LandingEnv
from safeland.sim.motion import DOWN_ACTION


def _compare_episode(env: LandingEnv, ref: LandingEnv, seed: int, actions, pose=None) -> list:
    """Step ``env`` and the built-in ``ref`` with the same seed and actions until either ends;
    assert equal observations, rewards and outcomes at every step; return the outcomes.
    Lattice actions are integers, continuous ones ``(4,)`` arrays."""
    options = {"pose": pose} if pose is not None else None
    obs, info = env.reset(seed=seed, options=options)
    obs_ref, info_ref = ref.reset(seed=seed, options=options)
    assert np.array_equal(obs["image"], obs_ref["image"])
    np.testing.assert_allclose(obs["altitude"], obs_ref["altitude"], rtol=0, atol=1e-6)
    np.testing.assert_allclose(info["position"], info_ref["position"], rtol=0, atol=1e-9)
    outcomes = []
    for step, action in enumerate(actions):
        action = np.asarray(action) if np.ndim(action) else int(action)
        obs, reward, term, trunc, info = env.step(action)
        obs_ref, reward_ref, term_ref, trunc_ref, info_ref = ref.step(action)
        where = f"seed {seed}, step {step}"
        assert np.array_equal(obs["image"], obs_ref["image"]), where
        np.testing.assert_allclose(obs["altitude"], obs_ref["altitude"], atol=1e-6, err_msg=where)
        np.testing.assert_allclose(info["position"], info_ref["position"], atol=1e-9, err_msg=where)
        # The object mask is binary per engine pixel: l matches to 0.5 / (16 * 64 * 64).
        assert abs(info["landable_fraction"] - info_ref["landable_fraction"]) < 1e-5, where
        assert abs(reward - reward_ref) < 0.01, (where, reward, reward_ref)
        assert (term, trunc, info["outcome"]) == (term_ref, trunc_ref, info_ref["outcome"]), where
        if term or trunc:
            outcomes.append(info["outcome"])
            break
    return outcomes


def _random_actions(seed: int, n: int = 300) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 27, size=n)


@pytest.fixture
def down_actions() -> np.ndarray:
    return np.full(300, DOWN_ACTION)


@pytest.fixture
def compare_episode():
    return _compare_episode


@pytest.fixture
def random_actions():
    return _random_actions


@pytest.fixture(autouse=True, scope="session")
def _warm_render_kernel():
    """Load the numba render kernel once, so no first reply of a test waits for it."""
    LandingEnv().reset(seed=0)


def _continuous_actions(seed: int, n: int = 300) -> np.ndarray:
    """Random set-points ``(n, 4)``, descending on average, for the continuous task."""
    actions = np.random.default_rng(seed).uniform(-1.0, 1.0, size=(n, 4)).astype(np.float32)
    actions[:, 2] = np.minimum(actions[:, 2], 0.0) * 0.4  # soft enough to land, not crash
    return actions


@pytest.fixture
def continuous_actions():
    return _continuous_actions
