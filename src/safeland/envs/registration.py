"""Gymnasium ids: ``gymnasium.make("safeland/Checkerboard-v0")`` after ``import safeland``.

One id per procedural scene family flies over that family's training seeds (each reset draws
one): ``safeland/Urban-v0`` is ``scene__name="urban:0-99"``. Pass ``scene__name`` to choose
other scenes, e.g. held-out seeds ``urban:1000-1049`` for evaluation.
"""

from __future__ import annotations

import gymnasium as gym

__all__ = ["register_envs", "ENV_IDS", "FAMILY_TRAIN_SEEDS"]

FAMILY_TRAIN_SEEDS = "0-99"
"""Seeds a family's registered id draws its scenes from."""

_FAMILY_IDS = {
    "meadow": "safeland/Meadow-v0",
    "urban": "safeland/Urban-v0",
    "glacier": "safeland/Glacier-v0",
    "construction": "safeland/Construction-v0",
    "farmland": "safeland/Farmland-v0",
    "coast": "safeland/Coast-v0",
}

ENV_IDS = ("safeland/Checkerboard-v0", *_FAMILY_IDS.values())


def register_envs() -> None:
    """Register safeland's environments with Gymnasium (idempotent)."""
    scenes = {"safeland/Checkerboard-v0": None}
    scenes.update({env_id: f"{f}:{FAMILY_TRAIN_SEEDS}" for f, env_id in _FAMILY_IDS.items()})
    for env_id, scene in scenes.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="safeland.envs.landing:LandingEnv",
            vector_entry_point="safeland.envs.vector:LandingVectorEnv",
            # The env enforces the thesis's 300-step limit itself (TaskConfig.max_steps).
            max_episode_steps=None,
            kwargs={} if scene is None else {"scene__name": scene},
        )
