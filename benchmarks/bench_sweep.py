"""Throughput of a sweep: 2 trials side by side at 1 thread each (``safeland sweep`` on a
local Ray with 2 CPUs) against the same 2 trials one after the other at 1 thread, both on the
serial path without Ray (:func:`safeland.train.sweep.run_trial` in a loop, the peer) and on a
local Ray with 1 CPU; prints the wall times, each run's training time and steps/s, and the
ratios (target >= 1.6x on a 2-core machine).

    PYTHONPATH=src python benchmarks/bench_sweep.py --steps 100000 --out runs/bench-sweep

Each trial trains the ``fast`` preset (torch and numba at 1 thread) on the checkerboard for
``--steps`` env steps and flies ``--episodes`` evaluation episodes; a Ray half's wall time
includes starting Ray and its trial processes. The load average before each half is printed:
other work on the machine takes cores from the side-by-side half first.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from safeland.train.sweep import SweepDir, read_sweep_file, run_sweep, run_trial


def _spec(out: Path, steps: int, episodes: int) -> Path:
    path = out / "sweep.yaml"
    path.write_text(
        "name: bench-sweep\n"
        f"train: {{preset: fast, total_steps: {steps}}}\n"
        "axes: {seed: [0, 1]}\n"
        f"evaluate: {{episodes: {episodes}, num_envs: {episodes}}}\n"
        "resources: {threads: 1, max_failures: 0}\n"
    )
    return path


def _runs(root: Path) -> list[tuple[float, float]]:
    """(training wall s, steps/s) of each trial of the sweep in ``root``."""
    where = SweepDir(root)
    out = []
    for trial in where.read().trials:
        record = json.loads((where.run_dir(trial) / "run.json").read_text())
        seg = record["segments"][-1]
        out.append((seg["wall_s"], seg["steps_per_s"]))
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=100_000, help="env steps per trial")
    p.add_argument("--episodes", type=int, default=20, help="evaluation episodes per trial")
    p.add_argument("--out", type=Path, default=Path("runs/bench-sweep"))
    args = p.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=False)
    spec = _spec(args.out, args.steps, args.episodes)

    sweep = read_sweep_file(spec)
    halves = []

    load = os.getloadavg()[0]
    root = args.out / "serial"
    SweepDir(root).prepare(sweep, resume=False)
    t0 = time.perf_counter()
    for trial in sweep.trials:
        run_trial(trial, root)
    halves.append(("one after the other (no Ray)", time.perf_counter() - t0, root, load))

    for name, cpus in (("one after the other (Ray Tune, 1 CPU)", 1),
                       ("side by side (Ray Tune, 2 CPUs)", 2)):  # fmt: skip
        load, root = os.getloadavg()[0], args.out / f"ray-{cpus}cpu"
        t0 = time.perf_counter()
        outcome = run_sweep(spec, root, num_cpus=cpus, verbose=0)
        if outcome.failed:
            raise SystemExit(f"trials failed: {outcome.failed}")
        halves.append((name, time.perf_counter() - t0, root, load))
        print(f"{name}: {halves[-1][1]:.1f} s", file=sys.stderr, flush=True)

    print(f"\n2 trials of {args.steps:,} steps (fast preset, 1 torch + 1 numba thread each), "
          f"{args.episodes} evaluation episodes each")  # fmt: skip
    print("| mode | wall time | training per run | env steps/s per run | load before |")
    print("|---|---:|---|---|---:|")
    for name, wall, root, load in halves:
        runs = _runs(root)
        trains = ", ".join(f"{w:.0f} s" for w, _ in runs)
        speeds = ", ".join(f"{s:,.0f}" for _, s in runs)
        print(f"| {name} | {wall:.1f} s | {trains} | {speeds} | {load:.1f} |")
    side = halves[-1][1]
    print(
        f"\nspeed-up side by side: {halves[0][1] / side:.2f}x against the serial path, "
        f"{halves[1][1] / side:.2f}x against Ray with 1 CPU (target >= 1.6x)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
