r"""A turn seen once: the provisional estimate of a confirmed track (layer 2).

A new leg (:mod:`~mpsensor.association.legs`) needs two detection times
after the old leg's last one.  Between the first of them and the second the
track's estimate would stay on the old leg, which its target has left.
With ``AssociationSettings.provisional_legs`` (and ``manoeuvres``), a
detection that no track and no new leg took, which the track's target could
have reached by one turn at its leg's speed after the leg's last detection,
becomes the track's *provisional* estimate: the detection's position at its
time, moving at the leg's speed (clipped to ``[speed_min, speed_max]``)
away from the turn point :math:`p(\tau)` on the old line, where
:math:`\tau` solves :math:`\lVert z - p(\tau) \rVert = s\,(t - \tau)`
(one turn, constant speed).  Each free detection goes to at most one
track and each track takes at most one (the nearest to its prediction,
:func:`scipy.optimize.linear_sum_assignment`).  It changes only what is
reported: the detection stays free (it may start the new leg, or another
hypothesis, at the next update), and the provisional estimate lasts until
the track's detections change (``PROVISIONAL`` in the update's changes).
Cost per update: one pass over the free groups times the confirmed tracks.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mpsensor.association.mot import _linear_sum_assignment as linear_sum_assignment
from mpsensor.association.records import TrackChange, TrackEvent
from mpsensor.status import Status
from mpsensor.tracks import TrackEstimate, TrackState

__all__ = ["ProvisionalLegs", "turn_point"]


def turn_point(p_last: np.ndarray, v: np.ndarray, t_last: float, z: np.ndarray, t: float, s: float):
    r"""The one-turn change time on the old line and the new velocity.

    Parameters
    ----------
    p_last : ndarray, shape (2,)
        The old line's position at ``t_last``, m.
    v : ndarray, shape (2,)
        The old line's velocity, m/s.
    t_last, t : float
        The old leg's last detection time and the new detection's, s
        (``t > t_last``).
    z : ndarray, shape (2,)
        The new detection, m.
    s : float
        The target's speed, m/s (> 0).

    Returns
    -------
    tau : float
        The change time in ``[t_last, t]``, s: the root of
        :math:`\lVert z - p(\tau)\rVert - s\,(t - \tau)`, which does not
        decrease in :math:`\tau`; ``t_last`` when it is positive there (the
        detection is farther than one turn at speed ``s`` reaches).
    velocity : ndarray, shape (2,)
        From :math:`p(\tau)` to ``z``, m/s: speed ``s``, or the chord from
        ``p_last`` over ``t - t_last`` when ``tau = t_last``.

    Examples
    --------
    Along x at 1 m/s from the origin at t = 0; at t = 2 s the target is at
    (1, 1): it turned at t = 1 s by 90 degrees.

    >>> tau, w = turn_point(np.zeros(2), np.array([1.0, 0.0]), 0.0, np.array([1.0, 1.0]), 2.0, 1.0)
    >>> round(tau, 9), np.round(w, 9).tolist()
    (1.0, [0.0, 1.0])
    """

    def f(tau: float) -> float:
        return math.hypot(*(z - p_last - v * (tau - t_last))) - s * (t - tau)

    if f(t_last) >= 0.0:
        return t_last, (z - p_last) / (t - t_last)
    lo, hi = t_last, t
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if f(mid) < 0.0:
            lo = mid
        else:
            hi = mid
    tau = 0.5 * (lo + hi)
    d = z - p_last - v * (tau - t_last)
    n = math.hypot(*d)
    w = v.copy() if n <= 0.0 else s * d / n
    return tau, w


class ProvisionalLegs:
    """The provisional estimates of confirmed tracks (a mixin of the associator)."""

    _confirmed: dict[int, Any]
    _members: dict[int, tuple[int, ...]]
    _times: list[float]
    _pos: list[tuple[float, float]]
    _gate: Any
    settings: Any

    def _provisional(self, free: list[list[int]], t: float, changes: list) -> None:
        """Give confirmed tracks a provisional estimate from this update's free
        groups (module docstring)."""
        prov = self.__dict__.setdefault("_prov", {})
        s = self.settings
        if not (s.manoeuvres and s.provisional_legs) or not free or not self._confirmed:
            return
        ids = [tid for tid in sorted(self._confirmed) if self._confirmed[tid].line is not None]
        slack = 4 * self._gate.g1 * s.noise + 2 * self._gate.tol
        big = 1e300
        cost = np.full((len(free), len(ids)), big)
        zs = [np.mean([self._pos[i] for i in g], axis=0) for g in free]
        for b, tid in enumerate(ids):
            h = self._confirmed[tid]
            t_last = max(self._times[i] for i in h.dets)
            if t - t_last <= s.time_tol:
                continue
            p_last = h.line.at(t_last)
            for a, z in enumerate(zs):
                if math.hypot(*(z - p_last)) <= s.speed_max * (t - t_last) + slack:
                    cost[a, b] = math.hypot(*(z - h.line.at(t)))
        if not np.any(cost < big):
            return
        rows, cols = linear_sum_assignment(cost)
        for a, b in zip(rows, cols, strict=True):
            if cost[a, b] >= big:
                continue
            tid = ids[b]
            h = self._confirmed[tid]
            t_last = max(self._times[i] for i in h.dets)
            speed = min(max(math.hypot(*h.line.v), s.speed_min), s.speed_max)
            _, w = turn_point(h.line.at(t_last), h.line.v, t_last, zs[a], t, max(speed, 1e-12))
            est = TrackEstimate(
                t,
                zs[a],
                w,
                np.zeros((4, 4)),
                0.0,
                np.ones(len(free[a]), dtype=bool),
                0,
                "lstsq",
                status=Status.OPTIMAL,
                message="provisional: one detection after a turn of the current leg",
            )
            prov[tid] = (self._members[tid], est)
            changes.append(TrackChange(tid, TrackEvent.PROVISIONAL, TrackState.FULLY_OBSERVED))

    def _prov_estimate(self, tid: int) -> TrackEstimate | None:
        """The valid provisional estimate of track ``tid`` (its detections unchanged)."""
        got = self.__dict__.get("_prov", {}).get(tid)
        if got is None or tid not in self._confirmed or self._members.get(tid) != got[0]:
            return None
        return got[1]
