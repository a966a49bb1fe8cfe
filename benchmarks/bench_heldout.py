"""Train a recipe on procedural scene families and evaluate it on held-out seeds of those
families and on families left out of training, beside ``just-land`` and ``explicit-lsd``: the
README's held-out and leave-one-family-out tables (issues 4 and 11).

Protocols (each trains one model per training seed of ``--seeds``):

- default: train on ``--train-scenes``; evaluate on every family of ``--families``;
- ``--leave-out FAMILY``: train on the other families of ``--families`` (seeds
  ``--train-seeds`` of each) and evaluate on all of them, FAMILY included;
- ``--leave-each-out``: the same with each family of ``--families`` left out in turn.

Every evaluation flies ``--episodes`` episodes with ``--eval-seed`` on ``FAMILY:--eval-scenes``
(held-out seeds, checked disjoint from training before anything runs), like ``safeland compare
--episodes 50 --seed 0 --scene FAMILY:1000-1049 --train-scenes ...``. Successes carry Wilson
95 % intervals; the pooled columns count the trained families' held-out seeds and the
left-out families apart. A leave-out study also prints the mean and the minimum over the
left-out families of their success, and the mean held-out success on the trained families.
A recipe with a planner beside its policy also prints the policy against it on the same
episodes (paired difference, Newcombe's interval, McNemar's test). ``--stochastic`` flies the
trained policies with sampled actions, as the thesis tested (``dist.sample()``);
``--patience STEPS`` flies them with their patience bounded (``safeland evaluate
--patience``; ``off`` lifts the bound a model file's record deploys it with).
``--segmenter-train FIELD=VALUE`` trains a segmenter recipe's detector otherwise, as
``safeland train-segmenter --train`` takes it (e.g. ``augment__gamma=0.5``); a detector
already in ``--out`` is reused only when it records the same settings.

A training recipe (``--recipe``, from :data:`RECIPES`) turns a scene set and a seed into a
model; it is the one pluggable step. ``fast-finetune`` is the README's: the ``fast`` preset
for 5 M steps, then 2.5 M more from that model with the learning rate decaying linearly from
3e-4 to 0 and entropy 0.005 (``safeland train --init-from ... --hp lr_schedule=linear ...``).
``explicit-learned`` trains no policy: a safe-ground segmenter on rendered views of the job's
scenes (as ``safeland train-segmenter``, 6-8 minutes on 2 cores), evaluated as the agent
``explicit-learned:FILE.pt``. ``segmenter-dagger`` distils explicit-lsd into a policy on such
a segmenter, ``segmenter-copy`` distils explicit-learned on the same segmenter (a teacher the
student can copy, about 10 minutes; ``segmenter-copy-symmetric`` fits it in eight
orientations of each view, the shipped ``segmenter-copy-64.json``'s commands),
``segmenter-copy-ppo`` fine-tunes that student by PPO
(300,000 steps, the critic warmed up first, selection on seeds 2000-2049 of the trained
families; the shipped ``segmenter-copy-ppo-64.json``'s commands), ``segmenter-ppo`` trains
the ``fast-segmenter`` preset (PPO) on it; each evaluates ``explicit-learned`` on the same
segmenter beside its policy.

Layout under ``--out`` (a study may take days: each training run is its own directory, the
unit of progress, so stopping and starting the benchmark again continues where it stopped)::

    RECIPE/JOB/...               the recipe's training runs (``safeland train`` run dirs)
    RECIPE/JOB/seedS-segmenter.pt  a segmenter recipe's detector (reused when it is there)
    RECIPE/JOB/eval-seedS/FAMILY the final model's evaluation (``safeland evaluate`` files;
                                 ``eval-seedS-sampled`` with ``--stochastic``,
                                 ``eval-seedS-patienceP`` with ``--patience P``)
    baselines/AGENT/FAMILY       the baselines' evaluations
    models/PATH/FAMILY           evaluations of ``--models`` (PATH: the model's, flattened)
    scenes/                      the generated family scenes, read back by every later stage
                                 and evaluation (``--scene-store``; about 5 MB a scene)

with JOB ``trained`` (default protocol) or ``leave-out-FAMILY``. A run directory holding
``model.zip`` is reused, never retrained; one with a checkpoint resumes (``--resume``); one
stopped before its first checkpoint is moved aside and started again. An evaluation whose
``summary.json`` exists is read back, not flown again. Reuse refuses a directory recorded with
other training scenes, evaluation scenes, episodes or seed (choose another ``--out``).

    PYTHONPATH=src python benchmarks/bench_heldout.py --seeds 0 --out runs/heldout
    PYTHONPATH=src python benchmarks/bench_heldout.py --leave-each-out --out runs/lofo
    PYTHONPATH=src python benchmarks/bench_heldout.py --leave-out glacier --out runs/lofo
    PYTHONPATH=src python benchmarks/bench_heldout.py --leave-each-out --recipe explicit-learned
    PYTHONPATH=src python benchmarks/bench_heldout.py --models runs/gen-ft/model.zip  # eval only
    PYTHONPATH=src python benchmarks/bench_heldout.py --leave-each-out --ray auto  # on a cluster

About an hour per training run of ``fast-finetune`` on 2 cores.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import re
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from safeland.agents import EXPLICIT_LEARNED, planned_safe_level
from safeland.cli._assignments import parse_env_overrides
from safeland.cli._evaluation_args import patience_setting
from safeland.cli.train_segmenter import segmenter_training
from safeland.config import ConfigError, EnvConfig, EvaluationConfig
from safeland.evaluation.results import recorded_summary
from safeland.evaluation.stats import rate_text, wilson_interval
from safeland.progress import log_line as _log
from safeland.sim.scenes import family_names
from safeland.sim.scenes.spec import check_disjoint, parse_scene_set
from safeland.sim.scenes.store import use_scene_store

TRAIN_SCENES = "meadow:0-79,urban:0-79,construction:0-79"
FAMILIES = ("meadow", "urban", "construction", "glacier")
"""The default protocol's families (glacier left out of ``TRAIN_SCENES``)."""
FINETUNE = {"lr_schedule": "linear", "learning_rate": 3e-4, "ent_coef": 0.005}
BASELINES = ("just-land", "explicit-lsd")


