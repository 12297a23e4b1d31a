"""Track states (Definitions 2.2-2.4) and the one rule of distinct detection times (layer 2)."""

from __future__ import annotations

from collections.abc import Sequence
from enum import StrEnum

import numpy as np

from mpsensor._validation import check_int, check_positive, check_times

__all__ = ["TrackState", "distinct_times", "track_state"]


class TrackState(StrEnum):
    """Observation state of a track (Definitions 2.2-2.4, docs/DESIGN.md sec. 2)."""

    UNOBSERVED = "unobserved"
    """No detection (Def. 2.2)."""
    SEEN = "seen"
    """Exactly one detection: "unobserved-but-seen" (not classified by Def. 2.3)."""
    PARTIALLY_OBSERVED = "partially_observed"
    """``2 <= l < k`` detections at distinct times (Def. 2.3)."""
    FULLY_OBSERVED = "fully_observed"
    """``l >= k`` detections at distinct times (Def. 2.4): positively detected."""


def distinct_times(times: Sequence[float] | np.ndarray, tol: float = 1e-9) -> np.ndarray:
    """Distinct detection times, sorted.

    Times are sorted and split into groups wherever two consecutive times
    differ by more than ``tol``; each group counts once and is represented
    by its earliest time.

    Parameters
    ----------
    times : array_like, shape (n,)
        Detection times, seconds (finite).
    tol : float, optional
        Absolute tolerance, seconds (``>= 0``); times closer than this (in a
        chain) are the same moment.

    Returns
    -------
    ndarray, shape (m,)
        The distinct times, increasing; ``len(...)`` is the number ``l`` of
        detections at different moments (the argument of :func:`track_state`).

    Examples
    --------
    >>> distinct_times([2.0, 0.0, 2.0, 1.0]).tolist()
    [0.0, 1.0, 2.0]
    """
    t = np.sort(check_times("times", times))
    tol = check_positive("tol", tol, allow_zero=True)
    if t.size == 0:
        return t
    keep = np.concatenate([[True], np.diff(t) > tol])
    return t[keep]


def track_state(n_detections_at_distinct_times: int, k: int) -> TrackState:
    """Classify a track by its number of detections at distinct times.

    Parameters
    ----------
    n_detections_at_distinct_times : int
        ``l >= 0``, e.g. ``len(distinct_times(times))``; detections at the same
        moment (several sensors at once) count once.
    k : int
        Detections needed for a positive detection, ``k >= 2``.

    Returns
    -------
    TrackState
        ``UNOBSERVED`` (``l = 0``), ``SEEN`` (``l = 1``),
        ``PARTIALLY_OBSERVED`` (``2 <= l < k``) or ``FULLY_OBSERVED``
        (``l >= k``).

    Examples
    --------
    >>> str(track_state(2, 3)), str(track_state(3, 3))
    ('partially_observed', 'fully_observed')
    """
    n = check_int("n_detections_at_distinct_times", n_detections_at_distinct_times, minimum=0)
    k = check_int("k", k, minimum=2)
    if n == 0:
        return TrackState.UNOBSERVED
    if n == 1:
        return TrackState.SEEN
    if n < k:
        return TrackState.PARTIALLY_OBSERVED
    return TrackState.FULLY_OBSERVED
