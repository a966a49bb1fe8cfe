import json

import pytest

pytest.importorskip("stable_baselines3")

from safeland.cli import main  # noqa: E402
from safeland.train import callbacks  # noqa: E402
from safeland.train.presets import train_preset  # noqa: E402
from safeland.train.run import CheckpointError, load_checkpoint, train  # noqa: E402

TINY = train_preset("fast").replace(
    num_envs=4,
    n_steps=16,
    batch_size=32,
    n_epochs=1,
    cnn_channels=(4, 8, 8),
    image_features=16,
    pi_layers=(16,),
    vf_layers=(16,),
    checkpoint_every=64,
    torch_threads=1,
)


def test_tiny_run_end_to_end(tmp_path):
    out = tmp_path / "run"
    result = train(TINY, out, seed=3, total_steps=128, progress=False)
    assert result.num_timesteps == 128 and result.encoder == "cnn"
    record = json.loads((out / "run.json").read_text())
    assert record["seed"] == 3 and record["reward"] == "fast"
    assert record["env_config"]["reward"]["name"] == "fast"
    assert record["env_config"]["task"]["early_termination"] is False
    assert {"torch", "stable-baselines3", "numpy", "python"} <= set(record["versions"])
    assert "commit" in record["git"]
    assert record["finished"]["num_timesteps"] == 128
    from stable_baselines3 import PPO

    model = PPO.load(out / "model.zip")  # a plain SB3 zip
    assert model.num_timesteps == 128
    assert list((out / "tb").iterdir())
    with pytest.raises(FileExistsError, match="--resume"):
        train(TINY, out, seed=3, total_steps=128, progress=False)


def test_early_termination_follows_the_reward_preset(tmp_path):
    out = tmp_path / "et"
    train(TINY, out, reward="early-termination", total_steps=64, progress=False)
    record = json.loads((out / "run.json").read_text())
    assert record["env_config"]["task"]["early_termination"] is True


def test_the_env_is_closed_when_learning_fails(tmp_path, monkeypatch):
    from stable_baselines3 import PPO

    from safeland.train import run

    closed = []
    make = run.make_training_env

    def tracked(*args, **kwargs):
        env = make(*args, **kwargs)
        close = env.close
        env.close = lambda: (closed.append(True), close())
        return env

    def broken(self, *args, **kwargs):
        raise RuntimeError("learning broke")

    monkeypatch.setattr(run, "make_training_env", tracked)
    monkeypatch.setattr(PPO, "learn", broken)
    with pytest.raises(RuntimeError, match="learning broke"):
        train(TINY, tmp_path / "run", total_steps=64, progress=False)
    assert closed == [True]


def test_resume_after_interruption_continues_the_step_count(tmp_path, monkeypatch):
    out = tmp_path / "run"
    original = callbacks.ProgressBar._on_rollout_end

    def interrupt(self):
        original(self)
        if self.model.num_timesteps >= 192:
            raise KeyboardInterrupt

    monkeypatch.setattr(callbacks.ProgressBar, "_on_rollout_end", interrupt)
    with pytest.raises(KeyboardInterrupt):
        train(TINY, out, seed=1, total_steps=320, progress=False)
    monkeypatch.setattr(callbacks.ProgressBar, "_on_rollout_end", original)
    assert not (out / "model.zip").exists()
    saved = json.loads((out / "checkpoint.json").read_text())["num_timesteps"]
    assert saved == 128  # the last checkpoint before the interruption at 192
    result = train(TINY, out, resume=True, progress=False)
    assert result.num_timesteps == 320
    record = json.loads((out / "run.json").read_text())
    assert [s["start_steps"] for s in record["segments"]] == [0, 128]
    assert load_checkpoint(out / "model.zip").num_timesteps == 320
    assert len(list((out / "tb").iterdir())) == 1  # one TensorBoard run, continued


