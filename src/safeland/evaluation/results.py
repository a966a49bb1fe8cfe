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
import shutil
import tempfile
import zipfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from safeland.config import (
    MAX_RECORD_BYTES,
    ConfigError,
    EnvConfig,
    EvaluationConfig,
    from_mapping,
    is_safe_level,
    load_json,
    read_user_text,
)
from safeland.evaluation.runner import (
    CONTINUOUS_OUTCOMES,
    EPISODE_FIELDS,
    STEP_FIELDS,
    VELOCITY_FIELDS,
    EvaluationResult,
)

__all__ = [
    "RESULT_FILES",
    "COMPARISON_STEM",
    "prepare_output_dir",
    "staged_dir",
    "write_result",
    "write_result_files",
    "read_result",
    "evaluation_dirs",
    "read_summary",
    "recorded_summary",
    "read_comparison",
    "markdown_table",
    "write_table",
    "paired_cell",
]

PAIRED_CSV_FIELDS = (
    "paired_difference",
    "paired_ci95_low",
    "paired_ci95_high",
    "mcnemar_p",
    "paired_only_this",
    "paired_only_baseline",
)
"""``comparison.csv``'s columns of each agent's paired comparison with the first agent."""

RESULT_FILES = ("summary.json", "summary.md", "episodes.csv", "trajectories.npz", "config.json")
"""Files :func:`write_result` writes into an evaluation directory."""


COMPARISON_STEM = "comparison"
"""File stem of the comparison table in a compare directory (``.md``, ``.csv``, ``.json``)."""

_OWN_FILES = frozenset(RESULT_FILES) | {f"{COMPARISON_STEM}{s}" for s in (".md", ".csv", ".json")}
_FIGURES = "figures"


def foreign_entry(directory: Path) -> Path | None:
    """The first entry of ``directory`` that no evaluation or comparison writes (None if all
    are its own): result and table files, ``figures/`` of images, agents' result folders.
    Symbolic links are never its own."""
    for entry in sorted(directory.iterdir()):
        if entry.is_symlink():
            return entry
        if entry.is_file() and (entry.name in _OWN_FILES or entry.name.endswith(".tmp")):
            continue
        if entry.is_dir() and entry.name == _FIGURES:
            odd = [p for p in entry.iterdir() if p.is_symlink() or not p.is_file()
                   or p.suffix not in (".png", ".gif")]  # fmt: skip
            if odd:
                return odd[0]
            continue
        if entry.is_dir() and (entry / "summary.json").is_file():
            inner = foreign_entry(entry)
            if inner is None:
                continue
            return inner
        return entry
    return None


def prepare_output_dir(out: str | Path, overwrite: bool = False) -> Path:
    """Check that ``out`` may be written: it must not exist or be empty, or with ``overwrite``
    hold only what an evaluation or comparison writes (:func:`foreign_entry`), all of which
    the new results replace.

    Raises FileExistsError naming the directory or the foreign file (nothing is touched).
    Call it before running episodes so that a long evaluation does not end in a refusal.
    """
    out = Path(out)
    if out.is_symlink():
        raise FileExistsError(f"output path {str(out)!r} is a symbolic link; name a folder")
    if out.exists() and not out.is_dir():
        raise FileExistsError(f"output path {str(out)!r} exists and is not a directory")
    if out.is_dir() and any(out.iterdir()):
        if not overwrite:
            raise FileExistsError(
                f"output directory {str(out)!r} already exists and is not empty; choose another "
                "--out or pass --overwrite to replace its results"
            )
        foreign = foreign_entry(out)
        if foreign is not None:
            raise FileExistsError(
                f"--overwrite replaces only results safeland wrote, and {str(out)!r} holds "
                f"{str(foreign)!r}: choose another --out"
            )
    return out


