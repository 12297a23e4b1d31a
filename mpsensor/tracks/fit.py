"""fit_track: the straight constant-velocity fit of a track (layer 2)."""

from __future__ import annotations

import math
import time as _time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpsensor._casadi import check_solver_options
from mpsensor._validation import (
    check_choice,
    check_instance,
    check_points,
    check_positive,
    check_times,
    fail,
    is_number,
)
from mpsensor.status import SolverStats, Status
from mpsensor.tracks.estimate import TrackEstimate
from mpsensor.tracks.lines import (
    GATE_FLOOR,
    MAD_SCALE,
    final_fit,
    gate_inliers,
    line_summary,
    lstsq,
)
from mpsensor.tracks.robust import HUBER_DELTA_FLOOR, Loss, solve_robust
from mpsensor.tracks.states import distinct_times

__all__ = ["fit_track"]


def _fit_arguments(
    times: Any,
    positions: Any,
    robust: Any,
    loss: Any,
    huber_delta: Any,
    gate: Any,
    solver_options: Any,
) -> tuple[np.ndarray, np.ndarray, Loss, float | None, float | None, Mapping[str, Any]]:
    """The checked arguments of :func:`fit_track` (times, positions, loss,
    huber_delta, gate, solver_options); raises InvalidArgumentError."""
    t = check_times("times", times)
    n = t.size
    if n < 2:
        fail("times", "must have at least 2 entries", n)
    p = check_points("positions", positions, n=n)
    if distinct_times(t).size < 2:
        fail("times", "must contain at least 2 distinct times", t.tolist())
    check_instance("robust", robust, bool)
    loss = check_choice("loss", loss, Loss)
    if huber_delta is not None:
        huber_delta = check_positive("huber_delta", huber_delta)
    if gate is not None:
        gate = math.inf if is_number(gate) and gate == math.inf else check_positive("gate", gate)
    if isinstance(solver_options, Mapping):
        solver_options = dict(solver_options)
    solver_options = check_solver_options("solver_options", solver_options)  # the allow-list
    return t, p, loss, huber_delta, gate, solver_options


