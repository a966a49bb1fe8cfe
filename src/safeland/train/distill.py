"""Teacher-student training: distil a teacher into an image-only policy (DAgger).

The simulator knows the safe mask of every view. A teacher that sees it lands safely from any
start: :class:`~safeland.agents.explicit_lsd.ExplicitLSDAgent`, the explicit planner of
thesis 1.2 on the ground-truth mask (``teacher="explicit-lsd"``). Its actions rest on what the
student cannot see, so a student can match it only where the image shows the mask. The other
teacher, ``"explicit-learned"``
(:class:`~safeland.agents.explicit_learned.ExplicitLearnedAgent`), is the same planner on a
learned detector's predicted mask: it sees images and altitude only, so a student can copy
it exactly, and PPO can start from that copy (``safeland train --init-from``).

The student is an ordinary Stable-Baselines3 PPO policy (the preset's network, image and
altitude only), trained by DAgger (Ross et al., 2011), the recipe behind "learning by
cheating" (Chen et al., 2019) and legged-robot terrain policies:

1. fly the batched env, each step executing the teacher's action with probability beta_i and
   the student's greedy action (what evaluation runs) otherwise (beta_0 = 1, beta_i =
   ``beta_decay`` ** i), and label every visited state with the teacher's action;
2. add the labelled states to an aggregated data set (a reservoir of ``capacity`` states);
3. fit the student's action distribution to the labels by cross-entropy.

So the student is trained on the states it visits itself, not only on the teacher's. The
result is a plain SB3 ``model.zip`` (``safeland evaluate --agent DIR/model.zip``), which PPO can
fine-tune with ``safeland train --init-from``.
"""

from __future__ import annotations

import math
import sys
import time
import warnings
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from safeland.config import ConfigError, EnvConfig, is_safe_level
from safeland.sim.scenes.make import scene_cache_note
from safeland.train.presets import TrainPreset

__all__ = ["DistillConfig", "distill", "DistillResult", "TEACHERS"]

TEACHERS = ("explicit-lsd", "explicit-learned")
"""What :func:`distill` may copy: the planner on the ground-truth mask, or on the predicted
mask of the ``segmenter`` file."""


@dataclass(frozen=True)
class DistillConfig:
    """DAgger's schedule; defaults measured on the 2-core machine (README)."""

    iterations: int = 24
    """Collect-and-fit rounds."""
    steps_per_iteration: int = 128
    """Steps of every env per round (``num_envs`` x this many labelled states)."""
    capacity: int = 120_000
    """States kept in the aggregated data set (a uniform reservoir once full): 1.5 GB at
    64 x 64 pixels."""
    epochs: float = 2.0
    """Size of each round's fit: ``epochs`` x (states in the data set) samples drawn from the
    data set, at most ``max_fit_samples``."""
    max_fit_samples: int = 200_000
    batch_size: int = 256
    learning_rate: float = 1e-3
    """Adam's learning rate, decaying linearly to 10 % of it at the last round."""
    beta_decay: float = 0.5
    """beta_i = beta_decay ** i: the share of teacher actions executed in round i."""
    symmetry: bool = False
    """Fit each sampled state in one of the eight rotations and mirror images of its view,
    drawn at random, with the teacher's action turned and mirrored to match
    (:func:`turn_lattice_action`). The explicit planners' rule is equivariant under these
    (a turned view turns its target), so this multiplies the data set by eight without new
    labels. Needs a student that stores its detector's map (the ``segmenter`` encoder)
    and body-frame moves (``motion.action_frame='body'``)."""

    def __post_init__(self) -> None:
        for name in ("iterations", "steps_per_iteration", "capacity", "max_fit_samples"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"DistillConfig.{name} must be an integer >= 1, got {value!r}")
        if not (isinstance(self.batch_size, int) and 1 <= self.batch_size <= 8192):
            raise ConfigError(
                f"DistillConfig.batch_size must be an integer in [1, 8192], got {self.batch_size!r}"
            )
        for name, lo, hi in (("epochs", 0.0, 100.0), ("beta_decay", 0.0, 1.0)):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and lo <= value <= hi):
                raise ConfigError(f"DistillConfig.{name} must be in [{lo}, {hi}], got {value!r}")
        if not (math.isfinite(self.learning_rate) and self.learning_rate > 0):
            raise ConfigError(
                "DistillConfig.learning_rate must be a finite number > 0, "
                f"got {self.learning_rate!r}"
            )
        if not isinstance(self.symmetry, bool):
            raise ConfigError(
                f"DistillConfig.symmetry must be True or False, got {self.symmetry!r}"
            )


