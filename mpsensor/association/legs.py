r"""Manoeuvres: a track is a sequence of straight legs; the change-point test (layer 2).

A confirmed track's estimate is the straight line of its *current leg*.  A
target that changes course (a bounce at a wall, a turn) makes detections
that fail that line; the change-point test (:func:`continuity`,
:func:`odds`) decides whether a set of them, ``new`` (at least 2 distinct
times, all after the leg's last detection :math:`t_\ell`), starts a new
leg of the same track.  It holds when all of

1. **residual** (one line): the leg's detections together with ``new`` fail
   the fit gate of :mod:`~mpsensor.association.gates`
   (:math:`\sum\lVert r\rVert^2 > \chi^2_{2n-4}(P)\,\sigma^2`; noise-free:
   RMS > ``1e-9 L``), so one straight line does not explain them;
2. **a leg**: ``new`` passes the gates of one target (fit, speed in
   ``[speed_min, speed_max]`` within the noise, through S, disk entries)
   except the entry gate (the new leg starts inside S);
3. **continuity**: some change time :math:`\tau \in [t_\ell, t_1]`
   (:math:`t_1`: the first time of ``new``) puts both lines at one point:
   with :math:`d(\tau) = p_\mathrm{old}(\tau) - p_\mathrm{new}(\tau)` and
   :math:`s^2(\tau) = \sigma_\mathrm{old}^2(\tau) + \sigma_\mathrm{new}^2(\tau)`
   (the lines' position variances per coordinate, least-squares theory),
   :math:`c^2 = \min_\tau \lVert d\rVert^2 / s^2 \le \chi^2_2(P)`;
   noise-free, :math:`\min_\tau \lVert d\rVert \le` :data:`CONTINUITY_RTOL`
   ``L``.  The continuity is *informative* only when the change point
   :math:`p_\mathrm{old}(\tau)` is outside the gate of the first new
   detection (:math:`\lVert p_\mathrm{old}(\tau) - p_\mathrm{new}(t_1)\rVert^2
   > \chi^2_2(P)\, s^2(\tau)`; noise-free: farther than the tolerance):
   otherwise a point at the change time and a false alarm at an admissible
   speed from it pass whatever the alarm's direction, and the candidate
   waits for one more detection time (3 points: the fit gate of (2) then
   tests the direction);
4. **odds**: the change explains ``new`` better than an unrelated new target
   by a likelihood ratio :math:`\Lambda \ge` ``manoeuvre_odds``:

   .. math::

      \Lambda = \frac{L^2}{2\pi s^2(\tau)}\, e^{-c^2/2}
        \cdot \frac{(1-p)^{n_\mathrm{change}}}{(1-p)^{n_\mathrm{stay}}}

   (a new target's position at :math:`\tau` is uniform on S, area
   :math:`L^2`; the change's is normal about the old leg's), times the
   negative evidence: :math:`n_\mathrm{stay}` silent entries or scans of
   the old line continued to now (an unrelated target would leave the old
   one on it), :math:`n_\mathrm{change}` of the old line up to
   :math:`\tau` and of the new one from :math:`\tau`.  :math:`\Lambda` is
   infinite noise-free (continuity at a point), when ``new`` fails the
   entry gate (no new target could be on that line), or when
   :math:`p = 1` and :math:`n_\mathrm{stay} > 0`; zero when :math:`p = 1`
   and :math:`n_\mathrm{change} > 0`.

The change time is the minimiser :math:`\tau` of (3): with noise on 257
points of :math:`[t_\ell, t_1]`, noise-free in closed form
(:math:`d` is linear in :math:`\tau`).

**Bridges** (:func:`bridge`): a target that turns more than once between
two detections (course changes every few seconds, detections seconds
apart) leaves no single change point: (3) fails although ``new`` is the
same target after an unobserved short leg.  When (3) fails, ``new``
still starts a new leg if the old leg's end :math:`p_\mathrm{old}(t_\ell)`
and the new leg's start :math:`p_\mathrm{new}(t_1)` are within reach,
:math:`\lVert p_\mathrm{new}(t_1) - p_\mathrm{old}(t_\ell)\rVert \le
R + g_1 s`, :math:`R = v_\max (t_1 - t_\ell)` (:math:`s`: the two
positions' sd, noise-free 0; plus the tolerance), and (1), (2) and (4)
hold, (4) with the positive factor :math:`L^2 / (\pi R^2)` (the target's
position at :math:`t_1` uniform on the disk it can reach, against uniform
on S) and :math:`n_\mathrm{change}` the silent entries or scans of the new
line from :math:`t_1` (the path between is unknown).  Without negative
evidence that factor is small (:math:`R` = 1 m: 32): a bridge mostly
passes on the silence of the old line continued (with :math:`p = 1`, one
silent entry or scan of it).  The old leg ends at :math:`t_\ell`, the new
one starts at :math:`t_1`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mpsensor.association.gates import Gates, Line

__all__ = ["CONTINUITY_RTOL", "ChangePoint", "bridge", "continuity", "odds"]

#: Noise-free continuity tolerance, of the side ``L``: 1000 times the gates'
#: ``LENGTH_RTOL``, since a two-point line extrapolated over a gap longer
#: than its own baseline multiplies its rounding errors by that ratio.
CONTINUITY_RTOL = 1e-6

_GRID = 257


@dataclass(frozen=True)
class ChangePoint:
    """The continuity of two lines across a gap (:func:`continuity`).

    Attributes
    ----------
    tau : float
        The change time, s.
    c2 : float
        :math:`\\lVert d(\\tau)\\rVert^2 / s^2(\\tau)` (noise-free:
        :math:`\\lVert d(\\tau)\\rVert^2`, m^2).
    s2 : float
        :math:`s^2(\\tau)`, m^2 (0 noise-free).
    ok : bool
        Whether the continuity test (3) holds (a bridge: the reach test).
    informative : bool
        Whether the change point is outside the first new detection's gate.
    start : float or None
        A bridge (:func:`bridge`): the new leg's first detection time, s
        (the old leg ends at ``tau``); None: both change at ``tau``.  A
        bridge's ``s2`` is :math:`R^2 / 2` and ``c2`` 0, so that
        :meth:`log_odds` is :math:`\\log(L^2 / (\\pi R^2))`.
    """

    tau: float
    c2: float
    s2: float
    ok: bool
    informative: bool = True
    start: float | None = None

    def log_odds(self, side: float) -> float:
        """:math:`\\log` of the positive-evidence factor of :math:`\\Lambda`
        (infinite noise-free)."""
        if not self.ok:
            return -math.inf
        if self.s2 <= 0:
            return math.inf
        return math.log(side * side / (2 * math.pi * self.s2)) - 0.5 * self.c2


def continuity(gates: Gates, old: Line, new: Line, t_last: float, t_first: float) -> ChangePoint:
    """Test (3) of the module docstring: do ``old`` and ``new`` meet in ``[t_last, t_first]``?

    Parameters
    ----------
    gates : Gates
        The problem (noise, side, gate probability).
    old, new : Line
        The current leg's line and the candidate leg's.
    t_last, t_first : float
        The old leg's last detection time and the new set's first, s
        (``t_last <= t_first``).

    Returns
    -------
    ChangePoint
    """
    s = gates.settings
    b = old.v - new.v
    a = old.p0 - old.v * old.tc - new.p0 + new.v * new.tc  # d(tau) = a + b tau
    if s.noise <= 0:
        bb = float(b @ b)
        tau = t_last if bb == 0 else float(np.clip(-float(a @ b) / bb, t_last, t_first))
        d = a + b * tau
        c2 = float(d @ d)
        tol2 = (CONTINUITY_RTOL * s.side) ** 2
        e = old.at(tau) - new.at(t_first)
        return ChangePoint(tau, c2, 0.0, c2 <= tol2, float(e @ e) > tol2)
    taus = np.linspace(t_last, t_first, _GRID)
    d = a[None, :] + np.outer(taus, b)
    var = s.noise**2 * (
        1.0 / old.n
        + (taus - old.tc) ** 2 / old.s_tt
        + 1.0 / new.n
        + (taus - new.tc) ** 2 / new.s_tt
    )
    c2s = np.einsum("ij,ij->i", d, d) / var
    k = int(np.argmin(c2s))
    c2, tau = float(c2s[k]), float(taus[k])
    e = old.at(tau) - new.at(t_first)
    informative = float(e @ e) > gates.g2 * float(var[k])
    return ChangePoint(tau, c2, float(var[k]), c2 <= gates.g2, informative)


def bridge(gates: Gates, old: Line, new: Line, t_last: float, t_first: float) -> ChangePoint:
    """The reach test of a bridge (module docstring): could the target have
    gone from ``old`` at ``t_last`` to ``new`` at ``t_first`` by an unobserved path?

    Parameters
    ----------
    gates : Gates
    old, new : Line
    t_last, t_first : float
        s, ``t_last < t_first``.

    Returns
    -------
    ChangePoint
        ``tau = t_last``, ``start = t_first``; not ``ok`` when out of reach
        or ``t_first <= t_last``.
    """
    s = gates.settings
    dt = t_first - t_last
    reach = s.speed_max * dt
    if dt <= 0 or reach <= 0:
        return ChangePoint(t_last, math.inf, 0.0, False, start=t_first)
    d = float(np.hypot(*(new.at(t_first) - old.at(t_last))))
    sd = math.hypot(gates.sd_at(old, t_last), gates.sd_at(new, t_first))
    ok = d <= reach * (1 + 1e-9) + gates.g1 * sd + 2 * gates.tol
    return ChangePoint(t_last, 0.0, 0.5 * reach * reach, ok, True, start=t_first)


def odds(
    point: ChangePoint, side: float, p_detect: float, n_change: int, n_stay: int, entered: bool
) -> float:
    """:math:`\\log\\Lambda` of test (4) (module docstring).

    Parameters
    ----------
    point : ChangePoint
    side : float
        m.
    p_detect : float
    n_change, n_stay : int
        Silent entries or scans under the change, and with the old line kept.
    entered : bool
        Whether the new leg's line passes the entry gate (a new target could
        be on it).
    """
    if not (point.ok and point.informative):
        return -math.inf
    if p_detect >= 1.0:
        if n_change > 0:
            return -math.inf
        if n_stay > 0:
            return math.inf
    if not entered:
        return math.inf
    base = point.log_odds(side)
    if p_detect < 1.0:
        base += (n_change - n_stay) * math.log(1.0 - p_detect)
    return base
