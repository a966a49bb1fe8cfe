"""``LandingEnv``: the thesis's landing task as a single Gymnasium environment."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from safeland.config import EnvConfig
from safeland.envs.core import VERTICAL_SPEED_BOUND, build_core, check_render_mode
from safeland.envs.render import render_frames
from safeland.sim.dynamics import ACTION_DIM
from safeland.sim.motion import NUM_ACTIONS

__all__ = ["LandingEnv", "observation_space", "action_space"]


def observation_space(config: EnvConfig, observe_safe_mask: bool = False) -> spaces.Dict:
    """``Dict(image=Box(uint8, (3, H, W)), altitude=Box(float32, (1,)))`` of one MAV, plus
    ``geofence=Box(float32, (4,))`` with ``config.task.observe_geofence``,
    ``vertical_speed=Box(float32, (1,))`` with ``config.task.observe_vertical_speed`` and
    ``safe_mask=Box(float32, (H, W))`` with ``observe_safe_mask``."""
    cam = config.camera
    entries = {
        # Channel-first RGB so SB3 recognises an image.
        "image": spaces.Box(0, 255, (3, cam.height, cam.width), dtype=np.uint8),
        # Altitude above the floor in metres, between the floor and the ceiling.
        "altitude": spaces.Box(0.0, config.motion.top, (1,), dtype=np.float32),
    }
    if config.task.observe_geofence:
        # x, y normalised to the flight area's walls, then cos(yaw), sin(yaw): all in [-1, 1].
        entries["geofence"] = spaces.Box(-1.0, 1.0, (4,), dtype=np.float32)
    if config.task.observe_vertical_speed:
        # Vertical speed in m/s, up positive, clipped to twice the set-point limit.
        bound = VERTICAL_SPEED_BOUND * config.dynamics.max_vertical_speed
        entries["vertical_speed"] = spaces.Box(-bound, bound, (1,), dtype=np.float32)
    if observe_safe_mask:
        # Ground-truth safe fraction of each pixel, in [0, 1] (privileged; baselines only).
        entries["safe_mask"] = spaces.Box(0.0, 1.0, (cam.height, cam.width), dtype=np.float32)
    return spaces.Dict(entries)


def action_space(config: EnvConfig | None = None) -> spaces.Discrete | spaces.Box:
    """``Discrete(27)``: the 3 x 3 x 3 lattice of moves (see :mod:`safeland.sim.motion`); in
    the continuous task (``config.motion.action_space``) ``Box(-1, 1, (4,), float32)``:
    body-frame vx, vy, vz set-points and a yaw rate, each a fraction of its limit
    (:mod:`safeland.sim.dynamics`)."""
    if config is not None and config.continuous:
        return spaces.Box(-1.0, 1.0, (ACTION_DIM,), dtype=np.float32)
    return spaces.Discrete(NUM_ACTIONS)


class LandingEnv(gym.Env):
    """Land a MAV with a downward camera on safe ground it is never told about.

    ## Description
    The task of "Reinforcement Learning for Implicit Landing Site Detection and Autonomous
    Landing of MAVs" (thesis ch. 3). A MAV hovers over a scene (by default the thesis's
    checkerboard: green cells safe, red unsafe, grey unsafe ground outside the board) inside
    invisible walls and a ceiling. It must touch down where more than 80 % of its camera image
    shows safe ground (l > 0.8), from camera images and its altitude alone.

    ## Action Space
    ``Discrete(27)``: action ``a`` moves by ``(a // 9 - 1, (a // 3) % 3 - 1, a % 3 - 1)``
    lattice steps of ``motion.step`` (0.2 m) along (x, y, z). In the default ``body`` frame
    x is image right and y image up; ``motion__action_frame="world"`` moves along world axes
    as the thesis's code does. 13 is stationary, 12 is straight down. No action turns.

    With ``action_space="continuous"`` (``motion.action_space``): ``Box(-1, 1, (4,),
    float32)``, set-points held for one 0.1 s control period: body-frame velocity (image
    right, image up) times 3 m/s, vertical velocity times 2 m/s and yaw rate times 90 deg/s,
    tracked by a first-order velocity loop with acceleration limits and linear drag, in wind
    when ``wind`` is on (:mod:`safeland.sim.dynamics`, :mod:`safeland.sim.wind`). The camera
    is gimbal-stabilised and keeps looking straight down.

    ## Observation Space
    ``Dict(image=Box(0, 255, (3, H, W), uint8), altitude=Box(0, ceiling, (1,), float32))``:
    the camera image (64 x 64, 90 degree FOV by default), channel-first, and z in metres.
    With ``task__observe_geofence=True`` also ``geofence=Box(-1, 1, (4,), float32)``: x and y
    normalised to the flight area's walls and the heading (cos yaw, sin yaw). In the
    continuous task, with ``task__observe_vertical_speed=True``, also
    ``vertical_speed=Box(-4, 4, (1,), float32)`` in m/s.

    ## Rewards
    Thesis eq. 4.4 / 5.5 with one of four named presets (default ``early-termination``):
    ``R = c_fov R_FOV(l) - c_height tanh(z / 30 m) + hasLanded + c_step R_Step(s)``, with l
    the safe fraction of the image, hasLanded +500 for a safe touchdown and -500 for an unsafe
    one, a collision, the time limit, or an early stop. Every term is in ``info``.

    ## Starting State
    x, y uniform in [-15, 15] m (the walls; a scene file may give its own), z uniform in
    [5, 25] m, yaw a uniform integer number of degrees, as the thesis's code draws them.
    ``reset(options={"pose": (x, y, z, yaw)})`` starts from a given pose instead. Over a
    scene set (``scene__name="urban:0-99"``) each reset first draws the episode's scene;
    ``options={"scene": "urban:7"}`` picks it.

    ## Episode Termination
    ``terminated`` on touchdown (z < 0.6 m: success if l > 0.8, else an unsafe landing), on a
    collision with a wall or the ceiling (ground beyond the walls cannot be reached and counts
    as unsafe in l), and, with early termination on, at the third
    stationary action. ``truncated`` at the 300-step time limit. In the continuous task a
    touchdown faster than 1 m/s down or 0.5 m/s sideways is a ``crash`` whatever the ground
    (precedence: collision, crash, touchdown, early stop, time limit).

    ## Arguments
    ``config`` (an :class:`~safeland.config.EnvConfig`), ``render_mode`` (``"rgb_array"``),
    and the keywords of :func:`~safeland.envs.core.build_core`: ``reward`` (preset name or
    :class:`~safeland.config.RewardConfig`), ``backend`` (``"builtin"``, another registered
    backend name, or a :class:`~safeland.backends.base.Backend`), ``scene`` (a
    :class:`~safeland.sim.scene.Scene` or a sequence of them to fly over), ``backend_kwargs``,
    ``observe_safe_mask`` (add the privileged ``safe_mask`` to the observation),
    ``action_space`` (``"lattice"`` or ``"continuous"``), and any
    ``section__field=value`` override, e.g. ``camera__width=32`` or
    ``task__early_termination=True``.

    ## Info
    ``reward_fov``, ``reward_height``, ``reward_step``, ``reward_landed``,
    ``landable_fraction``, ``position``, ``yaw``, ``steps``, ``outcome`` (``running``,
    ``success``, ``unsafe-landing``, ``collision``, ``timeout``, ``early-stop``, ``crash``),
    ``is_success``; in the continuous task also ``reward_touchdown``, ``reward_smoothness``,
    ``velocity`` and ``wind``.

    ## Version History
    * v0: first release; the continuous task (``safeland/*Continuous-v0``) added beside it.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self, config: EnvConfig | None = None, *, render_mode: str | None = None, **options: Any
    ):
        self.render_mode = check_render_mode(render_mode, self.metadata)
        self.core = build_core(1, config, **options)
        self.config, self.backend = self.core.config, self.core.backend
        self.observation_space = observation_space(self.config, self.core.observe_safe_mask)
        self.action_space = action_space(self.config)
        self._track: list[np.ndarray] = []

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        pose = (options or {}).get("pose")
        scene = (options or {}).get("scene")
        self.core.reset(
            np.array([0]), [self.np_random], poses=[pose],
            scenes=None if scene is None else [scene],
        )  # fmt: skip
        self._track = [self.backend.poses()[0][0].copy()]
        position, yaw = self.backend.poses()
        info = {
            "position": position[0].copy(),
            "yaw": float(yaw[0]),
            "landable_fraction": float(self.core.landable[0]),
            "scene": str(self.core.scene_name[0]),
        }
        return self.core.observation(0), info

    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict]:
        actions = self.core.check_actions(action)
        reward, terminated, truncated, info = self.core.step(actions)
        self._track.append(info["position"][0].copy())
        single = {k: (v[0].item() if v[0].ndim == 0 else v[0]) for k, v in info.items()}
        return (
            self.core.observation(0),
            float(reward[0]),
            bool(terminated[0]),
            bool(truncated[0]),
            single,
        )

    @property
    def safe_view(self) -> np.ndarray:
        """Ground-truth safe fraction of each pixel of the current view, ``(H, W)``."""
        return self.core.safe_view[0]

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        frames = render_frames(self.backend, self.config, self.core.image, [np.array(self._track)])
        return frames[0]

    def close(self) -> None:
        self.backend.close()
