"""``safeland reproduce``: thesis chapter 5 again: train the four reward configurations under a
protocol, evaluate them and the baselines on the same episodes, and write a Markdown report.

``DIR/incentives.md``               returns of scripted policies under every reward preset
``DIR/runs/<reward>-seed<S>/``      one training run per configuration and seed (resumable)
``DIR/runs/<reward>-x<F>-seed0/``   the longer arm: F times the budget on a batched env
``DIR/evaluation/``                 one directory per agent and action mode, ``comparison.*``
                                    and figures
``DIR/report.md``                   the report (see :func:`write_report`)

The protocol (:data:`safeland.config.PROTOCOLS`) fixes the env rules, the training preset and
the test rules: ``project`` (the project's own) or ``thesis`` (the thesis's code as its
chapter-5 runs had it). A rerun into the same ``DIR`` reuses finished runs and resumes
interrupted ones.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from safeland.config import EnvConfig, EvaluationConfig, Protocol
from safeland.config import protocol as protocol_named
from safeland.train.findings import THESIS_BASELINES, THESIS_REWARDS, Finding, findings, pooled
from safeland.train.presets import TrainPreset, train_preset

if TYPE_CHECKING:
    from safeland.train.jobs import TrainJob

__all__ = [
    "THESIS_REWARDS",
    "BASELINES",
    "Study",
    "Arm",
    "plan_study",
    "reproduce",
    "findings",
    "Finding",
    "pooled",
]

BASELINES = (*THESIS_BASELINES, "explicit-lsd")
"""Baseline agents evaluated beside the trained ones: the thesis's three random agents
(thesis 5.4) and the project's explicit landing-site detector."""


@dataclass(frozen=True)
class Arm:
    """One set of training runs: every configuration, ``seeds`` seeds, ``budget`` steps."""

    name: str
    """``main`` (the thesis's budget) or ``long`` (the longer arm)."""
    budget: int
    """Env steps per run."""
    seeds: int
    """Training seeds per configuration."""
    num_envs: int
    """Envs stepped together in training (the one field the longer arm changes)."""
    tag: str = ""
    """Infix of the run names (``-x10`` for the longer arm)."""

    def run_name(self, reward: str, seed: int) -> str:
        return f"{reward}{self.tag}-seed{seed}"


@dataclass(frozen=True)
class Study:
    """Everything the steps of :func:`reproduce` share."""

    out: Path
    protocol: Protocol
    preset: TrainPreset
    """The training preset (with ``thesis_quirks`` as asked)."""
    encoder: str
    """The image encoder that runs: ``cnn`` or ``mobilenet-v2``."""
    encoder_note: str
    mobilenet_weights: str | None
    arms: tuple[Arm, ...]
    episodes: int
    evaluation_seed: int
    incentive_starts: int
    progress: bool
    long_factor: int
    jobs: int = 1
    """Training runs at once, each in its own process."""
    ray: str | None = None
    """Run the trainings as Ray Tune trials instead (:mod:`safeland.train.ray_tune`):
    ``local`` on a Ray started on this machine, else the address of a Ray cluster."""

    def env_config(self, reward: str) -> EnvConfig:
        """The env config of ``reward`` under the protocol (camera of the encoder)."""
        base = EnvConfig()
        camera = self.protocol.mobilenet_camera
        if self.encoder == "mobilenet-v2" and camera is not None:
            base = base.replace(camera__width=camera[0], camera__height=camera[1])
        return self.protocol.env_config(reward, base)

    def preset_for(self, reward: str, arm: Arm) -> TrainPreset:
        """The training preset of ``reward`` in ``arm``: the protocol's actor activation of
        that configuration and the arm's number of envs."""
        activation = self.protocol.activation_for(reward, self.preset.activation)
        return self.preset.replace(activation=activation, num_envs=arm.num_envs)

    def evaluation(self, mode: str) -> EvaluationConfig:
        """The test of action mode ``mode`` (``sampled`` or ``greedy``)."""
        return EvaluationConfig(
            episodes=self.episodes,
            seed=self.evaluation_seed,
            num_envs=min(self.episodes, 50),
            deterministic=mode == "greedy",
            early_termination=self.protocol.test_early_termination,
        )


