"""Train PPO or SAC (Stable-Baselines3) on the landing task into a run directory, and resume it.

A run directory holds::

    run.json          preset, full env config, seed, versions, git commit, encoder, progress
    checkpoint.zip    the latest checkpoint (written atomically), checkpoint.json its steps
    model.zip         the final model: a plain SB3 zip (PPO.load, or SAC.load, reads it)
    best.zip          with model selection (``--hp select_every=N``): the policy that landed
                      most often on the selection episodes (``run.json`` ``selection``)
    tb/               TensorBoard logs (success rate, each reward term, outcomes, losses)

:func:`train` starts a run or, with ``resume=True``, continues one from its last checkpoint,
continuing the step count, the TensorBoard log and the budget (so schedules continue too).
Early termination (thesis 5.3) is switched on in training where the reward preset says the
thesis trained with it; evaluation never uses it.
"""

from __future__ import annotations

import dataclasses
import json
import platform
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from safeland.config import (
    MAX_RECORD_BYTES,
    MAX_ROLLOUT_BYTES,
    CameraConfig,
    ConfigError,
    EnvConfig,
    RewardConfig,
    from_mapping,
    load_json,
    read_user_text,
    require,
    reward_preset,
)
from safeland.evaluation.seeds import EVALUATION_SEED_OFFSET
from safeland.sim.scenes.make import scene_cache_note
from safeland.sim.scenes.spec import check_disjoint
from safeland.train.presets import ENCODERS, TrainPreset

__all__ = [
    "CheckpointError",
    "TrainResult",
    "train",
    "training_env_config",
    "build_model",
    "make_training_env",
    "load_checkpoint",
    "read_run_record",
    "package_versions",
    "git_commit",
]

RUN_FILE = "run.json"
CHECKPOINT = "checkpoint.zip"
CHECKPOINT_META = "checkpoint.json"
"""Beside :data:`CHECKPOINT`: its step count, time and reward normaliser's statistics (JSON)."""
MODEL = "model.zip"
BEST = "best.zip"
"""With model selection (``TrainPreset.select_every``): the policy that landed most often."""


class CheckpointError(ValueError):
    """A checkpoint or run directory cannot be used; the message names the file."""


@dataclass(frozen=True)
class TrainResult:
    """What a finished :func:`train` call produced."""

    out: Path
    """The run directory."""
    model_path: Path
    """``out / "model.zip"``."""
    num_timesteps: int
    """Env steps trained in total (across resumes)."""
    wall_s: float
    """Wall time of this call's training (model construction and learning), seconds."""
    steps_per_s: float
    """Env steps per second of this call, rollouts and updates together."""
    encoder: str
    """The image encoder that ran (``cnn`` or ``mobilenet-v2``)."""
    best: dict[str, Any] | None = None
    """With model selection: the kept policy's ``steps``, ``successes`` and ``episodes``
    (``run.json`` ``selection.best``), saved as :attr:`best_path`; None without it."""

    @property
    def best_path(self) -> Path | None:
        """``out / "best.zip"`` with model selection, else None."""
        return None if self.best is None else self.out / BEST


def _require_sb3() -> None:
    try:
        import stable_baselines3  # noqa: F401
        import torch  # noqa: F401
    except ImportError as exc:
        raise ImportError(
            f"training needs torch and Stable-Baselines3 ({exc}): pip install 'safeland[sb3]'"
        ) from exc


def package_versions() -> dict[str, str]:
    """Versions of Python and of the packages a run depends on."""
    import importlib.metadata as md

    versions = {"python": platform.python_version()}
    for name in ("safeland", "numpy", "gymnasium", "numba", "torch", "stable-baselines3"):
        try:
            versions[name] = md.version(name)
        except md.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def git_commit(path: Path | None = None) -> dict[str, Any]:
    """The git commit of the safeland source tree and whether it had uncommitted changes."""
    where = Path(path) if path is not None else Path(__file__).resolve().parent
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=where, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=where,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return {"commit": None, "dirty": None}
    return {"commit": commit, "dirty": bool(dirty)}


