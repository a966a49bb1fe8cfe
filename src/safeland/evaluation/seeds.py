"""The seeds of evaluation episodes: disjoint from training's, and from other evaluations'."""

from __future__ import annotations

import numpy as np

from safeland.config import EvaluationConfig, require

__all__ = ["EVALUATION_SEED_OFFSET", "EVALUATION_SEED_STRIDE", "evaluation_seeds"]

EVALUATION_SEED_OFFSET = 1_000_000_000
"""Evaluation episodes are seeded at or above this number, training envs strictly below it.

Episode ``k`` of an evaluation with seed ``S`` starts from the pose drawn by a generator
seeded with ``EVALUATION_SEED_OFFSET + S * EVALUATION_SEED_STRIDE + k``
(``LandingEnv.reset(seed=...)`` with that seed gives the same start), so evaluation starts
never share a seed with training's sub-envs, and evaluations with different seeds share no
episode."""

EVALUATION_SEED_STRIDE = 1_000_000
"""Seeds reserved per evaluation seed: at most this many episodes per evaluation."""


MAX_EVALUATION_SEED = (2**63 - 1 - EVALUATION_SEED_OFFSET) // EVALUATION_SEED_STRIDE - 1
"""Largest evaluation seed: all its episodes' seeds stay below 2**63."""


def evaluation_seeds(seed: int, episodes: int) -> np.ndarray:
    """Seeds of the episodes of evaluation ``seed``:
    ``EVALUATION_SEED_OFFSET + seed * EVALUATION_SEED_STRIDE + k`` for k < episodes."""
    EvaluationConfig(episodes=episodes, seed=seed)  # validates both
    require(
        episodes <= EVALUATION_SEED_STRIDE,
        "EvaluationConfig.episodes",
        f"an integer in [1, {EVALUATION_SEED_STRIDE}]",
        episodes,
    )
    require(
        seed <= MAX_EVALUATION_SEED,
        "EvaluationConfig.seed",
        f"an integer in [0, {MAX_EVALUATION_SEED}] (its episodes' seeds fit in 64 bits)",
        seed,
    )
    first = EVALUATION_SEED_OFFSET + seed * EVALUATION_SEED_STRIDE
    return first + np.arange(episodes, dtype=np.int64)
