"""The ground-truth twin of the associator: :class:`GroundTruthAssociator` (layer 2)."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np

from mpsensor._validation import check_instance
from mpsensor.association.base import TrackerBase
from mpsensor.association.gates import Line
from mpsensor.association.records import (
    AssociationSettings,
    AssociationUpdate,
    Track,
    TrackChange,
    TrackEvent,
    check_batch,
    ordered_changes,
)
from mpsensor.tracks import Detection, TrackState, detection_arrays, fit_track

__all__ = ["GroundTruthAssociator"]


class GroundTruthAssociator(TrackerBase):
    """The association the simulator knows: detections grouped by their true target.

    The twin of :class:`Associator` (same verbs, same records) that reads
    :attr:`Detection.target <mpsensor.tracks.Detection.target>`: a target's
    detections form one track, tracks are numbered in order of creation; a
    false alarm (``target=None``) goes to no track.  It deletes tracks by
    the associator's rules of time (a track whose line has left S by more
    than its uncertainty, a single detection time gone stale:
    :meth:`Gates.has_left <mpsensor.association.gates.Gates.has_left>`), on
    request (:meth:`delete`) and when told that its target changed course
    (:meth:`restart`); a target's later detections then start a new track.
    With noise and false alarms off, :class:`Associator` must give the same
    tracks.

    Parameters
    ----------
    settings : AssociationSettings
        ``k``, ``time_tol`` and ``robust`` are used (the estimate of every
        track is robust when :attr:`AssociationSettings.robust_fit`), and the
        bounds that say when a track has left S.
    """

    def __init__(self, settings: AssociationSettings) -> None:
        super().__init__(settings)
        self._of_target: dict[Any, int] = {}  # target -> its live track
        self._target_of: dict[int, Any] = {}  # live track -> its target
        self._dets: dict[int, list[Detection]] = {}

    def update(self, detections: Detection | Sequence[Detection]) -> AssociationUpdate:
        """Add detections (at one time) to their targets' tracks; see :meth:`Associator.update`."""
        dets = check_batch(detections, self._now, self.settings.time_tol)
        t = max(self._now, max(d.time for d in dets))
        changes: list[TrackChange] = []
        self._expire(t, changes)
        self._now = t
        assigned: list[int | None] = []
        for d in dets:
            if d.target is None:
                assigned.append(None)
                continue
            tid = self._of_target.get(d.target)
            if tid is None:
                tid = self._next_id
                self._next_id += 1
                self._of_target[d.target] = tid
                self._target_of[tid] = d.target
                self._dets[tid] = []
                changes.append(TrackChange(tid, TrackEvent.CREATED, TrackState.SEEN))
            else:
                changes.append(TrackChange(tid, TrackEvent.EXTENDED, TrackState.SEEN))
            self._dets[tid].append(d)
            old = self._snap.get(tid)
            snap = self._build(tid, t, old)
            if snap.state is TrackState.FULLY_OBSERVED and (
                old is None or old.state is not TrackState.FULLY_OBSERVED
            ):
                changes.append(TrackChange(tid, TrackEvent.CONFIRMED, snap.state))
            assigned.append(tid)
        return self._result(t, dets, tuple(assigned), changes)

    def _result(
        self,
        t: float,
        dets: tuple[Detection, ...],
        assigned: tuple[int | None, ...],
        changes: list[TrackChange],
    ) -> AssociationUpdate:
        final = {tid: snap.state for tid, snap in self._history.items()}
        return AssociationUpdate(t, dets, assigned, ordered_changes(changes, final))

    def _build(self, tid: int, t: float, old: Track | None) -> Track:
        s = self.settings
        dets = self._dets[tid]
        times, pos = detection_arrays(dets)
        n_times = self._gate.n_times(times)
        est = None
        if n_times >= 2:
            est = fit_track(times, pos, robust=s.robust_fit)
        state = self._state(n_times)
        confirmed = None
        if state is TrackState.FULLY_OBSERVED:
            confirmed = old.confirmed if old is not None and old.confirmed is not None else t
        created = t if old is None else old.created
        snap = Track(tid, state, tuple(dets), n_times, est, created, t, confirmed)
        self._snap[tid] = snap
        self._history[tid] = snap
        return snap

    def _line(self, tid: int) -> tuple[Line | None, np.ndarray, float]:
        t, z = detection_arrays(self._dets[tid])
        return self._gate.line(t, z)[1], z[0], float(t.max())

    def _expire(self, t: float, changes: list[TrackChange]) -> None:
        for tid in sorted(self._snap):
            line, first, last = self._line(tid)
            if self._gate.has_left(line, t, first, last):
                why = "left S by its estimate" if line is not None else "stale: one time, too old"
                self._drop(tid, t, why, changes)

    def _drop(self, tid: int, t: float, reason: str, changes: list[TrackChange]) -> None:
        snap = self._snap.pop(tid)
        gone = dataclasses.replace(snap, deleted=t, reason=reason, updated=t)
        self._history[tid] = gone
        target = self._target_of.pop(tid)
        self._of_target.pop(target, None)
        changes.append(TrackChange(tid, TrackEvent.DELETED, gone.state, reason))

    def _timed_lines(self) -> Iterator[tuple[Line | None, np.ndarray, float]]:
        """The live tracks, by id, as (line, first position, latest time)."""
        for tid in sorted(self._snap):
            yield self._line(tid)

    def advance(self, time: float) -> AssociationUpdate:
        """Move the clock to ``time`` without a detection: delete the tracks that
        have left S or gone stale (the associator's rules of time)."""
        t = self._clock(time)
        changes: list[TrackChange] = []
        self._expire(t, changes)
        self._now = t
        return self._result(t, (), (), changes)

    def delete(self, track_id: int, reason: str = "deleted on request") -> AssociationUpdate:
        """Delete a live track; later detections of its target start a new track."""
        self.track(track_id)
        check_instance("reason", reason, str)
        changes: list[TrackChange] = []
        self._drop(track_id, self._now, reason, changes)
        return self._result(self._now, (), (), changes)

    def restart(self, target: Any, reason: str = "restarted") -> AssociationUpdate:
        """Delete the live track of ``target`` (if it has one): its next detections
        start a new track (a reflecting target bounced: they lie on another line)."""
        check_instance("reason", reason, str)
        changes: list[TrackChange] = []
        tid = self._of_target.get(target)
        if tid is not None:
            self._drop(tid, self._now, reason, changes)
        return self._result(self._now, (), (), changes)
