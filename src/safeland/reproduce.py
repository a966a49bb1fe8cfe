"""``safeland reproduce``: thesis chapter 5 again: train the four reward configurations, evaluate
them and the baselines on the same episodes, and write a Markdown report.

``DIR/incentives.md``     returns of scripted policies under every reward preset
``DIR/runs/<reward>-seed<S>/``   one training run per configuration and seed (resumable)
``DIR/evaluation/``       one evaluation directory per agent, ``comparison.*`` and figures
``DIR/report.md``         the report: success table with Wilson intervals, the incentive
                          table, the figures, and the thesis's four findings checked

A rerun into the same ``DIR`` reuses finished runs and resumes interrupted ones.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from safeland.config import EnvConfig, EvaluationConfig

__all__ = ["THESIS_REWARDS", "BASELINES", "reproduce", "findings"]

THESIS_REWARDS = (
    "fov-height-100-100",
    "fov-height-100-300",
    "fov-height-step",
    "early-termination",
)
"""The reward configurations of thesis ch. 5, in the thesis's order."""
BASELINES = ("random", "random-down", "just-land", "explicit-lsd")
"""Baseline agents evaluated beside the trained ones."""


@dataclass(frozen=True)
class Finding:
    """One of the thesis's findings (SPEC table, last column) against this reproduction."""

    reward: str
    thesis: str
    check: str
    agrees: bool
    measured: str


def _pooled(summaries: list[dict]) -> tuple[int, int]:
    return sum(s["successes"] for s in summaries), sum(s["episodes"] for s in summaries)


def _rate(summaries: list[dict], outcome: str) -> float:
    n = sum(s["episodes"] for s in summaries)
    return sum(s["outcomes"].get(outcome, 0) for s in summaries) / n


def findings(trained: dict[str, list[dict]], baselines: dict[str, dict]) -> list[Finding]:
    """Check the four findings of the SPEC table on evaluation summaries.

    ``trained[reward]`` holds the summaries of that configuration's seeds, ``baselines[name]``
    each baseline's summary. Each check is a comparison of measured rates, stated in words.
    """
    col = {r: _rate(trained[r], "collision") for r in trained}
    succ = {r: _pooled(trained[r])[0] / _pooled(trained[r])[1] for r in trained}
    touch = {r: _rate(trained[r], "success") + _rate(trained[r], "unsafe-landing") for r in trained}
    rnd = baselines["random"]["success_rate"]
    rnd_down = baselines["random-down"]["success_rate"]
    a, b = "fov-height-100-100", "fov-height-100-300"
    out = [
        Finding(
            a,
            "flat reward surface, drifts in a plane, hits walls",
            f"collision rate of {a} above that of {b}",
            col[a] > col[b],
            f"collisions {col[a]:.0%} vs {col[b]:.0%}; touchdowns {touch[a]:.0%}",
        ),
        Finding(
            b,
            "descends, fewer collisions",
            f"more touchdowns and fewer collisions than {a}",
            touch[b] > touch[a] and col[b] < col[a],
            f"touchdowns {touch[b]:.0%} vs {touch[a]:.0%}; collisions {col[b]:.0%} vs {col[a]:.0%}",
        ),
        Finding(
            "fov-height-step",
            "random-walk-like, no upward reward slope",
            "success rate no better than the Random agent's",
            succ["fov-height-step"] <= rnd,
            f"success {succ['fov-height-step']:.0%} vs Random {rnd:.0%}; early stops in "
            f"training end most episodes (see the incentive table)",
        ),
        Finding(
            "early-termination",
            "best policy, beats every random agent",
            "highest success of the four and above Random and RandomDown",
            succ["early-termination"] == max(succ.values())
            and succ["early-termination"] > max(rnd, rnd_down),
            f"success {succ['early-termination']:.0%}; others "
            + ", ".join(f"{r} {succ[r]:.0%}" for r in trained if r != "early-termination")
            + f"; Random {rnd:.0%}, RandomDown {rnd_down:.0%}",
        ),
    ]
    return out


