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
(one turn, constant speed).  The detection must pass the rim gate of its
disk and the provisional velocity must move into it (entry model).  Each
free detection goes to at most one
track and each track takes at most one (the nearest to its prediction,
:func:`scipy.optimize.linear_sum_assignment`).  It changes only what is
reported: the detection stays free (it may start the new leg, or another
hypothesis, at the next update), and the provisional estimate lasts until
the track's detections change (``PROVISIONAL`` in the update's changes),
or until the silence refutes it: with a :class:`SilenceModel`, the line
from the turn point to the detection is weighed like a hypothesis from the
detection's time on (:math:`(1 - p_\mathrm{detect})^n` below
``min_silence_likelihood``: dropped, the track is back on its leg).
Cost per update: one pass over the free groups times the confirmed tracks.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mpsensor.association.gates import Line
from mpsensor.association.mot import _linear_sum_assignment as linear_sum_assignment
from mpsensor.association.records import TrackChange, TrackEvent
from mpsensor.association.silence import silence_likelihood
from mpsensor.status import SolverStats, Status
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
    >>> round(tau, 9), (np.round(w, 9) + 0.0).tolist()  # + 0.0: no negative zero
    (1.0, [0.0, 1.0])
    """

    def f(tau: float) -> float:
        return math.hypot(*(z - p_last - v * (tau - t_last))) - s * (t - tau)

    if f(t_last) >= 0.0:
        return t_last, (z - p_last) / (t - t_last)
    from scipy.optimize import brentq  # here: scipy.optimize costs 0.5 s of start-up

    tau = brentq(f, t_last, t, xtol=1e-12, rtol=4 * np.finfo(float).eps)  # f(t) >= 0 > f(t_last)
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
    _dets: list[Any]
    _gate: Any
    _silence: Any
    settings: Any

    _gates: Any  # the associator's: whether one target could have made detections

    def _provisional(self, free: list[list[int]], t: float, changes: list) -> None:
        """Give confirmed tracks a provisional estimate from this update's free
        groups (module docstring); first drop those the silence refutes."""
        prov = self.__dict__.setdefault("_prov", {})
        s = self.settings
        if not (s.manoeuvres and s.provisional_legs):
            return
        self._refute_provisional(t, changes)
        ids = [tid for tid in sorted(self._confirmed) if self._confirmed[tid].line is not None]
        free = [g for g in free if self._gates(g)]  # on its disk's rim (entry model)
        if not free or not ids:
            return
        slack = 4 * self._gate.g1 * s.noise + 2 * self._gate.tol
        cost = np.full((len(free), len(ids)), math.inf)
        zs = [np.mean([self._pos[i] for i in g], axis=0) for g in free]
        turns: dict[tuple[int, int], tuple[float, np.ndarray]] = {}
        for b, tid in enumerate(ids):
            line = self._confirmed[tid].line
            t_last = max(self._times[i] for i in self._confirmed[tid].dets)
            if t - t_last <= s.time_tol:
                continue
            speed = max(min(max(math.hypot(*line.v), s.speed_min), s.speed_max), 1e-12)
            for a, z in enumerate(zs):
                if math.hypot(*(z - line.at(t_last))) > s.speed_max * (t - t_last) + slack:
                    continue
                tau, w = turn_point(line.at(t_last), line.v, t_last, z, t, speed)
                if self._inward(free[a], z, w):
                    cost[a, b] = math.hypot(*(z - line.at(t)))
                    turns[(a, b)] = (tau, w)
        finite = np.where(np.isfinite(cost), cost, 1e300)
        for a, b in zip(*linear_sum_assignment(finite), strict=True):
            if (a, b) in turns:
                tid = ids[b]
                prov[tid] = (self._members[tid], _estimate(zs[a], t, *turns[(a, b)]))
                changes.append(TrackChange(tid, TrackEvent.PROVISIONAL, TrackState.FULLY_OBSERVED))

    def _inward(self, g: list[int], z: np.ndarray, w: np.ndarray) -> bool:
        """Whether velocity ``w`` moves into the disk of every entry of group ``g``."""
        for i in g:
            e = self._dets[i].entry
            if (
                e is not None
                and float(np.dot(w - np.asarray(e.velocity), np.asarray(e.centre) - z)) < 0
            ):
                return False
        return True

    def _refute_provisional(self, t: float, changes: list) -> None:
        """Drop the provisional estimates whose line (turn point to detection)
        implies silent entries or scans of likelihood below
        ``min_silence_likelihood`` since their detection (back on the leg)."""
        prov = self.__dict__.setdefault("_prov", {})
        s = self.settings
        if self._silence is None:
            return
        for tid in sorted(prov):
            est = self._prov_estimate(tid)
            if est is None:
                del prov[tid]
                continue
            tau = float(est.stats.extra["turn_time"])
            dt = max(est.t_ref - tau, 1e-6)
            line = Line(
                0.5 * (tau + est.t_ref),
                est.position_at(0.5 * (tau + est.t_ref)),
                np.asarray(est.velocity),
                2,
                0.5 * dt * dt,
                0.0,
            )
            n = int(self._silence(line, est.t_ref, t))
            if silence_likelihood(n, s.p_detect) < s.min_silence_likelihood:
                del prov[tid]
                words = "provisional estimate refuted by silence: back on the current leg"
                changes.append(
                    TrackChange(tid, TrackEvent.PROVISIONAL, TrackState.FULLY_OBSERVED, words)
                )

    def _prov_estimate(self, tid: int) -> TrackEstimate | None:
        """The valid provisional estimate of track ``tid`` (its detections unchanged)."""
        got = self.__dict__.get("_prov", {}).get(tid)
        if got is None or tid not in self._confirmed or self._members.get(tid) != got[0]:
            return None
        return got[1]


def _estimate(z: np.ndarray, t: float, tau: float, w: np.ndarray) -> TrackEstimate:
    """The provisional estimate: at ``z`` (2,) at ``t``, velocity ``w`` (2,), turned at ``tau``."""
    return TrackEstimate(
        t,
        z,
        w,
        np.zeros((4, 4)),
        0.0,
        np.ones(1, dtype=bool),
        0,
        "lstsq",
        status=Status.OPTIMAL,
        message="provisional: one detection after a turn of the current leg",
        stats=SolverStats("turn_point", extra={"turn_time": tau}),
    )