def _steps(n: int) -> str:
    return f"{n / 1e6:.1f} M" if n >= 100_000 else f"{n:,}"


# -- training: the one pluggable step, and the reuse of run directories ---------------------


@dataclass(frozen=True)
class TrainJob:
    """One model to train: what a recipe gets."""

    scenes: str
    """The training scene set."""
    seed: int
    """The training seed."""
    out: Path
    """The job's directory; the recipe writes each of its training runs into a subdirectory."""
    config: EnvConfig
    """The env config to train in (``scenes`` as its scene set)."""
    progress: bool = True
    """Show training progress bars."""
    segmenter_training: Any = None
    """How a segmenter recipe trains the job's detector, other than its steps (a
    :class:`~safeland.train.segmenter.SegmenterTraining`, ``--segmenter-train``); None:
    :class:`~safeland.train.segmenter.SegmenterTraining`'s defaults."""


@dataclass(frozen=True)
class Recipe:
    """A training recipe: how one model is made from a scene set and a seed."""

    name: str
    description: str
    """One line for the tables' caption, e.g. ``fast 5.0 M + 2.5 M fine-tuning``."""
    run_dirs: Callable[[TrainJob], list[Path]]
    """The ``safeland train`` run directories the recipe fills under ``job.out``, in order;
    the last one's ``model.zip`` is the model evaluated."""
    train: Callable[[TrainJob], None]
    """Train every run of the job that is not done yet, each through :func:`train_run`
    (a stage that is no PPO run, such as an encoder's pre-training, keeps its own directory
    under ``job.out`` and skips itself when its output is there)."""

    companions: Callable[[TrainJob], dict[str, str]] | None = None
    """Agents evaluated beside the job's model on the same episodes, by row label, e.g. the
    ``explicit-learned`` planner on the job's own segmenter."""
    model_file: Callable[[TrainJob], Path] | None = None
    """The model file evaluated, where it is not the last run's ``model.zip`` (a recipe
    without a PPO run, such as ``explicit-learned``'s segmenter)."""
    agent_prefix: str = ""
    """What goes before the model file in the evaluated agent's spec (``explicit-learned:``:
    a segmenter file is no policy; :func:`safeland.agents.make_agent`)."""
    trains_segmenter: bool = False
    """Whether the recipe trains a detector (:func:`train_segmenter_file`), so that
    ``--segmenter-train`` applies to it."""

    def model(self, job: TrainJob) -> Path:
        if self.model_file is not None:
            return self.model_file(job)
        return self.run_dirs(job)[-1] / "model.zip"

    def agent(self, job: TrainJob) -> str:
        """The spec of the agent evaluated, as ``safeland evaluate --agent`` takes it."""
        return f"{self.agent_prefix}{self.model(job)}"


def run_state(out: Path, scenes: str) -> str:
    """State of training run directory ``out``: ``new`` (no run), ``done`` (``model.zip``
    written), ``interrupted`` (a checkpoint to resume) or ``unstarted`` (begun, stopped
    before its first checkpoint). ConfigError if its run trained on other scenes."""
    record_path = out / "run.json"
    if not record_path.is_file():
        return "new"
    recorded = json.loads(record_path.read_text())["env_config"]["scene"]["name"]
    if parse_scene_set(recorded).names != parse_scene_set(scenes).names:
        raise ConfigError(
            f"{str(out)!r} holds a run trained on {recorded!r}, not on {scenes!r}; "
            "choose another --out"
        )
    if (out / "model.zip").is_file():
        return "done"
    return "interrupted" if (out / "checkpoint.zip").is_file() else "unstarted"


def train_run(preset, out: Path, job: TrainJob, total_steps: int, **kwargs: Any) -> None:
    """Train one run directory of a recipe unless it is done: resume it from its checkpoint,
    or start it (``kwargs`` go to :func:`safeland.train.run.train`, e.g. ``init_from``)."""
    from safeland.train.run import train

    state = run_state(out, job.scenes)
    if state == "done":
        _log(f"reusing {out / 'model.zip'}")
        return
    if state == "interrupted":
        _log(f"resuming {out} from its checkpoint ...")
        train(preset, out, resume=True, progress=job.progress)
        return
    if state == "unstarted":
        aside = out.with_name(f"{out.name}.unstarted-{time.strftime('%Y%m%d-%H%M%S')}")
        out.rename(aside)
        _log(f"{out} stopped before its first checkpoint: moved to {aside}, starting again")
    _log(f"training {_steps(total_steps)} steps into {out} ...")
    train(preset, out, seed=job.seed, total_steps=total_steps, config=job.config,
          progress=job.progress, **kwargs)  # fmt: skip


def fast_finetune(
    name: str = "fast-finetune",
    steps: int = 5_000_000,
    finetune_steps: int = 2_500_000,
    **preset_changes: Any,
) -> Recipe:
    """The README's recipe: the ``fast`` preset (with ``preset_changes``) for ``steps``, then
    ``finetune_steps`` more from its model with :data:`FINETUNE`'s decaying learning rate."""
    from safeland.train.presets import train_preset

    preset = train_preset("fast").replace(**preset_changes)

    def run_dirs(job: TrainJob) -> list[Path]:
        return [job.out / f"seed{job.seed}", job.out / f"seed{job.seed}-ft"]

    def train(job: TrainJob) -> None:
        base, tuned = run_dirs(job)
        train_run(preset, base, job, steps)
        train_run(preset.replace(**FINETUNE), tuned, job, finetune_steps,
                  init_from=base / "model.zip")  # fmt: skip

    description = f"`fast` {_steps(steps)} + {_steps(finetune_steps)} fine-tuning"
    return Recipe(name, description, run_dirs, train)


