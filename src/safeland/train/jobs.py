"""Training runs as jobs: one run directory each, run here or side by side in worker processes.

A :class:`TrainJob` is everything :func:`safeland.train.run.train` needs for one run. Running a
job is idempotent: a finished run (``model.zip`` present) is reused, an interrupted one resumes
from its ``checkpoint.zip``, a new one starts. :func:`run_jobs` runs a list of jobs, one after
the other (``workers=1``) or in ``workers`` local processes at once; each run is the same either
way (its own seed, its own single-threaded torch), so a study's numbers do not depend on how
it was scheduled. Studies (``safeland reproduce``, ``benchmarks/bench_heldout.py``) build their
runs as jobs.

With ``workers > 1`` one progress bar counts the env steps of all jobs together; each worker's
runs report their step counts to it after every PPO rollout.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from safeland.config import EnvConfig, RewardConfig
from safeland.train.presets import TrainPreset
from safeland.train.run import CHECKPOINT as _CHECKPOINT
from safeland.train.run import MODEL as _MODEL
from safeland.train.run import RUN_FILE as _RUN
from safeland.train.run import read_run_record

__all__ = ["TrainJob", "run_jobs", "default_workers", "available_cores", "clear_unstarted_run"]


@dataclass(frozen=True)
class TrainJob:
    """One training run into ``out`` (see :func:`safeland.train.run.train` for the fields)."""

    out: Path
    preset: TrainPreset
    reward: str | RewardConfig | None
    seed: int
    total_steps: int
    config: EnvConfig | None = None
    mobilenet_weights: str | None = None
    segmenter: str | None = None

    @property
    def name(self) -> str:
        return Path(self.out).name

    def finished(self) -> bool:
        """Whether the run is complete (its ``model.zip`` is written)."""
        return (Path(self.out) / _MODEL).is_file()

    def steps_done(self) -> int:
        """Env steps the run directory already holds: the budget when finished, the last
        checkpoint's steps when interrupted, else 0."""
        if self.finished():
            return self.total_steps
        try:
            return int(read_run_record(self.out).get("checkpoint_steps") or 0)
        except (OSError, ValueError, TypeError):
            return 0

    def run(
        self,
        progress: bool = True,
        on_progress: Callable[[int], None] | None = None,
        on_checkpoint: Callable[[int], None] | None = None,
    ) -> Path:
        """Train, resume or reuse the run; returns its directory. ``on_progress`` and
        ``on_checkpoint`` go to :func:`~safeland.train.run.train`."""
        from safeland.train.run import train

        out = Path(self.out)
        if not self.finished():
            clear_unstarted_run(out)
            train(
                self.preset,
                out,
                reward=self.reward,
                seed=self.seed,
                total_steps=self.total_steps,
                resume=(out / _CHECKPOINT).is_file(),
                config=self.config,
                mobilenet_weights=self.mobilenet_weights,
                segmenter=self.segmenter,
                progress=progress,
                on_progress=on_progress,
                on_checkpoint=on_checkpoint,
            )
        return out


_UNSTARTED_ENTRIES = {_RUN, "tb"}
"""What a run directory holds when its run stopped before its first checkpoint."""


def clear_unstarted_run(run_dir: str | Path) -> bool:
    """Remove ``run_dir`` when it holds a run stopped before its first checkpoint (its
    ``run.json`` and TensorBoard logs only: nothing to resume from, nothing to keep), so the
    run starts again; returns whether it did. Any other content is left for
    :func:`~safeland.train.run.train` to judge."""
    import shutil

    run_dir = Path(run_dir)
    if not (run_dir / _RUN).is_file() or (run_dir / _CHECKPOINT).exists():
        return False
    if not {p.name for p in run_dir.iterdir()} <= _UNSTARTED_ENTRIES:
        return False
    shutil.rmtree(run_dir)
    return True


