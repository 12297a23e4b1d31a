"""The clock, track book and queries both trackers share: :class:`TrackerBase` (layer 2)."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np

from mpsensor._validation import check_instance, check_positive, fail
from mpsensor.association.gates import Gates, Line
from mpsensor.association.records import AssociationSettings, Track
from mpsensor.tracks import TrackState, detection_arrays

__all__ = ["TrackerBase"]


class TrackerBase:
    """The track book and the queries of a tracker (the base of both trackers).

    Parameters
    ----------
    settings : AssociationSettings

    Attributes
    ----------
    settings : AssociationSettings
        The problem (validated).
    """

    def __init__(self, settings: AssociationSettings) -> None:
        self.settings = check_instance("settings", settings, AssociationSettings)
        self._gate = Gates(settings)
        self._now = -math.inf
        self._next_id = 1
        self._snap: dict[int, Track] = {}  # live track -> its latest snapshot
        self._history: dict[int, Track] = {}  # every track ever reported
        self._superseded: set[int] = set()  # deleted: detections explained otherwise

    @property
    def time(self) -> float:
        """Time of the last update, s (``-inf`` before the first)."""
        return self._now

    @property
    def tracks(self) -> tuple[Track, ...]:
        """The live tracks, by id."""
        return tuple(self._snap[i] for i in sorted(self._snap))

    @property
    def all_tracks(self) -> tuple[Track, ...]:
        """Every track ever reported (a deleted one as it was when deleted), by id."""
        return tuple(self._history[i] for i in sorted(self._history))

    @property
    def final_tracks(self) -> tuple[Track, ...]:
        """The tracks that explain the detections: the live ones and the deleted
        ones whose detections no other track took (left S, deleted on request), by id."""
        return tuple(self._history[i] for i in sorted(self._history) if i not in self._superseded)

    def track(self, track_id: int) -> Track:
        """The live track ``track_id``.

        Raises
        ------
        mpsensor.errors.InvalidArgumentError
            If there is no such live track.
        """
        if isinstance(track_id, bool) or track_id not in self._snap:
            fail("track_id", "must be the id of a live track", track_id)
        return self._snap[track_id]

    def gate_radius(self, track_id: int, time: float) -> float:
        """Radius about a live track's predicted position at ``time`` that holds its
        target with probability ``gate_probability``, m (:meth:`Gates.gate_radius`;
        infinite for a track of one detection time)."""
        tr = self.track(track_id)
        line = self._gate.line(*detection_arrays(tr.current_detections))[1]
        return math.inf if line is None else self._gate.gate_radius(line, time)

    def next_expiry(self, until: float) -> float | None:
        """When the first live track will be deleted by time alone, if before ``until``.

        The earliest time in ``(time, until]`` at which a live track's line
        has left S by more than its uncertainty, or its single detection time
        has gone stale (:meth:`Gates.expiry`); None if none will.  A game
        calls :meth:`advance` then, so that a track of a target that left S
        is deleted when its estimate says so, not at the next detection.
        """
        best: float | None = None
        for line, first, last in self._timed_lines():
            te = self._gate.expiry(line, self._now, until, first, last)
            if te is not None and (best is None or te < best):
                best = te
        return best

    def _timed_lines(self) -> Iterator[tuple[Line | None, np.ndarray, float]]:
        """The live tracks as (line or None, first position (2,), latest time);
        each tracker says how it holds them."""
        raise NotImplementedError

    def _clock(self, time: float) -> float:
        """``time`` (s) checked: not earlier than the last update (within ``time_tol``)."""
        t = check_positive("time", time, allow_zero=True)
        if t < self._now - self.settings.time_tol:
            fail("time", f"must not be earlier than the last update ({self._now!r} s)", time)
        return max(t, self._now)

    def _state(self, n_times: int) -> TrackState:
        """The state of a track of ``n_times >= 1`` detection times (``k`` confirms)."""
        if n_times >= self.settings.k:
            return TrackState.FULLY_OBSERVED
        return TrackState.SEEN if n_times <= 1 else TrackState.PARTIALLY_OBSERVED
