"""Multi-run studies: a sweep file, its grid of trials, one trial's work and the summary table.

A sweep file (YAML) names a base ``safeland train`` command, the axes to vary and the
evaluation after each training::

    name: rewards-by-seed          # optional; default the file's stem
    train:                         # the base command (safeland train ...)
      preset: fast                 # training preset
      reward: fast                 # reward preset (default: the preset's)
      scenes: checkerboard         # scene set to train on
      seed: 0
      total_steps: 400000          # default: the preset's budget
      leave_out: null              # a family of the scene set left out of training
      hp: {ent_coef: 0.005}        # preset fields, as --hp FIELD=VALUE
      env: {randomize__noise: 4}   # env config fields, as --env SECTION__FIELD=VALUE
    axes:                          # every combination of the values is one trial
      seed: [0, 1, 2]              # or a count: 3
      reward: [fast, early-termination]
      hp: {learning_rate: [3e-4, 1e-3]}
    evaluate:                      # after each training (safeland evaluate ...)
      episodes: 50
      seed: 0
      scenes: null                 # default: the trial's training scenes
      held_out: false              # refuse scenes the trial trained on (--train-scenes)
      stochastic: false
      patience: null               # or STEPS, or off: as safeland evaluate --patience
    resources:
      threads: 1                   # torch and numba threads of a trial, and its CPUs
      max_failures: 3              # retries of a trial that dies, from its last checkpoint

An axis varies the ``train`` field of its name (``preset``, ``reward``, ``scenes``, ``seed``,
``total_steps``, ``leave_out``, or one field under ``hp`` or ``env``). Every trial is built
and checked when the file is read, so a bad value fails before anything trains; an error
names the file, the field and what it allows. An *arm* is a combination of every axis but
``seed``: the summary table has one row per arm, its seeds pooled and spread.

A sweep directory holds::

    sweep.json               the trials, fully resolved (what --resume and --report read)
    runs/<trial>/            one ordinary ``safeland train`` run directory per trial
                             (TensorBoard: ``tensorboard --logdir DIR/runs``)
    evaluations/<trial>/     its ``safeland evaluate`` result files
    table.md, table.json     the summary (:func:`write_table`)
    tune/                    Ray Tune's experiment state (:mod:`safeland.train.ray_tune`)

This module imports neither Ray nor torch: running the trials is
:mod:`safeland.train.ray_tune`'s job; :func:`run_trial` is one trial's work.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from safeland.config import (
    MAX_RECORD_BYTES,
    REWARD_PRESETS,
    ConfigError,
    EnvConfig,
    EvaluationConfig,
    load_json,
    load_yaml,
    read_user_text,
    require,
)
from safeland.evaluation.stats import wilson_interval
from safeland.train.presets import TRAIN_PRESETS, TrainPreset, train_preset

__all__ = [
    "MAX_SWEEP_FILE_BYTES",
    "MAX_AXIS_VALUES",
    "MAX_TRIALS",
    "SCALAR_AXES",
    "Resources",
    "Trial",
    "Sweep",
    "read_sweep_file",
    "parse_sweep",
    "SweepDir",
    "run_trial",
    "SweepJob",
    "run_sweep",
    "summary_rows",
    "markdown_summary",
    "write_table",
]

MAX_SWEEP_FILE_BYTES = 64 * 1024
"""Largest sweep file read."""
MAX_AXIS_VALUES = 64
"""Most values of one axis."""
MAX_TRIALS = 512
"""Most trials of one sweep (the product of the axes' sizes)."""
MAX_TEXT = 2000
"""Longest string value (a scene set spec, a field's value)."""

SCALAR_AXES = ("preset", "reward", "scenes", "seed", "total_steps", "leave_out")
"""Fields of ``train`` that take one value and may be an axis."""
MAPPING_AXES = ("hp", "env")
"""Fields of ``train`` that map field names to values; each field may be an axis."""
_SECTIONS = {
    "": ("name", "train", "axes", "evaluate", "resources"),
    "train": (*SCALAR_AXES, *MAPPING_AXES),
    "axes": (*SCALAR_AXES, *MAPPING_AXES),
    "evaluate": ("episodes", "seed", "scenes", "held_out", "stochastic", "num_envs", "patience"),
    "resources": ("threads", "max_failures"),
}
_THREAD_FIELDS = ("torch_threads", "numba_threads")
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,63}")