def training_env_config(
    config: EnvConfig | None, reward: str | RewardConfig, env: tuple = ()
) -> EnvConfig:
    """The env config training uses: ``config`` with a preset's ``env`` overrides
    (:attr:`~safeland.train.presets.TrainPreset.env`), reward ``reward`` (a preset name or a
    :class:`RewardConfig`) and early termination on exactly when the thesis trained that
    reward with it (thesis 5.3)."""
    rc = reward if isinstance(reward, RewardConfig) else reward_preset(reward)
    base = config if config is not None else EnvConfig()
    if env:
        base = base.replace(**dict(env))
    return base.replace(reward=rc, task__early_termination=rc.train_with_early_termination)


def make_training_env(
    config: EnvConfig,
    num_envs: int,
    seed: int,
    bootstrap_time_limit: bool = True,
    normalize_reward: bool = False,
    gamma: float = 0.99,
):
    """The batched env as an SB3 ``VecEnv`` (with episode statistics of the raw rewards),
    seeded with ``seed``; with ``normalize_reward`` its rewards scaled by SB3's
    ``VecNormalize`` (returns discounted at ``gamma``; observations untouched)."""
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from safeland.envs.sb3 import SB3VecEnv
    from safeland.envs.vector import LandingVectorEnv

    venv = LandingVectorEnv(num_envs, config=config)
    vec = VecMonitor(SB3VecEnv(venv, bootstrap_time_limit=bootstrap_time_limit))
    if normalize_reward:
        vec = VecNormalize(vec, norm_obs=False, norm_reward=True, gamma=gamma)
    vec.seed(seed)
    return vec


def restore_reward_statistics(env: Any, stats: Any, where: str) -> None:
    """Set a training env's reward normaliser from the record
    :func:`~safeland.train.callbacks.reward_statistics` saved, every
    number checked (CheckpointError naming ``where`` for anything else)."""
    import math

    import numpy as np

    ok = isinstance(stats, dict) and all(
        isinstance(stats.get(k), (int, float)) and math.isfinite(stats[k])
        for k in ("mean", "var", "count")
    )
    returns = stats.get("returns") if isinstance(stats, dict) else None
    ok = ok and isinstance(returns, list) and len(returns) == len(env.returns)
    ok = ok and all(isinstance(r, (int, float)) and math.isfinite(r) for r in returns)
    if not ok or stats["var"] < 0 or stats["count"] <= 0:
        raise CheckpointError(
            f"{where}: 'reward_normalization' must hold finite mean, var >= 0, count > 0 and "
            f"{len(env.returns)} returns"
        )
    env.ret_rms.mean, env.ret_rms.var = float(stats["mean"]), float(stats["var"])
    env.ret_rms.count = float(stats["count"])
    env.returns = np.asarray(returns, dtype=np.float64)


def _restore_saved_reward_statistics(env: Any, meta: Path) -> None:
    """Restore the reward normaliser's statistics a run's ``checkpoint.json`` holds, if it
    holds any; CheckpointError naming the file when it is not a JSON object."""
    if not meta.is_file():
        return
    where = f"checkpoint file {str(meta)!r}"
    try:
        doc = load_json(read_user_text(meta, MAX_RECORD_BYTES, "checkpoint file", CheckpointError))
    except CheckpointError:  # over the size limit, naming the file
        raise
    except ValueError as exc:
        raise CheckpointError(f"{where} is not valid JSON: {exc}") from None
    if not isinstance(doc, dict):
        raise CheckpointError(f"{where} is not a JSON object")
    if doc.get("reward_normalization") is not None:
        restore_reward_statistics(env, doc["reward_normalization"], where)


def resolve_encoder(
    preset: TrainPreset, mobilenet_weights: str | None, segmenter: str | None = None
) -> tuple[str, str]:
    """``(encoder that will run, why)``. MobileNetV2 falls back to the CNN when no weights file
    is given; a given file is checked at once (it must exist and be torchvision's ImageNet
    ``mobilenet_v2`` state dict), raising :class:`~safeland.train.mobilenet.MobileNetWeightsError`
    naming it otherwise. The segmenter encoder has no fallback (a policy without its detector
    is another method)."""
    if preset.encoder == "segmenter":
        if segmenter is None:
            raise ValueError(
                "encoder 'segmenter' needs a detector: pass --segmenter FILE (made by "
                "safeland train-segmenter)"
            )
        return "segmenter", f"frozen learned landing-site detector from {segmenter}"
    if segmenter is not None:
        raise ValueError(
            f"--segmenter is used only by encoder 'segmenter'; this preset's encoder is "
            f"{preset.encoder!r} (add --hp encoder=segmenter)"
        )
    if preset.encoder == "mobilenet-v2":
        if mobilenet_weights is None:
            from safeland.train.extractors import mobilenet_unavailable_reason

            return "cnn", mobilenet_unavailable_reason(None)
        from safeland.agents.detector import file_sha256
        from safeland.train.mobilenet import load_mobilenet_v2

        load_mobilenet_v2(mobilenet_weights)
        digest = file_sha256(mobilenet_weights)
        return "mobilenet-v2", f"weights {mobilenet_weights}, SHA-256 {digest}"
    return "cnn", "trainable CNN encoder (preset)"


_ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "leaky-relu": "LeakyReLU"}


def policy_kwargs(
    preset: TrainPreset,
    encoder: str,
    mobilenet_weights: str | None,
    segmenter_arch: dict | None = None,
) -> dict:
    """``policy_kwargs`` of :class:`~safeland.train.policies.LandingPolicy` for ``preset``:
    features extractor, actor/critic MLPs, activations, initialisation, quirks.
    ``segmenter_arch`` is the detector's architecture (the ``arch`` of its file).

    The frozen MobileNetV2 is shared by actor and critic whatever the preset says: with
    nothing of it trained, one copy computes the same features as two, at half the cost.
    """
    from torch import nn

    from safeland.train.extractors import MobileNetV2Features, SegmenterFeatures, SmallCNN

    if encoder == "mobilenet-v2":
        extractor = MobileNetV2Features
        extractor_kwargs = {"weights_path": mobilenet_weights}
    elif encoder == "segmenter":
        extractor = SegmenterFeatures
        extractor_kwargs = {
            "arch": dict(segmenter_arch or {}),
            "image_features": preset.image_features,
        }
    else:
        extractor = SmallCNN
        extractor_kwargs = {
            "channels": tuple(preset.cnn_channels),
            "image_features": preset.image_features,
        }
    if encoder != "segmenter":
        extractor_kwargs["altitude_input"] = preset.altitude_input
    critic = preset.critic_activation
    if preset.algorithm == "SAC":  # SB3's SAC MultiInputPolicy: actor and twin critics
        return {
            "features_extractor_class": extractor,
            "features_extractor_kwargs": extractor_kwargs,
            "net_arch": {"pi": list(preset.pi_layers), "qf": list(preset.vf_layers)},
            "activation_fn": getattr(nn, _ACTIVATIONS[preset.activation]),
            "share_features_extractor": preset.share_features_extractor,
        }
    kwargs = {
        "features_extractor_class": extractor,
        "features_extractor_kwargs": extractor_kwargs,
        "net_arch": {"pi": list(preset.pi_layers), "vf": list(preset.vf_layers)},
        "activation_fn": getattr(nn, _ACTIVATIONS[preset.activation]),
        "vf_activation_fn": getattr(nn, _ACTIVATIONS[critic]) if critic else None,
        "init": preset.init,
        "thesis_quirks": preset.thesis_quirks,
        "share_features_extractor": preset.share_features_extractor or encoder == "mobilenet-v2",
    }
    if preset.log_std_init != 0.0:  # a Gaussian policy's (SB3's default 0 is left out)
        kwargs["log_std_init"] = preset.log_std_init
    return kwargs


