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

import numpy as np

from safeland.config import EnvConfig, EvaluationConfig
from safeland.evaluation.results import (
    COMPARISON_STEM,
    prepare_output_dir,
    staged_dir,
    write_result_files,
    write_table,
)
from safeland.evaluation.runner import EvaluationResult, evaluate
from safeland.evaluation.stats import mcnemar_exact_p, paired_difference_interval

__all__ = ["compare", "COMPARISON_STEM", "agent_labels", "paired_comparison"]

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


def _paired_key(result: EvaluationResult) -> list[tuple[str, int]]:
    return [
        (str(scene), int(seed))
        for scene, seed in zip(result.episodes["scene"], result.episodes["seed"], strict=True)
    ]


def paired_comparison(
    pairs: Sequence[tuple[EvaluationResult, EvaluationResult]],
) -> dict[str, Any]:
    """Each ``(this, baseline)`` of ``pairs`` compared episode by episode, pooled.

    The two of a pair must hold the same episodes (the same scene and episode seed in the
    same order; :func:`compare` flies them so); several pairs pool their episodes, as when
    one family at a time was evaluated, or three training seeds against their baselines.
    Returns the baseline's name (``against``, the first pair's), the 2 x 2 table (``both``,
    ``only_this``, ``only_baseline``, ``neither`` succeeded), the difference of the success
    rates with its paired 95 % interval
    (:func:`~safeland.evaluation.stats.paired_difference_interval`) and the exact McNemar
    p-value (:func:`~safeland.evaluation.stats.mcnemar_exact_p`): on the same starts this
    is narrower than two Wilson intervals side by side.
    """
    if not pairs:
        raise ValueError("a paired comparison needs at least one (this, baseline) pair")
    this_won, base_won = [], []
    for this, base in pairs:
        if _paired_key(this) != _paired_key(base):
            raise ValueError(
                f"{this.agent!r} and {base.agent!r} did not fly the same episodes (scene and "
                f"episode seed in order); pair only results of the same --seed and scenes"
            )
        this_won.append(this.episodes["outcome"] == "success")
        base_won.append(base.episodes["outcome"] == "success")
    a, b = np.concatenate(this_won), np.concatenate(base_won)
    table = {
        "both": int(np.sum(a & b)),
        "only_this": int(np.sum(a & ~b)),
        "only_baseline": int(np.sum(~a & b)),
        "neither": int(np.sum(~a & ~b)),
    }
    d, lo, hi = paired_difference_interval(
        table["both"], table["only_this"], table["only_baseline"], table["neither"]
    )
    return {
        "against": pairs[0][1].agent,
        "episodes": int(a.size),
        **table,
        "difference": d,
        "ci95": [lo, hi],
        "mcnemar_p": mcnemar_exact_p(table["only_this"], table["only_baseline"]),
    }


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

    Returns the results and the table's paths. Each agent after the first also gets its
    paired comparison with the first (:func:`paired_comparison`), as the table's last column
    and as ``paired`` in its ``comparison.json`` entry. The output directory is checked
    before any episode runs and written only when every agent is done.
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
        summaries = [r.summary() for r in results]
        for summary, result in zip(summaries[1:], results[1:], strict=True):
            summary["paired"] = paired_comparison([(result, results[0])])
        paths = write_table(summaries, tmp, COMPARISON_STEM)
    return results, [out / p.name for p in paths]
