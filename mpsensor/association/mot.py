r"""The standard multi-target tracking metrics (layer 2): OSPA, GOSPA, track metrics.

Set distances between the true target positions and the estimated track
positions at one time, with cut-off ``c`` (metres, default 1 m) and order
``p`` (default 2):

OSPA (Schuhmacher, Vo & Vo 2008), :func:`ospa`
    For ``m <= n`` points (swap the sets otherwise)
    :math:`\bigl(\frac1n(\min_\pi \sum_{i\le m} d_c(x_i, y_{\pi(i)})^p
    + c^p (n - m))\bigr)^{1/p}`, :math:`d_c = \min(d, c)`; 0 for two empty
    sets, ``c`` for an empty set against a non-empty one.
GOSPA (Rahmathullah, García-Fernández & Svensson 2017, :math:`\alpha = 2`), :func:`gospa`
    :math:`\bigl(\min_\gamma \sum_{(i,j)\in\gamma} d(x_i, y_j)^p
    + \frac{c^p}{2}(|X| + |Y| - 2|\gamma|)\bigr)^{1/p}` over the partial
    assignments :math:`\gamma` whose pairs are closer than ``c``: the
    localisation part (the assigned pairs), the missed part
    (:math:`c^p/2` per true point left out) and the false part
    (:math:`c^p/2` per estimate left out); it is not normalised by the set
    size.

The optimal assignment is :func:`scipy.optimize.linear_sum_assignment` on
:math:`\min(d, c)^p`; a pair at ``d >= c`` costs as much as one miss plus
one false estimate and is counted as those.

Track metrics of a game (:func:`mot_metrics`)
    *Purity* of a track: the fraction of its detections made by its dominant
    target (the one that made most; false alarms are nobody's), averaged
    over the tracks with at least 2 detections that hold one of a target.
    *Completeness* of a target: the fraction of its distinct detection times
    at which one of its detections is held by a track whose dominant target
    it is, averaged over the targets with a detection.  Both are 1.0 when
    there is nothing to average.  *Identity switches* (CLEAR MOT, Bernardin
    & Stiefelhagen 2008): at every sampled time the true targets are matched
    to the tracks by the GOSPA assignment (pairs closer than ``c``); a
    switch is counted when a target is matched to a track other than the one
    it was last matched to (the previous frame's matches are not carried
    over).  *Fragmentations* (Li, Huang & Nevatia 2009): over the sampled
    times at which a target is present, the times its matched status goes
    from matched to unmatched and is later matched again.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpsensor._validation import check_positive, fail
from mpsensor.association.records import Track, check_records
from mpsensor.tracks import Detection, distinct_times

__all__ = [
    "CUTOFF",
    "ORDER",
    "Gospa",
    "MotFrame",
    "MotMetrics",
    "gospa",
    "mot_metrics",
    "ospa",
]

CUTOFF = 1.0
"""Default cut-off ``c`` of OSPA and GOSPA, metres."""
ORDER = 2.0
"""Default order ``p`` of OSPA and GOSPA."""


@dataclass(frozen=True)
class Gospa:
    """GOSPA between two point sets and its decomposition (:func:`gospa`).

    Attributes
    ----------
    distance : float
        GOSPA, metres.
    localisation, missed, false : float
        The three parts of ``distance ** p``, m^p: the assigned pairs'
        :math:`\\sum d^p`, :math:`c^p/2` per missed true point, :math:`c^p/2`
        per false estimate (``distance = (localisation + missed + false) ** (1/p)``).
    n_missed, n_false : int
        True points and estimates left unassigned.
    pairs : tuple of (int, int)
        The assigned ``(truth index, estimate index)`` pairs (``d < c``).
    """

    distance: float
    localisation: float
    missed: float
    false: float
    n_missed: int
    n_false: int
    pairs: tuple[tuple[int, int], ...] = ()


@dataclass(frozen=True, eq=False)
class MotFrame:
    """The true and estimated positions at one time (input of :func:`mot_metrics`).

    Attributes
    ----------
    time : float
        s.
    truth_ids : tuple
        The targets present.
    truth : ndarray, shape (n, 2)
        Their positions, m.
    track_ids : tuple of int
        The tracks with an estimate.
    estimates : ndarray, shape (m, 2)
        Their estimated positions, m.
    """

    time: float
    truth_ids: tuple[Any, ...]
    truth: np.ndarray
    track_ids: tuple[int, ...]
    estimates: np.ndarray


@dataclass(frozen=True)
class MotMetrics:
    """The standard tracking metrics of a game (:func:`mot_metrics`; module docstring).

    Attributes
    ----------
    cutoff, order : float
        ``c`` (m) and ``p`` of OSPA and GOSPA.
    ospa, gospa : float
        Means over the sampled times, m (0 with no time).
    gospa_localisation, gospa_missed, gospa_false : float
        Means over the sampled times of the parts of ``gospa ** p``, m^p.
    purity : float
        Mean purity of the tracks with at least 2 detections holding one of a target.
    completeness : float
        Mean completeness of the targets with a detection.
    id_switches, fragmentations : int
        Over the targets and the sampled times.
    n_frames : int
        Sampled times.
    """

    cutoff: float
    order: float
    ospa: float
    gospa: float
    gospa_localisation: float
    gospa_missed: float
    gospa_false: float
    purity: float
    completeness: float
    id_switches: int
    fragmentations: int
    n_frames: int


def _points(name: str, x: Any) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        fail(name, "must be an array of points, shape (n, 2)", x)
    if a.size == 0:
        return np.zeros((0, 2))
    if a.ndim != 2 or a.shape[1] != 2 or not np.all(np.isfinite(a)):
        fail(name, "must be finite points, shape (n, 2)", x)
    return a


def _assign(x: np.ndarray, y: np.ndarray, c: float, p: float) -> tuple[np.ndarray, list]:
    """(distances of the optimal pairs under min(d, c)^p, the pairs)."""
    if len(x) == 0 or len(y) == 0:
        return np.zeros(0), []
    d = np.linalg.norm(x[:, None, :] - y[None, :, :], axis=2)
    rows, cols = _linear_sum_assignment(np.minimum(d, c) ** p)
    return d[rows, cols], list(zip(rows.tolist(), cols.tolist(), strict=True))


def _check_cp(c: float, p: float) -> tuple[float, float]:
    c = check_positive("c", c)
    p = check_positive("p", p)
    if p < 1:
        fail("p", "must be >= 1", p)
    return c, p


def ospa(truth: Any, estimates: Any, *, c: float = CUTOFF, p: float = ORDER) -> float:
    """OSPA distance between two point sets (module docstring).

    Parameters
    ----------
    truth, estimates : array_like, shape (n, 2) and (m, 2)
        Points, m.
    c : float, optional
        Cut-off, m (default 1).
    p : float, optional
        Order, >= 1 (default 2).

    Returns
    -------
    float
        m, in ``[0, c]``.
    """
    c, p = _check_cp(c, p)
    return _both(_points("truth", truth), _points("estimates", estimates), c, p)[0]


def gospa(truth: Any, estimates: Any, *, c: float = CUTOFF, p: float = ORDER) -> Gospa:
    """GOSPA (``alpha = 2``) between two point sets and its parts (module docstring).

    Parameters
    ----------
    truth, estimates : array_like, shape (n, 2) and (m, 2)
        True points and estimates, m.
    c : float, optional
        Cut-off, m (default 1).
    p : float, optional
        Order, >= 1 (default 2).

    Returns
    -------
    Gospa
    """
    c, p = _check_cp(c, p)
    return _both(_points("truth", truth), _points("estimates", estimates), c, p)[1]


def _both(x: np.ndarray, y: np.ndarray, c: float, p: float) -> tuple[float, Gospa]:
    """(OSPA, GOSPA) from one optimal assignment (the same problem for both)."""
    d, pairs = _assign(x, y, c, p)
    n = max(len(x), len(y))
    o = (
        ((float(np.sum(np.minimum(d, c) ** p)) + c**p * (n - len(d))) / n) ** (1.0 / p)
        if n
        else 0.0
    )
    kept = [pair for dist, pair in zip(d, pairs, strict=True) if dist < c]
    loc = float(sum(dist**p for dist in d if dist < c))
    n_missed, n_false = len(x) - len(kept), len(y) - len(kept)
    missed, false = c**p / 2 * n_missed, c**p / 2 * n_false
    return o, Gospa(
        distance=(loc + missed + false) ** (1.0 / p),
        localisation=loc,
        missed=missed,
        false=false,
        n_missed=n_missed,
        n_false=n_false,
        pairs=tuple(kept),
    )


def _dominant(tr: Track) -> tuple[Any, int]:
    """(dominant target, its detections) of a track; (None, 0): false alarms only.
    Ties: the target detected first."""
    counts: dict[Any, int] = {}
    for d in tr.detections:
        if d.target is not None:
            counts[d.target] = counts.get(d.target, 0) + 1
    if not counts:
        return None, 0
    order = list(counts)
    return max(counts.items(), key=lambda kv: (kv[1], -order.index(kv[0])))


def _purity_completeness(
    tracks: list[Track], dets: list[Detection], time_tol: float
) -> tuple[float, float]:
    purities, owner = [], {}
    for tr in tracks:
        who, n = _dominant(tr)
        if who is not None and len(tr.detections) >= 2:
            purities.append(n / len(tr.detections))
        for d in tr.detections:
            owner[id(d)] = who
    by_target: dict[Any, list[Detection]] = {}
    for d in dets:
        if d.target is not None:
            by_target.setdefault(d.target, []).append(d)
    complete = []
    for tgt, ds in by_target.items():
        every = distinct_times([d.time for d in ds], time_tol).size
        held = [d.time for d in ds if id(d) in owner and owner[id(d)] == tgt]
        covered = distinct_times(held, time_tol).size if held else 0
        complete.append(covered / every)
    purity = float(np.mean(purities)) if purities else 1.0
    return purity, (float(np.mean(complete)) if complete else 1.0)


def _identity(matches: list[dict[Any, int]], present: list[set[Any]]) -> tuple[int, int]:
    """(identity switches, fragmentations) of the per-frame matches."""
    last: dict[Any, int] = {}
    switches = 0
    status: dict[Any, list[bool]] = {}
    for match, here in zip(matches, present, strict=True):
        for tgt in here:
            status.setdefault(tgt, []).append(tgt in match)
        for tgt, trk in match.items():
            if tgt in last and last[tgt] != trk:
                switches += 1
            last[tgt] = trk
    frags = 0
    for seq in status.values():
        seen = False
        for prev, cur in zip(seq, seq[1:], strict=False):
            seen |= prev
            frags += seen and not prev and cur
    return switches, int(frags)


def mot_metrics(
    frames: Sequence[MotFrame],
    tracks: Sequence[Track],
    detections: Sequence[Detection],
    *,
    c: float = CUTOFF,
    p: float = ORDER,
    time_tol: float = 1e-9,
) -> MotMetrics:
    """The standard tracking metrics of a game (module docstring).

    Parameters
    ----------
    frames : sequence of MotFrame
        The true and estimated positions at the sampled times.
    tracks : sequence of Track
        Every track of the game, their detections carrying their true ``target``.
    detections : sequence of Detection
        The whole stream, with the truth.
    c : float, optional
        Cut-off of OSPA and GOSPA, m (default 1).
    p : float, optional
        Order of OSPA and GOSPA, >= 1 (default 2).
    time_tol : float, optional
        Detection times closer than this are one time, s.

    Returns
    -------
    MotMetrics
    """
    c, p = _check_cp(c, p)
    time_tol = check_positive("time_tol", time_tol, allow_zero=True)
    frames = check_records("frames", frames, MotFrame)
    tracks = check_records("tracks", tracks, Track)
    dets = check_records("detections", detections, Detection)
    o, g = [], []
    matches: list[dict[Any, int]] = []
    for f in frames:
        one, res = _both(_points("truth", f.truth), _points("estimates", f.estimates), c, p)
        o.append(one)
        g.append(res)
        matches.append({f.truth_ids[i]: f.track_ids[j] for i, j in res.pairs})
    switches, frags = _identity(matches, [set(f.truth_ids) for f in frames])
    purity, completeness = _purity_completeness(tracks, dets, time_tol)

    def mean(vals: list[float]) -> float:
        return float(np.mean(vals)) if vals else 0.0

    return MotMetrics(
        cutoff=c,
        order=p,
        ospa=mean(o),
        gospa=mean([r.distance for r in g]),
        gospa_localisation=mean([r.localisation for r in g]),
        gospa_missed=mean([r.missed for r in g]),
        gospa_false=mean([r.false for r in g]),
        purity=purity,
        completeness=completeness,
        id_switches=switches,
        fragmentations=frags,
        n_frames=len(frames),
    )


def _linear_sum_assignment(cost):  # noqa: ANN001, ANN202 - scipy's, imported when first needed
    """:func:`scipy.optimize.linear_sum_assignment` (scipy.optimize costs a
    second at start-up, so it is imported on the first assignment)."""
    from scipy.optimize import linear_sum_assignment as lsa

    return lsa(cost)
