"""Speed of the evaluation protocol, against Stable-Baselines3's ``evaluate_policy``.

For each baseline, prints episodes/s of ``safeland.evaluation.evaluate`` (50 episodes, batch
50, one ``predict`` call per step for the batch, every step recorded) and of the same run one
episode at a time (batch 1), then SB3's ``evaluate_policy`` with the same agent object (it
implements SB3's ``predict``) over ``SB3VecEnv(LandingVectorEnv(50))`` seeded so that its
sub-envs start from the same poses, with the ratio. For the deterministic agents the mean
returns of both must agree (the random agents draw differently: SB3 does not seed them). The
first, untimed run warms the numba caches.

    python benchmarks/bench_evaluate.py [--episodes 50] [--skip-peer]
"""

from __future__ import annotations

import argparse
import time

from safeland.agents import make_agent
from safeland.config import EnvConfig, EvaluationConfig
from safeland.envs import LandingVectorEnv
from safeland.evaluation import evaluate
from safeland.evaluation.seeds import EVALUATION_SEED_OFFSET

AGENTS = ("random", "random-down", "just-land", "explicit-lsd")


def ours(agent_name: str, episodes: int, num_envs: int) -> tuple[float, float]:
    """Episodes/s and mean return of safeland's runner."""
    agent = make_agent(agent_name)
    ev = EvaluationConfig(episodes=episodes, num_envs=num_envs)
    started = time.perf_counter()
    result = evaluate(agent, EnvConfig(), ev, progress=False)
    return episodes / (time.perf_counter() - started), result.summary()["mean_return"]


def peer(agent_name: str, episodes: int) -> tuple[float, float]:
    """Episodes/s and mean return of SB3's evaluate_policy on the same starts."""
    from stable_baselines3.common.evaluation import evaluate_policy

    from safeland.envs.sb3 import SB3VecEnv

    agent = make_agent(agent_name)
    venv = SB3VecEnv(LandingVectorEnv(episodes, observe_safe_mask=agent.needs_safe_mask))
    venv.seed(EVALUATION_SEED_OFFSET)  # sub-env i starts as evaluation episode i of seed 0
    started = time.perf_counter()
    mean_return, _ = evaluate_policy(agent, venv, n_eval_episodes=episodes, warn=False)
    return episodes / (time.perf_counter() - started), float(mean_return)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--skip-peer", action="store_true")
    args = parser.parse_args()
    ours("just-land", 4, 4)  # warm the caches
    print(f"episodes/s (mean return), {args.episodes} episodes on the checkerboard")
    print(
        f"{'agent':>13} {'batched':>19} {'one by one':>11} {'SB3 evaluate_policy':>21} {'ratio':>6}"
    )
    for name in AGENTS:
        batched, ret = ours(name, args.episodes, args.episodes)
        serial, _ = ours(name, min(args.episodes, 10), 1)
        line = f"{name:>13} {batched:7.1f} ({ret:9.1f}) {serial:11.1f}"
        if not args.skip_peer:
            theirs, their_ret = peer(name, args.episodes)
            line += f" {theirs:7.1f} ({their_ret:9.1f}) {batched / theirs:8.2f}"
        print(line)


if __name__ == "__main__":
    main()
