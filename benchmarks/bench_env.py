"""Throughput of the built-in renderer and the full vector env, against PyBullet's TinyRenderer.

Prints frames/s of ``safeland.sim.camera.render`` and steps/s of ``LandingVectorEnv`` (random
actions, autoresets included) at 64 x 64 for batch 1, 16 and 256, then PyBullet's
TinyRenderer rendering the same checkerboard texture at 64 x 64 from the same poses, with the
ratio. Also reports the numba kernels' first-call time with a cold cache (compilation) and
with a warm cache (loading), each measured in a fresh interpreter, and the continuous task
(``action_space="continuous"``, random set-points, the ``breeze`` wind) at batch 256 beside
the lattice env in the same run, as a ratio.

    python benchmarks/bench_env.py [--seconds 2] [--skip-peer]
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from safeland.config import CameraConfig, EnvConfig
from safeland.envs import LandingVectorEnv
from safeland.sim.camera import render
from safeland.sim.motion import sample_reset_pose
from safeland.sim.scenes.checkerboard import checkerboard_scene

BATCHES = (1, 16, 256)


def reset_poses(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``n`` poses from the env's reset distribution."""
    rng = np.random.default_rng(seed)
    motion = EnvConfig().motion
    poses = [sample_reset_pose(rng, motion) for _ in range(n)]
    return np.array([p[0] for p in poses]), np.array([p[1] for p in poses])


def timed(fn, seconds: float) -> float:
    """Calls of ``fn`` per second, over at least ``seconds`` (best of three slices)."""
    fn()
    best = 0.0
    for _ in range(3):
        calls, start = 0, time.perf_counter()
        while (elapsed := time.perf_counter() - start) < seconds / 3:
            fn()
            calls += 1
        best = max(best, calls / elapsed)
    return best


def bench_renderer(seconds: float) -> dict[int, float]:
    scene, cam = checkerboard_scene(), CameraConfig()
    out = {}
    for n in BATCHES:
        pos, yaw = reset_poses(n)
        image = np.empty((n, 3, cam.height, cam.width), np.uint8)
        safe = np.empty((n, cam.height, cam.width), np.float32)

        def frame(pos=pos, yaw=yaw, image=image, safe=safe):
            render(scene, pos, yaw, cam, out_image=image, out_safe=safe)

        rate = timed(frame, seconds)
        out[n] = rate * n
    return out


CONTINUOUS_BATCH = 256


def continuous_config() -> EnvConfig:
    """The continuous task in the ``breeze`` wind (dynamics and gusts both run)."""
    return EnvConfig().replace(motion__action_space="continuous", wind="breeze")


def bench_env(seconds: float, batches=BATCHES, config: EnvConfig | None = None) -> dict[int, float]:
    """Env steps/s (all sub-envs) of ``LandingVectorEnv`` under random actions: lattice
    moves, or continuous set-points for a continuous ``config``."""
    config = config or EnvConfig()
    out = {}
    for n in batches:
        venv = LandingVectorEnv(n, config)
        venv.reset(seed=0)
        rng = np.random.default_rng(0)
        if config.continuous:
            actions = rng.uniform(-1.0, 1.0, (1024, n, 4)).astype(np.float32)
        else:
            actions = rng.integers(0, 27, (1024, n))
        k = [0]

        def step(venv=venv, actions=actions, k=k):
            venv.step(actions[k[0] % 1024])
            k[0] += 1

        out[n] = timed(step, seconds) * n
    return out


def first_call_seconds(cache_dir: str) -> float:
    """Import + first render in a fresh interpreter with ``NUMBA_CACHE_DIR=cache_dir``."""
    code = (
        "import time; t = time.perf_counter();"
        "import numpy as np; from safeland.sim.camera import render;"
        "from safeland.sim.scenes.checkerboard import checkerboard_scene;"
        "from safeland.config import CameraConfig;"
        "s = checkerboard_scene(); c = CameraConfig();"
        "render(s, np.zeros((1, 3)) + [0, 0, 5], np.zeros(1), c);"
        "render(s, np.zeros((16, 3)) + [0, 0, 5], np.zeros(16), c);"
        "print(time.perf_counter() - t)"
    )
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    if res.returncode != 0:
        raise RuntimeError(res.stderr)
    return float(res.stdout.strip().splitlines()[-1])