def build_model(
    preset: TrainPreset,
    env: Any,
    seed: int,
    tensorboard_log: str | None = None,
    encoder: str = "cnn",
    mobilenet_weights: str | None = None,
    segmenter: str | None = None,
):
    """An SB3 ``PPO`` (or ``SAC``, :attr:`TrainPreset.algorithm`) with ``preset``'s
    hyperparameters on ``env`` (no fork of SB3).

    With encoder ``segmenter``, the detector's weights are copied from the file
    ``segmenter`` into every :class:`~safeland.train.extractors.SegmenterFeatures`."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.utils import LinearSchedule

    from safeland.train.policies import LandingPolicy

    arch = None
    if encoder == "segmenter":
        from safeland.train.segmenter import load_segmenter

        net, _ = load_segmenter(segmenter)
        arch = {**dataclasses.asdict(net.arch), "dilations": list(net.arch.dilations)}
    learning_rate = (
        LinearSchedule(preset.learning_rate, 0.0, 1.0)
        if preset.lr_schedule == "linear"
        else preset.learning_rate
    )
    if preset.algorithm == "SAC":
        return _build_sac(preset, env, seed, tensorboard_log, learning_rate,
                          policy_kwargs(preset, encoder, mobilenet_weights, arch))  # fmt: skip
    model = PPO(
        LandingPolicy,
        env,
        learning_rate=learning_rate,
        n_steps=preset.n_steps,
        batch_size=preset.batch_size,
        n_epochs=preset.n_epochs,
        gamma=preset.gamma,
        gae_lambda=preset.gae_lambda,
        clip_range=preset.clip_range,
        ent_coef=preset.ent_coef,
        vf_coef=preset.vf_coef,
        max_grad_norm=preset.max_grad_norm,
        normalize_advantage=preset.normalize_advantage,
        target_kl=preset.target_kl,
        policy_kwargs=policy_kwargs(preset, encoder, mobilenet_weights, arch),
        tensorboard_log=tensorboard_log,
        seed=seed,
        device="cpu",
        verbose=0,
    )
    if encoder == "segmenter":
        from safeland.train.extractors import SegmenterFeatures

        for module in model.policy.modules():
            if isinstance(module, SegmenterFeatures):
                module.load_detector(segmenter)
    return model


def _build_sac(preset: TrainPreset, env: Any, seed: int, tensorboard_log: str | None,
               learning_rate: Any, kwargs: dict) -> Any:  # fmt: skip
    """SB3's ``SAC`` with ``preset``'s fields on the continuous task's ``env``."""
    from gymnasium import spaces
    from stable_baselines3 import SAC

    if not isinstance(env.action_space, spaces.Box):
        raise ConfigError(
            f"TrainPreset.algorithm 'SAC' needs the continuous task (continuous actions), got "
            f"{env.action_space}: set motion__action_space=continuous"
        )
    return SAC(
        "MultiInputPolicy",
        env,
        learning_rate=learning_rate,
        buffer_size=preset.buffer_size,
        learning_starts=preset.learning_starts,
        batch_size=preset.batch_size,
        tau=preset.tau,
        gamma=preset.gamma,
        train_freq=preset.train_freq,
        gradient_steps=preset.gradient_steps,
        ent_coef="auto" if preset.sac_auto_entropy else preset.ent_coef,
        policy_kwargs=kwargs,
        tensorboard_log=tensorboard_log,
        seed=seed,
        device="cpu",
        verbose=0,
    )


def load_checkpoint(path: Path, env: Any = None, **kwargs: Any):
    """The PPO model of the SB3 zip at ``path``, loaded without unpickling anything
    (:mod:`safeland.agents.model_file`); raises :class:`CheckpointError` naming ``path`` and
    the entry if it is missing, truncated, not an SB3 PPO zip or holds an object safeland
    does not rebuild."""
    model, _ = _load_zip(path, env, **kwargs)
    return model


def _load_zip(
    path: str | Path,
    env: Any = None,
    what: str = "checkpoint",
    training: bool = True,
    algorithm: str = "PPO",
    **kwargs,
) -> tuple[Any, str]:
    """``(model, SHA-256 of the bytes it was loaded from)`` of the ``algorithm`` zip at
    ``path``."""
    from safeland.agents.model_file import ModelFileError, load_model, read_model_file

    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{what} {str(path)!r} does not exist")
    try:
        model_file = read_model_file(path)
        model = load_model(model_file, algorithm, env, for_training=training, **kwargs)
        return model, model_file.sha256
    except ModelFileError as exc:
        raise CheckpointError(str(exc)) from None


def initialise_from(model: Any, path: str | Path) -> dict[str, Any]:
    """Copy the policy (and Adam state) of the SB3 zip at ``path`` into ``model``, a new model
    of the same architecture: a warm start (fine-tuning). Returns what ``run.json`` records.

    Raises :class:`CheckpointError` naming ``path`` if it is missing, not an SB3 zip, or holds
    a network of another shape (naming the first parameters that differ).
    """
    path = Path(path)
    source, sha256 = _load_zip(
        path, what="--init-from model file", algorithm=type(model).__name__
    )  # validates the file, naming it; hashed before loading
    theirs = source.policy.state_dict()
    ours = model.policy.state_dict()
    differ = sorted(
        k for k in set(theirs) | set(ours)
        if k not in theirs or k not in ours or theirs[k].shape != ours[k].shape
    )  # fmt: skip
    if differ:
        raise CheckpointError(
            f"--init-from {str(path)!r} holds a network of another architecture than the "
            f"preset's (parameters that differ: {differ[:4]}); train with the same preset "
            f"fields (cnn_channels, image_features, pi_layers, vf_layers, encoder)"
        )
    model.policy.load_state_dict(theirs)
    model.policy.optimizer.load_state_dict(source.policy.optimizer.state_dict())
    return {"path": str(path), "sha256": sha256, "num_timesteps": int(source.num_timesteps)}


