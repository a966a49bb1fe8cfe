"""Figures from evaluation directories (``safeland plot DIR``); requires the ``plots`` extra."""

from safeland.plots.directory import FIGURE_FILES, plot_directory
from safeland.plots.figures import (
    episode_video,
    reward_per_step_figure,
    reward_surface_figure,
    success_bars_figure,
)

__all__ = [
    "FIGURE_FILES",
    "episode_video",
    "plot_directory",
    "reward_per_step_figure",
    "reward_surface_figure",
    "success_bars_figure",
]
