"""A whole stream of detections associated batch by batch: :func:`associate_stream` (layer 2)."""

from __future__ import annotations

import time as _time
from collections.abc import Iterable

from mpsensor._validation import check_instance
from mpsensor.association.associator import Associator
from mpsensor.association.records import (
    AssociationResult,
    AssociationSettings,
    AssociationUpdate,
    check_records,
)
from mpsensor.association.truth import GroundTruthAssociator
from mpsensor.status import SolverStats, Status
from mpsensor.tracks import Detection

__all__ = ["associate_stream"]


def associate_stream(
    detections: Iterable[Detection],
    settings: AssociationSettings,
    *,
    ground_truth: bool = False,
) -> AssociationResult:
    """Associate a stream of detections (sorted by time; ties are one batch).

    Parameters
    ----------
    detections : iterable of Detection
    settings : AssociationSettings
    ground_truth : bool, optional
        Use :class:`GroundTruthAssociator` (the truth) instead.

    Returns
    -------
    AssociationResult

    Examples
    --------
    >>> from mpsensor.tracks import Detection
    >>> dets = [Detection(t, (0.5 * t, 5.0), i, target=0) for i, t in enumerate((2.0, 4.0, 6.0))]
    >>> dets.append(Detection(3.0, (9.0, 9.0), 3))  # a false alarm
    >>> s = AssociationSettings(k=3, speed_min=0.2, speed_max=1.0, side=10.0)
    >>> res = associate_stream(dets, s)
    >>> [(t.id, str(t.state), t.n_times) for t in res.tracks]
    [(1, 'fully_observed', 3), (2, 'seen', 1)]
    >>> from mpsensor.association import association_metrics
    >>> association_metrics(res.tracks, dets, k=3).purity
    1.0
    """
    check_instance("settings", settings, AssociationSettings)
    check_instance("ground_truth", ground_truth, bool)
    dets = check_records("detections", detections, Detection)
    start = _time.perf_counter()
    assoc: Associator | GroundTruthAssociator
    assoc = GroundTruthAssociator(settings) if ground_truth else Associator(settings)
    order = sorted(range(len(dets)), key=lambda i: (dets[i].time, i))
    updates: list[AssociationUpdate] = []
    most, batch = 0, []
    for i in order:
        if batch and dets[i].time - batch[0].time > settings.time_tol:
            updates.append(assoc.update(batch))
            most = max(most, getattr(assoc, "n_hypotheses", 0))
            batch = []
        batch.append(dets[i])
    if batch:
        updates.append(assoc.update(batch))
        most = max(most, getattr(assoc, "n_hypotheses", 0))
    pruned = sum(u.pruned for u in updates)
    status = Status.LIMIT_REACHED if pruned else Status.OPTIMAL
    what = "ground truth" if ground_truth else "association"
    message = f"{what} of {len(dets)} detections in {len(updates)} updates"
    if pruned:
        message += f"; {pruned} hypotheses pruned (max_hypotheses = {settings.max_hypotheses})"
    stats = SolverStats(
        "mpsensor.association",
        len(updates),
        _time.perf_counter() - start,
        {"pruned": pruned, "most_hypotheses": most},
    )
    return AssociationResult(
        assoc.final_tracks, tuple(updates), status=status, message=message, stats=stats
    )