@dataclass(frozen=True)
class Resources:
    """What each trial asks of the machine, and how often it may fail."""

    threads: int = 1
    """torch and numba threads of a trial, and the CPUs Ray reserves for it: trials run
    side by side as long as trials x threads fit the CPUs."""
    max_failures: int = 3
    """Times a trial that dies (its process killed, its node lost) is started again from
    its last checkpoint before the sweep reports it failed."""

    def __post_init__(self) -> None:
        require(isinstance(self.threads, int) and not isinstance(self.threads, bool)
                and 1 <= self.threads <= 256, "resources.threads", "an integer in [1, 256]",
                self.threads)  # fmt: skip
        require(isinstance(self.max_failures, int) and not isinstance(self.max_failures, bool)
                and 0 <= self.max_failures <= 100, "resources.max_failures",
                "an integer in [0, 100]", self.max_failures)  # fmt: skip


@dataclass(frozen=True)
class Trial:
    """One training run and its evaluation, fully resolved (JSON round trip: :meth:`to_dict`)."""

    name: str
    """Directory name: the axis values, e.g. ``reward-fast_seed-0``."""
    arm: str
    """The axis values but the seed, e.g. ``reward=fast`` (``base`` with no such axis)."""
    values: dict[str, Any]
    """Axis name (``hp.FIELD``, ``env.FIELD`` for those) -> this trial's value."""
    preset: TrainPreset
    reward: str
    seed: int
    total_steps: int
    config: EnvConfig
    """The env config the trial trains in (scene set, overrides; reward set by training)."""
    left_out: str | None
    """The family left out of training, if any."""
    evaluation: EvaluationConfig
    eval_scenes: str
    """The scene set the evaluation flies over."""

    @property
    def scenes(self) -> str:
        """The training scene set."""
        return self.config.scene.name

    def train_job(self, run_dir: Path):
        """The trial's training as a :class:`~safeland.train.jobs.TrainJob` into ``run_dir``."""
        from safeland.train.jobs import TrainJob

        return TrainJob(run_dir, self.preset, self.reward, self.seed, self.total_steps,
                        self.config)  # fmt: skip

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "arm": self.arm,
            "values": self.values,
            "preset": self.preset.to_dict(),
            "reward": self.reward,
            "seed": self.seed,
            "total_steps": self.total_steps,
            "env_config": self.config.to_dict(),
            "left_out": self.left_out,
            "evaluation": vars(self.evaluation).copy(),
            "eval_scenes": self.eval_scenes,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Trial:
        from safeland.config import from_mapping

        return cls(
            name=data["name"], arm=data["arm"], values=dict(data["values"]),
            preset=from_mapping(TrainPreset, data["preset"], "preset"), reward=data["reward"],
            seed=data["seed"], total_steps=data["total_steps"],
            config=EnvConfig.from_dict(data["env_config"]), left_out=data["left_out"],
            evaluation=from_mapping(EvaluationConfig, data["evaluation"], "evaluation"),
            eval_scenes=data["eval_scenes"],
        )  # fmt: skip


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep file: its trials in grid order and how to run them."""

    name: str
    trials: tuple[Trial, ...]
    resources: Resources
    source_sha256: str
    """SHA-256 of the sweep file's bytes."""
    axes: tuple[str, ...]
    """Axis names in the order trial names list them."""

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "source_sha256": self.source_sha256,
            "axes": list(self.axes),
            "resources": vars(self.resources).copy(),
            "trials": [t.to_dict() for t in self.trials],
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Sweep:
        return cls(
            name=data["name"],
            trials=tuple(Trial.from_dict(t) for t in data["trials"]),
            resources=Resources(**data["resources"]),
            source_sha256=data["source_sha256"],
            axes=tuple(data["axes"]),
        )


# -- reading and checking a sweep file --------------------------------------------------------


