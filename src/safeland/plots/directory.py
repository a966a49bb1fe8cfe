"""Draw every figure of an evaluation or comparison directory."""

from __future__ import annotations

from pathlib import Path

from safeland.evaluation.compare import COMPARISON_STEM
from safeland.evaluation.results import read_comparison, read_result, read_summary
from safeland.plots.figures import (
    episode_video,
    reward_per_step_figure,
    reward_surface_figure,
    success_bars_figure,
)

__all__ = ["FIGURE_FILES", "plot_directory"]

FIGURE_FILES = {
    "reward_surface": "reward_surface.png",
    "reward_per_step": "reward_per_step.png",
    "success": "success.png",
    "video": "episode.gif",
}
"""File names of the figures in ``DIR/figures/``."""


def _plot_evaluation(directory: Path, episode: int | None, video: bool) -> list[Path]:
    result = read_result(directory)
    k = 0 if episode is None else episode
    result.trajectory(k)  # validates the episode index
    fig_dir = directory / "figures"
    paths = [
        reward_surface_figure(result, k, fig_dir / FIGURE_FILES["reward_surface"]),
        reward_per_step_figure(result, fig_dir / FIGURE_FILES["reward_per_step"]),
        success_bars_figure([read_summary(directory)], fig_dir / FIGURE_FILES["success"]),
    ]
    if video and result.backend == "builtin":
        paths.append(episode_video(result, k, fig_dir / FIGURE_FILES["video"]))
    return paths


def plot_directory(
    directory: str | Path, episode: int | None = None, video: bool = True
) -> list[Path]:
    """Figures of an evaluation directory into ``DIR/figures/``; for a comparison directory
    also the success bars of all agents into ``DIR/figures/success.png``. Returns the paths.

    ``episode`` picks the episode of the reward-surface figure and the video (default 0).
    Episodes flown in an engine get no video: only builtin scenes can be re-rendered.
    """
    directory = Path(directory)
    table = directory / f"{COMPARISON_STEM}.json"
    if table.is_file():
        summaries = read_comparison(table)
        paths = [success_bars_figure(summaries, directory / "figures" / FIGURE_FILES["success"])]
        for sub in sorted(p for p in directory.iterdir() if (p / "summary.json").is_file()):
            paths += _plot_evaluation(sub, episode, video)
        return paths
    return _plot_evaluation(directory, episode, video)
