"""Stable-Baselines3 callbacks of ``safeland train``: progress bar, reward-term logging and
atomic checkpoints.

- :class:`ProgressBar`: a tqdm bar over the run's whole budget (starting where a resumed run
  left off) showing env steps, the success rate of the last 100 episodes and steps/s.
- :class:`RewardTermsLogger`: sums each reward term (``reward_fov``, ``reward_height``,
  ``reward_step``, ``reward_landed``) over every finished episode and logs their means,
  and the fraction of each episode outcome, to TensorBoard under ``rollout/`` (SB3 itself
  logs ``rollout/success_rate`` from ``is_success``).
- :class:`AtomicCheckpoint`: after every PPO update that crosses a multiple of ``every``
  env steps, writes ``checkpoint.zip`` through a temporary file and ``os.replace``, so an
  interruption at any moment leaves the previous checkpoint intact (``checkpoint.json``
  beside it: the step count, and the reward normaliser's statistics when there is one).
- :class:`SelectBest`: model selection, as SB3's ``EvalCallback`` does it: every ``every``
  env steps and at the end, greedy episodes through the evaluation runner; the policy with
  the most successes is kept as ``best.zip``.
- :class:`CriticWarmup`: for the first ``steps`` env steps, PPO's updates train the critic
  only; the actor, its action head and the shared image encoder are held as they are.
"""

from __future__ import annotations

import json
import os
import time
from abc import abstractmethod
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from safeland.sim.task import OUTCOME_NAMES

__all__ = [
    "ProgressBar",
    "RewardTermsLogger",
    "AtomicCheckpoint",
    "SelectBest",
    "CriticWarmup",
    "atomic_save",
    "reward_statistics",
    "REWARD_TERMS",
]

REWARD_TERMS = ("reward_fov", "reward_height", "reward_step", "reward_landed")
CONTINUOUS_REWARD_TERMS = ("reward_touchdown", "reward_smoothness")
"""The continuous task's terms, logged beside :data:`REWARD_TERMS` there."""


def _landing_env(vec_env: Any) -> Any:
    """The SB3VecEnv under any SB3 wrappers (it holds the per-step info)."""
    env = vec_env
    while not hasattr(env, "step_info") and hasattr(env, "venv"):
        env = env.venv
    return env


class ProgressBar(BaseCallback):
    """tqdm bar over ``total`` env steps: steps, success rate (last 100 episodes), steps/s.

    ``on_progress`` (optional) is also called with the step count after every rollout and at
    the end (how a run in a worker process reports to its parent's bar).
    """

    def __init__(
        self, total: int, disable: bool = False, on_progress: Callable[[int], None] | None = None
    ):
        super().__init__()
        self.total = int(total)
        self.disable = disable
        self.on_progress = on_progress
        self.bar = None

    def _on_training_start(self) -> None:
        from tqdm.auto import tqdm

        self.bar = tqdm(
            total=self.total,
            initial=self.model.num_timesteps,
            unit="step",
            desc="train",
            disable=self.disable,
            dynamic_ncols=True,
        )
        self._t0 = time.perf_counter()
        self._n0 = self.model.num_timesteps

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        buf = self.model.ep_success_buffer
        rate = f"{np.mean(buf):.0%}" if len(buf) else "-"
        elapsed = max(time.perf_counter() - self._t0, 1e-9)
        sps = (self.model.num_timesteps - self._n0) / elapsed
        self.bar.set_postfix_str(f"success {rate}, {sps:,.0f} steps/s", refresh=False)
        self.bar.update(self.model.num_timesteps - self.bar.n)
        if self.on_progress is not None:
            self.on_progress(int(self.model.num_timesteps))

    def _on_training_end(self) -> None:
        if self.bar is not None:
            self.bar.update(self.model.num_timesteps - self.bar.n)
            self.bar.close()
        if self.on_progress is not None:
            self.on_progress(int(self.model.num_timesteps))