@dataclass
class ArmResult:
    """What one arm measured: summaries by action mode and configuration, training times."""

    arm: Arm
    trained: dict[str, dict[str, list[dict]]] = field(default_factory=dict)
    """``trained[mode][reward]``: one evaluation summary per seed."""
    train_s: dict[str, list[float]] = field(default_factory=dict)
    """Training wall time per configuration and seed, seconds."""
    wall_s: float = 0.0
    """Wall time of the arm (training and evaluation), seconds."""


def plan_study(
    out: str | Path,
    *,
    protocol: str = "project",
    preset: str | None = None,
    budget: int | None = None,
    seeds: int = 3,
    long_factor: int = 10,
    long_envs: int = 8,
    episodes: int = 50,
    evaluation_seed: int = 0,
    incentive_starts: int = 50,
    mobilenet_weights: str | None = None,
    thesis_quirks: bool = False,
    progress: bool = True,
    jobs: int | None = None,
    ray: str | None = None,
) -> Study:
    """Validate the arguments of :func:`reproduce` and resolve protocol, preset and encoder.

    ``long_factor`` 0 leaves the longer arm out; otherwise it trains one seed per
    configuration with ``long_factor`` times the budget on ``long_envs`` envs. ``jobs``
    training runs go at once (default: as many as the cores hold at the preset's threads);
    ``ray`` (``local`` or a cluster's address) runs them as Ray Tune trials instead.
    """
    from safeland.train.run import resolve_encoder

    proto = protocol_named(protocol)
    for name, value, low in (
        ("--seeds", seeds, 1),
        ("--long-factor", long_factor, 0),
        ("--long-envs", long_envs, 1),
        ("--episodes", episodes, 1),
        ("--jobs", 1 if jobs is None else jobs, 1),
    ):
        if not isinstance(value, int) or value < low:
            raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")  # fmt: skip
    tp = train_preset(preset or proto.train_preset).replace(thesis_quirks=thesis_quirks)
    budget = int(budget if budget is not None else tp.total_steps)
    if budget < 1:
        raise ValueError(f"--budget must be an integer >= 1, got {budget}")
    encoder, note = resolve_encoder(tp, mobilenet_weights)
    if ray is not None:
        from safeland.train.ray_tune import require_ray

        if jobs is not None:
            raise ValueError("--jobs sets local worker processes; with --ray, Ray places the runs")
        require_ray()
    if jobs is None:
        from safeland.train.jobs import default_workers

        jobs = default_workers(tp)
    arms = [Arm("main", budget, seeds, tp.num_envs)]
    if long_factor > 0:
        arms.append(Arm("long", budget * long_factor, 1, long_envs, f"-x{long_factor}"))
    return Study(
        Path(out), proto, tp, encoder, note, mobilenet_weights, tuple(arms), episodes,
        evaluation_seed, incentive_starts, progress, long_factor, jobs, ray,
    )  # fmt: skip


def write_incentives(study: Study) -> str:
    """The incentive table under the study's protocol, also written to ``incentives.md``."""
    from safeland.train.incentives import format_incentive_table, incentive_table

    rows = incentive_table(n_starts=study.incentive_starts, protocol=study.protocol)
    text = format_incentive_table(rows)
    (study.out / "incentives.md").write_text(text + "\n")
    return text


def arm_jobs(study: Study, arm: Arm) -> dict[str, list[TrainJob]]:
    """The training runs of ``arm`` as jobs, by configuration."""
    from safeland.train.jobs import TrainJob

    jobs: dict[str, list[TrainJob]] = {}
    for reward in THESIS_REWARDS:
        cfg = study.env_config(reward)
        for s in range(arm.seeds):
            jobs.setdefault(reward, []).append(
                TrainJob(
                    study.out / "runs" / arm.run_name(reward, s),
                    study.preset_for(reward, arm),
                    cfg.reward,
                    s,
                    arm.budget,
                    cfg,
                    study.mobilenet_weights,
                )
            )
    return jobs


def train_arm(study: Study, arm: Arm) -> dict[str, list[Path]]:
    """Train (or reuse, or resume) every run of ``arm``, ``study.jobs`` at once; returns the
    run directories by configuration."""
    from safeland.train.jobs import run_jobs

    jobs = arm_jobs(study, arm)
    flat = [j for reward in jobs for j in jobs[reward]]
    if study.ray is not None:
        from safeland.train.ray_tune import run_jobs_on_ray

        threads = max(study.preset.torch_threads, study.preset.numba_threads, 1)
        address = None if study.ray == "local" else study.ray
        run_jobs_on_ray(flat, study.out / "tune" / arm.name, cpus_per_job=threads,
                        address=address)  # fmt: skip
    else:
        run_jobs(flat, workers=study.jobs, progress=study.progress, desc=f"{arm.name} arm")
    return {reward: [Path(j.out) for j in js] for reward, js in jobs.items()}


