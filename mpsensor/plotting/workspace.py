"""The workspace, a placement and a cell decomposition as figures (Figs. 3.3, 3.4)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from matplotlib.patches import Polygon as MplPolygon

from mpsensor.decomposition import CellDecomposition
from mpsensor.io.files import atomic_path
from mpsensor.scenario import Platform, Workspace

__all__ = ["decomposition_figure", "placement_figure", "plot_placement", "plot_workspace"]


def plot_workspace(ax: Axes, workspace: Workspace) -> None:
    """Draw the square S and its obstacles on ``ax`` (equal aspect, metres)."""
    side = workspace.side
    ax.plot([0, side, side, 0, 0], [0, 0, side, side, 0], color="black", lw=1.2)
    for obs in workspace.obstacles:
        ax.add_patch(MplPolygon(obs.array, closed=True, fc="0.35", ec="black", lw=0.8))
    pad = 0.05 * side
    ax.set_xlim(-pad, side + pad)
    ax.set_ylim(-pad, side + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def plot_placement(
    ax: Axes,
    workspace: Workspace,
    positions: np.ndarray,
    radii: Sequence[float] | np.ndarray,
    *,
    platforms: Sequence[Platform | None] | None = None,
    title: str | None = None,
    labels: bool = True,
) -> None:
    """Draw sensors (centres, sensing disks, platforms) in the workspace.

    Parameters
    ----------
    ax : matplotlib Axes
    workspace : Workspace
    positions : array_like, shape (N, 2)
    radii : array_like, shape (N,)
    platforms : sequence of Platform or None, optional
        Footprints drawn at heading 0.
    title : str, optional
    labels : bool
        Number the sensors 1..N.
    """
    plot_workspace(ax, workspace)
    pos = np.asarray(positions, dtype=float)
    radii = np.broadcast_to(np.asarray(radii, dtype=float), (len(pos),))
    for i, (p, r) in enumerate(zip(pos, radii, strict=True)):
        ax.add_patch(Circle(p, r, fc=(0.2, 0.45, 0.85, 0.18), ec=(0.1, 0.3, 0.7), lw=0.8))
        plat = platforms[i] if platforms is not None else None
        if plat is not None:
            ax.add_patch(MplPolygon(plat.placed(p, 0.0), closed=True, fc="tab:orange", lw=0))
        if labels:
            ax.annotate(str(i + 1), p, textcoords="offset points", xytext=(3, 3), fontsize=7)
    ax.plot(pos[:, 0], pos[:, 1], "k.", ms=3)
    if title:
        ax.set_title(title, fontsize=9)


def placement_figure(
    workspace: Workspace,
    placements: Mapping[str, np.ndarray],
    radii: Sequence[float] | np.ndarray,
    *,
    platforms: Sequence[Platform | None] | None = None,
    path: str | Path | None = None,
) -> Figure:
    """One panel per placement (title: its key), saved to ``path`` if given."""
    n = len(placements)
    cols = min(n, 3)
    rows = -(-n // cols)
    fig = Figure(figsize=(4.0 * cols, 4.0 * rows), layout="compressed")
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    for ax, (name, pos) in zip(axes, placements.items(), strict=False):
        plot_placement(ax, workspace, pos, radii, platforms=platforms, title=name)
    for ax in axes[n:]:
        ax.set_visible(False)
    if path is not None:
        with atomic_path(path) as tmp:  # never through a planted symlink
            fig.savefig(tmp, dpi=120, format=Path(path).suffix[1:].lower() or None)
    return fig


def decomposition_figure(
    dec: CellDecomposition,
    workspace: Workspace,
    *,
    path: str | Path | None = None,
    number_cells: bool = True,
) -> Figure:
    """Figs. 3.3 and 3.4: the cells (dashed) with C-obstacles (dark) and
    C-targets (light), and the connectivity graph (observation nodes grey)."""
    fig = Figure(figsize=(11.0, 5.2), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    for ax in (ax1, ax2):
        plot_workspace(ax, workspace)
    for ct in dec.c_targets:
        if ct is not None:
            for part in getattr(ct, "geoms", [ct]):
                ax1.add_patch(
                    MplPolygon(np.asarray(part.exterior.coords), fc="0.85", ec="0.6", lw=0.6)
                )
    for co in dec.c_obstacles:
        ax1.add_patch(MplPolygon(np.asarray(co.exterior.coords), fc="0.45", ec="black", lw=0.6))
    g = dec.graph
    for i, d in g.nodes(data=True):
        xy = np.asarray(d["polygon"].exterior.coords)
        ax1.plot(xy[:, 0], xy[:, 1], ls="--", lw=0.5, color="tab:blue")
        if number_cells:
            ax1.annotate(str(i), d["centroid"], fontsize=5, ha="center", va="center")
    ax1.set_title("cells, C-obstacles (dark), C-targets (light)", fontsize=9)
    cent = dec.centroids
    for u, v in g.edges():
        ax2.plot(*np.array([cent[u], cent[v]]).T, color="0.5", lw=0.6)
    kinds = np.array([g.nodes[i]["kind"] == "observation" for i in range(len(g))])
    ax2.scatter(*cent[~kinds].T, s=18, facecolor="white", edgecolor="black", lw=0.6, zorder=3)
    ax2.scatter(*cent[kinds].T, s=18, facecolor="0.55", edgecolor="black", lw=0.6, zorder=3)
    ax2.set_title(
        f"connectivity graph: {g.number_of_nodes()} nodes, {g.number_of_edges()} arcs "
        f"(observation grey)",
        fontsize=9,
    )
    if path is not None:
        with atomic_path(path) as tmp:  # never through a planted symlink
            fig.savefig(tmp, dpi=130, format=Path(path).suffix[1:].lower() or None)
    return fig
