r"""What became of each target, and how the sensors tracked their paths.

:class:`TargetOutcome` (one per target,
:attr:`~mpsensor.sim.GameSummary.outcomes`), :class:`GameEnd`,
:class:`AssociationSummary` and :class:`ControlSummary`: the parts of a
game's summary.

One vocabulary
    :class:`TargetFate` (how a target's game ended) and :class:`TargetStage`
    (how far the network had got with it) are the words for what becomes of
    a target, here and in the sweep's
    :class:`~mpsensor.sweep.records.TargetRecord` (its JSON form, with
    ``None`` for NaN and the phase durations).  Every ``*_time`` of
    :class:`TargetOutcome` is an absolute game time (s): ``capture_time`` is
    *when* the target was captured; the sweep's durations are
    ``*_duration``.

Distinct detection times
    Definition 2.3 counts detections "obtained at different moments in
    time": detections within :data:`SAME_TIME_TOL` seconds of each other (a
    chain of them) are one moment, so two sensors that see a target at the
    same instant give one detection time, not two.  The tracker
    (:meth:`mpsensor.sim.GameState.add_detection`) and these records use the
    same rule (:func:`mpsensor.tracks.distinct_times` with this tolerance).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np

from mpsensor.association import AssociationMetrics, MotMetrics
from mpsensor.tracks import TrackState, distinct_times

__all__ = [
    "SAME_TIME_TOL",
    "STAGE_RENAMES",
    "AssociationSummary",
    "ControlSummary",
    "GameEnd",
    "TargetFate",
    "TargetOutcome",
    "TargetStage",
    "distinct_detection_times",
]

#: Detections closer in time than this (s) are at the same moment (Def. 2.3).
SAME_TIME_TOL = 1e-9


def distinct_detection_times(times: Any) -> tuple[float, ...]:
    """The distinct moments of a list of detection times (s), increasing;
    times within :data:`SAME_TIME_TOL` count once (the earliest represents them).

    Examples
    --------
    >>> distinct_detection_times([1.0, 0.5, 1.0 + 1e-12, 2.0])
    (0.5, 1.0, 2.0)
    """
    arr = np.asarray(list(times), dtype=float)
    return tuple(float(t) for t in distinct_times(arr, SAME_TIME_TOL))


class TargetFate(StrEnum):
    """What became of a target: how its game ended.

    The one vocabulary of a target's fate: the simulator's
    :class:`TargetOutcome` and the sweep's
    :class:`~mpsensor.sweep.records.TargetRecord` (and its files) use it.
    """

    CAPTURED = "captured"
    """Captured by a pursuer."""
    ESCAPED = "escaped"
    """Left S (motion ``"cross"`` only)."""
    INSIDE = "inside"
    """Still in S, not captured, when the game ended at ``t_max``."""
    NOT_ENTERED = "not_entered"
    """Its ``t0`` lies beyond the end of the game."""


class GameEnd(StrEnum):
    """Why a game ended (:attr:`~mpsensor.sim.GameSummary.end_reason`): the game's,
    not a target's (that is :class:`TargetFate`)."""

    CAPTURED = "captured"
    """Every target was captured (the game terminated)."""
    CLEARED = "cleared"
    """Nothing was left to do: every target was captured or had left S, at least
    one had left."""
    T_MAX = "t_max"
    """The time limit: a target was still inside S (or had not entered yet)."""
    NO_TARGETS = "no_targets"
    """The scenario has no target: the game is over before it starts."""


#: How far the network had got with a target when it left the game: the
#: observation states of :class:`mpsensor.tracks.TrackState` (declared there
#: once, Definitions 2.2-2.4), then ``PURSUED``.  Built with the functional
#: :class:`~enum.StrEnum` API, like :class:`mpsensor.sim.TargetMode`, so the
#: state without a detection has one name everywhere: ``UNOBSERVED``
#: (``"unobserved"``; earlier sweep records called it ``"never_detected"``,
#: :data:`STAGE_RENAMES`).
TargetStage = StrEnum(  # type: ignore[misc]
    "TargetStage",
    [*((s.name, s.value) for s in TrackState), ("PURSUED", "pursued")],
    module=__name__,
    qualname="TargetStage",
)
TargetStage.__doc__ = (
    "How far the network had got with a target when it left the game: "
    "``UNOBSERVED`` (no detection, Def. 2.2), ``SEEN`` (detections at fewer than "
    "``k_partial`` distinct times, at least one), ``PARTIALLY_OBSERVED`` "
    "(``k_partial <= l < k`` distinct detection times, Def. 2.3), "
    "``FULLY_OBSERVED`` (Def. 2.4, but not pursued: no sensor had a feasible "
    "interception), ``PURSUED`` (a pursuer was assigned, and still was, or "
    "captured it)."
)

