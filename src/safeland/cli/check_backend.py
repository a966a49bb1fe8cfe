"""``safeland check-backend SETTINGS``: fly JustLand episodes through an engine backend.

Connects with the settings file's options, runs ``--episodes`` straight-down episodes from
seeded reset poses, and prints each episode's outcome, steps, milliseconds per step and how
often the connection had to be re-dialled. ``--loopback`` first starts the built-in loopback
server of the file's backend on 127.0.0.1 (on a free port), to check the pipeline without an
engine.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("settings", help="settings file (.yaml, .yml or .json)")
    parser.add_argument("--episodes", type=int, default=1, help="episodes to fly (default 1)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    parser.add_argument(
        "--loopback", action="store_true", help="serve the file's backend locally first"
    )


def _dials(backend) -> int:
    if hasattr(backend, "connections"):
        return sum(c.dials for c in backend.connections)
    return backend.connection.dials


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from safeland.backends.connection import BackendConnectionError
    from safeland.backends.settings import load_settings
    from safeland.envs.landing import LandingEnv
    from safeland.sim.motion import DOWN_ACTION

    if args.episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {args.episodes}")
    settings = load_settings(args.settings)
    config = settings.env_config()
    options = settings.options
    server = None
    if args.loopback:
        from safeland.backends.loopback import LoopbackAirSim, LoopbackUnrealCV

        cls = LoopbackUnrealCV if settings.backend == "unrealcv" else LoopbackAirSim
        kwargs = {} if settings.backend == "unrealcv" else {"origin_ned": options.origin_ned}
        server = cls(config, lifetime=3600, **kwargs)
        local = {"host": "127.0.0.1", "port": server.port}
        if settings.backend == "unrealcv":
            local["env_bin"] = None  # the loopback server stands in for the binary
        options = dataclasses.replace(options, **local)
        print(f"loopback {settings.backend} server on 127.0.0.1:{server.port}")
    try:
        env = LandingEnv(config, backend=settings.backend, backend_kwargs={"options": options})
    except BackendConnectionError as exc:
        print(f"safeland check-backend: error: {exc}", file=sys.stderr)
        if server is not None:
            server.stop()
        return 2
    try:
        for k in range(args.episodes):
            env.reset(seed=args.seed + k)
            t0 = time.perf_counter()
            steps = 0
            for _ in tqdm(range(config.task.max_steps), desc=f"episode {k + 1}", leave=False):
                _, reward, term, trunc, info = env.step(DOWN_ACTION)
                steps += 1
                if term or trunc:
                    break
            ms = 1000.0 * (time.perf_counter() - t0) / steps
            print(
                f"episode {k + 1}: {info['outcome']} after {steps} steps, "
                f"l = {info['landable_fraction']:.3f}, {ms:.1f} ms/step, "
                f"{_dials(env.backend)} connection(s) opened so far"
            )
    except BackendConnectionError as exc:
        print(f"safeland check-backend: error: {exc}", file=sys.stderr)
        return 2
    finally:
        env.close()
        if server is not None:
            server.stop()
    return 0
