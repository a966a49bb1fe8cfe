"""The actor-critic policy of the training presets: SB3's ``MultiInputActorCriticPolicy`` with
the choices the thesis's code makes (``agents/ppo_agent/model.py``) available as options.

- ``vf_activation_fn``: the critic's activation, when it differs from the actor's (the
  thesis's critic has a ReLU whatever the actor's).
- ``init="thesis"``: every linear layer of the MLPs and of the two heads drawn N(0, 0.01)
  with bias 0.1 (``init_weights``) instead of SB3's orthogonal initialisation.
- ``thesis_quirks``: the actor's two evident bugs, see
  :attr:`~safeland.train.presets.TrainPreset.thesis_quirks`.

Everything else, the loss included, is SB3's PPO; this module only builds the networks. On
continuous actions (the continuous task) the actor is SB3's Gaussian, the quirks do not apply.
"""

from __future__ import annotations

from typing import Any

import torch
from stable_baselines3.common.distributions import CategoricalDistribution, Distribution
from stable_baselines3.common.policies import MultiInputActorCriticPolicy
from stable_baselines3.common.torch_layers import MlpExtractor
from torch import nn

__all__ = ["LandingPolicy", "thesis_init"]

THESIS_WEIGHT_STD = 0.01
THESIS_BIAS = 0.1


def thesis_init(module: nn.Module) -> None:
    """``model.py`` ``init_weights``: a linear layer's weights N(0, 0.01), its bias 0.1."""
    if isinstance(module, nn.Linear):
        nn.init.normal_(module.weight, mean=0.0, std=THESIS_WEIGHT_STD)
        nn.init.constant_(module.bias, THESIS_BIAS)


class LandingPolicy(MultiInputActorCriticPolicy):
    """SB3's multi-input actor-critic with the options of the module docstring."""

    def __init__(
        self,
        *args: Any,
        vf_activation_fn: type[nn.Module] | None = None,
        init: str = "sb3",
        thesis_quirks: bool = False,
        **kwargs: Any,
    ):
        if init not in ("sb3", "thesis"):
            raise ValueError(f"init must be 'sb3' or 'thesis', got {init!r}")
        self.vf_activation_fn = vf_activation_fn
        self.init = init
        self.thesis_quirks = bool(thesis_quirks)
        self._in_update = False
        kwargs["ortho_init"] = init == "sb3"
        super().__init__(*args, **kwargs)

    def _build_mlp_extractor(self) -> None:
        super()._build_mlp_extractor()
        if self.vf_activation_fn is not None:
            critic = MlpExtractor(
                self.features_dim, self.net_arch, self.vf_activation_fn, device=self.device
            )
            self.mlp_extractor.value_net = critic.value_net

    def _build(self, lr_schedule: Any) -> None:
        super()._build(lr_schedule)
        if self.init == "thesis":  # in place: the optimizer keeps the same parameters
            for module in (self.mlp_extractor, self.action_net, self.value_net):
                module.apply(thesis_init)

    def _get_action_dist_from_latent(self, latent_pi: torch.Tensor) -> Distribution:
        if not isinstance(self.action_dist, CategoricalDistribution):
            return super()._get_action_dist_from_latent(latent_pi)  # continuous: SB3's Gaussian
        logits = self.action_net(latent_pi)
        if self.thesis_quirks:
            logits = torch.relu(logits)  # model.py: nn.ReLU() before nn.LogSoftmax
            if self._in_update:  # model.py: LogSoftmax(dim=0) over a minibatch's states
                logits = torch.log_softmax(logits, dim=0)
        return self.action_dist.proba_distribution(action_logits=logits)

    def evaluate_actions(self, obs: Any, actions: torch.Tensor):
        """SB3's, with the batch-axis quirk active (PPO calls it on minibatches only)."""
        self._in_update = True
        try:
            return super().evaluate_actions(obs, actions)
        finally:
            self._in_update = False
