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

import sys
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from safeland.config import (
    EVALUATION_SEED_OFFSET,
    EVALUATION_SEED_STRIDE,
    EnvConfig,
    EvaluationConfig,
)
from safeland.envs import LandingVectorEnv
from safeland.evaluation.geometry import ClearanceMap
from safeland.evaluation.stats import wilson_interval
from safeland.sim.task import OUTCOME_NAMES, Outcome

__all__ = [
    "EvaluationResult",
    "evaluate",
    "evaluation_seeds",
    "family_summaries",
    "scene_family",
    "OUTCOMES",
    "STEP_FIELDS",
    "EPISODE_FIELDS",
]

OUTCOMES = tuple(str(n) for n in OUTCOME_NAMES[1:])
"""Outcomes an episode can end with: success, unsafe-landing, collision, timeout, early-stop."""

STEP_FIELDS = (
    "action",
    "reward",
    "reward_fov",
    "reward_height",
    "reward_step",
    "reward_landed",
    "landable_fraction",
    "x",
    "y",
    "z",
    "yaw",
)
"""Per-step trajectory columns: the action taken, the reward and its terms, and the state after
the move (l of the new view, position in metres, yaw in radians)."""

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

_TOUCHDOWN = (str(OUTCOME_NAMES[Outcome.SUCCESS]), str(OUTCOME_NAMES[Outcome.UNSAFE_LANDING]))


def scene_family(name: str) -> str:
    """The family of a scene name: ``urban`` for ``urban:17``, else the name itself."""
    family, sep, seed = str(name).partition(":")
    return family if sep and seed.isdigit() else str(name)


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


def evaluation_seeds(seed: int, episodes: int) -> np.ndarray:
    """Seeds of the episodes of evaluation ``seed``:
    ``EVALUATION_SEED_OFFSET + seed * EVALUATION_SEED_STRIDE + k`` for k < episodes."""
    EvaluationConfig(episodes=episodes, seed=seed)  # validates both
    first = EVALUATION_SEED_OFFSET + seed * EVALUATION_SEED_STRIDE
    return first + np.arange(episodes, dtype=np.int64)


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
    """:data:`STEP_FIELDS` -> arrays of all episodes' steps, concatenated in episode order."""
    offsets: np.ndarray = field(repr=False)
    """``(E + 1,)``: episode ``k``'s steps are rows ``offsets[k]:offsets[k + 1]``."""
    elapsed_s: float = float("nan")
    """Wall-clock seconds the episodes took (not written to the result files)."""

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
            "outcomes": {name: int(np.sum(outcome == name)) for name in OUTCOMES},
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
            "early_termination": bool(self.config.task.early_termination),
            "safeland_version": __version__,
        }


class _Progress:
    """tqdm when installed (the ``sb3`` extra), else a single updating line on stderr."""

    def __init__(self, total: int, desc: str, enabled: bool):
        self.total, self.desc, self.done, self.bar = total, desc, 0, None
        self.enabled = enabled
        if not enabled:
            return
        try:
            from tqdm.auto import tqdm
        except ImportError:
            return
        self.bar = tqdm(total=total, desc=desc, unit="episode", leave=False)

    def update(self, k: int) -> None:
        if not self.enabled or k == 0:
            return
        self.done += k
        if self.bar is not None:
            self.bar.update(k)
        else:
            print(f"\r{self.desc}: {self.done}/{self.total} episodes", end="", file=sys.stderr)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        elif self.enabled:
            print(file=sys.stderr)


def _observation_keys(agent: Any, env: LandingVectorEnv) -> tuple[str, ...]:
    """The observation keys to hand ``agent``; checks a trained model's observation space."""
    given = env.single_observation_space.spaces
    space = getattr(agent, "observation_space", None)
    wanted = getattr(space, "spaces", None)
    if wanted is None:
        return tuple(given)
    for key, sub in wanted.items():
        if key not in given:
            raise ValueError(
                f"the agent expects observation key {key!r}, the env gives {sorted(given)}"
            )
        if tuple(sub.shape) != tuple(given[key].shape):
            raise ValueError(
                f"the agent expects observation {key!r} of shape {tuple(sub.shape)}, the env "
                f"gives {tuple(given[key].shape)}: evaluate with the configuration it was "
                "trained with"
            )
    return tuple(wanted)