def check_new_run_dir(out: Path) -> None:
    """Refuse (FileExistsError naming it) an ``out`` that is a file, a link, already holds a
    run, or holds anything else: a new run starts in a missing or empty folder only."""
    if out.is_symlink() or (out.exists() and not out.is_dir()):
        raise FileExistsError(f"--out {str(out)!r} exists and is not a folder")
    if (out / RUN_FILE).exists():
        raise FileExistsError(
            f"{str(out)!r} already holds a run ({RUN_FILE}); pass --resume to continue it "
            f"or choose another --out"
        )
    if out.is_dir() and any(out.iterdir()):
        raise FileExistsError(
            f"--out {str(out)!r} is not empty and holds no safeland run ({RUN_FILE}); a new "
            "run starts in a missing or empty folder: choose another --out"
        )


def _segmenter_record(
    segmenter: str | None, camera: CameraConfig, command: str = "safeland train"
) -> dict[str, Any]:
    """run.json entries of the detector a segmenter-encoder run starts from (a note on
    stderr, from ``command``, when it was trained with another camera than ``camera``)."""
    if segmenter is None:
        return {}
    from safeland.agents.detector import camera_note
    from safeland.train.segmenter import file_sha256, load_segmenter

    _, meta = load_segmenter(segmenter)
    note = camera_note(meta, camera)
    if note is not None:
        print(f"{command}: note: {note}", file=sys.stderr)
    return {
        "segmenter": segmenter,
        "segmenter_sha256": file_sha256(segmenter),
        "segmenter_meta": meta,
    }


def _write_json(path: Path, doc: dict) -> None:
    from safeland.train.callbacks import atomic_save

    data = (json.dumps(doc, indent=2, default=str) + "\n").encode()
    atomic_save(lambda f: f.write(data), path)


def check_seed(seed: Any) -> None:
    """A training seed is an integer in [0, EVALUATION_SEED_OFFSET): evaluation episodes are
    seeded from there on, so no training env ever starts as an evaluation episode does."""
    require(
        isinstance(seed, int) and not isinstance(seed, bool)
        and 0 <= seed < EVALUATION_SEED_OFFSET,
        "the training seed (--seed)",
        f"an integer in [0, {EVALUATION_SEED_OFFSET:_}) (evaluation seeds start there)",
        seed,
    )  # fmt: skip


def check_rollout_size(preset: TrainPreset, config: EnvConfig) -> None:
    """Refuse a preset whose rollout buffer would hold more than :data:`MAX_ROLLOUT_BYTES`
    of observations (float32 images and altitudes), before anything is allocated."""
    cam = config.camera
    samples = preset.n_steps * preset.num_envs
    size = samples * 4 * (3 * cam.width * cam.height + 1)
    require(
        size <= MAX_ROLLOUT_BYTES,
        "TrainPreset.n_steps x num_envs",
        f"at most {MAX_ROLLOUT_BYTES} bytes of rollout observations (MAX_ROLLOUT_BYTES) with "
        f"a {cam.width} x {cam.height} camera",
        f"{preset.n_steps} x {preset.num_envs} = {size} bytes",
    )


def read_run_record(out: str | Path) -> dict:
    """The record ``out/run.json`` of the run directory ``out`` (:data:`RUN_FILE`), read
    within :data:`~safeland.config.MAX_RECORD_BYTES`; :class:`CheckpointError` naming the file
    when it is missing, too large, not JSON or not a JSON object."""
    out = Path(out)
    path = out / RUN_FILE
    if not path.is_file():
        raise CheckpointError(f"{str(path)!r} does not exist: {str(out)!r} holds no run record")
    try:
        record = load_json(read_user_text(path, MAX_RECORD_BYTES, "run record", CheckpointError))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise CheckpointError(f"run record {str(path)!r} is not valid JSON: {exc}") from None
    if not isinstance(record, dict):
        raise CheckpointError(f"run record {str(path)!r} is not a JSON object")
    return record