def available_cores() -> int:
    """CPU cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def default_workers(preset: TrainPreset) -> int:
    """Runs of ``preset`` the cores hold at once: cores // the preset's threads (at least 1)."""
    threads = max(preset.torch_threads, preset.numba_threads, 1)
    return max(1, available_cores() // threads)


_QUEUE: Any = None
"""The parent's progress queue, in a worker process."""


def _init_worker(queue: Any) -> None:
    global _QUEUE
    _QUEUE = queue


def _run_in_worker(job: TrainJob) -> str:
    key = str(job.out)

    def report(steps: int) -> None:
        _QUEUE.put((key, int(steps)))

    job.run(progress=False, on_progress=report)
    return str(job.out)


def run_jobs(
    jobs: Sequence[TrainJob],
    workers: int | None = None,
    progress: bool = True,
    desc: str = "runs",
) -> list[Path]:
    """Run every job (finished ones are reused); returns their directories in order.

    ``workers`` (default :func:`default_workers`) processes run jobs at once; 1 runs them
    here, one after the other, each with its own progress bar. A job that fails stops the
    study: jobs not started are cancelled, jobs running finish (their runs are kept for a
    rerun), then the first failure is raised naming its run directory.
    """
    jobs = list(jobs)
    names = [j.name for j in jobs]
    if len(set(map(str, (j.out for j in jobs)))) != len(jobs):
        raise ValueError(f"two jobs share a run directory: {names}")
    if workers is None:
        workers = min((default_workers(j.preset) for j in jobs), default=1)
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    pending = [j for j in jobs if not j.finished()]
    if workers == 1 or len(pending) <= 1:
        for job in pending:
            job.run(progress=progress)
    else:
        _run_parallel(pending, min(workers, len(pending)), progress, desc)
    return [Path(j.out) for j in jobs]


def _run_parallel(jobs: list[TrainJob], workers: int, progress: bool, desc: str) -> None:
    import multiprocessing as mp
    from concurrent.futures import FIRST_EXCEPTION, ProcessPoolExecutor, wait

    from tqdm.auto import tqdm

    ctx = mp.get_context("spawn")  # no fork of a process holding torch's thread pools
    queue = ctx.Queue()
    steps = {str(j.out): j.steps_done() for j in jobs}  # by run directory: names may repeat
    total = sum(j.total_steps for j in jobs)
    bar = tqdm(total=total, initial=sum(steps.values()), unit="step", desc=desc,
               disable=not progress, dynamic_ncols=True)  # fmt: skip
    started = time.perf_counter()
    with ProcessPoolExecutor(workers, mp_context=ctx, initializer=_init_worker,
                             initargs=(queue,)) as pool:  # fmt: skip
        futures = {pool.submit(_run_in_worker, j): j for j in jobs}
        remaining = set(futures)
        while remaining:
            done, remaining = wait(remaining, timeout=1.0, return_when=FIRST_EXCEPTION)
            for f in done:
                job = futures[f]
                if f.exception() is not None:
                    for other in remaining:
                        other.cancel()
                    bar.close()
                    raise RuntimeError(f"training run {str(job.out)!r} failed: "
                                       f"{f.exception()}") from f.exception()  # fmt: skip
                steps[str(job.out)] = job.total_steps
            _drain(queue, steps)
            finished = sum(f.done() for f in futures)
            wall = time.perf_counter() - started
            note = f"{finished}/{len(jobs)} runs, {workers} at once, {wall:,.0f} s"
            bar.set_postfix_str(note, refresh=False)
            bar.update(sum(steps.values()) - bar.n)
    bar.close()


def _drain(queue: Any, steps: dict[str, int]) -> None:
    """Apply every progress report waiting in ``queue`` to ``steps``."""
    import queue as queue_module

    while True:
        try:
            name, n = queue.get_nowait()
        except queue_module.Empty:
            return
        steps[name] = max(steps.get(name, 0), n)
