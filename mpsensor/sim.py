r"""The detection-pursuit game: hybrid simulator of sec. 5 and Algorithm 1 (layer 5).

Modes (Fig. 2.1)
    Sensors are in ``"detection"`` or ``"pursuit"`` mode.  Targets are
    :class:`TargetMode` ``UNOBSERVED`` (no detection, Def. 2.2), ``SEEN``
    (one detection time), ``PARTIALLY_OBSERVED`` (``k_partial <= l < k``
    detections at distinct times, Def. 2.3; at least 2), ``FULLY_OBSERVED``
    (``l >= k``, Def. 2.4), ``CAPTURED`` and ``ESCAPED`` (left S).  A target
    is in the game from its ``t0`` until it is captured (or leaves S).

Dynamics
    Fixed time step ``dt``.  Targets move on their straight tracks (2.2).
    A sensor follows the reference that
    :func:`mpsensor.control.trajectory_from_waypoints` builds through its
    latest channel's waypoints, integrating the reference's piecewise
    constant controls exactly with :func:`mpsensor.control.unicycle_step`
    (2.1); a sensor without a reference (or past its end) stands still.

Collision safety
    The cell decompositions are built for the *rotation-safe* footprint of
    each platform: the regular octagon circumscribing the disk of the
    platform's circumradius, so that a reference point in
    :math:`\mathcal C_{free}` is collision-free at every heading (the planner
    works at a fixed heading, the unicycle turns).  Every reference is
    checked sample by sample against the obstacles with the true platform
    (shapely); if a fillet clips an obstacle the reference is rebuilt
    segment by segment (turn in place, then straight), which stays on the
    polyline.

Events (exact times inside a step)
    Within a step both a target and a sensor move on straight lines (the
    sensor on the chord of its step), so the relative motion is linear and
    the time at which the distance crosses ``r_i`` from above is the
    smaller root of a quadratic.  Sensor ``i`` detects target ``j`` when the
    target *enters* the disk (or appears inside it at its ``t0``); the
    detection records the true position then, plus Gaussian noise
    (``measurement_noise``); with ``p_detect < 1`` each entry is detected
    with that probability; a new detection of the same pair needs the target
    to leave and re-enter the disk (relative motion: the sensor moving onto
    the target counts).  False alarms are Poisson (``false_alarm_rate`` per
    sensor per second), at a uniform time in the step and a uniform point
    of the sensor's disk; each is associated with a target drawn uniformly
    among the targets in the game at that time (the data association the
    paper assumes would have to choose one; truth ``target=None``), so it
    enters that target's track fit, which is then robust
    (``fit_track(..., robust=True)``).  A false alarm when no target is in
    the game is logged and discarded.  Capture: the true distance between
    the assigned pursuer and its target below ``capture_radius`` without
    interruption for ``capture_timeframe`` (the entry time into the
    ``capture_radius`` disk is computed the same way); the capture is logged
    at the end of that timeframe and the target is removed.  A target that
    leaves S is logged ``"escape"`` at its exit time.

Decisions
    Taken by a :class:`Policy` (default :class:`PaperPolicy`, Algorithm 1)
    at the time of the detection that triggers them: a new detection time
    that makes a track partially observed (``k_partial <= l < k``) refits
    it and calls :meth:`Policy.on_partially_observed`; the ``k``-th calls
    :meth:`Policy.on_fully_observed` (retried every ``replan_interval``
    while no pursuer can be assigned).  When a sensor's motion changes
    inside a step, its entries and captures for the rest of the step are
    recomputed from its new motion.  Pursuers re-plan their interception
    every ``replan_interval`` (at step ends) with the latest track estimate;
    while the target is inside the pursuer's own disk the pursuer measures
    its position (true + noise) and uses that with the estimated velocity.
    A detection deployment interrupted because its sensor became a pursuer,
    and every partially observed track nobody is deployed for after a
    capture, get their observation round again at the next re-plan tick.
    A sensor whose position lies outside :math:`\mathcal C_{free}` (its
    platform sticks out of S or touches an obstacle, e.g. sensors placed on
    the boundary) plans from the nearest point of a cell, within one
    platform circumradius, and first drives straight there.  Coverage
    updates run at step ends every ``coverage_update_interval``.

Game end
    When every target is captured (``terminated=True``, end time = the last
    capture) or at ``t_max`` (``terminated=False``).
"""

from __future__ import annotations

import csv
import dataclasses
import math
import time as _time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import networkx as nx
import numpy as np
import shapely
import shapely.ops

from mpsensor.channel import ChannelResult, PursuitPlan, plan_detection, plan_interception
from mpsensor.control import Reference, trajectory_from_waypoints, unicycle_step
from mpsensor.decomposition import CellDecomposition, decompose
from mpsensor.io import write_json
from mpsensor.placement import place_scenario
from mpsensor.scenario import GameConfig, Platform, Scenario
from mpsensor.tracks import Detection, TrackEstimate, distinct_times, fit_track

__all__ = [
    "EVENT_KINDS",
    "SENSOR_MODES",
    "Event",
    "MODULES",
    "GameConfig",
    "GameState",
    "PaperPolicy",
    "Policy",
    "SimulationResult",
    "StaticPolicy",
    "TargetMode",
    "simulate",
]

#: Sensor modes (Fig. 2.1).
SENSOR_MODES: tuple[str, ...] = ("detection", "pursuit")

#: Kinds of :class:`Event`.
EVENT_KINDS: tuple[str, ...] = (
    "detect",
    "false_alarm",
    "deploy",
    "pursue",
    "capture",
    "escape",
    "update",
)

#: Modules whose wall time the simulator measures (``summary["module_time"]``).
MODULES: tuple[str, ...] = (
    "placement",
    "decomposition",
    "plan_detection",
    "plan_interception",
    "trajectory",
    "track_fit",
)

_TIME_TOL = 1e-9  # detections closer than this (s) are at the same time


class TargetMode(StrEnum):
    """Discrete state of a target (Fig. 2.1, Def. 2.2-2.4)."""

    UNOBSERVED = "unobserved"
    SEEN = "seen"
    PARTIALLY_OBSERVED = "partially_observed"
    FULLY_OBSERVED = "fully_observed"
    CAPTURED = "captured"
    ESCAPED = "escaped"

    def __str__(self) -> str:
        return self.value


# --------------------------------------------------------------------------
# configuration


# --------------------------------------------------------------------------
# records