def reproduce(
    out: str | Path,
    *,
    budget: int | None = None,
    seeds: int = 3,
    preset: str = "thesis",
    episodes: int = 50,
    evaluation_seed: int = 0,
    incentive_starts: int = 50,
    mobilenet_weights: str | None = None,
    progress: bool = True,
) -> Path:
    """Run the reproduction into ``out`` and return the report's path (see module docstring)."""
    from safeland.agents import make_agent
    from safeland.evaluation.results import write_result, write_table
    from safeland.evaluation.runner import evaluate
    from safeland.evaluation.stats import wilson_interval
    from safeland.plots.directory import plot_directory
    from safeland.train.incentives import format_incentive_table, incentive_table
    from safeland.train.presets import train_preset
    from safeland.train.run import train

    if seeds < 1:
        raise ValueError(f"--seeds must be >= 1, got {seeds}")
    tp = train_preset(preset)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    rows = incentive_table(n_starts=incentive_starts)
    incentives = format_incentive_table(rows)
    (out / "incentives.md").write_text(incentives + "\n")

    ev = EvaluationConfig(episodes=episodes, seed=evaluation_seed, num_envs=min(episodes, 50))
    eval_dir = out / "evaluation"
    eval_dir.mkdir(exist_ok=True)
    trained: dict[str, list[dict]] = {}
    train_times: dict[str, list[float]] = {}
    for reward in THESIS_REWARDS:
        for s in range(seeds):
            name = f"{reward}-seed{s}"
            run_dir = out / "runs" / name
            if not (run_dir / "model.zip").is_file():
                resume = (run_dir / "checkpoint.zip").is_file()
                train(
                    tp,
                    run_dir,
                    reward=reward,
                    seed=s,
                    total_steps=budget,
                    resume=resume,
                    mobilenet_weights=mobilenet_weights,
                    progress=progress,
                )
            record = json.loads((run_dir / "run.json").read_text())
            train_times.setdefault(reward, []).append(record["finished"]["wall_s"])
            agent = make_agent(run_dir / "model.zip")
            result = evaluate(
                agent, EnvConfig().replace(reward=reward), ev, name=name, progress=progress
            )
            write_result(result, eval_dir / name, overwrite=True)
            trained.setdefault(reward, []).append(result.summary())
    base: dict[str, dict] = {}
    for name in BASELINES:
        result = evaluate(make_agent(name), EnvConfig(), ev, name=name, progress=progress)
        write_result(result, eval_dir / name, overwrite=True)
        base[name] = result.summary()
    summaries = [s for r in THESIS_REWARDS for s in trained[r]] + list(base.values())
    write_table(summaries, eval_dir, "comparison")
    plot_directory(eval_dir, video=False)

    lines = [
        "# Reproduction of thesis chapter 5",
        "",
        f"Training preset `{preset}`, budget {budget or tp.total_steps:,} env steps, {seeds} "
        f"training seed(s) per configuration; every agent evaluated on the same {episodes} "
        f"episodes (evaluation seed {evaluation_seed}, no early termination). "
        f"Total time {time.perf_counter() - started:,.0f} s.",
        "",
        "## Success rates",
        "",
        "| configuration | per seed: successes / episodes | pooled success [Wilson 95 %] "
        "| collisions | unsafe landings | timeouts | training time per seed |",
        "|---|---|---|---:|---:|---:|---:|",
    ]
    for reward in THESIS_REWARDS:
        ss = trained[reward]
        k, n = _pooled(ss)
        lo, hi = wilson_interval(k, n)
        per_seed = ", ".join(f"{s['successes']}/{s['episodes']}" for s in ss)
        lines.append(
            f"| {reward} | {per_seed} | "
            f"{k / n:.0%} [{lo:.0%}, {hi:.0%}] | {_rate(ss, 'collision'):.0%} | "
            f"{_rate(ss, 'unsafe-landing'):.0%} | {_rate(ss, 'timeout'):.0%} | "
            f"{np.mean(train_times[reward]):,.0f} s |"
        )
    for name, s in base.items():
        lines.append(
            f"| {name} (baseline) | {s['successes']}/{s['episodes']} | {s['success_rate']:.0%} "
            f"[{s['ci95'][0]:.0%}, {s['ci95'][1]:.0%}] | {_rate([s], 'collision'):.0%} | "
            f"{_rate([s], 'unsafe-landing'):.0%} | {_rate([s], 'timeout'):.0%} | - |"
        )
    lines += [
        "",
        "## The thesis's findings",
        "",
        "| configuration | thesis | check | agrees | measured |",
        "|---|---|---|---|---|",
    ]
    for f in findings(trained, base):
        agrees = "yes" if f.agrees else "no"
        lines.append(f"| {f.reward} | {f.thesis} | {f.check} | {agrees} | {f.measured} |")
    lines += [
        "",
        "## What each reward pays for",
        "",
        f"Returns of scripted policies from {incentive_starts} fixed starts, in each preset's "
        "training conditions (early termination where the thesis trained with it). PPO "
        "maximises the discounted return, so the best row of each preset is what it learns "
        "towards.",
        "",
        incentives,
        "",
        "## Figures",
        "",
        "![success of all agents](evaluation/figures/success.png)",
        "",
    ]
    for reward in THESIS_REWARDS:
        d = f"evaluation/{reward}-seed0/figures"
        lines += [
            f"### {reward}",
            "",
            f"![reward surface and trajectory]({d}/reward_surface.png)",
            f"![reward per step, ten episodes]({d}/reward_per_step.png)",
            "",
        ]
    report = out / "report.md"
    report.write_text("\n".join(lines) + "\n")
    return report
