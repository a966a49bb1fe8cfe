"""The Markdown report of ``safeland reproduce``: encoder and protocol first, then success
tables with Wilson intervals per arm and action mode, the baselines, the thesis's four findings
judged at 95 %, the incentive table and the figures."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from safeland.evaluation.stats import wilson_interval
from safeland.train.findings import THESIS_REWARDS, Finding, pooled

Study = ArmResult = Any  # safeland.train.reproduce's, which imports this module

__all__ = ["write_report", "encoder_statement"]

_OUTCOME_COLUMNS = ("collision", "unsafe-landing", "timeout", "early-stop")


def encoder_statement(study: Study) -> str:
    """The report's first line: which image encoder ran, and whether it is the thesis's."""
    if study.encoder == "mobilenet-v2":
        return (
            f"Encoder: frozen ImageNet MobileNetV2 ({study.encoder_note}), as the thesis's "
            "code (`interaction.py` HeightFeatures)."
        )
    cam = study.env_config("early-termination").camera
    return (
        f"**Encoder: a trainable CNN on {cam.width} x {cam.height} images, not the thesis's "
        f"frozen MobileNetV2 on 320 x 240 frames ({study.encoder_note}). This result is not "
        "the thesis's method.**"
    )


def _penalty(magnitude: float) -> str:
    return f"-{magnitude:g}" if magnitude else "0"


def _protocol_lines(study: Study) -> list[str]:
    cfg, tp, p = study.env_config("early-termination"), study.preset, study.protocol
    m, t, r = cfg.motion, cfg.task, cfg.reward
    acts = ", ".join(f"{k}: {v}" for k, v in p.actor_activation) or "none"
    ceiling = "none" if m.ceiling is None else f"{m.ceiling:g} m"
    rows = [
        ("test actions", " and ".join(p.test_actions) + f" ({p.test_actions[0]}: the protocol's)"),
        ("early termination at test", "kept where trained with it, baselines with it on"
         if p.test_early_termination else "off for every agent"),
        ("early-stop penalty", _penalty(r.early_stop_penalty)),
        ("time limit", f"{t.max_steps} steps, penalty {_penalty(r.timeout_penalty)}, "
         + ("bootstrapped" if tp.bootstrap_time_limit else "an episode end (no bootstrap)")),
        ("moves", f"{m.action_frame} frame"),
        ("ceiling", f"{ceiling}; collision: a move ending > {m.collision_tolerance:g} m from "
         f"its target; a blocked move: {m.wall_contact}; start probe {m.reset_probe or 'none'}"),
        ("a move that collides and touches down", "a touchdown (an unsafe one pays the "
         "collision penalty too)" if t.touchdown_over_collision else "a collision"),
        ("observation", f"{cfg.camera.width} x {cfg.camera.height} image, encoder "
         f"{study.encoder}, altitude as {tp.altitude_input}"),
        ("networks", f"actor {list(tp.pi_layers)} {tp.activation}, critic {list(tp.vf_layers)} "
         f"{tp.critic_activation or tp.activation}, init {tp.init}"),
        ("loss", f"entropy {tp.ent_coef:g}, grad clip {tp.max_grad_norm:g}, advantage "
         f"normalisation {'on' if tp.normalize_advantage else 'off'}, thesis quirks "
         f"{'on' if tp.thesis_quirks else 'off'}"),
        ("actor activation per configuration", acts),
    ]  # fmt: skip
    lines = [f"## Protocol `{p.name}` (training preset `{tp.name}`)", "", "| | |", "|---|---|"]
    return lines + [f"| {a} | {b} |" for a, b in rows] + [""]


def _success_lines(study: Study, result: ArmResult, mode: str) -> list[str]:
    arm = result.arm
    lines = [
        f"### {arm.name} arm: {arm.budget:,} steps, {arm.seeds} seed(s), {arm.num_envs} "
        f"env(s); {mode} test actions",
        "",
        "| configuration | per seed: successes / episodes | pooled success [Wilson 95 %] | "
        + " | ".join(_OUTCOME_COLUMNS)
        + " | top action's share of steps, per seed | training time per run |",
        "|---|---|---|" + "---:|" * (len(_OUTCOME_COLUMNS) + 2),
    ]
    for reward in THESIS_REWARDS:
        ss = result.trained[mode][reward]
        k, n = pooled(ss)
        lo, hi = wilson_interval(k, n)
        rates = " | ".join(f"{pooled(ss, o)[0] / n:.0%}" for o in _OUTCOME_COLUMNS)
        per_seed = ", ".join(f"{s['successes']}/{s['episodes']}" for s in ss)
        top = ", ".join(f"{s['top_action_share']:.0%}" for s in ss)
        lines.append(
            f"| {reward} | {per_seed} | {k / n:.0%} [{lo:.0%}, {hi:.0%}] | {rates} | {top} | "
            f"{np.mean(result.train_s[reward]):,.0f} s |"
        )
    return lines + [
        "",
        "(A top action's share of 100 % is a policy collapsed onto one action: its sampled "
        "and greedy tests fly alike.)",
        "",
    ]


def _baseline_lines(baselines: dict[str, dict]) -> list[str]:
    lines = [
        "| baseline | successes / episodes | success [Wilson 95 %] | "
        + " | ".join(_OUTCOME_COLUMNS)
        + " |",
        "|---|---|---|" + "---:|" * len(_OUTCOME_COLUMNS),
    ]
    for name, s in baselines.items():
        n = s["episodes"]
        rates = " | ".join(f"{s['outcomes'].get(o, 0) / n:.0%}" for o in _OUTCOME_COLUMNS)
        lines.append(
            f"| {name} | {s['successes']}/{n} | {s['success_rate']:.0%} "
            f"[{s['ci95'][0]:.0%}, {s['ci95'][1]:.0%}] | {rates} |"
        )
    return lines + [""]


def _findings_lines(arm: str, modes: tuple[str, ...], verdicts: dict) -> list[str]:
    header = "| configuration | thesis | check | " + " | ".join(modes) + " |"
    lines = [f"### {arm} arm", "", header, "|---|---|---|" + "---|" * len(modes)]
    per_mode: list[list[Finding]] = [verdicts[(arm, m)] for m in modes]
    for row in zip(*per_mode, strict=True):
        f = row[0]
        cells = " | ".join(f"**{x.verdict}**: {x.measured}" for x in row)
        lines.append(f"| {f.reward} | {f.thesis} | {f.check} | {cells} |")
    return lines + [""]


def _figure_lines(study: Study) -> list[str]:
    mode = study.protocol.test_actions[0]
    lines = ["## Figures", "", "![success of all agents](evaluation/figures/success.png)", ""]
    for reward in THESIS_REWARDS:
        d = f"evaluation/{study.arms[0].run_name(reward, 0)}-{mode}/figures"
        lines += [
            f"### {reward} (seed 0, {mode} actions)",
            "",
            f"![reward surface and trajectory]({d}/reward_surface.png)",
            f"![reward per step, ten episodes]({d}/reward_per_step.png)",
            "",
        ]
    return lines


def _jobs_phrase(study: Study) -> str:
    """How many training runs went at once (a run's result does not depend on it)."""
    if study.jobs > 1:
        return f"up to {study.jobs} training runs at once, each in its own process"
    return "training runs one after the other"


def write_report(
    study: Study,
    arms: list[ArmResult],
    baselines: dict[str, dict],
    verdicts: dict[tuple[str, str], list[Finding]],
    incentives: str,
    elapsed_s: float,
) -> Path:
    """Write ``DIR/report.md`` and return its path."""
    modes = study.protocol.test_actions
    arm_times = ", ".join(f"{a.arm.name} arm {a.wall_s / 60:,.1f} min" for a in arms)
    lines = [
        "# Reproduction of thesis chapter 5",
        "",
        encoder_statement(study),
        "",
        f"Protocol `{study.protocol.name}`. Every agent evaluated on the same {study.episodes} "
        f"episodes (evaluation seed {study.evaluation_seed}; paired starts). Total time "
        f"{elapsed_s / 60:,.1f} min ({arm_times}, training and evaluation), "
        f"{_jobs_phrase(study)}.",
    ]
    if len(study.arms) > 1:
        long = study.arms[1]
        lines.append(
            f"The longer arm trains {study.long_factor} x the budget on {long.num_envs} batched "
            f"envs; that is its only change (rollouts of {study.preset.n_steps} steps per env, "
            "minibatch and epochs as the main arm)."
        )
    pending = [a.name for a in study.arms[len(arms) :]]
    if pending:
        lines.append(f"Not finished yet: the {', '.join(pending)} arm (this report is partial).")
    lines += [""] + _protocol_lines(study) + ["## Success rates", ""]
    for result in arms:
        for mode in modes:
            lines += _success_lines(study, result, mode)
    lines += ["### Baselines (same episodes, same protocol)", ""] + _baseline_lines(baselines)
    if study.env_config("early-termination").motion.action_frame == "world":
        lines += [
            "explicit-lsd (the project's reference, not the thesis's) reads the safe mask, "
            "and with world-frame moves also its heading (a compass), which no learned agent "
            "here observes.",
            "",
        ]
    lines += ["## The thesis's findings, at 95 %", ""]
    for result in arms:
        lines += _findings_lines(result.arm.name, modes, verdicts)
    lines += [
        "## What each reward pays for",
        "",
        f"Returns of scripted policies from {study.incentive_starts} fixed starts, in each "
        "preset's training conditions under this protocol. PPO maximises the discounted "
        "return, so the best row of each preset is what it learns towards.",
        "",
        incentives,
        "",
    ] + _figure_lines(study)
    report = study.out / "report.md"
    report.write_text("\n".join(lines) + "\n")
    return report