SYMMETRIES = 8
"""The eight turns and mirror images of a square view (the dihedral group of the square)."""


def turn_view(view: np.ndarray, k: int) -> np.ndarray:
    """View ``(..., H, W)`` under symmetry ``k`` in ``range(SYMMETRIES)``: transposed when
    bit 2 is set, then mirrored left-right (bit 0), then top-bottom (bit 1)."""
    if k & 4:
        view = np.swapaxes(view, -1, -2)
    if k & 1:
        view = view[..., ::-1]
    if k & 2:
        view = view[..., ::-1, :]
    return view


def turn_lattice_action(action: np.ndarray, k: int) -> np.ndarray:
    """Lattice actions ``9 (dx + 1) + 3 (dy + 1) + (dz + 1)`` in the body frame (x image right,
    y image up) under symmetry ``k`` of :func:`turn_view`: transposing the view swaps the
    axes and flips both (x' = -y, y' = -x), a left-right mirror flips x, a top-bottom mirror
    flips y; the vertical move stays."""
    from safeland.sim.motion import LATTICE

    dx, dy, dz = np.moveaxis(LATTICE[np.asarray(action, dtype=np.int64)], -1, 0)
    if k & 4:
        dx, dy = -dy, -dx
    if k & 1:
        dx = -dx
    if k & 2:
        dy = -dy
    return 9 * (dx + 1) + 3 * (dy + 1) + (dz + 1)


def _turned(rows: dict[str, np.ndarray], rng) -> dict[str, np.ndarray]:
    """``rows`` (stored maps ``probability`` and ``action`` labels) each under a random one
    of the :data:`SYMMETRIES`."""
    k = rng.integers(0, SYMMETRIES, len(rows["action"]))
    maps = np.empty_like(rows["probability"])
    actions = np.empty_like(rows["action"])
    for j in range(SYMMETRIES):
        sel = k == j
        if sel.any():
            maps[sel] = turn_view(rows["probability"][sel], j)
            actions[sel] = turn_lattice_action(rows["action"][sel], j)
    return {**rows, "probability": maps, "action": actions}


@dataclass
class DistillResult:
    out: Path
    model_path: Path
    states: int
    wall_s: float
    agreement: float
    """Share of the last round's fresh states where the student's greedy action is the
    teacher's."""


class _Reservoir:
    """A fixed-size uniform sample of every labelled state seen (reservoir sampling), stored
    as named arrays (the student's inputs and the teacher's ``action``)."""

    def __init__(self, capacity: int, fields: dict[str, tuple[tuple[int, ...], Any]], rng):
        self.arrays = {
            k: np.empty((capacity, *shape), dtype=dt) for k, (shape, dt) in fields.items()
        }
        self.capacity, self.size, self.seen, self.rng = capacity, 0, 0, rng

    def add(self, batch: dict[str, np.ndarray]) -> None:
        n = len(batch["action"])
        for j in range(n):
            if self.size < self.capacity:
                k = self.size
                self.size += 1
            else:
                k = int(self.rng.integers(0, self.seen + 1))
                if k >= self.capacity:
                    self.seen += 1
                    continue
            for name, arr in self.arrays.items():
                arr[k] = batch[name][j]
            self.seen += 1

    def sample(self, idx: np.ndarray) -> dict[str, np.ndarray]:
        return {k: v[idx] for k, v in self.arrays.items()}