#: Old stored value -> its :class:`TargetStage` value (read by the sweep's
#: record loader, :meth:`mpsensor.sweep.records.TargetRecord.from_dict`).
STAGE_RENAMES: dict[str, str] = {"never_detected": TargetStage.UNOBSERVED.value}


def _nan_or(x: float | None) -> float:
    return math.nan if x is None else float(x)


@dataclass(frozen=True)
class TargetOutcome:
    """What became of one target (0-based ``target``, like the whole Python API).

    Attributes
    ----------
    target : int
        0-based index.
    fate : TargetFate
    stage : TargetStage
        The stage when it left the game (captured: ``PURSUED``; escaped: the
        stage at its exit; inside at ``t_max``: the stage then).
    entry_time : float
        When it entered the game (its ``t0``: entered S, or was placed
        inside it), s.
    end_time : float
        When it left the game (capture, exit from S, or the end of the
        game), s; NaN if it never entered.
    detection_times : tuple of float
        Its distinct detection times over the whole game (its own
        detections, whichever tracks hold them; detections at the same
        moment count once, :data:`SAME_TIME_TOL`), s.
    fully_observed_time : float
        When a track of it (one whose detections are mostly its own) first
        became fully observed, s; NaN if never.
    pursuit_time : float
        When a pursuer was first assigned to a track of it, s; NaN if never.
    capture_time : float
        When it was captured (absolute game time, like every ``*_time``
        here), s; NaN unless captured.
    capturing_sensor : int or None
        0-based; ``None`` unless captured.
    track_restarts : int
        Its bounces (motion ``"reflect"``): each starts a new straight line
        (with ground-truth association the oracle restarts its track there).
    k : int
        The game's ``k`` (for :attr:`kth_detection`).
    """

    target: int
    fate: TargetFate
    stage: TargetStage
    entry_time: float
    end_time: float
    detection_times: tuple[float, ...] = ()
    fully_observed_time: float = math.nan
    pursuit_time: float = math.nan
    capture_time: float = math.nan
    capturing_sensor: int | None = None
    track_restarts: int = 0
    k: int = 3

    def __post_init__(self) -> None:
        object.__setattr__(self, "fate", TargetFate(self.fate))
        object.__setattr__(self, "stage", TargetStage(self.stage))
        object.__setattr__(self, "detection_times", tuple(float(t) for t in self.detection_times))

    def detection(self, n: int) -> float:
        """The time of the ``n``-th distinct detection (1-based ``n``), s; NaN if fewer."""
        return self.detection_times[n - 1] if 1 <= n <= len(self.detection_times) else math.nan

    @property
    def first_detection(self) -> float:
        """Time of the first distinct detection, s (NaN if none)."""
        return self.detection(1)

    @property
    def second_detection(self) -> float:
        """Time of the second distinct detection, s (NaN if fewer)."""
        return self.detection(2)

    @property
    def kth_detection(self) -> float:
        """Time of the ``k``-th distinct detection, s (NaN if fewer)."""
        return self.detection(self.k)

    def to_dict(self, *, one_based: bool = False) -> dict[str, Any]:
        """Plain data; ``one_based``: ``target`` and ``capturing_sensor`` numbered from 1
        (the numbering of every file the game writes)."""
        shift = 1 if one_based else 0
        return {
            "target": self.target + shift,
            "fate": self.fate.value,
            "stage": self.stage.value,
            "entry_time": self.entry_time,
            "end_time": self.end_time,
            "detection_times": list(self.detection_times),
            "first_detection": self.first_detection,
            "second_detection": self.second_detection,
            "kth_detection": self.kth_detection,
            "fully_observed_time": self.fully_observed_time,
            "pursuit_time": self.pursuit_time,
            "capture_time": self.capture_time,
            "capturing_sensor": (
                None if self.capturing_sensor is None else self.capturing_sensor + shift
            ),
            "track_restarts": self.track_restarts,
        }


