"""Trained Stable-Baselines3 policies as agents: load a saved ``.zip`` that never runs code.

SB3 is imported only when a model is loaded (``pip install 'safeland[sb3]'``).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from safeland.agents.base import batch_size

__all__ = ["SB3Agent", "load_sb3_agent"]


class SB3Agent:
    """A loaded SB3 model behind the agent interface.

    ``observation_keys`` are the keys of the model's observation space: the evaluation drops
    every other key of the env's observation (e.g. the privileged ``safe_mask``).
    """

    needs_safe_mask = False
    sha256: str | None = None
    """SHA-256 of the model file the policy was loaded from (None: built in memory)."""
    needs_geofence = False

    def __init__(self, model: Any, name: str):
        self.model = model
        self.name = name
        self.observation_space = model.observation_space
        spaces = getattr(self.observation_space, "spaces", None)
        self.observation_keys = tuple(spaces) if isinstance(spaces, dict) else None
        self.needs_geofence = "geofence" in (self.observation_keys or ())
        """A policy trained with ``task.observe_geofence`` is evaluated with it."""
        self.continuous = bool(getattr(model.action_space, "shape", ()))
        """A policy of the continuous task (a Box action space) is evaluated in it."""

    def seed(self, seeds: Sequence[int]) -> None:
        """Seed SB3's random state (used only by ``deterministic=False``) from the batch."""
        self.model.set_random_seed(int(seeds[0]) % 2**32)

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        if self.observation_keys is not None:
            observation = {k: observation[k] for k in self.observation_keys}
        actions, state = self.model.predict(
            observation, state=state, episode_start=episode_start, deterministic=deterministic
        )
        n, batched = batch_size(observation)
        shape = tuple(getattr(self.model.action_space, "shape", ()) or ())
        if shape:  # a Box: the continuous task's set-points
            actions = np.asarray(actions, dtype=np.float32)
            return (actions.reshape(n, *shape) if batched else actions.reshape(shape)), state
        actions = np.asarray(actions, dtype=np.int64)
        return (actions.reshape(n) if batched else actions.reshape(())), state

    def __repr__(self) -> str:
        return f"SB3Agent(name={self.name!r}, model={type(self.model).__name__})"


def load_sb3_agent(path: str | Path, algorithm: str | None = None, device: str = "cpu") -> SB3Agent:
    """Load a model saved by ``model.save(path)`` without unpickling anything in it
    (:mod:`safeland.agents.model_file`).

    ``algorithm`` names the SB3 class (e.g. ``"PPO"``); without it the algorithm is read from
    the file's settings. Raises FileNotFoundError for a missing file and
    :class:`~safeland.agents.model_file.ModelFileError` (a ValueError) naming the file and the
    entry when it cannot be loaded. The agent's ``sha256`` is the hash of the bytes loaded.
    """
    from safeland.agents.model_file import load_model, read_model_file

    if device != "cpu":
        raise ValueError(f"device must be 'cpu', got {device!r}")
    model_file = read_model_file(path)
    agent = SB3Agent(load_model(model_file, algorithm), name=Path(path).stem)
    agent.sha256 = model_file.sha256
    return agent
