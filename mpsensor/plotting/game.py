"""The detection-pursuit game as figures: snapshots, their legend, the six
figures of a game and its GIF (sec. 5, Figs. 5.2-5.7)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from matplotlib.patches import Polygon as MplPolygon

from mpsensor.io.files import atomic_path
from mpsensor.plotting.workspace import plot_workspace
from mpsensor.sim.records import PathKind, PlannedPath

__all__ = [
    "GAME_FIGURES",
    "MODE_COLOURS",
    "PATH_COLOURS",
    "PATH_LABELS",
    "TARGET_COLOURS",
    "animate_game",
    "game_figures",
    "game_legend_handles",
    "game_snapshot",
]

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
    PathKind.AGENT: "tab:gray",
}

#: Legend text of a planned path by its kind (the goal is marked with a +).
PATH_LABELS: dict[PathKind, str] = {
    PathKind.DEPLOY: "deployment path, goal +",
    PathKind.UPDATE: "coverage update path, goal +",
    PathKind.PURSUE: "pursuit path, interception +",
    PathKind.REPLAN: "pursuit path, interception +",
    PathKind.AGENT: "agent's path, waypoint +",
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
    times = np.asarray(result.times, dtype=float)
    idx = _time_index(times, t)
    states = np.asarray(result.sensor_states, dtype=float)
    plot_workspace(ax, sc.workspace)
    _draw_sensors(ax, sc, states[: idx + 1], result.sensor_modes[idx])
    tpos = np.asarray(result.target_positions, dtype=float)[: idx + 1]
    _draw_targets(ax, tpos)
    _draw_tracks(ax, result, t)
    _draw_detections(ax, result, t)
    _draw_paths(ax, result, t)
    _draw_captures(ax, result, t, tpos)


def _draw_sensors(ax: Axes, sc, trail: np.ndarray, modes) -> None:
    """Disks (coloured by mode), platforms, trails and labels; ``trail`` holds
    the sensors' states up to now, shape (n_times, N, 3)."""
    pose = trail[-1]
    radii = np.asarray(sc.radii, dtype=float)
    for i, s in enumerate(sc.sensors):
        face, edge = MODE_COLOURS.get(str(modes[i]), MODE_COLOURS["detection"])
        ax.add_patch(
            Circle(pose[i, :2], radii[i], fc=face, ec=edge, lw=0.8, gid="sensor_disk", zorder=1)
        )
        ax.plot(*trail[:, i, :2].T, color="0.35", lw=0.7, alpha=0.8, gid="sensor_trail")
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


def _draw_targets(ax: Axes, tpos: np.ndarray) -> None:
    """True targets so far: ``tpos`` holds their positions up to now, shape (n_times, M, 2)."""
    for j in range(tpos.shape[1]):
        colour = _target_colour(j)
        ax.plot(*tpos[:, j].T, color=colour, lw=1.0, gid="target_track")
        here = tpos[-1, j]
        if np.all(np.isfinite(here)):
            ax.plot(*here, "o", color=colour, ms=5, mec="black", mew=0.5, gid="target", zorder=4)


def _draw_tracks(ax: Axes, result, t: float) -> None:
    """Hypothesized tracks (latest estimate so far; none after a restart)."""
    side = result.scenario.workspace.side
    tol = 1e-9 * max(1.0, abs(float(t)))
    for j, history in sorted(result.tracks.items()):
        made = [est for (when, est) in history if when <= t + tol]
        if not made or made[-1] is None:
            continue
        chord = made[-1].chord(side)
        if chord is not None:
            colour = _target_colour(int(j)) if isinstance(j, int | np.integer) else "0.3"
            ax.plot(*chord.T, ls="--", lw=1.0, color=colour, gid="hypothesized_track")


def _draw_detections(ax: Axes, result, t: float) -> None:
    """Detections and false alarms so far."""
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


def _draw_paths(ax: Axes, result, t: float) -> None:
    """Paths being followed, with their goals."""
    for path in _active_paths(result, t):
        colour = PATH_COLOURS.get(path.kind, "0.5")
        ax.plot(*path.waypoints.T, ls=":", lw=1.4, color=colour, gid="path")
        ax.plot(*path.waypoints[-1], marker="+", ms=8, mew=1.5, color=colour, gid="path")


def _draw_captures(ax: Axes, result, t: float, tpos: np.ndarray) -> None:
    """Captured targets: the star where the target was, the label set off in a box."""
    for e in _events_until(result, t, "capture"):
        where = e.position
        if where is None and e.target is not None:
            seen = tpos[:, e.target]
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


def _ending(result, t_state: float) -> str:
    """How the game ended, for the title of the final figure (``t_state``: its time, s)."""
    end = float(result.end_time)
    if result.terminated:
        since = "" if t_state <= end + 1e-9 else "; network rearranged since"
        return f"all targets captured at {end:.2f} s{since}"
    if str(result.summary.end_reason) == "cleared":  # a target left S
        escaped = int(result.summary.escapes)
        return f"NOT terminated: {escaped} escaped, no target left in S at {end:.2f} s"
    return "game NOT terminated at t_max"


def game_figures(result, out_dir: str | Path, *, dpi: int = 120) -> list[Path]:
    """Snapshots of a game in the style of Figs. 5.2-5.7, saved as PNGs.

    One figure per entry of :data:`GAME_FIGURES` (the final arrangement is
    the last stored state, after a rearrangement), titled with its time and
    what it shows, with the legend of :func:`game_legend_handles`.  A figure
    whose event never happened in the game is **skipped** (not written, not
    returned).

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
    fig = None
    for stem, kind, what in GAME_FIGURES:
        if kind is None and stem.endswith("placement"):
            t_state = float(times[0])
            title = f"t = {t_state:.2f} s: {what}"
        elif kind is None:
            t_state = float(times[-1])
            title = f"t = {t_state:.2f} s: {what} ({_ending(result, t_state)})"
        else:
            first = next((e for e in result.events if e.kind == kind), None)
            if first is None:
                continue
            t = float(first.time)
            title = f"t = {t:.2f} s: {what}{_who(first)}"
            # Events happen inside a step; its end state shows their effect.
            i = int(np.searchsorted(times, t - 1e-9 * max(1.0, abs(t)), side="left"))
            t_state = float(times[min(i, len(times) - 1)])
        if fig is None:
            fig = _game_figure(result, t_state, title)
        else:  # the same figure, axes and legend: only the snapshot and the title change
            ax = fig.axes[0]
            for artist in [*ax.lines, *ax.patches, *ax.texts, *ax.collections, *ax.images]:
                artist.remove()
            game_snapshot(ax, result, t_state)
            fig.suptitle(title, fontsize=9)
            # the constrained layout starts again from the grid's position, as on a new figure
            ax.set_position(ax.get_subplotspec().get_position(fig))
            ax.set_in_layout(True)
        path = out / f"{stem}.png"
        with atomic_path(path) as tmp:  # never through a planted symlink
            fig.savefig(tmp, dpi=dpi, format="png")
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
    progress: Callable[[int, int], None] | None = None,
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
    progress : callable, optional
        Called as ``progress(done, total)`` after each frame is drawn
        (``done`` = 1 ... ``total`` frames), e.g. to show a progress bar.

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
    with atomic_path(out) as tmp:  # a .gif temporary file beside out; never through a symlink
        anim.save(
            tmp,
            writer=PillowWriter(fps=int(fps)),
            dpi=int(dpi),
            progress_callback=None if progress is None else (lambda i, n: progress(i + 1, n)),
        )
    return out