_RUN_FIELDS = {"preset": dict, "reward": str, "seed": int, "total_steps": int,
               "env_config": dict, "encoder": str, "segments": list}  # fmt: skip


def _resumed(out: Path, record: dict) -> tuple:
    """``(preset, reward, seed, env config, encoder, MobileNet weights)`` of a run record,
    every field checked: a missing or wrong one raises :class:`CheckpointError` naming
    ``run.json`` and the field."""
    path = str(out / RUN_FILE)
    for name, kind in _RUN_FIELDS.items():
        value = record.get(name)
        if not isinstance(value, kind) or isinstance(value, bool):
            raise CheckpointError(
                f"run record {path!r}: {name} must be a JSON {kind.__name__}, got {value!r}"
            )
    weights = record.get("mobilenet_weights")
    try:
        require(record["total_steps"] >= 1, "total_steps", "an integer >= 1", record["total_steps"])
        require(weights is None or isinstance(weights, str), "mobilenet_weights", "a path or null",
                weights)  # fmt: skip
        require(record["encoder"] in ENCODERS, "encoder", f"one of {ENCODERS}", record["encoder"])
        reward_preset(record["reward"])
        check_seed(record["seed"])
        preset = from_mapping(TrainPreset, record["preset"], "preset")
        env_config = EnvConfig.from_dict(record["env_config"])
    except ConfigError as exc:
        raise CheckpointError(f"run record {path!r}: {exc}") from None
    return preset, record["reward"], record["seed"], env_config, record["encoder"], weights


@dataclass
class _Plan:
    """What a :func:`train` call trains: a new run's choices or a resumed run's record."""

    preset: TrainPreset
    reward: str
    seed: int
    env_config: EnvConfig
    budget: int
    encoder: str
    mobilenet_weights: str | None
    segmenter: str | None
    """The detector file of a segmenter-encoder run's start (a resumed run's weights are in
    its checkpoint)."""
    record: dict
    """The ``run.json`` document, updated as training goes."""


def _resumed_plan(out: Path, total_steps: int | None) -> _Plan:
    """The plan of the run recorded in ``out`` (every field checked, :func:`_resumed`), up to
    ``total_steps`` (default its budget)."""
    record = read_run_record(out)
    preset, reward, seed, env_config, encoder, mobilenet_weights = _resumed(out, record)
    budget = int(total_steps if total_steps is not None else record["total_steps"])
    return _Plan(preset, reward, seed, env_config, budget, encoder, mobilenet_weights, None, record)


def _new_plan(
    preset: TrainPreset,
    out: Path,
    reward: str | RewardConfig | None,
    seed: int,
    total_steps: int | None,
    config: EnvConfig | None,
    mobilenet_weights: str | None,
    segmenter: str | Path | None,
    command: list[str] | None,
) -> _Plan:
    """The plan and ``run.json`` record of a new run into ``out`` (missing or empty,
    :func:`check_new_run_dir`)."""
    check_new_run_dir(out)
    reward = reward if reward is not None else preset.reward
    env_config = training_env_config(config, reward, preset.env)
    budget = int(total_steps if total_steps is not None else preset.total_steps)
    if budget < 1:
        raise ValueError(f"--total-steps must be >= 1, got {budget}")
    if preset.select_scenes is not None:
        try:
            check_disjoint(env_config.scene.name, preset.select_scenes)
        except ConfigError as err:
            raise ConfigError(f"TrainPreset.select_scenes: {err}") from None
    segmenter = str(segmenter) if segmenter is not None else None
    encoder, encoder_note = resolve_encoder(preset, mobilenet_weights, segmenter)
    if preset.encoder != encoder:
        print(f"safeland train: {encoder_note}", file=sys.stderr)
    record = {
        "preset": preset.to_dict(),
        "reward": reward if isinstance(reward, str) else reward.name,
        "seed": seed,
        "total_steps": budget,
        "env_config": env_config.to_dict(),
        "encoder": encoder,
        "encoder_note": encoder_note,
        "mobilenet_weights": mobilenet_weights,
        **_segmenter_record(segmenter, env_config.camera),
        "versions": package_versions(),
        "git": git_commit(),
        "command": command if command is not None else sys.argv,
        "platform": platform.platform(),
        "started_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "segments": [],
        "checkpoint_steps": None,
        "finished": None,
    }
    name = reward if isinstance(reward, str) else reward.name
    return _Plan(
        preset, name, seed, env_config, budget, encoder, mobilenet_weights, segmenter, record
    )


