r"""What the network knows of the targets: the tracks of a game (:class:`TrackBook`).

The game's detections reach the tracker as the network has them: a time, a
position and a sensor (and, with the entry model, how its disk moved:
:class:`~mpsensor.tracks.DiskEntry`), never a target.  The tracker is
:class:`mpsensor.association.Associator` (``[game] association =
"tracker"``, the default) or, for comparisons, the oracle
:class:`mpsensor.association.GroundTruthAssociator` (``"truth"``), which
reads the truth and puts false alarms in no track.  Every decision of the
game is about a *track* (its id); the truth is kept beside the tracker
only to annotate the log (:meth:`TrackBook.target_of`) and to score the
association at the end (:meth:`TrackBook.metrics`).

The association problem of a game (:func:`association_settings`)
    ``k`` of the scenario; the speed bounds ``target_speed_min`` /
    ``target_speed_max`` of the ``[game]`` table, by default the least and
    greatest speed of the scenario's targets (sec. 2's
    :math:`V_{\tau,\min}`, :math:`V_{\tau,\max}`: the network knows them);
    the noise ``measurement_noise``; detection times within
    :data:`~mpsensor.sim.outcomes.SAME_TIME_TOL` are one time.  The entry
    gate ("a target enters S through its boundary after ``t_start``") is
    used only when every target of the scenario enters through the boundary
    at or after ``t = 0`` (``t_start = 0``, S is empty when the game
    starts); a target placed inside S (``Target(start=...)``) entered at an
    unknown time before, so the gate could only say that it entered before
    its first detection, which every detection in S says anyway: no gate.

Each live track has a :class:`~mpsensor.sim.agents.TrackRecord`.  The silence
model the tracker is given, where the game's sensors were, is
:class:`~mpsensor.sim.trail.SensorTrail` (its own module; re-exported here).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from mpsensor.association import (
    AssociationMetrics,
    AssociationSettings,
    AssociationUpdate,
    Associator,
    GroundTruthAssociator,
    MotFrame,
    MotMetrics,
    Track,
    TrackEvent,
    association_metrics,
    mot_metrics,
)
from mpsensor.footprint import DiskFootprint
from mpsensor.scenario import AssociationMode, DetectionModel, GameConfig, Scenario, TargetMotion
from mpsensor.sim.agents import TrackRecord
from mpsensor.sim.outcomes import SAME_TIME_TOL
from mpsensor.sim.records import TargetMode, observation_mode
from mpsensor.sim.trail import SensorTrail
from mpsensor.tracks import Detection, TrackEstimate, TrackState

__all__ = ["SensorTrail", "TrackBook", "association_settings"]


def association_settings(scenario: Scenario, config: GameConfig) -> AssociationSettings:
    """The association problem of a game (module docstring).

    Parameters
    ----------
    scenario : Scenario
    config : GameConfig

    Returns
    -------
    AssociationSettings

    Examples
    --------
    >>> from mpsensor.io import load_scenario
    >>> sc = load_scenario("problems/scenario2.toml")
    >>> s = association_settings(sc, sc.game)
    >>> round(s.speed_min, 5), round(s.speed_max, 5), s.t_start, s.k
    (0.40298, 0.49977, None, 3)
    """
    speeds = [t.speed for t in scenario.targets] or [1.0]
    lo = min(speeds) if config.target_speed_min is None else config.target_speed_min
    hi = max(speeds) if config.target_speed_max is None else config.target_speed_max
    hi = max(hi, lo)
    empty_at_start = all(t.start is None and t.t0 >= 0 for t in scenario.targets)
    # the motion model is a prior the network may use (like the speed bounds): a
    # track gets legs only when the scenario's targets may change course
    turns = any(t.motion != TargetMotion.CROSS for t in scenario.targets)
    return AssociationSettings(
        k=scenario.k,
        speed_min=float(lo),
        speed_max=float(hi) if hi > 0 else 1.0,
        side=scenario.side,
        noise=config.measurement_noise,
        t_start=0.0 if empty_at_start else None,
        time_tol=SAME_TIME_TOL,
        p_detect=config.p_detect,
        manoeuvres=turns,
        provisional_legs=turns and config.detection_model is DetectionModel.SCAN,
    )


class TrackBook:
    """The tracks of a game: the tracker, a record per live track, the truth beside it.

    Parameters
    ----------
    scenario : Scenario
    config : GameConfig

    Attributes
    ----------
    settings : AssociationSettings
    mode : AssociationMode
    live : dict
        Track id -> :class:`~mpsensor.sim.agents.TrackRecord`, the live tracks.
    history : dict
        Track id -> list of ``(time, TrackEstimate or None)``: every estimate
        of the track, ``None`` when it was deleted.
    detections : list of Detection
        Every detection of the game with its true ``target`` (``None``: a
        false alarm), in the order they were made.
    """

    def __init__(self, scenario: Scenario, config: GameConfig) -> None:
        self.settings = association_settings(scenario, config)
        self.mode = config.association
        self.k = scenario.k
        self.k_partial = max(2, scenario.k_partial)
        self.detections: list[Detection] = []
        #: Where the sensors were (the associator's negative evidence), or None
        #: (footprints other than disks).
        self.trail: SensorTrail | None = None
        if all(type(s.footprint) is DiskFootprint for s in scenario.sensors):
            self.trail = SensorTrail(scenario, config, self.settings, self.detections)
        self.tracker: Associator | GroundTruthAssociator = (
            GroundTruthAssociator(self.settings)
            if self.mode is AssociationMode.TRUTH
            else Associator(self.settings, silence=self.trail)
        )
        self.live: dict[int, TrackRecord] = {}
        self.history: dict[int, list[tuple[float, TrackEstimate | None]]] = {}
        self._truth: dict[int, Detection] = {}  # id(detection the tracker holds) -> with truth
        self._dead: dict[int, Track] = {}  # deleted track -> its last snapshot

    # -- the truth beside the tracker -------------------------------------------

    def truth(self, detection: Detection) -> Any:
        """The true target of a detection the tracker holds (None: a false alarm)."""
        return self._truth[id(detection)].target

    def target_of(self, track: int) -> int | None:
        """The target that made most of a track's detections (None if it holds
        only false alarms; ties: the first detected; a deleted track: as it was
        then).  For the log and the figures only: no decision of the game reads
        it."""
        rec = self.live.get(track)
        snap = rec.track if rec is not None else self._dead.get(track)
        return None if snap is None else self.majority(snap)[0]

    def majority(self, track: Track) -> tuple[int | None, int]:
        """(majority target, its detections) of a track (:meth:`target_of`)."""
        counts: dict[Any, int] = {}
        for d in track.detections:
            j = self.truth(d)
            if j is not None:
                counts[j] = counts.get(j, 0) + 1
        if not counts:
            return None, 0
        j = max(counts, key=lambda key: (counts[key], -list(counts).index(key)))
        return int(j), counts[j]

    def is_false(self, track: int) -> bool:
        """Whether a live track is false: its majority target made no more than
        half of its detections (a pair {true detection, false alarm} is false)."""
        rec = self.live[track]
        who, n = self.majority(rec.track)
        return who is None or 2 * n <= len(rec.track.detections)

    def _labelled(self) -> list[Track]:
        """The tracker's final tracks, their detections with their truth."""
        return [
            dataclasses.replace(tr, detections=tuple(self._truth[id(d)] for d in tr.detections))
            for tr in self.tracker.final_tracks
        ]

    def metrics(self) -> AssociationMetrics:
        """:func:`mpsensor.association.association_metrics` of the game's tracks
        (the tracker's final tracks) against the truth."""
        return association_metrics(
            self._labelled(), self.detections, k=self.k, time_tol=SAME_TIME_TOL
        )

    def mot(self, times: Sequence[float], truth: Sequence[np.ndarray]) -> MotMetrics:
        """:func:`mpsensor.association.mot_metrics` of the game (OSPA, GOSPA at
        their default cut-off and order, and the track metrics).

        The estimate of a track at a sampled time ``t`` is its last estimate
        made at or before ``t`` (:attr:`history`), extrapolated to ``t``.

        Parameters
        ----------
        times : sequence of float
            The sampled times, s.
        truth : sequence of ndarray, shape (m, 2)
            The targets' positions at those times, m (NaN: not in S).

        Returns
        -------
        MotMetrics
        """
        hist = {
            tid: (np.array([h[0] for h in entries]), [h[1] for h in entries])
            for tid, entries in self.history.items()
        }
        frames = []
        for t, pos in zip(times, truth, strict=True):
            here = np.flatnonzero(~np.isnan(pos[:, 0]))
            ids, est = [], []
            for tid, (ht, hs) in hist.items():
                i = int(np.searchsorted(ht, t + SAME_TIME_TOL, side="right")) - 1
                if i >= 0 and hs[i] is not None:
                    ids.append(tid)
                    est.append(hs[i].position_at(t))
            frames.append(
                MotFrame(
                    time=float(t),
                    truth_ids=tuple(here.tolist()),
                    truth=pos[here],
                    track_ids=tuple(ids),
                    estimates=np.array(est).reshape(-1, 2),
                )
            )
        return mot_metrics(frames, self._labelled(), self.detections, time_tol=SAME_TIME_TOL)

    # -- the tracker's verbs --------------------------------------------------------

    def update(self, detections: Sequence[Detection], now: float) -> tuple[AssociationUpdate, list]:
        """Give the tracker detections made at one time (with their truth).

        The associator gets them without their target (the oracle with it).

        Returns
        -------
        update : AssociationUpdate
        changed : list
            :meth:`refresh` of the update.
        """
        given = []
        for d in detections:
            self.detections.append(d)
            seen = d if self.mode is AssociationMode.TRUTH else dataclasses.replace(d, target=None)
            self._truth[id(seen)] = d
            given.append(seen)
        update = self.tracker.update(given)
        return update, self.refresh(update, now)

    def advance(self, now: float) -> tuple[AssociationUpdate, list]:
        """Move the tracker's clock (deletions by time); see :meth:`update`."""
        update = self.tracker.advance(max(now, self.tracker.time))
        return update, self.refresh(update, now)

    def delete(self, track: int, reason: str, now: float) -> tuple[AssociationUpdate, list]:
        """Delete a live track (captured, a pursuit given up); see :meth:`update`."""
        update = self.tracker.delete(track, reason)
        return update, self.refresh(update, now)

    def restart(self, target: int, reason: str, now: float) -> tuple[AssociationUpdate, list]:
        """Ground-truth association only: the oracle is told that a target changed
        course (a bounce) and restarts its track; the associator is told nothing."""
        if not isinstance(self.tracker, GroundTruthAssociator):
            return AssociationUpdate(self.tracker.time), []
        update = self.tracker.restart(target, reason)
        return update, self.refresh(update, now)

    def next_expiry(self, until: float) -> float | None:
        """The tracker's next deletion by time before ``until`` (or None)."""
        return self.tracker.next_expiry(until)

    def gate_radius(self, track: int, now: float) -> float:
        """The tracker's gate about a live track's prediction now, m."""
        return self.tracker.gate_radius(track, now)

    def refresh(self, update: AssociationUpdate, now: float) -> list[tuple[str, int, str]]:
        """Bring the records up to date with an update.

        Returns
        -------
        list of (what, track, detail)
            In the update's order: ``("deleted", id, reason)`` for a track
            gone, ``("decide", id, "")`` for a live track with a new
            distinct detection time since its last decision (its
            ``n_decided`` is set), ``("demoted", id, "")`` for a pursued
            track that is no longer fully observed, ``("manoeuvred", id,
            detail)`` for a track with a new leg (its target changed course:
            :attr:`~mpsensor.association.TrackEvent.MANOEUVRED`; a track
            deleted when its line left S may come back so).
        """
        out: list[tuple[str, int, str]] = []
        touched: list[int] = []
        legs = {c.track: c.detail for c in update.changes if c.event is TrackEvent.MANOEUVRED}
        for c in update.changes:
            if c.event is TrackEvent.DELETED:
                rec = self.live.pop(c.track, None)
                if rec is not None:
                    self._dead[c.track] = rec.track
                    self.history.setdefault(c.track, []).append((now, None))
                    out.append(("deleted", c.track, c.detail))
            elif c.track not in touched:
                touched.append(c.track)
        for tid in sorted(touched):
            try:
                snap = self.tracker.track(tid)
            except ValueError:  # created and deleted in one update
                continue
            rec = self.live.get(tid)
            if rec is None:
                rec = TrackRecord(tid, snap, TargetMode.UNOBSERVED)
                self.live[tid] = rec
                self._dead.pop(tid, None)
            rec.track = snap
            if snap.state is TrackState.FULLY_OBSERVED:
                rec.mode = TargetMode.FULLY_OBSERVED
            else:
                rec.mode = observation_mode(snap.n_times, self.k, self.k_partial)
            hist = self.history.setdefault(tid, [])
            if snap.estimate is not None and (not hist or hist[-1][1] is not snap.estimate):
                hist.append((now, snap.estimate))
            if rec.pursuer is not None and rec.mode is not TargetMode.FULLY_OBSERVED:
                out.append(("demoted", tid, ""))
            if tid in legs:
                out.append(("manoeuvred", tid, legs[tid]))
            if snap.n_times > rec.n_decided:
                rec.n_decided = snap.n_times
                out.append(("decide", tid, ""))
        return out

    # -- queries --------------------------------------------------------------------

    def estimate(self, track: int) -> TrackEstimate | None:
        """The latest estimate of a live track (None: fewer than 2 times, or not live)."""
        rec = self.live.get(track)
        return None if rec is None else rec.track.estimate

    def has_detected(self, sensor: int, track: int) -> bool:
        """Whether a live track holds a detection by ``sensor``."""
        rec = self.live.get(track)
        return rec is not None and any(d.sensor == sensor for d in rec.track.detections)

    def tracks_of(self, target: int) -> list[TrackRecord]:
        """The live tracks whose majority target is ``target`` (truth: for the
        target's recorded mode and outcome, never for a decision)."""
        return [rec for tid, rec in sorted(self.live.items()) if self.target_of(tid) == target]
