"""The robust line fit, robust to false alarms: Huber or L1 loss, cvxpy + Clarabel (layer 2)."""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from enum import StrEnum
from typing import Any, NamedTuple

import numpy as np

from mpsensor.status import Status, from_cvxpy

__all__ = ["HUBER_DELTA_FLOOR", "OBJECTIVE_ATOL", "OBJECTIVE_RTOL", "Loss"]

#: Floor of the default Huber threshold, relative to the data scale.
HUBER_DELTA_FLOOR = 1e-6

#: Tolerances of the independent check of a solver's objective value: relative,
#: and absolute per detection in the scaled problem (unit RMS data), a little
#: above Clarabel's default duality-gap tolerances (1e-8).
OBJECTIVE_RTOL = 1e-4
#: The absolute tolerance of that check (see :data:`OBJECTIVE_RTOL`).
OBJECTIVE_ATOL = 1e-7


class Loss(StrEnum):
    """Loss of the robust fit of :func:`~mpsensor.tracks.fit_track` (``loss=``)."""

    HUBER = "huber"
    """Huber function of the Euclidean residual norm (rotation invariant)."""
    L1 = "l1"
    """The residual norm itself: the sum of Euclidean norms (an SOCP)."""


def loss_value(norms: np.ndarray, loss: Loss, delta: float) -> float:
    """Robust objective recomputed in numpy (cvxpy's huber: u^2 | 2 M u - M^2)."""
    if loss is Loss.L1:
        return float(np.sum(norms))
    quad = norms <= delta
    return float(np.sum(np.where(quad, norms**2, 2.0 * delta * norms - delta**2)))


class RobustSolve(NamedTuple):
    """Outcome of :func:`solve_robust` (scaled coordinates)."""

    theta: np.ndarray | None  # (2, 2) coefficients, None if abandoned
    status: Status
    message: str
    extra: dict[str, Any]
    iterations: int


def solve_robust(
    x: np.ndarray,
    y: np.ndarray,
    loss: Loss,
    delta: float,
    solver_options: Mapping[str, Any],
    theta_start: np.ndarray,
) -> RobustSolve:
    """Robust fit in scaled coordinates, its status mapped by :func:`from_cvxpy`.

    The independent check of the answer (finite point, objective recomputed
    in numpy) may only downgrade that status, to ``SOLVER_ERROR``.
    """
    import cvxpy as cp  # lazy: only robust fits need cvxpy

    theta = cp.Variable((2, 2))
    norms = cp.norm(y - x @ theta, 2, axis=1)
    if loss is Loss.HUBER:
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
        return RobustSolve(None, Status.SOLVER_ERROR, f"Clarabel failed: {exc}", extra, 0)
    stats = problem.solver_stats
    iters = int(stats.num_iters) if stats is not None and stats.num_iters is not None else 0
    cvx_status = str(problem.status)
    extra["cvxpy_status"] = cvx_status
    status = from_cvxpy(cvx_status)

    def abandon(status: Status, why: str) -> RobustSolve:
        return RobustSolve(None, status, f"Clarabel returned {cvx_status!r} {why}", extra, iters)

    if not status.ok:
        return abandon(status, f"after {iters} iterations")
    value = theta.value
    reported = problem.value
    extra["objective"] = reported  # in the scaled coordinates of the solve
    if value is None or reported is None or not np.all(np.isfinite(value)):
        return abandon(Status.SOLVER_ERROR, "without a finite point")
    # independent check: recompute the objective at the returned point; it must
    # agree with the solver's value and be no worse than the LS starting point
    f_sol = loss_value(np.linalg.norm(y - x @ value, axis=1), loss, delta)
    f_ls = loss_value(np.linalg.norm(y - x @ theta_start, axis=1), loss, delta)
    tol = OBJECTIVE_RTOL * max(abs(f_sol), abs(f_ls)) + OBJECTIVE_ATOL * x.shape[0]
    if not math.isfinite(float(reported)) or abs(f_sol - float(reported)) > tol:
        why = f"but its objective {reported!r} does not match the recomputed {f_sol!r}"
        return abandon(Status.SOLVER_ERROR, why)
    if f_sol > f_ls + tol:
        why = f"but its objective {f_sol!r} is worse than at the least-squares start {f_ls!r}"
        return abandon(Status.SOLVER_ERROR, why)
    word = "optimal" if status is Status.OPTIMAL else "optimal (inaccurate, verified)"
    return RobustSolve(value, status, f"{word} in {iters} iterations", extra, iters)