def evaluate(
    agent: Any,
    config: EnvConfig | None = None,
    evaluation: EvaluationConfig | None = None,
    *,
    name: str | None = None,
    progress: bool = True,
) -> EvaluationResult:
    """Fly ``agent`` (anything with SB3's ``predict``) through the evaluation's episodes."""
    cfg = config if config is not None else EnvConfig()
    ev = evaluation if evaluation is not None else EvaluationConfig()
    if cfg.task.early_termination and not ev.early_termination:
        cfg = cfg.replace(task__early_termination=False)
    name = name or getattr(agent, "name", type(agent).__name__)
    seeds = evaluation_seeds(ev.seed, ev.episodes)
    batch = min(ev.num_envs, ev.episodes)
    env = LandingVectorEnv(
        batch, cfg, observe_safe_mask=bool(getattr(agent, "needs_safe_mask", False))
    )
    keys = _observation_keys(agent, env)
    clearances: dict[str, ClearanceMap] = {}

    def clearance_of(j: int) -> ClearanceMap | None:
        """The clearance map of slot ``j``'s scene (None for engine backends)."""
        scene_of = getattr(env.backend, "scene_of", None)
        scene = scene_of(j) if scene_of is not None else getattr(env.backend, "scene", None)
        if scene is None:
            return None
        if scene.name not in clearances:
            clearances[scene.name] = ClearanceMap(scene)
        return clearances[scene.name]

    max_steps = cfg.task.max_steps
    rows: dict[str, list[np.ndarray]] = {f: [] for f in EPISODE_FIELDS}
    step_rows: dict[str, list[np.ndarray]] = {f: [] for f in STEP_FIELDS}
    bar = _Progress(ev.episodes, f"evaluate {name}", progress)
    started = time.perf_counter()
    try:
        for first in range(0, ev.episodes, batch):
            wave = seeds[first : first + batch]
            m = len(wave)
            slot_seeds = [int(s) for s in wave] + [int(wave[-1])] * (batch - m)
            obs, info = env.reset(seed=slot_seeds)
            start_pos, start_yaw = info["position"], info["yaw"]
            start_l = info["landable_fraction"]
            scene_names = info["scene"]
            # Scenes are drawn at reset; an ended slot is reset at once, so read them now.
            slot_clearance = [clearance_of(j) for j in range(m)]
            if callable(getattr(agent, "seed", None)):  # (an SB3 model's .seed is an int)
                agent.seed(slot_seeds)
            buf = {f: np.zeros((max_steps, batch)) for f in STEP_FIELDS}
            buf["action"] = np.zeros((max_steps, batch), dtype=np.int64)
            active = np.arange(batch) < m
            length = np.zeros(batch, dtype=np.int64)
            outcome = np.empty(batch, dtype=object)
            state, episode_start, t = None, np.ones(batch, dtype=bool), 0
            while active.any():
                actions, state = agent.predict(
                    {k: obs[k] for k in keys},
                    state=state,
                    episode_start=episode_start,
                    deterministic=ev.deterministic,
                )
                actions = np.asarray(actions).reshape(batch)
                obs, reward, terminated, truncated, info = env.step(actions)
                buf["action"][t] = actions
                buf["reward"][t] = reward
                for f in ("reward_fov", "reward_height", "reward_step", "reward_landed"):
                    buf[f][t] = info[f]
                buf["landable_fraction"][t] = info["landable_fraction"]
                buf["x"][t], buf["y"][t], buf["z"][t] = info["position"].T
                buf["yaw"][t] = info["yaw"]
                ended = (terminated | truncated) & active
                length[ended] = t + 1
                outcome[ended] = info["outcome"][ended]
                active &= ~ended
                episode_start = terminated | truncated
                t += 1
                bar.update(int(ended.sum()))
            for j in range(m):
                n = int(length[j])
                for f in STEP_FIELDS:
                    step_rows[f].append(buf[f][:n, j])
                last = n - 1
                landed = outcome[j] in _TOUCHDOWN
                tx = buf["x"][last, j] if landed else np.nan
                ty = buf["y"][last, j] if landed else np.nan
                clearance = slot_clearance[j]
                tc = float(clearance(tx, ty)) if (landed and clearance is not None) else np.nan
                values = (
                    first + j, wave[j], str(scene_names[j]), *start_pos[j], start_yaw[j],
                    start_l[j], outcome[j], n,
                    float(np.sum(buf["reward"][:n, j])), buf["landable_fraction"][last, j],
                    tx, ty, tc,
                )  # fmt: skip
                for f, v in zip(EPISODE_FIELDS, values, strict=True):
                    rows[f].append(v)
    finally:
        bar.close()
        env.close()
    elapsed = time.perf_counter() - started
    episodes = {f: np.array(v) for f, v in rows.items()}
    episodes["outcome"] = episodes["outcome"].astype(str)
    episodes["scene"] = episodes["scene"].astype(str)
    lengths = episodes["steps"]
    offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    steps = {f: np.concatenate(v) for f, v in step_rows.items()}
    return EvaluationResult(name, cfg, ev, episodes, steps, offsets, elapsed)