def segmenter_path(job: TrainJob) -> Path:
    """Where a recipe keeps the job's safe-ground segmenter."""
    return job.out / f"seed{job.seed}-segmenter.pt"


def train_segmenter_file(path: Path, job: TrainJob, steps: int) -> None:
    """Train a safe-ground segmenter on rendered views of the job's scenes (as ``safeland
    train-segmenter``, with ``job.segmenter_training``) into ``path``, unless ``path`` holds
    one trained so already; ConfigError if it holds one trained on other scenes or with other
    training settings (:func:`segmenter_changes`)."""
    from safeland.agents.detector import load_segmenter
    from safeland.sim.scenes.make import SceneCollection
    from safeland.train.jobs import available_cores
    from safeland.train.segmenter import SegmenterTraining, save_segmenter, train_segmenter

    training = dataclasses.replace(job.segmenter_training or SegmenterTraining(), steps=steps)
    if path.is_file():
        meta = load_segmenter(path)[1]
        recorded = meta.get("train_scenes")
        if not isinstance(recorded, str):
            raise ConfigError(f"{str(path)!r} holds a segmenter that records no training "
                              "scenes ('train_scenes'); choose another --out")  # fmt: skip
        if parse_scene_set(recorded).names != parse_scene_set(job.scenes).names:
            raise ConfigError(f"{str(path)!r} holds a segmenter trained on {recorded!r}, not "
                              f"on {job.scenes!r}; choose another --out")  # fmt: skip
        changed = segmenter_changes(meta, training)
        if changed:
            raise ConfigError(f"{str(path)!r} holds a segmenter trained otherwise "
                              f"({'; '.join(changed)}); choose another --out")  # fmt: skip
        _log(f"reusing {path}")
        return
    _log(f"training the segmenter {path} ({steps} steps) ...")
    col = SceneCollection(job.scenes, job.config.scene)
    net, record = train_segmenter(
        col.materialise(workers=available_cores(), progress=job.progress),
        camera=job.config.camera, motion=job.config.motion,
        training=training, seed=job.seed, progress=job.progress,
    )  # fmt: skip
    save_segmenter(net, path, {**record, "train_scenes": job.scenes})


RUN_ONLY_FIELDS = ("threads", "prefetch")
""":class:`~safeland.train.segmenter.SegmenterTraining` fields that change how fast a
detector trains, not what it learns (its prefetch draws the same batches)."""


def segmenter_changes(meta: dict, training: Any) -> list[str]:
    """``"FIELD = recorded, not wanted"`` for each training setting of ``training`` (a
    :class:`~safeland.train.segmenter.SegmenterTraining`) that a segmenter file's ``meta``
    records otherwise: its ``training`` fields but :data:`RUN_ONLY_FIELDS` and its
    ``augment``'s as ``augment__FIELD``. A record without them (an older file) counts as
    trained with the defaults."""
    from safeland.train.segmenter import SegmenterTraining

    def as_json(value: Any) -> Any:
        return json.loads(json.dumps(value))

    def fields(of: Any) -> dict[str, Any]:
        plain = {k: v for k, v in dataclasses.asdict(of).items()
                 if k not in ("augment", *RUN_ONLY_FIELDS)}  # fmt: skip
        augment = {f"augment__{k}": v for k, v in dataclasses.asdict(of.augment).items()}
        return as_json({**plain, **augment})

    default = fields(dataclasses.replace(SegmenterTraining(), steps=training.steps))
    recorded = dict(default)
    if isinstance(meta.get("training"), dict):
        recorded.update({k: v for k, v in as_json(meta["training"]).items() if k in default})
    if isinstance(meta.get("augment"), dict):
        recorded.update({f"augment__{k}": v for k, v in as_json(meta["augment"]).items()
                         if f"augment__{k}" in default})  # fmt: skip
    wanted = fields(training)
    return [f"{k} = {recorded[k]!r}, not {wanted[k]!r}" for k in wanted if recorded[k] != wanted[k]]


def explicit_learned_beside(job: TrainJob) -> dict[str, str]:
    """The companion of a recipe that trains a policy on the job's segmenter: the
    ``explicit-learned`` planner on that same segmenter."""
    return {"explicit-learned": f"{EXPLICIT_LEARNED}{segmenter_path(job)}"}


def explicit_learned(name: str = "explicit-learned", segmenter_steps: int = 2000) -> Recipe:
    """The learned explicit baseline on its own: a safe-ground segmenter trained on rendered
    views of the job's scenes, evaluated as ``explicit-learned:FILE.pt`` (the explicit-lsd
    planner on its predicted mask); no policy is trained."""
    return Recipe(
        name,
        f"segmenter {segmenter_steps} steps, explicit-lsd planner on its mask",
        run_dirs=lambda job: [],
        train=lambda job: train_segmenter_file(segmenter_path(job), job, segmenter_steps),
        model_file=segmenter_path,
        agent_prefix=EXPLICIT_LEARNED,
        trains_segmenter=True,
    )


def distill_run(preset, run: Path, job: TrainJob, segmenter: Path, schedule, teacher: str):
    """Distil ``teacher`` into run directory ``run`` on the job's ``segmenter`` unless that
    run finished; an unfinished one is moved aside and started again (a distillation has
    no checkpoint to resume). ConfigError when the finished run copied the planner at
    another safe level than ``teacher`` plans at now (a run without one: 0.5)."""
    from safeland.evaluation.results import LEVEL_BEFORE_RECORDED
    from safeland.train.distill import distill

    record = run / "run.json"
    done = json.loads(record.read_text()) if record.is_file() else {}
    if done.get("finished"):
        spec = teacher if teacher == "explicit-lsd" else f"{EXPLICIT_LEARNED}{segmenter}"
        level, now = done.get("teacher_safe_level", LEVEL_BEFORE_RECORDED), planned_safe_level(spec)
        if level != now:
            raise ConfigError(
                f"{str(run)!r} holds a copy of {teacher} at the safe level {level!r}, which now "
                f"plans at {now!r}; choose another --out"
            )
        _log(f"reusing {run / 'model.zip'}")
        return
    if run.exists():
        aside = run.with_name(f"{run.name}.unfinished-{time.strftime('%Y%m%d-%H%M%S')}")
        run.rename(aside)
        _log(f"{run} was not finished: moved to {aside}, starting again")
    _log(f"distilling {teacher} into {run} ...")
    distill(preset, run, config=job.config, seed=job.seed, schedule=schedule,
            segmenter=str(segmenter), teacher=teacher, progress=job.progress)  # fmt: skip


