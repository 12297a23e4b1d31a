r"""Interception of a target on a straight track by a unicycle pursuer, eq. (3.16).

:func:`intercept` finds the smallest :math:`t \ge 0` with
:math:`F(t) = \ell(\tau_0 + t v_\tau) - V t = 0` by one of the methods of
:class:`~mpsensor.interception.records.InterceptMethod`, then checks the
answer independently.

Tolerance
---------
``tol`` is relative: a root is accepted when :math:`|F(t)| \le`
``tol * scale`` with ``scale`` :math:`= \lVert\tau_0 - p_0\rVert + r_t + V
t_{lb}` (metres), a length of the problem, so that kilometre-scale and
metre-scale problems are solved to the same relative accuracy.
Results with a larger residual up to ``max(1e-6, tol) * scale`` are
``OPTIMAL_INACCURATE`` (e.g. when ``tol`` is below the rounding level of
:math:`F`); a value :math:`F(t) < -\max(10^{-6}, {\rm tol})\,{\rm scale}`
at the returned time is a jump over 0 (``exact_root=False``, status
``OPTIMAL``: the earliest feasible time is the answer), and
:math:`F(t)` above that is ``LIMIT_REACHED``.
"""

from __future__ import annotations

import time as _time
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mpsensor._validation import broadcast_rows, check_instance, check_per_problem, check_rows
from mpsensor.interception.bracket import bracket_times
from mpsensor.interception.newton import (
    Found,
    first_feasible,
    newton_polish,
    newton_roots,
    search_window,
)
from mpsensor.interception.records import (
    CODE,
    STATUSES,
    InterceptMethod,
    InterceptOptions,
    InterceptSolution,
    TurnRule,
    check_limits,
    check_workspace,
    outside,
    package_solution,
    problem_units,
)
from mpsensor.interception.rootfinder import casadi_roots
from mpsensor.interception.turn_straight import Batch
from mpsensor.scenario import Workspace
from mpsensor.status import SolverStats, Status

__all__ = ["intercept"]

_INACCURATE_RTOL = 1e-6  # residual up to this * scale: OPTIMAL_INACCURATE
_FAST_SAMPLES = 65  # samples per continuous piece when |v_tau| >= v_max
_MSG_OK = "interception found: |residual| <= tol * scale"
_MSG_INACCURATE = "interception found, residual above tol * scale (<= max(1e-6, tol) * scale)"


class _Times(NamedTuple):
    """Interception times found by one method, flat arrays of shape (n,)."""

    time: NDArray  # NaN where none was found
    code: NDArray  # int8 index into STATUSES
    message: NDArray  # object array of str ("" where nothing was said yet)
    avail_left: NDArray  # circle availability of the piece of the time
    avail_right: NDArray
    explicit: NDArray  # availability given by a piece (else the closed-disk test)
    iterations: int  # most iterations of any problem (0: not counted)


