"""safeland: reinforcement-learning agents that land a MAV on safe ground they must find."""

from safeland.config import REWARD_PRESETS, EnvConfig, reward_preset
from safeland.envs import LandingEnv, LandingVectorEnv
from safeland.envs.registration import register_envs

__version__ = "0.1.0"
__all__ = [
    "EnvConfig",
    "LandingEnv",
    "LandingVectorEnv",
    "REWARD_PRESETS",
    "reward_preset",
    "__version__",
]

register_envs()
