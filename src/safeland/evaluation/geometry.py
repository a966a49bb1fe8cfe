"""What the scene's geometry alone says about landings: clearances and JustLand's odds.

Both read the scene's safe mask directly, never the env, so they check the simulator.
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium.utils import seeding

from safeland.config import EnvConfig
from safeland.sim.distance import distance_to_unsafe
from safeland.sim.motion import sample_reset_pose
from safeland.sim.scene import Scene

__all__ = ["ClearanceMap", "just_land_touchdown_altitude", "just_land_success_rate"]


class ClearanceMap:
    """Distance in metres from any ground point to the nearest unsafe ground of a scene."""

    def __init__(self, scene: Scene):
        tx, ty = scene.texel_size
        if not math.isclose(tx, ty, rel_tol=1e-9):
            raise ValueError(f"ClearanceMap needs square texels, scene has {tx} x {ty} m")
        self.scene = scene
        self.distance = distance_to_unsafe(scene.safe, spacing=tx)

    def __call__(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Clearance at world points, texel centre to texel centre (so to within one texel);
        0 on unsafe ground."""
        row, col = self.scene.world_to_texel(x, y)
        h, w = self.distance.shape
        r = np.clip(np.floor(row).astype(np.int64), 0, h - 1)
        c = np.clip(np.floor(col).astype(np.int64), 0, w - 1)
        return self.distance[r, c]


def just_land_touchdown_altitude(z0: np.ndarray, config: EnvConfig) -> np.ndarray:
    """Altitude at which straight descent from ``z0`` first falls below the touchdown height.

    With step d and touchdown height t: z0 - d * ceil((z0 - t) / d) (the k-th move with
    z0 - k d < t; a start exactly on a multiple lands one step later, a measure-zero case).
    """
    d, t = config.motion.step, config.task.touchdown_height
    k = np.floor((np.asarray(z0) - t) / d) + 1.0
    return np.asarray(z0) - d * k


def just_land_success_rate(
    config: EnvConfig,
    scene: Scene,
    starts: int = 20_000,
    samples_per_side: int = 32,
    seed: int = 12345,
) -> tuple[float, float]:
    """JustLand's success probability under the reset distribution, from geometry alone.

    Draws ``starts`` reset poses as the env does, descends each straight down to its
    touchdown altitude, samples the rotated camera footprint there on a
    ``samples_per_side``-square grid of the scene's safe mask, and counts the starts whose
    safe fraction exceeds the success threshold. Returns ``(rate, standard error)``.
    """
    rng = seeding.np_random(seed)[0]
    poses = [sample_reset_pose(rng, config.motion) for _ in range(starts)]
    pos = np.array([p[0] for p in poses])
    yaw = np.array([p[1] for p in poses])
    z = just_land_touchdown_altitude(pos[:, 2], config)
    cam = config.camera
    half_w = z * cam.half_tan
    half_h = half_w * cam.height / cam.width
    g = (np.arange(samples_per_side) + 0.5) / samples_per_side * 2.0 - 1.0  # in (-1, 1)
    bx = g[None, None, :] * half_w[:, None, None]
    by = g[None, :, None] * half_h[:, None, None]
    c, s = np.cos(yaw)[:, None, None], np.sin(yaw)[:, None, None]
    x = pos[:, 0, None, None] + c * bx - s * by
    y = pos[:, 1, None, None] + s * bx + c * by
    l = scene.safe_at(x, y).reshape(starts, -1).mean(axis=1)
    rate = float(np.mean(l > config.task.success_threshold))
    return rate, math.sqrt(rate * (1.0 - rate) / starts)
