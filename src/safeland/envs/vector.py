"""``LandingVectorEnv``: N landings stepped in one batched call (a Gymnasium ``VectorEnv``)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from safeland.backends.base import Backend
from safeland.config import EnvConfig
from safeland.envs.core import build_core
from safeland.envs.landing import action_space, observation_space
from safeland.envs.render import top_down_view
from safeland.sim.scene import Scene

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
        reward: Any = None,
        render_mode: str | None = None,
        backend: str | Backend = "builtin",
        scene: Scene | None = None,
        backend_kwargs: dict[str, Any] | None = None,
        observe_safe_mask: bool = False,
        **overrides: Any,
    ):
        self.core = build_core(
            num_envs, config, reward, render_mode, self.metadata["render_modes"], backend, scene,
            backend_kwargs, observe_safe_mask, overrides,
        )  # fmt: skip
        self.num_envs = self.core.num_envs
        self.config, self.backend, self.render_mode = (
            self.core.config,
            self.core.backend,
            render_mode,
        )
        self.single_observation_space = observation_space(self.config, observe_safe_mask)
        self.single_action_space = action_space()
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
        scene = getattr(self.backend, "scene", None)
        position, yaw = self.backend.poses()
        if scene is None:
            return tuple(np.transpose(im, (1, 2, 0)).copy() for im in self.core.image)
        scene_of = getattr(self.backend, "scene_of", lambda i: scene)
        return tuple(
            top_down_view(
                scene_of(i),
                self.config.motion,
                self.config.camera,
                position[i : i + 1],
                float(yaw[i]),
            )  # fmt: skip
            for i in range(self.num_envs)
        )

    def close_extras(self, **kwargs: Any) -> None:
        self.backend.close()
