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

Each live track has a :class:`~mpsensor.sim.agents.TrackRecord`.
"""

from __future__ import annotations

import bisect
import dataclasses
import math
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
from mpsensor.association.gates import Gates, Line, depth
from mpsensor.footprint import DiskFootprint
from mpsensor.scenario import AssociationMode, DetectionModel, GameConfig, Scenario, TargetMotion
from mpsensor.sim.agents import TrackRecord
from mpsensor.sim.outcomes import SAME_TIME_TOL
from mpsensor.sim.records import TargetMode, observation_mode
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


class SensorTrail:
    """Where the game's sensors were: the :class:`~mpsensor.association.SilenceModel`
    the associator is given.

    Each sensor's positions are recorded whenever the game advances it
    (:meth:`record`; linear between records, as the game's chords are).  A
    call counts the silent disk entries (entry model) or scans (scan model)
    of a line in ``(t0, t1]`` (up to the last record): the line enters a
    disk (or is inside it at a scan) by more than ``TOL_DEPTH * r`` plus
    its uncertainty :math:`z\\,\\sigma_p(t)`, inside S, and the sensor
    reported no detection within ``TOL_TIME`` (plus the time the line
    takes to cross its uncertainty) of then.

    Parameters
    ----------
    scenario : Scenario
    config : GameConfig
    settings : AssociationSettings
    reports : list of Detection
        The game's detections (the book's list, read as it grows).
    """

    TOL_DEPTH = 1e-3  #: of the radius
    TOL_TIME = 0.05  #: s
    #: m: a path is cut only where a line is this much farther out than the box
    #: grown by the radius (:meth:`_in_box`; covers the rounding of the cut times)
    CUT_MARGIN = 1e-6
    #: :meth:`counts`' kept pairs, at most (then forgotten at once)
    KEPT_MAX = 500_000

    def __init__(
        self,
        scenario: Scenario,
        config: GameConfig,
        settings: AssociationSettings,
        reports: list[Detection],
    ) -> None:
        self.radii = np.array([s.radius for s in scenario.sensors], dtype=float)
        self.side = scenario.side
        self.scan = config.scan_interval if config.detection_model is DetectionModel.SCAN else None
        self._gate = Gates(settings)
        n = len(scenario.sensors)
        self._t = np.zeros((n, 64))  # per sensor: record times, s (grown by doubling)
        self._p = np.zeros((n, 64, 2))  # and positions, m
        self._p[:, 0] = [s.position for s in scenario.sensors]
        self._n = np.ones(n, dtype=int)  # records per sensor
        self._box = np.concatenate([self._p[:, 0], self._p[:, 0]], axis=1)  # (n, 4) x0 y0 x1 y1
        self._reports = reports
        self._seen = 0
        self._by_sensor: dict[int, list[float]] = {}
        self._version = np.zeros(n, dtype=int)  # per sensor: changes of its records
        #: (line, t0, sensor) -> (records' version, end, reports, count): a
        #: hypothesis' line is weighed at every update; a sensor whose records and
        #: reports have not changed since gives the same count
        self.cache: dict[tuple, tuple[int, float, int, int]] | None = {}
        #: (line, t0, sensor) -> (reports, final record time, count) of :meth:`counts`
        #: (used only while ``cache`` is not None)
        self._kept: dict[tuple, tuple[int, float, int]] = {}

    def record(self, sensor: int, t: float, position: np.ndarray) -> None:
        """The position (2,) of ``sensor`` at ``t`` (s, not decreasing)."""
        m = int(self._n[sensor])
        last = self._t[sensor, m - 1]
        if t < last:
            return
        self._version[sensor] += 1
        if t == last:
            self._p[sensor, m - 1] = position[:2]
            self._grow_box(sensor, position)
            return
        p = self._p[sensor]
        if (
            m >= 2
            and p[m - 1, 0] == p[m - 2, 0] == position[0]
            and (p[m - 1, 1] == p[m - 2, 1] == position[1])
        ):  # still: the last record's time moves on (the same positions between)
            self._t[sensor, m - 1] = t
            return
        if m == self._t.shape[1]:
            self._t = np.concatenate([self._t, np.zeros_like(self._t)], axis=1)
            self._p = np.concatenate([self._p, np.zeros_like(self._p)], axis=1)
        self._t[sensor, m] = t
        self._p[sensor, m] = position[:2]
        self._n[sensor] = m + 1
        self._grow_box(sensor, position)

    def _grow_box(self, sensor: int, position: np.ndarray) -> None:
        """The bounding box of every recorded position of ``sensor`` (the
        sensors a line can meet, :meth:`_near`)."""
        b = self._box[sensor]
        x, y = float(position[0]), float(position[1])
        b[0], b[1], b[2], b[3] = min(b[0], x), min(b[1], y), max(b[2], x), max(b[3], y)

    def _near(self, p0: np.ndarray, v: np.ndarray, tc: np.ndarray, t0: float, t1: float):
        """Which sensors each line ``p0 + v (t - tc)`` ((L, 2), (L, 2), (L,)) may
        meet on ``[t0, t1]``, shape (L, n): those whose recorded positions' box,
        grown by the radius, meets the box of the line's segment (only their
        disks can it enter: the others are farther than ``r`` from it at every time)."""
        a, b = p0 + v * (t0 - tc)[:, None], p0 + v * (t1 - tc)[:, None]
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        box, r = self._box, self.radii
        far = (
            (box[None, :, 0] - r > hi[:, None, 0])
            | (box[None, :, 1] - r > hi[:, None, 1])
            | (box[None, :, 2] + r < lo[:, None, 0])
            | (box[None, :, 3] + r < lo[:, None, 1])
        )
        return ~far

    def _in_box(
        self,
        p0: np.ndarray,
        v: np.ndarray,
        tc: np.ndarray,
        t0: float | np.ndarray,
        t1: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """When the lines ((L, 2), (L, 2), (L,)) are inside each sensor's box grown
        by its radius, within ``[t0, t1]`` (t1 (n,), per sensor; t0 a number or
        (L, n), per pair): from ``ta`` to
        ``tb`` (each (L, n); empty where ``ta > tb``).  Outside that box a line
        is farther than the radius from the sensor (its recorded positions are
        all in the box), so no entry happens there; the box is grown by
        :attr:`CUT_MARGIN` more, for the rounding of these times."""
        r = self.radii + self.CUT_MARGIN
        ta = np.broadcast_to(np.asarray(t0, dtype=float), (len(tc), len(r))).copy()
        tb = np.broadcast_to(np.asarray(t1, dtype=float), ta.shape).copy()
        with np.errstate(divide="ignore", invalid="ignore"):
            for ax in (0, 1):
                lo, hi = self._box[:, ax] - r, self._box[:, ax + 2] + r  # (n,)
                u, x = v[:, ax, None], p0[:, ax, None]  # (L, 1)
                x0 = x - u * tc[:, None]  # x(t) = x0 + u t
                s1, s2 = (lo - x0) / u, (hi - x0) / u
                in_slab = (lo <= x) & (x <= hi)
                always = np.where(in_slab, -np.inf, np.inf)  # u = 0: always or never
                np.maximum(ta, np.where(u == 0, always, np.minimum(s1, s2)), out=ta)
                np.minimum(tb, np.where(u == 0, -always, np.maximum(s1, s2)), out=tb)
        return ta, tb

    def _times_of(self, sensor: int) -> list[float]:
        for d in self._reports[self._seen :]:
            self._by_sensor.setdefault(int(d.sensor), []).append(float(d.time))
        self._seen = len(self._reports)
        return self._by_sensor.get(sensor, [])

    def _reported(self, sensor: int, t: float, tol: float) -> bool:
        ts = self._times_of(sensor)
        k = bisect.bisect_left(ts, t - tol)
        return k < len(ts) and ts[k] <= t + tol

    def __call__(self, line: Line, t0: float, t1: float) -> int:
        """Silent entries or scans of ``line`` in ``(t0, t1]`` (:class:`SensorTrail`)."""
        n = 0
        key = (line.tc, *line.p0.tolist(), *line.v.tolist(), line.n, line.s_tt, t0)
        cache = self.cache
        if cache is not None and len(cache) > 100_000:
            cache.clear()
        p0, v, tc = line.p0[None], line.v[None], np.array([line.tc])
        for i in np.flatnonzero(self._near(p0, v, tc, t0, t1)[0]).tolist():
            r = float(self.radii[i])
            ts = self._t[i, : self._n[i]]
            hi = min(t1, float(ts[-1]))
            if hi <= t0:
                continue
            state = (int(self._version[i]), hi, len(self._times_of(i)))
            if cache is not None:
                got = cache.get((key, i))
                if got is not None and got[:3] == state:
                    n += got[3]
                    continue
            n0 = n
            ta, tb = self._in_box(p0, v, tc, t0, np.array([hi]))
            a, b = float(ta[0, i]), float(tb[0, i])
            if a <= b:
                tt, c = self._window(i, t0, hi, a, b)
                if self.scan:
                    n += self._silent_scans(line, i, r, tt, c)
                else:
                    d = line.p0 + np.outer(tt - line.tc, line.v) - c
                    n += self._count_entries(line, i, r, tt, *_entry_geometry(d, r))
            if cache is not None:
                cache[(key, i)] = (*state, n - n0)
        return n

    def counts(self, lines: Sequence[Line], t0: float, t1: float) -> np.ndarray:
        """:meth:`__call__` of each of ``lines`` on the same interval, shape (L,) int.

        The same counts by the same arithmetic, element by element, batched:
        the relative paths of every (line, sensor) pair whose sensor's path
        has the same knots at once (entry model; the scan model counts line
        by line).  For many lines asked at every update
        (:class:`~mpsensor.association.likelihood.Survival`'s grid), so a
        pair's count is kept once the line has left the sensor's grown box
        before a record that can no longer change (every record but a
        sensor's last is final): later it is reused as long as the sensor
        has reported nothing new and the line has not come into its (grown)
        box again since that record; the count splits exactly there (a
        record, with the line out of the disk).
        """
        out = np.zeros(len(lines), dtype=int)
        if not len(lines):
            return out
        tc = np.array([ln.tc for ln in lines], dtype=float)
        p0 = np.array([ln.p0 for ln in lines], dtype=float).reshape(-1, 2)
        v = np.array([ln.v for ln in lines], dtype=float).reshape(-1, 2)
        n_sensors = len(self.radii)
        his = np.minimum(t1, self._t[np.arange(n_sensors), self._n - 1])
        ta, tb = self._in_box(p0, v, tc, t0, his)
        near = self._near(p0, v, tc, t0, t1) & (ta <= tb) & (his > t0)
        kept = self._kept if self.cache is not None else None
        keys: list[tuple] = []
        reports = [len(self._times_of(i)) for i in range(n_sensors)]
        if kept is not None:
            if len(kept) > self.KEPT_MAX:
                kept.clear()
            keys = [(ln.tc, *ln.p0.tolist(), *ln.v.tolist(), ln.n, ln.s_tt, t0) for ln in lines]
            since = np.full(near.shape, np.nan)
            held = np.zeros(near.shape, dtype=int)
            for q, i in zip(*np.nonzero(near), strict=True):
                got = kept.get((keys[q], int(i)))
                if got is not None and got[0] == reports[i] and got[1] <= his[i]:
                    since[q, i], held[q, i] = got[1], got[2]
            again = np.isfinite(since)
            if again.any():
                ta2, tb2 = self._in_box(p0, v, tc, np.where(again, since, t0), his)
                done = again & (ta2 > tb2)  # nothing in the box since the kept record
                out += (held * done).sum(axis=1)
                near &= ~done
        counted: list[tuple[int, np.ndarray, np.ndarray]] = []  # (sensor, rows, counts)
        groups: dict[bytes, list[tuple[int, np.ndarray, np.ndarray, np.ndarray]]] = {}
        for i in np.flatnonzero(near.any(axis=0)).tolist():
            rows = np.flatnonzero(near[:, i])
            a, b = float(ta[rows, i].min()), float(tb[rows, i].max())
            tt, c = self._window(i, t0, float(his[i]), a, b)
            if self.scan:
                r = float(self.radii[i])
                got = [self._silent_scans(lines[q], i, r, tt, c) for q in rows.tolist()]
                counted.append((i, rows, np.array(got, dtype=int)))
            else:
                groups.setdefault(tt.tobytes(), []).append((i, rows, tt, c))
        for members in groups.values():
            tt = members[0][2]
            # line.p0 + np.outer(tt - line.tc, line.v) - c, for every pair at once
            d = np.concatenate(
                [
                    p0[rows, None, :]
                    + (tt[None, :] - tc[rows, None])[:, :, None] * v[rows, None, :]
                    - c
                    for _, rows, _, c in members
                ]
            )
            sensor = np.concatenate([np.full(len(rows), i) for i, rows, _, _ in members])
            row = np.concatenate([rows for _, rows, _, _ in members])
            radii = self.radii[sensor]
            geometry = _entry_geometry(d, radii[:, None])
            n = np.zeros(len(row), dtype=int)
            for q in np.flatnonzero(geometry[-1].any(axis=1)).tolist():
                i, r = int(sensor[q]), float(radii[q])
                pair = tuple(g[q] for g in geometry)
                n[q] = self._count_entries(lines[row[q]], i, r, tt, *pair)
            start = 0
            for i, rows, _, _ in members:
                counted.append((i, rows, n[start : start + len(rows)]))
                start += len(rows)
        for i, rows, n in counted:
            out[rows] += n
            if kept is None or self._n[i] < 2:
                continue
            ts = self._t[i, : self._n[i]]  # a final record (not the last) at or before hi
            k = int(np.searchsorted(ts[:-1], his[i], side="right")) - 1
            if k < 0 or ts[k] <= t0:
                continue
            final = float(ts[k])
            for q, nq in zip(rows.tolist(), n.tolist(), strict=True):
                if tb[q, i] < final:  # out of the box from before that record on
                    kept[(keys[q], i)] = (reports[i], final, nq)
        return out

    def _window(
        self, i: int, t0: float, hi: float, a: float, b: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Sensor ``i``'s path on ``[t0, hi]`` (``t0 < hi`` <= its last record),
        cut to the records around ``[a, b]`` (:meth:`_in_box`): the times (m,)
        ``t0`` (or the last record before ``a``), its record times between and
        ``hi`` (or the first record after ``b``); its positions there (m, 2).

        The cut leaves out only segments on which every line is out of the
        grown box, so out of the disk; the segments kept are the uncut
        path's own (the same knots, the records' own positions: ``np.interp``
        at a record returns it), so the counts are the uncut ones exactly.
        """
        ts = self._t[i, : self._n[i]]
        k0 = max(0, int(np.searchsorted(ts, t0, side="right")) - 1)
        k1 = int(np.searchsorted(ts, hi, side="left"))
        start, end = t0, hi
        j0 = int(np.searchsorted(ts, a, side="right")) - 1  # the last record <= a
        if k0 < j0 < k1:
            k0, start = j0, float(ts[j0])
        j1 = int(np.searchsorted(ts, b, side="left"))  # the first record >= b
        if k0 < j1 < k1:
            k1, end = j1, float(ts[j1])
        tt = np.concatenate(([start], ts[k0 + 1 : k1], [end]))
        pp = self._p[i, k0 : k1 + 1]
        tk = ts[k0 : k1 + 1]
        return tt, np.column_stack([np.interp(tt, tk, pp[:, 0]), np.interp(tt, tk, pp[:, 1])])

    def _margin(self, line: Line, t: float) -> float:
        return self._gate.g1 * self._gate.sd_at(line, t)

    def _in_s(self, q: np.ndarray) -> bool:
        return depth(q, self.side) >= -self._gate.tol

    def _count_entries(
        self,
        line: Line,
        i: int,
        r: float,
        tt: np.ndarray,
        a: np.ndarray,
        lo: np.ndarray,
        d_seg: np.ndarray,
        out_after: np.ndarray,
        entering: np.ndarray,
    ) -> int:
        """Silent entries of ``line`` into disk ``i`` among the segments of its
        relative path at ``tt`` (m,) that enter it (:func:`_entry_geometry`)."""
        n = 0
        for j in np.flatnonzero(entering):
            m = j + int(np.argmax(out_after[j:])) if out_after[j:].any() else len(out_after) - 1
            ti = float(tt[j] + lo[j] * (tt[j + 1] - tt[j]))
            margin = self._margin(line, ti)
            if r - float(np.min(d_seg[j : m + 1])) <= self.TOL_DEPTH * r + margin:
                continue  # grazing, within the tolerance and the line's uncertainty
            if not self._in_s(line.at(ti)):
                continue
            rel = math.sqrt(a[j]) / max(tt[j + 1] - tt[j], 1e-12)
            if not self._reported(i, ti, self.TOL_TIME + 3.0 * margin / max(rel, 1e-9)):
                n += 1
        return n

    def _silent_scans(self, line: Line, i: int, r: float, tt: np.ndarray, c: np.ndarray) -> int:
        """Scans in ``(tt[0], tt[-1]]`` with the line inside disk ``i``, unreported."""
        dt = float(self.scan)
        k = np.arange(math.floor(tt[0] / dt) + 1, math.floor(tt[-1] / dt + 1e-9) + 1)
        n = 0
        # the disk's centre and the line at every scan at once (the values of
        # np.interp and Line.at per scan, element by element); math.hypot per scan
        scans = k * dt
        cx, cy = np.interp(scans, tt, c[:, 0]), np.interp(scans, tt, c[:, 1])
        qs = line.p0 + np.outer(scans - line.tc, line.v)
        dx, dy = (qs[:, 0] - cx).tolist(), (qs[:, 1] - cy).tolist()
        for j, ts in enumerate(scans.tolist()):
            if r - math.hypot(dx[j], dy[j]) <= self.TOL_DEPTH * r + self._margin(line, ts):
                continue
            if self._in_s(qs[j]) and not self._reported(i, ts, self.TOL_TIME):
                n += 1
        return n


def _entry_geometry(d: np.ndarray, r: float | np.ndarray) -> tuple[np.ndarray, ...]:
    """Per segment of relative paths ``d`` (..., m, 2) to a disk of radius ``r``
    (a number, or (..., 1): each path's own):
    squared length, entry parameter, least distance, whether the path is out of
    the disk at the segment's end, and whether the segment enters the disk
    (each (..., m - 1))."""
    d0, e = d[..., :-1, :], np.diff(d, axis=-2)
    a = np.einsum("...ij,...ij->...i", e, e)
    b = np.einsum("...ij,...ij->...i", d0, e)
    c = np.einsum("...ij,...ij->...i", d0, d0) - r * r
    disc = b * b - a * c
    safe = np.where(a > 0, a, 1.0)
    lo = np.where(a > 0, (-b - np.sqrt(np.maximum(disc, 0.0))) / safe, np.inf)
    s_min = np.clip(np.where(a > 0, -b / safe, 0.0), 0.0, 1.0)
    closest = d0 + s_min[..., None] * e
    d_seg = np.hypot(closest[..., 0], closest[..., 1])
    out_after = np.hypot(d[..., 1:, 0], d[..., 1:, 1]) >= r
    entering = (c >= 0) & (disc > 0) & (lo >= 0) & (lo < 1)
    return a, lo, d_seg, out_after, entering
