r"""Records of the detection-pursuit game: vocabularies, events, paths, results.

The game's string enums (:class:`EventKind`, :class:`SensorMode`,
:class:`PathKind`, :class:`TargetMode`) are declared here once;
:func:`event_table` is the one formatter of an event log (Table 5.1 style).
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
from collections.abc import Iterable
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any

import numpy as np

from mpsensor._validation import check_choice
from mpsensor.io import atomic_write_text, write_json
from mpsensor.scenario import GameConfig, Scenario
from mpsensor.sim.outcomes import (
    AssociationSummary,
    ControlSummary,
    GameEnd,
    TargetFate,
    TargetOutcome,
)
from mpsensor.tracks import TrackEstimate, TrackState, track_state

__all__ = [
    "CSV_COLUMNS",
    "MODULES",
    "PAPER_TABLE_5_1",
    "Event",
    "EventKind",
    "GameSummary",
    "PathKind",
    "PlacementSummary",
    "PlannedPath",
    "SensorMode",
    "SimulationResult",
    "TargetMode",
    "event_table",
    "observation_mode",
]


class EventKind(StrEnum):
    """Kinds of :class:`Event` (the rows of Table 5.1)."""

    DETECT = "detect"
    """A target was detected (it entered a sensor's disk, or a scan saw it)."""
    FALSE_ALARM = "false_alarm"
    """A false detection (Poisson): the tracker takes it for a detection."""
    DEPLOY = "deploy"
    """A detection-mode sensor starts along a channel to observe a partial track."""
    PURSUE = "pursue"
    """A sensor switches to pursuit of a fully observed target."""
    CAPTURE = "capture"
    """A pursuer stayed within the capture radius for the capture timeframe."""
    ESCAPE = "escape"
    """A target left S."""
    UPDATE = "update"
    """An idle sensor moves to improve the coverage (Alg. 1 l. 29-34)."""
    BOUNCE = "bounce"
    """A reflecting target hit the boundary of S (a new straight line)."""
    CANCEL = "cancel"
    """A pursuit or a deployment is cancelled: its track was deleted (its estimate
    left S, its detections are explained otherwise, its pursuer saw nothing where it
    said, another sensor's capture dropped it) or is no longer fully observed."""
    MANOEUVRE = "manoeuvre"
    """A track got a new straight leg (its target changed course): its pursuer
    re-plans on the new leg."""

    @property
    def title(self) -> str:
        """The name in an event table: ``"False alarm"`` for ``FALSE_ALARM``."""
        return self.value.replace("_", " ").capitalize()


class SensorMode(StrEnum):
    """Modes of a sensor (Fig. 2.1)."""

    DETECTION = "detection"
    PURSUIT = "pursuit"


class PathKind(StrEnum):
    """Why a sensor follows a :class:`PlannedPath`."""

    DEPLOY = "deploy"
    """A detection channel to observe a partially observed track."""
    PURSUE = "pursue"
    """The first interception path of a pursuit."""
    REPLAN = "replan"
    """A re-planned interception path (every ``replan_interval``)."""
    UPDATE = "update"
    """A coverage update."""
    AGENT = "agent"
    """A path to a waypoint an agent of the environment commanded (:mod:`mpsensor.envs`)."""


#: Built with the functional :class:`~enum.StrEnum` API, so a new observation
#: state of ``TrackState`` is a target mode at once; ``TargetMode(s.value)``
#: converts a ``TrackState`` ``s``.
TargetMode = StrEnum(  # type: ignore[misc]
    "TargetMode",
    [
        *((s.name, s.value) for s in TrackState),
        *((f.name, f.value) for f in (TargetFate.CAPTURED, TargetFate.ESCAPED)),
    ],
    module=__name__,
    qualname="TargetMode",
)
TargetMode.__doc__ = (
    "Discrete state of a target (Fig. 2.1): the observation states of "
    ":class:`mpsensor.tracks.TrackState` (``UNOBSERVED``, ``SEEN``, "
    "``PARTIALLY_OBSERVED``, ``FULLY_OBSERVED``), then ``CAPTURED`` and ``ESCAPED``."
)


def observation_mode(n_times: int, k: int, k_partial: int) -> TargetMode:
    """The observation state of a target with ``n_times`` detections at distinct times.

    :func:`mpsensor.tracks.track_state` with the game's thresholds: fully
    observed from ``k`` detection times (``k = 1`` included), partially
    observed from ``k_partial`` (``>= 2``; fewer than ``k_partial`` but at
    least one is ``SEEN``).

    Examples
    --------
    >>> [str(observation_mode(n, 4, 3)) for n in range(5)]
    ['unobserved', 'seen', 'seen', 'partially_observed', 'fully_observed']
    """
    if n_times >= k:
        return TargetMode.FULLY_OBSERVED
    state = track_state(n_times, max(k, 2))
    if state is TrackState.PARTIALLY_OBSERVED and n_times < k_partial:
        state = TrackState.SEEN
    return TargetMode(state.value)


#: Columns of :meth:`SimulationResult.to_csv` (``sensor``, ``target``: numbered from 1).
CSV_COLUMNS: tuple[str, ...] = (
    "kind",
    "time",
    "x",
    "y",
    "sensor",
    "target",
    "sensor_x",
    "sensor_y",
    "detail",
    "track",
)

#: Modules whose wall time the simulator measures (:attr:`GameSummary.module_time`).
MODULES: tuple[str, ...] = (
    "placement",
    "decomposition",
    "plan_detection",
    "plan_interception",
    "trajectory",
    "track_fit",
    "association",
    "mpc",
)


# --------------------------------------------------------------------------
# events


@dataclass(frozen=True)
class Event:
    """One entry of the event log.

    Attributes
    ----------
    kind : EventKind
        Given as a member or its value.
    time : float
        s.
    position : tuple of float or None
        Measured position (``detect``, ``false_alarm``), goal point
        (``deploy``, ``update``), true target position (``capture``,
        ``escape``), ``None`` for ``pursue`` (the interception point is in
        ``detail``), m.
    sensor, target : int or None
        0-based indices, like the whole Python API; the tables and files the
        game writes number from 1.  ``target`` is the truth, which the
        network never sees: the detected or captured target, ``None`` for a
        false alarm; for a decision (``deploy``, ``pursue``, ``cancel``) the
        majority target of its track's detections (``None``: a track of
        false alarms).
    detail : str
    sensor_position : tuple of float or None
        Where the event's sensor was at the event, m: the detecting sensor
        (``detect``), the pursuer (``capture``: the "position" of the
        capture rows of Table 5.1 is the pursuer's), the deployed sensor
        when it set off (``deploy``, ``pursue``, ``update``); ``None``
        without a sensor.
    track : int or None
        The network's track: the track the tracker put a detection (or a
        false alarm) in after its update, the track a decision is about, the
        pursued track of a capture; ``None`` otherwise.  Track ids are the
        tracker's (1, 2, ... in order of creation).
    """

    kind: EventKind
    time: float
    position: tuple[float, float] | None
    sensor: int | None
    target: int | None
    detail: str = ""
    sensor_position: tuple[float, float] | None = None
    track: int | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "kind", check_choice("kind", self.kind, EventKind))

    def to_dict(self, *, one_based: bool = False) -> dict[str, Any]:
        """Plain data; ``one_based``: ``sensor`` and ``target`` numbered from 1 (the
        numbering of the files the game writes)."""
        shift = 1 if one_based else 0
        return {
            "kind": self.kind.value,
            "time": self.time,
            "position": None if self.position is None else list(self.position),
            "sensor": None if self.sensor is None else self.sensor + shift,
            "target": None if self.target is None else self.target + shift,
            "detail": self.detail,
            "sensor_position": (
                None if self.sensor_position is None else list(self.sensor_position)
            ),
            "track": self.track,
        }


