"""The thesis's baselines (thesis 5.4): Random, RandomDown, JustLand.

RandomDown's 18 non-climbing actions, each with probability 1/18, are those of the thesis's
code (``nanaimi/LSD_RL``, ``agents/random_semi_naive/semi_naive_agent.py``).
"""

from __future__ import annotations

import numpy as np

from safeland.agents.base import Agent
from safeland.sim.motion import DOWN_ACTION, LATTICE, NUM_ACTIONS

__all__ = ["RandomAgent", "RandomDownAgent", "JustLandAgent", "NON_CLIMBING_ACTIONS"]

NON_CLIMBING_ACTIONS = np.flatnonzero(LATTICE[:, 2] <= 0)
"""The 18 actions with dz in {-1, 0} (RandomDown's set in the thesis's code)."""


class _UniformAgent(Agent):
    """Uniform over a fixed action set, independently per step and slot."""

    actions: np.ndarray

    def act(self, observation, n):
        k = len(self.actions)
        draws = np.array([rng.integers(k) for rng in self._slot_rngs(n)], dtype=np.int64)
        return self.actions[draws]


class RandomAgent(_UniformAgent):
    """Random: uniform over all 27 lattice moves."""

    name = "random"
    actions = np.arange(NUM_ACTIONS)


class RandomDownAgent(_UniformAgent):
    """RandomDown: uniform over the 18 moves that do not climb, each with probability 1/18."""

    name = "random-down"
    actions = NON_CLIMBING_ACTIONS


class JustLandAgent(Agent):
    """JustLand: always straight down (action 12), landing wherever it started above."""

    name = "just-land"

    def act(self, observation, n):
        return np.full(n, DOWN_ACTION, dtype=np.int64)