class PyBulletPeer:
    """The same checkerboard as a textured quad, seen by PyBullet's TinyRenderer."""

    def __init__(self, cam: CameraConfig):
        import pybullet as p
        from PIL import Image

        self.p, self.cam = p, cam
        self.client = p.connect(p.DIRECT)
        scene = checkerboard_scene()
        x0, x1, y0, y1 = scene.extent
        self._tmp = tempfile.TemporaryDirectory()
        png = Path(self._tmp.name) / "checkerboard.png"
        Image.fromarray(scene.texture).save(png)
        verts = [[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0]]
        # TinyRenderer puts texture row 0 at v = 0 and image row 0 is north (y1).
        uvs = [[0, 0], [1, 0], [1, 1], [0, 1]]
        shape = p.createVisualShape(
            p.GEOM_MESH,
            vertices=verts,
            indices=[0, 1, 2, 0, 2, 3],
            uvs=uvs,
            normals=[[0, 0, 1]] * 4,
            physicsClientId=self.client,
        )
        body = p.createMultiBody(baseVisualShapeIndex=shape, physicsClientId=self.client)
        tex = p.loadTexture(str(png), physicsClientId=self.client)
        p.changeVisualShape(body, -1, textureUniqueId=tex, physicsClientId=self.client)
        # The unsafe grey ground continues beyond the texture, as the texture's edge does in
        # safeland: a large grey quad just below.
        far = 200.0
        ground = p.createVisualShape(
            p.GEOM_MESH,
            vertices=[
                [-far, -far, -0.01],
                [far, -far, -0.01],
                [far, far, -0.01],
                [-far, far, -0.01],
            ],
            indices=[0, 1, 2, 0, 2, 3],
            normals=[[0, 0, 1]] * 4,
            rgbaColor=[c / 255 for c in scene.texture[0, 0]] + [1.0],
            physicsClientId=self.client,
        )
        p.createMultiBody(baseVisualShapeIndex=ground, physicsClientId=self.client)
        vfov = 2 * math.degrees(math.atan(cam.half_tan * cam.height / cam.width))
        self.proj = p.computeProjectionMatrixFOV(vfov, cam.width / cam.height, 0.1, 100.0)

    def render(self, position: np.ndarray, yaw: float) -> np.ndarray:
        p = self.p
        x, y, z = position
        view = p.computeViewMatrix([x, y, z], [x, y, 0.0], [-math.sin(yaw), math.cos(yaw), 0.0])
        _, _, rgba, _, _ = p.getCameraImage(
            self.cam.width,
            self.cam.height,
            view,
            self.proj,
            renderer=p.ER_TINY_RENDERER,
            shadow=0,
            lightAmbientCoeff=1.0,
            lightDiffuseCoeff=0.0,
            lightSpecularCoeff=0.0,
            physicsClientId=self.client,
        )
        return np.asarray(rgba, dtype=np.uint8).reshape(self.cam.height, self.cam.width, 4)[..., :3]


def bench_peer(seconds: float) -> tuple[float, float]:
    """PyBullet frames/s over the batch-256 poses, and its mean |difference| to ours."""
    cam = CameraConfig()
    peer = PyBulletPeer(cam)
    pos, yaw = reset_poses(256)
    k = [0]

    def one():
        i = k[0] % 256
        peer.render(pos[i], yaw[i])
        k[0] += 1

    fps = timed(one, seconds)
    ours, _ = render(checkerboard_scene(), pos[:32], yaw[:32], cam)
    theirs = np.stack([peer.render(pos[i], yaw[i]) for i in range(32)])
    diff = np.abs(ours.transpose(0, 2, 3, 1).astype(int) - theirs.astype(int)).mean()
    return fps, float(diff)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="time per measurement")
    parser.add_argument("--skip-peer", action="store_true", help="do not run PyBullet")
    args = parser.parse_args()
    import numba

    print(
        f"numba {numba.__version__}, {numba.get_num_threads()} threads, "
        f"{os.cpu_count()} cores; 64 x 64 RGB + safe mask, 90 deg FOV, checkerboard"
    )
    with tempfile.TemporaryDirectory() as cold:
        cold_s = first_call_seconds(cold)
        warm_s = first_call_seconds(cold)
    print(
        f"first call (import + render): cold cache {cold_s:.2f} s (compiles), "
        f"warm cache {warm_s:.2f} s"
    )
    r = bench_renderer(args.seconds)
    e = bench_env(args.seconds)
    c = bench_env(args.seconds, (CONTINUOUS_BATCH,), continuous_config())[CONTINUOUS_BATCH]
    e_again = bench_env(args.seconds, (CONTINUOUS_BATCH,))[CONTINUOUS_BATCH]
    print(f"{'batch':>6} {'renderer frames/s':>18} {'env steps/s':>12}")
    for n in BATCHES:
        print(f"{n:>6} {r[n]:>18,.0f} {e[n]:>12,.0f}")
    lattice = max(e[CONTINUOUS_BATCH], e_again)
    print(
        f"continuous (breeze wind) at batch {CONTINUOUS_BATCH}: {c:,.0f} env steps/s, "
        f"{c / lattice:.2f}x the lattice env's {lattice:,.0f} (best of two lattice runs)"
    )
    if not args.skip_peer:
        try:
            fps, diff = bench_peer(args.seconds)
        except ImportError as exc:
            print(f"peer skipped: {exc} (pip install 'safeland[bench]')")
            return 0
        print(
            f"PyBullet TinyRenderer, same scene and poses: {fps:,.0f} frames/s "
            f"(mean |pixel difference| to ours {diff:.1f} / 255)"
        )
        print(f"ratio at batch 256: renderer {r[256] / fps:.1f}x, full env {e[256] / fps:.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
