"""Steps per second of the engine bridges over loopback sockets, beside the built-in backend.

Each backend flies the same random-action episodes (64 x 64 camera); the UnrealCV and AirSim
figures are the round trips of the bridge (client, framing, PNG or raw images, resizing)
against the loopback servers on 127.0.0.1, an upper bound of what a real engine allows.

    PYTHONPATH=src python benchmarks/backends_loopback.py [--steps 600]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from tqdm import tqdm

from safeland.backends.loopback import LoopbackAirSim, LoopbackUnrealCV
from safeland.envs.landing import LandingEnv


def steps_per_second(env: LandingEnv, steps: int, label: str) -> float:
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    env.step(13)  # warm-up
    t0 = time.perf_counter()
    for _ in tqdm(range(steps), desc=label, leave=False):
        _, _, term, trunc, _ = env.step(int(rng.integers(27)))
        if term or trunc:
            env.reset()
    return steps / (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=600)
    parser.add_argument("--rounds", type=int, default=3, help="best of this many rounds")
    args = parser.parse_args()
    with LoopbackUnrealCV(lifetime=3600) as ucv, LoopbackAirSim(lifetime=3600) as asim:
        envs = {
            "builtin": LandingEnv(),
            "unrealcv": LandingEnv(backend="unrealcv", backend_kwargs={"port": ucv.port}),
            "airsim": LandingEnv(backend="airsim", backend_kwargs={"port": asim.port}),
        }
        best = dict.fromkeys(envs, 0.0)
        for r in range(args.rounds):  # interleaved, so machine load hits every backend alike
            for name, env in envs.items():
                rate = steps_per_second(env, args.steps, f"{name} round {r + 1}")
                best[name] = max(best[name], rate)
        for env in envs.values():
            env.close()
    base = best["builtin"]
    print(f"{'backend':<10} {'steps/s':>10} {'ms/step':>9} {'vs builtin':>11}")
    for name, value in best.items():
        print(f"{name:<10} {value:>10.0f} {1000 / value:>9.2f} {value / base:>10.3f}x")


if __name__ == "__main__":
    main()