def segmenter_dagger(
    name: str = "segmenter-dagger", segmenter_steps: int = 2000, iterations: int = 16,
    epochs: float = 4.0, teacher: str = "explicit-lsd", symmetry: bool = False,
) -> Recipe:  # fmt: skip
    """The distillation recipe: a safe-ground segmenter trained on rendered views of the job's
    scenes (``safeland train-segmenter``), then an image-only student on that frozen encoder
    distilled by DAgger (``safeland distill``) from ``teacher``: explicit-lsd on the
    ground-truth mask (privileged), or explicit-learned, the same planner on the job's own
    segmenter (which the student can copy exactly); with ``symmetry`` each stored state is
    fitted in a random one of its view's eight orientations (``safeland distill
    --symmetry``)."""
    from safeland.train.distill import DistillConfig
    from safeland.train.presets import train_preset

    preset = train_preset("fast").replace(encoder="segmenter", torch_threads=1, numba_threads=1)
    schedule = DistillConfig(iterations=iterations, epochs=epochs, symmetry=symmetry)

    def run_dirs(job: TrainJob) -> list[Path]:
        return [job.out / f"seed{job.seed}-dagger"]

    def train(job: TrainJob) -> None:
        seg = segmenter_path(job)
        train_segmenter_file(seg, job, segmenter_steps)
        distill_run(preset, run_dirs(job)[0], job, seg, schedule, teacher)

    description = f"segmenter {segmenter_steps} steps + DAgger {iterations} rounds from {teacher}"
    if symmetry:
        description += " in eight orientations"
    return Recipe(name, description, run_dirs, train, explicit_learned_beside,
                  trains_segmenter=True)  # fmt: skip


def validation_scenes(scenes: str, seeds: str = "2000-2049") -> str:
    """Seeds ``seeds`` of each procedural family of the training set ``scenes``: model
    selection's validation set, apart from training and from the held-out seeds. ConfigError
    when ``scenes`` holds no procedural family."""
    families = [f for f, trained in parse_scene_set(scenes).families.items() if trained]
    if not families:
        raise ConfigError(f"a validation set needs procedural families to train on, got {scenes!r}")
    return ",".join(f"{f}:{seeds}" for f in families)


COPY_FINETUNE = {"learning_rate": 1e-4, "ent_coef": 0.001, "critic_warmup": 100_000,
                 "torch_threads": 1, "numba_threads": 1}  # fmt: skip
"""PPO on a student that copies explicit-learned: a smaller learning rate (decaying to 0) and
entropy bonus than ``fast-segmenter``'s, the critic warmed up while the actor is held, and
one torch and one numba thread, as the shipped policy's command has them."""


def segmenter_copy_ppo(
    name: str = "segmenter-copy-ppo", segmenter_steps: int = 2000, iterations: int = 16,
    epochs: float = 4.0, steps: int = 300_000, **preset_changes: Any,
) -> Recipe:  # fmt: skip
    """``segmenter-copy`` then PPO from its student: the ``fast-segmenter`` preset with
    :data:`COPY_FINETUNE` (and ``preset_changes``) for ``steps``, ``--init-from`` the
    student, model selection on :func:`validation_scenes` of the job's families."""
    from safeland.train.presets import train_preset

    copy = segmenter_dagger(name, segmenter_steps, iterations, epochs, "explicit-learned")
    preset = train_preset("fast-segmenter").replace(**{**COPY_FINETUNE, **preset_changes})

    def run_dirs(job: TrainJob) -> list[Path]:
        return [*copy.run_dirs(job), job.out / f"seed{job.seed}-ppo"]

    def train(job: TrainJob) -> None:
        copy.train(job)
        student, tuned = run_dirs(job)
        selecting = preset.replace(select_scenes=validation_scenes(job.scenes))
        train_run(selecting, tuned, job, steps, segmenter=str(segmenter_path(job)),
                  init_from=student / "model.zip")  # fmt: skip

    description = f"{copy.description} + PPO {_steps(steps)}"
    return Recipe(name, description, run_dirs, train, explicit_learned_beside,
                  trains_segmenter=True)  # fmt: skip


def segmenter_ppo(
    name: str = "segmenter-ppo",
    segmenter_steps: int = 2000,
    steps: int | None = None,
    **preset_changes: Any,
) -> Recipe:
    """The privileged PPO recipe: a safe-ground segmenter trained on rendered views of the
    job's scenes (``safeland train-segmenter``), then the ``fast-segmenter`` preset (with
    ``preset_changes``): PPO on that frozen detector (``safeland train --preset
    fast-segmenter --segmenter FILE``) for ``steps`` (default the preset's budget).
    ``explicit-learned`` on the same segmenter is evaluated beside it."""
    from safeland.train.presets import train_preset

    preset = train_preset("fast-segmenter").replace(**preset_changes)
    budget = preset.total_steps if steps is None else steps

    def run_dirs(job: TrainJob) -> list[Path]:
        return [job.out / f"seed{job.seed}-ppo"]

    def train(job: TrainJob) -> None:
        seg = segmenter_path(job)
        train_segmenter_file(seg, job, segmenter_steps)
        (run,) = run_dirs(job)
        train_run(preset, run, job, budget, segmenter=str(seg))

    description = f"segmenter {segmenter_steps} steps + PPO `fast-segmenter` {_steps(budget)}"
    return Recipe(name, description, run_dirs, train, explicit_learned_beside,
                  trains_segmenter=True)  # fmt: skip


