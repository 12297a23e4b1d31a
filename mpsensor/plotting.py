"""Matplotlib figures (layer 6).

Built on :class:`matplotlib.figure.Figure` directly (no pyplot state, no GUI
backend needed), so figures render the same on a headless machine.  Every
figure of the package is here (placement, decomposition, game, sweep), a few
dozen lines each, which makes the module a little over 600 lines.
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from matplotlib.patches import Polygon as MplPolygon

from mpsensor.decomposition import CellDecomposition
from mpsensor.io import atomic_write_bytes
from mpsensor.scenario import Platform, Workspace
from mpsensor.sim.records import PathKind, PlannedPath

if TYPE_CHECKING:  # the sweep report's rows, for the annotations
    from mpsensor.sweep.results import CellRow, EscapeRow

__all__ = [
    "animate_game",
    "game_legend_handles",
    "decomposition_figure",
    "game_figures",
    "game_snapshot",
    "placement_figure",
    "plot_placement",
    "plot_workspace",
    "escapes_figure",
    "phase_ratios_figure",
    "sweep_figures",
    "t_f_vs_n_figure",
    "termination_rate_figure",
    "tf_over_tu_figure",
]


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
    fig = Figure(figsize=(4.0 * cols, 4.0 * rows), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    for ax, (name, pos) in zip(axes, placements.items(), strict=False):
        plot_placement(ax, workspace, pos, radii, platforms=platforms, title=name)
    for ax in axes[n:]:
        ax.set_visible(False)
    if path is not None:
        fig.savefig(path, dpi=120)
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
        fig.savefig(path, dpi=130)
    return fig


# --------------------------------------------------------------------------
# The detection-pursuit game (sec. 5, Figs. 5.2-5.7)
# --------------------------------------------------------------------------

#: Sensing-disk colours (face, edge) by sensor mode.
MODE_COLOURS: dict[str, tuple[tuple[float, ...], tuple[float, ...]]] = {
    "detection": ((0.2, 0.45, 0.85, 0.18), (0.1, 0.3, 0.7, 1.0)),
    "pursuit": ((0.9, 0.15, 0.15, 0.22), (0.75, 0.05, 0.05, 1.0)),
}

#: Target colours (cycled); no blue or red, which are the sensors' modes.
TARGET_COLOURS = ("tab:green", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")

#: Line colour of a planned path by its :class:`~mpsensor.sim.PathKind`.
PATH_COLOURS: dict[PathKind, str] = {
    PathKind.DEPLOY: "tab:orange",
    PathKind.UPDATE: "teal",
    PathKind.PURSUE: "crimson",
    PathKind.REPLAN: "crimson",
}

#: Legend text of a planned path by its kind (the goal is marked with a +).
PATH_LABELS: dict[PathKind, str] = {
    PathKind.DEPLOY: "deployment path, goal +",
    PathKind.UPDATE: "coverage update path, goal +",
    PathKind.PURSUE: "pursuit path, interception +",
    PathKind.REPLAN: "pursuit path, interception +",
}

#: The snapshots of :func:`game_figures`: file stem, event kind (None: t = 0 or
#: the end) and what the figure shows (Figs. 5.2-5.7).
GAME_FIGURES: tuple[tuple[str, str | None, str], ...] = (
    ("game_1_placement", None, "initial placement"),
    ("game_2_first_detection", "detect", "first detection"),
    ("game_3_first_deploy", "deploy", "first hypothesized track and deployment"),
    ("game_4_first_pursuit", "pursue", "first pursuit"),
    ("game_5_first_capture", "capture", "first capture"),
    ("game_6_final", None, "final arrangement"),
)


def _target_colour(j: int) -> str:
    return TARGET_COLOURS[j % len(TARGET_COLOURS)]


def _time_index(times: np.ndarray, t: float) -> int:
    """Index of the last stored state at or before ``t`` (0 if ``t`` is earlier)."""
    if len(times) == 0:
        raise ValueError("result: has no stored states (times is empty)")
    tol = 1e-9 * max(1.0, abs(float(t)))
    i = int(np.searchsorted(times, float(t) + tol, side="right")) - 1
    return min(max(i, 0), len(times) - 1)


def _events_until(result, t: float, kinds: str | tuple[str, ...]) -> list:
    kinds = (kinds,) if isinstance(kinds, str) else kinds
    tol = 1e-9 * max(1.0, abs(float(t)))
    return [e for e in result.events if e.kind in kinds and e.time <= t + tol]


def _active_paths(result, t: float) -> list[PlannedPath]:
    """The planned paths being followed at ``t`` (:meth:`PlannedPath.active`:
    from their ``time`` until their ``end_time``), by sensor."""
    tol = 1e-9 * max(1.0, abs(float(t)))
    active = [p for p in result.paths if p.active(t, tol) and len(p.waypoints)]
    return sorted(active, key=lambda p: p.sensor)


_LABEL_BOX = {"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.75}


def game_snapshot(ax: Axes, result, t: float) -> None:
    """Draw the state of a detection-pursuit game at time ``t`` (Figs. 5.2-5.7).

    Uses the last stored state at or before ``t``.  Sensors and targets are
    numbered from 1, like the paper.  Drawn, with the ``gid`` of the artists
    in brackets (for tests and for restyling):

    - the workspace and its obstacles (:func:`plot_workspace`);
    - every sensor: its sensing disk (``"sensor_disk"``; blue in detection
      mode, red in pursuit mode), its platform at its heading
      (``"platform"``), its number inside the top of its disk, away from
      the centre where captures happen (``"sensor_label"``), and its path
      so far (``"sensor_trail"``);
    - every target in the game: its true track so far (``"target_track"``)
      and its current position (``"target"``), in the target's colour;
    - the detections so far at their event positions (``"detections"``, one
      line of markers per target, in its colour) and false alarms
      (``"false_alarms"``);
    - hypothesized tracks: the dashed chord of each target's latest track
      estimate made at or before ``t`` (``"hypothesized_track"``);
    - the planned paths being followed at ``t`` and their goals, ``+``
      (``"path"``: the :class:`~mpsensor.sim.PlannedPath` records active at
      ``t``, coloured by :data:`PATH_COLOURS`);
    - captured targets, a star at the target's position at its capture
      (``"capture"``) with a boxed label set off from it (``"capture_label"``).

    Parameters
    ----------
    ax : matplotlib Axes
    result : mpsensor.sim.SimulationResult
        Or any object with the same fields.
    t : float
        Time, seconds.
    """
    sc = result.scenario
    ws = sc.workspace
    side = ws.side
    times = np.asarray(result.times, dtype=float)
    idx = _time_index(times, t)
    states = np.asarray(result.sensor_states, dtype=float)
    pose = states[idx]
    modes = result.sensor_modes[idx]
    radii = np.asarray(sc.radii, dtype=float)

    # Workspace, disks (coloured by mode), platforms, trails and labels.
    plot_workspace(ax, ws)
    for i, s in enumerate(sc.sensors):
        face, edge = MODE_COLOURS.get(str(modes[i]), MODE_COLOURS["detection"])
        ax.add_patch(
            Circle(pose[i, :2], radii[i], fc=face, ec=edge, lw=0.8, gid="sensor_disk", zorder=1)
        )
        ax.plot(*states[: idx + 1, i, :2].T, color="0.35", lw=0.7, alpha=0.8, gid="sensor_trail")
        if s.platform is not None:
            xy = s.platform.placed(pose[i, :2], pose[i, 2])
            ax.add_patch(
                MplPolygon(
                    xy, closed=True, fc="tab:orange", ec=edge, lw=0.5, gid="platform", zorder=3
                )
            )
        else:
            ax.plot(*pose[i, :2], "s", color="tab:orange", ms=4, gid="platform", zorder=3)
        ax.text(
            pose[i, 0],
            pose[i, 1] + 0.72 * radii[i],
            str(i + 1),
            ha="center",
            va="center",
            fontsize=7,
            fontweight="bold",
            color=edge,
            bbox=_LABEL_BOX,
            gid="sensor_label",
            zorder=6,
        )

    # True targets so far.
    tpos = np.asarray(result.target_positions, dtype=float)
    for j in range(tpos.shape[1]):
        colour = _target_colour(j)
        ax.plot(*tpos[: idx + 1, j].T, color=colour, lw=1.0, gid="target_track")
        here = tpos[idx, j]
        if np.all(np.isfinite(here)):
            ax.plot(*here, "o", color=colour, ms=5, mec="black", mew=0.5, gid="target", zorder=4)

    # Hypothesized tracks (latest estimate so far; none after a restart).
    tol = 1e-9 * max(1.0, abs(float(t)))
    for j, history in sorted(result.tracks.items()):
        made = [est for (when, est) in history if when <= t + tol]
        if not made or made[-1] is None:
            continue
        chord = made[-1].chord(side)
        if chord is not None:
            colour = _target_colour(int(j)) if isinstance(j, int | np.integer) else "0.3"
            ax.plot(*chord.T, ls="--", lw=1.0, color=colour, gid="hypothesized_track")

    # Detections and false alarms so far.
    by_target: dict[object, list[tuple[float, float]]] = {}
    for e in _events_until(result, t, "detect"):
        if e.position is not None:
            by_target.setdefault(e.target, []).append(tuple(e.position))
    for j, pts in by_target.items():
        colour = _target_colour(int(j)) if isinstance(j, int | np.integer) else "0.3"
        arr = np.asarray(pts, dtype=float)
        ax.plot(
            *arr.T,
            ls="none",
            marker="D",
            ms=4,
            mfc=colour,
            mec="black",
            mew=0.5,
            gid="detections",
            zorder=4,
        )
    alarms = [e.position for e in _events_until(result, t, "false_alarm") if e.position is not None]
    if alarms:
        arr = np.asarray(alarms, dtype=float)
        ax.plot(*arr.T, ls="none", marker="x", ms=5, color="0.2", gid="false_alarms")

    # Paths being followed, with their goals.
    for path in _active_paths(result, t):
        colour = PATH_COLOURS.get(path.kind, "0.5")
        ax.plot(*path.waypoints.T, ls=":", lw=1.4, color=colour, gid="path")
        ax.plot(*path.waypoints[-1], marker="+", ms=8, mew=1.5, color=colour, gid="path")

    # Captured targets: the star where the target was, the label set off in a box.
    for e in _events_until(result, t, "capture"):
        where = e.position
        if where is None and e.target is not None:
            seen = tpos[: idx + 1, e.target]
            seen = seen[np.all(np.isfinite(seen), axis=1)]
            where = seen[-1] if len(seen) else None
        if where is None:
            continue
        ax.plot(
            *where, marker="*", ms=13, mfc="gold", mec="black", mew=0.7, gid="capture", zorder=5
        )
        if e.target is not None:
            who = "" if e.sensor is None else f" by sensor {e.sensor + 1}"
            ax.annotate(
                f"target {e.target + 1} captured{who}",
                where,
                textcoords="offset points",
                xytext=(10, -10),  # the box's top-left corner clears the star
                ha="left",
                va="top",
                fontsize=7,
                bbox=_LABEL_BOX,
                arrowprops={"arrowstyle": "-", "lw": 0.5, "color": "0.3"},
                gid="capture_label",
                zorder=6,
            )


def game_legend_handles(result) -> list:
    """Legend entries of :func:`game_snapshot` for a result: the sensor modes,
    platform and path, one entry per target (its colour and number), the
    markers and every kind of planned path."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    det_face, det_edge = MODE_COLOURS["detection"]
    pur_face, pur_edge = MODE_COLOURS["pursuit"]
    handles = [
        Patch(fc=det_face, ec=det_edge, label="sensor disk (detection)"),
        Patch(fc=pur_face, ec=pur_edge, label="sensor disk (pursuit)"),
        Line2D(
            [],
            [],
            color="0.35",
            lw=0.7,
            marker="s",
            ms=5,
            mfc="tab:orange",
            mec="0.35",
            label="sensor (number), its path",
        ),
    ]
    for j in range(result.scenario.n_targets):
        handles.append(
            Line2D(
                [],
                [],
                color=_target_colour(j),
                marker="o",
                ms=4,
                mec="black",
                mew=0.5,
                label=f"target {j + 1}, its track",
            )
        )
    handles += [
        Line2D([], [], ls="none", marker="D", ms=4, mfc="0.6", mec="black", label="detection"),
        Line2D([], [], ls="--", color="0.3", label="hypothesized track"),
    ]
    seen = set()
    for kind in (PathKind.DEPLOY, PathKind.PURSUE, PathKind.UPDATE):
        label = PATH_LABELS[kind]
        if label in seen:
            continue
        seen.add(label)
        handles.append(
            Line2D([], [], ls=":", lw=1.4, color=PATH_COLOURS[kind], marker="+", label=label)
        )
    handles.append(
        Line2D([], [], ls="none", marker="*", ms=9, mfc="gold", mec="black", label="capture")
    )
    return handles


