"""Gymnasium ids: ``gymnasium.make("safeland/Checkerboard-v0")`` after ``import safeland``."""

from __future__ import annotations

import gymnasium as gym

__all__ = ["register_envs", "ENV_IDS"]

ENV_IDS = ("safeland/Checkerboard-v0",)


def register_envs() -> None:
    """Register safeland's environments with Gymnasium (idempotent)."""
    if "safeland/Checkerboard-v0" not in gym.registry:
        gym.register(
            id="safeland/Checkerboard-v0",
            entry_point="safeland.envs.landing:LandingEnv",
            vector_entry_point="safeland.envs.vector:LandingVectorEnv",
            # The env enforces the thesis's 300-step limit itself (TaskConfig.max_steps).
            max_episode_steps=None,
        )
