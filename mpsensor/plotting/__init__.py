"""Matplotlib figures (layer 6), on :class:`matplotlib.figure.Figure` directly
(no pyplot state, no GUI backend): the workspace, a placement, a cell
decomposition (:mod:`~mpsensor.plotting.workspace`) and the game
(:mod:`~mpsensor.plotting.game`).  A sweep's figures: :mod:`mpsensor.sweep.figures`.
"""

from __future__ import annotations

from mpsensor.plotting.game import (
    GAME_FIGURES,
    MODE_COLOURS,
    PATH_COLOURS,
    PATH_LABELS,
    TARGET_COLOURS,
    animate_game,
    game_figures,
    game_legend_handles,
    game_snapshot,
)
from mpsensor.plotting.workspace import (
    decomposition_figure,
    placement_figure,
    plot_placement,
    plot_workspace,
)

__all__ = [
    "GAME_FIGURES",
    "MODE_COLOURS",
    "PATH_COLOURS",
    "PATH_LABELS",
    "TARGET_COLOURS",
    "animate_game",
    "decomposition_figure",
    "game_figures",
    "game_legend_handles",
    "game_snapshot",
    "placement_figure",
    "plot_placement",
    "plot_workspace",
]
