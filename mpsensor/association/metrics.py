"""How an association compares with the hidden truth (layer 2).

:func:`association_metrics` scores tracks (of :mod:`mpsensor.association`, or
of the game) against the ground truth their detections carry
(:attr:`mpsensor.tracks.Detection.target`): purity, swaps, false, duplicate
and missed tracks.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from mpsensor._validation import check_int, check_positive
from mpsensor.association.records import Track, check_records
from mpsensor.tracks import Detection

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
    false_alarms : int
        Detections of no target in the stream.
    false_alarms_in_confirmed : int
        Of those, held by confirmed tracks.
    """

    purity: float
    confirmed_purity: float
    swaps: int
    false_tracks: int
    duplicate_tracks: int
    missed_targets: int
    n_tracks: int
    n_confirmed: int
    n_targets: int
    false_alarms: int
    false_alarms_in_confirmed: int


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

    def n_times(ts: list[float]) -> int:
        ts = sorted(ts)
        return 0 if not ts else 1 + sum(b - a > time_tol for a, b in zip(ts, ts[1:], strict=False))

    def majority(tr: Track) -> tuple[Any, int]:
        counts: dict[Any, int] = {}
        for d in tr.detections:
            if d.target is not None:
                counts[d.target] = counts.get(d.target, 0) + 1
        if not counts:
            return None, 0
        best = max(counts.items(), key=lambda kv: (kv[1], -list(counts).index(kv[0])))
        return best

    def purity_of(group: list[Track]) -> float:
        num = den = 0
        for tr in group:
            who, n = majority(tr)
            if who is None:  # false alarms only: a false track, not in the purity
                continue
            num += n
            den += len(tr.detections)
        return num / den if den else 1.0

    estimated = [tr for tr in tracks if tr.n_times >= 2]
    confirmed = sorted(
        (tr for tr in tracks if tr.confirmed is not None), key=lambda tr: (tr.confirmed, tr.id)
    )
    false_tracks = duplicates = 0
    found: set[Any] = set()
    for tr in confirmed:
        who, n = majority(tr)
        if who is None or 2 * n <= len(tr.detections):
            false_tracks += 1
        elif who in found:
            duplicates += 1
        else:
            found.add(who)
    by_target: dict[Any, list[Detection]] = {}
    for d in dets:
        if d.target is not None:
            by_target.setdefault(d.target, []).append(d)
    missed = sum(
        1
        for tgt, ds in by_target.items()
        if n_times([d.time for d in ds]) >= k and tgt not in found
    )
    holder: dict[int, int] = {}
    for tr in tracks:
        for d in tr.detections:
            holder[id(d)] = tr.id
    swaps = 0
    for ds in by_target.values():
        ids = [holder[id(d)] for d in sorted(ds, key=lambda d: d.time) if id(d) in holder]
        swaps += sum(a != b for a, b in zip(ids, ids[1:], strict=False))
    fa_confirmed = sum(d.target is None for tr in confirmed for d in tr.detections)
    return AssociationMetrics(
        purity=purity_of(estimated),
        confirmed_purity=purity_of(confirmed),
        swaps=swaps,
        false_tracks=false_tracks,
        duplicate_tracks=duplicates,
        missed_targets=missed,
        n_tracks=len(tracks),
        n_confirmed=len(confirmed),
        n_targets=len(by_target),
        false_alarms=sum(d.target is None for d in dets),
        false_alarms_in_confirmed=fa_confirmed,
    )