def _set_threads(preset: TrainPreset) -> None:
    """The preset's torch and numba thread counts; denormals flushed."""
    import torch

    if preset.torch_threads:
        torch.set_num_threads(preset.torch_threads)
    if preset.numba_threads:
        import numba

        numba.set_num_threads(min(preset.numba_threads, numba.config.NUMBA_NUM_THREADS))
    torch.set_flush_denormal(True)  # denormal weights slow CPU convolutions many times over


def _open_model(plan: _Plan, env: Any, out: Path, resume: bool, init_from: str | Path | None):
    """The resumed checkpoint, or a new model (warm-started from ``init_from``) whose run
    record is written only now, so that a failed start writes nothing."""
    tb = str(out / "tb")
    if resume:
        if plan.preset.algorithm == "SAC":
            sizes = {"batch_size": plan.preset.batch_size, "buffer_size": plan.preset.buffer_size,
                     "train_freq": plan.preset.train_freq}  # fmt: skip
        else:
            sizes = {"n_steps": plan.preset.n_steps, "batch_size": plan.preset.batch_size}
        model = load_checkpoint(out / CHECKPOINT, env=env, tensorboard_log=tb,
                                algorithm=plan.preset.algorithm, **sizes)  # fmt: skip
    else:
        model = build_model(plan.preset, env, plan.seed, tb, plan.encoder, plan.mobilenet_weights,
                            plan.segmenter)  # fmt: skip
        if init_from is not None:
            plan.record["init_from"] = initialise_from(model, init_from)
        out.mkdir(parents=True, exist_ok=True)
        _write_json(out / RUN_FILE, plan.record)
    if int(model.num_timesteps) >= plan.budget and resume and (out / MODEL).exists():
        raise ValueError(
            f"run in {str(out)!r} is already complete ({int(model.num_timesteps)} >= "
            f"{plan.budget} steps)"
        )
    return model


def _learn(
    model: Any,
    plan: _Plan,
    out: Path,
    resume: bool,
    progress: bool,
    on_progress: Callable[[int], None] | None = None,
    on_checkpoint: Callable[[int], None] | None = None,
):
    """Learn up to the budget with the logging, checkpoint and progress callbacks; returns
    the checkpoint callback and the segment this call adds to the record."""
    from safeland.train.callbacks import (
        AtomicCheckpoint,
        CriticWarmup,
        ProgressBar,
        RewardTermsLogger,
        SelectBest,
    )

    record = plan.record

    def on_save(steps: int) -> None:
        record["checkpoint_steps"] = steps
        _write_json(out / RUN_FILE, record)
        if on_checkpoint is not None:
            on_checkpoint(steps)

    checkpoint = AtomicCheckpoint(out / CHECKPOINT, out / CHECKPOINT_META,
                                  plan.preset.checkpoint_every, on_save)  # fmt: skip
    bar = ProgressBar(plan.budget, not progress, on_progress)
    callbacks = [RewardTermsLogger(), checkpoint, bar]
    if plan.preset.critic_warmup:
        callbacks.append(CriticWarmup(plan.preset.critic_warmup))
    selector = None
    if plan.preset.select_every:
        p = plan.preset
        state = record.setdefault(
            "selection",
            {"every": p.select_every, "episodes": p.select_episodes, "seed": p.select_seed,
             "scenes": p.select_scenes or plan.env_config.scene.name, "model": BEST},
        )  # fmt: skip
        select_config = plan.env_config
        if p.select_scenes is not None:
            select_config = select_config.replace(scene__name=p.select_scenes)
        selector = SelectBest(
            out / BEST, select_config, p.select_every, p.select_episodes, p.select_seed, state,
            lambda: _write_json(out / RUN_FILE, record),
        )  # fmt: skip
        callbacks.append(selector)
    segment = {"start_steps": int(model.num_timesteps), "resumed": resume}
    record["segments"].append(segment)
    _write_json(out / RUN_FILE, record)
    model.learn(
        total_timesteps=max(plan.budget - segment["start_steps"], 0),
        callback=callbacks,
        reset_num_timesteps=not resume,
        tb_log_name=plan.preset.algorithm,
        progress_bar=False,
    )
    if selector is not None:
        selector.select()  # the final policy is a candidate too
    return checkpoint, segment


