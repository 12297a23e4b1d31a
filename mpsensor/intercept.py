r"""Interception of a target on a straight track by a unicycle pursuer, eq. (3.16) (layer 2).

The pursuer starts at :math:`p_0` with heading :math:`\theta`, moves at its
maximum speed :math:`V = V_{p,\max}` and turns at its maximum rate
:math:`\omega_{\max}`, i.e. on a circle of radius :math:`r_t = V/\omega_{\max}`:
it turns on the left or the right circle (centres :math:`c_L`, :math:`c_R`)
until it faces the interception point :math:`\delta`, then goes straight.
The target moves on :math:`\delta(t) = \tau_0 + t\,v_\tau`.  The interception
time is the smallest :math:`t \ge 0` with

.. math::
    F(t) = \ell(\delta(t)) - V t = 0,

where :math:`\ell(\delta) = r_t\,\phi + \lVert p_1 - \delta\rVert` is the
length of the turn-then-straight path (the paper's
:math:`r_t\phi + \lVert c-\delta\rVert\cos\alpha`).

Errata (docs/DESIGN.md sec. 4) and choices
------------------------------------------
- **C1**: the arc :math:`\phi` is swept in the *turning* direction:
  :math:`(a_1 - a_0) \bmod 2\pi` for a left turn and
  :math:`(a_0 - a_1) \bmod 2\pi` for a right turn (:math:`a_0`, :math:`a_1`
  the polar angles of :math:`p_0` and of the tangent point :math:`p_1` about
  the centre), not :math:`|{\rm atan2} - {\rm atan2}|`.  Arcs within
  ``1e-10`` rad of :math:`2\pi` are rounding of a zero arc and are set to 0.
- **C2**: if :math:`\delta` lies inside the chosen circle
  (:math:`\lVert c-\delta\rVert < r_t`) the tangent does not exist; the other
  circle is used.  :math:`F` then jumps where :math:`\delta(t)` crosses a
  circle, and may jump over 0: the earliest feasible time (the smallest
  :math:`t` with :math:`F(t) \le 0`) is returned with ``exact_root=False``;
  the pursuer then arrives early (``path_length < v_max * time``) and waits.
- **C3**: the root is found by a safeguarded Newton method on brackets on
  which :math:`F` is continuous, and the residual is verified.
- ``turn_rule="shortest"`` (default) takes the turn with the shorter path: it
  is the time-optimal choice among turn-then-straight paths.
  ``turn_rule="paper"`` takes the circle whose centre is nearest
  :math:`\delta` (ties go to :math:`c_R`, as printed), and the other one when
  :math:`\delta` is inside it (C2).  The two rules pick the same turn except
  on ties: the nearest centre is the circle on :math:`\delta`'s side of the
  heading line, and when :math:`\delta` is outside that circle its path is
  never longer (reflect the other path's arc across the heading line up to
  where its straight leg crosses that line, and use that the path length has
  a unit gradient; checked on random points in the tests).  The option is
  kept for fidelity to the paper.  Neither rule gives the true time-optimal
  (Dubins) path, which may also go straight first or turn twice.
- Obstacles are ignored, as in the paper (the channel search routes around
  them); with a ``workspace``, an interception point outside the square
  :math:`S` is reported with status ``INFEASIBLE``.

Why the root is well bracketed
------------------------------
The gradient of :math:`\ell` with respect to :math:`\delta` is the unit vector
:math:`u` of the final straight leg (away from the circles), hence
:math:`F'(t) = u\cdot v_\tau - V \le \lVert v_\tau\rVert - V`: when the target
is slower than the pursuer, :math:`F` is strictly decreasing between its
jumps.  The jumps are where :math:`\delta(t)` enters or leaves one of the two
(open) disks, the roots of two quadratics in :math:`t`, so :math:`[t_{lb},
t_{hi}]` splits into at most five pieces on which :math:`F` is continuous and
monotone.  (Each circle's arc also jumps by :math:`2\pi` where
:math:`\delta` crosses the forward heading ray, but there the other circle's
path is the shorter one, so the chosen length does not jump; the exception
is :math:`\delta(t) = p_0` exactly, where both circles touch: a bracket that
collapses to a few ulps without a root is taken as a jump at its right end.)
The holonomic interception time :math:`t_{lb}` (positive root of
:math:`\lVert\tau_0 + t v_\tau - p_0\rVert = V t`) is a lower bound, since
:math:`\ell(\delta) \ge \lVert\delta - p_0\rVert`, and with
:math:`\lVert v_\tau\rVert < V`,
:math:`t_{hi} = (\lVert\tau_0 - p_0\rVert + (2\pi + 2) r_t) / (V - \lVert
v_\tau\rVert)` is an upper bound (:math:`F(t_{hi}) \le 0`).  The first piece
whose end value is :math:`\le 0` contains the answer.

When the target is at least as fast as the pursuer, :math:`F \le 0` needs
the holonomic :math:`F_h \le 0`, i.e. :math:`t` between the two holonomic
roots (none: ``NO_SOLUTION``); :math:`F` need not be monotone there, so each
piece is sampled at 65 points to find the first sign change (a pair of roots
closer than the sampling step can be missed).  For the borderline
:math:`\lVert v_\tau\rVert = V` exactly the window is capped at
:math:`t_{lb} + 4(\lVert\tau_0 - p_0\rVert + (2\pi+2) r_t)/V`.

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

Statuses
--------
The CasADi rootfinder's outcome is mapped by
:func:`mpsensor.status.from_rootfinder` and cvxpy's (``solver="socp"`` of
:func:`intercept_holonomic`) by :func:`mpsensor.status.from_cvxpy`; the
independent checks of an answer (the residual above, the bracket of the
root, the cone constraint) may only downgrade a status.  Bad arguments
raise :class:`~mpsensor.errors.InvalidArgumentError`, naming the argument.

SI units (m, s, rad), angles counter-clockwise.

The module exceeds ~600 lines because it is one algorithm family (the
turn-then-straight time equation and its three root finders, plus the
holonomic bound), whose correctness arguments are written next to the code.
"""

