"""Wind of the continuous task: a steady component plus Ornstein-Uhlenbeck gusts.

Each episode draws its steady wind and a gust key from its env's generator
(:func:`sample_episode_wind`). The gusts are a stationary Ornstein-Uhlenbeck process per
component (the exponential autocorrelation of the Dryden turbulence model's simplest form),
stepped exactly once per control period (:func:`ou_step`) with standard normals that are a
fixed function of the episode's key and the step
(:func:`~safeland.sim.randomization.counter_normals`), so the batched env and ``N`` single
envs agree bit for bit. Constants come from :class:`~safeland.config.WindConfig`.
"""

from __future__ import annotations

import math

import numpy as np

from safeland.config import WindConfig

__all__ = ["sample_episode_wind", "gust_std", "ou_decay", "ou_step"]


def sample_episode_wind(rng: np.random.Generator, wind: WindConfig) -> tuple[np.ndarray, np.uint64]:
    """One episode's steady wind ``(3,)`` m/s (horizontal: speed uniform in
    ``[0, max_steady_speed]``, direction uniform) and gust key. Always draws the same three
    numbers from ``rng``."""
    u, direction = rng.uniform(0.0, 1.0, 2)
    key = rng.integers(0, 2**63, dtype=np.int64)
    speed = wind.max_steady_speed * u
    angle = 2.0 * math.pi * direction
    return np.array([speed * math.cos(angle), speed * math.sin(angle), 0.0]), np.uint64(key)


def gust_std(wind: WindConfig) -> np.ndarray:
    """Stationary standard deviation of the gust components (x, y, z), m/s, ``(3,)``."""
    return np.array([wind.gust_std, wind.gust_std, wind.vertical_gust_std])


def ou_decay(dt: float, tau: float) -> float:
    """``exp(-dt / tau)``: the Ornstein-Uhlenbeck correlation over ``dt`` seconds."""
    return math.exp(-dt / tau)


def ou_step(gust: np.ndarray, normals: np.ndarray, decay: float, std: np.ndarray) -> np.ndarray:
    """Exact Ornstein-Uhlenbeck step: ``g' = decay g + std sqrt(1 - decay^2) n``, with ``n``
    standard normals; it keeps a stationary process of standard deviation ``std``."""
    return decay * gust + std * math.sqrt(1.0 - decay * decay) * normals