RECIPES: dict[str, Recipe] = {
    r.name: r
    for r in (
        fast_finetune(),
        segmenter_dagger(),
        segmenter_dagger("segmenter-copy", teacher="explicit-learned"),
        segmenter_dagger("segmenter-copy-symmetric", teacher="explicit-learned", symmetry=True),
        segmenter_copy_ppo(),
        explicit_learned(),
        segmenter_ppo(),
    )
}
"""Training recipes by name (``--recipe``)."""


# -- the plan: jobs, evaluations and their reuse ----------------------------------------------


@dataclass(frozen=True)
class Job:
    """One model of the study: its training scenes and seed, or a given model file."""

    name: str
    """``trained``, ``leave-out-FAMILY`` or a ``--models`` file's directory name."""
    scenes: str
    """Training scene set (``--models``: as ``--train-scenes`` says)."""
    seed: int | None
    """Training seed; None for a given model."""
    left_out: str | None = None
    """The family the job leaves out of training, if any."""
    model: str | None = None
    """A given model file (``--models``), else None."""

    @property
    def label(self) -> str:
        if self.model is not None:
            return self.model
        return f"{self.name} seed {self.seed}"


def _check_families(families: Sequence[str], leave_out: str | None) -> None:
    known = family_names()
    bad = [f for f in families if f not in known]
    if bad or len(set(families)) != len(families):
        raise ConfigError(f"--families must be distinct families of {known}, got {families}")
    if leave_out is not None and leave_out not in families:
        raise ConfigError(f"--leave-out must be one of --families {list(families)}, got "
                          f"{leave_out!r}")  # fmt: skip


def plan_jobs(args: argparse.Namespace) -> list[Job]:
    """The models a study trains (or, with ``--models``, evaluates), in the order it runs
    them: each left-out family in ``--families`` order, each training seed within it."""
    leave_each = getattr(args, "leave_each_out", False)
    _check_families(args.families, args.leave_out)
    if args.models:
        if args.leave_out or leave_each:
            raise ConfigError("--models evaluates given models; it takes no --leave-out")
        names = _dir_names(args.models)
        return [
            Job(n, args.train_scenes, None, model=m)
            for n, m in zip(names, args.models, strict=True)
        ]
    if not (args.leave_out or leave_each):
        return [Job("trained", args.train_scenes, s) for s in args.seeds]
    if len(args.families) < 2:
        raise ConfigError(f"leaving a family out needs >= 2 --families, got {args.families}")
    left = list(args.families) if leave_each else [args.leave_out]
    parse_scene_set(f"{args.families[0]}:{args.train_seeds}")  # raises naming the form
    return [
        Job(
            f"leave-out-{f}",
            ",".join(f"{g}:{args.train_seeds}" for g in args.families if g != f),
            s,
            left_out=f,
        )  # fmt: skip
        for f in left
        for s in args.seeds
    ]


def _dir_names(models: Sequence[str]) -> list[str]:
    """One directory name per model file, from its whole path (so that two ``model.zip``
    files of different runs never share one)."""
    return [re.sub(r"[^A-Za-z0-9._-]+", "_", str(Path(m).resolve().with_suffix("")))[1:]
            for m in models]  # fmt: skip


@dataclass
class Evaluation:
    """One agent on one family's held-out seeds, and where its result lives."""

    agent: str
    """Agent spec: a model file or a baseline's name."""
    family: str
    scene: str
    """``FAMILY:--eval-scenes``."""
    out: Path
    summary: dict | None = field(default=None, repr=False)
    """The summary once read or run."""
    deterministic: bool = True
    """Greedy actions; False samples them (``--stochastic``, for the trained models only)."""
    patience: int | str | None = None
    """Bound on the steps without descending (``--patience``, for the trained models only;
    ``off`` lifts a model's deployed bound)."""


def job_dir(job: Job, args: argparse.Namespace) -> Path:
    if job.model is not None:
        return args.out / "models" / job.name
    return args.out / args.recipe / job.name


def train_job(job: Job, args: argparse.Namespace, config: EnvConfig) -> TrainJob:
    """The job's training: its scenes, all kept in memory (``scene.cache_size`` raised to
    their number, as the shipped commands' ``--env scene__cache_size=512`` does)."""
    assert job.seed is not None
    count = len(parse_scene_set(job.scenes).names)
    env = config.replace(scene__name=job.scenes,
                         scene__cache_size=max(config.scene.cache_size, count))  # fmt: skip
    return TrainJob(job.scenes, job.seed, job_dir(job, args), env, not args.no_progress,
                    args.segmenter_training)  # fmt: skip


def plan_evaluations(job: Job, args: argparse.Namespace, config: EnvConfig) -> list[Evaluation]:
    """The job's evaluations, one per family of ``--families``, checked disjoint from its
    training scenes."""
    if job.model is not None:
        agent, base = job.model, job_dir(job, args)
    else:
        tj = train_job(job, args, config)
        agent, base = RECIPES[args.recipe].agent(tj), tj.out / f"eval-seed{job.seed}"
    if args.stochastic:
        base = base.with_name(base.name + "-sampled")
    if args.patience is not None:
        base = base.with_name(f"{base.name}-patience{args.patience}")
    out = []
    for family in args.families:
        scene = f"{family}:{args.eval_scenes}"
        check_disjoint(job.scenes, scene)
        greedy = not args.stochastic
        out.append(Evaluation(agent, family, scene, base / family, deterministic=greedy,
                              patience=args.patience))  # fmt: skip
    return out


def reuse_summary(
    ev: Evaluation, args: argparse.Namespace, flown: EnvConfig | None = None
) -> dict | None:
    """``ev``'s recorded summary if its ``summary.json`` exists and, for a model file, records
    that file, and for a planner the safe level it plans at (None otherwise); ConfigError
    when it was recorded for other scenes, episodes, seed, action mode, patience or, given
    ``flown``, env config
    (:func:`~safeland.evaluation.results.recorded_summary`)."""
    return recorded_summary(ev.out, ev.agent, ev.scene, args.episodes, args.eval_seed,
                            ev.deterministic, ev.patience, flown,
                            planned_safe_level(ev.agent))  # fmt: skip