@dataclass(frozen=True)
class Event:
    """One entry of the event log.

    Attributes
    ----------
    kind : str
        One of :data:`EVENT_KINDS`.
    time : float
        s.
    position : tuple of float or None
        Measured position (``"detect"``, ``"false_alarm"``), goal point
        (``"deploy"``, ``"update"``), true target position (``"capture"``,
        ``"escape"``), ``None`` for ``"pursue"`` (the interception point is in
        ``detail``), m.
    sensor, target : int or None
        0-based indices (``target`` of a false alarm: the target it was
        associated with, ``None`` if none was in the game).
    detail : str
    """

    kind: str
    time: float
    position: tuple[float, float] | None
    sensor: int | None
    target: int | None
    detail: str = ""


_TABLE_NAMES = {
    "detect": "Detect",
    "false_alarm": "False alarm",
    "deploy": "Deploy",
    "pursue": "Pursue",
    "capture": "Capture",
    "escape": "Escape",
    "update": "Update",
}


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Outcome of :func:`simulate`.

    Attributes
    ----------
    scenario : Scenario
        As simulated (sensor positions replaced by the placement's, if any).
    config : GameConfig
    events : tuple of Event
        In time order.
    times : ndarray, shape (T,)
        Sample times, s (step ends; the last one is the end of the game).
    sensor_states : ndarray, shape (T, N, 3)
        ``[x, y, theta]`` of each sensor.
    sensor_modes : ndarray of str, shape (T, N)
    target_positions : ndarray, shape (T, M, 2)
        NaN when the target is not in the game (before ``t0``, captured,
        escaped).
    target_states : ndarray of str, shape (T, M)
        :class:`TargetMode` values.
    tracks : dict
        target -> list of ``(time, TrackEstimate)``, every fit of the game.
    paths : list
        ``(time, sensor, kind, waypoints (m, 2))`` of every plan followed;
        kind ``"deploy"``, ``"pursue"``, ``"replan"`` or ``"update"``.
    terminated : bool
        Every target captured (True at once for a scenario without targets).
    end_time : float
        Time of the last capture if terminated (0 without targets), else ``t_max``.
    summary : dict
        ``end_time``, ``terminated``, ``captures``, ``detections``,
        ``false_alarms``, ``escapes``, ``distance_travelled`` (per sensor, m),
        ``wall_time`` (s), ``module_time`` (s per module of :data:`MODULES`),
        ``module_share`` (fraction of ``wall_time``), ``steps``, ``policy``,
        ``placement`` (method, status, objective or None).
    """

    scenario: Scenario
    config: GameConfig
    events: tuple[Event, ...]
    times: np.ndarray
    sensor_states: np.ndarray
    sensor_modes: np.ndarray
    target_positions: np.ndarray
    target_states: np.ndarray
    tracks: dict[int, list[tuple[float, TrackEstimate]]]
    paths: list[tuple[float, int, str, np.ndarray]]
    terminated: bool
    end_time: float
    summary: dict[str, Any]

    def events_of(self, kind: str) -> list[Event]:
        """The events of one kind, in time order."""
        return [e for e in self.events if e.kind == kind]

    def event_table(self) -> str:
        """The event log as a text table in the style of Table 5.1.

        Columns Event, Time (s), Position (m), Sensor, Target; sensors and
        targets numbered from 1 like the paper; ``-`` for no value.
        """
        rows = [("Event", "Time (s)", "Position (m)", "Sensor", "Target")]
        for e in self.events:
            pos = "-" if e.position is None else f"({e.position[0]:.2f},{e.position[1]:.2f})"
            rows.append(
                (
                    _TABLE_NAMES.get(e.kind, e.kind),
                    f"{e.time:.2f}",
                    pos,
                    "-" if e.sensor is None else str(e.sensor + 1),
                    "-" if e.target is None else str(e.target + 1),
                )
            )
        widths = [max(len(r[c]) for r in rows) for c in range(5)]
        lines = ["  ".join(cell.ljust(w) for cell, w in zip(r, widths, strict=True)) for r in rows]
        lines.insert(1, "  ".join("-" * w for w in widths))
        return "\n".join(line.rstrip() for line in lines)

    def to_csv(self, path: str | Path) -> Path:
        """Write the events as CSV (columns kind, time, x, y, sensor, target,
        detail; 0-based indices, empty cells for ``None``)."""
        dest = Path(path)
        dest.parent.mkdir(parents=True, exist_ok=True)
        with dest.open("w", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(["kind", "time", "x", "y", "sensor", "target", "detail"])
            for e in self.events:
                x, y = ("", "") if e.position is None else (repr(c) for c in e.position)
                w.writerow(
                    [
                        e.kind,
                        repr(e.time),
                        x,
                        y,
                        "" if e.sensor is None else e.sensor,
                        "" if e.target is None else e.target,
                        e.detail,
                    ]
                )
        return dest

    def to_json(self, path: str | Path) -> Path:
        """Write ``{"summary": ..., "events": [...]}`` with :func:`mpsensor.io.write_json`."""
        return write_json(
            path, {"summary": self.summary, "events": [dataclasses.asdict(e) for e in self.events]}
        )


# --------------------------------------------------------------------------
# policies


@runtime_checkable
class Policy(Protocol):
    """Decision rules of a game; the simulator calls them, they act on the
    :class:`GameState` (``deploy``, ``pursue`` and the planning helpers).

    Methods
    -------
    on_partially_observed(game, target)
        A new detection at a new time made ``target`` partially observed
        (``k_partial <= l < k``, ``l >= 2``); its track has just been fitted.
    on_fully_observed(game, target) -> bool
        ``target`` is fully observed and has no pursuer (called at its k-th
        detection and again at every re-plan tick until it gets one).
        Return True if a pursuer was assigned.
    on_coverage_update(game)
        A coverage update tick (only when ``coverage_update_interval`` is set).
    """

    def on_partially_observed(self, game: GameState, target: int) -> None: ...

    def on_fully_observed(self, game: GameState, target: int) -> bool: ...

    def on_coverage_update(self, game: GameState) -> None: ...


def _assign_pursuer(game: GameState, target: int, candidates: Sequence[int]) -> bool:
    """Plan an interception for every candidate; the least capture time wins."""
    est = game.estimate(target)
    if est is None:
        return False
    best: tuple[float, int, PursuitPlan] | None = None
    for i in candidates:
        s = game.scenario.sensors[i]
        if not s.v_max > est.speed:
            continue
        plan = game.plan_interception(i, target)
        if plan is None or not plan.status.ok or not math.isfinite(plan.time):
            continue
        if best is None or plan.time < best[0]:
            best = (plan.time, i, plan)
    if best is None:
        return False
    return game.pursue(best[1], target, best[2])


class PaperPolicy:
    """Algorithm 1 of the paper (the default policy).

    - Partially observed track: every detection-mode mobile sensor that has
      not detected the target and is not already deployed plans its
      detection channel (:func:`mpsensor.channel.plan_detection`, with the
      C-targets of every partially observed track, each grown around the
      part of its estimated chord still ahead of the target); the greatest ``reward``
      is deployed (ties: lower cost, then lower index).  Channels that do not
      move the sensor, and failed plans, are not candidates.
    - Fully observed track: every mobile sensor not in pursuit that is
      faster than the estimated target plans an interception
      (:func:`mpsensor.channel.plan_interception`); the least time wins.
    - Coverage update: the idle (not deployed) mobile detection-mode sensor
      whose best cell (plan_detection without tracks) gives the largest
      :math:`P_S^k` gain moves there (nothing if no gain is positive).
    """

    name = "paper"

    def on_partially_observed(self, game: GameState, target: int) -> None:
        tracks = game.partial_tracks()
        best: tuple[float, float, int, ChannelResult] | None = None
        for i in game.sensor_indices(mode="detection", mobile=True):
            if game.has_detected(i, target) or game.deployed_for[i] is not None:
                continue
            ch = game.plan_detection(i, tracks)
            if ch is None or not ch.status.ok or len(ch.cells) < 2:
                continue
            if not math.isfinite(ch.reward):
                continue
            key = (-ch.reward, ch.cost, i)
            if best is None or key < best[:3]:
                best = (*key, ch)
        if best is not None:
            game.deploy(best[2], target, best[3], kind="deploy")

    def on_fully_observed(self, game: GameState, target: int) -> bool:
        return _assign_pursuer(game, target, game.sensor_indices(mode="detection", mobile=True))

    def on_coverage_update(self, game: GameState) -> None:
        best: tuple[float, int, ChannelResult] | None = None
        for i in game.sensor_indices(mode="detection", mobile=True):
            if game.deployed_for[i] is not None or game.is_moving(i):
                continue
            ch = game.plan_detection(i, ())
            if ch is None or not ch.status.ok or len(ch.cells) < 2:
                continue
            gain = float(ch.extra["gain"][ch.goal_cell]) if "gain" in ch.extra else float("nan")
            if not gain > 1e-12:
                continue
            if best is None or (-gain, i) < (-best[0], best[1]):
                best = (gain, i, ch)
        if best is not None:
            game.deploy(best[1], None, best[2], kind="update", detail=f"gain {best[0]:.6g}")


class StaticPolicy:
    """Scenario 1: sensors with ``v_max = 0`` never move; only mobile sensors
    pursue (least interception time); no detection deployments and no
    coverage updates."""

    name = "static"

    def on_partially_observed(self, game: GameState, target: int) -> None:
        return None

    def on_fully_observed(self, game: GameState, target: int) -> bool:
        return _assign_pursuer(game, target, game.sensor_indices(mode="detection", mobile=True))

    def on_coverage_update(self, game: GameState) -> None:
        return None


# --------------------------------------------------------------------------
# helpers


def _rotation_safe(platform: Platform | None) -> Platform | None:
    """Regular octagon circumscribing the disk of the platform's circumradius."""
    if platform is None:
        return None
    r = platform.circumradius / math.cos(math.pi / 8)
    a = np.pi / 8 + np.arange(8) * np.pi / 4
    return Platform(np.column_stack([r * np.cos(a), r * np.sin(a)]))


def _exit_time(target: Any, side: float) -> float:
    """Time at which a target's straight track leaves S (inf if never)."""
    x = np.asarray(target.entry_point, dtype=float)
    v = target.velocity
    ts = []
    for c in range(2):
        if v[c] > 1e-15:
            ts.append((side - x[c]) / v[c])
        elif v[c] < -1e-15:
            ts.append(-x[c] / v[c])
    return target.t0 + (min(ts) if ts else math.inf)


def _entry_fraction(d0: np.ndarray, d1: np.ndarray, r: np.ndarray) -> np.ndarray:
    """First s in [0, 1] at which |d0 + s (d1 - d0)| = r from outside; NaN if none.

    Arrays broadcast over leading axes (d: (..., 2), r: (...)).  Points
    inside (or on) the circle at s = 0 give NaN (no entry).
    """
    e = d1 - d0
    a = np.sum(e * e, axis=-1)
    b = np.sum(d0 * e, axis=-1)
    c = np.sum(d0 * d0, axis=-1) - r * r
    disc = b * b - a * c
    with np.errstate(invalid="ignore", divide="ignore"):
        s = (-b - np.sqrt(np.maximum(disc, 0.0))) / a
    ok = (c > 0) & (a > 0) & (disc >= 0) & (s >= 0) & (s <= 1)
    return np.where(ok, s, np.nan)


def _inside_interval(d0: np.ndarray, d1: np.ndarray, r: float) -> tuple[float, float] | None:
    """The sub-interval of s in [0, 1] where |d0 + s (d1 - d0)| < r, or None."""
    e = d1 - d0
    a = float(e @ e)
    b = float(d0 @ e)
    c = float(d0 @ d0) - r * r
    if a <= 0:
        return (0.0, 1.0) if c < 0 else None
    disc = b * b - a * c
    if disc <= 0:
        return None
    sq = math.sqrt(disc)
    lo, hi = (-b - sq) / a, (-b + sq) / a
    lo, hi = max(lo, 0.0), min(hi, 1.0)
    return (lo, hi) if lo < hi else None


@dataclass
class _Sensor:
    state: np.ndarray  # pose at time t_state
    t_state: float = 0.0
    ref: Reference | None = None
    ref_start: float = 0.0
    mode: str = "detection"
    pursuing: int | None = None
    last_plan: float = -math.inf
    distance: float = 0.0


@dataclass
class _Target:
    t0: float
    t_exit: float
    mode: TargetMode = TargetMode.UNOBSERVED
    detections: list[Detection] = field(default_factory=list)
    estimate: TrackEstimate | None = None
    n_fitted: int = 0
    pursuer: int | None = None
    appeared: bool = False
    # (pursuer, close since, entry, exit) of the last e < epsilon interval
    close_window: tuple[int, float, float, float] | None = None


def _integrate(
    state: np.ndarray, ref: Reference | None, a: float, b: float
) -> tuple[np.ndarray, float]:
    """Follow a reference's controls exactly from local time a to b."""
    if ref is None or b <= a or a >= ref.t_end:
        return state, 0.0
    times = ref.times
    cuts = times[(times > a) & (times < b)]
    pts = [a, *cuts.tolist(), b]
    dist = 0.0
    for lo, hi in zip(pts[:-1], pts[1:], strict=True):
        u = ref.sample_controls(lo)
        if u[0] == 0.0 and u[1] == 0.0:
            continue
        state = unicycle_step(state, u, hi - lo)
        dist += abs(float(u[0])) * (hi - lo)
    return state, dist


# --------------------------------------------------------------------------
# game state


class GameState:
    """The mutable state of a running game, and the actions of a policy.

    Policies read ``scenario``, ``config``, ``time``, ``deployed_for`` (per
    sensor: the target of its detection deployment, ``"coverage"`` for a
    coverage update, ``None``), and call :meth:`partial_tracks`,
    :meth:`estimate`, :meth:`sensor_indices`, :meth:`has_detected`,
    :meth:`is_moving`, :meth:`plan_detection`, :meth:`plan_interception`,
    :meth:`deploy` and :meth:`pursue`.
    """

    def __init__(self, scenario: Scenario, config: GameConfig) -> None:
        self.scenario = scenario
        self.config = config
        self.side = scenario.side
        self.time = 0.0
        self.events: list[Event] = []
        self.paths: list[tuple[float, int, str, np.ndarray]] = []
        self.tracks: dict[int, list[tuple[float, TrackEstimate]]] = {
            j: [] for j in range(scenario.n_targets)
        }
        self.module_time = dict.fromkeys(MODULES, 0.0)
        self.sensors = [
            _Sensor(np.array([*s.position, s.heading], dtype=float)) for s in scenario.sensors
        ]
        self.targets = [_Target(t.t0, _exit_time(t, self.side)) for t in scenario.targets]
        self.deployed_for: list[int | str | None] = [None] * scenario.n_sensors
        self.interrupted: set[int] = set()
        self.changed: set[int] = set()  # sensors whose motion changed now
        self._dec_cache: dict[Any, CellDecomposition] = {}
        self._safe = [_rotation_safe(s.platform) for s in scenario.sensors]
        self._obstacles = [o.polygon for o in scenario.workspace.obstacles]
        self._robust = config.false_alarm_rate > 0
        self.rng = np.random.default_rng(config.seed)

    # -- queries ------------------------------------------------------------

    def pose(self, i: int, t: float | None = None) -> np.ndarray:
        """Pose ``[x, y, theta]`` of sensor ``i`` at time ``t`` (default now)."""
        t = self.time if t is None else t
        s = self.sensors[i]
        state, _ = _integrate(s.state, s.ref, s.t_state - s.ref_start, t - s.ref_start)
        return state

    def positions(self) -> np.ndarray:
        """Sensor positions now, shape (N, 2)."""
        return np.array([self.pose(i)[:2] for i in range(len(self.sensors))])

    def sensor_indices(self, *, mode: str | None = None, mobile: bool | None = None) -> list[int]:
        """Sensors in a mode and/or (not) mobile (``v_max > 0``), increasing."""
        out = []
        for i, (s, spec) in enumerate(zip(self.sensors, self.scenario.sensors, strict=True)):
            if mode is not None and s.mode != mode:
                continue
            if mobile is not None and (spec.v_max > 0) != mobile:
                continue
            out.append(i)
        return out

    def has_detected(self, sensor: int, target: int) -> bool:
        """Whether ``sensor`` has a detection of ``target`` (false alarms included)."""
        return any(d.sensor == sensor for d in self.targets[target].detections)

    def is_moving(self, sensor: int) -> bool:
        """Whether the sensor still has a reference to follow now."""
        s = self.sensors[sensor]
        return s.ref is not None and self.time - s.ref_start < s.ref.t_end

    def estimate(self, target: int) -> TrackEstimate | None:
        """Latest track estimate of a target (None before 2 detection times)."""
        return self.targets[target].estimate

    def partial_tracks(self) -> list[tuple[int, TrackEstimate]]:
        """``(target, estimate)`` of every partially observed target."""
        return [
            (j, t.estimate)
            for j, t in enumerate(self.targets)
            if t.mode is TargetMode.PARTIALLY_OBSERVED and t.estimate is not None
        ]

    # -- planning -----------------------------------------------------------

    def _timed(self, module: str, fn: Callable[[], Any]) -> Any:
        t0 = _time.perf_counter()
        try:
            return fn()
        finally:
            self.module_time[module] += _time.perf_counter() - t0

    def remaining_track(self, target: int) -> np.ndarray | None:
        """The part of a target's estimated chord in S still ahead of it now,
        shape (2, 2) (from its estimated position, or the entry point if it is
        not in S yet, to the exit point); None if it has no estimate or is
        estimated to have left S."""
        est = self.targets[target].estimate
        chord = None if est is None else est.chord(self.side)
        if chord is None or est is None:
            return None
        u = est.velocity / est.speed
        q = est.position_at(self.time)
        s_in, s_out = float((chord[0] - q) @ u), float((chord[1] - q) @ u)
        if s_out <= 1e-9 * self.side:
            return None
        return np.vstack([chord[0] if s_in > 0 else q, chord[1]])

    def decomposition(
        self, sensor: int, tracks: Sequence[tuple[int, TrackEstimate]]
    ) -> CellDecomposition:
        """Cells of a sensor's configuration space with the C-targets of the
        remaining parts (:meth:`remaining_track`) of ``tracks`` now.

        The C-target of a track is the pill around the part of its estimated
        chord still ahead of the target (the paper grows the whole ray; the
        part behind the target cannot give a new detection).  Cached by
        (platform, radius, tracks and their fits, time).
        """
        spec = self.scenario.sensors[sensor]
        segments = [self.remaining_track(j) for j, _ in tracks]
        segments = [seg for seg in segments if seg is not None]
        key = (
            spec.platform,
            spec.radius,
            tuple((j, len(self.tracks[j])) for j, _ in tracks),
            self.time if segments else None,
        )
        dec = self._dec_cache.get(key)
        if dec is None:
            dec = self._timed(
                "decomposition",
                lambda: decompose(
                    self.scenario.workspace, self._safe[sensor], spec.radius, segments
                ),
            )
            # keep the obstacle-only cells and those of the current round
            self._dec_cache = {
                k: v for k, v in self._dec_cache.items() if k[3] is None or k[3] == self.time
            }
            self._dec_cache[key] = dec
        return dec

    def plan_detection(
        self, sensor: int, tracks: Sequence[tuple[int, TrackEstimate]]
    ) -> ChannelResult | None:
        """:func:`mpsensor.channel.plan_detection` for a sensor now (None if it failed)."""
        dec = self.decomposition(sensor, tracks)
        sc = self.scenario
        positions = self.positions()
        start = self._free_start(sensor, dec, positions[sensor])
        if start is None:
            return None
        positions[sensor] = start
        try:
            return self._timed(
                "plan_detection",
                lambda: plan_detection(
                    dec,
                    positions,
                    sc.radii,
                    sc.side,
                    max(1, sc.k_partial),
                    sensor,
                    boundary_step=sc.boundary_step,
                    model=sc.coverage.model,
                    geometry=sc.coverage.geometry,
                ),
            )
        except nx.NetworkXException:
            return None

    def _free_start(
        self, sensor: int, dec: CellDecomposition, point: np.ndarray
    ) -> np.ndarray | None:
        """Where a sensor's plans start: its position, or, if that is outside
        :math:`\\mathcal C_{free}` (e.g. a sensor placed on the boundary of S,
        whose platform sticks out), the nearest point of a cell (None if no
        cell is within one platform circumradius plus 1e-6 L)."""
        point = np.asarray(point, dtype=float)
        if dec.locate(point[None])[0] >= 0:
            return point
        free = dec.free_space
        near = shapely.ops.nearest_points(free, shapely.Point(point))[0]
        q = np.array([near.x, near.y])
        plat = self._safe[sensor]
        reach = (0.0 if plat is None else plat.circumradius) + 1e-6 * self.side
        if np.hypot(*(q - point)) > reach:
            return None
        # step a hair inside, so that the point lies in a cell
        c = np.asarray(free.representative_point().coords[0])
        for f in (0.0, 1e-9, 1e-7, 1e-5):
            cand = q + f * (c - q)
            if dec.locate(cand[None])[0] >= 0:
                return cand
        return None

    def _measured_state(self, sensor: int, target: int) -> tuple[np.ndarray, np.ndarray] | None:
        """Position now and velocity of a target as the pursuer knows them:
        the track estimate, or, while the target is inside the pursuer's own
        disk, its measured position (true + noise) with the estimated velocity."""
        est = self.targets[target].estimate
        if est is None:
            return None
        pos = est.position_at(self.time)
        true = self.scenario.targets[target].position(self.time)
        if np.hypot(*(true - self.pose(sensor)[:2])) <= self.scenario.sensors[sensor].radius:
            pos = true + self._noise()
        return pos, est.velocity

    def plan_interception(self, sensor: int, target: int) -> PursuitPlan | None:
        """:func:`mpsensor.channel.plan_interception` for a sensor and target now."""
        spec = self.scenario.sensors[sensor]
        known = self._measured_state(sensor, target)
        if known is None or spec.omega_max is None or spec.v_max <= 0:
            return None
        dec = self.decomposition(sensor, ())
        pose = self.pose(sensor)
        start = self._free_start(sensor, dec, pose[:2])
        if start is None:
            return None
        pose[:2] = start
        try:
            return self._timed(
                "plan_interception",
                lambda: plan_interception(
                    dec,
                    pose,
                    spec.v_max,
                    spec.omega_max,
                    known[0],
                    known[1],
                    workspace=self.scenario.workspace,
                ),
            )
        except nx.NetworkXException:
            return None

    def _collides(self, sensor: int, ref: Reference) -> bool:
        plat = self.scenario.sensors[sensor].platform
        if plat is None:
            pts = ref.states[:, :2]
            tol = 1e-9 * self.side
            if np.any(pts < -tol) or np.any(pts > self.side + tol):
                return True
            if not self._obstacles:
                return False
            inside = shapely.contains_xy(shapely.union_all(self._obstacles), pts[:, 0], pts[:, 1])
            return bool(np.any(inside))
        verts = plat.placed(ref.states[:, :2], ref.states[:, 2])
        tol = 1e-9 * self.side
        if np.any(verts < -tol) or np.any(verts > self.side + tol):
            return True
        if not self._obstacles:
            return False
        polys = shapely.polygons(verts)
        area = shapely.area(shapely.intersection(polys[:, None], np.array(self._obstacles)[None]))
        return bool(np.any(area > 1e-12 * self.side**2))

    def _reference(self, sensor: int, waypoints: np.ndarray) -> Reference | None:
        spec = self.scenario.sensors[sensor]
        pose = self.pose(sensor)
        wps = np.asarray(waypoints, dtype=float)
        if np.hypot(*(wps[0] - pose[:2])) > 1e-9 * self.side:  # from outside C_free
            wps = np.vstack([pose[:2], wps])
        else:
            wps = np.vstack([pose[:2], wps[1:]])
        if len(wps) < 2 or spec.v_max <= 0 or spec.omega_max is None:
            return None
        dt = self.config.dt

        def build() -> Reference:
            ref = trajectory_from_waypoints(
                wps, spec.v_max, spec.omega_max, dt=dt, start_heading=float(pose[2])
            )
            if not self._collides(sensor, ref):
                return ref
            # segment by segment: turn in place, then straight (on the polyline)
            times, states, controls = [0.0], [pose.copy()], []
            for a, b in zip(wps[:-1], wps[1:], strict=True):
                piece = trajectory_from_waypoints(
                    np.vstack([a, b]),
                    spec.v_max,
                    spec.omega_max,
                    dt=dt,
                    start_heading=float(states[-1][2]),
                )
                if len(piece.times) < 2:
                    continue
                times += (times[-1] + piece.times[1:]).tolist()
                states += list(piece.states[1:])
                controls += list(piece.controls[:-1])
            controls.append(np.zeros(2))
            return Reference(np.array(times), np.array(states), np.array(controls))

        return self._timed("trajectory", build)

    # -- actions ------------------------------------------------------------

    def _commit(self, sensor: int) -> None:
        """Move sensor ``sensor``'s committed pose to now (before a new reference)."""
        self._advance(sensor, self.time)
        s = self.sensors[sensor]
        s.ref, s.ref_start = None, self.time
        self.changed.add(sensor)

    def _advance(self, sensor: int, t: float) -> None:
        """Integrate sensor ``sensor`` along its reference up to time ``t``."""
        s = self.sensors[sensor]
        state, dist = _integrate(s.state, s.ref, s.t_state - s.ref_start, t - s.ref_start)
        s.state, s.t_state, s.distance = state, t, s.distance + dist

    def _follow(self, sensor: int, waypoints: np.ndarray, kind: str) -> bool:
        ref = self._reference(sensor, waypoints)
        if ref is None or len(ref.times) < 2:
            return False
        self._commit(sensor)
        s = self.sensors[sensor]
        s.ref, s.ref_start = ref, self.time
        self.paths.append((self.time, sensor, kind, np.asarray(waypoints, dtype=float).copy()))
        return True

    def deploy(
        self,
        sensor: int,
        target: int | None,
        channel: ChannelResult,
        *,
        kind: str = "deploy",
        detail: str = "",
    ) -> bool:
        """Send a detection-mode sensor along a channel; log ``kind`` ("deploy"
        or "update") with the goal point.  Returns False (nothing logged) if no
        motion results."""
        if not self._follow(sensor, channel.waypoints, kind):
            return False
        self.deployed_for[sensor] = target if target is not None else "coverage"
        goal = channel.waypoints[-1]
        text = detail or (
            f"reward {channel.reward:.6g}, cost {channel.cost:.6g}, goal cell {channel.goal_cell}"
        )
        self.log(kind, (float(goal[0]), float(goal[1])), sensor, target, text)
        return True

    def pursue(self, sensor: int, target: int, plan: PursuitPlan) -> bool:
        """Switch a sensor to pursuit of ``target`` along ``plan``; log "pursue".

        A pursuer already at the interception point stops there and waits."""
        if not self._follow(sensor, plan.waypoints, "pursue"):
            self._commit(sensor)
        s = self.sensors[sensor]
        s.mode, s.pursuing, s.last_plan = "pursuit", target, self.time
        was = self.deployed_for[sensor]
        if isinstance(was, int) and was != target:
            self.interrupted.add(was)  # its observation round is played again
        self.deployed_for[sensor] = None
        tg = self.targets[target]
        tg.pursuer, tg.close_window = sensor, None
        d = plan.point
        self.log(
            "pursue",
            None,
            sensor,
            target,
            f"interception at ({d[0]:.4g}, {d[1]:.4g}) in {plan.time:.4g} s ({plan.status})",
        )
        return True

    def log(
        self,
        kind: str,
        position: tuple[float, float] | None,
        sensor: int | None,
        target: int | None,
        detail: str = "",
    ) -> None:
        """Append an event at the current time."""
        self.events.append(Event(kind, float(self.time), position, sensor, target, detail))

    def _noise(self) -> np.ndarray:
        sigma = self.config.measurement_noise
        return self.rng.normal(0.0, sigma, 2) if sigma > 0 else np.zeros(2)


# --------------------------------------------------------------------------
# simulation


class _Simulator:
    def __init__(self, scenario, config, policy, progress):
        self.sc = scenario
        self.cfg = config
        self.policy = policy
        self.progress = progress
        self.g = GameState(scenario, config)
        self.eps = config.resolved_capture_radius(scenario.side)
        n, m = scenario.n_sensors, scenario.n_targets
        self.inside = np.zeros((n, m), dtype=bool)
        self.radii = scenario.radii
        self.k = scenario.k
        self.k_partial = max(2, scenario.k_partial)
        self.pending: set[int] = set()
        self.pending_tick = -math.inf
        self.next_update = (
            config.coverage_update_interval if config.coverage_update_interval else math.inf
        )

    # -- per-target bookkeeping ----------------------------------------------

    def _in_game(self, j: int, t: float) -> bool:
        tg = self.g.targets[j]
        return (
            tg.t0 <= t + 1e-12
            and t < tg.t_exit
            and tg.mode not in (TargetMode.CAPTURED, TargetMode.ESCAPED)
        )

    def _add_detection(self, j: int, det: Detection) -> None:
        g = self.g
        tg = g.targets[j]
        if tg.mode in (TargetMode.CAPTURED, TargetMode.ESCAPED):
            return
        tg.detections.append(det)
        times = np.array([d.time for d in tg.detections])
        n_times = len(distinct_times(times, _TIME_TOL))
        before = tg.n_fitted
        if n_times >= 2 and n_times > before:
            pos = np.array([d.position for d in tg.detections])
            tg.estimate = g._timed("track_fit", lambda: fit_track(times, pos, robust=g._robust))
            tg.n_fitted = n_times
            g.tracks[j].append((g.time, tg.estimate))
        elif n_times >= 2 and tg.estimate is not None:
            # same time as an earlier one: refit with it, state unchanged
            pos = np.array([d.position for d in tg.detections])
            tg.estimate = g._timed("track_fit", lambda: fit_track(times, pos, robust=g._robust))
            g.tracks[j].append((g.time, tg.estimate))
        if n_times >= self.k:
            if tg.mode is not TargetMode.FULLY_OBSERVED:
                tg.mode = TargetMode.FULLY_OBSERVED
            if tg.pursuer is None and n_times > before:
                if not self.policy.on_fully_observed(g, j):
                    self.pending.add(j)
        elif n_times >= self.k_partial:
            tg.mode = TargetMode.PARTIALLY_OBSERVED
            if n_times > before:
                self.policy.on_partially_observed(g, j)
        else:
            tg.mode = TargetMode.SEEN if n_times else TargetMode.UNOBSERVED

    def _release(self, j: int) -> None:
        g = self.g
        i = g.targets[j].pursuer
        if i is not None:
            g._commit(i)
            s = g.sensors[i]
            s.mode, s.pursuing = "detection", None
        g.targets[j].pursuer = None
        self.pending.discard(j)
        for i, d in enumerate(g.deployed_for):
            if d == j and not g.is_moving(i):
                g.deployed_for[i] = None

    # -- main loop --------------------------------------------------------------

    def run(self) -> SimulationResult:
        g, sc, cfg = self.g, self.sc, self.cfg
        wall0 = _time.perf_counter()
        n, m = sc.n_sensors, sc.n_targets
        n_steps = max(1, math.ceil(cfg.t_max / cfg.dt - 1e-9))
        times = [0.0]
        states = [np.array([s.state for s in g.sensors])]
        modes = [[s.mode for s in g.sensors]]
        tpos = [self._target_positions(0.0)]
        tstates = [[str(t.mode) for t in g.targets]]
        terminated = m == 0  # no target: the game is over before it starts
        end_time = 0.0 if terminated else cfg.t_max
        self._initial_detections()
        for step in range(0 if terminated else n_steps):
            t_a = step * cfg.dt
            t_b = min(cfg.t_max, (step + 1) * cfg.dt)
            self._step(t_a, t_b)
            times.append(t_b)
            states.append(np.array([s.state for s in g.sensors]))
            modes.append([s.mode for s in g.sensors])
            tpos.append(self._target_positions(t_b))
            tstates.append([str(t.mode) for t in g.targets])
            if self.progress is not None:
                self.progress(t_b, cfg.t_max)
            if m > 0 and all(t.mode is TargetMode.CAPTURED for t in g.targets):
                terminated = True
                end_time = max(e.time for e in g.events if e.kind == "capture")
                break
        wall = _time.perf_counter() - wall0
        events = tuple(sorted(g.events, key=lambda e: e.time))
        summary = {
            "end_time": end_time,
            "terminated": terminated,
            "captures": sum(e.kind == "capture" for e in events),
            "detections": sum(e.kind == "detect" for e in events),
            "false_alarms": sum(e.kind == "false_alarm" for e in events),
            "escapes": sum(e.kind == "escape" for e in events),
            "distance_travelled": [s.distance for s in g.sensors],
            "wall_time": wall,
            "module_time": dict(g.module_time),
            "module_share": {k: (v / wall if wall > 0 else 0.0) for k, v in g.module_time.items()},
            "steps": len(times) - 1,
            "policy": getattr(self.policy, "name", type(self.policy).__name__),
            "placement": self.placement_info,
        }
        return SimulationResult(
            scenario=sc,
            config=cfg,
            events=events,
            times=np.array(times),
            sensor_states=np.array(states).reshape(len(times), n, 3),
            sensor_modes=np.array(modes, dtype=str).reshape(len(times), n),
            target_positions=np.array(tpos).reshape(len(times), m, 2),
            target_states=np.array(tstates, dtype=str).reshape(len(times), m),
            tracks=g.tracks,
            paths=g.paths,
            terminated=terminated,
            end_time=end_time,
            summary=summary,
        )

    placement_info: dict[str, Any] | None = None

    def _target_positions(self, t: float) -> np.ndarray:
        out = np.full((self.sc.n_targets, 2), np.nan)
        for j, tgt in enumerate(self.sc.targets):
            if self._in_game(j, t):
                out[j] = tgt.position(t)
        return out

    def _initial_detections(self) -> None:
        """Targets with t0 = 0 that start inside a disk are detected at t = 0."""
        g = self.g
        g.time = 0.0
        for j, tgt in enumerate(self.sc.targets):
            if tgt.t0 > 0:
                continue
            g.targets[j].appeared = True
            p = np.asarray(tgt.entry_point)
            for i in range(self.sc.n_sensors):
                if np.hypot(*(p - g.sensors[i].state[:2])) <= self.radii[i]:
                    self.inside[i, j] = True
                    self._detect(i, j, p)

    def _detect(self, i: int, j: int, true_pos: np.ndarray) -> None:
        g = self.g
        if self.cfg.p_detect < 1 and not g.rng.random() < self.cfg.p_detect:
            return
        z = true_pos + g._noise()
        det = Detection(g.time, (float(z[0]), float(z[1])), i, j)
        g.log("detect", det.position, i, j)
        self._add_detection(j, det)

    def _motion_candidates(
        self, sensors: list[int], t_from: float, t_b: float, *, fresh: bool
    ) -> list[tuple[float, int, int, int]]:
        """Entries into disks and captures of ``sensors`` in ``[t_from, t_b]``.

        Sensors move on the chord of their motion in the interval, targets on
        their tracks.  ``fresh``: the sensors' motion changed at ``t_from``
        (their inside flags are recomputed there, without events).
        """
        g, sc, cfg = self.g, self.sc, self.cfg
        idx = np.asarray(sensors, dtype=int)
        p_a = np.array([g.pose(i, t_from)[:2] for i in sensors]).reshape(-1, 2)
        p_b = np.array([g.pose(i, t_b)[:2] for i in sensors]).reshape(-1, 2)
        radii = self.radii[idx]
        out: list[tuple[float, int, int, int]] = []
        for j, tg in enumerate(g.targets):
            if tg.mode in (TargetMode.CAPTURED, TargetMode.ESCAPED):
                continue
            if tg.t0 > t_b or tg.t_exit <= t_from:
                continue
            tgt = sc.targets[j]
            ta = max(t_from, tg.t0)
            w = (ta - t_from) / (t_b - t_from) if t_b > t_from else 0.0
            q_a, q_b = tgt.position(ta), tgt.position(t_b)
            d0 = q_a[None, :] - (p_a + w * (p_b - p_a))
            d1 = q_b[None, :] - p_b
            grow = radii * (1 + 1e-9)  # on the circle, within rounding, is inside
            if not tg.appeared:  # appears at t0: inside at once counts as an entry
                start_in = np.hypot(d0[:, 0], d0[:, 1]) <= grow
                for a in np.flatnonzero(start_in):
                    out.append((ta, 1, int(idx[a]), j))
                self.inside[idx, j] = start_in
            elif fresh:
                self.inside[idx, j] = np.hypot(d0[:, 0], d0[:, 1]) <= grow
            end_in = np.hypot(d1[:, 0], d1[:, 1]) <= grow
            frac = _entry_fraction(d0, d1, radii)  # outside at ta, on the circle later
            entered = ~self.inside[idx, j] & (np.isfinite(frac) | end_in)
            frac = np.where(np.isfinite(frac), frac, 1.0)
            for a in np.flatnonzero(entered):
                out.append((ta + float(frac[a]) * (t_b - ta), 1, int(idx[a]), j))
            self.inside[idx, j] = end_in
            i = tg.pursuer
            if i is not None and i in sensors:
                a = sensors.index(i)
                prev = None
                win = tg.close_window
                if win is not None and win[0] == i and win[2] <= ta <= win[3]:
                    prev = win[1]
                tg.close_window = None
                iv = _inside_interval(d0[a], d1[a], self.eps)
                if iv is not None:
                    t_in, t_out = ta + iv[0] * (t_b - ta), ta + iv[1] * (t_b - ta)
                    since = prev if (prev is not None and iv[0] == 0.0) else t_in
                    tg.close_window = (i, since, t_in, t_out)
                    due = since + cfg.capture_timeframe
                    if due <= t_out + 1e-12:
                        out.append((max(due, ta), 0, i, j))
        return out

    def _step(self, t_a: float, t_b: float) -> None:
        g, sc, cfg = self.g, self.sc, self.cfg
        n = sc.n_sensors
        h = t_b - t_a
        g.time = t_a
        everyone = list(range(n))
        cand = self._motion_candidates(everyone, t_a, t_b, fresh=False)
        for tg in g.targets:
            if tg.t0 <= t_b:
                tg.appeared = True
            if t_a < tg.t_exit <= t_b and tg.mode not in (
                TargetMode.CAPTURED,
                TargetMode.ESCAPED,
            ):
                cand.append((tg.t_exit, 3, -1, g.targets.index(tg)))
        if cfg.false_alarm_rate > 0:
            for i in range(n):
                for _ in range(int(g.rng.poisson(cfg.false_alarm_rate * h))):
                    u = float(g.rng.random())
                    cand.append((t_a + u * h, 2, i, -1))

        def order(c: tuple[float, int, int, int]) -> tuple[float, int, int, int]:
            return (c[0], c[1], c[2], c[3])

        cand.sort(key=order)
        while cand:
            t_e, kind, i, j = cand.pop(0)
            g.time = t_e
            g.changed = set()
            if kind == 0:
                self._capture(i, j, t_e)
            elif kind == 1:
                if self._in_game(j, t_e):
                    self._detect(i, j, sc.targets[j].position(t_e))
            elif kind == 2:
                self._false_alarm(i, t_e)
            elif kind == 3:
                tg = g.targets[j]
                if tg.mode is not TargetMode.CAPTURED:
                    p = sc.targets[j].position(t_e)
                    g.log("escape", (float(p[0]), float(p[1])), None, j)
                    self._release(j)
                    tg.mode = TargetMode.ESCAPED
            if g.changed:  # new motion from t_e: redo its entries and captures
                moved = sorted(g.changed)
                cand = [c for c in cand if not (c[1] in (0, 1) and c[2] in g.changed)]
                cand += self._motion_candidates(moved, t_e, t_b, fresh=True)
                cand.sort(key=order)
                g.changed = set()
        # end of step: every sensor to t_b
        g.time = t_b
        for i in range(n):
            g._advance(i, t_b)
        for i in range(n):
            if g.deployed_for[i] is not None and not g.is_moving(i):
                g.deployed_for[i] = None
        self._replans(t_b)
        if t_b + 1e-9 >= self.next_update:
            self.next_update += cfg.coverage_update_interval or math.inf
            self.policy.on_coverage_update(g)

    def _capture(self, i: int, j: int, t_e: float) -> None:
        g = self.g
        tg = g.targets[j]
        if tg.pursuer != i or tg.mode in (TargetMode.CAPTURED, TargetMode.ESCAPED):
            return
        p = self.sc.targets[j].position(t_e)
        g.log("capture", (float(p[0]), float(p[1])), i, j)
        self._release(j)
        tg.mode = TargetMode.CAPTURED
        # a sensor is free again: replay the observation round of the
        # partially observed targets that nobody is deployed for
        for jj, other in enumerate(g.targets):
            if other.mode is TargetMode.PARTIALLY_OBSERVED and jj not in g.deployed_for:
                g.interrupted.add(jj)

    def _false_alarm(self, i: int, t_e: float) -> None:
        g = self.g
        c = g.pose(i, t_e)[:2]
        rho = self.radii[i] * math.sqrt(float(g.rng.random()))
        phi = 2 * math.pi * float(g.rng.random())
        z = c + rho * np.array([math.cos(phi), math.sin(phi)])
        z = np.clip(z, 0.0, self.sc.side)
        live = [j for j in range(self.sc.n_targets) if self._in_game(j, t_e)]
        j = int(live[int(g.rng.integers(len(live)))]) if live else None
        detail = "truth: no target" + ("" if j is None else f"; associated with target {j + 1}")
        g.log("false_alarm", (float(z[0]), float(z[1])), i, j, detail)
        if j is not None:
            self._add_detection(j, Detection(t_e, (float(z[0]), float(z[1])), i, None))

    def _replans(self, t: float) -> None:
        g, cfg = self.g, self.cfg
        for i, s in enumerate(g.sensors):
            if s.mode != "pursuit" or s.pursuing is None:
                continue
            if t - s.last_plan + 1e-9 < cfg.replan_interval:
                continue
            s.last_plan = t
            plan = g.plan_interception(i, s.pursuing)
            if plan is not None and plan.status.ok and math.isfinite(plan.time):
                g._follow(i, plan.waypoints, "replan")
        if not (self.pending or g.interrupted):
            return
        if t - self.pending_tick + 1e-9 < cfg.replan_interval:
            return
        self.pending_tick = t
        for j in sorted(g.interrupted):
            g.interrupted.discard(j)
            if g.targets[j].mode is TargetMode.PARTIALLY_OBSERVED and j not in g.deployed_for:
                self.policy.on_partially_observed(g, j)
        for j in sorted(self.pending):
            tg = g.targets[j]
            if tg.pursuer is not None or tg.mode is not TargetMode.FULLY_OBSERVED:
                self.pending.discard(j)
            elif self.policy.on_fully_observed(g, j):
                self.pending.discard(j)


def simulate(
    scenario: Scenario,
    config: GameConfig | None = None,
    *,
    policy: Policy | None = None,
    progress: Callable[[float, float], Any] | None = None,
) -> SimulationResult:
    """Play the detection-pursuit game of a scenario.

    Parameters
    ----------
    scenario : Scenario
    config : GameConfig, optional
        Default: :meth:`GameConfig.from_scenario` (the file's ``[game]`` table).
    policy : Policy, optional
        Default :class:`PaperPolicy` (Algorithm 1).
    progress : callable, optional
        ``progress(t, t_max)`` after every step (a progress bar).

    Returns
    -------
    SimulationResult
        Deterministic for a given ``config.seed``.  Routine solver failures
        (no channel, no interception) only mean that a sensor is not chosen.
    """
    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario: must be a Scenario, got {scenario!r}")
    config = GameConfig.from_scenario(scenario) if config is None else config
    if not isinstance(config, GameConfig):
        raise ValueError(f"config: must be a GameConfig or None, got {config!r}")
    policy = PaperPolicy() if policy is None else policy
    if not isinstance(policy, Policy):
        raise ValueError(f"policy: must implement the Policy protocol, got {policy!r}")
    info = None
    place_time = 0.0
    if config.placement is not None:
        placed = place_scenario(scenario, config.placement, rng=config.seed)
        scenario, place_time = placed.scenario, placed.wall_time
        res = placed.result
        info = {
            "method": config.placement,
            "status": str(res.status),
            "objective": float(res.objective),
            "used": placed.used,
        }
        if placed.message and res.feasible:
            info["message"] = placed.message
    sim = _Simulator(scenario, config, policy, progress)
    sim.placement_info = info
    sim.g.module_time["placement"] = place_time
    result = sim.run()
    if place_time:
        result.summary["wall_time"] += place_time
        wall = result.summary["wall_time"]
        result.summary["module_share"] = {
            k: v / wall for k, v in result.summary["module_time"].items()
        }
    return result