@contextmanager
def staged_dir(out: str | Path) -> Iterator[Path]:
    """A new hidden sibling folder of ``out`` to write into; when the block ends without an
    error it takes ``out``'s place by a rename (the old ``out`` is renamed away first and
    removed after), so a kill never leaves ``out`` looking complete with missing files. On
    an error the sibling is removed and ``out`` is left as it was."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".partial", dir=out.parent))
    try:
        yield tmp
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o777 & ~mask)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if out.is_dir() and any(out.iterdir()):
        old = tmp.with_suffix(".old")
        os.rename(out, old)
    os.rename(tmp, out)  # onto a missing or empty folder: one step
    if old is not None:
        shutil.rmtree(old)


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
    """Write ``result``'s files into ``out`` (see the module docstring), staged in a sibling
    folder and renamed into place (:func:`staged_dir`); ``overwrite`` as
    :func:`prepare_output_dir` allows."""
    out = prepare_output_dir(out, overwrite)
    with staged_dir(out) as tmp:
        write_result_files(result, tmp)
    return out


def write_result_files(result: EvaluationResult, out: Path) -> None:
    """``result``'s files into the existing folder ``out``."""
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
    with open(out / "episodes.csv", "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(EPISODE_FIELDS)
        columns = [result.episodes[f] for f in EPISODE_FIELDS]
        for row in zip(*columns, strict=True):
            writer.writerow([_csv_cell(v) for v in row])
    arrays = {f: result.steps[f] for f in STEP_FIELDS + VELOCITY_FIELDS if f in result.steps}
    arrays["offsets"] = result.offsets
    arrays.update({f"episode/{f}": result.episodes[f] for f in EPISODE_FIELDS})
    with open(out / "trajectories.npz", "wb") as fh:
        np.savez_compressed(fh, **arrays)


def _csv_cell(value: Any) -> Any:
    if isinstance(value, (float, np.floating)):
        return "" if np.isnan(value) else repr(float(value))
    if isinstance(value, np.generic):
        return value.item()
    return value


def _read_json(path: Path) -> Any:
    try:
        return load_json(read_user_text(path, MAX_RECORD_BYTES, "result file", ValueError))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"result file {str(path)!r} is not JSON: {exc}") from None


def read_summary(directory: str | Path) -> dict[str, Any]:
    """``DIR/summary.json``; FileNotFoundError names the file when it is missing, ValueError
    when it is not a JSON object."""
    path = Path(directory) / "summary.json"
    if not path.is_file():
        raise FileNotFoundError(
            f"{str(path)!r} not found: {str(directory)!r} is not an evaluation directory "
            "(run safeland evaluate first)"
        )
    summary = _read_json(path)
    if not isinstance(summary, dict) or not isinstance(summary.get("agent"), str):
        raise ValueError(f"result file {str(path)!r} is not a summary (no agent name)")
    return summary


LEVEL_BEFORE_RECORDED = 0.5
"""The safe level every explicit planner flew at before summaries recorded it (``safe_level``):
a summary without the key is of a planner at 0.5."""


