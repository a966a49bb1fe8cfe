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
from safeland.config import NO_PATIENCE, EnvConfig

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
    "deployed_patience",
    "make_agent",
    "planned_safe_level",
    "recorded_patience",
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


def planned_safe_level(spec: str | Path) -> float | None:
    """The safe level the agent ``spec`` of :func:`make_agent` plans at (``safe_level``, as
    an evaluation records it): explicit-lsd's 0.5 of the true mask, explicit-learned's
    :data:`~safeland.agents.explicit_learned.SAFE_LEVEL`; None for an agent without one."""
    text = str(spec)
    if text == "explicit-lsd":
        return ExplicitLSDAgent().safe_level
    if text.startswith(EXPLICIT_LEARNED):
        from safeland.agents.explicit_learned import SAFE_LEVEL

        return SAFE_LEVEL
    return None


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

        if not text.removeprefix(EXPLICIT_LEARNED).strip():
            raise ValueError(
                f"agent {text!r} names no segmenter: explicit-learned:FILE.pt, FILE.pt a "
                "detector from safeland train-segmenter"
            )

        return ExplicitLearnedAgent.from_file(text.removeprefix(EXPLICIT_LEARNED), config)
    if text.endswith(".zip") or Path(text).is_file():
        from safeland.agents.sb3 import deployed_patience, load_sb3_agent

        policy = load_sb3_agent(text, algorithm=algorithm)
        patience = deployed_patience(text, policy.sha256)
        if patience is None:
            return policy
        if policy.continuous:
            from safeland.agents.model_file import ModelFileError
            from safeland.agents.sb3 import model_record_path

            raise ModelFileError(
                f"model record {str(model_record_path(text))!r}: deploy.patience applies to "
                f"lattice policies; {policy.name!r} acts in the continuous task"
            )
        return PatientAgent(policy, patience)
    raise ValueError(
        f"agent must be one of {sorted(AGENTS)}, explicit-learned:FILE.pt or the path of a "
        f"saved Stable-Baselines3 model (.zip), got {text!r}"
    )


def deployed_patience(spec: str | Path) -> int | None:
    """The bound the policy file ``spec`` of :func:`make_agent` is deployed with (its record's
    ``deploy.patience``, :func:`safeland.agents.sb3.deployed_patience`); None for any other
    agent."""
    text = str(spec)
    if text in AGENTS or text in CONTINUOUS_AGENTS or text.startswith(EXPLICIT_LEARNED):
        return None
    from safeland.agents.sb3 import deployed_patience as record_patience

    return record_patience(text) if Path(text).is_file() else None


def recorded_patience(spec: str | Path, patience: int | str | None) -> int | str | None:
    """The ``patience`` an evaluation of the agent ``spec`` under the setting ``patience``
    (:attr:`~safeland.config.EvaluationConfig.patience`) records in its summary: the setting,
    or for None the bound the agent is deployed with (:func:`deployed_patience`)."""
    return patience if patience is not None else deployed_patience(spec)


def with_patience(agent: Any, patience: int | str | None) -> Any:
    """``agent`` flown with its patience bounded at ``patience`` steps: itself for None; a
    copy with its own ``patience`` set for the explicit planners (whose rule also relaxes
    their safe level once committed); otherwise a :class:`PatientAgent` around it.
    :data:`~safeland.config.NO_PATIENCE` lifts every bound: the planners' own, and a
    :class:`PatientAgent`'s (a model's deployed bound), and leaves a continuous-task agent as
    it is. ValueError for a bound on a continuous-task agent."""
    if patience is None:
        return agent
    if patience == NO_PATIENCE:  # a continuous-task agent has no bound to lift
        if isinstance(agent, ExplicitLSDAgent) and not agent.continuous:
            planner = copy.copy(agent)
            planner.patience = None
            return planner
        return agent.agent if isinstance(agent, PatientAgent) else agent
    check_patience(patience)
    check_lattice(agent)
    if isinstance(agent, ExplicitLSDAgent):
        planner = copy.copy(agent)
        planner.patience = patience
        return planner
    if isinstance(agent, PatientAgent):  # one bound, not two
        return PatientAgent(agent.agent, patience)
    return PatientAgent(agent, patience)
