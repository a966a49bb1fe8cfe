"""Evaluate several agents on the same episodes and write one comparison table.

``DIR/<agent>/`` holds each agent's evaluation directory; ``DIR/comparison.{md,csv,json}``
the table. Every agent flies the same seeds, hence the same starts.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from safeland.config import EnvConfig, EvaluationConfig
from safeland.evaluation.results import prepare_output_dir, write_result, write_table
from safeland.evaluation.runner import EvaluationResult, evaluate

__all__ = ["compare", "COMPARISON_STEM", "agent_dir_names"]

COMPARISON_STEM = "comparison"
"""File stem of the comparison table in a compare directory."""


def agent_dir_names(names: Sequence[str]) -> list[str]:
    """Unique directory names for agents (``name``, ``name-2``, ... on repeats)."""
    seen: dict[str, int] = {}
    out = []
    for name in names:
        seen[name] = seen.get(name, 0) + 1
        out.append(name if seen[name] == 1 else f"{name}-{seen[name]}")
    return out


def compare(
    agents: Sequence[Any],
    out: str | Path,
    config: EnvConfig | None = None,
    evaluation: EvaluationConfig | None = None,
    *,
    overwrite: bool = False,
    progress: bool = True,
) -> tuple[list[EvaluationResult], list[Path]]:
    """Evaluate each agent on the same episodes; write each result and the comparison table.

    Returns the results and the table's paths. The output directory is checked before any
    episode runs and written only when every agent is done.
    """
    if not agents:
        raise ValueError("compare needs at least one agent")
    out = prepare_output_dir(out, overwrite)
    results = [evaluate(a, config, evaluation, progress=progress) for a in agents]
    out.mkdir(parents=True, exist_ok=True)
    for result, sub in zip(results, agent_dir_names([r.agent for r in results]), strict=True):
        write_result(result, out / sub, overwrite=True)
    paths = write_table([r.summary() for r in results], out, COMPARISON_STEM)
    return results, paths