def recorded_summary(
    directory: str | Path,
    agent: str,
    scene: str,
    episodes: int,
    seed: int,
    deterministic: bool,
    patience: int | str | None = None,
    config: EnvConfig | None = None,
    safe_level: float | None = None,
) -> dict[str, Any] | None:
    """The summary an evaluation of ``agent`` recorded in ``directory``, to reuse instead of
    flying it again: None when there is none, or when ``agent``'s model file (a policy or a
    segmenter) is missing or is not the file it recorded (its ``model_sha256``; for a summary
    without one, a file newer than it: trained again since), or when ``safe_level`` (the
    level an explicit planner would fly at, its ``safe_level``; None for other agents) is not
    the level it recorded (a summary without one: :data:`LEVEL_BEFORE_RECORDED`). ConfigError
    when it was recorded for another scene set, episode count, seed, action mode or patience
    (the setting as the evaluation records it, a model's deployed bound for None:
    :func:`~safeland.agents.recorded_patience`), or, given ``config`` (the env config the
    evaluation would fly in, :func:`~safeland.evaluation.runner.flown_config`), in another
    env config: a resumed study must not mix evaluations."""
    from safeland.agents import agent_model_file, recorded_patience
    from safeland.agents.detector import file_sha256
    from safeland.config import ConfigError

    path = Path(directory) / "summary.json"
    if not path.is_file():
        return None
    model = agent_model_file(agent)
    if model is not None and not model.is_file():
        return None
    summary = read_summary(directory)
    if model is not None:
        sha256 = summary.get("model_sha256")
        if isinstance(sha256, str) and sha256 != file_sha256(model):
            return None
        if not isinstance(sha256, str) and model.stat().st_mtime > path.stat().st_mtime:
            return None
    if safe_level is not None:
        level = summary.get("safe_level", LEVEL_BEFORE_RECORDED)
        if not is_safe_level(level) or float(level) != float(safe_level):
            return None  # flown at another level: fly it again
    recorded = (summary.get("scene"), summary.get("episodes"), summary.get("seed"),
                summary.get("deterministic", True), summary.get("patience"))  # fmt: skip
    wanted = (scene, episodes, seed, deterministic, recorded_patience(agent, patience))
    if recorded != wanted:
        raise ConfigError(
            f"{str(path)!r} records scene, episodes, seed, deterministic, patience = "
            f"{recorded}, not {wanted}; choose another --out"
        )
    if config is not None:
        if not (Path(directory) / "config.json").is_file():
            return None  # an incomplete record: fly it again
        flown = _read_json(Path(directory) / "config.json")
        env = flown.get("env") if isinstance(flown, dict) else None
        try:  # a field added since the record was written reads as its default
            env = EnvConfig.from_dict(env).to_dict()
        except (ConfigError, TypeError, ValueError):
            env = env if isinstance(env, dict) else {}
        changed = _changed_fields(_as_json(env), _as_json(config.to_dict()))
        if changed:
            raise ConfigError(
                f"{str(path)!r} was flown in another env config ({'; '.join(changed[:4])}"
                f"{'; ...' if len(changed) > 4 else ''}); choose another --out"
            )
    return summary


def _as_json(value: Any) -> Any:
    """``value`` as JSON reads it back (tuples as lists)."""
    return json.loads(json.dumps(value))


def _changed_fields(recorded: dict[str, Any], wanted: dict[str, Any], prefix: str = "") -> list:
    """``"section.field = recorded, not wanted"`` for each field of the nested mappings that
    differs (a field missing on one side counts as changed)."""
    out = []
    for key in sorted(set(recorded) | set(wanted), key=str):
        a, b = recorded.get(key), wanted.get(key)
        name = f"{prefix}{key}"
        if isinstance(a, dict) and isinstance(b, dict):
            out += _changed_fields(a, b, name + ".")
        elif a != b:
            out.append(f"{name} = {a!r}, not {b!r}")
    return out


def _is_tally(summary: Any) -> bool:
    """Whether ``summary`` has the agent name, counts and interval a comparison draws."""
    if not isinstance(summary, dict):
        return False
    counts, ci = [summary.get("successes"), summary.get("episodes")], summary.get("ci95")
    return (
        isinstance(summary.get("agent"), str)
        and all(isinstance(c, int) and not isinstance(c, bool) and c >= 0 for c in counts)
        and isinstance(ci, list) and len(ci) == 2
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in ci)
    )  # fmt: skip


def read_comparison(path: str | Path) -> list[dict[str, Any]]:
    """The summaries of a comparison table (``DIR/comparison.json``, as :func:`write_table`
    writes it); ValueError naming the file when it is not JSON, over
    :data:`~safeland.config.MAX_RECORD_BYTES`, or not a non-empty list of summaries each with
    its agent name, successes, episodes and ci95."""
    path = Path(path)
    table = _read_json(path)
    if not (isinstance(table, list) and table and all(_is_tally(s) for s in table)):
        raise ValueError(
            f"result file {str(path)!r} is not a comparison (a non-empty list of summaries, "
            "each with agent, successes, episodes and ci95 [low, high])"
        )
    return table