class RewardTermsLogger(BaseCallback):
    """Per-episode sums of each reward term and outcome fractions, logged at every rollout."""

    def _on_training_start(self) -> None:
        self._env = _landing_env(self.training_env)
        n = self.training_env.num_envs
        config = getattr(getattr(self._env, "venv", None), "config", None)
        continuous = bool(getattr(config, "continuous", False))
        self._terms = REWARD_TERMS + (CONTINUOUS_REWARD_TERMS if continuous else ())
        self._sums = {k: np.zeros(n) for k in self._terms}
        self._finished: dict[str, list[float]] = {k: [] for k in self._terms}
        self._outcomes: list[str] = []

    def _on_step(self) -> bool:
        info = self._env.step_info
        dones = self.locals["dones"]
        for k in self._terms:
            self._sums[k] += info[k]
        for i in np.flatnonzero(dones):
            for k in self._terms:
                self._finished[k].append(float(self._sums[k][i]))
                self._sums[k][i] = 0.0
            self._outcomes.append(str(info["outcome"][i]))
        return True

    def _on_rollout_end(self) -> None:
        if not self._outcomes:
            return
        for k in self._terms:
            self.logger.record(f"rollout/ep_{k}_mean", float(np.mean(self._finished[k])))
            self._finished[k].clear()
        outcomes = np.array(self._outcomes)
        for name in OUTCOME_NAMES[1:]:
            self.logger.record(f"outcomes/{name}", float(np.mean(outcomes == name)))
        self._outcomes.clear()


def reward_statistics(env: Any) -> dict[str, Any] | None:
    """The reward normaliser's state of a training env (SB3's ``VecNormalize``: the running
    return's mean, variance and count, and each env's discounted return so far) as JSON
    numbers; None for an env without one."""
    if not hasattr(env, "ret_rms"):
        return None
    rms = env.ret_rms
    return {"mean": float(rms.mean), "var": float(rms.var), "count": float(rms.count),
            "returns": [float(r) for r in env.returns]}  # fmt: skip


