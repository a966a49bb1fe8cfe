"""PPO training through Stable-Baselines3: presets, features extractors, callbacks, resume.

``import safeland.train`` needs numpy and gymnasium only; torch and Stable-Baselines3 are
imported when a model is built (``pip install 'safeland[sb3]'``).
"""

from safeland.train.presets import TRAIN_PRESETS, TrainPreset, train_preset

__all__ = ["TRAIN_PRESETS", "TrainPreset", "train_preset", "train"]


def train(*args, **kwargs):
    """:func:`safeland.train.run.train` (imports torch and Stable-Baselines3 on first use)."""
    from safeland.train.run import train as _train

    return _train(*args, **kwargs)