def _read_trajectories(path: Path) -> tuple[dict, np.ndarray, dict]:
    """``(steps, offsets, episodes)`` of a ``trajectories.npz`` (never unpickled), checked
    to be consistent; ValueError names the file."""
    try:
        with np.load(path, allow_pickle=False) as data:
            steps = {f: np.asarray(data[f]) for f in STEP_FIELDS}
            steps.update({f: np.asarray(data[f]) for f in VELOCITY_FIELDS if f in data.files})
            offsets = np.asarray(data["offsets"])
            episodes = {f: np.asarray(data[f"episode/{f}"]) for f in EPISODE_FIELDS}
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        raise ValueError(
            f"result file {str(path)!r} is truncated or not safeland trajectories: "
            f"{type(exc).__name__}: {' '.join(str(exc).split())[:200]}"
        ) from None
    rows = {len(v) for v in steps.values()}
    ok = (
        offsets.ndim == 1 and offsets.dtype.kind in "iu" and len(offsets) >= 1
        and offsets[0] == 0 and bool(np.all(np.diff(offsets) >= 0))
        and len(rows) == 1 and offsets[-1] == rows.pop()
        and all(len(v) == len(offsets) - 1 for v in episodes.values())
    )  # fmt: skip
    if not ok:
        raise ValueError(f"result file {str(path)!r}: offsets, steps and episodes disagree")
    return steps, offsets, episodes


def evaluation_dirs(root: str | Path) -> list[Path]:
    """``root`` when it is an evaluation directory (it holds ``summary.json``), else its
    sub-folders that are (one level down, sorted by name), as a folder of one evaluation per
    family is; raises :class:`FileNotFoundError` when there is none."""
    root = Path(root)
    if (root / "summary.json").is_file():
        return [root]
    found = sorted(p.parent for p in root.glob("*/summary.json"))
    if not found:
        raise FileNotFoundError(
            f"{str(root)!r} holds no evaluation (no summary.json in it or one folder down)"
        )
    return found


def read_result(directory: str | Path) -> EvaluationResult:
    """The :class:`EvaluationResult` an evaluation directory holds; a missing, truncated or
    inconsistent file raises an error naming it."""
    directory = Path(directory)
    summary = read_summary(directory)
    for name in ("config.json", "trajectories.npz"):
        if not (directory / name).is_file():
            raise FileNotFoundError(f"{str(directory / name)!r} not found (incomplete results)")
    path = directory / "config.json"
    config = _read_json(path)
    try:
        if not isinstance(config, dict):
            raise ConfigError("must map env and evaluation to their configs")
        env = EnvConfig.from_dict(config.get("env"))
        evaluation = from_mapping(EvaluationConfig, config.get("evaluation"))
        backend = config.get("backend", "builtin")
        if not isinstance(backend, str):
            raise ConfigError(f"backend must be a backend's name, got {backend!r}")
    except ConfigError as exc:
        raise ConfigError(f"result file {str(path)!r}: {exc}") from None
    level = summary.get("safe_level")
    if level is not None and not is_safe_level(level):
        raise ConfigError(
            f"result file {str(directory / 'summary.json')!r}: safe_level must be null or a "
            f"number in (0, 1], got {level!r}"
        )
    steps, offsets, episodes = _read_trajectories(directory / "trajectories.npz")
    return EvaluationResult(
        agent=summary["agent"],
        config=env,
        evaluation=evaluation,
        episodes=episodes,
        steps=steps,
        offsets=offsets,
        backend=backend,
        model_sha256=summary.get("model_sha256"),
        safe_level=None if level is None else float(level),
    )


