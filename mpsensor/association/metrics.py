"""How an association compares with the hidden truth: :func:`association_metrics` (layer 2)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from mpsensor._validation import check_int, check_positive
from mpsensor.association.records import Track, check_records
from mpsensor.tracks import Detection, distinct_times

__all__ = ["AssociationMetrics", "association_metrics"]


@dataclass(frozen=True)
class AssociationMetrics:
    """How an association compares with the hidden truth (:func:`association_metrics`).

    A track's *majority target* is the target that made most of its
    detections (false alarms are nobody's); the track is *false* when that
    target made no more than half of them.

    Attributes
    ----------
    purity : float
        Over the tracks with at least 2 detection times that hold a
        detection of some target: detections of their majority target /
        their detections (1.0 when there is no such track).  A track of
        false alarms only is left out (and, confirmed, is a false track).
    confirmed_purity : float
        The same over the confirmed tracks (those that were fully observed).
    track_purity : float
        Per track: over the same tracks as ``purity``, the fraction whose
        detections all come from one target (no false alarm, no second
        target); 1.0 when there is no such track.
    confirmed_track_purity : float
        The same over the confirmed tracks.
    swaps : int
        Over the targets: how often the track holding a target's next
        detection (in time order, among its detections held by a track)
        differs from the one holding the previous.
    false_tracks : int
        Confirmed tracks that are false.
    duplicate_tracks : int
        Confirmed, not false, tracks whose majority target is that of an
        earlier confirmed track.
    missed_targets : int
        Targets with at least ``k`` detection times in the stream that are the
        majority target of no confirmed track.
    n_tracks, n_confirmed, n_targets : int
        Tracks given, confirmed ones, targets with a detection.
    n_scored, scored_detections : int
        The tracks ``purity`` is over (at least 2 detection times, a
        detection of some target) and their detections (to pool the purity
        of several streams: ``sum(purity * scored_detections) /
        sum(scored_detections)``).
    false_alarms : int
        Detections of no target in the stream.
    false_alarms_in_confirmed : int
        Of those, held by confirmed tracks.
    """

    purity: float
    confirmed_purity: float
    track_purity: float
    confirmed_track_purity: float
    swaps: int
    false_tracks: int
    duplicate_tracks: int
    missed_targets: int
    n_tracks: int
    n_confirmed: int
    n_targets: int
    false_alarms: int
    false_alarms_in_confirmed: int
    n_scored: int = 0
    scored_detections: int = 0


def association_metrics(
    tracks: Sequence[Track], detections: Sequence[Detection], *, k: int, time_tol: float = 1e-9
) -> AssociationMetrics:
    """Score tracks against the ground truth the detections carry.

    Parameters
    ----------
    tracks : sequence of Track
        E.g. :attr:`AssociationResult.tracks` or :attr:`Associator.final_tracks`.
    detections : sequence of Detection
        The whole stream (for the targets that no track found).
    k : int
        Detection times of a fully observed track (>= 1).
    time_tol : float, optional
        Detection times closer than this are one time, s.

    Returns
    -------
    AssociationMetrics
    """
    k = check_int("k", k, minimum=1)
    time_tol = check_positive("time_tol", time_tol, allow_zero=True)
    tracks = check_records("tracks", tracks, Track)
    dets = check_records("detections", detections, Detection)

    estimated = [tr for tr in tracks if tr.n_times >= 2]
    confirmed = sorted(
        (tr for tr in tracks if tr.confirmed is not None), key=lambda tr: (tr.confirmed, tr.id)
    )
    false_tracks, duplicates, found = _found_targets(confirmed)
    by_target: dict[Any, list[Detection]] = {}
    for d in dets:
        if d.target is not None:
            by_target.setdefault(d.target, []).append(d)
    missed = sum(
        1
        for tgt, ds in by_target.items()
        if distinct_times([d.time for d in ds], time_tol).size >= k and tgt not in found
    )
    swaps = _swaps(tracks, by_target)
    fa_confirmed = sum(d.target is None for tr in confirmed for d in tr.detections)
    scored = [tr for tr in estimated if _majority(tr)[0] is not None]
    purity, track_purity = _purity(estimated)
    confirmed_purity, confirmed_track_purity = _purity(confirmed)
    return AssociationMetrics(
        purity=purity,
        confirmed_purity=confirmed_purity,
        track_purity=track_purity,
        confirmed_track_purity=confirmed_track_purity,
        swaps=swaps,
        false_tracks=false_tracks,
        duplicate_tracks=duplicates,
        missed_targets=missed,
        n_tracks=len(tracks),
        n_confirmed=len(confirmed),
        n_targets=len(by_target),
        false_alarms=sum(d.target is None for d in dets),
        false_alarms_in_confirmed=fa_confirmed,
        n_scored=len(scored),
        scored_detections=sum(len(tr.detections) for tr in scored),
    )


def _majority(tr: Track) -> tuple[Any, int]:
    """The target most of a track's detections belong to (the first on ties), and
    how many; ``(None, 0)`` for a track of false alarms only."""
    counts: dict[Any, int] = {}
    for d in tr.detections:
        if d.target is not None:
            counts[d.target] = counts.get(d.target, 0) + 1
    if not counts:
        return None, 0
    best = max(counts.items(), key=lambda kv: (kv[1], -list(counts).index(kv[0])))
    return best


def _purity(group: list[Track]) -> tuple[float, float]:
    """(per detection, per track) purity of the tracks holding a target's detection."""
    num = den = pure = counted = 0
    for tr in group:
        who, n = _majority(tr)
        if who is None:  # false alarms only: a false track, not in the purity
            continue
        num += n
        den += len(tr.detections)
        counted += 1
        pure += n == len(tr.detections)
    return (num / den if den else 1.0), (pure / counted if counted else 1.0)


def _found_targets(confirmed: list[Track]) -> tuple[int, int, set[Any]]:
    """(false tracks, duplicate tracks, targets found) of the confirmed tracks, in
    order of confirmation: a track whose majority target is already found is a
    duplicate, one without a strict majority is false."""
    false_tracks = duplicates = 0
    found: set[Any] = set()
    for tr in confirmed:
        who, n = _majority(tr)
        if who is None or 2 * n <= len(tr.detections):
            false_tracks += 1
        elif who in found:
            duplicates += 1
        else:
            found.add(who)
    return false_tracks, duplicates, found


def _swaps(tracks: list[Track], by_target: dict[Any, list[Detection]]) -> int:
    """Changes of track id along each target's detections, in time order."""
    holder: dict[int, int] = {}
    for tr in tracks:
        for d in tr.detections:
            holder[id(d)] = tr.id
    swaps = 0
    for ds in by_target.values():
        ids = [holder[id(d)] for d in sorted(ds, key=lambda d: d.time) if id(d) in holder]
        swaps += sum(a != b for a, b in zip(ids, ids[1:], strict=False))
    return swaps
