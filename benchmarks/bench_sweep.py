"""Throughput of a sweep: 2 trials side by side at 1 thread each (``safeland sweep`` on a
local Ray with 2 CPUs) against the same 2 trials one after the other at 1 thread (the serial
path, no Ray: :func:`safeland.train.sweep.run_trial` in a loop); prints both wall times,
each run's training time and steps/s, and the ratio (target >= 1.6x on a 2-core machine).

    PYTHONPATH=src python benchmarks/bench_sweep.py --steps 100000 --out runs/bench-sweep

Each trial trains the ``fast`` preset (torch and numba at 1 thread) on the checkerboard for
``--steps`` env steps and flies ``--episodes`` evaluation episodes; the parallel wall time
includes starting Ray. The load average before each half is printed: other work on the
machine takes cores from the parallel half first.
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

    load_serial = os.getloadavg()[0]
    serial_root = args.out / "serial"
    sweep = read_sweep_file(spec)
    SweepDir(serial_root).prepare(sweep, resume=False)
    t0 = time.perf_counter()
    for trial in sweep.trials:
        run_trial(trial, serial_root)
    serial = time.perf_counter() - t0
    print(f"serial: {serial:.1f} s", file=sys.stderr, flush=True)

    load_parallel = os.getloadavg()[0]
    t0 = time.perf_counter()
    outcome = run_sweep(spec, args.out / "parallel", num_cpus=2, verbose=0)
    parallel = time.perf_counter() - t0
    if outcome.failed:
        raise SystemExit(f"trials failed: {outcome.failed}")

    print(f"\n2 trials of {args.steps:,} steps (fast preset, 1 torch + 1 numba thread each), "
          f"{args.episodes} evaluation episodes each")  # fmt: skip
    print("| mode | wall time | training per run | env steps/s per run | load before |")
    print("|---|---:|---|---|---:|")
    for name, wall, root, load in (
        ("one after the other (no Ray)", serial, serial_root, load_serial),
        ("side by side (Ray Tune, 2 CPUs)", parallel, args.out / "parallel", load_parallel),
    ):
        runs = _runs(root)
        trains = ", ".join(f"{w:.0f} s" for w, _ in runs)
        speeds = ", ".join(f"{s:,.0f}" for _, s in runs)
        print(f"| {name} | {wall:.1f} s | {trains} | {speeds} | {load:.1f} |")
    print(f"\nspeed-up side by side: {serial / parallel:.2f}x (target >= 1.6x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
