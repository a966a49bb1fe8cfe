"""Bounded patience on the 27-action lattice: after ``patience`` steps without descending, an
agent descends every step.

An agent that cannot rate the ground it sees (a detector or a policy on imagery unlike its
training) can hover, climb and cycle until the time limit; a MAV that runs out of battery
lands wherever it is anyway. Bounded patience turns those timeouts into landings on the
ground the agent steers to: it counts the steps an agent's action does not descend (held
altitude or climbed) and, once the count reaches ``patience``, keeps the action's horizontal
move and makes it descend (:func:`descending`). The explicit-lsd planner applies the rule
itself (:class:`~safeland.agents.explicit_lsd.ExplicitLSDAgent`); :class:`PatientAgent` gives
it to any lattice agent, a trained policy included, as its ``predict`` state;
:func:`safeland.agents.with_patience` picks the one an agent needs.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from safeland.agents.base import as_agent, batch_size
from safeland.config import is_patience

__all__ = [
    "PatientAgent",
    "bound_patience",
    "check_lattice",
    "check_patience",
    "descending",
    "does_not_descend",
]


def does_not_descend(actions: np.ndarray) -> np.ndarray:
    """Whether each lattice action holds altitude or climbs (``dz = a % 3 - 1 >= 0``)."""
    return np.asarray(actions) % 3 != 0


def descending(actions: np.ndarray) -> np.ndarray:
    """Each lattice action with its horizontal move kept and its vertical move made a descent
    (``dz = -1``)."""
    actions = np.asarray(actions)
    return actions - actions % 3


def bound_patience(
    actions: np.ndarray, waited: np.ndarray, patience: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The rule itself: ``(actions, committed, waited after)``. The MAVs that have gone
    ``patience`` steps without descending (``waited``, ``(N,)``) are committed and their
    actions made :func:`descending`; then the steps that do not descend are counted."""
    committed = np.asarray(waited) >= patience
    actions = np.where(committed, descending(actions), actions)
    return actions, committed, waited + does_not_descend(actions)


def check_patience(patience: Any) -> int | None:
    """``patience`` when it is an integer >= 0 or None, else ValueError naming it."""
    if patience is not None and not is_patience(patience):
        raise ValueError(f"patience must be an integer >= 0 or None, got {patience!r}")
    return patience


def check_lattice(agent: Any) -> None:
    """ValueError unless ``agent`` acts on the lattice: patience counts lattice descents."""
    if getattr(agent, "continuous", False):
        raise ValueError(
            f"patience applies to lattice agents; {getattr(agent, 'name', agent)!r} is a "
            "continuous-task agent: leave EvaluationConfig.patience (--patience) unset"
        )


class PatientAgent:
    """A lattice agent with bounded patience: once it has not descended on ``patience`` steps
    of an episode, every action it takes descends, keeping its horizontal move.

    The wrapped agent's own ``predict`` state travels inside this one's: the state is
    ``(agent's state, waited)``, ``waited`` the ``(N,)`` count of steps without descending,
    reset at each ``episode_start``. Everything else (name, observation space, safe mask,
    geofence, seeding, the ``sha256`` of its model file) is the wrapped agent's; an
    evaluation records ``patience`` in its summary.
    """

    def __init__(self, agent: Any, patience: int = 60):
        self.agent = as_agent(agent)
        check_lattice(self.agent)
        if check_patience(patience) is None:
            raise ValueError("patience must be an integer >= 0, got None")
        self.patience = patience
        self.name = self.agent.name
        self.needs_safe_mask = self.agent.needs_safe_mask
        self.needs_geofence = self.agent.needs_geofence
        self.observation_space = self.agent.observation_space
        self.sha256 = getattr(self.agent, "sha256", None)
        self.continuous = False

    def seed(self, seeds: Sequence[int]) -> None:
        self.agent.seed(seeds)

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        """SB3's ``predict``; ``state`` is ``(wrapped agent's state, waited)`` or None."""
        inner, waited = (None, None) if state is None else state
        n, batched = batch_size(observation)
        waited = np.zeros(n) if waited is None else np.array(waited, dtype=np.float64)
        if episode_start is not None:
            waited[np.asarray(episode_start, dtype=bool).reshape(n)] = 0.0
        actions, inner = self.agent.predict(
            observation, state=inner, episode_start=episode_start, deterministic=deterministic
        )
        flat = np.asarray(actions, dtype=np.int64).reshape(n)
        flat, _, waited = bound_patience(flat, waited, self.patience)
        actions = flat if batched else flat[0].reshape(())
        return actions, (inner, waited)

    def __repr__(self) -> str:
        return f"PatientAgent({self.agent!r}, patience={self.patience})"
