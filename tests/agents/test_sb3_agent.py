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


def _record(path, **doc):
    import json

    record = path.with_suffix(".json")
    record.write_text(json.dumps(doc))
    return record


def _sha256(path):
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_a_models_record_deploys_its_patience(saved_model, tmp_path):
    import shutil

    from safeland.agents import PatientAgent, recorded_patience, with_patience

    path = tmp_path / "deployed.zip"
    shutil.copy(saved_model[0], path)
    assert not isinstance(make_agent(str(path)), PatientAgent)  # no record: as trained
    _record(path, model="deployed.zip", sha256=_sha256(path), deploy={"patience": 4})
    agent = make_agent(str(path))
    assert isinstance(agent, PatientAgent) and agent.patience == 4 and agent.name == "deployed"
    assert recorded_patience(str(path), None) == 4 and recorded_patience(str(path), 9) == 9
    cfg = EnvConfig().replace(task__max_steps=15)
    summary = evaluate(agent, cfg, EvaluationConfig(episodes=2), progress=False).summary()
    assert summary["patience"] == 4
    bare = with_patience(agent, "off")
    assert not isinstance(bare, PatientAgent) and bare is agent.agent
    off = evaluate(agent, cfg, EvaluationConfig(episodes=2, patience="off"), progress=False)
    assert off.summary()["patience"] == "off"
    np.testing.assert_array_equal(
        off.steps["action"],
        evaluate(agent.agent, cfg, EvaluationConfig(episodes=2), progress=False).steps["action"],
    )


def test_a_record_of_other_bytes_deploys_nothing(saved_model, tmp_path):
    import shutil

    from safeland.agents import PatientAgent

    path = tmp_path / "retrained.zip"
    shutil.copy(saved_model[0], path)
    _record(path, sha256="0" * 64, deploy={"patience": 4})
    with pytest.warns(UserWarning, match="describes another model"):
        agent = make_agent(str(path))
    assert not isinstance(agent, PatientAgent)


@pytest.mark.parametrize(
    "doc, match",
    [
        ({"deploy": {"patience": -3}}, "deploy must be an object whose patience"),
        ({"deploy": {"patience": "60"}}, "deploy must be an object whose patience"),
        ({"deploy": 60}, "deploy must be an object whose patience"),
        ({"deploy": {"patience": 60}}, "sha256 must be the SHA-256"),
    ],
)
def test_a_malformed_deploy_entry_names_the_record_and_field(saved_model, tmp_path, doc, match):
    import shutil

    path = tmp_path / "bad-record.zip"
    shutil.copy(saved_model[0], path)
    _record(path, **doc)
    with pytest.raises(ValueError, match=f"bad-record.json.*{match}"):
        make_agent(str(path))


def test_an_unreadable_or_huge_record_is_refused(saved_model, tmp_path):
    import shutil

    from safeland.config import MAX_TEXT_FILE_BYTES

    path = tmp_path / "odd.zip"
    shutil.copy(saved_model[0], path)
    record = path.with_suffix(".json")
    record.write_text("{not json")
    with pytest.raises(ValueError, match="odd.json.* cannot be read"):
        make_agent(str(path))
    record.write_bytes(b" " * (MAX_TEXT_FILE_BYTES + 1))
    with pytest.raises(ValueError, match="odd.json.* must be at most"):
        make_agent(str(path))
    record.write_text('{"model": "odd.zip"}')  # a record without deploy: as trained
    from safeland.agents import PatientAgent

    assert not isinstance(make_agent(str(path)), PatientAgent)


def test_the_shipped_policy_is_deployed_with_the_planners_patience():
    from importlib.resources import files

    from safeland.agents import ExplicitLSDAgent, PatientAgent

    agent = make_agent(str(files("safeland") / "data" / "segmenter-copy-ppo-64.zip"))
    assert isinstance(agent, PatientAgent) and agent.patience == ExplicitLSDAgent().patience
    for other in ("fast-scenes-64.zip", "fast-checkerboard-64.zip"):
        assert not isinstance(make_agent(str(files("safeland") / "data" / other)), PatientAgent)


def test_a_continuous_policy_cannot_be_deployed_with_patience(tmp_path):
    from stable_baselines3 import PPO

    from safeland.envs.sb3 import SB3VecEnv

    cfg = EnvConfig().replace(motion__action_space="continuous")
    model = PPO("MultiInputPolicy", SB3VecEnv(LandingVectorEnv(2, cfg)), n_steps=8,
                batch_size=8, seed=0, device="cpu", policy_kwargs={"net_arch": [8]})  # fmt: skip
    path = tmp_path / "flyer.zip"
    model.save(path)
    _record(path, sha256=_sha256(path), deploy={"patience": 60})
    with pytest.raises(ValueError, match="flyer.json.*applies to lattice policies"):
        make_agent(str(path), cfg)
