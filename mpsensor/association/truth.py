"""The association the simulator knows: :class:`GroundTruthAssociator` (layer 2).

The twin of :class:`~mpsensor.association.associator.Associator` (same verbs,
same records) that groups detections by the ground truth they carry; with
noise and false alarms off, the associator must give the same tracks.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from mpsensor._validation import check_instance, check_positive, fail
from mpsensor.association.records import (
    AssociationSettings,
    AssociationUpdate,
    Track,
    TrackChange,
    TrackEvent,
    check_batch,
    ordered_changes,
)
from mpsensor.tracks import Detection, TrackState, fit_track

__all__ = ["GroundTruthAssociator"]


class GroundTruthAssociator:
    """The association the simulator knows: detections grouped by their true target.

    The twin of :class:`Associator` (same verbs, same records) that reads
    :attr:`Detection.target <mpsensor.tracks.Detection.target>`: one track per
    target, in order of first detection; a false alarm (``target=None``) goes
    to no track.  It deletes a track only on request.  With noise and false
    alarms off, :class:`Associator` must give the same tracks.

    Parameters
    ----------
    settings : AssociationSettings
        ``k``, ``time_tol`` and ``robust`` are used (the estimate of every
        track is robust when :attr:`AssociationSettings.robust_fit`).
    """

    def __init__(self, settings: AssociationSettings) -> None:
        self.settings = check_instance("settings", settings, AssociationSettings)
        self._now = -math.inf
        self._of_target: dict[Any, int] = {}
        self._dets: dict[int, list[Detection]] = {}
        self._snap: dict[int, Track] = {}
        self._history: dict[int, Track] = {}

    @property
    def time(self) -> float:
        """Time of the last update, s."""
        return self._now

    @property
    def tracks(self) -> tuple[Track, ...]:
        """The live tracks, by id."""
        return tuple(self._snap[i] for i in sorted(self._snap))

    @property
    def all_tracks(self) -> tuple[Track, ...]:
        """Every track ever reported, by id."""
        return tuple(self._history[i] for i in sorted(self._history))

    final_tracks = all_tracks

    def track(self, track_id: int) -> Track:
        """The live track ``track_id`` (InvalidArgumentError if there is none)."""
        if isinstance(track_id, bool) or track_id not in self._snap:
            fail("track_id", "must be the id of a live track", track_id)
        return self._snap[track_id]

    def update(self, detections: Detection | Sequence[Detection]) -> AssociationUpdate:
        """Add detections (at one time) to their targets' tracks; see :meth:`Associator.update`."""
        dets = check_batch(detections, self._now, self.settings.time_tol)
        t = max(self._now, max(d.time for d in dets))
        self._now = t
        changes: list[TrackChange] = []
        assigned: list[int | None] = []
        for d in dets:
            if d.target is None:
                assigned.append(None)
                continue
            tid = self._of_target.get(d.target)
            if tid is None:
                tid = len(self._of_target) + 1
                self._of_target[d.target] = tid
                self._dets[tid] = []
                changes.append(TrackChange(tid, TrackEvent.CREATED, TrackState.SEEN))
            elif tid not in self._snap:  # deleted on request: its detections stay out
                assigned.append(None)
                continue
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
        final = {tid: snap.state for tid, snap in self._history.items()}
        return AssociationUpdate(t, dets, tuple(assigned), ordered_changes(changes, final))

    def _build(self, tid: int, t: float, old: Track | None) -> Track:
        s = self.settings
        dets = self._dets[tid]
        times = np.array([d.time for d in dets])
        n_times = 1 + int(np.sum(np.diff(np.sort(times)) > s.time_tol))
        est = None
        if n_times >= 2:
            pos = np.array([d.position for d in dets])
            est = fit_track(times, pos, robust=s.robust_fit)
        if n_times >= s.k:
            state = TrackState.FULLY_OBSERVED
        else:
            state = TrackState.SEEN if n_times <= 1 else TrackState.PARTIALLY_OBSERVED
        confirmed = None
        if state is TrackState.FULLY_OBSERVED:
            confirmed = old.confirmed if old is not None and old.confirmed is not None else t
        created = t if old is None else old.created
        snap = Track(tid, state, tuple(dets), n_times, est, created, t, confirmed)
        self._snap[tid] = snap
        self._history[tid] = snap
        return snap

    def advance(self, time: float) -> AssociationUpdate:
        """Move the clock (nothing else happens: the truth knows no deletion by time)."""
        t = check_positive("time", time, allow_zero=True)
        if t < self._now - self.settings.time_tol:
            fail("time", f"must not be earlier than the last update ({self._now!r} s)", time)
        self._now = max(t, self._now)
        return AssociationUpdate(self._now)

    def delete(self, track_id: int, reason: str = "deleted on request") -> AssociationUpdate:
        """Delete a live track; later detections of its target go to no track."""
        snap = self.track(track_id)
        check_instance("reason", reason, str)
        t = self._now
        gone = dataclasses.replace(snap, deleted=t, reason=reason, updated=t)
        del self._snap[track_id]
        self._history[track_id] = gone
        change = TrackChange(track_id, TrackEvent.DELETED, gone.state, reason)
        return AssociationUpdate(t, changes=(change,))
