"""Result files of an evaluation directory, and reading them back.

``DIR/summary.json``    the summary (:meth:`EvaluationResult.summary`)
``DIR/summary.md``      the same as a one-row Markdown table
``DIR/episodes.csv``    one row per episode (:data:`EPISODE_FIELDS`)
``DIR/trajectories.npz`` every step of every episode (:data:`STEP_FIELDS`, ``offsets``) and
                        the episode columns (``episode/<field>``), exact
``DIR/config.json``     the environment and evaluation configuration and the backend's name

Figures are drawn from these files alone (:mod:`safeland.plots`).
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from safeland.config import EnvConfig, EvaluationConfig
from safeland.evaluation.runner import EPISODE_FIELDS, OUTCOMES, STEP_FIELDS, EvaluationResult

__all__ = [
    "RESULT_FILES",
    "prepare_output_dir",
    "write_result",
    "read_result",
    "read_summary",
    "markdown_table",
    "write_table",
]

RESULT_FILES = ("summary.json", "summary.md", "episodes.csv", "trajectories.npz", "config.json")
"""Files :func:`write_result` writes into an evaluation directory."""


def prepare_output_dir(out: str | Path, overwrite: bool = False) -> Path:
    """Check that ``out`` may be written: it must not exist or be empty, unless ``overwrite``.

    Raises FileExistsError naming the directory (nothing is touched). Call it before running
    episodes so that a long evaluation does not end in a refusal.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise FileExistsError(f"output path {str(out)!r} exists and is not a directory")
    if out.is_dir() and any(out.iterdir()) and not overwrite:
        raise FileExistsError(
            f"output directory {str(out)!r} already exists and is not empty; choose another "
            "--out or pass --overwrite to replace its results"
        )
    return out


