"""Agents behind one interface, SB3's ``predict``: the thesis's baselines, the explicit
landing-site detector, and trained Stable-Baselines3 policies."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from safeland.agents.base import Agent
from safeland.agents.baselines import (
    NON_CLIMBING_ACTIONS,
    JustLandAgent,
    RandomAgent,
    RandomDownAgent,
)
from safeland.agents.explicit_lsd import ExplicitLSDAgent
from safeland.config import EnvConfig

__all__ = [
    "AGENTS",
    "Agent",
    "ExplicitLSDAgent",
    "JustLandAgent",
    "NON_CLIMBING_ACTIONS",
    "RandomAgent",
    "RandomDownAgent",
    "make_agent",
]

AGENTS: dict[str, type[Agent]] = {
    "random": RandomAgent,
    "random-down": RandomDownAgent,
    "just-land": JustLandAgent,
    "explicit-lsd": ExplicitLSDAgent,
}
"""The built-in agents by name."""


def make_agent(
    spec: str | Path, config: EnvConfig | None = None, algorithm: str | None = None
) -> Any:
    """The agent ``spec`` names: a key of :data:`AGENTS`, the path of a saved SB3 ``.zip``,
    or ``explicit-learned:FILE.pt`` (the explicit-lsd planner on the segmenter ``FILE.pt``).

    Raises ValueError naming the allowed names, FileNotFoundError for a missing model file.
    """
    config = config or EnvConfig()
    text = str(spec)
    if text in AGENTS:
        return AGENTS[text].from_config(config)
    if text.startswith("explicit-learned:"):
        from safeland.agents.explicit_learned import ExplicitLearnedAgent

        return ExplicitLearnedAgent.from_file(text.partition(":")[2], config)
    if text.endswith(".zip") or Path(text).is_file():
        from safeland.agents.sb3 import load_sb3_agent

        return load_sb3_agent(text, algorithm=algorithm)
    raise ValueError(
        f"agent must be one of {sorted(AGENTS)}, explicit-learned:FILE.pt or the path of a "
        f"saved Stable-Baselines3 model (.zip), got {text!r}"
    )