def run_evaluation(ev: Evaluation, args: argparse.Namespace, config: EnvConfig) -> dict:
    """``ev``'s summary: reused from its directory when it was flown in the same env config,
    or flown and written there."""
    from safeland.agents import make_agent, with_patience
    from safeland.evaluation import evaluate
    from safeland.evaluation.results import write_result
    from safeland.evaluation.runner import flown_config

    cfg = config.replace(scene__name=ev.scene, reward="fast")
    evaluation = EvaluationConfig(episodes=args.episodes, seed=args.eval_seed,
                                  deterministic=ev.deterministic, patience=ev.patience)  # fmt: skip
    agent = make_agent(ev.agent, cfg)
    flown = flown_config(with_patience(agent, evaluation.patience), cfg, evaluation)
    summary = reuse_summary(ev, args, flown)
    if summary is None:
        result = evaluate(agent, cfg, evaluation, progress=False)
        write_result(result, ev.out, overwrite=True)
        summary = result.summary()
    ev.summary = summary
    return summary


# -- tables ------------------------------------------------------------------------------------


def _count(successes: int, n: int) -> str:
    return "-" if n == 0 else rate_text(successes, n)


def _cell(summary: dict) -> str:
    lo, hi = wilson_interval(summary["successes"], summary["episodes"])
    return f"{summary['successes']} [{lo:.2f}, {hi:.2f}]"


def pooled(evals: Sequence[Evaluation], trained: set[str]) -> tuple[tuple[int, int], ...]:
    """(successes, episodes) pooled over the trained families' evaluations, then over the
    others (left out of training)."""
    held = [e.summary for e in evals if e.family in trained]
    left = [e.summary for e in evals if e.family not in trained]
    return tuple((sum(s["successes"] for s in p), sum(s["episodes"] for s in p))
                 for p in (held, left))  # fmt: skip


def model_table(rows: Sequence[tuple[str, set[str] | None, list[Evaluation]]]) -> str:
    """Markdown: one row per agent (label, trained families or None for a baseline, its
    evaluations), successes per family and the two pooled columns."""
    families = [e.family for e in rows[0][2]]
    head = ["agent", *families, "trained families, pooled held-out seeds", "left-out families"]
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    for label, trained, evals in rows:
        cells = []
        for e in evals:
            note = "" if trained is None or e.family in trained else " (left out)"
            cells.append(_cell(e.summary) + note)
        if trained is None:
            cells += ["-", "-"]
        else:
            cells += [_count(*p) for p in pooled(evals, trained)]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def leave_out_summary(rows: Sequence[tuple[str, tuple[int, int], tuple[int, int]]]) -> dict:
    """Over the rows (left-out family, its (successes, episodes), the trained families' pooled
    held-out (successes, episodes)) of a leave-out study: the mean and the minimum over
    left-out families of their success rate (seeds pooled within a family first), and the
    mean over rows of the trained families' held-out success rate."""
    per_family: dict[str, list[int]] = {}
    for family, (k, n), _ in rows:
        acc = per_family.setdefault(family, [0, 0])
        acc[0] += k
        acc[1] += n
    rates = {f: k / n for f, (k, n) in per_family.items()}
    worst = min(rates, key=rates.get)
    trained = [k / n for _, _, (k, n) in rows]
    return {
        "mean_left_out": sum(rates.values()) / len(rates),
        "min_left_out": rates[worst],
        "min_family": worst,
        "mean_trained_held_out": sum(trained) / len(trained),
    }


def leave_out_table(rows: Sequence[tuple[str, int, tuple[int, int], tuple[int, int]]]) -> str:
    """Markdown over left-out families: rows (family, seed, left-out and trained pooled
    (successes, episodes)), then the mean and minimum lines."""
    lines = ["| left-out family | training seed | on the left-out family | trained families, "
             "pooled held-out seeds |", "|---|---:|---|---|"]  # fmt: skip
    for family, seed, left, held in rows:
        lines.append(f"| {family} | {seed} | {_count(*left)} | {_count(*held)} |")
    s = leave_out_summary([(f, left, held) for f, _, left, held in rows])
    lines.append(f"| **mean over left-out families** | | **{s['mean_left_out']:.0%}** | "
                 f"**{s['mean_trained_held_out']:.0%}** |")  # fmt: skip
    lines.append(f"| minimum over left-out families | | {s['min_left_out']:.0%} "
                 f"({s['min_family']}) | |")  # fmt: skip
    return "\n".join(lines)


