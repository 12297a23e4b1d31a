"""Matplotlib figures (layer 6).

Built on :class:`matplotlib.figure.Figure` directly (no pyplot state, no GUI
backend needed), so figures render the same on a headless machine.  Two
modules, re-exported here: :mod:`~mpsensor.plotting.workspace` (the workspace,
a placement, a cell decomposition) and :mod:`~mpsensor.plotting.game` (the
detection-pursuit game: snapshots, the six figures of a game, the GIF).  The
figures of a sweep report live beside the sweep, in :mod:`mpsensor.sweep.figures`.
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
