"""The one agent interface: Stable-Baselines3's ``predict`` protocol.

SB3's ``PolicyPredictor`` (``stable_baselines3/common/type_aliases.py``) is
``predict(observation, state=None, episode_start=None, deterministic=False) -> (actions,
state)``. Every safeland agent implements it, and a loaded SB3 model already does, so the
evaluation runs heuristics and trained policies through the same loop.

Observations are the env's dicts, batched (``image`` ``(N, 3, H, W)``, ``altitude``
``(N, 1)``, optionally ``safe_mask`` ``(N, H, W)``) or single (no leading axis); actions come
back as ``(N,)`` int64, or a 0-d array for a single observation, as SB3 returns them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["Agent", "batch_size"]


def batch_size(observation: dict[str, np.ndarray]) -> tuple[int, bool]:
    """``(N, batched)`` of an env observation, read from the shape of its altitude."""
    try:
        altitude = np.asarray(observation["altitude"])
    except (KeyError, TypeError):
        raise ValueError(
            "observation must be a dict with an 'altitude' entry, as the landing envs give"
        ) from None
    if altitude.ndim == 1:
        return 1, False
    if altitude.ndim == 2:
        return altitude.shape[0], True
    raise ValueError(
        f"observation['altitude'] must have shape (1,) or (N, 1), got {altitude.shape}"
    )


class Agent:
    """Base class of the heuristic agents.

    Subclasses implement :meth:`act` on batched observations. ``needs_safe_mask`` tells the
    evaluation to build the env with ``observe_safe_mask=True``, ``needs_geofence`` with
    ``task.observe_geofence``; :meth:`seed` gives every batch slot its own generator, so
    episode ``k`` plays the same whatever the batch size.
    """

    name: str = "agent"
    """Registry name, e.g. ``random-down``."""
    needs_safe_mask: bool = False
    """Whether :meth:`predict` reads ``observation["safe_mask"]`` (privileged input)."""
    needs_geofence: bool = False
    """Whether :meth:`predict` reads ``observation["geofence"]``; the evaluation then
    switches :attr:`~safeland.config.TaskConfig.observe_geofence` on."""

    def __init__(self, seed: int | None = None):
        self._default_rng = np.random.default_rng(seed)
        self._rngs: list[np.random.Generator] | None = None

    def seed(self, seeds: Sequence[int]) -> None:
        """One generator per batch slot: slot ``i`` draws from ``default_rng((seeds[i], 1))``
        (stream 1 of the episode's seed; stream 0 is the env's)."""
        self._rngs = [np.random.default_rng((int(s), 1)) for s in seeds]

    def _slot_rngs(self, n: int) -> list[np.random.Generator]:
        if self._rngs is None:
            return [self._default_rng] * n
        if len(self._rngs) != n:
            raise ValueError(f"{self.name}: seeded for {len(self._rngs)} slots, got a batch of {n}")
        return self._rngs

    def act(self, observation: dict[str, np.ndarray], n: int) -> np.ndarray:
        """Actions ``(n,)`` int64 for a batched observation."""
        raise NotImplementedError

    def predict(
        self,
        observation: dict[str, np.ndarray],
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]:
        """SB3's ``PolicyPredictor.predict``; heuristics are stateless (``state`` passes)."""
        n, batched = batch_size(observation)
        if not batched:
            observation = {k: np.asarray(v)[None] for k, v in observation.items()}
        actions = np.asarray(self.act(observation, n), dtype=np.int64).reshape(n)
        return (actions if batched else actions[0].reshape(())), state

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r})"