def _find_times(
    batch: Batch, method: InterceptMethod, tol: float, t_unit: NDArray
) -> tuple[_Times, NDArray]:
    """The first interception time of every problem by ``method`` (in units of
    ``t_unit``, s, shape (n,)); also ``scale``."""
    n = batch.n
    t_lo, t_hi, exists, scale = search_window(batch)
    atol = tol * scale
    time = np.full(n, np.nan)
    code = np.full(n, CODE[Status.NO_SOLUTION], dtype=np.int8)  # index into STATUSES
    message = np.full(n, "", dtype=object)
    av_l = np.ones(n, dtype=bool)
    av_r = np.ones(n, dtype=bool)
    explicit = np.zeros(n, dtype=bool)
    iterations = 0
    fast = batch.speed >= batch.v_max
    message[~exists] = (
        "no interception: the target is at least as fast as the pursuer and "
        "the holonomic bound |tau0 + t v - p0| <= v_max t has no solution"
    )

    if method is InterceptMethod.BRACKET:
        t_ref = np.where(fast, t_lo, 0.0)
        idx = np.flatnonzero(exists)
        tb, ok = bracket_times(batch.take(idx), t_ref[idx], t_hi[idx], atol[idx])
        time[idx[ok]] = tb[ok]
        code[idx[ok]] = CODE[Status.OPTIMAL]
        miss = idx[~ok]
    else:
        miss_list = []
        for group, samples in ((~fast & exists, 2), (fast & exists, _FAST_SAMPLES)):
            idx = np.flatnonzero(group)
            if idx.size == 0:
                continue
            sub = batch.take(idx)
            found = first_feasible(sub, t_lo[idx], t_hi[idx], atol[idx], samples)
            av_l[idx], av_r[idx] = found.avail_left, found.avail_right
            explicit[idx] = True
            miss_list.append(idx[found.kind == 0])
            at = found.kind == 1
            if at.any():  # F(t) <= atol at a piece start: refine if F(t) > 0 (root just after)
                a = np.flatnonzero(at)
                time[idx[a]] = newton_polish(
                    sub.take(a),
                    found.t[a],
                    found.avail_left[a],
                    found.avail_right[a],
                    found.t[a],
                    found.end[a],
                )
            code[idx[at]] = CODE[Status.OPTIMAL]
            root = np.flatnonzero(found.kind == 2)
            if root.size == 0:
                continue
            rsub = sub.take(root)
            rfound = Found(*(np.asarray(f)[root] for f in found))
            if method is InterceptMethod.NEWTON:
                tr, iters = newton_roots(rsub, rfound, atol[idx[root]], tol)
                time[idx[root]] = tr
                code[idx[root]] = CODE[Status.OPTIMAL]
                iterations = max(iterations, int(iters.max()))
            else:
                roots = casadi_roots(rsub, rfound, scale[idx[root]], tol)
                time[idx[root]] = roots.t
                iterations = max(iterations, roots.iterations)
                for m, i in enumerate(idx[root]):
                    st = roots.status[m]
                    code[i] = CODE[st if st is not None else Status.OPTIMAL]
                    if roots.message[m] is not None:
                        message[i] = roots.message[m]
        miss = np.concatenate(miss_list) if miss_list else np.array([], dtype=int)

    # fast targets whose window has no F <= 0 escape; slow ones cannot (F(t_hi) <= 0)
    escaped = miss[fast[miss]]
    message[escaped] = (
        "no interception: the target is at least as fast as the pursuer and no "
        "turn-then-straight path reaches it between the holonomic roots"
    )
    for i in miss[~fast[miss]]:
        code[i] = CODE[Status.SOLVER_ERROR]
        t_hi_s = t_hi[i] * t_unit[i]
        message[i] = f"no sign change of the time equation up to t_hi = {t_hi_s:.9g} s"
    return _Times(time, code, message, av_l, av_r, explicit, iterations), scale


def _verify(
    batch: Batch,
    found: _Times,
    tau0: NDArray,
    vel: NDArray,
    tol: float,
    scale: NDArray,
    workspace: Workspace | None,
    units: tuple[NDArray, NDArray],
) -> dict[str, NDArray]:
    """The fields of the solution at the times found, the residual checked.

    ``batch``, ``found`` and ``scale`` are in the problems' own units
    ``units = (length, time)`` (m, s; shape (n,)); the fields in m and s.

    The check may only downgrade an ``OPTIMAL`` time: to
    ``OPTIMAL_INACCURATE`` (residual above ``tol * scale``), to
    ``LIMIT_REACHED`` (``F`` above the loose tolerance), or to ``INFEASIBLE``
    (the point is outside the workspace).  ``code`` and ``message`` of
    ``found`` are updated in place.
    """
    time, code, message = found.time, found.code, found.message
    vmax = batch.v_max
    atol = tol * scale
    solved = np.isfinite(time)
    ts = np.where(solved, time, 0.0)
    ev_explicit = batch.evaluate(ts, found.avail_left, found.avail_right)
    ev_closed = batch.evaluate(ts)
    pick = found.explicit
    length = np.where(pick, ev_explicit.length, ev_closed.length)
    arc = np.where(pick, ev_explicit.arc, ev_closed.arc)
    left = np.where(pick, ev_explicit.left, ev_closed.left)
    F = length - vmax * ts
    residual = np.abs(F)
    unit_l, unit_t = units
    time, ts, length, res_m = time * unit_t, ts * unit_t, length * unit_l, residual * unit_l
    point = tau0 + ts[:, None] * vel

    ok_run = solved & (code == CODE[Status.OPTIMAL])
    loose = max(_INACCURATE_RTOL, tol) * scale
    accurate = ok_run & (residual <= atol)
    inaccurate = ok_run & ~accurate & (residual <= loose)
    jump = ok_run & ~accurate & (F < -loose)  # a jump is O(r_t), far above rounding
    failed = ok_run & ~accurate & (F > loose)
    exact = accurate | inaccurate
    message[accurate & (message == "")] = _MSG_OK
    code[inaccurate] = CODE[Status.OPTIMAL_INACCURATE]
    message[inaccurate] = _MSG_INACCURATE
    code[failed] = CODE[Status.LIMIT_REACHED]
    for i in np.flatnonzero(failed):
        message[i] = f"no convergence: residual {res_m[i]:.3e} m > 1e-6 * scale"
    for i in np.flatnonzero(jump):
        message[i] = (
            f"no exact root (erratum C2): the time equation jumps below 0 at t = {ts[i]:.9g} s, "
            "where delta crosses a turn circle; earliest feasible time returned"
        )
    if workspace is not None:
        ok_code = (code == CODE[Status.OPTIMAL]) | (code == CODE[Status.OPTIMAL_INACCURATE])
        leaves = solved & outside(point, workspace) & ok_code
        code[leaves] = CODE[Status.INFEASIBLE]
        for i in np.flatnonzero(leaves):
            message[i] = f"target leaves S before interception at t = {ts[i]:.9g} s"

    nan = ~solved
    time[nan] = np.nan
    point[nan] = np.nan
    length[nan] = np.nan
    arc = np.where(nan, np.nan, arc)
    residual = res_m
    residual[nan] = np.nan
    return {
        "time": time,
        "point": point,
        "turn": np.where(nan, "", np.where(left, "L", "R")),
        "arc": arc,
        "path_length": length,
        "exact_root": exact,
        "residual": residual,
        "status": STATUSES[code],
        "message": message,
    }


