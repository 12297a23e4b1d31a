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
    map, re-exported here as :data:`CVXPY_STATUS_MAP`); the independent check
    of the solver's answer (:data:`OBJECTIVE_RTOL`, :data:`OBJECTIVE_ATOL`)
    may only downgrade that status.  A routine solver failure is reported
    through :class:`~mpsensor.status.Status` in the result, never raised;
    only misuse (bad arguments) raises
    :class:`~mpsensor.errors.InvalidArgumentError`, naming the argument.

The module is one concept (detections, their track states and the
straight-line fit of a track); it exceeds ~600 lines because the fit is one
algorithm family (least squares, the robust Huber/L1 solve with its
verification, gating) that is documented where it is written.
"""

from __future__ import annotations

import math
import time as _time
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any, Literal, NamedTuple

import numpy as np

from mpsensor._validation import (
    check_choice,
    check_id,
    check_instance,
    check_int,
    check_points,
    check_positive,
    check_times,
    fail,
    is_number,
)
from mpsensor.geometry import clip_line
from mpsensor.status import CVXPY_STATUS_MAP as CVXPY_STATUS_MAP  # re-export, issue 10
from mpsensor.status import SolverResult, SolverStats, Status, from_cvxpy

__all__ = [
    "Detection",
    "DiskEntry",
    "DetectionArrays",
    "TrackEstimate",
    "TrackRay",
    "TrackState",
    "associate",
    "detection_arrays",
    "distinct_times",
    "fit_track",
    "track_state",
]

Loss = Literal["huber", "l1"]
LOSSES: tuple[str, ...] = ("huber", "l1")

#: Consistency constant of the MAD for a Gaussian (1 / Phi^-1(3/4)).
MAD_SCALE = 1.4826

#: Default gate, in robust scale units: ``gate = GATE_FACTOR * MAD_SCALE * MAD``.
GATE_FACTOR = 3.0

#: Floor of the default Huber threshold, relative to the data scale.
HUBER_DELTA_FLOOR = 1e-6

#: Floor of the default gate, relative to the data scale.
GATE_FLOOR = 1e-5

#: Most least-squares refits of the gating loop.
MAX_GATING_ROUNDS = 10

#: Tolerances of the independent check of a solver's objective value: relative,
#: and absolute per detection in the scaled problem (unit RMS data), a little
#: above Clarabel's default duality-gap tolerances (1e-8).
OBJECTIVE_RTOL = 1e-4
OBJECTIVE_ATOL = 1e-7

# CVXPY_STATUS_MAP (imported above) is mpsensor.status.CVXPY_STATUS_MAP, the one
# map of cvxpy statuses, kept importable from here.


# --------------------------------------------------------------------------
# Detections and track states
# --------------------------------------------------------------------------


def _check_position(value: Any, name: str = "position") -> tuple[float, float]:
    """A finite point ``(x, y)``: exactly two numbers (not an array of points)."""
    if isinstance(value, str | bytes):
        fail(name, "must be a sequence of 2 numbers (x, y)", value)
    try:
        pos = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        fail(name, "must be a sequence of 2 numbers (x, y)", value)
    if pos.shape != (2,):
        fail(name, "must be a sequence of 2 numbers (x, y)", value)
    if not np.all(np.isfinite(pos)):
        fail(name, "must be finite", value)
    return float(pos[0]), float(pos[1])


@dataclass(frozen=True)
class DiskEntry:
    r"""How a sensor's disk moved when a target entered it (:attr:`Detection.entry`).

    A detection made *at the entry* of a target into the disk tells more than
    a position: the target's velocity relative to the disk points into it,
    :math:`(v - u) \cdot (c - z) \ge 0` (``z`` the detection, ``c`` the centre,
    ``u`` its velocity).  :mod:`mpsensor.association` gates on it.

    Attributes
    ----------
    centre : tuple of float, length 2
        Centre of the disk at the detection time, metres.
    velocity : tuple of float, length 2
        Velocity of the disk (of the sensor) then, m/s; ``(0, 0)`` for a static
        sensor.
    """

    centre: tuple[float, float]
    velocity: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _check_position(self.centre, "centre"))
        object.__setattr__(self, "velocity", _check_position(self.velocity, "velocity"))


@dataclass(frozen=True)
class Detection:
    """One timed position measurement of a target by a sensor.

    Attributes
    ----------
    time : float
        Time of the detection, seconds, finite and ``>= 0``.
    position : tuple of float, length 2
        Measured target position ``(x, y)``, metres (stored as a tuple of
        floats, so that detections are hashable and compare by value).
    sensor : int or str
        Id of the sensor that made the detection.
    target : int, str or None
        Ground-truth id of the target (simulations); ``None`` for a detection
        that belongs to no target (a false alarm).  Only :func:`associate`
        (ground truth) and the metrics of :mod:`mpsensor.association` read
        it; the associator never does.
    entry : DiskEntry or None
        Set when the detection was reported as the target entering the
        sensor's disk (the entry detection model); ``None`` otherwise (a scan,
        a target that appeared inside the disk).
    """

    time: float
    position: tuple[float, float]
    sensor: int | str
    target: int | str | None = None
    entry: DiskEntry | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "time", check_positive("time", self.time, allow_zero=True))
        object.__setattr__(self, "position", _check_position(self.position))
        object.__setattr__(self, "sensor", check_id("sensor", self.sensor))
        object.__setattr__(self, "target", check_id("target", self.target, optional=True))
        if self.entry is not None:
            check_instance("entry", self.entry, DiskEntry, "DiskEntry or None")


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

    def __str__(self) -> str:
        return self.value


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


def _check_detections(detections: Iterable[Any]) -> list[Detection]:
    out = list(detections)
    for i, d in enumerate(out):
        if not isinstance(d, Detection):
            fail(f"detections[{i}]", "must be a Detection", d)
    return out


def associate(
    detections: Iterable[Detection], *, include_unassigned: bool = False
) -> dict[int | str | None, list[Detection]]:
    """Group detections by their ground-truth target.

    The paper assumes a data-association algorithm; mpsensor's simulations
    use the ground truth instead (:attr:`Detection.target`).

    Parameters
    ----------
    detections : iterable of Detection
    include_unassigned : bool, optional
        Also return the detections with ``target=None`` under the key
        ``None`` (default: they are dropped).

    Returns
    -------
    dict
        Target id -> its detections sorted by time (ties keep the input
        order); keys in order of first appearance.
    """
    check_instance("include_unassigned", include_unassigned, bool)
    groups: dict[int | str | None, list[Detection]] = {}
    for d in _check_detections(detections):
        if d.target is None and not include_unassigned:
            continue
        groups.setdefault(d.target, []).append(d)
    return {key: sorted(group, key=lambda d: d.time) for key, group in groups.items()}


class DetectionArrays(NamedTuple):
    """Times and positions of detections (:func:`detection_arrays`).

    Attributes
    ----------
    times : ndarray, shape (n,)
        Seconds.
    positions : ndarray, shape (n, 2)
        Metres.
    """

    times: np.ndarray
    positions: np.ndarray


def detection_arrays(detections: Sequence[Detection]) -> DetectionArrays:
    """Times and positions of detections, as arrays for :func:`fit_track`.

    Parameters
    ----------
    detections : sequence of Detection, length n

    Returns
    -------
    DetectionArrays
        ``(times, positions)``: shapes ``(n,)`` (s) and ``(n, 2)`` (m).
    """
    dets = _check_detections(detections)
    times = np.array([d.time for d in dets], dtype=float)
    positions = np.array([d.position for d in dets], dtype=float).reshape(-1, 2)
    return DetectionArrays(times, positions)


# --------------------------------------------------------------------------
# Track estimate
# --------------------------------------------------------------------------


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=a.dtype, copy=True)
    a.setflags(write=False)
    return a


class TrackRay(NamedTuple):
    """An estimated track as the paper's ray (:meth:`TrackEstimate.ray`).

    Attributes
    ----------
    entry : ndarray, shape (2,)
        Where the line enters ``S`` moving forwards in time, metres.
    direction : ndarray, shape (2,)
        Unit vector of the velocity.
    """

    entry: np.ndarray
    direction: np.ndarray


@dataclass(frozen=True, eq=False)
class TrackEstimate(SolverResult):
    r"""Straight-line, constant-velocity estimate of a target track.

    The estimated position at time ``t`` is
    :math:`p(t) = p_0 + v\,(t - t_\mathrm{ref})`.  A
    :class:`~mpsensor.status.SolverResult`: ``status``, ``message`` and
    ``stats`` are keyword-only.  Estimates compare by identity (their fields
    are arrays).

    Attributes
    ----------
    t_ref : float
        Reference time, seconds: the mean of the times of the detections used
        in the final fit.
    position : ndarray, shape (2,)
        :math:`p_0`, the estimated position at ``t_ref``, metres.
    velocity : ndarray, shape (2,)
        :math:`v`, metres per second.
    covariance : ndarray, shape (4, 4)
        Covariance of ``(x0, y0, vx, vy)`` (m^2, m^2/s, m^2/s^2) of the final
        least-squares fit: :math:`\hat\sigma^2 (A^\top A)^{-1} \otimes I_2`
        with :math:`A = [1, t_i - t_\mathrm{ref}]` over the inliers and
        :math:`\hat\sigma^2 = \sum_i \lVert r_i\rVert^2 / \mathrm{dof}` (isotropic
        noise, the same in x and y).  All zeros when ``dof == 0`` (exact fit).
        After gating it ignores the selection of the inliers.
    residual_rms : float
        :math:`\sqrt{\mathrm{mean}\,\lVert r_i\rVert^2}` over the inliers, metres.
    inliers : ndarray of bool, shape (n,)
        Detections used in the final fit (all ``True`` without gating).
    dof : int
        Degrees of freedom of the residual variance, ``2 n_inliers - 4``.
    method : {"lstsq", "huber", "l1"}
        Estimator requested.
    status : Status
        ``OPTIMAL`` for least squares and for a verified robust solve;
        otherwise the robust solve's outcome, in which case the estimate is the
        plain least-squares fit (see :func:`fit_track`).
    message : str
        What was done, in words.
    stats : SolverStats
        Solver statistics; ``extra`` holds, where they apply, ``cvxpy_status``,
        ``objective`` (of the scaled problem), ``huber_delta`` and ``gate``
        (metres) and ``n_outliers``.
    heading : float
        ``atan2(vy, vx)``, radians (0 for a stationary estimate).
    speed : float
        ``|v|``, metres per second.
    n_detections : int
        Number ``n`` of detections given to the fit.
    """

    t_ref: float
    position: np.ndarray
    velocity: np.ndarray
    covariance: np.ndarray
    residual_rms: float
    inliers: np.ndarray
    dof: int
    method: str
    heading: float = field(init=False)
    speed: float = field(init=False)
    n_detections: int = field(init=False)

    # identity semantics, not the core's field-wise comparison (arrays)
    __eq__ = object.__eq__
    __hash__ = object.__hash__

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "position", _readonly(np.asarray(self.position, dtype=float).reshape(2)))
        set_(self, "velocity", _readonly(np.asarray(self.velocity, dtype=float).reshape(2)))
        set_(self, "covariance", _readonly(np.asarray(self.covariance, dtype=float).reshape(4, 4)))
        set_(self, "inliers", _readonly(np.asarray(self.inliers, dtype=bool).reshape(-1)))
        set_(self, "status", Status(self.status))
        vx, vy = (float(c) for c in self.velocity)
        set_(self, "heading", math.atan2(vy, vx))
        set_(self, "speed", math.hypot(vx, vy))
        set_(self, "n_detections", int(self.inliers.size))

    def position_at(self, t: float | np.ndarray) -> np.ndarray:
        """Estimated position at time(s) ``t``.

        Parameters
        ----------
        t : float or array_like, shape (m,)
            Times, seconds.

        Returns
        -------
        ndarray, shape (2,) or (m, 2)
            Positions, metres.
        """
        try:
            tt = np.asarray(t, dtype=float)
        except (TypeError, ValueError, OverflowError):
            fail("t", "must be a number or an array of numbers", t)
        return self.position + (tt - self.t_ref)[..., None] * self.velocity

    def _clip(self, side: float) -> tuple[np.ndarray, np.ndarray] | None:
        side = check_positive("side", side)
        if self.speed == 0.0:
            return None
        clipped = clip_line(self.position, self.velocity / self.speed, side)
        return None if clipped is None else (clipped[0], clipped[1])

    def ray(self, side: float) -> TrackRay | None:
        """The estimated track as the paper's ray: entry point and heading.

        Parameters
        ----------
        side : float
            Side length ``L`` of the workspace ``S = [0, L]^2``, metres.

        Returns
        -------
        TrackRay or None
            ``(entry, direction)``: ``entry`` (2,), metres, the point of the
            boundary of S where the estimated line enters S moving forwards
            in time (:func:`mpsensor.geometry.clip_line`; exactly on a side);
            ``direction`` (2,), the unit vector of the velocity.  ``None`` if
            the line misses S or the estimate is stationary.
        """
        ends = self._clip(side)
        if ends is None:
            return None
        return TrackRay(ends[0], self.velocity / self.speed)

    def chord(self, side: float) -> np.ndarray | None:
        """Segment of the estimated line inside ``S = [0, side]^2``.

        Parameters
        ----------
        side : float
            Side length ``L``, metres.

        Returns
        -------
        ndarray, shape (2, 2) or None
            Rows: entry and exit points (in the direction of motion), metres;
            they coincide if the line only touches a corner.  ``None`` if the
            line misses S or the estimate is stationary.
        """
        ends = self._clip(side)
        if ends is None:
            return None
        return np.vstack(ends)


def _loss_value(norms: np.ndarray, loss: str, delta: float) -> float:
    """Robust objective recomputed in numpy (cvxpy's huber: u^2 | 2 M u - M^2)."""
    if loss == "l1":
        return float(np.sum(norms))
    quad = norms <= delta
    return float(np.sum(np.where(quad, norms**2, 2.0 * delta * norms - delta**2)))


def _lstsq(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """LS coefficients ``theta`` (2, 2) of ``y ~ x @ theta``; x (n, 2), y (n, 2)."""
    return np.linalg.lstsq(x, y, rcond=None)[0]


class _Robust(NamedTuple):
    """Outcome of :func:`_solve_robust` (scaled coordinates)."""

    theta: np.ndarray | None  # (2, 2) coefficients, None if abandoned
    status: Status
    message: str
    extra: dict[str, Any]
    iterations: int


def _solve_robust(
    x: np.ndarray,
    y: np.ndarray,
    loss: str,
    delta: float,
    solver_options: Mapping[str, Any],
    theta_start: np.ndarray,
) -> _Robust:
    """Robust fit in scaled coordinates, its status mapped by :func:`from_cvxpy`.

    The independent check of the answer (finite point, objective recomputed
    in numpy) may only downgrade that status, to ``SOLVER_ERROR``.
    """
    import cvxpy as cp  # lazy: only robust fits need cvxpy

    theta = cp.Variable((2, 2))
    norms = cp.norm(y - x @ theta, 2, axis=1)
    if loss == "huber":
        objective = cp.sum(cp.huber(norms, delta))
    else:
        objective = cp.sum(norms)
    problem = cp.Problem(cp.Minimize(objective))
    extra: dict[str, Any] = {}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # reported through Status instead
            problem.solve(solver=cp.CLARABEL, **dict(solver_options))
    except cp.error.SolverError as exc:
        extra["cvxpy_status"] = "solver_error"
        return _Robust(None, Status.SOLVER_ERROR, f"Clarabel failed: {exc}", extra, 0)
    stats = problem.solver_stats
    iters = int(stats.num_iters) if stats is not None and stats.num_iters is not None else 0
    cvx_status = str(problem.status)
    extra["cvxpy_status"] = cvx_status
    status = from_cvxpy(cvx_status)

    def abandon(status: Status, why: str) -> _Robust:
        return _Robust(None, status, f"Clarabel returned {cvx_status!r} {why}", extra, iters)

    if not status.ok:
        return abandon(status, f"after {iters} iterations")
    value = theta.value
    reported = problem.value
    extra["objective"] = reported  # in the scaled coordinates of the solve
    if value is None or reported is None or not np.all(np.isfinite(value)):
        return abandon(Status.SOLVER_ERROR, "without a finite point")
    # independent check: recompute the objective at the returned point; it must
    # agree with the solver's value and be no worse than the LS starting point
    f_sol = _loss_value(np.linalg.norm(y - x @ value, axis=1), loss, delta)
    f_ls = _loss_value(np.linalg.norm(y - x @ theta_start, axis=1), loss, delta)
    tol = OBJECTIVE_RTOL * max(abs(f_sol), abs(f_ls)) + OBJECTIVE_ATOL * x.shape[0]
    if not math.isfinite(float(reported)) or abs(f_sol - float(reported)) > tol:
        why = f"but its objective {reported!r} does not match the recomputed {f_sol!r}"
        return abandon(Status.SOLVER_ERROR, why)
    if f_sol > f_ls + tol:
        why = f"but its objective {f_sol!r} is worse than at the least-squares start {f_ls!r}"
        return abandon(Status.SOLVER_ERROR, why)
    word = "optimal" if status is Status.OPTIMAL else "optimal (inaccurate, verified)"
    return _Robust(value, status, f"{word} in {iters} iterations", extra, iters)


def _line_summary(
    t: np.ndarray, p: np.ndarray, p0: np.ndarray, v: np.ndarray, t0: float
) -> tuple[float, np.ndarray, np.ndarray, float, int]:
    """Re-reference the line ``p0 + v (t - t0)`` at the mean of ``t`` and
    summarise its fit to ``p``: (t_ref, p(t_ref), covariance, residual_rms, dof)."""
    n = t.size
    t_ref = float(np.mean(t))
    p_ref = p0 + (t_ref - t0) * v
    dt = t - t_ref
    ssr = float(np.sum((p - (p_ref + dt[:, None] * v)) ** 2))
    dof = 2 * n - 4
    if dof > 0:
        a = np.column_stack([np.ones(n), dt])
        cov = np.kron(np.linalg.inv(a.T @ a), np.eye(2)) * (ssr / dof)
    else:
        cov = np.zeros((4, 4))
    return t_ref, p_ref, cov, math.sqrt(ssr / n), dof


def _final_fit(
    times: np.ndarray, positions: np.ndarray, mask: np.ndarray
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, float, int]:
    """LS fit on ``mask``: (t_ref, p0, v, covariance, residual_rms, dof)."""
    t = times[mask]
    p = positions[mask]
    tc = float(np.mean(t))
    dt = t - tc
    c = np.mean(p, axis=0)
    st = float(np.sqrt(np.mean(dt**2)))
    theta = _lstsq(np.column_stack([np.ones(t.size), dt / st]), p - c)
    v = theta[1] / st
    t_ref, p0, cov, rms, dof = _line_summary(t, p, c + theta[0], v, tc)
    return t_ref, p0, v, cov, rms, dof


def _gate(
    x: np.ndarray, y: np.ndarray, t: np.ndarray, norms: np.ndarray, gate: float | None
) -> tuple[np.ndarray | None, float, int]:
    """Gating with least-squares refits, in scaled coordinates.

    Start from the residual norms ``norms`` (n,) of a fit; keep the detections
    within the gate, refit by least squares on them, recompute every residual
    and repeat until the inlier set is stable (at most ``MAX_GATING_ROUNDS``
    refits).  The default gate (``gate=None``) is recomputed each round from
    the inliers' residual norms.  Returns (mask or None if fewer than 2
    distinct inlier times, gate used, refits).
    """

    def gate_of(nrm: np.ndarray) -> float:
        if gate is not None:
            return gate
        return max(GATE_FACTOR * MAD_SCALE * float(np.median(nrm)), GATE_FLOOR)

    g = gate_of(norms)
    mask = norms <= g
    rounds = 0
    while rounds < MAX_GATING_ROUNDS:
        if _n_distinct(t[mask]) < 2:
            return None, g, rounds
        rounds += 1
        theta = _lstsq(x[mask], y[mask])
        nrm = np.linalg.norm(y - x @ theta, axis=1)
        g = gate_of(nrm[mask])
        new = nrm <= g
        if np.array_equal(new, mask):
            break
        mask = new
    if _n_distinct(t[mask]) < 2:
        return None, g, rounds
    return mask, g, rounds


def _n_distinct(t: np.ndarray) -> int:
    return int(distinct_times(t).size)


def _fit_arguments(
    times: Any,
    positions: Any,
    robust: Any,
    loss: Any,
    huber_delta: Any,
    gate: Any,
    solver_options: Any,
) -> tuple[np.ndarray, np.ndarray, str, float | None, float | None, Mapping[str, Any]]:
    """The checked arguments of :func:`fit_track` (times, positions, loss,
    huber_delta, gate, solver_options); raises InvalidArgumentError."""
    t = check_times("times", times)
    n = t.size
    if n < 2:
        fail("times", "must have at least 2 entries", n)
    p = check_points("positions", positions, n=n)
    if _n_distinct(t) < 2:
        fail("times", "must contain at least 2 distinct times", t.tolist())
    check_instance("robust", robust, bool)
    loss = check_choice("loss", loss, LOSSES)
    if huber_delta is not None:
        huber_delta = check_positive("huber_delta", huber_delta)
    if gate is not None:
        gate = math.inf if is_number(gate) and gate == math.inf else check_positive("gate", gate)
    if solver_options is None:
        solver_options = {}
    if not isinstance(solver_options, Mapping) or not all(
        isinstance(k, str) for k in solver_options
    ):
        fail("solver_options", "must be a mapping with str keys", solver_options)
    return t, p, loss, huber_delta, gate, solver_options


def fit_track(
    times: Sequence[float] | np.ndarray,
    positions: Sequence[Sequence[float]] | np.ndarray,
    *,
    robust: bool = False,
    loss: Loss = "huber",
    huber_delta: float | None = None,
    gate: float | None = None,
    solver_options: Mapping[str, Any] | None = None,
) -> TrackEstimate:
    r"""Fit a straight constant-velocity track to timed positions.

    Model :math:`p(t) = p_0 + v\,(t - t_\mathrm{ref})` with
    :math:`t_\mathrm{ref}` the mean of the times used in the final fit.

    Least squares (``robust=False``)
        ``numpy.linalg.lstsq`` on all detections (after centring and scaling
        times and positions).  If ``gate`` is given, the gating of step 3
        below is applied to the least-squares residuals.
    Robust (``robust=True``)
        1. Centre times and positions and divide by their RMS spreads.
        2. Minimise :math:`\sum_i \rho(\lVert r_i\rVert)` over :math:`p_0, v`
           with cvxpy and Clarabel, where :math:`r_i` is the 2-D residual of
           detection ``i`` and :math:`\rho` is the Huber function of the
           residual *norm* (``loss="huber"``; rotation invariant,
           :math:`\rho(u) = u^2` for :math:`u \le \delta`, :math:`2\delta u -
           \delta^2` beyond) or :math:`\rho(u) = u` (``loss="l1"``: the sum of
           Euclidean norms, an SOCP).
        3. Gating: detections whose robust residual norm exceeds ``gate`` are
           outliers; refit by least squares on the inliers, recompute every
           residual (and the default gate, from the inliers) and repeat until
           the inlier set is stable (at most ``MAX_GATING_ROUNDS`` refits; a
           single pass can leave a false alarm that biased the robust fit).
           The result is the last least-squares refit, or, if the inliers
           span fewer than 2 distinct times, the robust estimate itself with
           every detection an inlier.

    Robust scales are ``1.4826 * MAD`` of residual norms, the MAD taken about
    zero (the residuals of a fit are centred on zero), i.e.
    ``1.4826 * median(|r_i|)``.  For isotropic Gaussian noise of standard
    deviation :math:`\sigma` per coordinate this is :math:`1.75\sigma`, so the
    default gate is about :math:`5.2\sigma` (an inlier is rejected with
    probability :math:`e^{-13.7}`).

    Parameters
    ----------
    times : array_like, shape (n,)
        Detection times, seconds; ``n >= 2`` with at least 2 distinct times
        (:func:`distinct_times`).
    positions : array_like, shape (n, 2)
        Measured positions, metres.
    robust : bool, optional
        Use the robust fit and gating (for false alarms).
    loss : {"huber", "l1"}, optional
        Robust loss.
    huber_delta : float, optional
        Huber threshold, metres (> 0).  Default ``1.4826 * MAD`` of the
        least-squares residual norms, at least ``1e-6`` times the data scale
        (RMS distance of the positions from their centroid).
    gate : float, optional
        Gate on residual norms, metres (> 0; ``math.inf`` keeps everything).
        Default with ``robust=True``: ``3 * 1.4826 * MAD`` of the robust
        residual norms, at least ``1e-5`` times the data scale; with
        ``robust=False``: no gating.
    solver_options : mapping, optional
        Keyword arguments for ``cvxpy.Problem.solve`` with Clarabel, e.g.
        ``{"max_iter": 50}``, ``{"tol_gap_rel": 1e-10}`` or
        ``{"accept_unknown": True}`` (Clarabel's "insufficient progress" with
        a point then counts as ``optimal_inaccurate``).

    Returns
    -------
    TrackEstimate
        With ``status``:

        - ``OPTIMAL``: least squares, or a robust solve that Clarabel solved
          and that passed the independent check (finite point, objective
          recomputed in numpy within ``OBJECTIVE_RTOL`` (relative) +
          ``OBJECTIVE_ATOL * n`` (scaled problem) of the solver's value and no
          worse, within the same tolerance, than at the least-squares start);
        - ``OPTIMAL_INACCURATE``: Clarabel's "almost solved", verified the same
          way;
        - ``LIMIT_REACHED`` (iteration or time limit), ``INFEASIBLE`` or
          ``SOLVER_ERROR`` (solver failure, unbounded report, failed check):
          the robust part is abandoned and the estimate is the plain
          least-squares fit of all detections; ``message`` says why.
          Nothing is raised.

        cvxpy's status is mapped by :func:`mpsensor.status.from_cvxpy`, the
        one map of the package.  The robust problem is unconstrained, so it
        cannot be infeasible; should Clarabel report it ``infeasible`` anyway
        the status is ``INFEASIBLE`` (as everywhere in mpsensor), no longer
        ``SOLVER_ERROR`` as before issue 10.  The independent check only
        downgrades a status (to ``SOLVER_ERROR``), never upgrades one.

    Raises
    ------
    InvalidArgumentError
        For bad arguments (shapes, NaN/inf, fewer than 2 distinct times,
        unknown loss, non-positive thresholds), naming the argument.

    Examples
    --------
    >>> est = fit_track([0.0, 1.0, 2.0], [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])
    >>> round(est.speed, 12), round(est.heading, 12), est.t_ref
    (1.414213562373, 0.785398163397, 1.0)
    """
    t, p, loss, huber_delta, gate, solver_options = _fit_arguments(
        times, positions, robust, loss, huber_delta, gate, solver_options
    )
    n = t.size
    start = _time.perf_counter()
    all_in = np.ones(n, dtype=bool)

    # scaled coordinates: ts = (t - tc) / st, ps = (p - pc) / sp
    tc = float(np.mean(t))
    st = float(np.sqrt(np.mean((t - tc) ** 2)))
    pc = np.mean(p, axis=0)
    sp = float(np.sqrt(np.mean(np.sum((p - pc) ** 2, axis=1))))
    if not sp > 1e-300:  # all positions equal
        sp = 1.0
    x = np.column_stack([np.ones(n), (t - tc) / st])
    y = (p - pc) / sp
    theta_ls = _lstsq(x, y)
    norms_ls = np.linalg.norm(y - x @ theta_ls, axis=1)
    gate_s = None if gate is None else gate / sp

    def finish(mask, status, message, method, solver, iters, extra, line=None) -> TrackEstimate:
        """The least-squares fit on ``mask``, or the robust ``line = (p0, v)`` itself."""
        if line is None:
            t_ref, p0, v, cov, rms, dof = _final_fit(t, p, mask)
        else:
            v = line[1]
            t_ref, p0, cov, rms, dof = _line_summary(t, p, line[0], v, tc)
        stats = SolverStats(solver, iters, _time.perf_counter() - start, extra)
        return TrackEstimate(
            t_ref, p0, v, cov, rms, mask, dof, method, status=status, message=message, stats=stats
        )

    def gated(norms_s, extra):
        """Gate and count; returns (mask or None, words for the message)."""
        mask, g, rounds = _gate(x, y, t, norms_s, gate_s)
        extra["gate"] = g * sp
        if mask is None:
            extra["n_outliers"] = 0
            return None, f"gate {g * sp:.3g} m left < 2 distinct times, not applied"
        n_out = int(n - mask.sum())
        extra["n_outliers"] = n_out
        return mask, (
            f"gate {g * sp:.3g} m rejected {n_out} of {n} detections "
            f"(inlier set stable after {rounds} refits)"
        )

    if not robust:
        extra: dict[str, Any] = {}
        mask, message = all_in, f"least-squares fit of {n} detections"
        if gate is not None:
            mask, gate_msg = gated(norms_ls, extra)
            message += "; " + gate_msg
        mask = all_in if mask is None else mask
        return finish(mask, Status.OPTIMAL, message, "lstsq", "numpy.lstsq", 0, extra)

    if huber_delta is None:
        delta_s = max(MAD_SCALE * float(np.median(norms_ls)), HUBER_DELTA_FLOOR)
    else:
        delta_s = huber_delta / sp
    solved = _solve_robust(x, y, loss, delta_s, solver_options, theta_ls)
    theta, status, extra, iters = solved.theta, solved.status, solved.extra, solved.iterations
    if loss == "huber":
        extra["huber_delta"] = delta_s * sp
    if theta is None:
        message = f"{loss} fit: {solved.message}; returning the least-squares fit of {n} detections"
        return finish(all_in, status, message, loss, "clarabel", iters, extra)
    mask, gate_msg = gated(np.linalg.norm(y - x @ theta, axis=1), extra)
    message = f"{loss} fit {solved.message}; {gate_msg}"
    if mask is not None:
        message += "; least-squares refit on the inliers"
        return finish(mask, status, message, loss, "clarabel", iters, extra)
    # no refit possible: the robust estimate itself, every detection an inlier
    line = (pc + sp * theta[0], (sp / st) * theta[1])
    message += "; robust estimate"
    return finish(all_in, status, message, loss, "clarabel", iters, extra, line)
