"""Scene throughput: generation time per family, and env steps/s over one scene vs a set.

    python benchmarks/bench_scenes.py [--envs 256] [--steps 200] [--seeds 5]

Prints the median generation time of each family at the default resolution, the batched
renderer's frames/s over the checkerboard and over a 40-scene set (grouped render, one kernel
call per scene in use), and the vector env's steps/s in both cases, with the set/single ratio.
Then a set of ``--seeds`` scenes of each family generated on one thread and on two
(:meth:`~safeland.sim.scenes.make.SceneCollection.materialise`), and read back from a scene
store (``--scene-store``) in a temporary folder, each as seconds per scene and as a ratio to
one thread. Then the renderer over one scene of each family with its relief drawn
(``camera__relief=True``) against the flat floor, as a ratio.
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from bench_env import reset_poses  # the env's reset distribution, as bench_env draws it
from safeland.config import CameraConfig, EnvConfig
from safeland.envs import LandingVectorEnv
from safeland.sim.camera import render
from safeland.sim.scenes import FAMILIES, family_scene
from safeland.sim.scenes.make import SceneCollection
from safeland.sim.scenes.store import SceneStore


def _best_rate(fn, items: int, repeats: int = 5) -> float:
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return items / best


def bench_store(seeds: int) -> None:
    """Seconds per scene: generated on 1 and on 2 threads, and read back from a store."""

    def names(first: int) -> str:
        return ",".join(f"{f}:{first}-{first + seeds - 1}" for f in FAMILIES)

    n = len(FAMILIES) * seeds
    t = time.perf_counter()
    SceneCollection(names(100)).materialise(workers=1)
    one = (time.perf_counter() - t) / n
    with tempfile.TemporaryDirectory() as folder:
        store = SceneStore(folder)
        t = time.perf_counter()
        SceneCollection(names(200), store=store).materialise(workers=2)
        two = (time.perf_counter() - t) / n
        t = time.perf_counter()
        SceneCollection(names(200), store=store).materialise()
        read = (time.perf_counter() - t) / n
    print(f"{n} family scenes: generated on 1 thread {one * 1e3:.0f} ms a scene, on 2 threads "
          f"(and stored) {two * 1e3:.0f} ms ({one / two:.2f}x), read from the store "
          f"{read * 1e3:.0f} ms ({one / read:.1f}x)")  # fmt: skip


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--envs", type=int, default=256)
    p.add_argument("--steps", type=int, default=100)
    p.add_argument("--seeds", type=int, default=5)
    args = p.parse_args()

    print(f"scene generation, {EnvConfig().scene.size:.0f} m at "
          f"{EnvConfig().scene.texels_per_metre:.0f} texels/m:")  # fmt: skip
    for name in FAMILIES:
        times = []
        for seed in range(args.seeds):
            t = time.perf_counter()
            family_scene(name, seed)
            times.append(time.perf_counter() - t)
        print(
            f"  {name:13s} median {np.median(times) * 1e3:6.0f} ms  max {max(times) * 1e3:6.0f} ms"
        )

    scene_set = "meadow:0-9,urban:0-9,glacier:0-9,construction:0-9"
    rates = {}
    for label, kw in (("checkerboard", {}), (f"set {scene_set}", {"scene__name": scene_set})):
        env = LandingVectorEnv(args.envs, **kw)
        env.reset(seed=0)
        if kw:  # generate every scene of the set once, outside the timing
            for k in range(len(env.backend.scenes)):
                env.backend.scenes[k]
        acts = np.random.default_rng(0).integers(0, 27, (args.steps, args.envs))
        render_rate = _best_rate(lambda e=env: e.backend.render(), args.envs, 20)

        def roll(e=env, a=acts):
            for row in a:
                e.step(row)

        step_rate = _best_rate(roll, args.envs * args.steps, 3)
        in_use = len(set(env.core.scene_name))
        rates[label] = (render_rate, step_rate)
        print(f"{label}: {in_use} scenes in use by {args.envs} envs; render "
              f"{render_rate:,.0f} frames/s, env {step_rate:,.0f} steps/s")  # fmt: skip
    (r1, s1), (r2, s2) = rates.values()
    print(f"ratio set / checkerboard: render {r2 / r1:.2f}, env steps {s2 / s1:.2f}")

    bench_store(args.seeds)

    position, yaw = reset_poses(args.envs)
    flat, relief = CameraConfig(), CameraConfig(relief=True)
    print(f"renderer, {args.envs} reset poses, flat floor against relief drawn:")
    for name in FAMILIES:
        scene = family_scene(name, 0)
        if scene.elevation is None:
            continue
        rf = _best_rate(lambda s=scene: render(s, position, yaw, flat), args.envs, 10)
        rr = _best_rate(lambda s=scene: render(s, position, yaw, relief), args.envs, 10)
        print(f"  {name:13s} flat {rf:8,.0f} frames/s  relief {rr:8,.0f} frames/s  "
              f"relief / flat {rr / rf:.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
