"""Training presets: the thesis's PPO setup (appendix A), the network and loss of the thesis's
code (``thesis-code``) and the project's ``fast`` setup (why each value: docs/presets.md).

A preset is a frozen :class:`TrainPreset`; :data:`TRAIN_PRESETS` holds them by name and
:func:`train_preset` looks one up, naming the allowed names when it is unknown. The reward is
not part of the preset: it is a reward preset of :data:`safeland.config.REWARD_PRESETS`,
chosen with ``--reward`` (each preset names its default).

This module imports neither torch nor Stable-Baselines3.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from safeland.config import REWARD_PRESETS, ConfigError, value_like

__all__ = [
    "TrainPreset",
    "TRAIN_PRESETS",
    "train_preset",
    "parse_overrides",
    "ENCODERS",
    "ACTIVATIONS",
    "LR_SCHEDULES",
    "INITS",
    "ALTITUDE_INPUTS",
]

ENCODERS = ("cnn", "mobilenet-v2")
ACTIVATIONS = ("tanh", "relu", "leaky-relu")
LR_SCHEDULES = ("constant", "linear")
INITS = ("sb3", "thesis")
ALTITUDE_INPUTS = ("fraction", "centimetres")


def _require(ok: bool, name: str, allowed: str, value: Any) -> None:
    if not ok:
        raise ConfigError(f"TrainPreset.{name} must be {allowed}, got {value!r}")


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
    its weights are missing, and the run records which one ran)."""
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
    critic_activation: str | None = None
    """Activation of the critic's MLP; None: :attr:`activation`. The thesis's code has a ReLU
    in the critic whatever the actor's (``model.py``)."""
    init: str = "sb3"
    """Initialisation of the MLPs and output layers: ``sb3`` (orthogonal, SB3's gains) or
    ``thesis`` (weights N(0, 0.01), biases 0.1; ``model.py`` ``init_weights``)."""
    normalize_advantage: bool = True
    """Normalise advantages per minibatch (SB3's default; the thesis's ``PPOagent.py`` does
    not)."""
    bootstrap_time_limit: bool = True
    """Bootstrap the value at the time limit (SB3's handling of truncation). False treats the
    time limit as an episode end, as the thesis's ``lander.py`` does (``mask = 1 - done``)."""
    altitude_input: str = "fraction"
    """How the altitude enters the network: ``fraction`` of the ceiling (in [0, 1]) or
    ``centimetres``, unscaled, as the thesis's ``HeightFeatures`` (``interaction.py``)."""
    thesis_quirks: bool = False
    """Reproduce two evident bugs of the thesis's actor (``model.py``): a ReLU on the logits
    before the LogSoftmax (no action can be less likely than logit 0 makes it), and in PPO
    updates the LogSoftmax over the batch axis (``dim=0`` of a minibatch), so each update's
    log-probabilities are normalised across the minibatch's states instead of the actions.
    Rollouts and tests see one state at a time there, which the batch-axis bug leaves right."""

    def __post_init__(self) -> None:
        _require(
            self.reward in REWARD_PRESETS, "reward", f"one of {sorted(REWARD_PRESETS)}", self.reward
        )
        for name in ("num_envs", "total_steps", "n_steps", "batch_size", "n_epochs"):
            value = getattr(self, name)
            _require(isinstance(value, int) and value >= 1, name, "an integer >= 1", value)
        _require(
            self.batch_size <= self.n_steps * self.num_envs,
            "batch_size",
            f"<= n_steps * num_envs = {self.n_steps * self.num_envs}",
            self.batch_size,
        )
        _require(self.learning_rate > 0, "learning_rate", "> 0", self.learning_rate)
        _require(0 < self.gamma <= 1, "gamma", "in (0, 1]", self.gamma)
        _require(0 <= self.gae_lambda <= 1, "gae_lambda", "in [0, 1]", self.gae_lambda)
        _require(self.clip_range > 0, "clip_range", "> 0", self.clip_range)
        _require(
            self.activation in ACTIVATIONS, "activation", f"one of {ACTIVATIONS}", self.activation
        )
        _require(self.encoder in ENCODERS, "encoder", f"one of {ENCODERS}", self.encoder)
        _require(self.torch_threads >= 0, "torch_threads", "an integer >= 0", self.torch_threads)
        _require(self.numba_threads >= 0, "numba_threads", "an integer >= 0", self.numba_threads)
        _require(self.checkpoint_every >= 0, "checkpoint_every", ">= 0", self.checkpoint_every)
        _require(
            self.lr_schedule in LR_SCHEDULES,
            "lr_schedule",
            f"one of {LR_SCHEDULES}",
            self.lr_schedule,
        )
        _require(
            self.critic_activation is None or self.critic_activation in ACTIVATIONS,
            "critic_activation",
            f"None or one of {ACTIVATIONS}",
            self.critic_activation,
        )
        _require(self.init in INITS, "init", f"one of {INITS}", self.init)
        _require(
            self.altitude_input in ALTITUDE_INPUTS,
            "altitude_input",
            f"one of {ALTITUDE_INPUTS}",
            self.altitude_input,
        )
        _require(
            self.max_grad_norm > 0, "max_grad_norm", "> 0 (inf: no clipping)", self.max_grad_norm
        )

    def replace(self, **changes: Any) -> TrainPreset:
        """A copy with fields changed (validated again); unknown fields raise ConfigError."""
        valid = {f.name for f in dataclasses.fields(self)}
        unknown = set(changes) - valid
        if unknown:
            raise ConfigError(
                f"TrainPreset has no field(s) {sorted(unknown)}; fields are {sorted(valid)}"
            )
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-serialisable dict of the preset."""
        return dataclasses.asdict(self)


_THESIS = TrainPreset(
    # Thesis appendix A: one env, T = 20, minibatch 5, 4 epochs, 15,000 steps, separate actor
    # and critic of 2 x 256 LeakyReLU (thesis 2.4) over altitude + frozen MobileNetV2 features.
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
)

TRAIN_PRESETS: dict[str, TrainPreset] = {
    "thesis": _THESIS,
    # The thesis's code as its chapter-5 runs had it (agents/ppo_agent/model.py, PPOagent.py):
    # actor and critic one hidden layer of 256 each (critic ReLU), N(0, 0.01) weights and
    # bias 0.1, loss actor + 0.5 critic - 0.001 entropy, no gradient clipping, no advantage
    # normalisation, the time limit an episode end, the altitude in centimetres.
    "thesis-code": dataclasses.replace(
        _THESIS,
        name="thesis-code",
        pi_layers=(256,),
        vf_layers=(256,),
        critic_activation="relu",
        init="thesis",
        ent_coef=0.001,
        max_grad_norm=math.inf,
        normalize_advantage=False,
        bootstrap_time_limit=False,
        altitude_input="centimetres",
    ),
    # The project's setup, chosen by measurement on a 2-core machine (docs/presets.md).
    "fast": dataclasses.replace(
        _THESIS,
        name="fast",
        reward="fast",
        num_envs=32,
        total_steps=400_000,
        n_steps=64,
        batch_size=512,
        n_epochs=3,
        learning_rate=5e-4,
        gamma=0.995,
        ent_coef=0.01,
        pi_layers=(64, 64),
        vf_layers=(64, 64),
        activation="tanh",
        share_features_extractor=True,
        encoder="cnn",
        torch_threads=2,
        numba_threads=2,
        checkpoint_every=100_000,
    ),
}
"""Training presets by name."""


def parse_overrides(items: list[str] | tuple[str, ...]) -> dict[str, Any]:
    """``["FIELD=VALUE", ...]`` (``safeland train --hp``) -> ``{field: value}`` for
    :meth:`TrainPreset.replace`, each value converted to the field's type.

    Numbers, booleans (``true``/``false``), strings and comma-separated tuples
    (``cnn_channels=32,64,64``) are accepted; a malformed item, an unknown field or a value
    of the wrong type raises :class:`ConfigError` naming the field and what it allows.
    """
    fields = {f.name for f in dataclasses.fields(TrainPreset)}
    out: dict[str, Any] = {}
    for item in items:
        name, sep, text = item.partition("=")
        name, text = name.strip(), text.strip()
        if not sep or not name or not text:
            raise ConfigError(f"--hp takes FIELD=VALUE, got {item!r}")
        if name not in fields or name == "name":
            allowed = sorted(fields - {"name"})
            raise ConfigError(f"--hp: TrainPreset has no field {name!r}; fields are {allowed}")
        sample = getattr(TRAIN_PRESETS["fast"], name)
        out[name] = value_like(sample, text, f"--hp {name}")
    return out


def train_preset(name: str) -> TrainPreset:
    """The training preset called ``name``; raises ConfigError naming the allowed names."""
    try:
        return TRAIN_PRESETS[name]
    except KeyError:
        raise ConfigError(
            f"training preset must be one of {sorted(TRAIN_PRESETS)}, got {name!r}"
        ) from None