def _who(event) -> str:
    parts = []
    if event.sensor is not None:
        parts.append(f"sensor {event.sensor + 1}")
    if event.target is not None:
        parts.append(f"target {event.target + 1}")
    return f" ({', '.join(parts)})" if parts else ""


def _game_figure(result, t_state: float, title: str, *, legend: bool = True) -> Figure:
    fig = Figure(figsize=(5.8, 7.0), layout="constrained")
    ax = fig.subplots()
    game_snapshot(ax, result, t_state)
    # (a suptitle: an axes title is clipped with an "outside" legend and
    # an equal aspect under the constrained layout)
    fig.suptitle(title, fontsize=9)
    if legend:
        fig.legend(
            handles=game_legend_handles(result), loc="outside lower center", ncols=3, fontsize=7
        )
    return fig


def game_figures(result, out_dir: str | Path, *, dpi: int = 120) -> list[Path]:
    """Snapshots of a game in the style of Figs. 5.2-5.7, saved as PNGs.

    One figure per entry of :data:`GAME_FIGURES`: the initial placement
    (t = 0), the first detection, the first hypothesized track (the first
    ``deploy`` event), the first pursuit, the first capture and the final
    arrangement (the last stored state: after the rearrangement, when the
    game played on after its last capture).  Each is titled with its time
    and what it shows, and has the legend of :func:`game_legend_handles`.  A
    figure whose event never happened in the game is **skipped**: it is not
    written and not in the returned list.

    Parameters
    ----------
    result : mpsensor.sim.SimulationResult
    out_dir : str or Path
        Directory (created if missing).
    dpi : int
        Resolution of the PNGs.

    Returns
    -------
    list of Path
        The files written, in the order of :data:`GAME_FIGURES`.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    times = np.asarray(result.times, dtype=float)
    if len(times) == 0:
        raise ValueError("result: has no stored states (times is empty)")
    written = []
    for stem, kind, what in GAME_FIGURES:
        if kind is None and stem.endswith("placement"):
            t_state = float(times[0])
            title = f"t = {t_state:.2f} s: {what}"
        elif kind is None:
            t_state = float(times[-1])
            if result.terminated:
                end = float(result.end_time)
                title = f"t = {t_state:.2f} s: {what} (all targets captured at {end:.2f} s"
                title += ")" if t_state <= end + 1e-9 else "; network rearranged since)"
            else:
                title = f"t = {t_state:.2f} s: {what} (game NOT terminated at t_max)"
        else:
            first = next((e for e in result.events if e.kind == kind), None)
            if first is None:
                continue
            t = float(first.time)
            title = f"t = {t:.2f} s: {what}{_who(first)}"
            # Events happen inside a step; its end state shows their effect.
            i = int(np.searchsorted(times, t - 1e-9 * max(1.0, abs(t)), side="left"))
            t_state = float(times[min(i, len(times) - 1)])
        fig = _game_figure(result, t_state, title)
        path = out / f"{stem}.png"
        fig.savefig(path, dpi=dpi)
        written.append(path)
    return written


def animate_game(
    result,
    path: str | Path,
    *,
    fps: int = 10,
    stride: int | None = None,
    max_frames: int = 200,
    dpi: int = 80,
) -> Path:
    """A GIF of the whole game, with the legend of :func:`game_legend_handles`
    (matplotlib ``FuncAnimation`` + ``PillowWriter``).

    Parameters
    ----------
    result : mpsensor.sim.SimulationResult
    path : str or Path
        The GIF to write.
    fps : int
        Frames per second of the GIF (>= 1).
    stride : int, optional
        Use every ``stride``-th stored state (the last state is always
        included); default: the smallest stride giving at most
        ``max_frames`` frames.
    max_frames : int
        Bound on the number of frames when ``stride`` is not given.
    dpi : int
        Resolution (>= 10).

    Returns
    -------
    Path
        ``path``.
    """
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    times = np.asarray(result.times, dtype=float)
    n = len(times)
    if n == 0:
        raise ValueError("result: has no stored states (times is empty)")
    if isinstance(fps, bool) or not isinstance(fps, int | np.integer) or fps < 1:
        raise ValueError(f"fps: must be an integer >= 1, got {fps!r}")
    if isinstance(dpi, bool) or not isinstance(dpi, int | np.integer) or dpi < 10:
        raise ValueError(f"dpi: must be an integer >= 10, got {dpi!r}")
    if stride is None:
        stride = max(1, -(-n // max(1, max_frames)))
    if int(stride) < 1:
        raise ValueError(f"stride: must be >= 1, got {stride!r}")
    frames = list(range(0, n, int(stride)))
    if frames[-1] != n - 1:
        frames.append(n - 1)
    fig = Figure(figsize=(5.6, 6.8), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    fig.legend(handles=game_legend_handles(result), loc="outside lower center", ncols=3, fontsize=6)

    def draw(i: int):
        ax.clear()
        t = float(times[i])
        game_snapshot(ax, result, t)
        n_det = len(_events_until(result, t, "detect"))
        n_cap = len(_events_until(result, t, "capture"))
        ax.set_title(f"t = {t:.2f} s   detections {n_det}   captures {n_cap}", fontsize=9)
        return []

    anim = FuncAnimation(fig, draw, frames=frames, blit=False, cache_frame_data=False)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    anim.save(out, writer=PillowWriter(fps=int(fps)), dpi=int(dpi))
    return out


# --------------------------------------------------------------------------
# sweeps (the rows come from mpsensor.sweep.report)


def _families(cells: Sequence[CellRow]) -> dict[tuple, list[CellRow]]:
    """Cells per panel (L, r, k, layout); a panel's lines are (M, motion)."""
    out: dict[tuple, list[CellRow]] = {}
    for c in cells:
        out.setdefault((c.side, c.radius, c.k, c.layout), []).append(c)
    return out


