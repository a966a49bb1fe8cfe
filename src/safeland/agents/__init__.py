"""Agents behind one interface, SB3's ``predict``: the thesis's baselines, the explicit
landing-site detector, and trained Stable-Baselines3 policies."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

from safeland.agents.base import Agent
from safeland.agents.baselines import (
    NON_CLIMBING_ACTIONS,
    ContinuousRandomAgent,
    FlareLandAgent,
    JustLandAgent,
    RandomAgent,
    RandomDownAgent,
)
from safeland.agents.explicit_lsd import ContinuousExplicitLSDAgent, ExplicitLSDAgent
from safeland.agents.patience import PatientAgent, check_lattice, check_patience
from safeland.config import EnvConfig

__all__ = [
    "AGENTS",
    "CONTINUOUS_AGENTS",
    "ContinuousExplicitLSDAgent",
    "ContinuousRandomAgent",
    "FlareLandAgent",
    "Agent",
    "ExplicitLSDAgent",
    "JustLandAgent",
    "NON_CLIMBING_ACTIONS",
    "PatientAgent",
    "RandomAgent",
    "RandomDownAgent",
    "EXPLICIT_LEARNED",
    "agent_model_file",
    "make_agent",
    "with_patience",
]

AGENTS: dict[str, type[Agent]] = {
    "random": RandomAgent,
    "random-down": RandomDownAgent,
    "just-land": JustLandAgent,
    "explicit-lsd": ExplicitLSDAgent,
}
"""The built-in agents by name."""

CONTINUOUS_AGENTS: dict[str, type[Agent]] = {
    "random": ContinuousRandomAgent,
    "just-land": FlareLandAgent,
    "explicit-lsd": ContinuousExplicitLSDAgent,
}
"""The built-in agents of the continuous task (``motion.action_space="continuous"``), by the
names of their lattice counterparts."""

EXPLICIT_LEARNED = "explicit-learned:"
"""Prefix of the agent spec ``explicit-learned:FILE.pt``: the explicit-lsd planner on the
safe-ground segmenter ``FILE.pt`` (``ExplicitLearnedAgent``)."""


def agent_model_file(spec: str | Path) -> Path | None:
    """The model file the agent ``spec`` of :func:`make_agent` loads (a policy ``.zip`` or an
    ``explicit-learned`` segmenter), or None for a built-in agent."""
    text = str(spec)
    if text in AGENTS or text in CONTINUOUS_AGENTS:
        return None
    return Path(text.removeprefix(EXPLICIT_LEARNED))


def make_agent(
    spec: str | Path, config: EnvConfig | None = None, algorithm: str | None = None
) -> Any:
    """The agent ``spec`` names: a key of :data:`AGENTS` (of :data:`CONTINUOUS_AGENTS` when
    ``config`` is the continuous task), the path of a saved SB3 ``.zip``, or
    ``explicit-learned:FILE.pt`` (the explicit-lsd planner on the segmenter ``FILE.pt``).

    Raises ValueError naming the allowed names, FileNotFoundError for a missing model file.
    """
    config = config or EnvConfig()
    text = str(spec)
    builtin = CONTINUOUS_AGENTS if config.continuous else AGENTS
    if text in builtin:
        return builtin[text].from_config(config)
    if config.continuous and text in AGENTS:
        raise ValueError(
            f"agent {text!r} has no continuous-control version; the continuous task's agents "
            f"are {sorted(CONTINUOUS_AGENTS)} or a saved model (.zip)"
        )
    if text.startswith(EXPLICIT_LEARNED):
        from safeland.agents.explicit_learned import ExplicitLearnedAgent

        return ExplicitLearnedAgent.from_file(text.removeprefix(EXPLICIT_LEARNED), config)
    if text.endswith(".zip") or Path(text).is_file():
        from safeland.agents.sb3 import load_sb3_agent

        return load_sb3_agent(text, algorithm=algorithm)
    raise ValueError(
        f"agent must be one of {sorted(AGENTS)}, explicit-learned:FILE.pt or the path of a "
        f"saved Stable-Baselines3 model (.zip), got {text!r}"
    )


def with_patience(agent: Any, patience: int | None) -> Any:
    """``agent`` flown with its patience bounded at ``patience`` steps: itself for None; a
    copy with its own ``patience`` set for the explicit planners (whose rule also relaxes
    their safe level once committed); otherwise a :class:`PatientAgent` around it.
    ValueError for a continuous-task agent."""
    if patience is None:
        return agent
    check_patience(patience)
    check_lattice(agent)
    if isinstance(agent, ExplicitLSDAgent):
        planner = copy.copy(agent)
        planner.patience = patience
        return planner
    if isinstance(agent, PatientAgent):  # one bound, not two
        return PatientAgent(agent.agent, patience)
    return PatientAgent(agent, patience)
