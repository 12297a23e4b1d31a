r"""Interception by a holonomic pursuer: the lower bound of eq. (3.16).

Its time is the lower bound :math:`t_{lb}` of the search window of
:func:`~mpsensor.interception.intercept`, since
:math:`\ell(\delta) \ge \lVert\delta - p_0\rVert`.
"""

from __future__ import annotations

import time as _time
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mpsensor._validation import broadcast_rows, check_choice, check_per_problem, check_rows
from mpsensor.interception.records import (
    HolonomicSolver,
    InterceptSolution,
    check_limits,
    check_workspace,
    outside,
    package_solution,
    problem_units,
    status_array,
)
from mpsensor.scenario import Workspace
from mpsensor.status import SolverStats, Status, from_cvxpy

__all__ = ["intercept_holonomic"]


def holonomic_roots(dist2, dot, a):
    """First and second roots of |w + t v| = V t, w.v = dot, a = V^2 - |v|^2.

    Returns ``(t1, t2, exists)``; ``t2`` is inf when ``a > 0``.
    """
    disc = dot * dot + a * dist2
    exists = (dist2 == 0.0) | (a > 0.0) | ((dot < 0.0) & (disc >= 0.0))
    sq = np.sqrt(np.maximum(disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        den = sq - dot  # > 0 whenever dot < 0 or a > 0 (and dist2 > 0)
        t1 = np.where(dot < 0.0, dist2 / den, (dot + sq) / np.where(a > 0.0, a, 1.0))
        t2 = np.where(a < 0.0, (dot - sq) / np.where(a < 0.0, a, -1.0), np.inf)
    t1 = np.where(dist2 == 0.0, 0.0, t1)
    t2 = np.where(dist2 == 0.0, np.where(a < 0.0, t2, np.inf), t2)
    t1 = np.where(exists, t1, np.nan)
    t2 = np.where(exists, np.maximum(t2, t1), np.nan)
    return t1, t2, exists


class _Socp(NamedTuple):
    """Outcome of :func:`_socp_statuses`, per problem."""

    time: NDArray
    status: list[Status]
    message: list[str]
    iterations: int  # most Clarabel iterations of any problem


def _socp_statuses(p0, tau0, vel, vmax, workspace) -> _Socp:
    """Solve min t s.t. |tau0 + t v - p0| <= V t (, delta in S) per problem with Clarabel.

    cvxpy's status is mapped by :func:`from_cvxpy`; the check of the cone
    constraint at the returned time may only downgrade it.
    """
    import cvxpy as cp  # lazy: only solver="socp" needs cvxpy

    t = cp.Variable(nonneg=True)
    w = cp.Parameter(2)
    v = cp.Parameter(2)
    speed = cp.Parameter(nonneg=True)
    cons = [cp.norm(w + t * v, 2) <= speed * t]
    if workspace is not None:
        start = cp.Parameter(2)
        cons += [start + t * v >= 0.0, start + t * v <= workspace.side]
    prob = cp.Problem(cp.Minimize(t), cons)
    free = cp.Problem(cp.Minimize(t), cons[:1]) if workspace is not None else None
    n = len(p0)
    times = np.full(n, np.nan)
    statuses: list[Status] = []
    messages: list[str] = []
    iterations = 0
    for i in range(n):
        w.value, v.value, speed.value = tau0[i] - p0[i], vel[i], vmax[i]
        if workspace is not None:
            start.value = tau0[i]
        scale = float(np.hypot(*w.value))
        try:
            prob.solve(solver=cp.CLARABEL)
            cv = prob.status
        except cp.error.SolverError as exc:
            times[i] = np.nan
            statuses.append(Status.SOLVER_ERROR)
            messages.append(f"clarabel failed: {exc}")
            continue
        solver_stats = prob.solver_stats
        if solver_stats is not None and solver_stats.num_iters is not None:
            iterations = max(iterations, int(solver_stats.num_iters))
        status = from_cvxpy(cv)
        if status.ok and t.value is not None:
            ti = float(t.value)
            gap = float(np.hypot(*(w.value + ti * v.value))) - vmax[i] * ti
            size = scale + vmax[i] * ti
            times[i] = ti
            tight = abs(gap) <= 1e-6 * size or workspace is not None and gap < 0
            if status is Status.OPTIMAL and tight:
                statuses.append(Status.OPTIMAL)
                messages.append("clarabel: optimal, checked")
            elif abs(gap) <= 1e-4 * size or (workspace is not None and gap < 1e-4 * size):
                statuses.append(Status.OPTIMAL_INACCURATE)
                messages.append(f"clarabel: {cv}, |delta - p0| - V t = {gap:.3e} m")
            else:
                statuses.append(Status.SOLVER_ERROR)
                messages.append(f"clarabel: {cv} but the check fails ({gap:.3e} m)")
        elif status is Status.INFEASIBLE:
            ti = np.nan
            if free is not None:
                try:
                    free.solve(solver=cp.CLARABEL)
                    if from_cvxpy(free.status).ok:
                        ti = float(t.value)
                except cp.error.SolverError:
                    pass
            if np.isfinite(ti):
                times[i] = ti
                statuses.append(Status.INFEASIBLE)
                messages.append(f"target leaves S before interception at t = {ti:.9g} s")
            else:
                statuses.append(Status.NO_SOLUTION)
                messages.append("no interception: the SOCP is infeasible (target escapes)")
        else:  # an "optimal" without a point is downgraded; else cvxpy's status as mapped
            statuses.append(Status.SOLVER_ERROR if status.ok else status)
            messages.append(f"clarabel: status {cv}")
    return _Socp(times, statuses, messages, iterations)


def intercept_holonomic(
    pursuer_position: ArrayLike,
    v_max: float | ArrayLike,
    target_position: ArrayLike,
    target_velocity: ArrayLike,
    *,
    workspace: Workspace | None = None,
    solver: HolonomicSolver | str = HolonomicSolver.CLOSED_FORM,
) -> InterceptSolution:
    """Interception by a holonomic pursuer: the lower bound and Newton start of :func:`intercept`.

    The smallest :math:`t \\ge 0` with
    :math:`\\lVert\\tau_0 + t v_\\tau - p_0\\rVert \\le V_{p,\\max} t`.

    Parameters
    ----------
    pursuer_position : array_like, shape (P, 2) or (2,)
        :math:`p_0`, m.
    v_max : float or array_like, shape (P,)
        Pursuer speed, m/s, > 0.
    target_position, target_velocity : array_like, shape (P, 2) or (2,)
        :math:`\\tau_0` (m) and :math:`v_\\tau` (m/s).
    workspace : Workspace or None
        ``"closed_form"``: the first interception is flagged ``INFEASIBLE`` if
        it lies outside S (time still reported).  ``"socp"``: the constraint
        :math:`\\delta \\in S` is part of the problem (so a target that has not
        yet entered S is intercepted once inside); if it makes the problem
        infeasible, the unconstrained time is reported with ``INFEASIBLE``.
    solver : HolonomicSolver or {"closed_form", "socp"}
        ``"closed_form"``: the smallest non-negative root of
        :math:`(V^2 - |v|^2)t^2 - 2 (w\\cdot v) t - |w|^2 = 0`,
        :math:`w = \\tau_0 - p_0`, in cancellation-free form (vectorized).
        ``"socp"``: minimize t s.t. the second-order cone constraint, with
        cvxpy and Clarabel, one problem at a time (statuses mapped by
        :func:`mpsensor.status.from_cvxpy` and the result checked).

    Returns
    -------
    InterceptSolution
        ``turn`` is ``""`` and ``arc`` 0 (no heading); ``path_length`` is
        :math:`\\lVert\\delta - p_0\\rVert`.

    Raises
    ------
    InvalidArgumentError
        For malformed arguments, naming the argument.

    Examples
    --------
    A target standing 10 m away, a pursuer at 2 m/s:

    >>> sol = intercept_holonomic([0.0, 0.0], 2.0, [6.0, 8.0], [0.0, 0.0])
    >>> sol.time, sol.point.tolist(), str(sol.status)
    (5.0, [6.0, 8.0], 'optimal')

    A target that flees as fast as the pursuer is never caught:

    >>> str(intercept_holonomic([0.0, 0.0], 1.0, [10.0, 0.0], [1.0, 0.0]).status)
    'no_solution'
    """
    begin = _time.perf_counter()
    solver = check_choice("solver", solver, HolonomicSolver)
    workspace = check_workspace(workspace)
    p0, s1 = check_rows("pursuer_position", pursuer_position, 2)
    tau0, s2 = check_rows("target_position", target_position, 2)
    vel, s3 = check_rows("target_velocity", target_velocity, 2)
    vmax, s4 = check_per_problem("v_max", v_max)
    for name, a, one in (("pursuer_position", p0, s1), ("target_position", tau0, s2)):
        check_limits(name, a, one)
    check_limits("target_velocity", vel, s3)
    check_limits("v_max", vmax, s4, positive=True)
    single = s1 and s2 and s3 and s4
    n, arr = broadcast_rows(
        {
            "pursuer_position": p0,
            "target_position": tau0,
            "target_velocity": vel,
            "v_max": vmax,
        }
    )
    p0, tau0, vel = arr["pursuer_position"], arr["target_position"], arr["target_velocity"]
    vmax = np.asarray(arr["v_max"], dtype=float)
    w = tau0 - p0
    iterations = 0
    if solver is HolonomicSolver.CLOSED_FORM:  # in the problems' own units (1 but at extremes)
        unit_l, unit_v = problem_units(np.hypot(*w.T), np.maximum(vmax, np.hypot(*vel.T)))
        ws, vs, vm = w / unit_l[:, None], vel / unit_v[:, None], vmax / unit_v
        a = vm**2 - (vs**2).sum(axis=1)
        t1, _, exists = holonomic_roots((ws**2).sum(axis=1), (ws * vs).sum(axis=1), a)
        time = np.where(exists, t1 * (unit_l / unit_v), np.nan)
        status = status_array(n, Status.NO_SOLUTION)
        status[exists] = Status.OPTIMAL
        message = np.where(
            exists,
            "closed form",
            "no interception: the target is at least as fast as the pursuer and escapes",
        ).astype(object)
    else:
        socp = _socp_statuses(p0, tau0, vel, vmax, workspace)
        time, iterations = socp.time, socp.iterations
        status = np.array(socp.status, dtype=object)
        message = np.array(socp.message, dtype=object)
    solved = np.isfinite(time)
    ts = np.where(solved, time, 0.0)
    point = tau0 + ts[:, None] * vel
    length = np.hypot(*(point - p0).T)
    residual = np.abs(vmax * ts - length)
    if workspace is not None and solver is HolonomicSolver.CLOSED_FORM:
        leaves = solved & outside(point, workspace)
        status[leaves] = Status.INFEASIBLE
        for i in np.flatnonzero(leaves):
            message[i] = f"target leaves S before interception at t = {ts[i]:.9g} s"
    point[~solved] = np.nan
    length[~solved] = np.nan
    residual[~solved] = np.nan
    stats = SolverStats(solver.value, iterations, _time.perf_counter() - begin)
    return package_solution(
        single,
        stats,
        time=time.astype(float),
        point=point,
        turn=np.full(n, "", dtype="<U1"),
        arc=np.where(solved, 0.0, np.nan),
        path_length=length,
        # an exact root: the pursuer arrives exactly when the target does (with
        # a workspace the SOCP may return a later feasible time: it waits)
        exact_root=solved
        & (np.nan_to_num(residual, nan=np.inf) <= 1e-6 * (np.hypot(*w.T) + vmax * ts)),
        residual=residual,
        status=status,
        message=message,
    )