def _panels(n: int, width: float = 4.2, height: float = 3.2) -> tuple[Figure, list[Axes]]:
    cols = min(3, max(1, n))
    rows = -(-n // cols)
    fig = Figure(figsize=(width * cols, height * rows + 0.4))
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel().tolist()
    for ax in axes[n:]:
        ax.set_visible(False)
    return fig, axes[:n]


def _lines(cells: Sequence[CellRow]) -> dict[tuple[int, str], list[CellRow]]:
    out: dict[tuple[int, str], list[CellRow]] = {}
    for c in sorted(cells, key=lambda c: (c.n_targets, c.target_motion, c.n_sensors)):
        out.setdefault((c.n_targets, c.target_motion), []).append(c)
    return out


def _n_min_lines(ax: Axes, cells: Sequence[CellRow]) -> None:
    c = cells[0]
    ax.axvline(c.n_min, color="0.3", lw=0.9, ls="--", label=f"N_min (4.1) = {c.n_min}")
    if c.n_min_exception != c.n_min:
        ax.axvline(
            c.n_min_exception, color="0.5", lw=0.9, ls=":", label=f"App. C: {c.n_min_exception}"
        )


def termination_rate_figure(cells: Sequence[CellRow]) -> Figure:
    """Termination rate against N with 95 % Wilson intervals and the N_min lines.

    One panel per (L, r, k, layout), one line per (M, target motion).

    Parameters
    ----------
    cells : sequence of mpsensor.sweep.results.CellRow
        :attr:`SweepReport.cells <mpsensor.sweep.results.SweepReport>`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fams = _families(cells)
    fig, axes = _panels(len(fams))
    for ax, ((side, radius, k, layout), cs) in zip(axes, sorted(fams.items()), strict=True):
        for (m, motion), line in _lines(cs).items():
            n = [c.n_sensors for c in line]
            rate = np.array([c.terminated.rate for c in line], dtype=float)
            lo = rate - np.array([c.terminated.low for c in line], dtype=float)
            hi = np.array([c.terminated.high for c in line], dtype=float) - rate
            ax.errorbar(
                n,
                rate,
                yerr=[lo, hi],
                marker="o",
                ms=3,
                capsize=2,
                ls="-" if motion == "reflect" else "--",
                label=f"M={m}, {motion}",
            )
        _n_min_lines(ax, cs)
        ax.set_ylim(-0.03, 1.03)
        ax.set_xlabel("N")
        ax.set_ylabel("termination rate")
        ax.set_title(f"L={side:g} r={radius:g} k={k} ({layout})", fontsize=9)
        ax.legend(fontsize=6)
    fig.suptitle("Games that end (every target captured), 95 % Wilson intervals", fontsize=10)
    fig.tight_layout()
    return fig


def t_f_vs_n_figure(cells: Sequence[CellRow]) -> Figure:
    """Median t_f (95 % distribution-free interval) and T_u against N.

    Parameters
    ----------
    cells : sequence of mpsensor.sweep.results.CellRow

    Returns
    -------
    matplotlib.figure.Figure
        One panel per (L, r, k, layout); per (M, motion) the median
        :math:`t_f` (a game that did not end counts as infinite; an
        unbounded interval end is drawn at the top of the panel, an
        infinite median as an open triangle there), the
        corrected :math:`T_u` (solid) and the printed one (dotted).
    """
    fams = _families(cells)
    fig, axes = _panels(len(fams))
    for ax, ((side, radius, k, layout), cs) in zip(axes, sorted(fams.items()), strict=True):
        top = 1.15 * max(max(c.t_u_corrected, c.t_u_printed) for c in cs)
        for i, ((m, motion), line) in enumerate(_lines(cs).items()):
            colour = f"C{i % 10}"
            n = np.array([c.n_sensors for c in line], dtype=float)

            def clip(x: float | None, top: float = top) -> float:
                return top if x is None or not np.isfinite(x) else min(float(x), top)

            med = np.array([clip(c.t_f.estimate) for c in line])
            lo = med - np.array([clip(c.t_f.low) if c.t_f.low else 0.0 for c in line])
            hi = np.array([clip(c.t_f.high) for c in line]) - med
            ended = np.array(
                [c.t_f.estimate is not None and np.isfinite(c.t_f.estimate) for c in line]
            )
            if (~ended).any():  # the median game never ended: a triangle at the top
                ax.plot(n[~ended], med[~ended], "^", color=colour, ms=5, mfc="none")
            ax.errorbar(
                n[ended],
                med[ended],
                yerr=[np.maximum(lo, 0)[ended], np.maximum(hi, 0)[ended]],
                marker="o",
                ms=3,
                capsize=2,
                color=colour,
                ls="none",
                label=f"t_f median, M={m} {motion}",
            )
            ax.plot(n, [c.t_u_corrected for c in line], color=colour, lw=1.0, label="T_u corr.")
            ax.plot(n, [c.t_u_printed for c in line], color=colour, lw=0.8, ls=":")
        _n_min_lines(ax, cs)
        ax.set_ylim(0.0, top * 1.02)
        ax.set_xlabel("N")
        ax.set_ylabel("time, s")
        ax.set_title(f"L={side:g} r={radius:g} k={k} ({layout})", fontsize=9)
        ax.legend(fontsize=5.5, ncol=2)
    fig.suptitle(
        "t_f (median, 95 % interval) and T_u (solid: corrected, dotted: printed)", fontsize=10
    )
    fig.tight_layout()
    return fig


def _boxes(ax: Axes, values: Mapping[int, Sequence[float]]) -> None:
    keep = [(x, list(v)) for x, v in sorted(values.items()) if len(v)]
    if keep:
        ax.boxplot([v for _, v in keep], tick_labels=[str(x) for x, _ in keep], showfliers=True)
    ax.axhline(1.0, color="red", lw=0.8, ls="--")


def tf_over_tu_figure(ratios: Mapping[str, Mapping[int, Sequence[float]]]) -> Figure:
    """Box plots of t_f / T_u per N - N_min, corrected and as printed.

    Parameters
    ----------
    ratios : mapping
        ``{"corrected": {N - N_min: ratios}, "printed": {...}}`` over the
        games that ended.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = Figure(figsize=(8.5, 3.8))
    axes = fig.subplots(1, 2, sharey=True)
    for ax, which in zip(axes, ("corrected", "printed"), strict=True):
        _boxes(ax, ratios.get(which, {}))
        ax.set_xlabel("N - N_min")
        ax.set_title(f"t_f / T_u ({which})")
    axes[0].set_ylabel("t_f / T_u (games that ended)")
    fig.tight_layout()
    return fig


def phase_ratios_figure(phases: Mapping[str, Mapping[int, Sequence[float]]]) -> Figure:
    """Box plots of each phase's time over its bound, per N - N_min.

    Parameters
    ----------
    phases : mapping
        ``{"detect" | "observe" | "capture": {N - N_min: ratios}}``: phase
        time / corrected bound of every target whose phase finished (drawn
        on a log scale; zero times, e.g. no observation phase with
        ``k = 2``, are left out).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = Figure(figsize=(12.0, 3.6))
    axes = fig.subplots(1, 3)
    titles = {
        "detect": "detection / dT_d",
        "observe": "observation / dT_o",
        "capture": "capture / dT_c",
    }
    for ax, name in zip(axes, ("detect", "observe", "capture"), strict=True):
        positive = {x: [v for v in vs if v > 0] for x, vs in phases.get(name, {}).items()}
        _boxes(ax, positive)
        ax.set_yscale("log")  # the outliers are tens of times the bound
        ax.set_xlabel("N - N_min")
        ax.set_title(titles[name], fontsize=9)
    axes[0].set_ylabel("phase time / bound (corrected, log scale)")
    fig.tight_layout()
    return fig


#: Colours of the stages a target had reached (escape breakdown).
_STAGE_COLOURS = ("0.75", "tab:orange", "tab:blue", "tab:purple", "tab:red")


def escapes_figure(rows: Sequence[EscapeRow]) -> Figure:
    """Targets not captured per N, by the stage they had reached.

    Parameters
    ----------
    rows : sequence of mpsensor.sweep.results.EscapeRow

    Returns
    -------
    matplotlib.figure.Figure
        One panel per group; stacked bars of the fraction of targets that
        escaped (solid) or were still in S at the end (hatched), per stage.
    """
    groups: dict[str, list[EscapeRow]] = {}
    for r in rows:
        groups.setdefault(r.group, []).append(r)
    fig, axes = _panels(len(groups), 4.2, 3.0)
    for ax, (label, rs) in zip(axes, sorted(groups.items()), strict=True):
        rs = sorted(rs, key=lambda r: r.n_sensors)
        n = np.array([r.n_sensors for r in rs], dtype=float)
        total = np.array([max(r.targets, 1) for r in rs], dtype=float)
        bottom = np.zeros(len(rs))
        stages = list(rs[0].escaped_by_stage)
        for which, hatch in (("escaped_by_stage", None), ("in_game_by_stage", "//")):
            for stage, colour in zip(stages, _STAGE_COLOURS, strict=False):
                h = np.array([getattr(r, which).get(stage, 0) for r in rs]) / total
                if not h.any():
                    continue
                ax.bar(
                    n,
                    h,
                    bottom=bottom,
                    color=colour,
                    hatch=hatch,
                    width=0.8,
                    label=f"{'escaped' if hatch is None else 'in S'}: {stage}",
                )
                bottom += h
        ax.set_xlabel("N")
        ax.set_ylabel("fraction of targets")
        ax.set_title(label, fontsize=8)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=5.5)
    fig.suptitle("Targets not captured, by the stage they had reached", fontsize=10)
    fig.tight_layout()
    return fig


def _save_png(fig: Figure, path: str | Path, *, dpi: int = 120) -> Path:
    """Save a figure as a PNG, atomically (:func:`mpsensor.io.atomic_write_bytes`)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return atomic_write_bytes(path, buf.getvalue())


def sweep_figures(
    cells: Sequence[CellRow],
    ratios: Mapping[str, Mapping[int, Sequence[float]]],
    phases: Mapping[str, Mapping[int, Sequence[float]]],
    escapes: Sequence[EscapeRow],
    out_dir: str | Path,
    *,
    dpi: int = 110,
) -> list[Path]:
    """The figures of a sweep report.

    ``termination_rate.png`` (:func:`termination_rate_figure`),
    ``t_f_vs_n.png`` (:func:`t_f_vs_n_figure`), ``tf_over_tu.png``
    (:func:`tf_over_tu_figure`), ``phase_ratios.png``
    (:func:`phase_ratios_figure`), ``escapes.png`` (:func:`escapes_figure`).

    Parameters
    ----------
    cells : sequence of CellRow
    ratios, phases : mapping
        As :func:`tf_over_tu_figure` and :func:`phase_ratios_figure` take them.
    escapes : sequence of EscapeRow
    out_dir : str or Path
        Directory (created if missing).
    dpi : int

    Returns
    -------
    list of Path
        The files written.
    """
    out = Path(out_dir)
    return [
        _save_png(termination_rate_figure(cells), out / "termination_rate.png", dpi=dpi),
        _save_png(t_f_vs_n_figure(cells), out / "t_f_vs_n.png", dpi=dpi),
        _save_png(tf_over_tu_figure(ratios), out / "tf_over_tu.png", dpi=dpi),
        _save_png(phase_ratios_figure(phases), out / "phase_ratios.png", dpi=dpi),
        _save_png(escapes_figure(escapes), out / "escapes.png", dpi=dpi),
    ]