def _finish(record: dict, segment: dict, steps: int, wall: float, cpu_s: float) -> float:
    """Close this call's segment and mark the run finished; returns its env steps per s."""
    sps = (steps - segment["start_steps"]) / wall if wall > 0 else 0.0
    segment.update(
        end_steps=steps, wall_s=round(wall, 2), cpu_s=round(cpu_s, 2), steps_per_s=round(sps, 1)
    )
    record["finished"] = {
        "num_timesteps": steps,
        "wall_s": round(sum(s.get("wall_s", 0.0) for s in record["segments"]), 2),
        "model": MODEL,
        "finished_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    return sps


def train(
    preset: TrainPreset,
    out: str | Path,
    *,
    reward: str | RewardConfig | None = None,
    seed: int = 0,
    total_steps: int | None = None,
    resume: bool = False,
    config: EnvConfig | None = None,
    mobilenet_weights: str | None = None,
    segmenter: str | Path | None = None,
    init_from: str | Path | None = None,
    progress: bool = True,
    command: list[str] | None = None,
    on_progress: Callable[[int], None] | None = None,
    on_checkpoint: Callable[[int], None] | None = None,
) -> TrainResult:
    """Train ``preset`` into run directory ``out`` (see module docstring) and return the result.

    ``reward`` (default the preset's) names a reward preset or is a :class:`RewardConfig`
    (e.g. a preset with a protocol's penalties); ``total_steps`` overrides the
    preset's budget. Without ``resume``, ``out`` must not already hold a run (nothing there is
    overwritten); with it, training continues from ``out/checkpoint.zip`` with the run's
    recorded preset, reward, seed and config, up to the recorded (or the new) budget.
    ``init_from`` (new runs only) starts from the weights of a saved model of the same
    architecture (:func:`initialise_from`) instead of a random initialisation; the step count
    and any schedule start at 0. ``on_progress``, if given, is called with the step count
    after every rollout; ``on_checkpoint`` after each checkpoint and its ``run.json`` are
    written (a sweep hands them to Ray Tune there).
    """
    _require_sb3()
    from safeland.train.callbacks import atomic_save

    out = Path(out)
    if resume and init_from is not None:
        raise ValueError("--init-from starts a new run; it cannot be combined with --resume")
    check_seed(seed)
    if resume:
        plan = _resumed_plan(out, total_steps)
    else:
        plan = _new_plan(
            preset, out, reward, seed, total_steps, config, mobilenet_weights, segmenter, command
        )
    check_rollout_size(plan.preset, plan.env_config)
    note = scene_cache_note(plan.env_config.scene)
    if note is not None:
        print(f"safeland train: note: {note}", file=sys.stderr)
    _set_threads(plan.preset)
    t0, cpu0 = time.perf_counter(), time.process_time()
    env = make_training_env(
        plan.env_config, plan.preset.num_envs, plan.seed, plan.preset.bootstrap_time_limit,
        plan.preset.normalize_reward, plan.preset.gamma,
    )  # fmt: skip
    try:
        if resume and plan.preset.normalize_reward:
            _restore_saved_reward_statistics(env, out / CHECKPOINT_META)
        model = _open_model(plan, env, out, resume, init_from)
        checkpoint, segment = _learn(model, plan, out, resume, progress, on_progress, on_checkpoint)
        wall, steps = time.perf_counter() - t0, int(model.num_timesteps)
        checkpoint.save()
        sps = _finish(plan.record, segment, steps, wall, time.process_time() - cpu0)
        _write_json(out / RUN_FILE, plan.record)
        # model.zip last: it marks the run complete, so a run stopped before it resumes from
        # its final checkpoint (no steps left) and finishes its record then
        atomic_save(model.save, out / MODEL)
    finally:
        env.close()
    best = plan.record.get("selection", {}).get("best")
    return TrainResult(out, out / MODEL, steps, wall, sps, plan.encoder, best)