def _outcomes_of(summaries: Sequence[dict[str, Any]]) -> tuple[str, ...]:
    """The outcomes (:data:`~safeland.evaluation.runner.CONTINUOUS_OUTCOMES`) any of
    ``summaries`` counts (a lattice summary has no ``crash``)."""
    return tuple(o for o in CONTINUOUS_OUTCOMES if any(o in s["outcomes"] for s in summaries))


def _columns(summaries: Sequence[dict[str, Any]]) -> tuple[tuple[str, str, str], ...]:
    return (
        ("agent", "agent", "{}"),
        ("episodes", "episodes", "{}"),
        ("successes", "successes", "{}"),
        ("success_rate", "success rate", "{:.2f}"),
        ("ci95", "95 % CI (Wilson)", "[{:.2f}, {:.2f}]"),
        *((f"outcomes.{o}", o, "{}") for o in _outcomes_of(summaries)[1:]),
        ("mean_steps", "mean steps", "{:.1f}"),
        ("mean_return", "mean return", "{:.1f}"),
        *(_paired_column(summaries)),
    )


def _paired_column(summaries: Sequence[dict[str, Any]]) -> tuple[tuple[str, str, str], ...]:
    against = next((s["paired"]["against"] for s in summaries if "paired" in s), None)
    if against is None:
        return ()
    return (("paired", f"vs {against}, same episodes: difference [95 % CI], McNemar p", ""),)


def _p_value(p: float) -> str:
    return f"{p:.3f}" if p >= 0.001 else f"{p:.1e}"


def paired_cell(paired: dict[str, Any] | None) -> str:
    """One line of a paired comparison
    (:func:`~safeland.evaluation.compare.paired_comparison`): the difference in points, its
    95 % interval, McNemar's p and the episodes only one side landed; ``-`` for None."""
    if paired is None:
        return "-"
    lo, hi = paired["ci95"]
    return (
        f"{100 * paired['difference']:+.1f} points [{100 * lo:+.1f}, {100 * hi:+.1f}], "
        f"p {_p_value(paired['mcnemar_p'])} ({paired['only_this']} won only here, "
        f"{paired['only_baseline']} only there)"
    )


def _cell(summary: dict[str, Any], key: str, fmt: str) -> str:
    if key == "paired":
        return paired_cell(summary.get("paired"))
    value: Any = summary
    for part in key.split("."):
        value = value.get(part, 0) if key.startswith("outcomes.") else value[part]
    return fmt.format(*value) if isinstance(value, list) else fmt.format(value)


def markdown_table(summaries: Sequence[dict[str, Any]]) -> str:
    """One Markdown row per summary: successes, rate, Wilson interval, outcomes, means."""
    columns = _columns(summaries)
    head = "| " + " | ".join(title for _, title, _ in columns) + " |"
    rule = "|" + "|".join("---" for _ in columns) + "|"
    body = ["| " + " | ".join(_cell(s, k, f) for k, _, f in columns) + " |" for s in summaries]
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
        outcomes = _outcomes_of(summaries)
        paired = PAIRED_CSV_FIELDS if any("paired" in s for s in summaries) else ()
        writer.writerow(["agent", "episodes", "successes", "success_rate", "ci95_low", "ci95_high"]
                        + list(outcomes) + ["mean_steps", "mean_return", *paired])  # fmt: skip
        for s in summaries:
            p = s.get("paired")
            pair = (
                [p["difference"], *p["ci95"], p["mcnemar_p"], p["only_this"], p["only_baseline"]]
                if p is not None else [""] * len(paired)
            )  # fmt: skip
            writer.writerow(
                [s["agent"], s["episodes"], s["successes"], s["success_rate"], *s["ci95"]]
                + [s["outcomes"].get(o, 0) for o in outcomes]
                + [s["mean_steps"], s["mean_return"]] + pair
            )  # fmt: skip
    return [md, cs, js]