@dataclass(frozen=True)
class AssociationSummary:
    """How the network's tracks of one game compare with the hidden truth.

    Attributes
    ----------
    mode : str
        ``"tracker"`` (:class:`mpsensor.association.Associator`) or
        ``"truth"`` (the ground-truth oracle).
    metrics : AssociationMetrics
        :func:`mpsensor.association.association_metrics` of the tracker's
        final tracks: ``purity`` per detection (detections of each track's
        majority target over the detections of the tracks with at least 2
        distinct times that hold one of a target), ``track_purity`` per
        track (the fraction of those tracks whose detections are all of one
        target), ``swaps``, ``false_tracks`` (confirmed tracks whose
        majority target made no more than half of their detections), ...
    tracks : int
        Tracks the tracker reported.
    deployments, false_deployments : int
        Detection deployments for a track, and those for a false track (its
        majority target made no more than half of its detections then).
    pursuits, false_pursuits : int
        Pursuits, and those of a false track.
    lost : int
        Pursuits given up: the pursuer saw nothing where its track said for
        ``pursuit_timeout``.
    cancelled : int
        Pursuits and deployments cancelled (their track deleted or no longer
        fully observed; the lost pursuits included).
    mot : MotMetrics or None
        :func:`mpsensor.association.mot_metrics` of the game: mean OSPA and
        GOSPA (cut-off ``c = 1`` m, order ``p = 2``; GOSPA's ``alpha = 2``)
        over the recorded times between the targets in S and the tracks'
        estimates, GOSPA's localisation / missed / false parts, track
        purity, completeness, identity switches and fragmentations.
    """

    mode: str
    metrics: AssociationMetrics
    tracks: int = 0
    deployments: int = 0
    false_deployments: int = 0
    pursuits: int = 0
    false_pursuits: int = 0
    lost: int = 0
    cancelled: int = 0
    mot: MotMetrics | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain data (``metrics`` and ``mot`` as dicts)."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["metrics"] = dataclasses.asdict(self.metrics)
        out["mot"] = None if self.mot is None else dataclasses.asdict(self.mot)
        return out


@dataclass(frozen=True)
class ControlSummary:
    """How the sensors followed their planned paths in one game.

    Attributes
    ----------
    controller : str
        ``"exact"`` (the reference's own controls, integrated exactly: zero
        tracking error by construction) or ``"mpc"``.
    steps : int
        MPC steps solved (0 for ``"exact"``).
    status_counts : dict
        :class:`~mpsensor.status.Status` value -> number of MPC steps.
    fallbacks : int
        MPC steps whose solution was not used (status not ok): the
        controller's fallback control (the shifted last plan, then stop) was
        applied instead and the game went on.
    tracking_rms, tracking_max : float
        RMS and largest distance between a sensor and its reference point
        at the MPC's steps, m (0 for ``"exact"``).
    solve_time : float
        Wall time of the MPC steps, s.
    period : float
        The MPC's step, s (NaN for ``"exact"``).
    """

    controller: str = "exact"
    steps: int = 0
    status_counts: dict[str, int] = field(default_factory=dict)
    fallbacks: int = 0
    tracking_rms: float = 0.0
    tracking_max: float = 0.0
    solve_time: float = 0.0
    period: float = math.nan

    def to_dict(self) -> dict[str, Any]:
        """Plain data."""
        return {
            "controller": self.controller,
            "steps": self.steps,
            "status_counts": dict(self.status_counts),
            "fallbacks": self.fallbacks,
            "tracking_rms": self.tracking_rms,
            "tracking_max": self.tracking_max,
            "solve_time": self.solve_time,
            "period": self.period,
        }


def outcome_from_times(
    target: int,
    fate: TargetFate | str,
    stage: TargetStage | str,
    entry_time: float,
    end_time: float | None,
    times: Any,
    k: int,
    **marks: Any,
) -> TargetOutcome:
    """A :class:`TargetOutcome` from raw detection times (the engine's helper):
    the times reduced to distinct moments, ``None`` marks as NaN."""
    return TargetOutcome(
        target=target,
        fate=TargetFate(fate),
        stage=TargetStage(stage),
        entry_time=float(entry_time),
        end_time=_nan_or(end_time),
        detection_times=distinct_detection_times(times),
        fully_observed_time=_nan_or(marks.get("fully_observed_time")),
        pursuit_time=_nan_or(marks.get("pursuit_time")),
        capture_time=_nan_or(marks.get("capture_time")),
        capturing_sensor=marks.get("capturing_sensor"),
        track_restarts=int(marks.get("track_restarts", 0)),
        k=int(k),
    )
