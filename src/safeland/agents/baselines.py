"""The thesis's baselines (thesis 5.4): Random, RandomDown, JustLand, and their continuous
counterparts.

RandomDown's 18 non-climbing actions, each with probability 1/18, are those of the thesis's
code (``nanaimi/LSD_RL``, ``agents/random_semi_naive/semi_naive_agent.py``). In the continuous
task, Random draws set-points uniformly in ``[-1, 1]^4`` and JustLand descends straight down
with a flare before touchdown (:func:`flare_descent`).
"""

from __future__ import annotations

import numpy as np

from safeland.agents.base import Agent
from safeland.config import DynamicsConfig, EnvConfig, FlareConfig
from safeland.sim.dynamics import ACTION_DIM
from safeland.sim.motion import DOWN_ACTION, LATTICE, NUM_ACTIONS

__all__ = [
    "RandomAgent",
    "RandomDownAgent",
    "JustLandAgent",
    "NON_CLIMBING_ACTIONS",
    "ContinuousRandomAgent",
    "FlareLandAgent",
    "flare_descent",
]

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


class ContinuousRandomAgent(Agent):
    """Random in the continuous task: set-points uniform in ``[-1, 1]^4``, independently per
    step and slot."""

    name = "random"
    continuous = True

    def act(self, observation, n):
        return np.stack([rng.uniform(-1.0, 1.0, ACTION_DIM) for rng in self._slot_rngs(n)])


def flare_descent(z: np.ndarray, dynamics: DynamicsConfig, flare: FlareConfig) -> np.ndarray:
    """Vertical set-points ``(N,)`` in ``[-1, 0]`` of a descent with a flare: down at
    ``flare.descent_speed`` above ``flare.flare_altitude``, at ``flare.flare_speed`` below it
    (as fractions of ``dynamics.max_vertical_speed``)."""
    speed = np.where(np.asarray(z) > flare.flare_altitude, flare.descent_speed, flare.flare_speed)
    return -np.minimum(speed / dynamics.max_vertical_speed, 1.0)


class FlareLandAgent(Agent):
    """JustLand in the continuous task: straight down, with a flare to a soft touchdown
    (:func:`flare_descent`), landing wherever it started above."""

    name = "just-land"
    continuous = True

    def __init__(
        self,
        dynamics: DynamicsConfig | None = None,
        flare: FlareConfig | None = None,
        seed: int | None = None,
    ):
        super().__init__(seed)
        self.dynamics = dynamics or DynamicsConfig()
        self.flare = flare or FlareConfig()

    @classmethod
    def from_config(cls, config: EnvConfig, seed: int | None = None) -> FlareLandAgent:
        return cls(config.dynamics, seed=seed)

    def act(self, observation, n):
        z = np.asarray(observation["altitude"], dtype=np.float64).reshape(n)
        actions = np.zeros((n, ACTION_DIM))
        actions[:, 2] = flare_descent(z, self.dynamics, self.flare)
        return actions
