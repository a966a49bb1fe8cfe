"""The network and loss of the ``thesis-code`` preset are the thesis's (``model.py``,
``PPOagent.py``, ``lander.py``), and the off-by-default quirks reproduce its actor's bugs."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")

from torch import nn  # noqa: E402

from safeland.config import PROTOCOLS  # noqa: E402
from safeland.envs.sb3 import SB3VecEnv  # noqa: E402
from safeland.envs.vector import LandingVectorEnv  # noqa: E402
from safeland.sim.motion import STATIONARY_ACTION  # noqa: E402
from safeland.train.presets import NO_CLIPPING, train_preset  # noqa: E402
from safeland.train.run import build_model, make_training_env  # noqa: E402

CFG = PROTOCOLS["thesis"].env_config("fov-height-100-300")


def _model(**changes):
    tp = train_preset("thesis-code").replace(**changes)
    return build_model(tp, make_training_env(CFG, 1, 0, tp.bootstrap_time_limit), seed=0)


def _linears(module):
    return [m for m in module.modules() if isinstance(m, nn.Linear)]


def test_actor_and_critic_have_one_hidden_layer_of_256():
    policy = _model().policy
    pi, vf = policy.mlp_extractor.policy_net, policy.mlp_extractor.value_net
    assert [type(m) for m in pi] == [nn.Linear, nn.LeakyReLU]
    assert [type(m) for m in vf] == [nn.Linear, nn.ReLU]  # the critic's ReLU (model.py)
    assert pi[0].out_features == vf[0].out_features == 256
    assert policy.action_net.in_features == 256 and policy.action_net.out_features == 27
    relu_actor = _model(activation="relu").policy.mlp_extractor.policy_net
    assert [type(m) for m in relu_actor] == [nn.Linear, nn.ReLU]


def test_weights_are_normal_0_01_and_biases_0_1():
    policy = _model().policy
    layers = _linears(policy.mlp_extractor) + [policy.action_net, policy.value_net]
    assert len(layers) == 4
    for layer in layers:
        assert torch.all(layer.bias == 0.1)
    big = policy.mlp_extractor.policy_net[0].weight
    assert abs(big.std().item() - 0.01) < 0.001 and abs(big.mean().item()) < 0.001
    sb3 = _model(init="sb3").policy
    assert not torch.all(sb3.action_net.bias == 0.1)


def test_loss_settings():
    model = _model()
    assert model.ent_coef == 0.001 and model.vf_coef == 0.5
    assert model.max_grad_norm == NO_CLIPPING  # no gradient clipping in effect
    assert model.normalize_advantage is False
    assert model.n_steps == 20 and model.batch_size == 5 and model.n_epochs == 4


def test_time_limit_is_an_episode_end_without_bootstrap():
    infos = {}
    for bootstrap in (True, False):
        venv = SB3VecEnv(LandingVectorEnv(1, config=CFG), bootstrap_time_limit=bootstrap)
        venv.reset()
        for _ in range(200):
            _, _, dones, info = venv.step(np.array([STATIONARY_ACTION]))
        assert dones[0] and info[0]["outcome"] == "timeout"
        infos[bootstrap] = info[0]["TimeLimit.truncated"]
    assert infos == {True: True, False: False}
    assert train_preset("thesis-code").bootstrap_time_limit is False


def _obs(policy, n):
    venv = LandingVectorEnv(n, config=CFG)
    obs, _ = venv.reset(seed=list(range(n)))
    return policy.obs_to_tensor(obs)[0]


def test_quirks_off_by_default_and_what_they_do():
    assert train_preset("thesis-code").thesis_quirks is False
    policy = _model(thesis_quirks=True, init="sb3").policy
    plain = _model(init="sb3").policy
    plain.load_state_dict(policy.state_dict())
    obs = _obs(policy, 5)
    actions = torch.arange(5)
    with torch.no_grad():
        features = policy.extract_features(obs)[0]
        logits = policy.action_net(policy.mlp_extractor.forward_actor(features))
        # rollouts and tests: a ReLU before the LogSoftmax over the actions
        dist = policy.get_distribution(obs)
        expected = torch.log_softmax(torch.relu(logits), dim=1)
        assert torch.allclose(dist.distribution.logits, expected, atol=1e-6)
        # updates: the LogSoftmax over the minibatch's states (dim=0), then Categorical
        _, log_prob, _ = policy.evaluate_actions(obs, actions)
        batch = torch.log_softmax(torch.relu(logits), dim=0)
        expected = torch.log_softmax(batch, dim=1)[torch.arange(5), actions]
        assert torch.allclose(log_prob, expected, atol=1e-6)
        _, plain_log_prob, _ = plain.evaluate_actions(obs, actions)
        right = torch.log_softmax(logits, dim=1)[torch.arange(5), actions]
        assert torch.allclose(plain_log_prob, right, atol=1e-6)
        assert not torch.allclose(log_prob, plain_log_prob)


def test_a_thesis_code_model_loads_back_through_the_safe_loader(tmp_path):
    from safeland.agents import make_agent

    model = _model(thesis_quirks=True)
    model.save(tmp_path / "m.zip")
    agent = make_agent(tmp_path / "m.zip")
    policy = agent.model.policy
    assert type(policy).__name__ == "LandingPolicy" and policy.thesis_quirks
    assert [type(m) for m in policy.mlp_extractor.value_net] == [nn.Linear, nn.ReLU]
    for key, value in model.policy.state_dict().items():
        assert torch.equal(policy.state_dict()[key], value), key
