r"""Detections, track states and straight-line track estimates (sec. 2, layer 2).

Track-before-detect (sec. 2, Definitions 2.2-2.4)
    A target is *positively detected* once its track has been estimated from
    at least ``k`` detections obtained at different times.  The number ``l``
    of detections at distinct times (:func:`distinct_times`) classifies a
    track (:func:`track_state`):

    ======================  ===============  =================================
    state                   detections       paper
    ======================  ===============  =================================
    ``UNOBSERVED``          ``l = 0``        Def. 2.2
    ``SEEN``                ``l = 1``        not classified by Def. 2.3
    ``PARTIALLY_OBSERVED``  ``2 <= l < k``   Def. 2.3
    ``FULLY_OBSERVED``      ``l >= k``       Def. 2.4
    ======================  ===============  =================================

    Def. 2.3 leaves ``l = 1`` unclassified; such tracks are
    "unobserved-but-seen" (docs/DESIGN.md sec. 2): they are kept, since the single
    detection feeds the track estimate.  Def. 2.4 asks for ``k > 2`` while the
    placement and Scenario 2 use ``k = 2``: every ``k >= 2`` is supported
    (with ``k = 2`` no track is ever partially observed).

Data association
    The paper assumes a data-association algorithm ("such as [39, 12, 21]").
    :mod:`mpsensor.association` is one that never reads the ground truth;
    :func:`associate` here groups simulated detections by the ground truth
    they carry (:attr:`Detection.target`), for comparisons and metrics.

Track estimate (:func:`fit_track`)
    Constant-velocity model :math:`p(t) = p_0 + v\,(t - t_\mathrm{ref})`,
    fitted to timed positions by least squares (``numpy.linalg.lstsq``) or,
    against false alarms, by a robust convex fit (Huber or L1 loss of the
    Euclidean residual norms, cvxpy + Clarabel) followed by gating and a
    least-squares refit on the inliers.  The reference time
    :math:`t_\mathrm{ref}` is the **mean** of the times of the detections
    used in the final fit, which makes :math:`p_0` their centroid and the
    estimates of :math:`p_0` and :math:`v` uncorrelated.

Solver statuses
    cvxpy's status is mapped by :func:`mpsensor.status.from_cvxpy` (the one
    map, :data:`mpsensor.status.CVXPY_STATUS_MAP`); the independent check
    of the solver's answer (:data:`OBJECTIVE_RTOL`, :data:`OBJECTIVE_ATOL`)
    may only downgrade that status.  A routine solver failure is reported
    through :class:`~mpsensor.status.Status` in the result, never raised;
    only misuse (bad arguments) raises
    :class:`~mpsensor.errors.InvalidArgumentError`, naming the argument.

Modules, one algorithm family each: :mod:`~mpsensor.tracks.detections`
(:class:`Detection`, :class:`DiskEntry`, :func:`associate`),
:mod:`~mpsensor.tracks.states` (:class:`TrackState`, :func:`distinct_times`,
the one rule of distinct detection times, and :func:`track_state`),
:mod:`~mpsensor.tracks.estimate` (:class:`TrackEstimate`, :class:`TrackRay`),
:mod:`~mpsensor.tracks.lines` (the least-squares line and its gating),
:mod:`~mpsensor.tracks.robust` (the robust solve and its :class:`Loss`) and
:mod:`~mpsensor.tracks.fit` (:func:`fit_track`).
"""

from __future__ import annotations

from mpsensor.tracks.detections import (
    Detection,
    DetectionArrays,
    DiskEntry,
    associate,
    detection_arrays,
)
from mpsensor.tracks.estimate import TrackEstimate, TrackRay
from mpsensor.tracks.fit import fit_track
from mpsensor.tracks.lines import GATE_FACTOR, GATE_FLOOR, MAD_SCALE, MAX_GATING_ROUNDS
from mpsensor.tracks.robust import HUBER_DELTA_FLOOR, OBJECTIVE_ATOL, OBJECTIVE_RTOL, Loss
from mpsensor.tracks.states import TrackState, distinct_times, track_state

__all__ = [
    "GATE_FACTOR",
    "GATE_FLOOR",
    "HUBER_DELTA_FLOOR",
    "MAD_SCALE",
    "MAX_GATING_ROUNDS",
    "OBJECTIVE_ATOL",
    "OBJECTIVE_RTOL",
    "Detection",
    "DetectionArrays",
    "DiskEntry",
    "Loss",
    "TrackEstimate",
    "TrackRay",
    "TrackState",
    "associate",
    "detection_arrays",
    "distinct_times",
    "fit_track",
    "track_state",
]
