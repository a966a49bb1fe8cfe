"""Evaluate several agents on the same episodes and write one comparison table.

``DIR/<label>/`` holds each agent's evaluation directory (:func:`agent_labels`);
``DIR/comparison.{md,csv,json}`` the table. Every agent flies the same seeds, hence the same starts.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from safeland.config import EnvConfig, EvaluationConfig
from safeland.evaluation.results import (
    COMPARISON_STEM,
    prepare_output_dir,
    staged_dir,
    write_result_files,
    write_table,
)
from safeland.evaluation.runner import EvaluationResult, evaluate

__all__ = ["compare", "COMPARISON_STEM", "agent_labels"]

_LABEL_CHARACTER = re.compile(r"[^A-Za-z0-9._-]")
_RESERVED = ("figures", COMPARISON_STEM)


def agent_labels(names: Sequence[str]) -> list[str]:
    """A unique, folder-safe label per agent name: each character other than a letter, digit,
    ``.``, ``_`` or ``-`` becomes ``-``, leading dots and dashes go (never ``.``, ``..``, a
    path separator or a hidden folder), an empty label is ``agent``, and a label already
    taken (ignoring case, or a name the comparison folder uses itself) gets ``-2``, ``-3``,
    ... The labels name the agents' result folders and their rows in the table."""
    taken = {r.lower() for r in _RESERVED}
    out = []
    for name in names:
        base = _LABEL_CHARACTER.sub("-", str(name)).lstrip(".-")[:64] or "agent"
        label, k = base, 1
        while label.lower() in taken:
            k += 1
            label = f"{base}-{k}"
        taken.add(label.lower())
        out.append(label)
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
    labels = agent_labels([r.agent for r in results])
    results = [
        dataclasses.replace(r, agent=label) for r, label in zip(results, labels, strict=True)
    ]
    with staged_dir(out) as tmp:
        for result in results:
            (tmp / result.agent).mkdir()
            write_result_files(result, tmp / result.agent)
        paths = write_table([r.summary() for r in results], tmp, COMPARISON_STEM)
    return results, [out / p.name for p in paths]
