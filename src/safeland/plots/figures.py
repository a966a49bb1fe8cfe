"""The thesis's figures, drawn from evaluation result files only (never re-running episodes).

matplotlib through its object API (``matplotlib.figure.Figure`` on the Agg canvas), so it
runs headless; requires the ``plots`` extra (matplotlib, imageio, pillow).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from safeland.config import MotionConfig, RewardConfig
from safeland.evaluation.runner import EvaluationResult
from safeland.sim.rewards import fov_reward, height_penalty
from safeland.sim.scene import Scene

__all__ = [
    "draw_reward_per_step",
    "draw_reward_surface",
    "draw_success_bars",
    "reward_points",
    "reward_surface",
    "reward_surface_figure",
    "reward_per_step_figure",
    "success_bars_figure",
    "episode_frames",
    "episode_video",
    "episode_scene",
    "floor_colours",
]


def _figure(**kwargs: Any):
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:
        raise ImportError("figures need matplotlib: pip install 'safeland[plots]'") from exc
    return Figure(**kwargs)


def reward_surface(reward: RewardConfig, l: np.ndarray, h: np.ndarray) -> np.ndarray:  # noqa: E741 - the thesis's symbol
    """The per-step reward over (l, h) of thesis eq. 4.4 without the terminal and step terms:
    c_fov R_FOV(l) - c_height tanh(h) (eqs. 4.1, 4.2), broadcast over ``l`` and ``h``."""
    return reward.c_fov * fov_reward(l) - reward.c_height * height_penalty(h)


def episode_scene(result: EvaluationResult, episode: int) -> Scene | None:
    """The scene episode ``episode`` flew over, rebuilt from the name its record holds, or
    None for an episode flown in an engine (its ground is no safeland scene)."""
    if result.backend != "builtin":
        return None
    from safeland.sim.scenes.make import make_scene

    return make_scene(result.config.scene, name=str(result.episodes["scene"][episode]))


def floor_colours(scene: Scene, motion: MotionConfig, cells: int = 60):
    """Grid ``(x, y)`` corners ``(cells + 1, cells + 1)`` each over the walls and the scene's
    texture at the ``(cells, cells, 3)`` cell centres in [0, 1], for a 3D floor."""
    xs = np.linspace(motion.x_range[0], motion.x_range[1], cells + 1)
    ys = np.linspace(motion.y_range[0], motion.y_range[1], cells + 1)
    xc, yc = 0.5 * (xs[:-1] + xs[1:]), 0.5 * (ys[:-1] + ys[1:])
    row, col = scene.world_to_texel(xc[None, :], yc[:, None])
    r = np.clip(np.floor(row).astype(int), 0, scene.texture.shape[0] - 1)
    c = np.clip(np.floor(col).astype(int), 0, scene.texture.shape[1] - 1)
    colours = scene.texture[r, c] / 255.0
    gx, gy = np.meshgrid(xs, ys)
    return gx, gy, colours


def reward_points(result: EvaluationResult, episode: int) -> tuple[np.ndarray, ...]:
    """The episode's rewards on the reward surface: ``(l, h, reward_fov + reward_height)``
    after each step, h = z / height_scale (the part of the reward that is a function of
    (l, h), eqs. 4.1, 4.2)."""
    traj = result.trajectory(episode)
    h = traj["z"] / result.config.reward.height_scale
    return traj["landable_fraction"], h, traj["reward_fov"] + traj["reward_height"]


def reward_surface_figure(result: EvaluationResult, episode: int, path: str | Path) -> Path:
    """:func:`draw_reward_surface` saved to ``path``."""
    return _save(draw_reward_surface(result, episode), path)


def _z_top(cfg, track: np.ndarray) -> float:
    """Top of the plotted altitude range: the ceiling, or without one (``inf``) the higher of
    the reset area's top and the episode's highest point."""
    if cfg.motion.ceiling is not None:
        return float(cfg.motion.ceiling)
    return float(max(cfg.motion.z_range[1], np.max(track[:, 2])))


def draw_reward_surface(result: EvaluationResult, episode: int):
    """Reward surface over (l, h) with the episode's rewards as red points, beside the
    episode's 3D trajectory above the floor of the scene it flew over (thesis figs 5.1, 5.3,
    5.5, 5.7); an engine episode's trajectory has no floor, and the panel says so.

    The red points sit at the episode's (l, h) after each step, at height reward_fov +
    reward_height (the part of the reward that is a function of (l, h)).
    """
    cfg, rw = result.config, result.config.reward
    traj = result.trajectory(episode)
    fig = _figure(figsize=(13, 5.5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    track = result.path(episode)
    z_top = _z_top(cfg, track)
    h_max = z_top / rw.height_scale
    lg, hg = np.meshgrid(np.linspace(0, 1, 41), np.linspace(0, h_max, 41))
    ax.plot_surface(lg, hg, reward_surface(rw, lg, hg), cmap="viridis", alpha=0.6, linewidth=0)
    ax.scatter(
        *reward_points(result, episode),
        color="red",
        s=8,
        depthshade=False,
        label="episode rewards",
    )
    ax.set_xlabel("landable fraction l")
    ax.set_ylabel(f"h = z / {rw.height_scale:g} m")
    ax.set_zlabel("reward")
    ax.set_title(f"reward surface ({rw.name})")
    ax.legend(loc="upper left")
    ax3 = fig.add_subplot(1, 2, 2, projection="3d", computed_zorder=False)
    scene = episode_scene(result, episode)
    if scene is not None:
        gx, gy, colours = floor_colours(scene, cfg.motion)
        ax3.plot_surface(gx, gy, np.zeros_like(gx), facecolors=colours, shade=False, linewidth=0)
    else:
        ax3.text2D(0.02, 0.02, f"{result.backend} run: its ground is not drawn",
                   transform=ax3.transAxes)  # fmt: skip
    ax3.plot(track[:, 0], track[:, 1], track[:, 2], color="blue", linewidth=1.5, zorder=3)
    ax3.scatter(*track[0], color="blue", s=20, label="start", zorder=4)
    outcome = result.episodes["outcome"][episode]
    ax3.scatter(*track[-1], color="black", marker="x", s=40, label=outcome, zorder=4)
    ax3.set_xlim(*cfg.motion.x_range)
    ax3.set_ylim(*cfg.motion.y_range)
    ax3.set_zlim(0, z_top)
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.set_title(f"{result.agent}, episode {episode}: {outcome} after {len(traj['z'])} steps")
    ax3.legend(loc="upper left")
    return fig


def reward_per_step_figure(
    result: EvaluationResult, path: str | Path, episodes: Sequence[int] | None = None
) -> Path:
    """:func:`draw_reward_per_step` saved to ``path``."""
    return _save(draw_reward_per_step(result, episodes), path)


def draw_reward_per_step(result: EvaluationResult, episodes: Sequence[int] | None = None):
    """Reward per step of ten episodes (thesis figs 5.2, 5.4, 5.6, 5.8); one line each."""
    episodes = list(range(min(10, result.num_episodes))) if episodes is None else list(episodes)
    fig = _figure(figsize=(8, 4.5))
    ax = fig.add_subplot(1, 1, 1)
    for k in episodes:
        r = result.trajectory(k)["reward"]
        outcome = result.episodes["outcome"][k]
        ax.plot(np.arange(1, len(r) + 1), r, linewidth=1, label=f"{k}: {outcome}")
    ax.set_xlabel("step")
    ax.set_ylabel("reward")
    ax.set_title(f"reward per step, {result.agent} ({result.config.reward.name})")
    ax.legend(fontsize=7, ncol=2)
    return fig


def success_bars_figure(summaries: Sequence[dict[str, Any]], path: str | Path) -> Path:
    """:func:`draw_success_bars` saved to ``path``."""
    return _save(draw_success_bars(summaries), path)


def draw_success_bars(summaries: Sequence[dict[str, Any]]):
    """Successful landings out of N per agent, with Wilson 95 % intervals as error bars
    (thesis fig 5.10, which had none)."""
    names = [s["agent"] for s in summaries]
    k = np.array([s["successes"] for s in summaries], dtype=float)
    n = np.array([s["episodes"] for s in summaries], dtype=float)
    lo = np.array([s["ci95"][0] for s in summaries]) * n
    hi = np.array([s["ci95"][1] for s in summaries]) * n
    fig = _figure(figsize=(1.6 * len(names) + 3, 4.5))
    ax = fig.add_subplot(1, 1, 1)
    x = np.arange(len(names))
    ax.bar(x, k, color="tab:green", yerr=np.stack([k - lo, hi - k]), capsize=6)
    for xi, ki, ni, top in zip(x, k, n, hi, strict=True):
        ax.text(xi, top, f"{int(ki)}/{int(ni)}", ha="center", va="bottom")
    ax.set_xticks(x, names)
    ax.set_ylim(0, float(n.max()) * 1.12)
    ax.set_ylabel("successful landings")
    ax.set_title("successful landings, 95 % Wilson intervals")
    return fig


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return path


def episode_frames(result: EvaluationResult, episode: int, size: int = 256) -> list[np.ndarray]:
    """Frames of an episode, camera view beside the top-down view, re-rendered from the
    recorded poses by the built-in camera over the episode's scene (one frame for the start
    and one per step). An engine episode cannot be re-rendered: ValueError."""
    from safeland.envs.render import top_down_view
    from safeland.sim.camera import render

    cfg = result.config
    scene = episode_scene(result, episode)
    if scene is None:
        raise ValueError(
            f"episode {episode} was flown in the {result.backend!r} backend: only builtin "
            "episodes can be re-rendered"
        )
    track = result.path(episode)
    t = result.trajectory(episode)
    yaw = np.concatenate([[result.episodes["start_yaw"][episode]], t["yaw"]])
    images, _ = render(scene, track, yaw, cfg.camera)
    k = max(1, size // cfg.camera.height)
    frames = []
    for i in range(len(track)):
        cam = np.repeat(np.repeat(np.transpose(images[i], (1, 2, 0)), k, axis=0), k, axis=1)
        top = top_down_view(scene, cfg.motion, cfg.camera, track[: i + 1], float(yaw[i]), size)
        pad = np.zeros((size, size, 3), dtype=np.uint8)
        pad[: cam.shape[0], : cam.shape[1]] = cam[:size, :size]
        frames.append(np.concatenate([pad, top], axis=1))
    return frames


def episode_video(
    result: EvaluationResult, episode: int, path: str | Path, fps: float = 10.0
) -> Path:
    """An episode as a GIF (or MP4 with the imageio-ffmpeg plugin, by the path's suffix)."""
    try:
        import imageio.v2 as imageio
    except ImportError as exc:
        raise ImportError("episode videos need imageio: pip install 'safeland[plots]'") from exc
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    frames = episode_frames(result, episode)
    if path.suffix.lower() == ".gif":
        imageio.mimsave(path, frames, duration=1000.0 / fps, loop=0)
    else:
        imageio.mimsave(path, frames, fps=fps)
    return path