from __future__ import annotations

import math
import sys
import time as _time
import types
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mpsensor._casadi import build_once
from mpsensor._validation import (
    broadcast_rows,
    check_choice,
    check_instance,
    check_per_problem,
    check_positive,
    check_rows,
    fail,
)
from mpsensor.geometry import side_distances
from mpsensor.scenario import Workspace
from mpsensor.status import SolverStats, Status, from_cvxpy, from_rootfinder

__all__ = [
    "HOLONOMIC_SOLVERS",
    "METHODS",
    "TURN_RULES",
    "InterceptSolution",
    "TurnStraightPath",
    "intercept",
    "intercept_holonomic",
    "turn_straight_path",
]

#: Root-finding methods of :func:`intercept`.
METHODS: tuple[str, ...] = ("newton", "bracket", "casadi")
#: Turn-selection rules (see the module docstring).
TURN_RULES: tuple[str, ...] = ("shortest", "paper")
#: Solvers of :func:`intercept_holonomic`.
HOLONOMIC_SOLVERS: tuple[str, ...] = ("closed_form", "socp")

_TWO_PI = 2.0 * math.pi
_HALF_PI = 0.5 * math.pi
_ARC_SNAP = 1e-10  # arcs within this of 2 pi are a rounded zero arc (rad)
_INACCURATE_RTOL = 1e-6  # residual up to this * scale: OPTIMAL_INACCURATE
_FAST_SAMPLES = 65  # samples per continuous piece when |v_tau| >= v_max
_BRACKET_GRID = 2048  # grid intervals of method="bracket"
_MAX_ITER = 100
_WORKSPACE_RTOL = 1e-9  # points within 1e-9 L outside S count as inside
_MSG_OK = "interception found: |residual| <= tol * scale"
_MSG_INACCURATE = "interception found, residual above tol * scale (<= max(1e-6, tol) * scale)"


# --------------------------------------------------------------------------
# results


@dataclass(frozen=True)
class InterceptSolution:
    """Result of :func:`intercept` or :func:`intercept_holonomic`.

    Vectorized over ``P`` problems; every field is a scalar (``point`` of shape
    ``(2,)``) when all the inputs were single problems.  Fields of problems
    with status ``NO_SOLUTION`` are NaN (``turn`` is ``""``).

    The record carries the result core of mpsensor under the same names
    (``status``, ``message``, ``stats``, keyword-only, and :attr:`ok`), but
    it is not a :class:`~mpsensor.status.SolverResult`: ``status`` and
    ``message`` are arrays, one entry per problem, and ``stats`` describes
    the whole call.

    Attributes
    ----------
    time : ndarray, shape (P,)
        Interception time :math:`t` from the start of the pursuit, s.
    point : ndarray, shape (P, 2)
        Interception point :math:`\\delta = \\tau_0 + t v_\\tau`, m.
    turn : ndarray of str, shape (P,)
        ``"L"`` or ``"R"``: the circle the pursuer turns on (``""`` for the
        holonomic pursuer, which does not turn).
    arc : ndarray, shape (P,)
        Turn angle swept, rad, in ``[0, 2 pi)`` (0 for the holonomic pursuer).
    path_length : ndarray, shape (P,)
        Length of the turn-then-straight path to ``point``, m.  It equals
        ``v_max * time`` up to ``residual``, and is shorter when
        ``exact_root`` is False (the pursuer arrives early).
    exact_root : ndarray of bool, shape (P,)
        True if the time equation has an exact root at ``time``; False when
        the equation jumps over 0 (erratum C2) and ``time`` is the earliest
        feasible time.
    residual : ndarray, shape (P,)
        :math:`|t V_{p,\\max} - \\ell(\\delta)|`, m.
    status : ndarray of Status, shape (P,)
        See :class:`~mpsensor.status.Status`.
    message : ndarray of str, shape (P,)
        What happened, per problem.
    stats : SolverStats
        Of the whole call: ``solver`` is the method (``"newton"``,
        ``"bracket"``, ``"casadi"``, ``"closed_form"`` or ``"socp"``),
        ``iterations`` the most iterations any problem took (0 where they
        are not counted: ``"bracket"``, ``"closed_form"``), ``wall_time``
        the time of the call, s.
    """

    time: NDArray[np.float64] | float
    point: NDArray[np.float64]
    turn: NDArray[np.str_] | str
    arc: NDArray[np.float64] | float
    path_length: NDArray[np.float64] | float
    exact_root: NDArray[np.bool_] | bool
    residual: NDArray[np.float64] | float
    status: NDArray[np.object_] | Status = field(kw_only=True)
    message: NDArray[np.object_] | str = field(kw_only=True)
    stats: SolverStats = field(default_factory=lambda: SolverStats("none"), kw_only=True)

    @property
    def ok(self) -> NDArray[np.bool_] | bool:
        """True where the status is ``OPTIMAL`` or ``OPTIMAL_INACCURATE``."""
        if isinstance(self.status, Status):
            return self.status.ok
        status = np.asarray(self.status, dtype=object)
        return (status == Status.OPTIMAL) | (status == Status.OPTIMAL_INACCURATE)


