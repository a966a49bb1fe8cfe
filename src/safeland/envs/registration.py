"""Gymnasium ids: ``gymnasium.make("safeland/Checkerboard-v0")`` after ``import safeland``.

One id per procedural scene family flies over that family's training seeds (each reset draws
one): ``safeland/Urban-v0`` is ``scene__name="urban:0-99"``. Pass ``scene__name`` to choose
other scenes, e.g. held-out seeds ``urban:1000-1049`` for evaluation. Each id has a
continuous-control twin, ``safeland/UrbanContinuous-v0`` (``action_space="continuous"``), and
``safeland/CheckerboardContinuousWindy-v0`` adds the ``breeze`` wind.
"""

from __future__ import annotations

import gymnasium as gym

__all__ = [
    "register_envs",
    "ENV_IDS",
    "LATTICE_IDS",
    "CONTINUOUS_IDS",
    "WINDY_ID",
    "FAMILY_TRAIN_SEEDS",
]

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

LATTICE_IDS = ("safeland/Checkerboard-v0", *_FAMILY_IDS.values())
"""The lattice task's ids (thesis 3.4)."""

CONTINUOUS_IDS = tuple(env_id.replace("-v0", "Continuous-v0") for env_id in LATTICE_IDS)
"""The continuous task's ids, one per lattice id: ``safeland/CheckerboardContinuous-v0``
flies ``action_space="continuous"`` over the checkerboard, without wind."""

WINDY_ID = "safeland/CheckerboardContinuousWindy-v0"
"""The continuous task over the checkerboard in the ``breeze`` wind preset."""

ENV_IDS = (*LATTICE_IDS, *CONTINUOUS_IDS, WINDY_ID)


def register_envs() -> None:
    """Register safeland's environments with Gymnasium (idempotent)."""
    scenes = {"safeland/Checkerboard-v0": {}}
    scenes.update(
        {env_id: {"scene__name": f"{f}:{FAMILY_TRAIN_SEEDS}"} for f, env_id in _FAMILY_IDS.items()}
    )
    for lattice, continuous in zip(LATTICE_IDS, CONTINUOUS_IDS, strict=True):
        scenes[continuous] = {**scenes[lattice], "action_space": "continuous"}
    scenes[WINDY_ID] = {"action_space": "continuous", "wind": "breeze"}
    for env_id, kwargs in scenes.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="safeland.envs.landing:LandingEnv",
            vector_entry_point="safeland.envs.vector:LandingVectorEnv",
            # The env enforces the thesis's 300-step limit itself (TaskConfig.max_steps).
            max_episode_steps=None,
            kwargs=kwargs,
        )
