"""Adapter that makes a :class:`LandingVectorEnv` a Stable-Baselines3 ``VecEnv``.

SB3 takes its own ``VecEnv``, not a Gymnasium ``VectorEnv`` (SB3 issues #1568, #1745). This
module is the one bridge: it turns Gymnasium's ``(terminated, truncated)`` into SB3's
``dones``, puts the finished episode's last observation into ``infos[i]
["terminal_observation"]`` and sets ``infos[i]["TimeLimit.truncated"]``, as SB3 expects
(unless told not to bootstrap at the time limit).
Requires the ``sb3`` extra.
"""

from __future__ import annotations

from typing import Any

import numpy as np

try:
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError(
        "safeland.envs.sb3 needs Stable-Baselines3: pip install 'safeland[sb3]'"
    ) from exc

from safeland.envs.vector import LandingVectorEnv

__all__ = ["SB3VecEnv"]

_DONE_KEYS = ("outcome", "is_success", "landable_fraction", "steps", "reward_landed")


class SB3VecEnv(VecEnv):
    """A Stable-Baselines3 ``VecEnv`` over a :class:`LandingVectorEnv`, stepping in one batch.

    ``infos[i]`` is empty while sub-env ``i`` runs; when its episode ends it holds
    ``terminal_observation``, ``TimeLimit.truncated``, ``is_success`` (SB3 logs it as the
    success rate), ``outcome``, ``landable_fraction``, ``steps`` and ``reward_landed``.

    ``bootstrap_time_limit=False`` reports ``TimeLimit.truncated`` False, so SB3 treats the
    time limit as an episode end and does not bootstrap its value (the thesis's
    ``lander.py``: ``mask = 1 - done`` for gym's ``TimeLimit`` too).
    """

    def __init__(self, venv: LandingVectorEnv, bootstrap_time_limit: bool = True):
        self.venv = venv
        self.bootstrap_time_limit = bool(bootstrap_time_limit)
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions: np.ndarray | None = None
        self.step_info: dict[str, Any] = {}
        """The last step's batched info of the LandingVectorEnv (per-step reward terms for
        training callbacks)."""

    def reset(self) -> dict[str, np.ndarray]:
        seeds = self._seeds if all(s is not None for s in self._seeds) else None
        obs, _ = self.venv.reset(seed=seeds)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        shape = tuple(self.action_space.shape or ())  # (4,) for the continuous task
        self._actions = np.asarray(actions).reshape(self.num_envs, *shape)

    def step_wait(self):
        obs, reward, terminated, truncated, info = self.venv.step(self._actions)
        self.step_info = info
        dones = terminated | truncated
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(dones):
            d = infos[i]
            d["terminal_observation"] = info["final_obs"][i]
            timeout = bool(truncated[i] and not terminated[i])
            d["TimeLimit.truncated"] = timeout and self.bootstrap_time_limit
            for key in _DONE_KEYS:
                value = info[key][i]
                d[key] = value.item() if hasattr(value, "item") else value
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return [getattr(self.venv, attr_name)] * len(self._indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *args: Any, indices: Any = None, **kwargs: Any):
        result = getattr(self.venv, method_name)(*args, **kwargs)
        return [result] * len(self._indices(indices))

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False] * len(self._indices(indices))

    def _indices(self, indices: Any) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)
