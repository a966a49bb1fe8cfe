import numpy as np
import pytest

from safeland.agents import make_agent
from safeland.config import EnvConfig, EvaluationConfig
from safeland.envs import LandingVectorEnv
from safeland.evaluation import evaluate

pytest.importorskip("stable_baselines3")


@pytest.fixture(scope="module")
def saved_model(tmp_path_factory):
    from stable_baselines3 import PPO

    from safeland.envs.sb3 import SB3VecEnv

    model = PPO("MultiInputPolicy", SB3VecEnv(LandingVectorEnv(2)), n_steps=8, batch_size=8,
                seed=0, device="cpu", policy_kwargs={"net_arch": [8]})  # fmt: skip
    path = tmp_path_factory.mktemp("model") / "tiny.zip"
    model.save(path)
    return path, model


def test_loaded_model_predicts_like_the_model_and_ignores_extra_keys(saved_model):
    path, model = saved_model
    agent = make_agent(str(path))
    assert agent.name == "tiny" and set(agent.observation_keys) == {"image", "altitude"}
    venv = LandingVectorEnv(3, observe_safe_mask=True)
    obs, _ = venv.reset(seed=5)
    assert "safe_mask" in obs
    actions, _ = agent.predict(obs, deterministic=True)
    want, _ = model.predict({k: obs[k] for k in ("image", "altitude")}, deterministic=True)
    np.testing.assert_array_equal(actions, want)


def test_evaluates_a_saved_model_through_the_same_runner(saved_model):
    agent = make_agent(str(saved_model[0]))
    cfg = EnvConfig().replace(task__max_steps=15)
    ev = EvaluationConfig(episodes=3, num_envs=3)
    a = evaluate(agent, cfg, ev, progress=False)
    b = evaluate(agent, cfg, ev, progress=False)
    assert a.summary()["episodes"] == 3 and a.summary()["agent"] == "tiny"
    np.testing.assert_array_equal(a.steps["action"], b.steps["action"])


def test_shape_mismatch_names_the_key(saved_model):
    agent = make_agent(str(saved_model[0]))
    cfg = EnvConfig().replace(camera__width=32, camera__height=32)
    with pytest.raises(ValueError, match="'image' of shape \\(3, 64, 64\\).*\\(3, 32, 32\\)"):
        evaluate(agent, cfg, EvaluationConfig(episodes=1, num_envs=1), progress=False)


def test_unloadable_file(tmp_path):
    bad = tmp_path / "bad.zip"
    bad.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="bad.zip.* not a readable zip"):
        make_agent(str(bad))


def test_a_raw_sb3_model_is_an_agent_too(saved_model):
    cfg = EnvConfig().replace(task__max_steps=5)
    r = evaluate(saved_model[1], cfg, EvaluationConfig(episodes=2), progress=False)
    assert r.agent == "PPO" and r.num_episodes == 2
