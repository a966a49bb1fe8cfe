"""Trained Stable-Baselines3 policies as agents: load a saved ``.zip`` with SB3's own loader.

SB3 is imported only here and only when a model is loaded (``pip install 'safeland[sb3]'``).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from safeland.agents.base import batch_size

__all__ = ["SB3Agent", "load_sb3_agent", "SB3_ALGORITHMS"]

SB3_ALGORITHMS = ("PPO", "A2C", "DQN")
"""Algorithms tried, in order, when loading a model without naming its algorithm."""


class SB3Agent:
    """A loaded SB3 model behind the agent interface.

    ``observation_keys`` are the keys of the model's observation space: the evaluation drops
    every other key of the env's observation (e.g. the privileged ``safe_mask``).
    """

    needs_safe_mask = False
    needs_geofence = False

    def __init__(self, model: Any, name: str):
        self.model = model
        self.name = name
        self.observation_space = model.observation_space
        spaces = getattr(self.observation_space, "spaces", None)
        self.observation_keys = tuple(spaces) if isinstance(spaces, dict) else None
        self.needs_geofence = "geofence" in (self.observation_keys or ())
        """A policy trained with ``task.observe_geofence`` is evaluated with it."""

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
        actions = np.asarray(actions, dtype=np.int64)
        return (actions.reshape(n) if batched else actions.reshape(())), state

    def __repr__(self) -> str:
        return f"SB3Agent(name={self.name!r}, model={type(self.model).__name__})"


def load_sb3_agent(path: str | Path, algorithm: str | None = None, device: str = "cpu") -> SB3Agent:
    """Load a model saved by ``model.save(path)``.

    ``algorithm`` names the SB3 class (e.g. ``"PPO"``); without it each of
    :data:`SB3_ALGORITHMS` is tried in turn. Raises FileNotFoundError for a missing file and
    ValueError when no algorithm can load it.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"agent model file {str(path)!r} does not exist")
    try:
        import stable_baselines3
    except ImportError as exc:
        raise ImportError(
            f"loading the trained policy {str(path)!r} needs Stable-Baselines3: "
            "pip install 'safeland[sb3]'"
        ) from exc
    names = (algorithm,) if algorithm else SB3_ALGORITHMS
    errors = []
    for algo in names:
        cls = getattr(stable_baselines3, str(algo), None)
        if cls is None:
            raise ValueError(
                f"algorithm must be a Stable-Baselines3 class such as {list(SB3_ALGORITHMS)}, "
                f"got {algo!r}"
            )
        try:
            model = cls.load(str(path), device=device)
        except Exception as exc:  # noqa: BLE001 - try the next algorithm, report all at the end
            errors.append(f"{algo}: {type(exc).__name__}: {exc}")
            continue
        return SB3Agent(model, name=path.stem)
    raise ValueError(f"could not load {str(path)!r} as any of {list(names)}: " + "; ".join(errors))