def fit_track(
    times: Sequence[float] | np.ndarray,
    positions: Sequence[Sequence[float]] | np.ndarray,
    *,
    robust: bool = False,
    loss: Loss | str = Loss.HUBER,
    huber_delta: float | None = None,
    gate: float | None = None,
    solver_options: Mapping[str, Any] | None = None,
) -> TrackEstimate:
    r"""Fit a straight constant-velocity track to timed positions.

    Model :math:`p(t) = p_0 + v\,(t - t_\mathrm{ref})` with
    :math:`t_\mathrm{ref}` the mean of the times used in the final fit (so
    :math:`p_0` is their centroid, its estimate uncorrelated with :math:`v`).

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
    loss : Loss or {"huber", "l1"}, optional
        Robust loss (:class:`Loss`; its plain string value is accepted).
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

        cvxpy's status is mapped by :func:`mpsensor.status.from_cvxpy`; the
        independent check only downgrades it (to ``SOLVER_ERROR``).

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
    start = _time.perf_counter()
    sc = _Scaled.of(t, p)
    gate_s = None if gate is None else gate / sc.sp
    if not robust:
        return _least_squares_track(sc, gate_s, start)
    return _robust_track(sc, loss, huber_delta, gate_s, solver_options, start)


@dataclass(frozen=True, eq=False)
class _Scaled:
    """A fit's data and its scaled coordinates ``ts = (t - tc) / st``, ``ps = (p - pc) / sp``.

    ``x`` (n, 2) is the design ``[1, ts]``, ``y`` (n, 2) the scaled positions,
    ``theta_ls`` (2, 2) their least-squares fit and ``norms_ls`` (n,) its
    residual norms; ``floor`` is the default gate's floor, scaled.
    """

    t: np.ndarray
    p: np.ndarray
    tc: float
    st: float
    pc: np.ndarray
    sp: float
    x: np.ndarray
    y: np.ndarray
    theta_ls: np.ndarray
    norms_ls: np.ndarray
    floor: float

    @classmethod
    def of(cls, t: np.ndarray, p: np.ndarray) -> _Scaled:
        n = t.size
        tc = float(np.mean(t))
        st = float(np.sqrt(np.mean((t - tc) ** 2)))
        pc = np.mean(p, axis=0)
        sp = float(np.sqrt(np.mean(np.sum((p - pc) ** 2, axis=1))))
        if not sp > 1e-300:  # all positions equal
            sp = 1.0
        x = np.column_stack([np.ones(n), (t - tc) / st])
        y = (p - pc) / sp
        theta_ls = lstsq(x, y)
        norms_ls = np.linalg.norm(y - x @ theta_ls, axis=1)
        # the default gate's floor: GATE_FLOOR of the spread, and never below the
        # rounding of the coordinates themselves (positions that barely move, far
        # from the origin, have a spread of a few ulps)
        floor = max(GATE_FLOOR, 1e3 * np.finfo(float).eps * float(np.max(np.abs(p))) / sp)
        return cls(t, p, tc, st, pc, sp, x, y, theta_ls, norms_ls, floor)

    @property
    def n(self) -> int:
        return int(self.t.size)


@dataclass(frozen=True)
class _Outcome:
    """How a fit ended: its status, message, method, solver, iterations and extras."""

    status: Status
    message: str
    method: str
    solver: str
    iterations: int
    extra: dict[str, Any]


def _estimate(
    sc: _Scaled,
    mask: np.ndarray,
    outcome: _Outcome,
    start: float,
    line: tuple[np.ndarray, np.ndarray] | None = None,
) -> TrackEstimate:
    """The least-squares fit on ``mask``, or the robust ``line = (p0, v)`` itself."""
    if line is None:
        t_ref, p0, v, cov, rms, dof = final_fit(sc.t, sc.p, mask)
    else:
        v = line[1]
        t_ref, p0, cov, rms, dof = line_summary(sc.t, sc.p, line[0], v, sc.tc)
    o = outcome
    stats = SolverStats(o.solver, o.iterations, _time.perf_counter() - start, o.extra)
    return TrackEstimate(
        t_ref, p0, v, cov, rms, mask, dof, o.method, status=o.status, message=o.message, stats=stats
    )


def _gated(
    sc: _Scaled, norms_s: np.ndarray, gate_s: float | None, extra: dict[str, Any]
) -> tuple[np.ndarray | None, str]:
    """Gate and count; returns (mask or None, words for the message)."""
    mask, g, rounds = gate_inliers(sc.x, sc.y, sc.t, norms_s, gate_s, sc.floor)
    extra["gate"] = g * sc.sp
    if mask is None:
        extra["n_outliers"] = 0
        return None, f"gate {g * sc.sp:.3g} m left < 2 distinct times, not applied"
    n_out = int(sc.n - mask.sum())
    extra["n_outliers"] = n_out
    return mask, (
        f"gate {g * sc.sp:.3g} m rejected {n_out} of {sc.n} detections "
        f"(inlier set stable after {rounds} refits)"
    )


def _least_squares_track(sc: _Scaled, gate_s: float | None, start: float) -> TrackEstimate:
    """``robust=False``: least squares on all detections, gated if ``gate`` is given."""
    n = sc.n
    all_in = np.ones(n, dtype=bool)
    extra: dict[str, Any] = {}
    mask, message = all_in, f"least-squares fit of {n} detections"
    if gate_s is not None:
        mask, gate_msg = _gated(sc, sc.norms_ls, gate_s, extra)
        message += "; " + gate_msg
    mask = all_in if mask is None else mask
    outcome = _Outcome(Status.OPTIMAL, message, "lstsq", "numpy.lstsq", 0, extra)
    return _estimate(sc, mask, outcome, start)


def _robust_track(
    sc: _Scaled,
    loss: Loss,
    huber_delta: float | None,
    gate_s: float | None,
    solver_options: Mapping[str, Any],
    start: float,
) -> TrackEstimate:
    """``robust=True``: the robust solve, its gating and the least-squares refit."""
    n = sc.n
    all_in = np.ones(n, dtype=bool)
    if huber_delta is None:
        delta_s = max(MAD_SCALE * float(np.median(sc.norms_ls)), HUBER_DELTA_FLOOR)
    else:
        delta_s = huber_delta / sc.sp
    solved = solve_robust(sc.x, sc.y, loss, delta_s, solver_options, sc.theta_ls)
    theta, extra = solved.theta, solved.extra
    if loss is Loss.HUBER:
        extra["huber_delta"] = delta_s * sc.sp

    def outcome(message: str) -> _Outcome:
        return _Outcome(solved.status, message, loss.value, "clarabel", solved.iterations, extra)

    if theta is None:
        message = f"{loss} fit: {solved.message}; returning the least-squares fit of {n} detections"
        return _estimate(sc, all_in, outcome(message), start)
    mask, gate_msg = _gated(sc, np.linalg.norm(sc.y - sc.x @ theta, axis=1), gate_s, extra)
    message = f"{loss} fit {solved.message}; {gate_msg}"
    if mask is not None:
        message += "; least-squares refit on the inliers"
        return _estimate(sc, mask, outcome(message), start)
    # no refit possible: the robust estimate itself, every detection an inlier
    line = (sc.pc + sc.sp * theta[0], (sc.sp / sc.st) * theta[1])
    message += "; robust estimate"
    return _estimate(sc, all_in, outcome(message), start, line)
