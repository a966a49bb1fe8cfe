"""Training presets: the thesis's PPO setup (appendix A), the network and loss of the thesis's
code (``thesis-code``), the project's ``fast`` setup (why each value: docs/presets.md), and
for the continuous task ``fast-continuous`` (PPO with a Gaussian policy) and ``sac-continuous``
(SAC).

A preset is a frozen :class:`TrainPreset`; :data:`TRAIN_PRESETS` holds them by name and
:func:`train_preset` looks one up, naming the allowed names when it is unknown. The reward is
not part of the preset: it is a reward preset of :data:`safeland.config.REWARD_PRESETS`,
chosen with ``--reward`` (each preset names its default).

This module imports neither torch nor Stable-Baselines3.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from safeland.config import (
    REWARD_PRESETS,
    ConfigError,
    check_fields,
    named,
    replace_fields,
    require,
)

__all__ = [
    "ALGORITHMS",
    "TrainPreset",
    "TRAIN_PRESETS",
    "train_preset",
    "ENCODERS",
    "ACTIVATIONS",
    "LR_SCHEDULES",
    "INITS",
    "ALTITUDE_INPUTS",
    "NO_CLIPPING",
]

ENCODERS = ("cnn", "mobilenet-v2", "segmenter")
ACTIVATIONS = ("tanh", "relu", "leaky-relu")
LR_SCHEDULES = ("constant", "linear")
INITS = ("sb3", "thesis")
NO_CLIPPING = 1e12
"""``max_grad_norm`` that never clips (the thesis's ``PPOagent.py`` clips no gradient); a
finite stand-in for infinity, which configs refuse."""
ALTITUDE_INPUTS = ("fraction", "centimetres")
ALGORITHMS = ("PPO", "SAC")
"""Stable-Baselines3 algorithms a preset trains with."""


@dataclass(frozen=True)
class TrainPreset:
    """Everything training needs besides the env config, the reward and the seed (PPO's
    fields; SAC reads ``num_envs``, ``total_steps``, ``batch_size``, ``learning_rate``,
    ``gamma``, ``ent_coef`` unless ``auto``-tuned, the networks and the SAC fields)."""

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
    """Global gradient-norm clip (:data:`NO_CLIPPING`: none)."""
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
    algorithm: str = "PPO"
    """Stable-Baselines3 algorithm, one of :data:`ALGORITHMS`; SAC needs the continuous task."""
    env: tuple[tuple[str, Any], ...] = ()
    """``(section__field, value)`` overrides of :meth:`~safeland.config.EnvConfig.replace`
    the preset trains with, on top of the given config (``fast-continuous``: the continuous
    task with the vertical speed observed)."""
    log_std_init: float = 0.0
    """PPO on continuous actions: initial log standard deviation of the Gaussian policy
    (SB3's 0)."""
    buffer_size: int = 30_000
    """SAC: replay buffer size in transitions (a 64 x 64 image is 12 kB, stored twice)."""
    learning_starts: int = 2_000
    """SAC: env steps of random actions before the first update."""
    tau: float = 0.005
    """SAC: soft update coefficient of the target networks."""
    train_freq: int = 1
    """SAC: update every this many vector-env steps."""
    gradient_steps: int = 1
    """SAC: gradient steps per update."""
    sac_auto_entropy: bool = True
    """SAC: tune the entropy coefficient automatically (SB3's ``ent_coef="auto"``) instead
    of :attr:`ent_coef`."""
    target_kl: float | None = None
    """PPO: stop an update's epochs once the approximate KL divergence from the rollout's
    policy exceeds 1.5 x this (SB3's ``target_kl``); None: every epoch runs (SB3's default)."""
    normalize_reward: bool = False
    """Scale training rewards by a running estimate of the discounted return's standard
    deviation (SB3's ``VecNormalize(norm_obs=False, norm_reward=True)``), so the critic's
    targets stay near unit scale whatever the terminal rewards; rollouts only: a policy acts
    the same way without it. Its statistics travel in ``checkpoint.json`` (JSON)."""
    select_every: int = 0
    """Model selection (SB3's ``EvalCallback``): after the first update that reaches each
    multiple of this many env steps, and at the end, fly :attr:`select_episodes` greedy
    episodes of evaluation seed :attr:`select_seed` in the training config and keep the
    policy with the most successes (the later one on a tie) as ``best.zip``. 0: off."""
    select_episodes: int = 50
    """Episodes of each model-selection evaluation."""
    select_seed: int = 1
    """Evaluation seed of the model-selection episodes: not 0, whose episodes the README's
    evaluations report, so the selected policy is scored on episodes it was not chosen on."""
    select_scenes: str | None = None
    """Scene set of the model-selection episodes, e.g. other seeds of the training families
    (``meadow:2000-2049,urban:2000-2049``): a validation set, so that the kept policy is the
    one that lands best on ground it did not train on. It must share no scene with the
    training set. None: the training scenes."""

    critic_warmup: int = 0
    """PPO: env steps at the start of a run whose updates train the critic only, the actor
    and the shared image encoder held as they are
    (:class:`~safeland.train.callbacks.CriticWarmup`): for a warm start (``--init-from``, e.g.
    a distilled student) whose critic never saw the policy's returns. 0: off."""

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
            ("critic_activation", self.critic_activation in (None, *ACTIVATIONS),
             f"None or one of {ACTIVATIONS}"),
            ("init", self.init in INITS, f"one of {INITS}"),
            ("altitude_input", self.altitude_input in ALTITUDE_INPUTS,
             f"one of {ALTITUDE_INPUTS}"),
            ("max_grad_norm", self.max_grad_norm > 0, "> 0"),
            ("algorithm", self.algorithm in ALGORITHMS, f"one of {ALGORITHMS}"),
            *((n, getattr(self, n) >= 1, "an integer >= 1")
              for n in ("buffer_size", "train_freq", "gradient_steps")),
            ("learning_starts", self.learning_starts >= 0, "an integer >= 0"),
            ("tau", 0 < self.tau <= 1, "in (0, 1]"),
            ("target_kl", self.target_kl is None or self.target_kl > 0, "None or > 0"),
            ("select_every", self.select_every >= 0, "an integer >= 0 (0: off)"),
            ("select_episodes", 1 <= self.select_episodes <= 1000, "an integer in [1, 1000]"),
            ("select_seed", self.select_seed >= 0, "an integer >= 0"),
            ("critic_warmup", self.critic_warmup >= 0, "an integer >= 0 (0: off)"),
            ("critic_warmup", self.critic_warmup == 0 or self.algorithm == "PPO",
             "0 unless algorithm is PPO"),
        ]  # fmt: skip
        for name, ok, allowed in checks:
            require(ok, f"TrainPreset.{name}", allowed, getattr(self, name))
        if self.select_scenes is not None:
            from safeland.sim.scenes.spec import parse_scene_set

            try:
                parse_scene_set(self.select_scenes)
            except ConfigError as err:
                raise ConfigError(f"TrainPreset.select_scenes: {err}") from None

    def replace(self, **changes: Any) -> TrainPreset:
        """A copy with fields changed (validated again); unknown fields raise ConfigError."""
        return replace_fields(self, changes)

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
        max_grad_norm=NO_CLIPPING,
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

# PPO on a frozen learned landing-site detector (``--segmenter FILE`` from ``safeland
# train-segmenter``): the detector turns each view into a 16 x 16 map of safe probability and
# PPO learns only where to fly on it. The learning rate decays linearly to 0 over 1.5 M steps
# (about 100 minutes on the 2-core machine, three runs at once), with model selection every
# 100,000 steps. Measured on the six families (README, learned policies on the shipped
# detector): 79 %, 78 % and 80 % on held-out seeds for three seeds, below the explicit
# planner on the same detector (85 %); a 600,000-step budget gave 70 % and 67 %.
TRAIN_PRESETS["fast-segmenter"] = dataclasses.replace(
    TRAIN_PRESETS["fast"],
    name="fast-segmenter",
    encoder="segmenter",
    lr_schedule="linear",
    total_steps=1_500_000,
    select_every=100_000,
)

_CONTINUOUS_ENV = (("motion__action_space", "continuous"), ("task__observe_vertical_speed", True))

# The continuous task (the project's, not the thesis's): ``fast`` with a Gaussian policy,
# its initial standard deviation 0.29 of the [-1, 1] set-points (e^-1.25), no entropy bonus
# (a Gaussian's entropy has no floor), the continuous reward with its returns normalised, a
# KL limit on each update, and a larger budget. Measured in the breeze, 3 seeds (README,
# continuous control): with an initial SD of 0.6 the sampled actions crash most touchdowns
# (0.5 m/s sideways limit) and the greedy policy swings between checkpoints; with 0.22 one
# seed of three never leaves the hover it starts in; 0.29 landed all three >= 49 of 50 in
# 500,000 steps, and 800,000 give the slower seeds the time they take. The greedy policy
# still dips between checkpoints (a final 46 of 50 where 49 was selected), so model
# selection is on: ``best.zip`` beside ``model.zip``.
TRAIN_PRESETS["fast-continuous"] = dataclasses.replace(
    TRAIN_PRESETS["fast"],
    name="fast-continuous",
    reward="continuous",
    env=_CONTINUOUS_ENV,
    total_steps=800_000,
    learning_rate=3e-4,
    ent_coef=0.0,
    log_std_init=-1.25,
    normalize_reward=True,
    target_kl=0.02,
    select_every=50_000,
)
# SAC on the continuous task: 16 envs, one gradient step of 256 samples per 16 env steps,
# the entropy coefficient tuned automatically; raw rewards, no KL limit (a PPO setting).
TRAIN_PRESETS["sac-continuous"] = dataclasses.replace(
    TRAIN_PRESETS["fast-continuous"],
    name="sac-continuous",
    algorithm="SAC",
    normalize_reward=False,
    target_kl=None,
    select_every=0,
    num_envs=16,
    total_steps=200_000,
    n_steps=16,
    batch_size=256,
    learning_rate=3e-4,
    gamma=0.99,
    log_std_init=0.0,
    checkpoint_every=50_000,
)
"""Training presets by name."""


def train_preset(name: str) -> TrainPreset:
    """The training preset called ``name``; raises ConfigError naming the allowed names."""
    return named(TRAIN_PRESETS, name, "training preset")
