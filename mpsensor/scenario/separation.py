"""The closest approach of two targets with straight legs (layer 1).

Two :class:`~mpsensor.scenario.motion.Motion` s are straight at constant
velocity between their course changes, so on each interval between the
merged course changes of both the relative position is linear in time and
its smallest norm has a closed form: ``r(t) = r_k + (t - t_k) w_k`` is
smallest at ``t_k + clip(-r_k . w_k / |w_k|^2, 0, t_{k+1} - t_k)``.
:func:`closest_approach` is exact up to round-off and costs
``O(K_a + K_b)`` for ``K`` legs in the window.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpsensor.scenario.motion import Motion

__all__ = ["Approach", "closest_approach"]


@dataclass(frozen=True)
class Approach:
    """The closest approach of two targets over a time window.

    Attributes
    ----------
    distance : float
        The smallest distance, m (``inf`` for an empty window).
    time : float
        When it happens (the earliest such time), s (``nan`` for an empty window).
    """

    distance: float
    time: float


def closest_approach(
    a: Motion, b: Motion, t_lo: float, t_hi: float, side: float | None = None
) -> Approach:
    """The smallest distance between motions ``a`` and ``b`` over ``[t_lo, t_hi]`` (s).

    Parameters
    ----------
    a, b : Motion
        Straight between their course changes.
    t_lo, t_hi : float
        A finite window, s (empty if ``t_hi < t_lo``).
    side : float, optional
        The workspace side L (for motions that need it), m.

    Returns
    -------
    Approach

    Examples
    --------
    >>> from mpsensor.scenario.motion import Straight
    >>> r = closest_approach(Straight((0, 0), 0.0, 1.0, 0.0), Straight((5, 5), -1.5707963267948966,
    ...                      1.0, 0.0), 0.0, 10.0)
    >>> round(r.distance, 9), round(r.time, 9)
    (0.0, 5.0)
    """
    if not t_hi >= t_lo:
        return Approach(float("inf"), float("nan"))
    ts = np.unique(
        np.concatenate(
            [[t_lo, t_hi], a.course_changes(t_lo, t_hi, side), b.course_changes(t_lo, t_hi, side)]
        )
    )
    ts = ts[(ts >= t_lo) & (ts <= t_hi)]
    r = np.asarray(b.position(ts, side)) - np.asarray(a.position(ts, side))
    if len(ts) == 1:
        return Approach(float(np.linalg.norm(r[0])), float(ts[0]))
    dt = np.diff(ts)
    # the relative velocity on each interval (both motions straight on it)
    w = np.diff(r, axis=0) / dt[:, None]
    ww = np.einsum("ij,ij->i", w, w)
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(ww > 0.0, -np.einsum("ij,ij->i", r[:-1], w) / ww, 0.0)
    tau = np.clip(tau, 0.0, dt)
    near = r[:-1] + tau[:, None] * w
    dist = np.linalg.norm(near, axis=1)
    ends = np.linalg.norm(r, axis=1)
    k = int(np.argmin(dist))
    if ends[-1] < dist[k]:
        return Approach(float(ends[-1]), float(ts[-1]))
    return Approach(float(dist[k]), float(ts[k] + tau[k]))
