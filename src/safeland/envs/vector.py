"""``LandingVectorEnv``: N landings stepped in one batched call (a Gymnasium ``VectorEnv``)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from safeland.config import EnvConfig
from safeland.envs.core import build_core, check_render_mode
from safeland.envs.landing import action_space, observation_space
from safeland.envs.render import render_frames

__all__ = ["LandingVectorEnv"]


class LandingVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` independent :class:`~safeland.envs.LandingEnv` tasks in one batch.

    Every sub-env has its own random generator: ``reset(seed=s)`` seeds sub-env ``i`` with
    ``s + i`` (or ``seed[i]`` for a list), so sub-env ``i`` follows exactly the trajectory of
    a single ``LandingEnv`` reset with that seed and given the same actions.

    Autoreset is ``SAME_STEP``: a sub-env that terminates or truncates is reset within the same
    ``step`` call. The returned observation is then the new episode's first one; the last
    observation of the finished episode is in ``info["final_obs"][i]`` (an object array, as
    Gymnasium's ``SyncVectorEnv`` gives it) with mask ``info["_final_obs"]``. The other info
    keys describe the step just taken (reward terms, l, pose, outcome) for every sub-env.

    Arguments are those of :class:`~safeland.envs.LandingEnv` plus ``num_envs``.
    """

    metadata = {
        "render_modes": ["rgb_array"],
        "render_fps": 10,
        "autoreset_mode": AutoresetMode.SAME_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        config: EnvConfig | None = None,
        *,
        render_mode: str | None = None,
        **options: Any,
    ):
        self.render_mode = check_render_mode(render_mode, self.metadata)
        self.core = build_core(num_envs, config, **options)
        self.num_envs = self.core.num_envs
        self.config, self.backend = self.core.config, self.core.backend
        self.single_observation_space = observation_space(self.config, self.core.observe_safe_mask)
        self.single_action_space = action_space(self.config)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._rngs: list[np.random.Generator] | None = None
        self._all = np.arange(self.num_envs)
        self._masks = np.ones(self.num_envs, dtype=bool)

    def _seed(self, seed: int | list[int | None] | None) -> None:
        if seed is None:
            if self._rngs is None:
                self._rngs = [seeding.np_random(None)[0] for _ in range(self.num_envs)]
            return
        seeds = [seed + i for i in range(self.num_envs)] if isinstance(seed, int) else list(seed)
        if len(seeds) != self.num_envs:
            raise ValueError(
                f"seed must be an int or a list of {self.num_envs} seeds, got {len(seeds)}"
            )
        self._rngs = [seeding.np_random(s)[0] for s in seeds]

    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Reset every sub-env. ``options={"poses": [(x, y, z, yaw) or None, ...]}`` fixes
        starting poses, ``options={"scenes": [name or index or None, ...]}`` scenes."""
        super().reset(seed=seed if isinstance(seed, int) else None)
        self._seed(seed)
        poses = (options or {}).get("poses")
        if poses is not None and len(poses) != self.num_envs:
            raise ValueError(f"options['poses'] must hold {self.num_envs} poses, got {len(poses)}")
        scenes = (options or {}).get("scenes")
        if scenes is not None and len(scenes) != self.num_envs:
            raise ValueError(
                f"options['scenes'] must hold {self.num_envs} scenes, got {len(scenes)}"
            )
        self.core.reset(self._all, self._rngs, poses=poses, scenes=scenes)
        position, yaw = self.backend.poses()
        info = {
            "position": position.copy(),
            "yaw": yaw.copy(),
            "landable_fraction": self.core.landable.copy(),
            "scene": self.core.scene_name.copy(),
        }
        return self.core.observation(), info

    def step(self, actions: Any):
        if self._rngs is None:
            raise RuntimeError("call reset() before step()")
        actions = self.core.check_actions(actions)
        reward, terminated, truncated, info = self.core.step(actions)
        done = np.flatnonzero(terminated | truncated)
        if done.size:
            final_obs = np.empty(self.num_envs, dtype=object)
            for i in done:
                final_obs[i] = self.core.observation(int(i))
            info["final_obs"] = final_obs
            info["_final_obs"] = terminated | truncated
            self.core.reset(done, self._rngs)
        for key in list(info):
            if not key.startswith("_") and f"_{key}" not in info:
                info[f"_{key}"] = self._masks
        return self.core.observation(), reward, terminated, truncated, info

    def render(self) -> tuple[np.ndarray, ...] | None:
        if self.render_mode != "rgb_array":
            return None
        position, _ = self.backend.poses()
        tracks = [position[i : i + 1] for i in self._all]
        return tuple(render_frames(self.backend, self.config, self.core.image, tracks))

    def close_extras(self, **kwargs: Any) -> None:
        self.backend.close()