def read_sweep_file(path: str | Path) -> Sweep:
    """The :class:`Sweep` of the YAML file ``path`` (``yaml.safe_load``; at most
    :data:`MAX_SWEEP_FILE_BYTES`); every error names the file and the field."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"sweep file {str(path)!r} does not exist")
    try:
        import yaml
    except ImportError as exc:
        raise ImportError(f"sweep files are YAML ({exc}): pip install pyyaml") from None
    try:
        text = read_user_text(path, MAX_SWEEP_FILE_BYTES, "sweep file")
        doc = load_yaml(text)
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise ConfigError(f"sweep file {str(path)!r} is not YAML: {exc}") from None
    try:
        return parse_sweep(doc, default_name=_slug(path.stem)[:64], source=text.encode())
    except ConfigError as exc:
        raise ConfigError(f"sweep file {str(path)!r}: {exc}") from None


def _mapping(value: Any, where: str) -> dict:
    """``value`` (None: empty) as a mapping whose keys are all of ``_SECTIONS[where]``."""
    if value is None:
        return {}
    label = where or "the sweep file"
    require(isinstance(value, dict), label, "a mapping", value)
    allowed = _SECTIONS.get(where)
    for key in value:
        if allowed is not None:
            require(key in allowed, f"{where + '.' if where else ''}{key!s}",
                    f"a field of {label}, one of {list(allowed)}", key)  # fmt: skip
        else:
            require(isinstance(key, str) and 0 < len(key) <= 100, f"{where} key",
                    "a field name", key)  # fmt: skip
    return value


def _scalar(value: Any, where: str) -> Any:
    """A YAML scalar (string, number, bool, null or a list of numbers) of bounded size."""
    if isinstance(value, list):
        require(len(value) <= MAX_AXIS_VALUES and all(isinstance(v, (int, float)) for v in value),
                where, f"a scalar or a list of at most {MAX_AXIS_VALUES} numbers",
                value)  # fmt: skip
        return value
    require(value is None or isinstance(value, (str, int, float, bool)), where,
            "a string, a number, true/false or null", value)  # fmt: skip
    if isinstance(value, str):
        require(len(value) <= MAX_TEXT, where, f"at most {MAX_TEXT} characters", value[:40])
    return value


def _as_text(value: Any) -> str:
    """A YAML value as ``--hp``/``--env`` would take it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "none"
    if isinstance(value, list):
        return ",".join(str(v) for v in value)
    return str(value)


def _values(value: Any, where: str, counts: bool = False) -> list:
    """An axis' values: a non-empty list of distinct scalars (``counts``: or a count n,
    meaning 0 .. n - 1)."""
    if counts and isinstance(value, int) and not isinstance(value, bool):
        require(1 <= value <= MAX_AXIS_VALUES, where, f"a count in [1, {MAX_AXIS_VALUES}] or a "
                "list of seeds", value)  # fmt: skip
        return list(range(value))
    require(isinstance(value, list) and 1 <= len(value) <= MAX_AXIS_VALUES, where,
            f"a list of 1 to {MAX_AXIS_VALUES} values", value)  # fmt: skip
    items = [_scalar(v, f"{where}[{i}]") for i, v in enumerate(value)]
    texts = [_as_text(v) for v in items]
    require(len(set(texts)) == len(texts), where, "a list of distinct values", value)
    return items


def _axes(doc: dict) -> list[tuple[str, list]]:
    """``[(axis name, values)]`` in file order; ``hp.FIELD`` / ``env.FIELD`` for those."""
    out = []
    for key, value in _mapping(doc.get("axes"), "axes").items():
        if key in MAPPING_AXES:
            for field_name, values in _mapping(value, f"axes.{key}").items():
                out.append((f"{key}.{field_name}", _values(values, f"axes.{key}.{field_name}")))
        else:
            out.append((key, _values(value, f"axes.{key}", counts=key == "seed")))
    size = math.prod(len(v) for _, v in out)
    require(size <= MAX_TRIALS, "axes", f"a grid of at most {MAX_TRIALS} trials (the product "
            "of the axes' sizes)", size)  # fmt: skip
    return out


def _evaluation(doc: dict) -> tuple[EvaluationConfig, str | None, bool]:
    ev = _mapping(doc.get("evaluate"), "evaluate")
    defaults = EvaluationConfig()
    held_out, stochastic = ev.get("held_out", False), ev.get("stochastic", False)
    for name, value in (("held_out", held_out), ("stochastic", stochastic)):
        require(isinstance(value, bool), f"evaluate.{name}", "true or false", value)
    scenes = _scalar(ev.get("scenes"), "evaluate.scenes")
    require(scenes is None or isinstance(scenes, str), "evaluate.scenes", "a scene set or null",
            scenes)  # fmt: skip
    try:
        config = EvaluationConfig(
            episodes=ev.get("episodes", defaults.episodes),
            seed=ev.get("seed", defaults.seed),
            num_envs=ev.get("num_envs", defaults.num_envs),
            deterministic=not stochastic,
            patience=ev.get("patience", defaults.patience),
        )
    except ConfigError as exc:
        raise ConfigError(str(exc).replace("EvaluationConfig.", "evaluate.")) from None
    return config, scenes, held_out


