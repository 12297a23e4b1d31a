r"""Data association without ground truth: tracks from detections alone (layer 2).

The paper assumes "a data-association algorithm (such as [39, 12, 21])"
that groups the detections of each target, "subject to errors and false
alarms".  This module is one.  A detection (:class:`mpsensor.tracks.Detection`)
carries a time, a position and a sensor; the :class:`Associator` never reads
its ground-truth ``target``.  Only :func:`association_metrics` does, to score
an association against the hidden truth.

Model (sec. 2)
    A target moves on a straight line at a constant speed in
    ``[speed_min, speed_max]`` (the paper's :math:`V_{\tau,\min}`,
    :math:`V_{\tau,\max}`); a detection is its position plus isotropic
    Gaussian noise of standard deviation ``noise`` per coordinate, or a false
    alarm anywhere.  With ``t_start`` set, targets enter S through its
    boundary at or after ``t_start`` (the game's targets, ``t0 >= 0``).

Hypotheses
    Track-oriented, M-of-N initiation in the spirit of Stone Soup's
    ``MultiMeasurementInitiator``. A *hypothesis* is a set of detections that
    one target could have made. Each new detection that no confirmed track
    takes starts a hypothesis of its own and extends every hypothesis it is
    consistent with, while the hypothesis without it is kept: competing
    explanations live side by side while they are ambiguous. A set is
    *consistent* (:func:`consistent`, the tests of
    :mod:`~mpsensor.association.gates`) when its least-squares line fits
    within the noise, has an admissible speed, enters S (with ``t_start``) and
    moves into each sensor disk whose entry made a detection. Detections at
    one time (within ``time_tol``) count once toward ``k`` (sec. 2: detections
    "obtained at different moments in time"); in one track they must be one
    point within the noise.

Tracks
    The hypotheses that reach ``k`` detection times become *confirmed*
    tracks (``FULLY_OBSERVED``), chosen greedily, best first, among those
    that share no detection; they take their detections for good (every
    other hypothesis holding one is dropped).  Among the other hypotheses
    the associator reports a best set of disjoint ones (most detection
    times, then, with ``likelihood_ties``, the likelier of two-time
    hypotheses that share a detection (:mod:`~mpsensor.association.likelihood`),
    most detections, best fit, the one already reported, the oldest, or the
    newest with ``newer_wins_ties``) as the tentative tracks
    (``SEEN``, ``PARTIALLY_OBSERVED``).
    Later detections go first to the confirmed tracks: gated on the
    predicted position (Mahalanobis, :math:`\chi^2_2(P)`) and assigned with
    :func:`scipy.optimize.linear_sum_assignment`.  A confirmed track is
    re-fitted with :func:`mpsensor.tracks.fit_track` (``robust=True``,
    ``loss="l1"``, when there is noise; gate :math:`\sqrt{\chi^2_2(P)}\,\sigma`):
    detections the robust fit rejects leave it (``OVERTURNED``), and a track left with fewer
    than ``k`` times is tentative again.  Track ids are stable integers: a
    reported hypothesis keeps the id of the track whose detections it holds.

Deletion (Stone Soup's deleters)
    A track (and every hypothesis) whose line has left S by more than its
    uncertainty is deleted; so is a hypothesis of one detection time older
    than the longest a target can stay in S (``max_age``, from ``speed_min``).
    :meth:`Associator.delete` removes a track on request (a captured target,
    a pursuit given up).  The detections of a confirmed track that left S,
    and of a track deleted on request, are retired (no hypothesis uses them
    again); those of a tentative track that left S stay in the other
    hypotheses (it may have been a wrong grouping).

Negative evidence (:mod:`~mpsensor.association.silence`)
    Silence is an observation: a game gives the associator a
    :class:`SilenceModel` (``Associator(settings, silence=...)``) that
    counts the disk entries (entry model) or scans (scan model) a
    hypothesis' line implies, from its first detection to now, in which the
    sensor reported nothing (the game knows where its sensors were:
    :class:`mpsensor.sim.trail.SensorTrail`).  At every update each
    tentative hypothesis is weighed by :math:`(1 - p_\mathrm{detect})^n`
    (``p_detect`` of the settings): with ``p_detect = 1`` one silent entry
    refutes it; below ``min_silence_likelihood`` it is dropped; otherwise
    fewer silent entries rank it higher (after detection times and
    detections).  Without a model: positive evidence only.

Manoeuvres (:mod:`~mpsensor.association.legs`)
    A confirmed track is a sequence of straight legs (:attr:`Track.legs`);
    its estimate is its current leg's.  Detections no confirmed track took
    (at least two times after a leg's last detection) start a new leg of
    that track (``MANOEUVRED``) when one line does not explain them, they
    form a leg of admissible speed, that leg meets the old one at a change
    time in the gap (within the noise) and that change is
    ``manoeuvre_odds`` times likelier than an unrelated new target
    (continuity, the entry gate and the negative evidence).  A confirmed
    track deleted because its line left S is remembered for a while: a
    target that bounced at a wall comes back on its old id.  Setting
    ``manoeuvres=False``: one straight line per track.

Bounds
    At most ``max_hypotheses`` hypotheses are kept (the worst are pruned,
    counted in :attr:`AssociationUpdate.pruned`); each update costs
    :math:`O(H n)` for ``H`` hypotheses of at most ``n`` detections, plus
    the assignment of a batch to the confirmed tracks.
"""

from __future__ import annotations

from mpsensor.association.associator import Associator
from mpsensor.association.base import TrackerBase
from mpsensor.association.gates import Gates, consistent
from mpsensor.association.legs import ChangePoint, continuity
from mpsensor.association.metrics import AssociationMetrics, association_metrics
from mpsensor.association.mot import (
    Gospa,
    MotFrame,
    MotMetrics,
    gospa,
    mot_metrics,
    ospa,
)
from mpsensor.association.records import (
    LENGTH_RTOL,
    MAX_BATCH,
    AssociationResult,
    AssociationSettings,
    AssociationUpdate,
    Leg,
    Track,
    TrackChange,
    TrackEvent,
)
from mpsensor.association.silence import SilenceModel, silence_likelihood
from mpsensor.association.stream import associate_stream
from mpsensor.association.truth import GroundTruthAssociator

__all__ = [
    "LENGTH_RTOL",
    "MAX_BATCH",
    "AssociationMetrics",
    "AssociationResult",
    "AssociationSettings",
    "AssociationUpdate",
    "Associator",
    "ChangePoint",
    "Gates",
    "Gospa",
    "GroundTruthAssociator",
    "Leg",
    "MotFrame",
    "MotMetrics",
    "SilenceModel",
    "Track",
    "TrackChange",
    "TrackEvent",
    "TrackerBase",
    "associate_stream",
    "association_metrics",
    "consistent",
    "continuity",
    "gospa",
    "mot_metrics",
    "ospa",
    "silence_likelihood",
]