@pytest.mark.parametrize("damage", ["truncate", "garbage"])
def test_corrupted_checkpoint_names_the_file(tmp_path, damage):
    out = tmp_path / "run"
    train(TINY, out, total_steps=64, progress=False)
    ckpt = out / "checkpoint.zip"
    data = ckpt.read_bytes()
    ckpt.write_bytes(data[: len(data) // 2] if damage == "truncate" else b"not a zip" * 10)
    with pytest.raises(CheckpointError, match="checkpoint.zip"):
        train(TINY, out, resume=True, total_steps=128, progress=False)
    assert (out / "model.zip").exists()  # nothing already written is lost


def test_resume_without_a_run(tmp_path):
    with pytest.raises(CheckpointError, match="run.json"):
        train(TINY, tmp_path, resume=True, progress=False)


def test_resume_refuses_a_run_record_over_the_size_limit(tmp_path):
    from safeland.config import MAX_RECORD_BYTES

    with open(tmp_path / "run.json", "wb") as fh:  # sparse: no disk space
        fh.truncate(MAX_RECORD_BYTES + 1)
    with pytest.raises(CheckpointError, match=rf"^run record '.*run\.json' must be at most "
                       rf"{MAX_RECORD_BYTES} bytes, got {MAX_RECORD_BYTES + 1}$"):  # fmt: skip
        train(TINY, tmp_path, resume=True, progress=False)


def test_cli_rejects_bad_names(tmp_path, capsys):
    assert main(["train", "--preset", "slow", "--out", str(tmp_path / "a")]) == 2
    assert "thesis" in capsys.readouterr().err
    assert main(["train", "--reward", "nope", "--out", str(tmp_path / "b")]) == 2
    assert "early-termination" in capsys.readouterr().err
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_linear_lr_schedule_decays_to_zero(tmp_path):
    from stable_baselines3 import PPO

    result = train(TINY.replace(lr_schedule="linear"), tmp_path / "run", total_steps=128,
                   progress=False)  # fmt: skip
    model = PPO.load(result.model_path)
    assert model.lr_schedule(1.0) == pytest.approx(TINY.learning_rate)
    assert model.lr_schedule(0.5) == pytest.approx(TINY.learning_rate / 2)
    assert model.lr_schedule(0.0) == 0.0
    lr_now = model.policy.optimizer.param_groups[0]["lr"]
    assert lr_now < TINY.learning_rate / 2  # the last update ran with a decayed rate


def test_init_from_copies_the_weights(tmp_path):
    import torch

    from safeland.config import EnvConfig
    from safeland.train.run import build_model, initialise_from, make_training_env

    source = train(TINY, tmp_path / "a", seed=5, total_steps=64, progress=False)
    env = make_training_env(EnvConfig().replace(reward="fast"), TINY.num_envs, seed=9)
    model = build_model(TINY, env, seed=9)
    note = initialise_from(model, source.model_path)
    theirs = load_checkpoint(source.model_path).policy.state_dict()
    for key, value in model.policy.state_dict().items():
        assert torch.equal(value, theirs[key]), key
    assert note["num_timesteps"] == 64 and len(note["sha256"]) == 64
    their_adam = load_checkpoint(source.model_path).policy.optimizer.state_dict()["state"]
    our_adam = model.policy.optimizer.state_dict()["state"]
    assert their_adam.keys() == our_adam.keys() and their_adam
    for k in their_adam:
        assert torch.equal(our_adam[k]["exp_avg"], their_adam[k]["exp_avg"])
    env.close()

    result = train(TINY, tmp_path / "b", init_from=source.model_path, total_steps=64,
                   progress=False)  # fmt: skip
    record = json.loads((tmp_path / "b" / "run.json").read_text())
    assert record["init_from"]["path"] == str(source.model_path)
    assert result.num_timesteps == 64  # the step count starts at 0


def test_init_from_another_architecture_fails_and_writes_nothing(tmp_path):
    source = train(TINY, tmp_path / "a", total_steps=64, progress=False)
    out = tmp_path / "b"
    with pytest.raises(CheckpointError, match="another architecture.*cnn_channels"):
        train(TINY.replace(cnn_channels=(4, 8, 16)), out, init_from=source.model_path,
              total_steps=64, progress=False)  # fmt: skip
    assert not out.exists()
    with pytest.raises(CheckpointError, match="missing.zip"):
        train(TINY, out, init_from=tmp_path / "missing.zip", total_steps=64, progress=False)
    assert not out.exists()
    with pytest.raises(ValueError, match="--resume"):
        train(TINY, tmp_path / "a", resume=True, init_from=source.model_path, progress=False)


def test_cli_hp_overrides_are_recorded_and_checked(tmp_path, capsys):
    out = tmp_path / "run"
    args = ["train", "--out", str(out), "--total-steps", "64", "--no-progress",
            "--hp", "num_envs=4", "--hp", "n_steps=16", "--hp", "batch_size=32",
            "--hp", "cnn_channels=4,8,8", "--hp", "image_features=16", "--hp",
            "lr_schedule=linear"]  # fmt: skip
    assert main(args) == 0
    record = json.loads((out / "run.json").read_text())
    assert record["preset"]["lr_schedule"] == "linear"
    assert record["preset"]["cnn_channels"] == [4, 8, 8]
    assert main(["train", "--out", str(tmp_path / "x"), "--hp", "gamma=2"]) == 2
    assert "TrainPreset.gamma" in capsys.readouterr().err
    assert main(["train", "--out", str(out), "--resume", "--hp", "ent_coef=0"]) == 2
    assert "--hp cannot change a run being resumed" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_new_run_refuses_a_folder_that_is_not_a_run(tmp_path, capsys):
    out = tmp_path / "someone"
    out.mkdir()
    (out / "model.zip").write_bytes(b"someone's model")
    assert main(["train", "--out", str(out), "--total-steps", "64", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "holds no safeland run" in err and len(err.strip().splitlines()) == 1
    assert (out / "model.zip").read_bytes() == b"someone's model"
    assert sorted(p.name for p in out.iterdir()) == ["model.zip"]


def test_a_run_with_the_geofence_observation_trains_and_evaluates(tmp_path):
    from safeland.agents.sb3 import load_sb3_agent
    from safeland.config import EnvConfig, EvaluationConfig
    from safeland.evaluation import evaluate

    cfg = EnvConfig().replace(task__observe_geofence=True, task__max_steps=20)
    train(TINY, tmp_path / "run", seed=1, total_steps=64, config=cfg, progress=False)
    record = json.loads((tmp_path / "run" / "run.json").read_text())
    assert record["env_config"]["task"]["observe_geofence"] is True
    agent = load_sb3_agent(str(tmp_path / "run" / "model.zip"))
    assert agent.observation_space["geofence"].shape == (4,) and agent.needs_geofence
    # Evaluated in a config without it, the policy still gets the observation it knows.
    plain = EnvConfig().replace(task__max_steps=20)
    result = evaluate(agent, plain, EvaluationConfig(episodes=2, num_envs=2), progress=False)
    assert result.num_episodes == 2 and result.config.task.observe_geofence


def test_a_run_stopped_before_its_model_file_finishes_on_resume(tmp_path):
    # model.zip is written last: without it the run resumes from its final checkpoint,
    # trains no step and writes it (a sweep's trial killed in that moment, issue 15)
    out = tmp_path / "run"
    train(TINY, out, total_steps=128, progress=False)
    (out / "model.zip").unlink()
    result = train(TINY, out, resume=True, progress=False)
    record = json.loads((out / "run.json").read_text())
    assert result.num_timesteps == 128 and (out / "model.zip").is_file()
    assert [(s["start_steps"], s["end_steps"]) for s in record["segments"]] == [
        (0, 128),
        (128, 128),
    ]
    assert record["finished"]["num_timesteps"] == 128


def _tiny_continuous(name):
    return train_preset(name).replace(
        num_envs=4, n_steps=16, batch_size=32, n_epochs=1, cnn_channels=(4, 8, 8),
        image_features=16, pi_layers=(16,), vf_layers=(16,), checkpoint_every=64,
        torch_threads=1, numba_threads=1, learning_starts=16, buffer_size=256,
    )  # fmt: skip


@pytest.mark.parametrize("name, algo", [("fast-continuous", "PPO"), ("sac-continuous", "SAC")])
def test_continuous_presets_train_load_and_evaluate_in_wind(tmp_path, name, algo):
    from safeland.agents.sb3 import load_sb3_agent
    from safeland.config import EnvConfig, EvaluationConfig
    from safeland.evaluation import evaluate

    cfg = EnvConfig().replace(wind="breeze", motion__action_space="continuous")
    out = tmp_path / "run"
    train(_tiny_continuous(name), out, seed=2, total_steps=128, config=cfg, progress=False)
    record = json.loads((out / "run.json").read_text())
    assert record["preset"]["algorithm"] == algo and record["reward"] == "continuous"
    env = EnvConfig.from_dict(record["env_config"])
    assert env.continuous and env.task.observe_vertical_speed and env.wind.name == "breeze"
    agent = load_sb3_agent(str(out / "model.zip"))  # through model_file: nothing unpickled
    assert type(agent.model).__name__ == algo and agent.model.action_space.shape == (4,)
    result = evaluate(agent, env.replace(task__max_steps=15),
                      EvaluationConfig(episodes=2, num_envs=2), progress=False)  # fmt: skip
    assert result.steps["action"].shape[1:] == (4,)
    assert "touchdown_speed" in result.summary() and "crash" in result.summary()["outcomes"]


def test_sac_run_resumes(tmp_path, monkeypatch):
    out = tmp_path / "run"
    preset = _tiny_continuous("sac-continuous")
    train(preset, out, seed=0, total_steps=64, progress=False)
    result = train(preset, out, total_steps=128, resume=True, progress=False)
    assert result.num_timesteps == 128


def test_sac_needs_the_continuous_task(tmp_path):
    from safeland.config import ConfigError

    preset = _tiny_continuous("sac-continuous").replace(env=())
    with pytest.raises(ConfigError, match="SAC.*continuous"):
        train(preset, tmp_path / "run", total_steps=64, progress=False)


def test_model_selection_keeps_the_most_successful_policy(tmp_path, monkeypatch):
    import safeland.evaluation

    scores = iter([1, 3, 2, 3])  # successes at 64, 128, 192 and the end (256)
    real = safeland.evaluation.evaluate

    def scored(agent, config, evaluation, **kw):
        result = real(agent, config.replace(task__max_steps=3), evaluation, **kw)
        wins = next(scores)
        result.episodes["outcome"][:] = "timeout"
        result.episodes["outcome"][:wins] = "success"
        return result

    monkeypatch.setattr(safeland.evaluation, "evaluate", scored)
    out = tmp_path / "run"
    preset = TINY.replace(select_every=64, select_episodes=4, select_seed=2)
    train(preset, out, total_steps=256, progress=False)
    selection = json.loads((out / "run.json").read_text())["selection"]
    assert selection["history"] == [[64, 1], [128, 3], [192, 2], [256, 3]]
    assert selection["best"] == {"steps": 256, "successes": 3, "episodes": 4}  # a tie: later
    assert selection["seed"] == 2 and selection["model"] == "best.zip"
    assert load_checkpoint(out / "best.zip").num_timesteps == 256


def test_model_selection_leaves_training_unchanged(tmp_path):
    import torch

    from safeland.config import EnvConfig

    picked = train(TINY.replace(select_every=64, select_episodes=2), tmp_path / "b", seed=4,
                   config=EnvConfig().replace(task__max_steps=20), total_steps=192,
                   progress=False)  # fmt: skip
    ref = train(TINY, tmp_path / "c", seed=4, config=EnvConfig().replace(task__max_steps=20),
                total_steps=192, progress=False)  # fmt: skip
    a = load_checkpoint(picked.model_path).policy.state_dict()
    b = load_checkpoint(ref.model_path).policy.state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)  # greedy episodes draw no training randomness
    assert picked.num_timesteps == ref.num_timesteps == 192
    assert (tmp_path / "b" / "best.zip").is_file() and not (tmp_path / "c" / "best.zip").exists()


@pytest.fixture
def flown(monkeypatch):
    """The scene set of each model-selection evaluation, in order (its episodes cut short)."""
    import safeland.evaluation

    names = []
    real = safeland.evaluation.evaluate

    def recorded(agent, config, evaluation, **kw):
        names.append(config.scene.name)
        return real(agent, config.replace(task__max_steps=3), evaluation, **kw)

    monkeypatch.setattr(safeland.evaluation, "evaluate", recorded)
    return names


def test_model_selection_flies_the_validation_scenes(tmp_path, flown):
    out = tmp_path / "run"
    preset = TINY.replace(select_every=64, select_episodes=2, select_scenes="urban:900-901")
    train(preset, out, total_steps=128, progress=False)
    assert flown == ["urban:900-901", "urban:900-901"]  # at 64 steps and at the end
    selection = json.loads((out / "run.json").read_text())["selection"]
    assert selection["scenes"] == "urban:900-901"
    assert [steps for steps, _ in selection["history"]] == [64, 128]


def test_model_selection_scenes_default_to_the_training_scenes(tmp_path, flown):
    out = tmp_path / "run"
    train(TINY.replace(select_every=128, select_episodes=2), out, total_steps=128,
          progress=False)  # fmt: skip
    assert flown == ["checkerboard"]
    assert json.loads((out / "run.json").read_text())["selection"]["scenes"] == "checkerboard"


def test_model_selection_scenes_must_be_a_scene_set_apart_from_training(tmp_path):
    from safeland.config import ConfigError, EnvConfig

    with pytest.raises(ConfigError, match="TrainPreset.select_scenes.*urbn:0-9"):
        TINY.replace(select_scenes="urbn:0-9")
    config = EnvConfig().replace(scene__name="urban:0-9")
    preset = TINY.replace(select_every=64, select_scenes="urban:5-14")
    with pytest.raises(ConfigError, match="TrainPreset.select_scenes.*disjoint.*urban:5"):
        train(preset, tmp_path / "run", config=config, total_steps=64, progress=False)
    assert not (tmp_path / "run").exists() or not any((tmp_path / "run").iterdir())


@pytest.mark.parametrize(
    ("field", "value"),
    [("select_every", -1), ("select_episodes", 0), ("select_seed", -3), ("target_kl", 0.0)],
)
def test_model_selection_fields_are_checked(field, value):
    from safeland.config import ConfigError

    with pytest.raises(ConfigError, match=f"TrainPreset.{field}"):
        TINY.replace(**{field: value})


def test_reward_normalisation_is_saved_in_json_and_restored_on_resume(tmp_path, monkeypatch):
    from stable_baselines3.common.vec_env import VecNormalize

    from safeland.train import run as run_module

    out = tmp_path / "run"
    preset = TINY.replace(normalize_reward=True)
    train(preset, out, seed=1, total_steps=128, progress=False)
    stats = json.loads((out / "checkpoint.json").read_text())["reward_normalization"]
    assert stats["count"] > 100 and stats["var"] > 0 and len(stats["returns"]) == TINY.num_envs
    restored = {}
    real = run_module.restore_reward_statistics

    def spy(env, saved, where):
        assert isinstance(env, VecNormalize) and env.norm_obs is False and env.norm_reward
        real(env, saved, where)
        restored.update(mean=float(env.ret_rms.mean), count=float(env.ret_rms.count))

    monkeypatch.setattr(run_module, "restore_reward_statistics", spy)
    train(preset, out, resume=True, total_steps=192, progress=False)
    assert restored == {"mean": stats["mean"], "count": stats["count"]}


@pytest.mark.parametrize(
    "stats",
    [None, {"mean": 0.0, "var": -1.0, "count": 5.0, "returns": [0.0] * 4},
     {"mean": float("nan"), "var": 1.0, "count": 5.0, "returns": [0.0] * 4},
     {"mean": 0.0, "var": 1.0, "count": 5.0, "returns": [0.0] * 3}],
)  # fmt: skip
def test_bad_reward_statistics_name_the_file(stats):
    from safeland.config import EnvConfig
    from safeland.train.run import make_training_env, restore_reward_statistics

    env = make_training_env(EnvConfig(), 4, seed=0, normalize_reward=True)
    try:
        with pytest.raises(CheckpointError, match="checkpoint.json.*reward_normalization"):
            restore_reward_statistics(env, stats, "checkpoint file 'checkpoint.json'")
    finally:
        env.close()


@pytest.mark.parametrize("text, match", [("{not json", "is not valid JSON"),
                                         ("[1, 2]", "is not a JSON object"),
                                         (None, "must be at most 16777216 bytes")])  # fmt: skip
def test_a_broken_checkpoint_json_names_the_file_on_resume(tmp_path, text, match):
    out = tmp_path / "run"
    preset = TINY.replace(normalize_reward=True)
    train(preset, out, seed=1, total_steps=64, progress=False)
    (out / "model.zip").unlink()  # as if stopped after its last checkpoint
    if text is None:  # over the size limit, sparse
        with open(out / "checkpoint.json", "r+b") as fh:
            fh.truncate((16 << 20) + 1)
    else:
        (out / "checkpoint.json").write_text(text)
    with pytest.raises(CheckpointError, match=f"checkpoint file .*checkpoint.json.* {match}"):
        train(preset, out, resume=True, total_steps=128, progress=False)


def test_target_kl_reaches_ppo_and_survives_the_model_file(tmp_path):
    out = tmp_path / "run"
    train(TINY.replace(target_kl=0.03), out, total_steps=64, progress=False)
    assert load_checkpoint(out / "model.zip").target_kl == pytest.approx(0.03)


def _weights(model, part):
    return {k: v.clone() for k, v in model.policy.state_dict().items() if part(k)}


def _is_critic(key):
    return key.startswith(("value_net.", "mlp_extractor.value_net."))


def test_critic_warmup_holds_the_actor_then_releases_it(tmp_path):
    import torch

    source = train(TINY, tmp_path / "a", seed=5, total_steps=64, progress=False)
    start = load_checkpoint(source.model_path)
    actor0 = _weights(start, lambda k: not _is_critic(k))
    critic0 = _weights(start, _is_critic)
    warm = TINY.replace(critic_warmup=128)  # the first two updates (64 steps each)
    held = train(warm, tmp_path / "b", init_from=source.model_path, total_steps=128,
                 progress=False)  # fmt: skip
    model = load_checkpoint(held.model_path)
    for k, v in _weights(model, lambda k: not _is_critic(k)).items():
        assert torch.equal(v, actor0[k]), k  # the actor and the shared encoder are held
    assert any(not torch.equal(v, critic0[k]) for k, v in _weights(model, _is_critic).items())

    released = train(warm, tmp_path / "c", init_from=source.model_path, total_steps=256,
                     progress=False)  # fmt: skip
    model = load_checkpoint(released.model_path)
    after = _weights(model, lambda k: k.startswith("action_net."))
    assert any(not torch.equal(v, actor0[k]) for k, v in after.items())


def test_critic_warmup_is_checked():
    from safeland.config import ConfigError

    with pytest.raises(ConfigError, match="TrainPreset.critic_warmup"):
        TINY.replace(critic_warmup=-1)
    with pytest.raises(ConfigError, match="0 unless algorithm is PPO"):
        TINY.replace(critic_warmup=100, algorithm="SAC")