class TurnStraightPath(NamedTuple):
    """Turn-then-straight paths of :func:`turn_straight_path` (arrays of shape (P,) or (P, 2)).

    Attributes
    ----------
    length : ndarray, shape (P,)
        Path length :math:`r_t\\phi + \\lVert p_1 - \\delta\\rVert`, m.
    arc : ndarray, shape (P,)
        Turn angle swept, rad.
    turn : ndarray of str, shape (P,)
        ``"L"`` or ``"R"``.
    centre : ndarray, shape (P, 2)
        Centre of the turn circle, m.
    tangent_point : ndarray, shape (P, 2)
        :math:`p_1`, where the pursuer leaves the circle, m.
    final_heading : ndarray, shape (P,)
        Heading on the straight leg, rad, in ``(-pi, pi]``.
    """

    length: NDArray[np.float64]
    arc: NDArray[np.float64]
    turn: NDArray[np.str_]
    centre: NDArray[np.float64]
    tangent_point: NDArray[np.float64]
    final_heading: NDArray[np.float64]


# --------------------------------------------------------------------------
# argument handling


_STATUSES = np.empty(len(Status), dtype=object)
_STATUSES[:] = list(Status)  # _STATUSES[code] -> object array of Status, vectorized
_CODE = {st: i for i, st in enumerate(Status)}


def _status_array(n: int, status: Status) -> NDArray[np.object_]:
    """Object array of ``n`` Status members (``np.full`` would store plain str)."""
    out = np.empty(n, dtype=object)
    out[:] = [status] * n
    return out


def _check_workspace(workspace: Any) -> Workspace | None:
    if workspace is not None:
        check_instance("workspace", workspace, Workspace, "mpsensor.scenario.Workspace or None")
    return workspace


# --------------------------------------------------------------------------
# geometry (body frame of the pursuer: x forward, y to the left)


def _arc_left(ef, es, r, lam):
    """Arc swept by a left turn to face ``(ef, es)`` (C1); right turn: pass ``-es``.

    The tangent point is at polar angle ``atan2(es - r, ef) - atan2(lam, r)``
    about the centre ``(0, r)``, the start at ``-pi/2``.
    """
    raw = np.arctan2(es - r, ef) - np.arctan2(lam, r) + _HALF_PI
    raw = np.where((ef == 0.0) & (es == 0.0), 0.0, raw)  # delta = p0 (also for r = 0)
    arc = np.mod(raw, _TWO_PI)
    return np.where(arc > _TWO_PI - _ARC_SNAP, 0.0, arc)


class _Eval(NamedTuple):
    F: NDArray  # time-equation value, m
    dF: NDArray  # dF/dt, m/s
    length: NDArray  # path length, m
    arc: NDArray  # rad
    left: NDArray  # bool
    lam: NDArray  # straight-leg length, m


def _paths(ef, es, r, rule, avail_left=None, avail_right=None):
    """Chosen path to body-frame points; availabilities default to the closed-disk test."""
    e2 = ef * ef + es * es
    q = 2.0 * r * es
    lam2_l = e2 - q  # |c_L - delta|^2 - r^2, without cancellation of r^2
    lam2_r = e2 + q
    if avail_left is None:
        avail_left = lam2_l >= 0.0
        avail_right = lam2_r >= 0.0
    lam_l = np.sqrt(np.maximum(lam2_l, 0.0))
    lam_r = np.sqrt(np.maximum(lam2_r, 0.0))
    arc_l = _arc_left(ef, es, r, lam_l)
    arc_r = _arc_left(ef, -es, r, lam_r)
    len_l = r * arc_l + lam_l
    len_r = r * arc_r + lam_r
    if rule == "shortest":
        prefer_left = (len_l < len_r) | ((len_l == len_r) & (arc_l <= arc_r))
    else:  # "paper": nearest centre, |c_R - d|^2 - |c_L - d|^2 = 4 r es; ties to c_R
        prefer_left = es > 0.0
    left = avail_left & (prefer_left | ~avail_right)
    return (
        np.where(left, len_l, len_r),
        np.where(left, arc_l, arc_r),
        left,
        np.where(left, lam_l, lam_r),
    )


