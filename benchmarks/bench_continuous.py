"""The continuous task against the lattice one: success, touchdown speeds and smoothness.

Evaluates agents of both tasks on the same 50 checkerboard episodes (evaluation seed 0):
the lattice task's (a lattice model, by default the shipped ``fast-checkerboard-64.zip``,
and the explicit-lsd and just-land baselines) without wind, which lattice moves do not feel,
and the continuous task's (``--continuous-model``, and the continuous baselines) in the
``breeze`` wind (``--wind calm`` for none). Prints per agent the success count with its
Wilson 95 % interval, the touchdown speeds (median and 95th percentile) and, over successful
episodes, the median path length and mean squared jerk (one step = one 0.1 s control period
for both tasks, :mod:`safeland.evaluation.smoothness`).

    python benchmarks/bench_continuous.py [--continuous-model runs/c/model.zip] [--episodes 50]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from safeland.agents import make_agent
from safeland.config import EnvConfig, EvaluationConfig
from safeland.evaluation import evaluate
from safeland.evaluation.smoothness import smoothness_summary

SHIPPED = Path(__file__).resolve().parents[1] / "src/safeland/data/fast-checkerboard-64.zip"


def row(task: str, name: str, agent, cfg: EnvConfig, ev: EvaluationConfig) -> str:
    result = evaluate(agent, cfg, ev, progress=False, name=name)
    s = result.summary()
    lo, hi = s["ci95"]
    speeds = s.get("touchdown_speed") or {}
    smooth = smoothness_summary(result, cfg.dynamics.period)

    def num(d, key, fmt):
        return fmt.format(d[key]) if d.get(key) is not None else "-"

    return (
        f"| {task} | {name} | {s['successes']}/{s['episodes']} | [{lo:.2f}, {hi:.2f}] | "
        f"{s['outcomes'].get('crash', 0)} | "
        f"{num(speeds, 'vertical_median', '{:.2f}')} / {num(speeds, 'vertical_p95', '{:.2f}')} | "
        f"{num(speeds, 'horizontal_median', '{:.2f}')} / "
        f"{num(speeds, 'horizontal_p95', '{:.2f}')} | "
        f"{num(smooth, 'path_length_median', '{:.1f}')} | "
        f"{num(smooth, 'mean_squared_jerk_median', '{:,.1f}')} |"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lattice-model", default=str(SHIPPED), help="lattice SB3 model zip")
    parser.add_argument("--continuous-model", default=None, help="continuous SB3 model zip")
    parser.add_argument("--wind", default="breeze", help="wind preset of the continuous task")
    parser.add_argument("--episodes", type=int, default=50)
    args = parser.parse_args()
    ev = EvaluationConfig(episodes=args.episodes, num_envs=min(50, args.episodes))
    lattice = EnvConfig().replace(reward="fast")
    continuous = EnvConfig().replace(motion__action_space="continuous", wind=args.wind,
                                     reward="continuous")  # fmt: skip
    print(
        "| task | agent | successes | Wilson 95 % | crashes | touchdown down m/s (median / "
        "p95) | sideways m/s (median / p95) | path length m (median) | mean sq. jerk "
        "(m/s^3)^2 (median) |"
    )
    print("|---|---|---:|---|---:|---|---|---:|---:|")
    agents = [("lattice", "explicit-lsd", lattice), ("lattice", "just-land", lattice)]
    if args.lattice_model:
        agents.insert(0, ("lattice", args.lattice_model, lattice))
    agents += [(f"continuous ({args.wind})", n, continuous) for n in ("explicit-lsd", "just-land")]
    if args.continuous_model:
        agents.insert(3, (f"continuous ({args.wind})", args.continuous_model, continuous))
    for task, spec, cfg in agents:
        print(row(task, Path(spec).stem, make_agent(spec, cfg), cfg, ev), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