def _left_out_scenes(scenes: str, family: str | None) -> str:
    """The entries of scene set ``scenes`` not of ``family``."""
    from safeland.sim.scenes.spec import parse_scene_set

    families = list(parse_scene_set(scenes).families)
    if family is None:
        return scenes
    require(family in families, "leave_out", f"a family of the scene set {scenes!r}, one of "
            f"{families}", family)  # fmt: skip
    kept = [e for e in scenes.split(",") if family not in parse_scene_set(e).families]
    require(bool(kept), "leave_out", f"a family whose leaving out keeps a scene of {scenes!r}",
            family)  # fmt: skip
    return ",".join(kept)


def _given(settings: dict, key: str, default: Any) -> Any:
    """``settings[key]``, or ``default`` when it is missing or null."""
    value = settings.get(key)
    return default if value is None else value


def _slug(value: Any) -> str:
    return re.sub(r"[^A-Za-z0-9.+=-]+", "-", _as_text(value)).strip("-")[:40] or "x"


def _build_trial(settings: dict, values: dict[str, Any], evaluation, resources) -> Trial:
    """The trial of the base ``settings`` (the ``train`` section with the axis values set)."""
    from safeland.cli._assignments import parse_assignments, parse_env_overrides
    from safeland.sim.scenes.spec import check_disjoint, parse_scene_set
    from safeland.train.run import check_seed

    ev_config, eval_scenes, held_out = evaluation
    name = settings.get("preset", "fast")
    require(name in TRAIN_PRESETS, "train.preset", f"one of {sorted(TRAIN_PRESETS)}", name)
    hp = [f"{k}={_as_text(v)}" for k, v in settings["hp"].items()]
    for field_name in settings["hp"]:
        require(field_name not in _THREAD_FIELDS, f"train.hp.{field_name}",
                "left to resources.threads (which sets torch_threads and numba_threads)",
                settings["hp"][field_name])  # fmt: skip
    changes = parse_assignments(hp, TRAIN_PRESETS[name], "train.hp", "FIELD: VALUE",
                                exclude=("name",))  # fmt: skip
    t = resources.threads
    preset = train_preset(name).replace(**changes, torch_threads=t, numba_threads=t)
    reward = _given(settings, "reward", preset.reward)
    require(reward in REWARD_PRESETS, "train.reward", f"one of {sorted(REWARD_PRESETS)}", reward)
    seed = settings.get("seed", 0)
    check_seed(seed)
    budget = _given(settings, "total_steps", preset.total_steps)
    require(isinstance(budget, int) and not isinstance(budget, bool) and budget >= 1,
            "train.total_steps", "an integer >= 1", budget)  # fmt: skip
    scenes = _given(settings, "scenes", "checkerboard")
    require(isinstance(scenes, str), "train.scenes", "a scene set such as meadow:0-79", scenes)
    parse_scene_set(scenes)
    left_out = settings.get("leave_out")
    train_scenes = _left_out_scenes(scenes, left_out)
    env = [f"{k}={_as_text(v)}" for k, v in settings["env"].items()]
    changes = parse_env_overrides(env)
    changes["scene__name"] = train_scenes
    config = EnvConfig().replace(**changes)
    eval_scenes = eval_scenes or train_scenes
    parse_scene_set(eval_scenes)
    if held_out:
        check_disjoint(train_scenes, eval_scenes)
    arm = ", ".join(f"{k}={_as_text(v)}" for k, v in values.items() if k != "seed") or "base"
    trial_name = "_".join(f"{k.split('.')[-1]}-{_slug(v)}" for k, v in values.items()) or "trial"
    return Trial(trial_name, arm, values, preset, reward, seed, budget, config, left_out,
                 ev_config, eval_scenes)  # fmt: skip