def evaluate_arm(study: Study, arm: Arm, runs: dict[str, list[Path]]) -> ArmResult:
    """Evaluate every run of ``arm`` in each of the protocol's action modes, on the same
    episodes (paired starts), in the configuration's env under the protocol."""
    from safeland.agents import make_agent
    from safeland.evaluation.results import write_result
    from safeland.evaluation.runner import evaluate
    from safeland.train.run import read_run_record

    result = ArmResult(arm)
    for reward, dirs in runs.items():
        cfg = study.env_config(reward)
        for run_dir in dirs:
            record = read_run_record(run_dir)
            result.train_s.setdefault(reward, []).append(record["finished"]["wall_s"])
            agent = make_agent(run_dir / "model.zip")
            for mode in study.protocol.test_actions:
                name = f"{run_dir.name}-{mode}"
                res = evaluate(
                    agent, cfg, study.evaluation(mode), name=name, progress=study.progress
                )
                write_result(res, study.out / "evaluation" / name, overwrite=True)
                summary = res.summary()
                summary["top_action_share"] = top_action_share(res.steps["action"])
                result.trained.setdefault(mode, {}).setdefault(reward, []).append(summary)
    return result


def evaluate_baselines(study: Study) -> dict[str, dict]:
    """Every baseline on the same episodes, in the env of the configuration the thesis
    compared them with (``early-termination``) under the protocol: with early termination
    on at test exactly when the protocol keeps it (the thesis's code ran them in that env)."""
    from safeland.agents import make_agent
    from safeland.evaluation.results import write_result
    from safeland.evaluation.runner import evaluate

    cfg = study.env_config("early-termination")
    out: dict[str, dict] = {}
    for name in BASELINES:
        res = evaluate(make_agent(name, cfg), cfg, study.evaluation("greedy"), name=name,
                       progress=study.progress)  # fmt: skip
        write_result(res, study.out / "evaluation" / name, overwrite=True)
        out[name] = res.summary()
    return out


def write_comparison(study: Study, arms: list[ArmResult], baselines: dict[str, dict]) -> None:
    """``evaluation/comparison.*`` of every agent and mode, and the figures."""
    from safeland.evaluation.results import write_table
    from safeland.plots.directory import plot_directory

    summaries = [
        s for a in arms for mode in a.trained for r in THESIS_REWARDS for s in a.trained[mode][r]
    ]
    write_table(summaries + list(baselines.values()), study.out / "evaluation", "comparison")
    plot_directory(study.out / "evaluation", video=False)


def reproduce(out: str | Path, **options: Any) -> Path:
    """Run the reproduction into ``out`` and return the report's path (see the module
    docstring; ``options`` are those of :func:`plan_study`). The report is written after each
    arm, so the main arm's stands while the longer arm trains."""
    from safeland.train.report import write_report

    study = plan_study(out, **options)
    study.out.mkdir(parents=True, exist_ok=True)
    (study.out / "evaluation").mkdir(exist_ok=True)
    started = time.perf_counter()
    incentives = write_incentives(study)
    baselines = evaluate_baselines(study)
    arms: list[ArmResult] = []
    for arm in study.arms:
        arm_started = time.perf_counter()
        result = evaluate_arm(study, arm, train_arm(study, arm))
        result.wall_s = time.perf_counter() - arm_started
        arms.append(result)
        write_comparison(study, arms, baselines)
        verdicts = {
            (a.arm.name, m): findings(a.trained[m], baselines) for a in arms for m in a.trained
        }
        elapsed = time.perf_counter() - started
        report = write_report(study, arms, baselines, verdicts, incentives, elapsed)
    return report


def top_action_share(actions: np.ndarray) -> float:
    """Share of all steps taken with the most frequent action: 1.0 when a policy has
    collapsed onto one action."""
    counts = np.bincount(np.asarray(actions, dtype=np.int64))
    return float(counts.max() / counts.sum()) if counts.sum() else float("nan")


def mean_train_s(result: ArmResult, reward: str) -> float:
    """Mean training wall time of ``reward``'s runs in ``result``, seconds."""
    return float(np.mean(result.train_s[reward]))
