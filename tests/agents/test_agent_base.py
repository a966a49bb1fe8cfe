"""The agent contract: what the runner asks of an agent, and a bare predictor made one."""

import numpy as np
import pytest

from safeland.agents import JustLandAgent
from safeland.agents.base import AgentProtocol, PredictorAgent, as_agent
from safeland.config import EnvConfig, EvaluationConfig
from safeland.evaluation import evaluate


class BarePredictor:
    """Only SB3's predict: always straight down."""

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        return np.full(len(observation["altitude"]), 12), state


def test_agents_provide_the_protocol_and_pass_through():
    agent = JustLandAgent()
    assert isinstance(agent, AgentProtocol) and as_agent(agent) is agent


def test_a_bare_predictor_gets_the_defaults_and_flies_like_the_agent_it_mimics():
    wrapped = as_agent(BarePredictor())
    assert isinstance(wrapped, PredictorAgent) and isinstance(wrapped, AgentProtocol)
    assert wrapped.name == "BarePredictor" and not wrapped.needs_safe_mask
    assert wrapped.observation_space is None
    cfg, ev = EnvConfig().replace(task__max_steps=30), EvaluationConfig(episodes=3)
    bare = evaluate(BarePredictor(), cfg, ev, progress=False)
    just = evaluate(JustLandAgent(), cfg, ev, progress=False)
    assert bare.agent == "BarePredictor"
    np.testing.assert_array_equal(bare.steps["z"], just.steps["z"])


def test_an_object_without_predict_is_refused():
    with pytest.raises(TypeError, match="agent must have SB3's predict"):
        as_agent(object())


def test_config_for_switches_to_the_continuous_task_for_its_policies():
    from gymnasium import spaces

    from safeland.agents.base import config_for

    class Policy:
        observation_space = spaces.Dict({
            "altitude": spaces.Box(0, 25, (1,)), "vertical_speed": spaces.Box(-4, 4, (1,))
        })  # fmt: skip

        def predict(self, observation, state=None, episode_start=None, deterministic=False):
            raise AssertionError("not called")

    cfg = config_for(PredictorAgent(Policy()), EnvConfig())
    assert cfg.continuous and cfg.task.observe_vertical_speed
    plain = type("Plain", (), {"predict": Policy.predict, "observation_space": None})()
    assert config_for(PredictorAgent(plain), EnvConfig()) == EnvConfig()