def event_position(e: Event) -> tuple[float, float] | None:
    """The position a table row shows: the pursuer's for a capture, as in Table 5.1
    (``e`` an :class:`Event` or a record with its fields)."""
    if EventKind(e.kind) is EventKind.CAPTURE:
        return getattr(e, "sensor_position", None)
    return e.position


def event_row(e: Event) -> tuple[str, str, str, str, str]:
    """The cells of one row of :func:`event_table` (numbered from 1, ``-`` for none)."""
    where = event_position(e)
    return (
        EventKind(e.kind).title,
        f"{e.time:.2f}",
        "-" if where is None else f"({where[0]:.2f},{where[1]:.2f})",
        "-" if e.sensor is None else str(e.sensor + 1),
        "-" if e.target is None else str(e.target + 1),
    )


def event_table(events: Iterable[Event]) -> str:
    """An event log as a text table in the style of Table 5.1: the one formatter.

    Columns Event, Time (s), Position (m), Sensor, Target; sensors and
    targets numbered from 1 like the paper; ``-`` for no value.  The
    position is :attr:`Event.position`, except for captures: there, as in
    Table 5.1, it is the pursuer's (:attr:`Event.sensor_position`).

    Parameters
    ----------
    events : iterable of Event

    Returns
    -------
    str
        Header, rule and one line per event (no trailing spaces).

    Examples
    --------
    >>> print(event_table(PAPER_TABLE_5_1[:2]))
    Event   Time (s)  Position (m)  Sensor  Target
    ------  --------  ------------  ------  ------
    Detect  0.40      (3.46,9.78)   1       2
    Detect  1.70      (0.49,6.99)   4       1
    """
    rows = [("Event", "Time (s)", "Position (m)", "Sensor", "Target")]
    rows += [event_row(e) for e in events]
    widths = [max(len(r[c]) for r in rows) for c in range(5)]
    lines = ["  ".join(cell.ljust(w) for cell, w in zip(r, widths, strict=True)) for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(line.rstrip() for line in lines)


def _paper(kind: str, time: float, position: tuple[float, float] | None, s: int, t: int) -> Event:
    """A row of Table 5.1, with the paper's 1-based sensor and target numbers
    (a capture's position is the pursuer's: its ``sensor_position``)."""
    if kind == "capture":
        return Event(EventKind(kind), time, None, s - 1, t - 1, "Table 5.1", position)
    return Event(EventKind(kind), time, position, s - 1, t - 1, "Table 5.1")


#: Table 5.1 of the paper (Scenario 2) as events (0-based indices, like every
#: :class:`Event`; :func:`event_table` prints them 1-based, as the paper does).
#: The capture rows' positions are the pursuer's (0.22 m from the targets'
#: tracks), so they are the events' ``sensor_position``; their target
#: positions are not in the table (``None``).
PAPER_TABLE_5_1: tuple[Event, ...] = (
    _paper("detect", 0.40, (3.46, 9.78), 1, 2),
    _paper("detect", 1.70, (0.49, 6.99), 4, 1),
    _paper("detect", 5.45, (1.56, 8.06), 3, 1),
    _paper("deploy", 5.45, (1.75, 8.25), 1, 1),
    _paper("detect", 6.30, (1.80, 8.30), 1, 1),
    _paper("pursue", 6.30, None, 3, 1),
    _paper("detect", 6.35, (2.94, 6.85), 4, 2),
    _paper("deploy", 6.35, (2.75, 5.25), 2, 2),
    _paper("capture", 6.60, (1.76, 8.57), 3, 1),
    _paper("detect", 8.55, (2.75, 5.77), 2, 2),
    _paper("pursue", 8.55, None, 2, 2),
    _paper("capture", 9.40, (2.75, 5.55), 2, 2),
)


# --------------------------------------------------------------------------
# paths and summaries


def _readonly(a: Any) -> np.ndarray:
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class PlannedPath:
    """A planned path that a sensor followed.

    Attributes
    ----------
    time : float
        When the sensor started following it, s.
    sensor : int
        0-based.
    kind : PathKind
    waypoints : ndarray, shape (m, 2)
        The plan's waypoints (a channel's or an interception path's), m;
        read-only.
    end_time : float
        When the sensor stopped following it, s: its reference finished, a
        later plan of the same sensor replaced it (or the sensor was stopped,
        e.g. at a capture), or the game ended, whichever came first.
    """

    time: float
    sensor: int
    kind: PathKind
    waypoints: np.ndarray
    end_time: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "kind", check_choice("kind", self.kind, PathKind))
        object.__setattr__(self, "waypoints", _readonly(self.waypoints))

    def active(self, t: float, tol: float = 0.0) -> bool:
        """Whether the sensor was following this path at time ``t``
        (``time <= t < end_time``, within ``tol`` seconds)."""
        return self.time <= t + tol and t + tol < self.end_time