# -- the study ---------------------------------------------------------------------------------


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--leave-out", metavar="FAMILY", default=None,
                      help="train on the other --families, evaluate on all")  # fmt: skip
    mode.add_argument("--leave-each-out", action="store_true",
                      help="leave each family of --families out in turn")  # fmt: skip
    p.add_argument("--recipe", choices=sorted(RECIPES), default="fast-finetune")
    p.add_argument("--seeds", type=int, nargs="+", default=[0], help="training seeds")
    p.add_argument("--models", nargs="*", default=[], help="evaluate these instead of training")
    p.add_argument("--out", type=Path, default=Path("runs/heldout"))
    p.add_argument("--train-scenes", default=TRAIN_SCENES, help="default protocol's training set")
    p.add_argument("--train-seeds", default="0-79", help="seeds of each family a leave-out "
                   "job trains on")  # fmt: skip
    p.add_argument("--families", nargs="+", default=None,
                   help=f"evaluated families (default: {' '.join(FAMILIES)}; with a leave-out "
                   "protocol every family)")  # fmt: skip
    p.add_argument("--eval-scenes", default="1000-1049", help="seed range per family")
    p.add_argument("--episodes", type=int, default=50)
    p.add_argument("--eval-seed", type=int, default=0)
    p.add_argument("--env", action="append", default=[], metavar="SECTION__FIELD=VALUE",
                   help="env config field for training and evaluation (repeatable)")  # fmt: skip
    p.add_argument("--stochastic", action="store_true",
                   help="evaluate the trained models with sampled actions (the thesis's test; "
                   "in RECIPE/JOB/eval-seedS-sampled) instead of greedy; planners and "
                   "baselines fly as always")  # fmt: skip
    p.add_argument("--patience", type=patience_setting(), default=None,
                   metavar="STEPS|off", help="evaluate the trained models with their patience "
                   "bounded at STEPS steps without descending, or off: unbounded (safeland "
                   "evaluate --patience; in RECIPE/JOB/eval-seedS-patienceSTEPS); planners "
                   "and baselines fly as always")  # fmt: skip
    p.add_argument("--no-baselines", action="store_true")
    p.add_argument("--ray", nargs="?", const="local", default=None, metavar="ADDRESS",
                   help="train the models as Ray Tune trials: on this machine, or on the Ray "
                   "cluster at ADDRESS (e.g. auto)")  # fmt: skip
    p.add_argument("--scene-store", default=None, metavar="DIR",
                   help="folder keeping the generated family scenes, so that each stage and "
                   "evaluation reads them instead of generating them again (default: OUT/scenes;"
                   " 'none': generate every time)")  # fmt: skip
    p.add_argument("--segmenter-train", action="append", default=[], metavar="FIELD=VALUE",
                   help="a training field of a segmenter recipe's detector, as safeland "
                   "train-segmenter --train takes it, e.g. augment__gamma=0.5 (repeatable; "
                   "steps are the recipe's)")  # fmt: skip
    p.add_argument("--no-progress", action="store_true", help="no training progress bars")
    args = p.parse_args(argv)
    args.segmenter_training = None
    if args.segmenter_train:
        if not RECIPES[args.recipe].trains_segmenter:
            p.error(
                f"--segmenter-train: recipe {args.recipe!r} trains no detector; one of "
                f"{sorted(n for n, r in RECIPES.items() if r.trains_segmenter)} does"
            )
        try:
            args.segmenter_training = segmenter_training(
                args.segmenter_train,
                flag="--segmenter-train",
                reserved="{key} is set by the recipe",
            )
        except ConfigError as exc:
            p.error(str(exc))
    if args.scene_store is None:
        args.scene_store = args.out / "scenes"
    elif args.scene_store == "none":
        args.scene_store = None
    if args.families is None:
        leave = args.leave_out is not None or args.leave_each_out
        args.families = family_names() if leave else list(FAMILIES)
    return args


def _report_plan(args, jobs, evals, config) -> None:
    states = []
    for job in jobs:
        if job.model is None:
            tj = train_job(job, args, config)
            recipe = RECIPES[args.recipe]
            runs = recipe.run_dirs(tj)
            done = sum(run_state(r, job.scenes) == "done" for r in runs)
            model = "model there" if recipe.model(tj).is_file() else "model to make"
            runs_done = f"{done} of {len(runs)} training runs done, " if runs else ""
            states.append(f"  {job.label}: {runs_done}{model}")
    done = sum(reuse_summary(e, args) is not None for job_evals in evals for e in job_evals)
    total = sum(len(e) for e in evals)
    _log(f"plan: {len(jobs)} models x {len(args.families)} families, recipe {args.recipe}; "
         f"{done} of {total} evaluations done")  # fmt: skip
    for line in states:
        _log(line)


@dataclass(frozen=True)
class RayJob:
    """One model's training (every run of its recipe) as a Ray Tune trial (``--ray``,
    :mod:`safeland.train.ray_tune`): a trial that dies is retried and resumes each run from
    its run directory, as a rerun of the benchmark does."""

    name: str
    recipe: str
    job: TrainJob

    @property
    def out(self) -> Path:
        return self.job.out

    def run(self, progress: bool = False, on_checkpoint: Callable | None = None) -> None:
        RECIPES[self.recipe].train(dataclasses.replace(self.job, progress=progress))


def train_on_ray(args: argparse.Namespace, jobs: Sequence[Job], config: EnvConfig) -> None:
    """Train every job's model as one Ray Tune trial, on this machine (``--ray``) or the
    cluster at ``--ray ADDRESS``; each trial reserves the ``fast`` preset's threads (every
    recipe trains its networks)."""
    from ray import cloudpickle

    from safeland.train.presets import train_preset
    from safeland.train.ray_tune import run_jobs_on_ray

    if __name__ != "__main__":  # imported from a file: Ray's workers cannot import it by name
        cloudpickle.register_pickle_by_value(sys.modules[__name__])
    todo = [RayJob(f"{j.name}-seed{j.seed}", args.recipe, train_job(j, args, config))
            for j in jobs if j.model is None]  # fmt: skip
    fast = train_preset("fast")
    threads = max(fast.torch_threads, fast.numba_threads, 1)
    address = None if args.ray == "local" else args.ray
    _log(f"training {len(todo)} models as Ray Tune trials ({address or 'local Ray'})")
    run_jobs_on_ray(todo, args.out / "tune", cpus_per_job=threads, address=address)


