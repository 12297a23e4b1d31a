"""Detections, track states and straight-line track estimates (sec. 2, layer 2).

A target is *positively detected* once its track has been estimated from at
least ``k`` detections at distinct times (:func:`distinct_times`,
:func:`track_state`, Definitions 2.2-2.4).  Def. 2.3 leaves one detection
unclassified: such a track is ``SEEN`` ("unobserved-but-seen",
docs/DESIGN.md sec. 2) and kept, since the detection feeds the track
estimate.  Def. 2.4 asks for ``k > 2`` while the placement and Scenario 2 use
``k = 2``: every ``k >= 2`` is supported.

The paper assumes a data-association algorithm ("such as [39, 12, 21]"):
:mod:`mpsensor.association` is one that never reads the ground truth;
:func:`associate` groups detections by the ground truth they carry
(:attr:`Detection.target`), for comparisons and metrics.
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
