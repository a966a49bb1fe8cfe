"""Train the ``fast`` preset on the checkerboard at 64 x 64 for several seeds; print, per seed,
the success rate over 50 evaluation episodes (the ``safeland evaluate`` protocol; seed 0 flies
the same episodes as the README's baseline table) with its Wilson 95 % interval, the wall
time, the CPU time and the end-to-end env steps/s (rollouts plus updates).

    PYTHONPATH=src python benchmarks/bench_train.py --seeds 0 1 2 --out runs/bench-fast

The peer figure printed beside it is the thesis's: 15,000 samples in about 8 hours on a Titan
RTX (thesis 5.1), i.e. about 0.5 env steps/s. Run it at normal priority on an idle machine;
the CPU column shows how much of the 2 cores the run actually got.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from safeland.agents.sb3 import load_sb3_agent
from safeland.config import EnvConfig, EvaluationConfig
from safeland.evaluation import evaluate
from safeland.train.presets import train_preset
from safeland.train.run import train

THESIS_STEPS_PER_S = 15_000 / (8 * 3600)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--out", type=Path, default=Path("runs/bench-fast"))
    parser.add_argument("--total-steps", type=int, default=None)
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument(
        "--eval-seed",
        type=int,
        default=0,
        help="evaluation seed (as safeland evaluate --seed; 0: the README baselines' episodes)",
    )
    args = parser.parse_args(argv)
    preset = train_preset("fast")
    rows = []
    for seed in args.seeds:
        out = args.out / f"seed{seed}"
        print(f"training seed {seed} into {out} ...", file=sys.stderr, flush=True)
        cpu0 = time.process_time()
        result = train(preset, out, seed=seed, total_steps=args.total_steps, progress=False)
        cpu = time.process_time() - cpu0
        evaluation = EvaluationConfig(episodes=args.episodes, seed=args.eval_seed)
        summary = evaluate(
            load_sb3_agent(result.model_path),
            EnvConfig().replace(reward="fast"),
            evaluation,
            progress=False,
        ).summary()
        wins, (lo, hi) = summary["successes"], summary["ci95"]
        outcomes = {k: v for k, v in summary["outcomes"].items() if v}
        row = {
            "seed": seed,
            "success": wins / args.episodes,
            "wilson95": [round(lo, 3), round(hi, 3)],
            "episodes": args.episodes,
            "outcomes": outcomes,
            "steps": result.num_timesteps,
            "wall_s": round(result.wall_s, 1),
            "cpu_s": round(cpu, 1),
            "steps_per_s": round(result.steps_per_s),
        }
        rows.append(row)
        print(json.dumps(row), flush=True)
    print()
    print(
        f"| seed | success ({args.episodes} episodes) | Wilson 95 % | wall time | CPU time "
        "| env steps/s |"
    )
    print("|---:|---:|---|---:|---:|---:|")
    for r in rows:
        print(
            f"| {r['seed']} | {r['success']:.0%} | [{r['wilson95'][0]:.0%}, {r['wilson95'][1]:.0%}]"
            f" | {r['wall_s']:.0f} s | {r['cpu_s']:.0f} s | {r['steps_per_s']:,} |"
        )
    mean_sps = float(np.mean([r["steps_per_s"] for r in rows]))
    print(
        f"\nthroughput {mean_sps:,.0f} env steps/s vs the thesis's {THESIS_STEPS_PER_S:.2f} "
        f"(ratio {mean_sps / THESIS_STEPS_PER_S:,.0f}x)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