def _problems(
    pursuer_pose: ArrayLike,
    v_max: float | ArrayLike,
    omega_max: float | ArrayLike,
    target_position: ArrayLike,
    target_velocity: ArrayLike,
    turn_rule: TurnRule,
) -> tuple[bool, Batch, NDArray, NDArray, tuple[NDArray, NDArray]]:
    """Checked, broadcast problems of :func:`intercept` in the pursuer's body frame.

    Returns ``(single, batch, tau0, vel, units)``: whether every input was a
    single problem, the problems in their own units, the target positions and
    velocities (n, 2), and the units ``(length, time)`` (m, s; shape (n,):
    :func:`~mpsensor.interception.records.problem_units`, 1 but for problems
    of extreme sizes).
    """
    pose, s1 = check_rows("pursuer_pose", pursuer_pose, 3)
    tau0, s2 = check_rows("target_position", target_position, 2)
    vel, s3 = check_rows("target_velocity", target_velocity, 2)
    vmax, s4 = check_per_problem("v_max", v_max)
    omega, s5 = check_per_problem("omega_max", omega_max, allow_inf=True)
    for name, a, one in (("pursuer_pose", pose, s1), ("target_position", tau0, s2)):
        check_limits(name, a, one)
    check_limits("target_velocity", vel, s3)
    check_limits("v_max", vmax, s4, positive=True)
    check_limits("omega_max", omega, s5, positive=True)
    single = s1 and s2 and s3 and s4 and s5
    _, arr = broadcast_rows(
        {
            "pursuer_pose": pose,
            "target_position": tau0,
            "target_velocity": vel,
            "v_max": vmax,
            "omega_max": omega,
        }
    )
    pose, tau0, vel = arr["pursuer_pose"], arr["target_position"], arr["target_velocity"]
    vmax, omega = np.asarray(arr["v_max"], dtype=float), np.asarray(arr["omega_max"], dtype=float)
    c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
    wx, wy = tau0[:, 0] - pose[:, 0], tau0[:, 1] - pose[:, 1]
    r = vmax / omega  # omega = inf -> 0
    ef0, es0 = c * wx + s * wy, -s * wx + c * wy
    vf, vs = c * vel[:, 0] + s * vel[:, 1], -s * vel[:, 0] + c * vel[:, 1]
    unit_l, unit_v = problem_units(
        np.maximum(np.hypot(ef0, es0), r), np.maximum(vmax, np.hypot(vf, vs))
    )
    batch = Batch(
        ef0 / unit_l, es0 / unit_l, vf / unit_v, vs / unit_v, vmax / unit_v, r / unit_l, turn_rule
    )
    return single, batch, tau0, vel, (unit_l, unit_l / unit_v)