def run_study(args: argparse.Namespace) -> dict:
    """Train and evaluate what :func:`plan_jobs` plans, reusing what is done; the rows of
    the tables (``models``, ``baselines``)."""
    config = EnvConfig().replace(**parse_env_overrides(args.env))
    jobs = plan_jobs(args)
    evals = [plan_evaluations(job, args, config) for job in jobs]  # checks disjointness first
    _report_plan(args, jobs, evals, config)
    if args.ray is not None:
        train_on_ray(args, jobs, config)  # the loop below then finds every run done
    recipe = RECIPES[args.recipe]
    for i, (job, job_evals) in enumerate(zip(jobs, evals, strict=True), 1):
        if job.model is None:
            _log(f"[{i}/{len(jobs)}] {job.label}: recipe {recipe.name} on {job.scenes}")
            recipe.train(train_job(job, args, config))
        for ev in job_evals:
            s = run_evaluation(ev, args, config)
            _log(f"[{i}/{len(jobs)}] {job.label} on {ev.scene}: {s['successes']}/"
                 f"{s['episodes']}")  # fmt: skip
    baselines, companions = [], []
    for job, job_evals in zip(jobs, evals, strict=True):
        if job.model is not None or recipe.companions is None:
            continue
        tj = train_job(job, args, config)
        for label, agent in recipe.companions(tj).items():
            base = tj.out / f"eval-seed{job.seed}-{label}"
            row = [Evaluation(agent, ev.family, ev.scene, base / ev.family)
                   for ev in job_evals]  # fmt: skip
            for ev in row:
                s = run_evaluation(ev, args, config)
                _log(f"{job.label} {label} on {ev.scene}: {s['successes']}/{s['episodes']}")
            trained = set(parse_scene_set(job.scenes).families)
            baselines.append((f"{job.label} {label}", trained, row))
            companions.append((job, label, trained, job_evals, row))
    for name in () if args.no_baselines else BASELINES:
        row = [Evaluation(name, f, f"{f}:{args.eval_scenes}", args.out / "baselines" / name / f)
               for f in args.families]  # fmt: skip
        for ev in row:
            s = run_evaluation(ev, args, config)
            _log(f"{name} on {ev.scene}: {s['successes']}/{s['episodes']}")
        baselines.append((name, None, row))
    models = [(job, parse_scene_set(job.scenes).families.keys(), e)
              for job, e in zip(jobs, evals, strict=True)]  # fmt: skip
    return {"jobs": jobs, "models": models, "baselines": baselines, "companions": companions}


def print_tables(args: argparse.Namespace, study: dict) -> None:
    recipe = RECIPES[args.recipe]
    what = "given models" if args.models else f"recipe {recipe.name} ({recipe.description})"
    if args.segmenter_train and not args.models:
        what += f", its detector with --segmenter-train {' '.join(args.segmenter_train)}"
    print(f"\nsuccesses of {args.episodes} (Wilson 95 %), scenes FAMILY:{args.eval_scenes}, "
          f"--seed {args.eval_seed}; {what}")  # fmt: skip
    rows = [(job.label, set(fams), e) for job, fams, e in study["models"]]
    print(model_table(rows + study["baselines"]))
    left_rows = []
    for job, fams, e in study["models"]:
        if job.left_out is not None:
            held, left = pooled(e, set(fams))
            left_rows.append((job.left_out, job.seed, left, held))
    if left_rows:
        print(f"\nleave one family out, trained on seeds {args.train_seeds} of the others:")
        print(leave_out_table(left_rows))
    if study["companions"]:
        print("\nthe policy against its planner on the same episodes (paired):")
        print(paired_table(study["companions"]))
    config = EnvConfig().replace(**parse_env_overrides(args.env))
    for job in study["jobs"]:
        if job.model is None:
            tj = train_job(job, args, config)
            figures = [training_figures(r) for r in recipe.run_dirs(tj)]
            if recipe.model_file is not None:
                figures.append(segmenter_figures(recipe.model(tj)))
            print(f"{job.label}: " + "; ".join(figures))


def paired_table(companions: Sequence[tuple]) -> str:
    """Markdown: each job's model against its companion (``explicit-learned`` on the job's
    segmenter) on the same episodes, on the trained families' held-out seeds and on the
    left-out family, then pooled over the jobs
    (:func:`safeland.evaluation.compare.paired_comparison`)."""
    from safeland.evaluation.compare import paired_comparison
    from safeland.evaluation.results import paired_cell, read_result

    def cell(pairs: list) -> str:
        if not pairs:
            return "-"
        r = paired_comparison(pairs)
        wins, base = r["both"] + r["only_this"], r["both"] + r["only_baseline"]
        return f"{wins} vs {base} of {r['episodes']}: {paired_cell(r)}"

    lines = ["| model | against | trained families, held-out seeds | left-out family |",
             "|---|---|---|---|"]  # fmt: skip
    pooled_held, pooled_left = [], []
    for job, label, trained, model_evals, companion_evals in companions:
        held, left = [], []
        for m, c in zip(model_evals, companion_evals, strict=True):
            pair = (read_result(m.out), read_result(c.out))
            (held if m.family in trained else left).append(pair)
        pooled_held += held
        pooled_left += left
        lines.append(f"| {job.label} | {label} | {cell(held)} | {cell(left)} |")
    if len(companions) > 1:
        lines.append(f"| pooled | | {cell(pooled_held)} | {cell(pooled_left)} |")
    return "\n".join(lines)


def training_figures(run_dir: Path) -> str:
    """A finished training run's steps, wall time and speed, from its ``run.json``."""
    record = json.loads((run_dir / "run.json").read_text())
    if record.get("method") == "dagger":
        fin = record["finished"]
        seg_wall = record.get("segmenter_meta", {}).get("wall_s", 0.0)
        return (
            f"segmenter {seg_wall:,.0f} s + {run_dir.name} {fin['states']:,} labelled states in "
            f"{fin['wall_s']:,.0f} s (total {seg_wall + fin['wall_s']:,.0f} s)"
        )
    seg = record["segments"]
    wall = sum(x.get("wall_s", 0.0) for x in seg)
    steps = record["finished"]["num_timesteps"]
    return (
        f"{run_dir.name} {steps:,} steps in {wall:,.0f} s ({steps / max(wall, 1e-9):,.0f} steps/s)"
    )


def segmenter_figures(path: Path) -> str:
    """A segmenter file's training steps and wall time, from its recorded meta."""
    from safeland.agents.detector import load_segmenter

    meta = load_segmenter(path)[1]
    return f"{path.name} {meta.get('steps', '?')} steps in {meta.get('wall_s', 0.0):,.0f} s"


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    with use_scene_store(args.scene_store):
        study = run_study(args)
    print_tables(args, study)
    return 0


if __name__ == "__main__":
    sys.exit(main())