def parse_sweep(doc: Any, default_name: str = "sweep", source: bytes = b"") -> Sweep:
    """The :class:`Sweep` of a parsed sweep document (see the module docstring); raises
    :class:`ConfigError` naming the field and what it allows."""
    doc = _mapping(doc, "")
    name = doc.get("name", default_name)
    require(isinstance(name, str) and _NAME.fullmatch(name) is not None, "name",
            "1 to 64 letters, digits, '.', '_' or '-'", name)  # fmt: skip
    base = _mapping(doc.get("train"), "train")
    settings = {k: _scalar(v, f"train.{k}") for k, v in base.items() if k not in MAPPING_AXES}
    for key in MAPPING_AXES:
        fields = _mapping(base.get(key), f"train.{key}")
        settings[key] = {k: _scalar(v, f"train.{key}.{k}") for k, v in fields.items()}
    axes = _axes(doc)
    evaluation = _evaluation(doc)
    res = _mapping(doc.get("resources"), "resources")
    resources = Resources(**res)
    seed_last = sorted(axes, key=lambda a: a[0] == "seed")
    trials = []
    for combo in itertools.product(*(values for _, values in seed_last)):
        values = dict(zip((a for a, _ in seed_last), combo, strict=True))
        trial_settings = {**settings, "hp": dict(settings["hp"]), "env": dict(settings["env"])}
        for axis, value in values.items():
            section, _, field_name = axis.partition(".")
            if field_name:
                trial_settings[section][field_name] = value
            else:
                trial_settings[axis] = value
        try:
            trials.append(_build_trial(trial_settings, values, evaluation, resources))
        except ConfigError as exc:
            where = ", ".join(f"{k}={_as_text(v)}" for k, v in values.items())
            raise ConfigError(f"{exc} (trial {where})" if where else str(exc)) from None
    names = [t.name for t in trials]
    dup = next((n for n in names if names.count(n) > 1), None)
    require(dup is None, "axes", "values that give each trial its own directory name", dup)
    digest = hashlib.sha256(source).hexdigest()
    return Sweep(name, tuple(trials), resources, digest, tuple(a for a, _ in seed_last))


# -- the sweep directory ----------------------------------------------------------------------


SWEEP_FILE = "sweep.json"


@dataclass(frozen=True)
class SweepDir:
    """Paths of a sweep directory (see the module docstring)."""

    root: Path

    @property
    def record(self) -> Path:
        return self.root / SWEEP_FILE

    @property
    def tune(self) -> Path:
        return self.root / "tune"

    def run_dir(self, trial: Trial) -> Path:
        return self.root / "runs" / trial.name

    def eval_dir(self, trial: Trial) -> Path:
        return self.root / "evaluations" / trial.name

    def read(self) -> Sweep:
        """The sweep recorded here; FileNotFoundError / ValueError name the file."""
        if not self.record.is_file():
            raise FileNotFoundError(
                f"{str(self.record)!r} not found: {str(self.root)!r} is not a sweep directory "
                "(run safeland sweep SPEC.yaml --out DIR first)"
            )
        text = read_user_text(self.record, MAX_RECORD_BYTES, "sweep record", ValueError)
        try:
            return Sweep.from_dict(load_json(text))
        except (json.JSONDecodeError, KeyError, TypeError, ConfigError) as exc:
            raise ValueError(f"sweep record {str(self.record)!r} is damaged: {exc}") from None

    def prepare(self, sweep: Sweep, resume: bool) -> None:
        """Record ``sweep`` in a new sweep directory, or with ``resume`` check that the one
        recorded here is the same sweep; refuses (FileExistsError, ValueError) otherwise."""
        if self.record.is_file():
            if not resume:
                raise FileExistsError(
                    f"{str(self.root)!r} already holds a sweep; pass --resume to continue it "
                    "or choose another --out"
                )
            if self.read().to_dict()["trials"] != sweep.to_dict()["trials"]:
                raise ValueError(
                    f"the sweep file gives other trials than the sweep in {str(self.root)!r} "
                    "was started with; resume it with its own file or choose another --out"
                )
            return
        if self.root.exists() and (not self.root.is_dir() or any(self.root.iterdir())):
            raise FileExistsError(
                f"--out {str(self.root)!r} exists and holds no sweep ({SWEEP_FILE}); a sweep "
                "starts in a missing or empty folder"
            )
        self.root.mkdir(parents=True, exist_ok=True)
        from safeland.train.callbacks import atomic_save

        data = (json.dumps(sweep.to_dict(), indent=2) + "\n").encode()
        atomic_save(lambda f: f.write(data), self.record)


# -- one trial ---------------------------------------------------------------------------------


