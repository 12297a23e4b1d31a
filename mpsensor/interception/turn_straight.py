r"""The turn-then-straight path of a unicycle pursuer, the geometry of eq. (3.16).

:func:`turn_straight_path` gives the path to given points (errata C1, C2 of
:mod:`mpsensor.interception`); ``Batch`` holds problems of
:func:`~mpsensor.interception.intercept` in the pursuer's body frame (x
forward, y to the left) and evaluates the time equation
:math:`F(t) = \ell(\delta(t)) - V t` and its derivative for the root finders.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mpsensor._validation import as_float_array, broadcast_rows, check_choice, check_rows, fail
from mpsensor.interception.records import TurnRule, TurnStraightPath

__all__ = ["turn_straight_path"]

TWO_PI = 2.0 * math.pi
HALF_PI = 0.5 * math.pi
ARC_SNAP = 1e-10  # arcs within this of 2 pi are a rounded zero arc (rad)


def _arc_left(ef, es, r, lam):
    """Arc swept by a left turn to face ``(ef, es)`` (C1); right turn: pass ``-es``.

    The tangent point is at polar angle ``atan2(es - r, ef) - atan2(lam, r)``
    about the centre ``(0, r)``, the start at ``-pi/2``.
    """
    raw = np.arctan2(es - r, ef) - np.arctan2(lam, r) + HALF_PI
    raw = np.where((ef == 0.0) & (es == 0.0), 0.0, raw)  # delta = p0 (also for r = 0)
    arc = np.mod(raw, TWO_PI)
    return np.where(arc > TWO_PI - ARC_SNAP, 0.0, arc)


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
    if rule is TurnRule.SHORTEST:
        prefer_left = (len_l < len_r) | ((len_l == len_r) & (arc_l <= arc_r))
    else:  # TurnRule.PAPER: nearest centre, |c_R - d|^2 - |c_L - d|^2 = 4 r es; ties to c_R
        prefer_left = es > 0.0
    left = avail_left & (prefer_left | ~avail_right)
    return (
        np.where(left, len_l, len_r),
        np.where(left, arc_l, arc_r),
        left,
        np.where(left, lam_l, lam_r),
    )


class Batch:
    """Problems in the pursuer's body frame, flat arrays of shape (n,)."""

    def __init__(self, ef0, es0, vf, vs, v_max, r, rule):
        self.ef0, self.es0, self.vf, self.vs = ef0, es0, vf, vs
        self.v_max, self.r, self.rule = v_max, r, rule
        self.n = len(ef0)
        self.dist = np.hypot(ef0, es0)
        self.speed = np.hypot(vf, vs)

    def take(self, idx: NDArray) -> Batch:
        sub = Batch.__new__(Batch)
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


def turn_straight_path(
    pursuer_pose: ArrayLike,
    turn_radius: ArrayLike,
    point: ArrayLike,
    *,
    turn_rule: TurnRule | str = TurnRule.SHORTEST,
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
    turn_rule : TurnRule or {"shortest", "paper"}
        Turn selection (:mod:`mpsensor.interception`); a point inside a circle always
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
    turn_rule = check_choice("turn_rule", turn_rule, TurnRule)
    pose, _ = check_rows("pursuer_pose", pursuer_pose, 3)
    pts, _ = check_rows("point", point, 2)
    rule = "must be >= 0 and finite, a number or shape (P,)"
    r = as_float_array("turn_radius", turn_radius, finite=False)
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