def atomic_save(write: Callable[[Any], None], path: Path) -> None:
    """Write ``path`` through ``write(file)`` into a temporary file beside it, then fsync and
    ``os.replace``: readers see the old file or the complete new one, never a partial one."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as f:
        write(f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


class _EveryUpdate(BaseCallback):
    """Calls :meth:`fire` at the start of the rollout after each update that reaches a
    multiple of ``every`` env steps (0: never), so what it does sees the weights trained on
    exactly the samples its step count covers."""

    def __init__(self, every: int):
        super().__init__()
        self.every = int(every)
        self._next = None

    def _on_training_start(self) -> None:
        n = self.model.num_timesteps
        self._next = (n // self.every + 1) * self.every if self.every else None

    def _on_rollout_start(self) -> None:
        if self._next is not None and self.model.num_timesteps >= self._next:
            self.fire()
            self._next = (self.model.num_timesteps // self.every + 1) * self.every

    def _on_step(self) -> bool:
        return True

    @abstractmethod
    def fire(self) -> None:
        """What the callback does at each multiple of ``every`` env steps."""


class AtomicCheckpoint(_EveryUpdate):
    """Save the model to ``path`` and its step count, time and reward normaliser's
    statistics to ``meta`` (JSON) after each PPO update that reaches a multiple of ``every``
    env steps (the run directory's ``checkpoint.zip`` and ``checkpoint.json``, named in
    :mod:`safeland.train.run`).

    The save happens at the start of the next rollout, after the update, so the checkpoint's
    step count covers exactly the samples its weights were trained on. ``on_save`` is called
    with the step count after each save (the run records it).
    """

    def __init__(
        self, path: Path, meta: Path, every: int, on_save: Callable[[int], None] | None = None
    ):
        super().__init__(every)
        self.path, self.meta = Path(path), Path(meta)
        self.on_save = on_save

    def fire(self) -> None:
        self.save()

    def save(self) -> None:
        """Write the checkpoint now."""
        steps = int(self.model.num_timesteps)
        atomic_save(self.model.save, self.path)
        doc: dict[str, Any] = {"num_timesteps": steps, "saved_at": time.time()}
        stats = reward_statistics(self.model.get_env())
        if stats is not None:
            doc["reward_normalization"] = stats
        meta = json.dumps(doc).encode()
        atomic_save(lambda f: f.write(meta), self.meta)
        if self.on_save is not None:
            self.on_save(steps)


class SelectBest(_EveryUpdate):
    """Keep the policy that lands most often: after the first update that reaches each
    multiple of ``every`` env steps (and at :meth:`select`, called at the end), fly
    ``episodes`` greedy episodes of evaluation seed ``seed`` in ``config`` through
    :func:`~safeland.evaluation.evaluate` and, when the successes are at least the best so
    far (the later policy wins a tie: it has trained longer), save it to ``path``
    atomically. ``state`` is the run record's ``selection`` entry (its ``history`` of
    ``[steps, successes]`` and its ``best``), updated in place, so a resumed run goes on
    from the best it had; ``on_select`` is called after each evaluation (the run records it).
    """

    def __init__(
        self,
        path: Path,
        config: Any,
        every: int,
        episodes: int,
        seed: int,
        state: dict,
        on_select: Callable[[], None] | None = None,
    ):
        super().__init__(every)
        self.path = Path(path)
        self.config = config
        self.episodes, self.seed = int(episodes), int(seed)
        self.state = state
        self.state.setdefault("history", [])
        self.state.setdefault("best", None)
        self.on_select = on_select

    def fire(self) -> None:
        self.select()

    def select(self) -> int:
        """Evaluate the policy now; returns its successes."""
        from safeland.config import EvaluationConfig
        from safeland.evaluation import evaluate

        steps = int(self.model.num_timesteps)
        history = self.state["history"]
        if history and history[-1][0] == steps:
            return int(history[-1][1])  # this policy was already scored
        ev = EvaluationConfig(episodes=self.episodes, seed=self.seed)
        result = evaluate(self.model, self.config, ev, progress=False)
        wins = int(np.sum(result.episodes["outcome"] == "success"))
        history.append([steps, wins])
        best = self.state["best"]
        if best is None or wins >= best["successes"]:
            atomic_save(self.model.save, self.path)
            self.state["best"] = {"steps": steps, "successes": wins, "episodes": self.episodes}
        if self.logger is not None:
            self.logger.record("eval/select_success_rate", wins / self.episodes)
        if self.on_select is not None:
            self.on_select()
        return wins


class CriticWarmup(BaseCallback):
    """Hold the actor while the critic learns this policy's returns: the updates of the
    rollouts that end at or before ``steps`` env steps change only the critic (its MLP and
    value head; with a separate critic encoder, that too).

    A warm start (``--init-from`` a distilled student) brings an actor that already lands, and
    a critic that never saw its returns; PPO's first advantages would then be noise, and with
    a shared image encoder the critic's large first gradients would also rewrite the actor's
    features. Held parameters get no gradient (``requires_grad`` off), so Adam leaves them
    as they are; frozen parameters (a segmenter's detector) stay frozen after the warm-up.
    """

    def __init__(self, steps: int):
        super().__init__()
        self.steps = int(steps)
        self._held: list[Any] = []

    def _on_training_start(self) -> None:
        policy = self.model.policy
        critic = [policy.value_net, policy.mlp_extractor.value_net]
        if not policy.share_features_extractor:
            critic.append(policy.vf_features_extractor)
        ids = {id(p) for m in critic for p in m.parameters()}
        self._held = [p for p in policy.parameters() if p.requires_grad and id(p) not in ids]
        self._on_rollout_end()

    def _on_rollout_end(self) -> None:
        hold = self.model.num_timesteps <= self.steps
        for p in self._held:
            p.requires_grad_(not hold)

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        for p in self._held:
            p.requires_grad_(True)