def evaluate_trial(trial: Trial, run_dir: Path, eval_dir: Path) -> dict[str, Any]:
    """Evaluate the trial's ``model.zip`` into ``eval_dir`` (as ``safeland evaluate``), or
    read the summary back when the evaluation is there."""
    from safeland.agents import make_agent
    from safeland.evaluation.results import read_summary, write_result
    from safeland.evaluation.runner import evaluate

    if (eval_dir / "summary.json").is_file():
        return read_summary(eval_dir)
    config = trial.config.replace(reward=trial.reward, scene__name=trial.eval_scenes)
    agent = make_agent(run_dir / "model.zip", config)
    result = evaluate(agent, config, trial.evaluation, name=trial.name, progress=False)
    write_result(result, eval_dir, overwrite=True)
    return result.summary()


def run_trial(
    trial: Trial,
    root: Path,
    progress: bool = False,
    on_checkpoint: Callable[[int], None] | None = None,
) -> dict[str, Any]:
    """Train (or resume, or reuse) and evaluate one trial of the sweep in ``root``; returns
    the figures a scheduler reports: steps, successes, episodes, success rate."""
    from safeland.train.run import read_run_record

    where = SweepDir(Path(root))
    run_dir, eval_dir = where.run_dir(trial), where.eval_dir(trial)
    trial.train_job(run_dir).run(progress=progress, on_checkpoint=on_checkpoint)
    summary = evaluate_trial(trial, run_dir, eval_dir)
    record = read_run_record(run_dir)
    finished = record.get("finished") or {}
    return {
        "num_timesteps": finished.get("num_timesteps", record.get("checkpoint_steps")),
        "successes": summary["successes"],
        "episodes": summary["episodes"],
        "success_rate": summary["success_rate"],
    }


@dataclass(frozen=True)
class SweepJob:
    """A trial as a job of :func:`safeland.train.ray_tune.run_on_ray`: its training
    (:meth:`Trial.train_job`) and then its evaluation."""

    trial: Trial
    root: Path

    @property
    def name(self) -> str:
        return self.trial.name

    @property
    def out(self) -> Path:
        """The trial's run directory."""
        return SweepDir(self.root).run_dir(self.trial)

    def run(
        self, progress: bool = False, on_checkpoint: Callable[[int], None] | None = None
    ) -> dict[str, Any]:
        return run_trial(self.trial, self.root, progress, on_checkpoint)


def run_sweep(
    spec: str | Path,
    out: str | Path,
    *,
    address: str | None = None,
    resume: bool = False,
    num_cpus: int | None = None,
    verbose: int = 1,
    scene_store: str | Path | None = None,
):
    """Run the sweep file ``spec`` into the sweep directory ``out`` on Ray Tune (local, or
    the cluster at ``address``), then write its table; returns the
    :class:`~safeland.train.ray_tune.RayOutcome`. ``resume`` continues a sweep in ``out``
    (only with the same trials). ``scene_store``: a folder the trials keep their family
    scenes in (:class:`~safeland.sim.scenes.store.SceneStore`), shared by all of them."""
    from safeland.sim.scenes.store import use_scene_store
    from safeland.train.ray_tune import require_ray, run_on_ray

    sweep = read_sweep_file(spec)
    require_ray()
    root = Path(out).resolve()
    where = SweepDir(root)
    where.prepare(sweep, resume)
    with use_scene_store(scene_store):
        outcome = run_on_ray(
            [SweepJob(t, root) for t in sweep.trials],
            where.tune,
            cpus_per_job=sweep.resources.threads,
            max_failures=sweep.resources.max_failures,
            resume=resume,
            address=address,
            num_cpus=num_cpus,
            verbose=verbose,
        )
    write_table(root)
    return outcome


# -- the summary table -------------------------------------------------------------------------


def _trial_figures(where: SweepDir, trial: Trial) -> dict[str, Any] | None:
    """A finished trial's evaluation summary and training figures, or None."""
    from safeland.evaluation.results import read_summary
    from safeland.train.run import RUN_FILE, read_run_record

    run_dir, eval_dir = where.run_dir(trial), where.eval_dir(trial)
    if not (eval_dir / "summary.json").is_file() or not (run_dir / RUN_FILE).is_file():
        return None
    finished = read_run_record(run_dir).get("finished")
    if not finished:
        return None
    summary = read_summary(eval_dir)
    left = None
    if trial.left_out is not None:
        fam = summary.get("families", {}).get(trial.left_out)
        left = (fam["successes"], fam["episodes"]) if fam else None
    return {"summary": summary, "wall_s": finished["wall_s"], "left_out": left,
            "steps": finished["num_timesteps"]}  # fmt: skip


