"""The one agent interface: Stable-Baselines3's ``predict`` protocol.

SB3's ``PolicyPredictor`` (``stable_baselines3/common/type_aliases.py``) is
``predict(observation, state=None, episode_start=None, deterministic=False) -> (actions,
state)``. Every safeland agent implements it, and a loaded SB3 model already does, so the
evaluation runs heuristics and trained policies through the same loop.

Observations are the env's dicts, batched (``image`` ``(N, 3, H, W)``, ``altitude``
``(N, 1)``, optionally ``safe_mask`` ``(N, H, W)``) or single (no leading axis); actions come
back as ``(N,)`` int64, or a 0-d array for a single observation, as SB3 returns them; in the
continuous task as ``(N, 4)`` float32 (``(4,)`` for a single observation).

:class:`AgentProtocol` is what the evaluation asks of an agent beyond ``predict``;
:func:`as_agent` gives a bare predictor (a raw SB3 model) the rest, with defaults.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np

from safeland.config import EnvConfig

__all__ = [
    "Agent",
    "AgentProtocol",
    "Predictor",
    "PredictorAgent",
    "as_agent",
    "batch_size",
    "config_for",
]


class Predictor(Protocol):
    """SB3's ``PolicyPredictor``: the least an agent provides."""

    def predict(
        self,
        observation: dict[str, np.ndarray],
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]: ...


@runtime_checkable
class AgentProtocol(Predictor, Protocol):
    """Everything the evaluation runner asks of an agent (:class:`Agent`, the SB3 agents)."""

    name: str
    """Name recorded in the results (registry name, or a model file's stem)."""
    needs_safe_mask: bool
    """Whether ``predict`` reads ``observation["safe_mask"]``: the env is then built with
    ``observe_safe_mask=True``."""
    needs_geofence: bool
    """Whether ``predict`` reads ``observation["geofence"]``: the env is then built with
    ``task.observe_geofence`` (:func:`config_for`)."""
    observation_space: Any
    """The gymnasium ``Dict`` space the agent was trained on (the runner hands it only these
    keys and checks their shapes), or None for an agent that takes any observation."""

    def seed(self, seeds: Sequence[int]) -> None:
        """Seed the agent for a batch whose slot ``i`` plays the episode seeded ``seeds[i]``."""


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
    """Whether :meth:`predict` reads ``observation["geofence"]``; :func:`config_for` then
    switches :attr:`~safeland.config.TaskConfig.observe_geofence` on."""
    observation_space: Any = None
    """Heuristics take any observation that has the keys they read."""
    continuous: bool = False
    """Whether :meth:`act` returns continuous set-points ``(n, 4)`` (the continuous task)
    instead of lattice actions ``(n,)``."""

    def __init__(self, seed: int | None = None):
        self._default_rng = np.random.default_rng(seed)
        self._rngs: list[np.random.Generator] | None = None

    @classmethod
    def from_config(cls, config: EnvConfig, seed: int | None = None) -> Agent:
        """The agent for env config ``config`` (the baselines need nothing of it)."""
        return cls(seed=seed)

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
        """Actions ``(n,)`` int64 (``(n, 4)`` in [-1, 1] for a continuous agent) for a
        batched observation."""
        raise NotImplementedError

    def predict(
        self,
        observation: dict[str, np.ndarray],
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, Any]:
        """SB3's ``PolicyPredictor.predict``; heuristics are stateless (``state`` passes)."""
        observation, n, batched = self._batched(observation)
        return self._returned(self.act(observation, n), n, batched), state

    @staticmethod
    def _batched(observation: dict[str, np.ndarray]) -> tuple[dict[str, np.ndarray], int, bool]:
        """``(observation with a leading batch axis, N, whether it came batched)``."""
        n, batched = batch_size(observation)
        if not batched:
            observation = {k: np.asarray(v)[None] for k, v in observation.items()}
        return observation, n, batched

    def _returned(self, actions: np.ndarray, n: int, batched: bool) -> np.ndarray:
        """``actions`` of a batch of ``n`` shaped as SB3's ``predict`` returns them."""
        if self.continuous:
            actions = np.asarray(actions, dtype=np.float32).reshape(n, -1)
            return actions if batched else actions[0]
        actions = np.asarray(actions, dtype=np.int64).reshape(n)
        return actions if batched else actions[0].reshape(())

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r})"


class PredictorAgent:
    """A bare predictor (e.g. a raw SB3 model) with the rest of :class:`AgentProtocol`: its
    class name, no safe mask, the observation space it declares when that is a gymnasium
    ``Dict`` (an SB3 model's is; the geofence when that space holds one), and no seeding."""

    needs_safe_mask = False
    needs_geofence = False

    def __init__(self, predictor: Predictor, name: str | None = None):
        from gymnasium import spaces

        self.predictor = predictor
        self.name = name or type(predictor).__name__
        space = getattr(predictor, "observation_space", None)
        self.observation_space = space if isinstance(space, spaces.Dict) else None
        self.needs_geofence = self.observation_space is not None and (
            "geofence" in self.observation_space.spaces
        )

    def seed(self, seeds: Sequence[int]) -> None:
        """A bare predictor brings no per-episode seeding of its own."""

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        return self.predictor.predict(
            observation, state=state, episode_start=episode_start, deterministic=deterministic
        )


def as_agent(agent: Predictor) -> AgentProtocol:
    """``agent`` itself when it provides :class:`AgentProtocol`, else a
    :class:`PredictorAgent` around it; TypeError for an object without ``predict``."""
    if isinstance(agent, AgentProtocol) and callable(agent.seed):
        return agent
    if not callable(getattr(agent, "predict", None)):
        raise TypeError(
            f"agent must have SB3's predict(observation, state, episode_start, deterministic), "
            f"got {type(agent).__name__}"
        )
    return PredictorAgent(agent)


def config_for(agent: AgentProtocol, config: EnvConfig) -> EnvConfig:
    """``config`` with the observations ``agent`` reads switched on: ``task.observe_geofence``
    for an agent that ``needs_geofence`` (explicit-lsd's heading under world-frame moves),
    and for a trained policy of the continuous task (an agent whose observation space holds
    ``vertical_speed``, or that is ``continuous``) that task and its observation."""
    changes: dict[str, Any] = {}
    if agent.needs_geofence and not config.task.observe_geofence:
        changes["task__observe_geofence"] = True
    space = getattr(agent, "observation_space", None)
    if "vertical_speed" in (getattr(space, "spaces", None) or {}):
        changes["task__observe_vertical_speed"] = True
    if changes.get("task__observe_vertical_speed") or getattr(agent, "continuous", False):
        changes["motion__action_space"] = "continuous"
    return config.replace(**changes) if changes else config
