"""The environment's ``rgb_array`` image of a game (``render_mode="rgb_array"``)."""

from __future__ import annotations

import math

import numpy as np

from mpsensor.scenario import Scenario
from mpsensor.sim.records import SensorMode
from mpsensor.sim.state import GameState

__all__ = ["render_game"]


def render_game(sc: Scenario, g: GameState, trail: np.ndarray, pixels: int) -> np.ndarray:
    """An image of the game now: the workspace, the footprints coloured by mode,
    the paths so far, the track estimates and, as crosses, the true targets.

    Parameters
    ----------
    sc : Scenario
        The scenario (workspace, footprints, name).
    g : GameState
        The game now.
    trail : ndarray, shape (K, N, 2)
        The sensors' positions at the environment's steps so far, m.
    pixels : int
        The image's side, pixels.

    Returns
    -------
    ndarray of uint8, shape (pixels, pixels, 3)
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from mpsensor.plotting import MODE_COLOURS, TARGET_COLOURS, plot_workspace

    dpi = 100
    fig = Figure(figsize=(pixels / dpi,) * 2, dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.02, 0.02, 0.96, 0.9))
    plot_workspace(ax, sc.workspace)
    for i, s in enumerate(g.sensors):
        mode = "pursuit" if s.mode is SensorMode.PURSUIT else "detection"
        face, edge = MODE_COLOURS[mode]
        x, y, th = s.state
        ax.add_patch(sc.sensors[i].footprint.patch((x, y), fc=face, ec=edge, lw=1))
        ax.plot(trail[:, i, 0], trail[:, i, 1], color=edge, lw=0.8)
        r = 0.03 * sc.side
        ax.plot([x, x + r * math.cos(th)], [y, y + r * math.sin(th)], color="k", lw=1.5)
        ax.text(x, y, str(i + 1), fontsize=7, ha="center", va="center")
    for _, rec in sorted(g.live_tracks.items()):
        est = rec.track.estimate
        if est is None:
            continue
        p = est.position_at(g.time)
        v = est.velocity
        ax.plot(*p, "o", ms=4, color="0.2")
        ax.plot([p[0], p[0] + 2 * v[0]], [p[1], p[1] + 2 * v[1]], color="0.2", lw=1)
    for j in range(len(g.targets)):
        if g.in_game(j, g.time):
            q = g.target_position(j)
            ax.plot(*q, "x", ms=7, mew=2, color=TARGET_COLOURS[j % len(TARGET_COLOURS)])
    ax.set_xlim(0, sc.side)
    ax.set_ylim(0, sc.side)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_xlabel("")
    ax.set_ylabel("")
    ax.set_title(f"{sc.name or 'game'}  t = {g.time:.2f} s", fontsize=9)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()
