r"""The unicycle model (2.1), time-parametrized references and references through waypoints.

The pursuers move as the nonholonomic unicycle of eq. (2.1),

.. math::
    \dot x = v \cos\theta, \qquad \dot y = v \sin\theta, \qquad \dot\theta = \omega,

with the limits :math:`0 \le v \le v_{\max}` and :math:`|\omega| \le \omega_{\max}`
(turn radius :math:`r_t = v_{\max}/\omega_{\max}`).

The planning layers turn an A* channel into waypoints and pass them here;
this module knows the unicycle, never graphs or cells; the collision check
and the collision-safe reference are in :mod:`mpsensor.control.safety`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mpsensor._validation import (
    as_float_array,
    check_points,
    check_positive,
    check_real,
    fail,
)

__all__ = [
    "Reference",
    "trajectory_from_waypoints",
    "unicycle_step",
]


# ---------------------------------------------------------------- model


def unicycle_step(state: ArrayLike, control: ArrayLike, dt: ArrayLike) -> NDArray[np.float64]:
    r"""Exact integration of the unicycle (2.1) over ``dt`` with constant controls.

    With :math:`h = \omega\,\Delta t/2`, the arc of radius :math:`v/\omega`
    gives :math:`x^+ = x + \frac{v}{\omega}(\sin(\theta + 2h) - \sin\theta)`,
    :math:`y^+ = y - \frac{v}{\omega}(\cos(\theta + 2h) - \cos\theta)`, which
    is rewritten as

    .. math::
        x^+ = x + v\,\Delta t\,\operatorname{sinc}(h)\cos(\theta + h),\quad
        y^+ = y + v\,\Delta t\,\operatorname{sinc}(h)\sin(\theta + h),\quad
        \theta^+ = \theta + \omega\,\Delta t

    (:math:`\operatorname{sinc}(h) = \sin h / h`, 1 at 0): exact for every
    :math:`\omega`, and the straight line :math:`\omega = 0` needs no special
    case or small-angle branch.

    Parameters
    ----------
    state : array_like, shape (..., 3)
        ``[x, y, theta]``, metres and radians.
    control : array_like, shape (..., 2)
        ``[v, omega]``, m/s and rad/s; broadcast against ``state``.
    dt : float or array_like, shape (...)
        Step, seconds (negative integrates backwards).

    Returns
    -------
    ndarray, shape (..., 3)
        The state after ``dt``; the heading is not wrapped.
    """
    s = as_float_array("state", state, shape=(3,))
    u = as_float_array("control", control, shape=(2,))
    dt = as_float_array("dt", dt)
    v, omega = u[..., 0], u[..., 1]
    theta = s[..., 2]
    half = 0.5 * omega * dt
    chord = v * dt * np.sinc(half / np.pi)  # numpy's sinc is sin(pi x)/(pi x)
    mid = theta + half
    return np.stack(
        np.broadcast_arrays(
            s[..., 0] + chord * np.cos(mid), s[..., 1] + chord * np.sin(mid), theta + 2.0 * half
        ),
        axis=-1,
    )


def _wrap(angle):
    """Angle(s) wrapped to [-pi, pi)."""
    return (np.asarray(angle, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


# ---------------------------------------------------------------- references


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class Reference:
    """A time-parametrized unicycle trajectory.  Pure data.

    Parameters
    ----------
    times : array_like, shape (n,)
        Strictly increasing sample times, seconds (not necessarily uniform).
    states : array_like, shape (n, 3)
        ``[x, y, theta]`` at ``times``, metres and radians.  Headings are
        stored unwrapped (``numpy.unwrap``), so that interpolation turns the
        short way.
    controls : array_like, shape (n, 2)
        ``[v, omega]`` (m/s, rad/s) held on ``[times[j], times[j+1])``; the
        last row is the control after the end (normally zero: stopped).
    """

    times: np.ndarray
    states: np.ndarray
    controls: np.ndarray

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=float)
        x = np.asarray(self.states, dtype=float)
        u = np.asarray(self.controls, dtype=float)
        if t.ndim != 1 or len(t) < 1:
            fail("times", "must have shape (n,) with n >= 1", f"array of shape {t.shape}")
        n = len(t)
        if x.shape != (n, 3):
            fail("states", f"must have shape ({n}, 3)", f"array of shape {x.shape}")
        if u.shape != (n, 2):
            fail("controls", f"must have shape ({n}, 2)", f"array of shape {u.shape}")
        for name, a in (("times", t), ("states", x), ("controls", u)):
            if not np.all(np.isfinite(a)):
                fail(name, "must be finite", "non-finite values")
        if n > 1 and np.any(np.diff(t) <= 0):
            fail("times", "must be strictly increasing", t.tolist())
        x = x.copy()
        x[:, 2] = np.unwrap(x[:, 2])
        object.__setattr__(self, "times", _readonly(t))
        object.__setattr__(self, "states", _readonly(x))
        object.__setattr__(self, "controls", _readonly(u))

    @classmethod
    def _trusted(cls, times: np.ndarray, states: np.ndarray, controls: np.ndarray) -> Reference:
        """A reference from fresh float arrays this module built (shapes, finiteness
        and order hold by construction): no checks, no copies; headings unwrapped
        as in :meth:`__post_init__`."""
        ref = object.__new__(cls)
        states[:, 2] = _unwrap(states[:, 2])
        for name, a in (("times", times), ("states", states), ("controls", controls)):
            a.setflags(write=False)
            object.__setattr__(ref, name, a)
        return ref

    @property
    def t_start(self) -> float:
        """First time, seconds."""
        return float(self.times[0])

    @property
    def t_end(self) -> float:
        """Last time, seconds."""
        return float(self.times[-1])

    @property
    def duration(self) -> float:
        """``t_end - t_start``, seconds."""
        return self.t_end - self.t_start

    def sample(self, t: ArrayLike) -> NDArray[np.float64]:
        """States at times ``t`` by linear interpolation (heading unwrapped).

        Parameters
        ----------
        t : float or array_like, shape (...)
            Times, seconds; clamped to ``[t_start, t_end]`` (the reference
            holds its first and last states).

        Returns
        -------
        ndarray, shape (..., 3)
        """
        tq = np.asarray(t, dtype=float)
        cols = [np.interp(tq, self.times, self.states[:, j]) for j in range(3)]
        return np.stack(cols, axis=-1)

    def sample_controls(self, t: ArrayLike) -> NDArray[np.float64]:
        """Controls at times ``t`` (zero-order hold), shape (..., 2); the last
        row of :attr:`controls` after ``t_end``, the first before ``t_start``."""
        tq = np.asarray(t, dtype=float)
        j = np.clip(np.searchsorted(self.times, tq, side="right") - 1, 0, len(self.times) - 1)
        return self.controls[j]

    def integrate(self, state: ArrayLike, a: float, b: float) -> tuple[NDArray[np.float64], float]:
        """Follow the controls exactly from local time ``a`` to ``b``, s.

        The intervals between ``a``, the sample times in ``(a, b)`` and ``b``
        are integrated in order with their held controls (stopped intervals
        skipped), bit-for-bit as a loop of :func:`unicycle_step` calls.

        Parameters
        ----------
        state : array_like, shape (3,)
            ``[x, y, theta]`` at local time ``a``, metres and radians.
        a, b : float
            Local times, seconds; nothing moves when ``b <= a`` or
            ``a >= t_end``.

        Returns
        -------
        state : ndarray, shape (3,)
            At ``b`` (``state`` itself when nothing moves).
        distance : float
            Travelled, metres.
        """
        if b <= a or a >= self.t_end:
            return state, 0.0
        s = np.asarray(state, dtype=float)
        if s.shape != (3,):
            fail("state", "must have shape (3,)", f"array of shape {s.shape}")
        times = self.times
        # the samples in (a, b) are times[i:j]; the control held at a is row i - 1
        i, j = int(np.searchsorted(times, a, side="right")), int(np.searchsorted(times, b))
        if i == j:  # one interval: the step of unicycle_step, on scalars
            v, w = self.controls[max(i - 1, 0)]
            if v == 0.0 and w == 0.0:
                return state, 0.0
            h = b - a
            half = 0.5 * w * h
            chord = v * h * np.sinc(half / np.pi)
            mid = s[2] + half
            out = [s[0] + chord * np.cos(mid), s[1] + chord * np.sin(mid), s[2] + 2.0 * half]
            return np.array(out), abs(float(v)) * h
        pts = np.empty(j - i + 2)
        pts[0], pts[1:-1], pts[-1] = a, times[i:j], b
        lo = pts[:-1]
        u = self.controls[np.maximum(np.arange(i - 1, j), 0)]
        moving = (u[:, 0] != 0.0) | (u[:, 1] != 0.0)
        if not moving.any():
            return state, 0.0
        h = (pts[1:] - lo)[moving]
        v, w = u[moving, 0], u[moving, 1]
        dist = float(np.cumsum(np.abs(v) * h)[-1])
        return _chain(s, v, w, h)[-1].copy(), dist

    def window(self, t: float, horizon: int, dt: float) -> NDArray[np.float64]:
        """The states at ``t, t + dt, ..., t + horizon dt``, shape (horizon + 1, 3):
        the ``reference_window`` of :meth:`UnicycleMPC.step`."""
        return self.sample(float(t) + float(dt) * np.arange(int(horizon) + 1))


def _unwrap(theta: np.ndarray) -> np.ndarray:
    """``numpy.unwrap(theta)`` of a 1-D float array, bit for bit, without its
    work when no jump reaches pi (the headings of :func:`_chain`, whose steps
    are ``omega dt``): then unwrap adds zeros, which only turns ``-0.0`` into
    ``0.0`` after the first entry, as here."""
    if len(theta) > 1 and bool((np.abs(np.diff(theta)) < np.pi).all()):
        out = theta.copy()
        out[1:] += 0.0
        return out
    return np.unwrap(theta)


def trajectory_from_waypoints(
    waypoints: ArrayLike,
    v_max: float,
    omega_max: float,
    *,
    dt: float,
    start_heading: float | None = None,
    v_ref: float | None = None,
) -> Reference:
    r"""A time-parametrized reference through waypoints within the unicycle limits.

    Construction (every piece has constant controls, so the reference is an
    exact unicycle trajectory):

    1. Consecutive duplicate waypoints are dropped; the path is the polyline
       through the rest, with segment lengths :math:`L_i` and headings
       :math:`\psi_i`.
    2. At every interior waypoint with turn angle
       :math:`\varphi = \operatorname{wrap}(\psi_i - \psi_{i-1})` the corner is
       replaced by a circular fillet tangent to both segments, of radius
       :math:`\rho = v_{ref}/\omega_{\max}` (the tightest turn at cruise
       speed), which starts and ends at the distance
       :math:`d = \rho\tan(|\varphi|/2)` from the corner.  Each segment lends
       at most half its length to each of its corners (all of it for the
       first and last segments, which have one corner only).  If
       :math:`d` does not fit, the radius shrinks to fit and the speed on the
       fillet drops to :math:`\rho\,\omega_{\max}`.  Either way the fillet is
       driven at :math:`|\omega| = \omega_{\max}` for
       :math:`|\varphi|/\omega_{\max}` seconds, with :math:`0 < v \le v_{ref}`:
       no turning in place at corners.  A reversal (:math:`|\varphi| = \pi`)
       has no fillet of positive radius and degenerates to a turn in place.
    3. Straight pieces are driven at :math:`v_{ref}` with :math:`\omega = 0`.
    4. If ``start_heading`` differs from :math:`\psi_0`, the reference first
       turns in place at the first waypoint, the short way, at
       :math:`\omega_{\max}`.
    5. Each piece is sampled with ``ceil(duration / dt)`` equal steps (at
       most ``dt``; piece ends are samples, so the times are not uniform in
       general), the states are integrated exactly with
       :func:`unicycle_step` and the last sample, at the last waypoint, holds
       the control ``(0, 0)``.

    The path deviates from the polyline only on fillets, by at most
    :math:`\rho(1/\cos(\varphi/2) - 1)` at the corner.  To leave a tracking
    controller some authority, pass ``v_ref`` and ``omega_max`` below the
    robot's limits.

    Parameters
    ----------
    waypoints : array_like, shape (m, 2)
        Positions, metres.
    v_max : float
        Speed limit, m/s (> 0).
    omega_max : float
        Turn-rate limit, rad/s (> 0).
    dt : float
        Largest sampling step, seconds.
    start_heading : float, optional
        Initial heading, radians; default: the first segment's.
    v_ref : float, optional
        Cruise speed, m/s, ``0 < v_ref <= v_max``; default ``v_max``.

    Returns
    -------
    Reference
        Starting at time 0.  A single distinct waypoint gives a one-sample
        stationary reference.

    Examples
    --------
    Two metres east, then two north, at 1 m/s turning at most 2 rad/s (the
    corner becomes a quarter circle of radius 0.5 m):

    >>> ref = trajectory_from_waypoints([[0, 0], [2, 0], [2, 2]], 1.0, 2.0, dt=0.1)
    >>> round(ref.t_end, 4), ref.states[-1].round(6).tolist()
    (3.7854, [2.0, 2.0, 1.570796])
    """
    w = check_points("waypoints", waypoints)
    if len(w) == 0:
        fail("waypoints", "must have at least one point", "an empty array")
    v_max = check_positive("v_max", v_max)
    omega_max = check_positive("omega_max", omega_max)
    dt = check_positive("dt", dt)
    v = v_max if v_ref is None else check_positive("v_ref", v_ref)
    if v > v_max:
        fail("v_ref", f"must be <= v_max ({v_max})", v_ref)
    if start_heading is not None:
        start_heading = check_real("start_heading", start_heading)
    scale = max(1.0, float(np.max(np.abs(w))))
    keep = np.ones(len(w), dtype=bool)
    keep[1:] = np.linalg.norm(np.diff(w, axis=0), axis=1) > 1e-12 * scale
    w = w[keep]
    if len(w) == 1:
        heading = 0.0 if start_heading is None else start_heading
        return Reference([0.0], [[w[0, 0], w[0, 1], heading]], [[0.0, 0.0]])
    seg = np.diff(w, axis=0)
    length = np.linalg.norm(seg, axis=1)
    psi = np.arctan2(seg[:, 1], seg[:, 0])
    corners = _fillets(length, psi, v / omega_max, omega_max)
    heading0 = float(psi[0]) if start_heading is None else start_heading
    pieces = _pieces(length, psi, corners, (v, omega_max), start_heading, scale)
    return _sample_pieces(np.array([w[0, 0], w[0, 1], heading0]), pieces, dt)


def _fillets(length, psi, rho_nominal: float, omega_max: float):
    """Tangent length ``d``, fillet speed and turn angle at every waypoint (arrays (S + 1,)).

    Corner ``c`` (1..S-1) sits at waypoint ``c``, between segments ``c - 1``
    and ``c``; a reversal keeps ``d = 0`` (a turn in place).
    """
    n_seg = len(length)
    tangent = np.zeros(n_seg + 1)  # tangent length d at waypoint c
    arc_speed = np.zeros(n_seg + 1)
    phi = np.zeros(n_seg + 1)
    for c in range(1, n_seg):
        turn = float(_wrap(psi[c] - psi[c - 1]))
        if turn >= math.pi - 1e-12:  # wrap gives [-pi, pi): a reversal is -pi
            turn = -math.pi
        phi[c] = turn
        if abs(turn) < 1e-12:
            continue
        avail = min(
            length[c - 1] * (1.0 if c - 1 == 0 else 0.5),
            length[c] * (1.0 if c == n_seg - 1 else 0.5),
        )
        if abs(turn) > math.pi - 1e-9:  # reversal: turn in place
            continue
        t_half = math.tan(abs(turn) / 2.0)
        rho = min(rho_nominal, avail / t_half)
        tangent[c] = rho * t_half
        arc_speed[c] = rho * omega_max
    return tangent, arc_speed, phi


def _pieces(length, psi, corners, limits, start_heading, scale) -> list[tuple[float, float, float]]:
    """The constant-control pieces ``(duration, v, omega)``: an initial turn in
    place to the first segment's heading, then straights and fillets;
    ``limits = (v_ref, omega_max)``."""
    tangent, arc_speed, phi = corners
    v, omega_max = limits
    n_seg = len(length)
    pieces: list[tuple[float, float, float]] = []
    if start_heading is not None:
        turn0 = float(_wrap(psi[0] - start_heading))
        if turn0 != 0.0:
            pieces.append((abs(turn0) / omega_max, 0.0, math.copysign(omega_max, turn0)))
    for i in range(n_seg):
        straight = length[i] - tangent[i] - tangent[i + 1]
        if straight > 1e-12 * scale:
            pieces.append((straight / v, v, 0.0))
        c = i + 1
        if c < n_seg and abs(phi[c]) >= 1e-12:
            pieces.append((abs(phi[c]) / omega_max, arc_speed[c], math.copysign(omega_max, phi[c])))
    return pieces


def _chain(start, v, w, h) -> np.ndarray:
    r"""States after each of ``len(h)`` constant-control intervals from ``start``, shape (m + 1, 3).

    The chain of :func:`unicycle_step` calls, vectorised: with
    :math:`h_k = \omega_k\,\Delta t_k/2` and the chord
    :math:`v_k\,\Delta t_k\,\operatorname{sinc}(h_k)`, the headings and
    positions are running sums (``numpy.cumsum`` adds left to right) of the
    same terms, in the same order, as the loop, so the result is bit-for-bit
    the step-by-step integration.  No validation (private; ``v``, ``w``, ``h``
    are float arrays of one length, ``start`` a float array (3,)).
    """
    half = 0.5 * w * h
    chord = v * h * np.sinc(half / np.pi)  # numpy's sinc is sin(pi x)/(pi x)
    m = len(h)
    states = np.empty((m + 1, 3))
    theta = states[:, 2]
    theta[0] = start[2]
    theta[1:] = 2.0 * half
    np.cumsum(theta, out=theta)
    mid = theta[:-1] + half
    for j, trig in ((0, np.cos), (1, np.sin)):
        col = states[:, j]
        col[0] = start[j]
        col[1:] = chord * trig(mid)
        np.cumsum(col, out=col)
    return states


def _sample_pieces(start: np.ndarray, pieces, dt: float) -> Reference:
    """Each piece in ``ceil(duration / dt)`` equal steps, integrated exactly from
    ``start`` (:func:`_chain`); the last sample holds the control ``(0, 0)``."""
    if not pieces:
        return Reference(np.zeros(1), start[None, :], np.zeros((1, 2)))
    dur, pv, pw = np.array(pieces, dtype=float).T
    n = np.maximum(1, np.ceil(dur / dt - 1e-9)).astype(np.intp)
    h = np.repeat(dur / n, n)  # the step of every sample interval, s
    v = np.repeat(pv, n)
    w = np.repeat(pw, n)
    times = np.empty(len(h) + 1)
    times[0] = 0.0
    times[1:] = h
    np.cumsum(times, out=times)
    controls = np.zeros((len(h) + 1, 2))
    controls[:-1, 0], controls[:-1, 1] = v, w
    states = _chain(start, v, w, h)
    if not np.all(times[1:] > times[:-1]):  # a step below the clock's resolution
        return Reference(times, states, controls)  # raises, naming ``times``
    return Reference._trusted(times, states, controls)