@dataclass(frozen=True)
class PlacementSummary:
    """How the sensors were placed before a game (``GameConfig.placement``).

    Attributes
    ----------
    method : str
        The placement method.
    status : str
        The placement result's :class:`~mpsensor.status.Status` value.
    objective : float
        :math:`P_S^{k}` of the placement (``k = k_partial``).
    used : bool
        Whether the game started from the placement (False: from the
        scenario's positions, which were better).
    message : str or None
        The placement driver's note, when the placement is feasible and it
        has one.
    """

    method: str
    status: str
    objective: float
    used: bool
    message: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """The summary as a dict (``message`` only when there is one)."""
        out: dict[str, Any] = {
            "method": self.method,
            "status": self.status,
            "objective": self.objective,
            "used": self.used,
        }
        if self.message is not None:
            out["message"] = self.message
        return out


@dataclass(frozen=True)
class GameSummary:
    """Figures of one game.

    Attributes
    ----------
    end_time : float
        s (:attr:`SimulationResult.end_time`).
    terminated : bool
        Every target captured.
    captures, detections, false_alarms, escapes : int
        Events of each kind.
    distance_travelled : tuple of float
        Per sensor, m.
    wall_time : float
        s, from the start of :func:`~mpsensor.sim.simulate` (placement
        included).
    module_time : dict
        s per module of :data:`MODULES`.
    module_share : dict
        ``module_time`` as a fraction of ``wall_time``.
    steps : int
        Time steps played.
    policy : str
        The policy's ``name`` (its class name if it has none).
    placement : PlacementSummary or None
        ``None`` when the game started from the scenario's positions.
    outcomes : tuple of TargetOutcome
        One per target, in target order
        (:class:`~mpsensor.sim.outcomes.TargetOutcome`).
    control : ControlSummary
        The path-following controller's figures (MPC steps, status counts,
        fallbacks, tracking error).
    simulated_time : float
        The last time played, s: ``end_time``, or later when the game played
        on after the last capture (``final_rearrangement``); the real-time
        factor is ``simulated_time / wall_time``.
    end_reason : GameEnd
        Why the game ended: every target captured, nothing left to do
        (every target captured or gone), the time limit, no targets.
    association : AssociationSummary or None
        The network's tracks against the truth (None for a summary built by
        hand).
    """

    end_time: float
    terminated: bool
    captures: int
    detections: int
    false_alarms: int
    escapes: int
    distance_travelled: tuple[float, ...]
    wall_time: float
    module_time: dict[str, float]
    module_share: dict[str, float]
    steps: int
    policy: str
    placement: PlacementSummary | None = None
    outcomes: tuple[TargetOutcome, ...] = ()
    control: ControlSummary = dataclasses.field(default_factory=ControlSummary)
    simulated_time: float = math.nan
    end_reason: GameEnd = GameEnd.T_MAX
    association: AssociationSummary | None = None

    @property
    def real_time_factor(self) -> float:
        """``simulated_time / wall_time`` (inf for a zero wall time)."""
        return self.simulated_time / self.wall_time if self.wall_time > 0 else math.inf

    def to_dict(self, *, one_based: bool = False) -> dict[str, Any]:
        """The summary as plain data (the ``"summary"`` of :meth:`SimulationResult.to_json`);
        ``one_based``: the outcomes' targets and sensors numbered from 1."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["distance_travelled"] = list(self.distance_travelled)
        out["module_time"] = dict(self.module_time)
        out["module_share"] = dict(self.module_share)
        out["placement"] = None if self.placement is None else self.placement.to_dict()
        out["outcomes"] = [o.to_dict(one_based=one_based) for o in self.outcomes]
        out["control"] = self.control.to_dict()
        out["real_time_factor"] = self.real_time_factor
        out["end_reason"] = str(self.end_reason)
        out["association"] = None if self.association is None else self.association.to_dict()
        return out


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Outcome of :func:`~mpsensor.sim.simulate`.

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
        :class:`SensorMode` values.
    target_positions : ndarray, shape (T, M, 2)
        NaN when the target is not in the game (before ``t0``, captured,
        escaped).
    target_states : ndarray of str, shape (T, M)
        :class:`TargetMode` values.
    tracks : dict
        Track id -> list of ``(time, TrackEstimate or None)``: every estimate
        of every track of the game (``None``: the track was deleted then).
    paths : tuple of PlannedPath
        Every plan followed, in the order they started.
    terminated : bool
        Every target captured (True at once for a scenario without targets).
    end_time : float
        When the game ended: the last capture or exit from S when nothing was
        left to do (0 without targets), else ``t_max``.
    summary : GameSummary
    track_targets : dict
        Track id -> the target that made most of its detections (``None``:
        false alarms only), for figures and tables (the truth).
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
    paths: tuple[PlannedPath, ...]
    terminated: bool
    end_time: float
    summary: GameSummary
    track_targets: dict[int, int | None] = dataclasses.field(default_factory=dict)

    def events_of(self, kind: EventKind | str) -> list[Event]:
        """The events of one kind, in time order."""
        kind = check_choice("kind", kind, EventKind)
        return [e for e in self.events if e.kind is kind]

    def event_table(self) -> str:
        """The event log as a text table in the style of Table 5.1 (:func:`event_table`)."""
        return event_table(self.events)

    def to_csv(self, path: str | Path) -> Path:
        """Write the events as CSV, atomically (:func:`mpsensor.io.atomic_write_text`).

        Columns :data:`CSV_COLUMNS`: ``kind, time, x, y, sensor, target,
        sensor_x, sensor_y, detail, track`` (``track``: the tracker's id).
        ``sensor`` and ``target`` are numbered **from 1**, like the paper's
        tables and every file the game writes (the Python API is 0-based);
        ``x, y`` is the event's
        :attr:`Event.position`, ``sensor_x, sensor_y`` its
        :attr:`Event.sensor_position`; empty cells for ``None``.
        """
        buf = io.StringIO(newline="")
        w = csv.writer(buf)
        w.writerow(CSV_COLUMNS)
        for e in self.events:
            x, y = ("", "") if e.position is None else (repr(c) for c in e.position)
            sx, sy = ("", "") if e.sensor_position is None else (repr(c) for c in e.sensor_position)
            w.writerow(
                [
                    e.kind.value,
                    repr(e.time),
                    x,
                    y,
                    "" if e.sensor is None else e.sensor + 1,
                    "" if e.target is None else e.target + 1,
                    sx,
                    sy,
                    e.detail,
                    "" if e.track is None else e.track,
                ]
            )
        return atomic_write_text(path, buf.getvalue())

    def to_json(self, path: str | Path) -> Path:
        """Write ``{"summary": ..., "events": [...]}`` with :func:`mpsensor.io.write_json`;
        sensors and targets numbered from 1 (``one_based=True``), as in every
        file the game writes."""
        data = {
            "numbering": "sensors and targets are numbered from 1",
            "summary": self.summary.to_dict(one_based=True),
            "events": [e.to_dict(one_based=True) for e in self.events],
        }
        return write_json(path, data)
