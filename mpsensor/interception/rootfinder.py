"""The first root of the time equation of eq. (3.16) by CasADi's Newton rootfinder.

The same piece as :mod:`mpsensor.interception.newton` (located by its
``first_feasible``), solved one problem at a time with
``casadi.rootfinder("newton")``, built once per turn rule and tolerance
(:func:`mpsensor._casadi.build_once`); its outcome is mapped by
:func:`mpsensor.status.from_rootfinder`.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from mpsensor._casadi import build_once
from mpsensor.interception.newton import MAX_ITER, Found
from mpsensor.interception.records import TurnRule
from mpsensor.interception.turn_straight import ARC_SNAP, HALF_PI, TWO_PI, Batch
from mpsensor.status import Status, from_rootfinder

__all__: list[str] = []


def _casadi_rootfinder(rule: TurnRule, tol: float) -> Any:
    """CasADi Newton rootfinder on F of one piece (built once per rule and tol).

    Unknown ``x = t / t_ref``, equation ``F(t) / scale = 0`` (both normalised,
    so that the absolute tolerances of CasADi are relative ones): ``abstol =
    max(1e-3 tol, 1e-15)`` (the time error is the residual over ``|F'|``, which
    can be small), ``abstolStep = 1e-14``.
    """
    return build_once("intercept_rootfinder", (rule, tol), lambda: _build_rootfinder(rule, tol))


def _build_rootfinder(rule: TurnRule, tol: float) -> Any:
    import casadi as ca  # lazy: only method="casadi" needs casadi

    x = ca.SX.sym("x")
    p = ca.SX.sym("p", 10)
    ef0, es0, vf, vs, v_max, r, av_l, av_r, scale, t_ref = ca.vertsplit(p)
    t = x * t_ref
    ef = ef0 + t * vf
    es = es0 + t * vs
    e2 = ef * ef + es * es
    # fmax with a tiny floor keeps the derivative finite (0) inside a circle: if_else
    # differentiates both branches, and 0 * inf would poison the Newton step with NaN
    lam_l = ca.sqrt(ca.fmax(e2 - 2 * r * es, 1e-300))
    lam_r = ca.sqrt(ca.fmax(e2 + 2 * r * es, 1e-300))

    def arc(side_es, lam):
        raw = ca.atan2(side_es - r, ef) - ca.atan2(lam, r) + HALF_PI
        m = raw - TWO_PI * ca.floor(raw / TWO_PI)
        return ca.if_else(m > TWO_PI - ARC_SNAP, 0, m)

    arc_l, arc_r = arc(es, lam_l), arc(-es, lam_r)
    len_l, len_r = r * arc_l + lam_l, r * arc_r + lam_r
    if rule is TurnRule.SHORTEST:
        prefer_left = ca.logic_or(len_l < len_r, ca.logic_and(len_l == len_r, arc_l <= arc_r))
    else:
        prefer_left = es > 0
    left = ca.logic_and(av_l > 0.5, ca.logic_or(prefer_left, av_r < 0.5))
    g = (ca.if_else(left, len_l, len_r) - v_max * t) / scale
    opts = {
        "abstol": max(1e-3 * tol, 1e-15),
        "abstolStep": 1e-14,
        "max_iter": MAX_ITER,
        "error_on_fail": False,
    }
    return ca.rootfinder("mpsensor_intercept", "newton", {"x": x, "p": p, "g": g}, opts)


class _Roots(NamedTuple):
    """Outcome of :func:`casadi_roots`, per problem."""

    t: NDArray  # the root, NaN where the rootfinder raised
    status: list[Status | None]  # None: OPTIMAL so far (the residual check follows)
    message: list[str | None]
    iterations: int  # most iterations of any problem


def casadi_roots(batch: Batch, found: Found, scale, tol: float) -> _Roots:
    """Per-problem CasADi Newton from lo, statuses by :func:`from_rootfinder`.

    A root outside the bracket of the first root downgrades ``OPTIMAL`` to
    ``SOLVER_ERROR``.
    """
    rf = _casadi_rootfinder(batch.rule, tol)
    t_ref = np.where(found.hi > 0.0, found.hi, 1.0)
    params = np.column_stack(
        [
            batch.ef0,
            batch.es0,
            batch.vf,
            batch.vs,
            batch.v_max,
            batch.r,
            found.avail_left.astype(float),
            found.avail_right.astype(float),
            np.where(scale > 0.0, scale, 1.0),
            t_ref,
        ]
    )
    t = np.empty(batch.n)
    status: list[Status | None] = [None] * batch.n
    messages: list[str | None] = [None] * batch.n
    iterations = 0
    for i in range(batch.n):
        try:
            t[i] = float(rf(found.lo[i] / t_ref[i], params[i])) * t_ref[i]
            stats = rf.stats()
        except RuntimeError as exc:  # routine failure: report, never raise
            t[i] = np.nan
            status[i], messages[i] = Status.SOLVER_ERROR, f"casadi rootfinder failed: {exc}"
            continue
        iterations = max(iterations, int(stats.get("iter_count", 0)))
        width = found.hi[i] - found.lo[i]
        slack = 1e-9 * max(width, abs(found.hi[i]), 1e-300)
        st = from_rootfinder(stats)
        if st is not Status.OPTIMAL:
            status[i] = st
            messages[i] = f"casadi newton: {stats.get('return_status', 'unknown')}"
        elif not (found.lo[i] - slack <= t[i] <= found.hi[i] + slack):
            status[i] = Status.SOLVER_ERROR
            messages[i] = (
                f"casadi newton converged to t = {t[i]:.9g} s, outside the bracket "
                f"[{found.lo[i]:.9g}, {found.hi[i]:.9g}] of the first root"
            )
    return _Roots(t, status, messages, iterations)
