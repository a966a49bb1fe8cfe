"""Gymnasium environments over the batched landing core."""

from safeland.envs.landing import LandingEnv
from safeland.envs.vector import LandingVectorEnv

__all__ = ["LandingEnv", "LandingVectorEnv"]
