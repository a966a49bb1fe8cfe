"""Run training jobs as Ray Tune trials: on this machine by default, on a Ray cluster with an
address (``ray start --head`` / ``ray start --address``, or Ray's cluster launcher).

A *job* is what :func:`safeland.train.jobs.run_jobs` runs in local processes, e.g. a
:class:`~safeland.train.jobs.TrainJob`: a unique ``name``, its directory ``out`` and
``run(progress=..., on_checkpoint=...)``, which trains (or resumes, or reuses a finished
run) and calls ``on_checkpoint(steps)`` after each checkpoint of a run directory ``out``
(:func:`safeland.train.run.train`'s hook); what it returns is reported to Tune when it is a
mapping of metrics. Each job becomes one Tune trial of one grid:

- resources: each trial reserves ``cpus_per_job`` CPUs (its torch and numba threads), so Ray
  runs as many side by side as the machine or cluster has room for;
- checkpoints: each of the run's atomic checkpoints (``checkpoint.zip``, ``checkpoint.json``
  and ``run.json``) is handed to Tune with ``tune.report(..., checkpoint=...)``; a trial that
  dies is started again (``FailureConfig(max_failures)``) and first restores the newest of
  Tune's checkpoint (``tune.get_checkpoint``) and its run directory's, then resumes, so its
  step count continues (a run killed before its first checkpoint starts again; a job that
  reports no checkpoints, such as a multi-stage recipe, resumes from its own directories);
- a driver that was killed continues with ``resume=True`` (``Tuner.restore``): finished
  trials are kept, unfinished and failed ones are run again from their checkpoints. A job
  whose run is finished skips its training whatever Tune remembers, so nothing finished is
  computed twice;
- scenes: a scene store active in the driver (``--scene-store DIR``,
  :func:`~safeland.sim.scenes.store.use_scene_store`) is the trials' store too, so the
  trials of a study read the family scenes one of them generated instead of generating them
  each (on a cluster, a folder every machine mounts: files are written atomically).

Tune keeps its experiment state in ``storage`` (``tune/`` of a sweep directory; its
``tuner.pkl`` is Ray's own file, written and read only by Ray). Every path must be on a file
system all of the cluster's machines mount at the same place.

Ray is imported only here (``pip install 'safeland[ray]'``).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from safeland.config import MAX_RECORD_BYTES, load_json, read_user_text
from safeland.train.run import CHECKPOINT, CHECKPOINT_META, MODEL, RUN_FILE

__all__ = [
    "Job",
    "RayOutcome",
    "require_ray",
    "start_ray",
    "run_on_ray",
    "run_jobs_on_ray",
    "run_job",
    "trial_scene_store",
    "CHECKPOINT_FILES",
]

CHECKPOINT_FILES = (CHECKPOINT, CHECKPOINT_META, RUN_FILE)
"""The files of a run directory one checkpoint consists of (:mod:`safeland.train.run`)."""


class Job(Protocol):
    """One training job (see the module docstring)."""

    name: str
    out: Path

    def run(self, progress: bool = ..., *, on_checkpoint: Callable[[int], None]) -> Any: ...


@dataclass
class RayOutcome:
    """What :func:`run_on_ray` ran: the last metrics of each finished job, the error of each
    failed one."""

    results: dict[str, dict[str, Any]] = field(default_factory=dict)
    failed: dict[str, str] = field(default_factory=dict)


def require_ray() -> None:
    """Raise ImportError naming the extra when Ray Tune is not installed."""
    try:
        import ray  # noqa: F401
        from ray import tune  # noqa: F401
    except ImportError as exc:
        raise ImportError(f"sweeps run on Ray Tune ({exc}): pip install 'safeland[ray]'") from None


def _source_root() -> str:
    """The folder the imported ``safeland`` package lives in (a source tree's ``src``)."""
    import safeland

    return str(Path(safeland.__file__).resolve().parent.parent)


def start_ray(address: str | None = None, num_cpus: int | None = None) -> bool:
    """Connect to the Ray cluster at ``address``, or start Ray on this machine with
    ``num_cpus`` CPUs (default all of them) whose workers import the same ``safeland`` as
    this process. Returns whether it connected (False: Ray was already initialised)."""
    require_ray()
    import ray

    if ray.is_initialized():
        return False
    if address is not None:
        if num_cpus is not None:
            raise ValueError("--cpus applies to a local Ray only; a cluster has its own CPUs")
        ray.init(address=address)
        return True
    cpus = num_cpus if num_cpus is not None else os.cpu_count() or 1
    if not isinstance(cpus, int) or cpus < 1:
        raise ValueError(f"--cpus must be an integer >= 1, got {cpus!r}")
    path = os.pathsep.join(p for p in (_source_root(), os.environ.get("PYTHONPATH")) if p)
    ray.init(num_cpus=cpus, include_dashboard=False,
             runtime_env={"env_vars": {"PYTHONPATH": path}})  # fmt: skip
    return True


def _steps(path: Path) -> int:
    """The step count of a ``checkpoint.json`` (-1 when there is none)."""
    try:
        text = read_user_text(path, MAX_RECORD_BYTES, "checkpoint file")
        return int(load_json(text)["num_timesteps"])
    except (OSError, ValueError, KeyError, TypeError):
        return -1


def _report_checkpoint(run_dir: Path, steps: int) -> None:
    """Hand the run's checkpoint files to Tune as one checkpoint of ``steps`` steps."""
    from ray import tune

    with tempfile.TemporaryDirectory(prefix="safeland-ckpt-") as tmp:
        for name in CHECKPOINT_FILES:
            shutil.copy2(run_dir / name, Path(tmp) / name)
        tune.report({"num_timesteps": steps}, checkpoint=tune.Checkpoint.from_directory(tmp))


def _restore_checkpoint(run_dir: Path) -> None:
    """Put Tune's latest checkpoint of this trial into ``run_dir`` when it is newer than the
    run directory's own (e.g. a run directory lost with its machine); clear a run that was
    stopped before its first checkpoint (nothing in it to keep), so that it starts again."""
    from ray import tune

    if (run_dir / MODEL).is_file():
        return
    from safeland.train.jobs import clear_unstarted_run

    checkpoint = tune.get_checkpoint()
    if checkpoint is None:
        clear_unstarted_run(run_dir)
        return
    from safeland.train.callbacks import atomic_save

    with checkpoint.as_directory() as folder:
        folder = Path(folder)
        if _steps(folder / CHECKPOINT_META) <= _steps(run_dir / CHECKPOINT_META):
            return
        run_dir.mkdir(parents=True, exist_ok=True)
        for name in CHECKPOINT_FILES:
            data = (folder / name).read_bytes()
            atomic_save(lambda f, data=data: f.write(data), run_dir / name)


def run_job(job: Job, scene_store: str | None, on_checkpoint: Callable[[int], None]) -> Any:
    """``job.run`` as a trial runs it: without a progress line, its family scenes kept in
    the store at ``scene_store`` (an absolute folder; None: no store) as the driver's were."""
    from safeland.sim.scenes.store import use_scene_store

    with use_scene_store(scene_store):
        return job.run(progress=False, on_checkpoint=on_checkpoint)


def _trainable(config: dict[str, Any], jobs: dict[str, Job], scene_store: str | None) -> None:
    """One Tune trial: restore, run the job reporting each checkpoint, report its metrics."""
    from ray import tune

    job = jobs[config["job"]]
    run_dir = Path(job.out)
    _restore_checkpoint(run_dir)
    result = run_job(job, scene_store, lambda n: _report_checkpoint(run_dir, n))
    tune.report({**(result if isinstance(result, dict) else {}), "finished": 1})


def _trial_name(trial: Any) -> str:
    return str(trial.config["job"])


def _cluster_cpus() -> float:
    import ray

    return float(ray.cluster_resources().get("CPU", 0))


def _tuner(jobs: dict[str, Job], storage: Path, cpus_per_job: int, max_failures: int,
           resume: bool, verbose: int, scene_store: str | None):  # fmt: skip
    from ray import tune

    trainable = tune.with_resources(
        tune.with_parameters(_trainable, jobs=jobs, scene_store=scene_store),
        {"cpu": cpus_per_job},
    )
    if resume and tune.Tuner.can_restore(str(storage)):
        return tune.Tuner.restore(str(storage), trainable=trainable, resume_errored=True)
    return tune.Tuner(
        trainable,
        param_space={"job": tune.grid_search(list(jobs))},
        tune_config=tune.TuneConfig(
            trial_name_creator=_trial_name, trial_dirname_creator=_trial_name
        ),
        run_config=tune.RunConfig(
            name=storage.name,
            storage_path=str(storage.parent),
            failure_config=tune.FailureConfig(max_failures=max_failures),
            checkpoint_config=tune.CheckpointConfig(num_to_keep=1),
            verbose=verbose,
        ),
    )


def trial_scene_store() -> str | None:
    """The active scene store's folder as an absolute path (Tune runs each trial in a
    directory of its own), or None."""
    from safeland.sim.scenes.store import active_scene_store

    store = active_scene_store()
    return None if store is None else str(store.root.resolve())


def run_on_ray(
    jobs: Sequence[Job],
    storage: str | Path,
    *,
    cpus_per_job: int = 1,
    max_failures: int = 3,
    resume: bool = False,
    address: str | None = None,
    num_cpus: int | None = None,
    verbose: int = 1,
) -> RayOutcome:
    """Run ``jobs`` as the trials of one Tune grid whose state lives in ``storage`` (see the
    module docstring); Ray is started here (:func:`start_ray`) unless it already runs, and
    shut down again if it was started here. The trials keep their family scenes in the
    scene store active here (:func:`~safeland.sim.scenes.store.use_scene_store`), if any."""
    names = [job.name for job in jobs]
    if len(set(names)) != len(names):
        raise ValueError(f"job names must be distinct, got {names}")
    storage = Path(storage).resolve()
    scene_store = trial_scene_store()
    started = start_ray(address, num_cpus)
    try:
        cpus = _cluster_cpus()
        if cpus_per_job > cpus:
            raise ValueError(
                f"resources.threads must be at most the {cpus:g} CPUs Ray has, got "
                f"{cpus_per_job} (no trial could start)"
            )
        grid = _tuner({j.name: j for j in jobs}, storage, cpus_per_job, max_failures,
                      resume, verbose, scene_store).fit()  # fmt: skip
        outcome = RayOutcome()
        for result in grid:
            name = result.config["job"]
            if result.error is not None:
                outcome.failed[name] = " ".join(str(result.error).split())[:500]
            else:
                outcome.results[name] = dict(result.metrics or {})
        return outcome
    finally:
        if started:
            import ray

            ray.shutdown()


def run_jobs_on_ray(
    jobs: Sequence[Job],
    storage: str | Path,
    *,
    cpus_per_job: int = 1,
    address: str | None = None,
    num_cpus: int | None = None,
    max_failures: int = 3,
) -> list[Path]:
    """:func:`safeland.train.jobs.run_jobs` on Ray: every job (finished ones reused) as a
    trial reserving ``cpus_per_job`` CPUs (its threads), on this machine or the cluster at
    ``address``, in a fresh Tune experiment under ``storage`` (the jobs' own directories
    carry a rerun). Raises RuntimeError naming the jobs that failed ``max_failures`` + 1
    times; returns the jobs' directories in order."""
    import time

    jobs = list(jobs)
    experiment = Path(storage) / time.strftime("%Y%m%d-%H%M%S")
    outcome = run_on_ray(jobs, experiment, cpus_per_job=cpus_per_job, max_failures=max_failures,
                         address=address, num_cpus=num_cpus)  # fmt: skip
    if outcome.failed:
        name, error = next(iter(outcome.failed.items()))
        raise RuntimeError(f"{len(outcome.failed)} training jobs failed on Ray, first {name}: "
                           f"{error}")  # fmt: skip
    return [Path(j.out) for j in jobs]