def _json_ready(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    return value


def _write_text(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def write_result(result: EvaluationResult, out: str | Path, overwrite: bool = False) -> Path:
    """Write ``result``'s files into ``out`` (created); see the module docstring."""
    out = prepare_output_dir(out, overwrite)
    out.mkdir(parents=True, exist_ok=True)
    summary = result.summary()
    _write_text(out / "summary.json", json.dumps(_json_ready(summary), indent=2) + "\n")
    table = markdown_table([summary])
    if len(summary.get("families", {})) > 1:
        table += "\n" + family_table(summary)
    _write_text(out / "summary.md", table)
    config = {
        "env": result.config.to_dict(),
        "evaluation": vars(result.evaluation).copy(),
        "backend": result.backend,
    }
    _write_text(out / "config.json", json.dumps(config, indent=2) + "\n")
    with open(out / "episodes.csv.tmp", "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(EPISODE_FIELDS)
        columns = [result.episodes[f] for f in EPISODE_FIELDS]
        for row in zip(*columns, strict=True):
            writer.writerow([_csv_cell(v) for v in row])
    os.replace(out / "episodes.csv.tmp", out / "episodes.csv")
    arrays = {f: result.steps[f] for f in STEP_FIELDS}
    arrays["offsets"] = result.offsets
    arrays.update({f"episode/{f}": result.episodes[f] for f in EPISODE_FIELDS})
    with open(out / "trajectories.npz.tmp", "wb") as fh:
        np.savez_compressed(fh, **arrays)
    os.replace(out / "trajectories.npz.tmp", out / "trajectories.npz")
    return out


def _csv_cell(value: Any) -> Any:
    if isinstance(value, (float, np.floating)):
        return "" if np.isnan(value) else repr(float(value))
    if isinstance(value, np.generic):
        return value.item()
    return value


def read_summary(directory: str | Path) -> dict[str, Any]:
    """``DIR/summary.json``; FileNotFoundError names the file when it is missing."""
    path = Path(directory) / "summary.json"
    if not path.is_file():
        raise FileNotFoundError(
            f"{str(path)!r} not found: {str(directory)!r} is not an evaluation directory "
            "(run safeland evaluate first)"
        )
    return json.loads(path.read_text())


def read_result(directory: str | Path) -> EvaluationResult:
    """The :class:`EvaluationResult` an evaluation directory holds."""
    directory = Path(directory)
    summary = read_summary(directory)
    for name in ("config.json", "trajectories.npz"):
        if not (directory / name).is_file():
            raise FileNotFoundError(f"{str(directory / name)!r} not found (incomplete results)")
    config = json.loads((directory / "config.json").read_text())
    with np.load(directory / "trajectories.npz") as data:
        steps = {f: data[f] for f in STEP_FIELDS}
        offsets = data["offsets"]
        episodes = {f: data[f"episode/{f}"] for f in EPISODE_FIELDS}
    return EvaluationResult(
        agent=summary["agent"],
        config=EnvConfig.from_dict(config["env"]),
        evaluation=EvaluationConfig(**config["evaluation"]),
        episodes=episodes,
        steps=steps,
        offsets=offsets,
        backend=config.get("backend", "builtin"),
    )


_COLUMNS = (
    ("agent", "agent", "{}"),
    ("episodes", "episodes", "{}"),
    ("successes", "successes", "{}"),
    ("success_rate", "success rate", "{:.2f}"),
    ("ci95", "95 % CI (Wilson)", "[{:.2f}, {:.2f}]"),
    *((f"outcomes.{o}", o, "{}") for o in OUTCOMES[1:]),
    ("mean_steps", "mean steps", "{:.1f}"),
    ("mean_return", "mean return", "{:.1f}"),
)


def _cell(summary: dict[str, Any], key: str, fmt: str) -> str:
    value: Any = summary
    for part in key.split("."):
        value = value[part]
    return fmt.format(*value) if isinstance(value, list) else fmt.format(value)


def markdown_table(summaries: Sequence[dict[str, Any]]) -> str:
    """One Markdown row per summary: successes, rate, Wilson interval, outcomes, means."""
    head = "| " + " | ".join(title for _, title, _ in _COLUMNS) + " |"
    rule = "|" + "|".join("---" for _ in _COLUMNS) + "|"
    body = ["| " + " | ".join(_cell(s, k, f) for k, _, f in _COLUMNS) + " |" for s in summaries]
    return "\n".join([head, rule, *body]) + "\n"


def family_table(summary: dict[str, Any]) -> str:
    """One Markdown row per scene family of a summary: scenes, episodes, successes, rate and
    its Wilson 95 % interval."""
    rows = ["| family | scenes | episodes | successes | success rate | 95 % CI |",
            "|---|---|---|---|---|---|"]  # fmt: skip
    for fam, s in summary.get("families", {}).items():
        lo, hi = s["ci95"]
        rows.append(
            f"| {fam} | {s['scenes']} | {s['episodes']} | {s['successes']} | "
            f"{s['success_rate']:.2f} | [{lo:.2f}, {hi:.2f}] |"
        )
    return "\n".join(rows) + "\n"


def write_table(summaries: Sequence[dict[str, Any]], out: str | Path, stem: str) -> list[Path]:
    """``out/<stem>.md``, ``.csv`` and ``.json`` comparing ``summaries``; returns the paths."""
    out = Path(out)
    md, js, cs = out / f"{stem}.md", out / f"{stem}.json", out / f"{stem}.csv"
    _write_text(md, markdown_table(summaries))
    _write_text(js, json.dumps(_json_ready(list(summaries)), indent=2) + "\n")
    with open(cs, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["agent", "episodes", "successes", "success_rate", "ci95_low", "ci95_high"]
                        + list(OUTCOMES) + ["mean_steps", "mean_return"])  # fmt: skip
        for s in summaries:
            writer.writerow(
                [s["agent"], s["episodes"], s["successes"], s["success_rate"], *s["ci95"]]
                + [s["outcomes"][o] for o in OUTCOMES] + [s["mean_steps"], s["mean_return"]]
            )  # fmt: skip
    return [md, cs, js]
