"""Training presets: the thesis's PPO setup (appendix A) and the project's ``fast`` setup.

A preset is a frozen :class:`TrainPreset`; :data:`TRAIN_PRESETS` holds both by name and
:func:`train_preset` looks one up, naming the allowed names when it is unknown. The reward is
not part of the preset: it is a reward preset of :data:`safeland.config.REWARD_PRESETS`,
chosen with ``--reward`` (each preset names its default).

This module imports neither torch nor Stable-Baselines3.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from safeland.config import REWARD_PRESETS, ConfigError, check_fields, replace_fields, require

__all__ = [
    "TrainPreset",
    "TRAIN_PRESETS",
    "train_preset",
    "ENCODERS",
    "ACTIVATIONS",
    "LR_SCHEDULES",
]

ENCODERS = ("cnn", "mobilenet-v2", "segmenter")
ACTIVATIONS = ("tanh", "relu", "leaky-relu")
LR_SCHEDULES = ("constant", "linear")


@dataclass(frozen=True)
class TrainPreset:
    """Everything PPO training needs besides the env config, the reward and the seed."""

    name: str
    """Preset name (``thesis`` or ``fast``)."""
    reward: str
    """Default reward preset (a key of ``REWARD_PRESETS``); ``--reward`` overrides it."""
    num_envs: int
    """Envs stepped together in one batched ``LandingVectorEnv``."""
    total_steps: int
    """Training budget in env steps (all envs together); ``--total-steps`` overrides it."""
    n_steps: int
    """Rollout length T per env and PPO iteration; GAE is truncated at it (eq. 2.13)."""
    batch_size: int
    """Minibatch size of each gradient step."""
    n_epochs: int
    """Passes over each rollout."""
    learning_rate: float
    """Adam learning rate (the start of :attr:`lr_schedule`)."""
    gamma: float
    """Discount factor."""
    gae_lambda: float
    """GAE lambda (eq. 2.13)."""
    clip_range: float
    """PPO clip epsilon (eq. 2.6)."""
    ent_coef: float
    """Entropy bonus coefficient."""
    vf_coef: float
    """Value loss coefficient."""
    max_grad_norm: float
    """Global gradient-norm clip."""
    pi_layers: tuple[int, ...]
    """Hidden layer widths of the actor's MLP (after the features extractor)."""
    vf_layers: tuple[int, ...]
    """Hidden layer widths of the critic's MLP."""
    activation: str
    """Activation of the MLPs: one of ``tanh``, ``relu``, ``leaky-relu``."""
    share_features_extractor: bool
    """Whether actor and critic share one image encoder (False: separate networks)."""
    encoder: str
    """Image encoder: ``cnn`` (the trainable :class:`~safeland.train.extractors.SmallCNN`) or
    ``mobilenet-v2`` (frozen ImageNet MobileNetV2; falls back to ``cnn`` when torchvision or
    its weights are missing, and the run records which one ran) or ``segmenter`` (a frozen
    learned landing-site detector from ``safeland train-segmenter`` under a trainable head,
    :class:`~safeland.train.extractors.SegmenterFeatures`; needs ``--segmenter FILE``)."""
    cnn_channels: tuple[int, int, int]
    """Output channels of the CNN's three convolutions."""
    image_features: int
    """Width of the CNN's image feature vector (the altitude is appended to it)."""
    torch_threads: int
    """``torch.set_num_threads`` for training; 0 leaves torch's default."""
    numba_threads: int
    """``numba.set_num_threads`` of the renderer during training; 0 leaves numba's default.
    1 in both presets: numba's OpenMP workers spin after every render and starve torch's
    threads (measured: the ``thesis`` preset ran 60x slower with numba's default 2 threads)."""
    checkpoint_every: int
    """Write a checkpoint after the first PPO iteration that reaches each multiple of this
    many env steps (0: only at the end)."""
    lr_schedule: str = "constant"
    """``constant``: :attr:`learning_rate` throughout; ``linear``: from :attr:`learning_rate`
    at step 0 down to 0 at the run's budget (SB3's progress-remaining schedule, so a resumed
    run continues it; extending the budget on resume stretches it)."""

    def __post_init__(self) -> None:
        check_fields(self)
        rollout = self.n_steps * self.num_envs
        checks = [
            ("reward", self.reward in REWARD_PRESETS, f"one of {sorted(REWARD_PRESETS)}"),
            *((n, getattr(self, n) >= 1, "an integer >= 1")
              for n in ("num_envs", "total_steps", "n_steps", "batch_size", "n_epochs")),
            ("batch_size", self.batch_size <= rollout, f"<= n_steps * num_envs = {rollout}"),
            ("learning_rate", self.learning_rate > 0, "> 0"),
            ("gamma", 0 < self.gamma <= 1, "in (0, 1]"),
            ("gae_lambda", 0 <= self.gae_lambda <= 1, "in [0, 1]"),
            ("clip_range", self.clip_range > 0, "> 0"),
            ("activation", self.activation in ACTIVATIONS, f"one of {ACTIVATIONS}"),
            ("encoder", self.encoder in ENCODERS, f"one of {ENCODERS}"),
            ("torch_threads", self.torch_threads >= 0, "an integer >= 0"),
            ("numba_threads", self.numba_threads >= 0, "an integer >= 0"),
            ("checkpoint_every", self.checkpoint_every >= 0, ">= 0"),
            ("lr_schedule", self.lr_schedule in LR_SCHEDULES, f"one of {LR_SCHEDULES}"),
        ]  # fmt: skip
        for name, ok, allowed in checks:
            require(ok, f"TrainPreset.{name}", allowed, getattr(self, name))

    def replace(self, **changes: Any) -> TrainPreset:
        """A copy with fields changed (validated again); unknown fields raise ConfigError."""
        return replace_fields(self, changes)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-serialisable dict of the preset."""
        return dataclasses.asdict(self)


TRAIN_PRESETS: dict[str, TrainPreset] = {
    # Thesis appendix A: one env, T = 20, minibatch 5, 4 epochs, 15,000 steps, separate actor
    # and critic of 2 x 256 LeakyReLU over altitude + frozen MobileNetV2 features.
    "thesis": TrainPreset(
        name="thesis",
        reward="early-termination",
        num_envs=1,
        total_steps=15_000,
        n_steps=20,
        batch_size=5,
        n_epochs=4,
        learning_rate=3e-4,
        gamma=0.99,
        gae_lambda=0.95,
        clip_range=0.2,
        ent_coef=0.0,
        vf_coef=0.5,
        max_grad_norm=0.5,
        pi_layers=(256, 256),
        vf_layers=(256, 256),
        activation="leaky-relu",
        share_features_extractor=False,
        encoder="mobilenet-v2",
        cnn_channels=(16, 32, 32),
        image_features=128,
        torch_threads=1,  # batches of 5: threads only add barrier waits
        numba_threads=1,
        checkpoint_every=5_000,
    ),
    # Chosen by measurement on the 2-core machine. The env itself runs at ~43,000 steps/s at
    # 16 envs, so the networks are the cost: a small CNN shared by actor and critic, rollouts
    # of 32 envs x 64 steps (one policy call serves 32 envs) and 3 epochs of minibatch 512
    # (12 gradient steps per 2,048 samples), gamma 0.995 for episodes of ~70-120 steps.
    # Idle machine, 30,720 steps, end to end: 16 envs x 128 with 4 epochs ran 2,055-2,316
    # steps/s (2 seeds to 400,000 steps: 100 %, 100 % at 1,803-2,096 steps/s), 32 x 64 with
    # 3 epochs 2,796-2,822; to 400,000 steps the latter scored 50/50 on 3 seeds in 141-150 s
    # (2,682-2,851 steps/s). (At 250,000 steps the 16 x 128 setup scored 50 %, 84 %, 98 %:
    # hence the 400,000-step budget.)
    "fast": TrainPreset(
        name="fast",
        reward="fast",
        num_envs=32,
        total_steps=400_000,
        n_steps=64,
        batch_size=512,
        n_epochs=3,
        learning_rate=5e-4,
        gamma=0.995,
        gae_lambda=0.95,
        clip_range=0.2,
        ent_coef=0.01,
        vf_coef=0.5,
        max_grad_norm=0.5,
        pi_layers=(64, 64),
        vf_layers=(64, 64),
        activation="tanh",
        share_features_extractor=True,
        encoder="cnn",
        cnn_channels=(16, 32, 32),
        image_features=128,
        # Measured on the idle 2-core machine, 40,960 steps from scratch: 1 torch + 1 numba
        # thread 1,138 steps/s, 2 + 1 1,698, 2 + 2 1,832. (On a machine shared with other
        # jobs one thread each was faster: 1,363 against 94 steps/s.)
        torch_threads=2,
        numba_threads=2,
        checkpoint_every=100_000,
    ),
}
"""Training presets by name."""


def train_preset(name: str) -> TrainPreset:
    """The training preset called ``name``; raises ConfigError naming the allowed names."""
    try:
        return TRAIN_PRESETS[name]
    except KeyError:
        raise ConfigError(
            f"training preset must be one of {sorted(TRAIN_PRESETS)}, got {name!r}"
        ) from None
