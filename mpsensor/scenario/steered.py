"""A motion steered during a game: the seam for targets that react (layer 1).

:class:`Steered` wraps the motion a target starts with (its scenario
model, :meth:`Motion.in_game <mpsensor.scenario.motion.Motion.in_game>`)
and takes new straight legs at run time: :meth:`Steered.steer` sets a new
velocity from a time on.  It is the game's copy of the target's motion
(never the scenario's record, which stays immutable), so it serves only
the game that made it; a game steers it through
:meth:`GameState.steer_target <mpsensor.sim.state.GameState.steer_target>`
between steps (a reactive evader's rule, a learning agent).

- Before the first steer the target follows its base motion exactly
  (positions, course changes, exit).
- From a steer at ``t_k`` with velocity ``v_k`` it flies the straight line
  ``p(t_k) + (t - t_k) v_k`` until the next steer; the course changes are
  the steer times (so the engine's entry times stay exact roots), and it
  leaves S where such a leg does (no walls: a steered ``"reflect"``
  target reflects no more).
- Steers come in time order; a steer at the time of the last one replaces it.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mpsensor import geometry
from mpsensor._validation import fail
from mpsensor.scenario.motion import Motion

__all__ = ["Steered"]


class Steered(Motion):
    """The base motion of a target, then the straight legs it is steered on.

    Parameters
    ----------
    base : Motion
        The motion until the first steer.

    Attributes
    ----------
    base : Motion
    times : list of float
        The steer times, increasing, s.
    points : list of ndarray, shape (2,)
        Where the target is at each steer, m.
    velocities : list of ndarray, shape (2,)
        The velocity from each steer on, m/s.

    Examples
    --------
    >>> from mpsensor.scenario.motion import Straight
    >>> m = Steered(Straight((0.0, 5.0), 0.0, 1.0, 0.0))
    >>> m.steer(2.0, math.pi / 2, 1.0, side=10.0)
    >>> m.position(4.0, 10.0).tolist(), m.exit_time(10.0)
    ([2.0, 7.0], 7.0)
    """

    def __init__(self, base: Motion) -> None:
        if not isinstance(base, Motion):
            fail("base", "must be a Motion", base)
        super().__init__(base.origin, base.heading, base.speed, base.t0)
        self.base = base
        self.times: list[float] = []
        self.points: list[NDArray[np.float64]] = []
        self.velocities: list[NDArray[np.float64]] = []
        # caches (a steer every step must not cost O(steers) per call): the legs
        # as arrays, rebuilt after a steer; how many leading legs are known to
        # stay in S of side ``_stay_side`` until the next steer (final legs)
        self._arrays: tuple[NDArray[np.float64], ...] | None = None
        self._stay, self._stay_side = 0, math.nan

    def __repr__(self) -> str:
        return f"Steered({self.base!r}, steers={len(self.times)})"

    def steer(self, t: float, heading: float, speed: float, side: float | None = None) -> None:
        """Fly straight at ``heading`` (rad) and ``speed`` (m/s, > 0) from time ``t`` (s) on.

        ``t`` must not precede the last steer (nor ``t0``); a steer at the
        last steer's time replaces it.  ``side`` (m) is needed when the base
        motion needs it (``"reflect"``).
        """
        for name, value in (("t", t), ("heading", heading), ("speed", speed)):
            if not math.isfinite(value):
                fail(name, "must be finite", value)
        if speed <= 0:
            fail("speed", "must be > 0", speed)
        if t < self.t0:
            fail("t", f"must be >= the target's t0 = {self.t0}", t)
        if self.times and t < self.times[-1]:
            fail("t", f"must be >= the last steer time {self.times[-1]}", t)
        point = self.position(float(t), side)
        if self.times and t == self.times[-1]:
            del self.times[-1], self.points[-1], self.velocities[-1]
        self.times.append(float(t))
        self.points.append(np.asarray(point, dtype=float).copy())
        self.velocities.append(speed * np.array([math.cos(heading), math.sin(heading)]))
        self._arrays = None

    def _legs(self) -> tuple[NDArray[np.float64], ...]:
        """``(times, points, velocities)`` of the steers as arrays (cached)."""
        if self._arrays is None:
            self._arrays = (
                np.asarray(self.times, dtype=float),
                np.asarray(self.points),
                np.asarray(self.velocities),
            )
        return self._arrays

    def position(self, t: ArrayLike, side: float | None = None) -> NDArray[np.float64]:
        """Position at time(s) ``t``, m, shape ``(..., 2)``."""
        if not self.times:
            return self.base.position(t, side)
        tt = np.asarray(t, dtype=float)
        out = np.array(self.base.position(np.minimum(tt, self.times[0]), side), dtype=float)
        times, pts, vel = self._legs()
        k = np.searchsorted(times, tt, side="right") - 1
        on = k >= 0
        if np.any(on):
            kk = k[on] if tt.ndim else int(k)
            dt = (tt[on] if tt.ndim else tt) - times[kk]
            leg = pts[kk] + np.asarray(dt)[..., None] * vel[kk]
            if tt.ndim:
                out[on] = leg
            else:
                out = leg
        return out

    def velocity(self, t: float, side: float | None = None) -> NDArray[np.float64]:
        """Velocity on the leg the target is on at ``t`` (after a change at ``t``), m/s."""
        k = int(np.searchsorted(self._legs()[0], float(t), side="right")) - 1
        if k < 0:
            return self.base.velocity(t, side)
        return self.velocities[k].copy()

    def course_changes(
        self, t_a: float, t_b: float, side: float | None = None
    ) -> NDArray[np.float64]:
        """The base motion's changes before the first steer, then the steer
        times, in ``(max(t_a, t0), t_b]``, s."""
        if not self.times:
            return self.base.course_changes(t_a, t_b, side)
        first = self.times[0]
        base = self.base.course_changes(t_a, min(t_b, first), side)
        base = base[base < first]
        lo = max(t_a, self.t0)
        times = self._legs()[0]
        own = times[(times > lo) & (times <= t_b)]
        return np.concatenate([base, own])

    def exit_time(self, side: float) -> float:
        """The first time the target leaves ``[0, side]^2`` (``inf`` if never), s."""
        base = self.base.exit_time(side)
        if not self.times or base < self.times[0]:
            return base
        n = len(self.times)
        start = self._stay if self._stay_side == side else 0
        for k in range(start, n):
            t_next = self.times[k + 1] if k + 1 < n else math.inf
            t_out = self.times[k] + float(
                geometry.ray_exit(self.points[k], self.velocities[k], side)
            )
            if t_out < t_next:
                return t_out
            if k + 1 < n:  # a leg with a steer after it never changes again
                self._stay, self._stay_side = k + 1, side
        return math.inf