def intercept(
    pursuer_pose: ArrayLike,
    v_max: float | ArrayLike,
    omega_max: float | ArrayLike,
    target_position: ArrayLike,
    target_velocity: ArrayLike,
    *,
    workspace: Workspace | None = None,
    options: InterceptOptions | None = None,
) -> InterceptSolution:
    """Interception point and time of a target by a unicycle pursuer, eq. (3.16).

    Solves :math:`\\ell(\\tau_0 + t v_\\tau) = V_{p,\\max} t` for the smallest
    :math:`t \\ge 0` (errata C1-C3 of :mod:`mpsensor.interception`).  A single
    pursuer is broadcast to many targets and vice versa.

    Parameters
    ----------
    pursuer_pose : array_like, shape (P, 3) or (3,)
        ``[x, y, theta]``: position (m) and heading (rad) at the start.
    v_max : float or array_like, shape (P,)
        Pursuer speed :math:`V_{p,\\max} > 0`, m/s.
    omega_max : float or array_like, shape (P,)
        Maximum turn rate :math:`> 0`, rad/s; ``inf`` gives a zero turn
        radius (the holonomic pursuer, with a heading).
    target_position : array_like, shape (P, 2) or (2,)
        :math:`\\tau_0`, m.
    target_velocity : array_like, shape (P, 2) or (2,)
        :math:`v_\\tau`, m/s (any speed: a target at least as fast as the
        pursuer is intercepted when it comes towards it, else
        ``NO_SOLUTION``).
    workspace : Workspace or None
        If given, an interception point outside :math:`S = [0, L]^2` (the
        target leaves S first) gets status ``INFEASIBLE``, with the time and
        point still reported.  Obstacles are ignored.
    options : InterceptOptions or None
        The root finder, its tolerance and the turn rule (default
        ``InterceptOptions()``: ``"newton"``, ``tol=1e-9``, ``"shortest"``).
        ``tol`` is relative (module docstring); the methods and turn rules
        are those of :class:`~mpsensor.interception.records.InterceptMethod`
        and :class:`~mpsensor.interception.records.TurnRule`.

    Returns
    -------
    InterceptSolution
        Scalars when every input was a single problem.

    Raises
    ------
    InvalidArgumentError
        For malformed arguments, naming the argument.  Routine failures
        (no interception, solver trouble) are statuses, never exceptions.

    Examples
    --------
    A pursuer at the origin heading along x (turn radius ``1 / 0.5 = 2`` m)
    and a target standing at ``(0, 10)``: a left turn of 1.82 rad, then
    straight.

    >>> sol = intercept([0.0, 0.0, 0.0], 1.0, 0.5, [0.0, 10.0], [0.0, 0.0])
    >>> round(sol.time, 6), sol.turn, round(sol.arc, 6), str(sol.status)
    (11.39292, 'L', 1.823477, 'optimal')

    Many targets at once (arrays of shape ``(P,)``):

    >>> sol = intercept([0.0, 0.0, 0.0], 1.0, 1.0, [[10.0, 0.0], [20.0, 0.0]], [-1.0, 0.0])
    >>> sol.time.tolist(), [str(s) for s in sol.status]
    ([5.0, 10.0], ['optimal', 'optimal'])

    The reference root finder with the paper's turn rule:

    >>> opts = InterceptOptions(method="bracket", turn_rule="paper")
    >>> round(intercept([0.0, 0.0, 0.0], 1.0, 0.5, [0.0, 10.0], [0.0, 0.0], options=opts).time, 6)
    11.39292
    """
    start = _time.perf_counter()
    if options is None:
        options = InterceptOptions()
    check_instance("options", options, InterceptOptions, "InterceptOptions or None")
    method, tol = options.method, options.tol
    workspace = check_workspace(workspace)
    single, batch, tau0, vel, units = _problems(
        pursuer_pose, v_max, omega_max, target_position, target_velocity, options.turn_rule
    )
    found, scale = _find_times(batch, method, tol, units[1])
    fields = _verify(batch, found, tau0, vel, tol, scale, workspace, units)
    stats = SolverStats(method.value, found.iterations, _time.perf_counter() - start)
    return package_solution(single, stats, **fields)