class _Student:
    """The student policy's two views of a state: what is stored (the image, or for a frozen
    segmenter encoder the detector's output, which is all the rest of the network reads) and
    the action distribution from what is stored."""

    def __init__(self, policy: Any, image_shape: tuple[int, ...]):
        from safeland.train.extractors import SegmenterFeatures

        self.policy = policy
        self.extractor = policy.pi_features_extractor
        self.cached = isinstance(self.extractor, SegmenterFeatures)
        c, h, w = image_shape
        if self.cached:
            self.fields = {"probability": ((1, h // 4, w // 4), np.float16)}
        else:
            self.fields = {"image": ((c, h, w), np.uint8)}
        self.fields.update(altitude=((1,), np.float32), action=((), np.int64))

    def inputs(
        self, obs: dict[str, np.ndarray], probability: np.ndarray | None = None
    ) -> dict[str, np.ndarray]:
        """What is stored of ``obs``; ``probability`` ``(N, H/4, W/4)``, when given, is this
        student's detector's output for ``obs`` already computed (by a teacher that shares
        the detector, :meth:`shares_detector`)."""
        import torch

        if not self.cached:
            return {"image": obs["image"], "altitude": obs["altitude"]}
        if probability is None:
            image = torch.as_tensor(obs["image"]).float() / 255.0
            altitude = torch.as_tensor(obs["altitude"])
            p = self.extractor.safe_probability(image, altitude).numpy()
        else:
            p = np.asarray(probability)[:, None]
        return {"probability": p.astype(np.float16), "altitude": obs["altitude"]}

    def shares_detector(self, teacher: Any) -> bool:
        """Whether ``teacher`` plans on this student's detector (an ``explicit-learned``
        teacher with the same weights), so one forward pass serves both."""
        import torch

        net = getattr(teacher, "net", None)
        if not self.cached or net is None or net.arch != self.extractor.detector.arch:
            return False
        mine = self.extractor.detector.state_dict()
        theirs = net.state_dict()
        return mine.keys() == theirs.keys() and all(torch.equal(mine[k], theirs[k]) for k in mine)

    def distribution(self, inputs: dict[str, np.ndarray]):
        import torch

        if not self.cached:
            tensors, _ = self.policy.obs_to_tensor(
                {"image": inputs["image"], "altitude": inputs["altitude"]}
            )
            return self.policy.get_distribution(tensors)
        ext = self.extractor
        p = torch.as_tensor(inputs["probability"]).float()
        altitude = torch.as_tensor(inputs["altitude"])
        features = torch.cat([ext.linear(ext.head(p)), ext.altitude(altitude)], dim=1)
        latent = self.policy.mlp_extractor.forward_actor(features)
        return self.policy._get_action_dist_from_latent(latent)


def _collect(venv, obs, teacher, student, data, steps, beta, rng) -> tuple[Any, dict]:
    """Fly ``steps`` steps of every env under the beta-mixture; label and store each state."""
    import torch

    agree = total = landed = ended = 0
    shared = student.shares_detector(teacher)
    for _ in range(steps):
        if shared:  # one detector pass for the teacher's plan and the student's input
            p = teacher.predicted_safe(obs)
            label = np.asarray(teacher.act_on_prediction(obs, p), dtype=np.int64)
            inputs = student.inputs(obs, p)
        else:
            label = np.asarray(teacher.predict(obs)[0], dtype=np.int64)
            inputs = student.inputs(obs)
        with torch.no_grad():
            dist = student.distribution(inputs)
            greedy = dist.get_actions(deterministic=True).numpy().astype(np.int64)
        data.add({**inputs, "action": label})
        agree += int((greedy == label).sum())
        total += len(label)
        act = np.where(rng.random(len(label)) < beta, label, greedy)
        obs, _, term, trunc, info = venv.step(act)
        done = np.asarray(term) | np.asarray(trunc)
        if done.any():
            ended += int(done.sum())
            landed += int((np.asarray(info["outcome"])[done] == "success").sum())
    return obs, {"agreement": agree / max(total, 1), "success": landed / max(ended, 1)}


def _fit(
    student: _Student, optimizer, data: _Reservoir, samples: int, batch: int, rng,
    symmetry: bool = False,
) -> float:  # fmt: skip
    """Cross-entropy steps of the student's action distribution on the data set's labels,
    each state under a random symmetry (:func:`_turned`) when ``symmetry``."""
    import torch

    policy = student.policy
    policy.set_training_mode(True)
    losses = []
    for _ in range(max(samples // batch, 1)):
        rows = data.sample(rng.integers(0, data.size, batch))
        if symmetry:
            rows = _turned(rows, rng)
        dist = student.distribution(rows)
        loss = -dist.log_prob(torch.as_tensor(rows["action"])).mean()
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(policy.parameters(), 1.0)
        optimizer.step()
        losses.append(float(loss.detach()))
    policy.set_training_mode(False)
    return float(np.mean(losses))


def _build_student(preset: TrainPreset, env_config: EnvConfig, seed: int, segmenter: str | None):
    """``(model, encoder, encoder note)``: the student, an SB3 PPO of ``preset``'s network."""
    import numba
    import torch

    from safeland.train.run import build_model, make_training_env, resolve_encoder

    encoder, note = resolve_encoder(preset, None, segmenter)
    if preset.torch_threads:
        torch.set_num_threads(preset.torch_threads)
    numba.set_num_threads(1)  # the renderer's idle workers would starve torch's threads
    torch.set_flush_denormal(True)
    shape_env = make_training_env(env_config, 1, seed)
    try:
        with warnings.catch_warnings():
            # One env only gives SB3 the spaces; the student never fills PPO's rollout
            # buffer, so SB3's "mini-batch larger than n_steps * n_envs" advice is moot here.
            warnings.filterwarnings("ignore", "You have specified a mini-batch size", UserWarning)
            model = build_model(preset, shape_env, seed, None, encoder, None, segmenter)
    finally:
        shape_env.close()
    return model, encoder, note


def _run_record(
    preset, env_config, seed, schedule, encoder, note, segmenter, teacher, command
) -> dict:
    """The run directory's ``run.json`` at the start of a distillation."""
    from safeland.train.run import _segmenter_record, git_commit, package_versions

    return {
        "method": "dagger",
        "teacher": teacher,
        "preset": preset.to_dict(),
        "reward": preset.reward,
        "seed": seed,
        "schedule": asdict(schedule),
        "env_config": env_config.to_dict(),
        "encoder": encoder,
        "encoder_note": note,
        **_segmenter_record(segmenter, env_config.camera, "safeland distill"),
        "versions": package_versions(),
        "git": git_commit(),
        "command": command if command is not None else sys.argv,
        "rounds": [],
        "finished": None,
    }


def _report(i: int, schedule: DistillConfig, row: dict) -> None:
    print(
        f"distill round {i + 1}/{schedule.iterations}: beta {row['beta']:.3f}, "
        f"{row['states']:,} states, loss {row['loss']:.3f}, student = teacher on "
        f"{row['agreement']:.1%}, success while flying {row['success']:.1%}, "
        f"{row['wall_s']:.0f} s",
        file=sys.stderr,
        flush=True,
    )


def _make_teacher(name: str, env_config: EnvConfig, segmenter: str | None, level: float | None):
    """The agent :func:`distill` copies: ``name`` is one of :data:`TEACHERS`, planning at
    safe level ``level`` (None: the planner's own default)."""
    kwargs = {} if level is None else {"safe_level": level, "min_level": min(level, 0.05)}
    if name == "explicit-lsd":
        from safeland.agents.explicit_lsd import ExplicitLSDAgent

        return ExplicitLSDAgent(camera=env_config.camera, motion=env_config.motion, **kwargs)
    from safeland.agents.explicit_learned import ExplicitLearnedAgent

    return ExplicitLearnedAgent(segmenter, camera=env_config.camera, motion=env_config.motion,
                                **kwargs)  # fmt: skip


def _check_symmetry(preset: TrainPreset, env_config: EnvConfig) -> None:
    """Refuse :attr:`DistillConfig.symmetry` where turning a stored state does not turn its
    label exactly: a student that stores images (a rendered view's lighting has a direction),
    or moves along world axes or in the continuous task (a turned view needs a turned
    heading)."""
    if preset.encoder != "segmenter":
        raise ConfigError(
            "DistillConfig.symmetry (--symmetry) needs a student on a frozen detector (the "
            f"'segmenter' encoder, --segmenter FILE.pt); preset {preset.name!r} has encoder "
            f"{preset.encoder!r}"
        )
    motion = env_config.motion
    if motion.action_frame != "body" or motion.action_space != "lattice":
        raise ConfigError(
            "DistillConfig.symmetry (--symmetry) needs lattice moves in the body frame "
            "(motion__action_frame=body, motion__action_space=lattice); got action_frame "
            f"{motion.action_frame!r}, action_space {motion.action_space!r}"
        )


def _rounds(model, venv, teacher, seed, schedule, save, progress) -> tuple[int, float]:
    """DAgger's collect-and-fit rounds; ``save(row)`` after each. Returns ``(states seen,
    last round's agreement)``."""
    import torch

    rng = np.random.default_rng((int(seed), 5))
    student = _Student(model.policy, venv.single_observation_space["image"].shape)
    data = _Reservoir(schedule.capacity, student.fields, rng)
    params = [p for p in model.policy.parameters() if p.requires_grad]
    optimizer = torch.optim.Adam(params, lr=schedule.learning_rate)
    t0 = time.perf_counter()
    obs, _ = venv.reset(seed=seed)
    stats = {"agreement": 0.0}
    for i in range(schedule.iterations):
        beta = schedule.beta_decay**i
        obs, stats = _collect(
            venv, obs, teacher, student, data, schedule.steps_per_iteration, beta, rng
        )
        for group in optimizer.param_groups:
            group["lr"] = schedule.learning_rate * (1.0 - 0.9 * i / max(schedule.iterations - 1, 1))
        samples = min(int(schedule.epochs * data.size), schedule.max_fit_samples)
        loss = _fit(student, optimizer, data, samples, schedule.batch_size, rng,
                    schedule.symmetry)  # fmt: skip
        row = {"round": i, "beta": round(beta, 4), "states": data.seen, "loss": round(loss, 4),
               **{k: round(v, 4) for k, v in stats.items()},
               "wall_s": round(time.perf_counter() - t0, 1)}  # fmt: skip
        save(row)
        if progress:
            _report(i, schedule, row)
    return data.seen, stats["agreement"]


def distill(
    preset: TrainPreset,
    out: str | Path,
    *,
    config: EnvConfig | None = None,
    seed: int = 0,
    schedule: DistillConfig | None = None,
    segmenter: str | None = None,
    teacher: str = "explicit-lsd",
    teacher_level: float | None = None,
    progress: bool = True,
    command: list[str] | None = None,
) -> DistillResult:
    """Distil ``teacher`` (one of :data:`TEACHERS`; ``"explicit-learned"`` plans on the
    ``segmenter`` file's mask; ``teacher_level`` its planner's safe level, None for the
    planner's default: 0.5 of the true mask for explicit-lsd,
    :data:`~safeland.agents.explicit_learned.SAFE_LEVEL` for explicit-learned) into
    ``preset``'s policy on ``config``'s scenes; write run dir
    ``out`` (``run.json``, ``model.zip``, the latest student after every round). ``out`` must
    not exist or be empty; nothing is written when the student or the teacher cannot be
    built."""
    from safeland.envs.vector import LandingVectorEnv
    from safeland.train.callbacks import atomic_save
    from safeland.train.run import MODEL, RUN_FILE, _write_json, training_env_config

    schedule = schedule or DistillConfig()
    if teacher not in TEACHERS:
        raise ConfigError(f"teacher must be one of {', '.join(TEACHERS)}, got {teacher!r}")
    if teacher == "explicit-learned" and segmenter is None:
        raise ConfigError(
            "teacher 'explicit-learned' plans on a learned detector's mask: give its file "
            "(--segmenter FILE.pt)"
        )
    if teacher_level is not None and not is_safe_level(teacher_level):
        raise ConfigError(
            f"teacher_level (--teacher-level) must be a number in (0, 1], got {teacher_level!r}"
        )
    out = Path(out)
    if out.exists() and any(out.iterdir()):
        raise FileExistsError(f"--out {str(out)!r} is not empty; choose another folder")
    env_config = training_env_config(config, preset.reward)
    if schedule.symmetry:
        _check_symmetry(preset, env_config)
    cache_note = scene_cache_note(env_config.scene)
    if cache_note is not None:
        print(f"safeland distill: note: {cache_note}", file=sys.stderr)
    model, encoder, note = _build_student(preset, env_config, seed, segmenter)
    planner = _make_teacher(teacher, env_config, segmenter, teacher_level)
    record = _run_record(
        preset, env_config, seed, schedule, encoder, note, segmenter, teacher, command
    )
    record["teacher_safe_level"] = planner.safe_level
    out.mkdir(parents=True, exist_ok=True)
    _write_json(out / RUN_FILE, record)

    def save(row: dict) -> None:
        record["rounds"].append(row)
        atomic_save(model.save, out / MODEL)  # the latest student survives a crash
        _write_json(out / RUN_FILE, record)

    t0 = time.perf_counter()
    venv = LandingVectorEnv(
        preset.num_envs, config=env_config, observe_safe_mask=planner.needs_safe_mask
    )
    try:
        states, agreement = _rounds(model, venv, planner, seed, schedule, save, progress)
    finally:
        venv.close()
    wall = time.perf_counter() - t0
    atomic_save(model.save, out / MODEL)
    record["finished"] = {"states": states, "wall_s": round(wall, 1), "model": MODEL,
                          "rounds": schedule.iterations}  # fmt: skip
    _write_json(out / RUN_FILE, record)
    return DistillResult(out, out / MODEL, states, wall, agreement)