class _Batch:
    """Problems in the pursuer's body frame, flat arrays of shape (n,)."""

    def __init__(self, ef0, es0, vf, vs, v_max, r, rule):
        self.ef0, self.es0, self.vf, self.vs = ef0, es0, vf, vs
        self.v_max, self.r, self.rule = v_max, r, rule
        self.n = len(ef0)
        self.dist = np.hypot(ef0, es0)
        self.speed = np.hypot(vf, vs)

    def take(self, idx: NDArray) -> _Batch:
        sub = _Batch.__new__(_Batch)
        for key in ("ef0", "es0", "vf", "vs", "v_max", "r", "dist", "speed"):
            setattr(sub, key, getattr(self, key)[idx])
        sub.rule, sub.n = self.rule, len(idx)
        return sub

    def evaluate(self, t, avail_left=None, avail_right=None) -> _Eval:
        """F, dF/dt and the path at times ``t`` of shape (n, ...)."""
        shape = (-1,) + (1,) * (np.ndim(t) - 1)
        vf, vs = self.vf.reshape(shape), self.vs.reshape(shape)
        v_max, r = self.v_max.reshape(shape), self.r.reshape(shape)
        ef = self.ef0.reshape(shape) + t * vf
        es = self.es0.reshape(shape) + t * vs
        length, arc, left, lam = _paths(ef, es, r, self.rule, avail_left, avail_right)
        h = np.where(left, arc, -arc)  # final heading relative to theta
        dF = vf * np.cos(h) + vs * np.sin(h) - v_max
        return _Eval(length - v_max * t, dF, length, arc, left, lam)

    def lam2(self, t, sign: float):
        """|c - delta(t)|^2 - r^2 for the left (sign=+1) or right (-1) circle."""
        shape = (-1,) + (1,) * (np.ndim(t) - 1)
        ef = self.ef0.reshape(shape) + t * self.vf.reshape(shape)
        es = self.es0.reshape(shape) + t * self.vs.reshape(shape)
        return ef * ef + es * es - 2.0 * sign * self.r.reshape(shape) * es

    def crossings(self, sign: float) -> tuple[NDArray, NDArray]:
        """Times where delta(t) crosses the left (+1) or right (-1) circle (NaN: none)."""
        a = self.speed**2
        b = self.ef0 * self.vf + self.es0 * self.vs - sign * self.r * self.vs
        c = self.dist**2 - 2.0 * sign * self.r * self.es0
        disc = b * b - a * c
        ok = (a > 0.0) & (disc > 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            q = -(b + np.copysign(np.sqrt(np.where(ok, disc, 0.0)), b))
            t1 = np.where(ok, q / np.where(ok, a, 1.0), np.nan)
            t2 = np.where(ok & (q != 0.0), c / np.where(q != 0.0, q, 1.0), np.nan)
        return t1, t2


def _holonomic_roots(dist2, dot, a):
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


def _window(batch: _Batch) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Search window ``[t_lo, t_hi]``, existence and the tolerance scale per problem."""
    v_max = batch.v_max
    a = v_max**2 - batch.speed**2
    t1, t2, exists = _holonomic_roots(batch.dist**2, batch.ef0 * batch.vf + batch.es0 * batch.vs, a)
    reach = batch.dist + (_TWO_PI + 2.0) * batch.r
    with np.errstate(divide="ignore", invalid="ignore"):
        t_hi_slow = reach / (v_max - batch.speed)
    t_hi = np.where(a > 0.0, t_hi_slow, np.where(a == 0.0, t1 + 4.0 * reach / v_max, t2))
    t_hi = np.where(exists, np.maximum(t_hi, t1), np.nan)
    scale = batch.dist + batch.r + v_max * np.where(exists, t1, 0.0)
    return t1, t_hi, exists, scale


# --------------------------------------------------------------------------
# root finding


class _Found(NamedTuple):
    kind: NDArray  # 0: no feasible time, 1: at a piece start, 2: root in [lo, hi]
    t: NDArray  # kind 1: the time; kind 2: lo
    lo: NDArray
    hi: NDArray
    F_lo: NDArray
    avail_left: NDArray
    avail_right: NDArray
    end: NDArray  # right end of the piece


def _first_feasible(batch: _Batch, t_lo, t_hi, atol, samples: int) -> _Found:
    """Locate the first t in [t_lo, t_hi] with F <= atol on continuous pieces."""
    n = batch.n
    cuts = [t_lo]
    for sign in (1.0, -1.0):
        for tc in batch.crossings(sign):
            inside = np.isfinite(tc) & (tc > t_lo) & (tc < t_hi)
            cuts.append(np.where(inside, tc, t_hi))
    cuts.append(t_hi)
    bounds = np.sort(np.column_stack(cuts), axis=1)  # (n, 6)
    left_t, right_t = bounds[:, :-1], bounds[:, 1:]
    valid = right_t > left_t
    valid[:, 0] = True
    mid = 0.5 * (left_t + right_t)
    tiny = -1e-12 * (batch.dist + batch.r)[:, None] ** 2
    av_l = batch.lam2(mid, 1.0) >= tiny
    av_r = batch.lam2(mid, -1.0) >= tiny
    frac = np.linspace(0.0, 1.0, samples)
    ts = left_t[..., None] + (right_t - left_t)[..., None] * frac  # (n, 5, samples)
    ev = batch.evaluate(ts, av_l[..., None], av_r[..., None])
    feasible = (ev.F <= atol[:, None, None]) & valid[..., None]
    flat = feasible.reshape(n, -1)
    has = flat.any(axis=1)
    first = np.argmax(flat, axis=1)
    k, j = np.divmod(first, samples)
    rows = np.arange(n)
    jm = np.maximum(j - 1, 0)
    kind = np.where(has, np.where(j == 0, 1, 2), 0)
    t_at = ts[rows, k, j]
    lo = ts[rows, k, jm]
    return _Found(
        kind=kind,
        t=np.where(kind == 1, t_at, lo),
        lo=lo,
        hi=t_at,
        F_lo=ev.F[rows, k, jm],
        avail_left=av_l[rows, k],
        avail_right=av_r[rows, k],
        end=right_t[rows, k],
    )


def _polish(batch: _Batch, t, avail_left, avail_right, lo, hi, steps: int = 2) -> NDArray:
    """Up to ``steps`` plain Newton steps from ``t``, each kept only if it stays in
    ``[lo, hi]`` and reduces ``|F|`` (for iterates already within tolerance)."""
    ev = batch.evaluate(t, avail_left, avail_right)
    F, dF = ev.F, ev.dF
    for _ in range(steps):
        with np.errstate(divide="ignore", invalid="ignore"):
            tp = t - F / dF
        ok = np.isfinite(tp) & (tp >= lo) & (tp <= hi) & (F != 0.0)
        if not ok.any():
            break
        ev = batch.evaluate(np.where(ok, tp, t), avail_left, avail_right)
        better = ok & (np.abs(ev.F) < np.abs(F))
        t = np.where(better, tp, t)
        F, dF = np.where(better, ev.F, F), np.where(better, ev.dF, dF)
    return t


def _newton(batch: _Batch, found: _Found, atol, tol: float) -> tuple[NDArray, NDArray]:
    """Safeguarded Newton on [lo, hi] (F(lo) > atol >= F(hi)); returns (t, iterations).

    A Newton step that leaves the bracket (or a non-decreasing F) is replaced
    by bisection.  Stops when ``|F| <= atol`` and the next Newton step is at
    most ``tol * hi``; that next step is then taken too (a polishing step,
    kept if it stays in the piece and reduces ``|F|``), so the
    time is accurate to rounding, not only to ``tol``.  A bracket collapsed to
    a few ulps without a root is a jump over 0: ``hi`` is returned.
    """
    eps = np.finfo(float).eps
    lo, hi = found.lo.copy(), found.hi.copy()
    tol_t = tol * np.maximum(hi, np.finfo(float).tiny)
    av_l, av_r = found.avail_left, found.avail_right
    t = lo.copy()
    ev = batch.evaluate(t, av_l, av_r)
    F, dF = ev.F, ev.dF
    out_t = t.copy()
    iters = np.full(batch.n, _MAX_ITER, dtype=int)
    polish: list[tuple[NDArray, ...]] = []
    active = np.arange(batch.n)
    sub = batch
    for it in range(1, _MAX_ITER + 1):
        with np.errstate(divide="ignore", invalid="ignore"):
            tn = t - F / dF
        bad = ~(dF < 0.0) | ~(tn > lo) | ~(tn < hi)  # step leaves the bracket
        tn = np.where(bad, 0.5 * (lo + hi), tn)
        ev = sub.evaluate(tn, av_l, av_r)
        pos = ev.F > 0.0
        lo = np.where(pos, tn, lo)
        hi = np.where(pos, hi, tn)
        t, F, dF = tn, ev.F, ev.dF
        with np.errstate(divide="ignore", invalid="ignore"):
            small_step = np.abs(F) <= tol_t[active] * -dF  # next Newton step <= tol * hi
        converged = (np.abs(F) <= atol[active]) & small_step
        collapsed = ~converged & (hi - lo <= 4.0 * eps * np.abs(hi))
        done = converged | collapsed
        if done.any():
            out_t[active[done]] = np.where(collapsed, hi, t)[done]
            iters[active[done]] = it
            c = np.abs(F) <= atol[active]  # within tolerance (a jump is far outside)
            polish.append((active[c], t[c]))
            keep = ~done
            if not keep.any():
                break
            active = active[keep]
            sub = batch.take(active)
            lo, hi, t, F, dF = lo[keep], hi[keep], t[keep], F[keep], dF[keep]
            av_l, av_r = found.avail_left[active], found.avail_right[active]
    else:
        out_t[active] = t  # iteration limit: best iterate, status decided by the residual
    if polish:
        idx, t = (np.concatenate(x) for x in zip(*polish, strict=True))
        out_t[idx] = _polish(
            batch.take(idx),
            t,
            found.avail_left[idx],
            found.avail_right[idx],
            found.lo[idx],
            found.end[idx],
            steps=1,
        )
    return out_t, iters


def _casadi_rootfinder(rule: str, tol: float) -> Any:
    """CasADi Newton rootfinder on F of one piece (built once per rule and tol).

    Unknown ``x = t / t_ref``, equation ``F(t) / scale = 0`` (both normalised,
    so that the absolute tolerances of CasADi are relative ones): ``abstol =
    max(1e-3 tol, 1e-15)`` (the time error is the residual over ``|F'|``, which
    can be small), ``abstolStep = 1e-14``.
    """
    return build_once("intercept_rootfinder", (rule, tol), lambda: _build_rootfinder(rule, tol))


def _build_rootfinder(rule: str, tol: float) -> Any:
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
        raw = ca.atan2(side_es - r, ef) - ca.atan2(lam, r) + _HALF_PI
        m = raw - _TWO_PI * ca.floor(raw / _TWO_PI)
        return ca.if_else(m > _TWO_PI - _ARC_SNAP, 0, m)

    arc_l, arc_r = arc(es, lam_l), arc(-es, lam_r)
    len_l, len_r = r * arc_l + lam_l, r * arc_r + lam_r
    if rule == "shortest":
        prefer_left = ca.logic_or(len_l < len_r, ca.logic_and(len_l == len_r, arc_l <= arc_r))
    else:
        prefer_left = es > 0
    left = ca.logic_and(av_l > 0.5, ca.logic_or(prefer_left, av_r < 0.5))
    g = (ca.if_else(left, len_l, len_r) - v_max * t) / scale
    opts = {
        "abstol": max(1e-3 * tol, 1e-15),
        "abstolStep": 1e-14,
        "max_iter": _MAX_ITER,
        "error_on_fail": False,
    }
    return ca.rootfinder("mpsensor_intercept", "newton", {"x": x, "p": p, "g": g}, opts)


class _Roots(NamedTuple):
    """Outcome of :func:`_casadi_solve`, per problem."""

    t: NDArray  # the root, NaN where the rootfinder raised
    status: list[Status | None]  # None: OPTIMAL so far (the residual check follows)
    message: list[str | None]
    iterations: int  # most iterations of any problem


def _casadi_solve(batch: _Batch, found: _Found, scale, tol: float) -> _Roots:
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


def _bracket_reference(batch: _Batch, t_lo, t_hi, atol) -> tuple[NDArray, NDArray]:
    """Grid scan of the full F (closed-disk test at each point), then brentq.

    The grid is uniform (2049 points) plus the times where delta(t) crosses a
    turn circle and their neighbours at +-1e-12 relative, so that a window of
    feasibility between two crossings (a target passing close to the
    pursuer, between its two circles) is not stepped over.  Returns
    ``(t, found)``; ``t`` is NaN where no t with F <= atol was found.
    """
    from scipy.optimize import brentq

    n = batch.n
    t_out = np.full(n, np.nan)
    found = np.zeros(n, dtype=bool)
    frac = np.linspace(0.0, 1.0, _BRACKET_GRID + 1)
    chunk = max(1, 2_000_000 // len(frac))
    for start in range(0, n, chunk):
        idx = np.arange(start, min(n, start + chunk))
        sub = batch.take(idx)
        ts = t_lo[idx, None] + (t_hi - t_lo)[idx, None] * frac
        cross = np.column_stack([*sub.crossings(1.0), *sub.crossings(-1.0)])
        cross = np.concatenate([cross * (1.0 - 1e-12), cross, cross * (1.0 + 1e-12)], axis=1)
        keep = np.isfinite(cross) & (cross > t_lo[idx, None]) & (cross < t_hi[idx, None])
        ts = np.sort(np.concatenate([ts, np.where(keep, cross, t_hi[idx, None])], axis=1))
        F = sub.evaluate(ts).F
        feas = F <= atol[idx, None]
        has = feas.any(axis=1)
        first = np.argmax(feas, axis=1)
        for m in np.flatnonzero(has):
            i, j = idx[m], first[m]
            if j == 0:
                t_out[i], found[i] = ts[m, 0], True
                continue
            one = sub.take(np.array([m]))

            def f(x, one=one):
                return float(one.evaluate(np.array([x])).F[0])

            a, b = ts[m, j - 1], ts[m, j]
            if f(b) >= 0.0:  # 0 <= F(b) <= atol: b is accepted
                t_out[i], found[i] = b, True
                continue
            xtol = 1e-15 * max(abs(b), 1e-300)
            x = brentq(f, a, b, xtol=xtol, rtol=4 * np.finfo(float).eps, maxiter=200)
            if f(x) > atol[i]:  # left of a jump down: step onto the feasible side
                for _ in range(8):
                    x = min(b, x + 2 * xtol)
                    if f(x) <= atol[i]:
                        break
            t_out[i], found[i] = x, True
    return t_out, found


class _Times(NamedTuple):
    """Interception times found by one method, flat arrays of shape (n,)."""

    time: NDArray  # NaN where none was found
    code: NDArray  # int8 index into _STATUSES
    message: NDArray  # object array of str ("" where nothing was said yet)
    avail_left: NDArray  # circle availability of the piece of the time
    avail_right: NDArray
    explicit: NDArray  # availability given by a piece (else the closed-disk test)
    iterations: int  # most iterations of any problem (0: not counted)


def _find_times(batch: _Batch, method: str, tol: float) -> tuple[_Times, NDArray]:
    """The first interception time of every problem by ``method``; also ``scale``."""
    n = batch.n
    t_lo, t_hi, exists, scale = _window(batch)
    atol = tol * scale
    time = np.full(n, np.nan)
    code = np.full(n, _CODE[Status.NO_SOLUTION], dtype=np.int8)  # index into _STATUSES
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

    if method == "bracket":
        t_ref = np.where(fast, t_lo, 0.0)
        idx = np.flatnonzero(exists)
        tb, ok = _bracket_reference(batch.take(idx), t_ref[idx], t_hi[idx], atol[idx])
        time[idx[ok]] = tb[ok]
        code[idx[ok]] = _CODE[Status.OPTIMAL]
        miss = idx[~ok]
    else:
        miss_list = []
        for group, samples in ((~fast & exists, 2), (fast & exists, _FAST_SAMPLES)):
            idx = np.flatnonzero(group)
            if idx.size == 0:
                continue
            sub = batch.take(idx)
            found = _first_feasible(sub, t_lo[idx], t_hi[idx], atol[idx], samples)
            av_l[idx], av_r[idx] = found.avail_left, found.avail_right
            explicit[idx] = True
            miss_list.append(idx[found.kind == 0])
            at = found.kind == 1
            if at.any():  # F(t) <= atol at a piece start: refine if F(t) > 0 (root just after)
                a = np.flatnonzero(at)
                time[idx[a]] = _polish(
                    sub.take(a),
                    found.t[a],
                    found.avail_left[a],
                    found.avail_right[a],
                    found.t[a],
                    found.end[a],
                )
            code[idx[at]] = _CODE[Status.OPTIMAL]
            root = np.flatnonzero(found.kind == 2)
            if root.size == 0:
                continue
            rsub = sub.take(root)
            rfound = _Found(*(np.asarray(f)[root] for f in found))
            if method == "newton":
                tr, iters = _newton(rsub, rfound, atol[idx[root]], tol)
                time[idx[root]] = tr
                code[idx[root]] = _CODE[Status.OPTIMAL]
                iterations = max(iterations, int(iters.max()))
            else:
                roots = _casadi_solve(rsub, rfound, scale[idx[root]], tol)
                time[idx[root]] = roots.t
                iterations = max(iterations, roots.iterations)
                for m, i in enumerate(idx[root]):
                    st = roots.status[m]
                    code[i] = _CODE[st if st is not None else Status.OPTIMAL]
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
        code[i] = _CODE[Status.SOLVER_ERROR]
        message[i] = f"no sign change of the time equation up to t_hi = {t_hi[i]:.9g} s"
    return _Times(time, code, message, av_l, av_r, explicit, iterations), scale


def _verify(
    batch: _Batch,
    found: _Times,
    tau0: NDArray,
    vel: NDArray,
    tol: float,
    scale: NDArray,
    workspace: Workspace | None,
) -> dict[str, NDArray]:
    """The fields of the solution at the times found, the residual checked.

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
    point = tau0 + ts[:, None] * vel

    ok_run = solved & (code == _CODE[Status.OPTIMAL])
    loose = max(_INACCURATE_RTOL, tol) * scale
    accurate = ok_run & (residual <= atol)
    inaccurate = ok_run & ~accurate & (residual <= loose)
    jump = ok_run & ~accurate & (F < -loose)  # a jump is O(r_t), far above rounding
    failed = ok_run & ~accurate & (F > loose)
    exact = accurate | inaccurate
    message[accurate & (message == "")] = _MSG_OK
    code[inaccurate] = _CODE[Status.OPTIMAL_INACCURATE]
    message[inaccurate] = _MSG_INACCURATE
    code[failed] = _CODE[Status.LIMIT_REACHED]
    for i in np.flatnonzero(failed):
        message[i] = f"no convergence: residual {residual[i]:.3e} m > 1e-6 * scale"
    for i in np.flatnonzero(jump):
        message[i] = (
            f"no exact root (erratum C2): the time equation jumps below 0 at t = {ts[i]:.9g} s, "
            "where delta crosses a turn circle; earliest feasible time returned"
        )
    if workspace is not None:
        ok_code = (code == _CODE[Status.OPTIMAL]) | (code == _CODE[Status.OPTIMAL_INACCURATE])
        leaves = solved & _outside(point, workspace) & ok_code
        code[leaves] = _CODE[Status.INFEASIBLE]
        for i in np.flatnonzero(leaves):
            message[i] = f"target leaves S before interception at t = {ts[i]:.9g} s"

    nan = ~solved
    time[nan] = np.nan
    point[nan] = np.nan
    length[nan] = np.nan
    arc = np.where(nan, np.nan, arc)
    residual[nan] = np.nan
    return {
        "time": time,
        "point": point,
        "turn": np.where(nan, "", np.where(left, "L", "R")),
        "arc": arc,
        "path_length": length,
        "exact_root": exact,
        "residual": residual,
        "status": _STATUSES[code],
        "message": message,
    }


# --------------------------------------------------------------------------
# public API


def turn_straight_path(
    pursuer_pose: ArrayLike,
    turn_radius: ArrayLike,
    point: ArrayLike,
    *,
    turn_rule: str = "shortest",
) -> TurnStraightPath:
    """Turn-then-straight path from a pose to a point (the geometry of eq. 3.16).

    Parameters
    ----------
    pursuer_pose : array_like, shape (P, 3) or (3,)
        ``[x, y, theta]``: position (m) and heading (rad).
    turn_radius : float or array_like, shape (P,)
        :math:`r_t = V_{p,\\max}/\\omega_{\\max} \\ge 0`, m.
    point : array_like, shape (P, 2) or (2,)
        Target point :math:`\\delta`, m.
    turn_rule : {"shortest", "paper"}
        Turn selection (module docstring); a point inside a circle always
        uses the other circle (C2).

    Returns
    -------
    TurnStraightPath
        Arrays over the ``P`` problems (always arrays).

    Raises
    ------
    InvalidArgumentError
        For malformed arguments, naming the argument.
    """
    check_choice("turn_rule", turn_rule, TURN_RULES)
    pose, _ = check_rows("pursuer_pose", pursuer_pose, 3)
    pts, _ = check_rows("point", point, 2)
    rule = "must be >= 0 and finite, a number or shape (P,)"
    try:
        r = np.asarray(turn_radius, dtype=float)
    except (TypeError, ValueError, OverflowError):
        fail("turn_radius", rule, turn_radius)
    if r.ndim > 1 or not np.isfinite(r).all() or (r < 0).any():
        fail("turn_radius", rule, turn_radius)
    n, arr = broadcast_rows({"pursuer_pose": pose, "point": pts, "turn_radius": np.atleast_1d(r)})
    pose, pts, r = arr["pursuer_pose"], arr["point"], arr["turn_radius"]
    c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
    dx, dy = pts[:, 0] - pose[:, 0], pts[:, 1] - pose[:, 1]
    ef, es = c * dx + s * dy, -s * dx + c * dy
    length, arc, left, lam = _paths(ef, es, r, turn_rule)
    heading = pose[:, 2] + np.where(left, arc, -arc)
    normal = np.where(left, 1.0, -1.0)[:, None] * np.column_stack([-s, c])
    centre = pose[:, :2] + r[:, None] * normal
    tangent = pts - lam[:, None] * np.column_stack([np.cos(heading), np.sin(heading)])
    return TurnStraightPath(
        length=length,
        arc=arc,
        turn=np.where(left, "L", "R"),
        centre=centre,
        tangent_point=tangent,
        final_heading=np.angle(np.exp(1j * heading)),
    )


def _outside(points: NDArray, workspace: Workspace) -> NDArray:
    """Points more than ``1e-9 L`` outside ``S`` (:func:`~mpsensor.geometry.side_distances`)."""
    side = workspace.side
    return (side_distances(points, side) < -_WORKSPACE_RTOL * side).any(axis=-1)


def _package(single: bool, stats: SolverStats, **fields: Any) -> InterceptSolution:
    if single:
        out = {}
        for key, value in fields.items():
            v = value[0]
            if key == "point":
                out[key] = np.array(v, dtype=float)
            elif key == "status":
                out[key] = v
            elif key == "exact_root":
                out[key] = bool(v)
            elif key in ("turn", "message"):
                out[key] = str(v)
            else:
                out[key] = float(v)
        return InterceptSolution(**out, stats=stats)
    for value in fields.values():
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
    return InterceptSolution(**fields, stats=stats)


def _problems(
    pursuer_pose: ArrayLike,
    v_max: float | ArrayLike,
    omega_max: float | ArrayLike,
    target_position: ArrayLike,
    target_velocity: ArrayLike,
    turn_rule: str,
) -> tuple[bool, _Batch, NDArray, NDArray]:
    """Checked, broadcast problems of :func:`intercept` in the pursuer's body frame.

    Returns ``(single, batch, tau0, vel)``: whether every input was a single
    problem, the problems, and the target positions and velocities (n, 2).
    """
    pose, s1 = check_rows("pursuer_pose", pursuer_pose, 3)
    tau0, s2 = check_rows("target_position", target_position, 2)
    vel, s3 = check_rows("target_velocity", target_velocity, 2)
    vmax, s4 = check_per_problem("v_max", v_max)
    omega, s5 = check_per_problem("omega_max", omega_max, allow_inf=True)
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
    batch = _Batch(
        c * wx + s * wy,
        -s * wx + c * wy,
        c * vel[:, 0] + s * vel[:, 1],
        -s * vel[:, 0] + c * vel[:, 1],
        vmax,
        r,
        turn_rule,
    )
    return single, batch, tau0, vel


def intercept(
    pursuer_pose: ArrayLike,
    v_max: float | ArrayLike,
    omega_max: float | ArrayLike,
    target_position: ArrayLike,
    target_velocity: ArrayLike,
    *,
    workspace: Workspace | None = None,
    method: str = "newton",
    tol: float = 1e-9,
    turn_rule: str = "shortest",
) -> InterceptSolution:
    """Interception point and time of a target by a unicycle pursuer, eq. (3.16).

    Solves :math:`\\ell(\\tau_0 + t v_\\tau) = V_{p,\\max} t` for the smallest
    :math:`t \\ge 0` (errata C1-C3; see the module docstring).  A single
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
    method : {"newton", "bracket", "casadi"}
        ``"newton"``: vectorized safeguarded Newton (analytic derivative,
        bisection when a step leaves the bracket) on the first continuous
        piece of F that changes sign.  ``"bracket"``: reference; F on a grid
        of 2049 points of ``[0, t_hi]`` plus the circle-crossing times, first
        point with F <= 0, then :func:`scipy.optimize.brentq` (one problem at
        a time; closed-disk test for C2 at every point, no piece logic).
        ``"casadi"``: ``casadi.rootfinder("newton")`` on F restricted to the
        same piece as ``"newton"``, one problem at a time (its outcome
        mapped by :func:`mpsensor.status.from_rootfinder`).
    tol : float
        Relative tolerance on the residual (module docstring), > 0.
    turn_rule : {"shortest", "paper"}
        Turn selection (module docstring).

    Returns
    -------
    InterceptSolution
        Scalars when every input was a single problem.

    Raises
    ------
    InvalidArgumentError
        For malformed arguments, naming the argument.  Routine failures
        (no interception, solver trouble) are statuses, never exceptions.

    Notes
    -----
    Nine parameters, one over the package's limit of eight, by design: the
    five arrays of the vectorised problem are broadcast against each other
    (numpy style, one pursuer to many targets and vice versa), which a
    record of them would only wrap; the four options are keyword-only.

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
    """
    start = _time.perf_counter()
    check_choice("method", method, METHODS)
    check_choice("turn_rule", turn_rule, TURN_RULES)
    tol = check_positive("tol", tol)
    workspace = _check_workspace(workspace)
    single, batch, tau0, vel = _problems(
        pursuer_pose, v_max, omega_max, target_position, target_velocity, turn_rule
    )
    found, scale = _find_times(batch, method, tol)
    fields = _verify(batch, found, tau0, vel, tol, scale, workspace)
    stats = SolverStats(method, found.iterations, _time.perf_counter() - start)
    return _package(single, stats, **fields)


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
    solver: str = "closed_form",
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
    solver : {"closed_form", "socp"}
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
    check_choice("solver", solver, HOLONOMIC_SOLVERS)
    workspace = _check_workspace(workspace)
    p0, s1 = check_rows("pursuer_position", pursuer_position, 2)
    tau0, s2 = check_rows("target_position", target_position, 2)
    vel, s3 = check_rows("target_velocity", target_velocity, 2)
    vmax, s4 = check_per_problem("v_max", v_max)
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
    if solver == "closed_form":
        a = vmax**2 - (vel**2).sum(axis=1)
        t1, _, exists = _holonomic_roots((w**2).sum(axis=1), (w * vel).sum(axis=1), a)
        time = np.where(exists, t1, np.nan)
        status = _status_array(n, Status.NO_SOLUTION)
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
    if workspace is not None and solver == "closed_form":
        leaves = solved & _outside(point, workspace)
        status[leaves] = Status.INFEASIBLE
        for i in np.flatnonzero(leaves):
            message[i] = f"target leaves S before interception at t = {ts[i]:.9g} s"
    point[~solved] = np.nan
    length[~solved] = np.nan
    residual[~solved] = np.nan
    stats = SolverStats(solver, iterations, _time.perf_counter() - begin)
    return _package(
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


class _CallableModule(types.ModuleType):
    """This module, callable as :func:`intercept`.

    ``mpsensor.intercept`` names both this module and the top-level verb
    :func:`intercept`; once the module is imported, Python binds the package
    attribute to the module, so the module itself forwards calls to the
    function and ``mpsensor.intercept(...)`` works either way.
    """

    def __call__(self, *args: Any, **kwargs: Any) -> InterceptSolution:
        return intercept(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
