"""Train the ``fast`` preset on the checkerboard at 64 x 64 for several seeds; print, per seed,
the success rate over 50 evaluation episodes (Wilson 95 % interval), the wall time, the CPU
time and the end-to-end env steps/s (rollouts plus updates).

    PYTHONPATH=src python benchmarks/bench_train.py --seeds 0 1 2 --out runs/bench-fast

The peer figure printed beside it is the thesis's: 15,000 samples in about 8 hours on a Titan
RTX (thesis 5.1), i.e. about 0.5 env steps/s. Run it at normal priority on an idle machine;
the CPU column shows how much of the 2 cores the run actually got.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from safeland.config import EnvConfig
from safeland.envs.vector import LandingVectorEnv
from safeland.train.presets import train_preset
from safeland.train.run import load_checkpoint, train

THESIS_STEPS_PER_S = 15_000 / (8 * 3600)


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion."""
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return centre - half, centre + half


def success_over(model, episodes: int, seed: int) -> tuple[int, dict[str, int]]:
    """Deterministic policy on ``episodes`` episodes (no early termination), one batch."""
    env = LandingVectorEnv(episodes, config=EnvConfig().replace(reward="fast"))
    obs, _ = env.reset(seed=seed)
    done = np.zeros(episodes, dtype=bool)
    outcomes: dict[str, int] = {}
    wins = 0
    while not done.all():
        actions, _ = model.predict(obs, deterministic=True)
        obs, _, term, trunc, info = env.step(actions)
        ended = ~done & (term | trunc)
        wins += int(info["is_success"][ended].sum())
        for o in info["outcome"][ended]:
            outcomes[str(o)] = outcomes.get(str(o), 0) + 1
        done |= ended
    return wins, outcomes


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--out", type=Path, default=Path("runs/bench-fast"))
    parser.add_argument("--total-steps", type=int, default=None)
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--eval-seed", type=int, default=10_000)
    args = parser.parse_args(argv)
    preset = train_preset("fast")
    rows = []
    for seed in args.seeds:
        out = args.out / f"seed{seed}"
        cpu0 = time.process_time()
        result = train(preset, out, seed=seed, total_steps=args.total_steps, progress=False)
        cpu = time.process_time() - cpu0
        model = load_checkpoint(result.model_path)
        wins, outcomes = success_over(model, args.episodes, args.eval_seed)
        lo, hi = wilson(wins, args.episodes)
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
    print("| seed | success (50 episodes) | Wilson 95 % | wall time | CPU time | env steps/s |")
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