def _spread(rates: list[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (0 for one value)."""
    mean = sum(rates) / len(rates)
    if len(rates) < 2:
        return mean, 0.0
    return mean, math.sqrt(sum((r - mean) ** 2 for r in rates) / (len(rates) - 1))


def summary_rows(root: str | Path) -> list[dict[str, Any]]:
    """One row per arm of the sweep in ``root``, from the trials' files: seeds done of
    planned, successes pooled over the done seeds with their Wilson 95 % interval, the mean
    and standard deviation over seeds of the success rate, the left-out family's pooled
    success (leave-out arms), mean training wall time."""
    where = SweepDir(Path(root))
    sweep = where.read()
    arms: dict[str, list[Trial]] = {}
    for trial in sweep.trials:
        arms.setdefault(trial.arm, []).append(trial)
    rows = []
    for arm, trials in arms.items():
        done = [f for f in (_trial_figures(where, t) for t in trials) if f is not None]
        row: dict[str, Any] = {"arm": arm, "trials": len(trials), "done": len(done)}
        if done:
            k = sum(f["summary"]["successes"] for f in done)
            n = sum(f["summary"]["episodes"] for f in done)
            rates = [f["summary"]["success_rate"] for f in done]
            mean, sd = _spread(rates)
            row.update(successes=k, episodes=n, success_rate=k / n,
                       ci95=list(wilson_interval(k, n)), seed_mean=mean, seed_sd=sd,
                       seed_rates=rates,
                       train_wall_s=sum(f["wall_s"] for f in done) / len(done),
                       steps=sum(f["steps"] for f in done) // len(done))  # fmt: skip
            left = [f["left_out"] for f in done if f["left_out"] is not None]
            if left:
                lk, ln = sum(a for a, _ in left), sum(b for _, b in left)
                row["left_out"] = {
                    "family": trials[0].left_out,
                    "successes": lk,
                    "episodes": ln,
                    "ci95": list(wilson_interval(lk, ln)),
                }
        rows.append(row)
    return rows


def markdown_summary(rows: list[dict[str, Any]]) -> str:
    """The rows of :func:`summary_rows` as a Markdown table."""
    lines = ["| arm | seeds done | successes (pooled) | success rate [Wilson 95 %] | "
             "mean +- sd over seeds | left-out family | steps | mean train time |",
             "|---|---:|---:|---|---|---|---:|---:|"]  # fmt: skip
    for r in rows:
        if not r["done"]:
            lines.append(f"| {r['arm']} | 0/{r['trials']} | - | - | - | - | - | - |")
            continue
        lo, hi = r["ci95"]
        left = "-"
        if "left_out" in r:
            lf = r["left_out"]
            llo, lhi = lf["ci95"]
            left = (f"{lf['family']}: {lf['successes']}/{lf['episodes']} "
                    f"[{llo:.2f}, {lhi:.2f}]")  # fmt: skip
        lines.append(
            f"| {r['arm']} | {r['done']}/{r['trials']} | {r['successes']}/{r['episodes']} | "
            f"{r['success_rate']:.2f} [{lo:.2f}, {hi:.2f}] | {r['seed_mean']:.2f} +- "
            f"{r['seed_sd']:.2f} | {left} | {r['steps']:,} | {r['train_wall_s']:.0f} s |"
        )
    return "\n".join(lines) + "\n"


def write_table(root: str | Path) -> tuple[Path, str]:
    """``table.md`` and ``table.json`` of the sweep in ``root`` rebuilt from its trials'
    files; returns the Markdown file and its text."""
    from safeland.train.callbacks import atomic_save

    root = Path(root)
    rows = summary_rows(root)
    text = markdown_summary(rows)
    sweep = SweepDir(root).read()
    head = (f"# sweep {sweep.name}: {sum(r['done'] for r in rows)} of {len(sweep.trials)} "
            f"trials done ({time.strftime('%Y-%m-%d %H:%M', time.gmtime())} UTC)\n\n")  # fmt: skip
    md = root / "table.md"
    data_md = (head + text).encode()
    data_js = (json.dumps(rows, indent=2) + "\n").encode()
    atomic_save(lambda f: f.write(data_md), md)
    atomic_save(lambda f: f.write(data_js), root / "table.json")
    return md, head + text
