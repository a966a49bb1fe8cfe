"""The batched episode runner: fly an agent through fixed, seeded evaluation episodes.

Episode ``k`` of an evaluation with seed ``S`` is seeded
``EVALUATION_SEED_OFFSET + S * EVALUATION_SEED_STRIDE + k`` (:func:`evaluation_seeds`): its
start is the pose ``LandingEnv().reset(seed=...)`` draws with that seed, and a heuristic
agent's random draws come from the same seed's second stream.
Episodes are flown ``num_envs`` at a time in one :class:`~safeland.envs.LandingVectorEnv`, with
one ``predict`` call per step for the whole batch; each slot is recorded until its episode
ends (the slot then idles until the wave's last episode ends). Evaluation turns early
termination off (thesis 5.3: it is a training device) unless
``EvaluationConfig.early_termination`` keeps it, as the thesis's code, which tested in its
training env (``lander.py``), did.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from safeland.agents import PatientAgent, with_patience
from safeland.agents.base import AgentProtocol, Predictor, as_agent, config_for
from safeland.agents.rollout import (
    STEP_FIELDS,
    VELOCITY_FIELDS,
    FlownBatch,
    fly_batch,
    observation_keys,
    step_fields,
)
from safeland.backends.base import Backend
from safeland.config import ConfigError, EnvConfig, EvaluationConfig
from safeland.envs import LandingVectorEnv
from safeland.evaluation.geometry import ClearanceMap
from safeland.evaluation.seeds import evaluation_seeds
from safeland.evaluation.stats import wilson_interval
from safeland.progress import Progress
from safeland.sim.scenes.spec import parse_scene_name
from safeland.sim.task import OUTCOME_NAMES, TOUCHDOWN_OUTCOMES

__all__ = [
    "EvaluationResult",
    "evaluate",
    "evaluation_env_config",
    "evaluation_seeds",
    "flown_config",
    "family_summaries",
    "scene_family",
    "OUTCOMES",
    "CONTINUOUS_OUTCOMES",
    "STEP_FIELDS",
    "VELOCITY_FIELDS",
    "EPISODE_FIELDS",
    "touchdown_speeds",
    "outcome_names",
]

OUTCOMES = tuple(str(n) for n in OUTCOME_NAMES[1:] if n != "crash")
"""Outcomes an episode can end with: success, unsafe-landing, collision, timeout, early-stop."""

CONTINUOUS_OUTCOMES = (*OUTCOMES, "crash")
"""Outcomes an episode of the continuous task can end with: :data:`OUTCOMES` and crash (a
too-fast touchdown)."""

EPISODE_FIELDS = (
    "episode",
    "seed",
    "scene",
    "start_x",
    "start_y",
    "start_z",
    "start_yaw",
    "start_landable_fraction",
    "outcome",
    "steps",
    "return",
    "final_landable_fraction",
    "touchdown_x",
    "touchdown_y",
    "touchdown_clearance",
)
"""Per-episode columns. ``scene`` names the episode's scene (e.g. ``urban:1017``; over a
scene set each episode's seed draws it). The touchdown point (and its clearance, the distance
in metres to the nearest unsafe ground, 0 on unsafe ground) is NaN for episodes that did not
touch down."""


def outcome_names(config: EnvConfig) -> tuple[str, ...]:
    """The outcomes an episode of ``config``'s task can end with: :data:`OUTCOMES`, and
    :data:`CONTINUOUS_OUTCOMES` for the continuous task (lattice moves have no speed to
    crash with)."""
    return CONTINUOUS_OUTCOMES if config.continuous else OUTCOMES


_TOUCHDOWN = tuple(str(OUTCOME_NAMES[o]) for o in TOUCHDOWN_OUTCOMES)


def touchdown_speeds(
    steps: dict[str, np.ndarray], offsets: np.ndarray, outcome: np.ndarray
) -> dict[str, Any] | None:
    """Descent and horizontal speeds (m/s) at the touchdowns of a continuous-task
    evaluation: their median and 95th percentile over the episodes that ended on the ground
    (success, unsafe landing or crash), read from each one's last step; None without
    velocity columns (the lattice task) or without a touchdown."""
    if "vz" not in steps:
        return None
    last = np.asarray(offsets[1:], dtype=np.int64) - 1
    ground = np.isin(outcome, _TOUCHDOWN) & (last >= 0)
    if not ground.any():
        return None
    rows = last[ground]
    down = np.maximum(-steps["vz"][rows], 0.0)
    side = np.hypot(steps["vx"][rows], steps["vy"][rows])
    return {
        "touchdowns": int(ground.sum()),
        "vertical_median": float(np.median(down)),
        "vertical_p95": float(np.percentile(down, 95)),
        "horizontal_median": float(np.median(side)),
        "horizontal_p95": float(np.percentile(side, 95)),
    }


def scene_family(name: str) -> str:
    """The family of a scene name: ``urban`` for ``urban:17``, else the name itself (also for
    a name that is no builtin scene's, such as an engine run's)."""
    try:
        return parse_scene_name(str(name)).family
    except ConfigError:
        return str(name)


def family_summaries(scenes: np.ndarray, outcome: np.ndarray) -> dict[str, dict[str, Any]]:
    """Per scene family: episodes, distinct scenes, successes, success rate, Wilson 95 % CI."""
    families = np.array([scene_family(s) for s in scenes], dtype=object)
    out: dict[str, dict[str, Any]] = {}
    for fam in dict.fromkeys(families.tolist()):
        sel = families == fam
        n, k = int(sel.sum()), int(np.sum(outcome[sel] == "success"))
        lo, hi = wilson_interval(k, n, 0.95)
        out[fam] = {
            "episodes": n,
            "scenes": len(set(np.asarray(scenes)[sel].tolist())),
            "successes": k,
            "success_rate": k / n,
            "ci95": [lo, hi],
        }
    return out


@dataclass
class EvaluationResult:
    """Everything an evaluation measured: per-episode records and full trajectories."""

    agent: str
    """Agent name (registry name, or the model file's stem)."""
    config: EnvConfig
    """Environment configuration the episodes ran in."""
    evaluation: EvaluationConfig
    """Episodes, seed, batch size, deterministic flag."""
    episodes: dict[str, np.ndarray]
    """:data:`EPISODE_FIELDS` -> ``(E,)`` arrays (``outcome`` holds strings)."""
    steps: dict[str, np.ndarray]
    """:data:`STEP_FIELDS` (and in the continuous task :data:`VELOCITY_FIELDS`) -> arrays of
    all episodes' steps, concatenated in episode order."""
    offsets: np.ndarray = field(repr=False)
    """``(E + 1,)``: episode ``k``'s steps are rows ``offsets[k]:offsets[k + 1]``."""
    elapsed_s: float = float("nan")
    """Wall-clock seconds the episodes took (not written to the result files)."""
    backend: str = "builtin"
    """Name of the backend the episodes were flown in (:attr:`Backend.name`); only
    ``builtin`` episodes fly over the scenes they name, which figures may redraw."""
    model_sha256: str | None = None
    """SHA-256 of the file the agent was loaded from (a policy ``.zip``, an
    ``explicit-learned`` segmenter ``.pt``; the agent's ``sha256``), None for a built-in
    agent: what a study checks before it reuses the evaluation."""
    safe_level: float | None = None
    """The safe level an explicit planner flew at (its ``safe_level``: a cell of its map
    counts as safe from it), None for any other agent: a study re-flies a planner's
    evaluation recorded at another level."""

    @property
    def num_episodes(self) -> int:
        return len(self.episodes["episode"])

    def trajectory(self, k: int) -> dict[str, np.ndarray]:
        """Episode ``k``'s per-step columns."""
        if not 0 <= k < self.num_episodes:
            raise ValueError(f"episode must be in [0, {self.num_episodes}), got {k!r}")
        sl = slice(int(self.offsets[k]), int(self.offsets[k + 1]))
        return {name: column[sl] for name, column in self.steps.items()}

    def path(self, k: int) -> np.ndarray:
        """Episode ``k``'s positions ``(steps + 1, 3)``, its start first."""
        t = self.trajectory(k)
        start = [[self.episodes[f"start_{a}"][k] for a in "xyz"]]
        return np.concatenate([start, np.stack([t["x"], t["y"], t["z"]], axis=1)])

    def summary(self) -> dict[str, Any]:
        """The summary written as ``summary.json``."""
        from safeland import __version__

        outcome = self.episodes["outcome"]
        n = self.num_episodes
        successes = int(np.sum(outcome == "success"))
        lo, hi = wilson_interval(successes, n, 0.95)
        clearance = self.episodes["touchdown_clearance"]
        touched = ~np.isnan(clearance)
        seeds = self.episodes["seed"]
        return {
            "agent": self.agent,
            "scene": self.config.scene.name,
            "families": family_summaries(self.episodes["scene"], outcome),
            "reward": self.config.reward.name,
            "episodes": n,
            "successes": successes,
            "success_rate": successes / n,
            "ci95": [lo, hi],
            "outcomes": {name: int(np.sum(outcome == name)) for name in outcome_names(self.config)},
            "mean_steps": float(np.mean(self.episodes["steps"])),
            "mean_return": float(np.mean(self.episodes["return"])),
            "mean_final_landable_fraction": float(
                np.mean(self.episodes["final_landable_fraction"])
            ),
            "mean_touchdown_clearance": float(np.mean(clearance[touched]))
            if touched.any()
            else None,
            "seed": self.evaluation.seed,
            "episode_seeds": [int(seeds[0]), int(seeds[-1])],
            "num_envs": self.evaluation.num_envs,
            "deterministic": self.evaluation.deterministic,
            "patience": self.evaluation.patience,
            "model_sha256": self.model_sha256,
            "safe_level": self.safe_level,
            "early_termination": bool(self.config.task.early_termination),
            "safeland_version": __version__,
            **(
                {"touchdown_speed": touchdown_speeds(self.steps, self.offsets, outcome)}
                if self.config.continuous
                else {}
            ),
        }


def evaluation_env_config(
    config: EnvConfig | None, keep_early_termination: bool = False
) -> EnvConfig:
    """The env config evaluation flies in: ``config`` without early termination (thesis 5.3:
    a training device), unless ``keep_early_termination`` (the thesis's code tested in its
    training env, ``lander.py``)."""
    cfg = config if config is not None else EnvConfig()
    if cfg.task.early_termination and not keep_early_termination:
        return cfg.replace(task__early_termination=False)
    return cfg


class _Run:
    """One evaluation: its env and agent, flown wave by wave, and the records so far."""

    def __init__(self, env: LandingVectorEnv, agent: AgentProtocol, deterministic: bool,
                 bar: Progress):  # fmt: skip
        self.env, self.agent, self.deterministic, self.bar = env, agent, deterministic, bar
        self.keys = observation_keys(agent, env)
        self.clearances: dict[str, ClearanceMap] = {}
        self.rows: dict[str, list] = {f: [] for f in EPISODE_FIELDS}
        self.fields = step_fields(env.config.continuous)
        self.step_rows: dict[str, list[np.ndarray]] = {f: [] for f in self.fields}

    def clearance_of(self, j: int) -> ClearanceMap | None:
        """The clearance map of slot ``j``'s scene (None for engine backends)."""
        scene = self.env.backend.scene_of(j)
        if scene is None:
            return None
        if scene.name not in self.clearances:
            self.clearances[scene.name] = ClearanceMap(scene)
        return self.clearances[scene.name]

    def fly_wave(self, first: int, wave: np.ndarray) -> None:
        """Episodes ``first ..`` seeded ``wave``, one per slot (spare slots replay the last)."""
        batch, m = self.env.num_envs, len(wave)
        slot_seeds = [int(s) for s in wave] + [int(wave[-1])] * (batch - m)
        obs, info = self.env.reset(seed=slot_seeds)
        # Scenes are drawn at reset; an ended slot is reset at once, so read them now.
        maps = [self.clearance_of(j) for j in range(m)]
        self.agent.seed(slot_seeds)
        flown = fly_batch(self.env, self.agent, obs, m, self.keys, self.deterministic,
                          self.bar.update)  # fmt: skip
        for j in range(m):
            self._record(first + j, int(wave[j]), info, j, flown, maps[j])

    def _record(self, k: int, seed: int, start: dict, j: int, flown: FlownBatch,
                clearance: ClearanceMap | None) -> None:  # fmt: skip
        """Episode ``k``'s rows, from slot ``j`` of its wave's ``start`` info and ``flown``."""
        for f in self.fields:
            self.step_rows[f].append(flown.column(f, j))
        last = int(flown.length[j]) - 1
        landed = flown.outcome[j] in _TOUCHDOWN
        tx = flown.steps["x"][last, j] if landed else np.nan
        ty = flown.steps["y"][last, j] if landed else np.nan
        tc = float(clearance(tx, ty)) if (landed and clearance is not None) else np.nan
        values = (
            k, seed, str(start["scene"][j]), *start["position"][j], start["yaw"][j],
            start["landable_fraction"][j], flown.outcome[j], last + 1,
            float(np.sum(flown.column("reward", j))),
            flown.steps["landable_fraction"][last, j], tx, ty, tc,
        )  # fmt: skip
        for f, v in zip(EPISODE_FIELDS, values, strict=True):
            self.rows[f].append(v)

    def result(self, name: str, ev: EvaluationConfig, elapsed: float) -> EvaluationResult:
        sha256 = getattr(self.agent, "sha256", None)
        episodes = {f: np.array(v) for f, v in self.rows.items()}
        episodes["outcome"] = episodes["outcome"].astype(str)
        episodes["scene"] = episodes["scene"].astype(str)
        offsets = np.concatenate([[0], np.cumsum(episodes["steps"])]).astype(np.int64)
        steps = {f: np.concatenate(v) for f, v in self.step_rows.items()}
        level = getattr(self.agent, "safe_level", None)
        return EvaluationResult(name, self.env.config, ev, episodes, steps, offsets, elapsed,
                                self.env.backend.name, sha256,
                                None if level is None else float(level))  # fmt: skip


def flown_config(agent: Any, config: EnvConfig | None, ev: EvaluationConfig) -> EnvConfig:
    """The env config :func:`evaluate` flies ``agent`` in under ``config`` and ``ev``:
    without early termination (:func:`evaluation_env_config`), with the observations the
    agent reads switched on (:func:`~safeland.agents.base.config_for`). ``agent`` as
    :func:`evaluate` flies it (after :func:`~safeland.agents.with_patience`)."""
    return config_for(agent, evaluation_env_config(config, ev.early_termination))


def evaluate(
    agent: Predictor,
    config: EnvConfig | None = None,
    evaluation: EvaluationConfig | None = None,
    *,
    name: str | None = None,
    progress: bool = True,
    backend: str | Backend = "builtin",
    backend_kwargs: dict[str, Any] | None = None,
) -> EvaluationResult:
    """Fly ``agent`` (anything with SB3's ``predict``, see
    :class:`~safeland.agents.base.AgentProtocol`) through the evaluation's episodes, in
    ``backend`` (a name or a :class:`~safeland.backends.base.Backend` of ``num_envs`` MAVs, as
    :class:`~safeland.envs.LandingEnv` takes it)."""
    ev = evaluation if evaluation is not None else EvaluationConfig()
    agent = with_patience(as_agent(agent), ev.patience)
    if isinstance(agent, PatientAgent) and ev.patience is None:  # by the caller or its record
        ev = replace(ev, patience=agent.patience)
    cfg = flown_config(agent, config, ev)
    name = name or agent.name
    ev.check_steps(cfg.task.max_steps)
    seeds = evaluation_seeds(ev.seed, ev.episodes)
    batch = min(ev.num_envs, ev.episodes)
    env = LandingVectorEnv(batch, cfg, observe_safe_mask=agent.needs_safe_mask,
                           backend=backend, backend_kwargs=backend_kwargs)  # fmt: skip
    bar = Progress(ev.episodes, f"evaluate {name}", progress)
    started = time.perf_counter()
    try:
        run = _Run(env, agent, ev.deterministic, bar)
        for first in range(0, ev.episodes, batch):
            run.fly_wave(first, seeds[first : first + batch])
    finally:
        bar.close()
        env.close()
    return run.result(name, ev, time.perf_counter() - started)
