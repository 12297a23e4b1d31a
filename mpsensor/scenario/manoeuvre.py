"""Random manoeuvres: a target that changes course at random times (layer 1).

:class:`Manoeuvre` (``motion = "manoeuvre"``) is a :class:`~mpsensor.scenario.motion.Motion`
with parameters (:class:`ManoeuvreParams`), the model of issue 22's "random
manoeuvres":

- **Turn times**: a Poisson process of rate ``rate`` (per second) from
  ``t0`` on.  With ``min_changes = m > 0`` the process is conditioned on at
  least ``m`` turns in the *first window* ``(t0, t0 + T)``, ``T`` the time at
  which the straight line of the initial heading leaves ``[0, L]^2``: the
  number of turns in the window is drawn from the Poisson law of mean
  ``rate T`` truncated to ``>= m`` (``m`` exactly when ``rate = 0``), their
  times uniform in the window; after it the process runs unconditioned.  The
  first turn of the window happens on the first straight leg, hence inside
  S: a target with ``min_changes >= 1`` changes course at least once inside
  S (the later turns of the window are inside S only if the target has not
  left it by then).
- **Turn angles**: normal, mean 0, standard deviation ``turn_sd`` (rad),
  not wrapped; left and right equally likely.
- **Turn rate**: a turn of angle ``D`` takes ``|D| / max_turn_rate`` s, an arc
  flown as ``n = ceil(|D| / (max_turn_rate arc_step))`` straight legs of
  equal duration (``<= arc_step``), leg ``k`` at the heading of the arc's
  midpoint in it (``h + D (k + 1/2) / n``); then the final heading ``h + D``.
  Every jump of heading is at most ``max_turn_rate arc_step``, and the
  heading changes by at most ``max_turn_rate (dt + arc_step)`` in any ``dt``
  (except a turn so slow that ``n`` overflows: ``n = sys.maxsize`` legs of
  ``arc_step``, jumps below 1e-18 rad).
  ``max_turn_rate = inf`` (the default): instantaneous turns, one course
  change per turn (each straight leg a leg of the tracker's model).  A turn
  that starts while an arc is being flown cuts it short: the new turn starts
  from the arc's heading at that time (the legs' headings stay within
  ``max_turn_rate arc_step / 2`` of a continuous heading of rate <=
  ``max_turn_rate``).
- **Speed**: constant (the target's ``speed``) unless ``speed_min`` and
  ``speed_max`` are given; then redrawn uniform in ``[speed_min,
  speed_max]`` at the start of every turn (and kept during the arc).
- **Walls**: none; the target leaves S where its path does (as ``"cross"``):
  :meth:`Manoeuvre.exit_time` is the first time after ``t0`` at which it
  leaves ``[0, L]^2``.
- **Randomness**: ``seed`` (int >= 0) drives two numpy Generators, the turn
  times (``default_rng([seed, 0])``) and the turn marks (angle and speed,
  ``default_rng([seed, 1])``, drawn for every turn whether the speed is
  redrawn or not), in blocks of fixed size: the path is a function of the
  parameters (and of L when ``min_changes > 0``) only, not of the order of
  the queries.  It is generated lazily, up to the latest time asked for;
  :meth:`Manoeuvre.position` is a ``searchsorted`` over the legs' start times.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mpsensor import geometry
from mpsensor._validation import Checker, fail, is_number
from mpsensor.errors import InvalidArgumentError
from mpsensor.scenario.motion import Motion, TargetMotion, register_motion

__all__ = ["Manoeuvre", "ManoeuvreParams", "Turns"]

_MAX_LEGS = 1_000_000  # straight legs generated per target (bounded memory)
_MAX_MIN_CHANGES = 1000
_BLOCK = 64  # random draws per block (part of the stream: changing it changes the paths)


@dataclass(frozen=True)
class ManoeuvreParams:
    """The parameters of :class:`Manoeuvre` (module docstring), validated.

    Parameters
    ----------
    rate : float
        Turns per second, >= 0 (default 0.1).
    turn_sd : float
        Standard deviation of the normal turn angle, rad, >= 0 (default pi/4).
    max_turn_rate : float
        Largest turn rate, rad/s, > 0; ``inf`` (default): instantaneous turns.
    arc_step : float
        Longest straight leg of an arc, s, > 0 (default 0.25; used only when
        ``max_turn_rate`` is finite).
    speed_min, speed_max : float or None
        Both or neither; ``0 < speed_min <= speed_max``, m/s: the speed is
        redrawn uniform in the range at each turn.  None (default): constant.
    min_changes : int
        Turns guaranteed in the first window (module docstring), 0..1000
        (default 0).
    seed : int
        >= 0 (default 0).

    Raises
    ------
    mpsensor.errors.ScenarioError
        Listing every bad field (``"rate: must be >= 0, got -1.0"``).

    Examples
    --------
    >>> ManoeuvreParams(rate=0.2, seed=3).turn_sd == math.pi / 4
    True
    """

    rate: float = 0.1
    turn_sd: float = math.pi / 4
    max_turn_rate: float = math.inf
    arc_step: float = 0.25
    speed_min: float | None = None
    speed_max: float | None = None
    min_changes: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        chk = Checker()
        values = {
            "rate": chk.number("rate", self.rate, ge=0),
            "turn_sd": chk.number("turn_sd", self.turn_sd, ge=0),
            "arc_step": chk.number("arc_step", self.arc_step, gt=0),
            "min_changes": chk.integer("min_changes", self.min_changes, ge=0, le=_MAX_MIN_CHANGES),
            "seed": chk.integer("seed", self.seed, ge=0),
        }
        w = self.max_turn_rate
        if is_number(w) and float(w) == math.inf:
            values["max_turn_rate"] = math.inf
        elif is_number(w) and math.isfinite(float(w)):
            values["max_turn_rate"] = chk.number("max_turn_rate", w, gt=0)
        else:
            chk.add("max_turn_rate", w, "must be a number > 0 or inf")
        lo, hi = (
            None if v is None else chk.number(name, v, gt=0)
            for name, v in (("speed_min", self.speed_min), ("speed_max", self.speed_max))
        )
        if (self.speed_min is None) != (self.speed_max is None):
            given = "speed_min" if self.speed_min is not None else "speed_max"
            chk.add(given, getattr(self, given), "must be given with speed_min and speed_max both")
        elif lo is not None and hi is not None and lo > hi:
            chk.add("speed_max", hi, f"must be >= speed_min ({lo!r})")
        chk.raise_if_any()
        values.update(speed_min=lo, speed_max=hi)
        for name, value in values.items():
            object.__setattr__(self, name, value)

    def given(self) -> dict[str, float | int]:
        """The fields that differ from their defaults (the scenario file's table)."""
        out = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if value is not None and value != f.default:
                out[f.name] = value
        return out


@dataclass(frozen=True)
class Turns:
    """The turns of a :class:`Manoeuvre` started in a time interval.

    Attributes
    ----------
    times : ndarray, shape (n,)
        Start times of the turns, s.
    angles : ndarray, shape (n,)
        Their drawn angles, rad (the realised change is smaller for a turn
        cut short by the next).
    speeds : ndarray, shape (n,)
        The speeds from each turn on, m/s.
    """

    times: NDArray[np.float64]
    angles: NDArray[np.float64]
    speeds: NDArray[np.float64]


def poisson_at_least(rng: np.random.Generator, mu: float, m: int) -> int:
    """A Poisson(``mu``) count conditioned on ``>= m`` (``m`` when ``mu = 0``).

    Exact: rejection when ``P(N < m)`` is negligible (``mu > 2 m + 50``), else
    inversion of the normalised tail ``P(N = k) / P(N = m)``, k >= m.
    """
    if m == 0:
        return int(rng.poisson(mu))
    if mu == 0.0:
        return m
    if mu > 2 * m + 50:
        while True:
            n = int(rng.poisson(mu))
            if n >= m:
                return n
    weights = [1.0]
    k = m
    while weights[-1] > 1e-17 * sum(weights) or k < mu:
        weights.append(weights[-1] * mu / (k + 1))
        k += 1
    cum = np.cumsum(weights)
    return m + int(np.searchsorted(cum, rng.random() * cum[-1], side="right"))


class _Plan:
    """The legs of one manoeuvring path, generated lazily (lists, arrays cached)."""

    def __init__(self, motion: Manoeuvre, window: tuple[float, float] | None) -> None:
        p: ManoeuvreParams = motion.params
        self.p = p
        self.t_rng = np.random.default_rng([p.seed, 0])
        self.m_rng = np.random.default_rng([p.seed, 1])
        self.t = [motion.t0]
        self.pos = [motion.origin.copy()]
        self.head = [motion.heading]
        self.true_head = motion.heading  # of the arc (continuous), where the next turn starts
        self.speed = [motion.speed]
        self.turns: list[tuple[float, float, float]] = []
        self.queue: list[float] = []  # upcoming turn times (the window's first)
        self.clock = motion.t0  # last turn time drawn
        self.marks: list[tuple[float, float]] = []
        self.arrays: tuple[NDArray[np.float64], ...] | None = None
        if window is not None and p.min_changes > 0:
            lo, hi = window
            n = poisson_at_least(self.t_rng, p.rate * (hi - lo), p.min_changes)
            self.queue = sorted(lo + (hi - lo) * self.t_rng.random(n))
            self.clock = hi
        self.next_turn = self._draw_time()

    def _draw_time(self) -> float:
        if not self.queue:
            if self.p.rate == 0.0:
                return math.inf
            gaps = self.t_rng.exponential(1.0 / self.p.rate, size=_BLOCK)
            self.queue = list(self.clock + np.cumsum(gaps))
            self.clock = self.queue[-1]
        return self.queue.pop(0)

    def _draw_mark(self) -> tuple[float, float]:
        if not self.marks:
            z = self.m_rng.standard_normal(_BLOCK)
            u = self.m_rng.random(_BLOCK)
            self.marks = list(zip(z.tolist(), u.tolist(), strict=True))[::-1]
        return self.marks.pop()

    def _append(self, t: float, heading: float, speed: float) -> None:
        """A leg from ``t`` (the position where the last leg is then)."""
        t_last, p_last, h_last, v_last = self.t[-1], self.pos[-1], self.head[-1], self.speed[-1]
        d = v_last * np.array([math.cos(h_last), math.sin(h_last)])
        q = p_last + (t - t_last) * d
        if t == t_last:  # a leg of zero duration: replaced
            self.head[-1], self.speed[-1] = heading, speed
            return
        if len(self.t) >= _MAX_LEGS:
            fail("t", f"asks for more than {_MAX_LEGS} legs of a manoeuvring target", t)
        self.t.append(t)
        self.pos.append(q)
        self.head.append(heading)
        self.speed.append(speed)

    def _turn(self, tau: float, following: float) -> None:
        """Apply the turn at ``tau``; the next starts at ``following``."""
        p = self.p
        z, u = self._draw_mark()
        angle = p.turn_sd * z
        speed = self.speed[-1]
        if p.speed_min is not None and p.speed_max is not None:
            speed = p.speed_min + u * (p.speed_max - p.speed_min)
        self.turns.append((tau, angle, speed))
        h0 = self.true_head
        w = p.max_turn_rate
        self.true_head = h0 + angle
        if math.isinf(w) or angle == 0.0:
            self._append(tau, h0 + angle, speed)
            return
        ratio = abs(angle) / (w * p.arc_step) if w * p.arc_step > 0 else math.inf
        if math.isfinite(ratio):
            n = math.ceil(ratio)
            d = abs(angle) / (w * n)
        else:  # too slow to count its legs (w = 5e-324): it outlasts any game; its
            # heading then moves |D| / maxsize < 1e-18 rad a leg, straight to the plan's precision
            n, d = sys.maxsize, p.arc_step
        if not tau + d > tau:  # legs too short to advance the clock: they would never end
            fail(
                "arc_step",
                f"gives legs of {d:.3g} s, too short to advance time at t = {tau:g} s",
                p.arc_step,
            )
        if following < tau + n * d:  # cut short: the arc's heading then
            self.true_head = h0 + math.copysign(w * (following - tau), angle)
        for k in range(n + 1):
            start = tau + k * d
            if start >= following:
                return
            self._append(start, h0 + angle * min(k + 0.5, n) / n, speed)

    def extend(self, t_need: float) -> None:
        """Generate every leg that starts at or before ``t_need``."""
        while self.next_turn <= t_need:
            tau = self.next_turn
            self.next_turn = self._draw_time()
            self._turn(tau, self.next_turn)
            self.arrays = None

    def legs(self) -> tuple[NDArray[np.float64], ...]:
        """``(t, p, v)``: start times (K,), start points (K, 2), velocities (K, 2)."""
        if self.arrays is None:
            h = np.asarray(self.head)
            v = np.asarray(self.speed)[:, None] * np.column_stack([np.cos(h), np.sin(h)])
            self.arrays = (np.asarray(self.t), np.asarray(self.pos), v)
        return self.arrays


class Manoeuvre(Motion):
    """Random course changes (module docstring): straight legs between turns
    at Poisson times; the target leaves S where its path does.

    ``side`` is needed by :meth:`exit_time` and, when ``min_changes > 0``,
    by every method (the first window depends on it); times before ``t0``
    are extrapolated backwards along the first leg.

    Examples
    --------
    >>> m = Manoeuvre((0.0, 5.0), 0.0, 1.0, 0.0, ManoeuvreParams(rate=0.5, seed=1))
    >>> changes = m.course_changes(0.0, 10.0)
    >>> changes.round(3).tolist()
    [2.146, 2.763]
    >>> bool(np.allclose(m.position(changes[0]), [changes[0], 5.0]))  # first leg: straight
    True
    >>> f = Manoeuvre((0.0, 5.0), 0.0, 1.0, 0.0, ManoeuvreParams(rate=0.0, min_changes=1))
    >>> f.course_changes(0.0, 100.0, 10.0).size, bool(f.course_changes(0.0, 100.0, 10.0)[0] < 10)
    (1, True)
    """

    Params = ManoeuvreParams

    def __init__(
        self,
        origin: ArrayLike,
        heading: float,
        speed: float,
        t0: float,
        params: ManoeuvreParams | None = None,
    ) -> None:
        super().__init__(origin, heading, speed, t0, params)
        self._plans: dict[float | None, _Plan] = {}

    def __repr__(self) -> str:
        return f"{super().__repr__()[:-1]}, params={self.params!r})"

    def _plan(self, side: float | None) -> _Plan:
        key = None
        if self.params.min_changes > 0:
            if side is None:
                fail("side", "is required for a manoeuvring target with min_changes > 0")
            key = float(side)
        plan = self._plans.get(key)
        if plan is None:
            window = None
            if key is not None:
                s = float(geometry.ray_exit(self.origin, self.v0, key))
                window = (self.t0, self.t0 + s) if 0.0 < s < math.inf else None
            plan = self._plans[key] = _Plan(self, window)
        return plan

    def _legs(self, t_need: float, side: float | None) -> tuple[NDArray[np.float64], ...]:
        plan = self._plan(side)
        if math.isfinite(t_need):
            plan.extend(t_need)
        return plan.legs()

    def position(self, t: ArrayLike, side: float | None = None) -> NDArray[np.float64]:
        """Position at time(s) ``t`` (s), m, shape ``(..., 2)``; at a course change,
        the start of the leg after it."""
        tt = np.asarray(t, dtype=float)
        finite = tt[np.isfinite(tt)]
        ts, ps, vs = self._legs(float(finite.max()) if finite.size else self.t0, side)
        k = np.clip(np.searchsorted(ts, tt, side="right") - 1, 0, None)
        return ps[k] + (tt - ts[k])[..., None] * vs[k]

    def velocity(self, t: float, side: float | None = None) -> NDArray[np.float64]:
        """Velocity on the leg the target is on at ``t`` (after a course change at ``t``), m/s."""
        ts, _, vs = self._legs(float(t), side)
        k = max(int(np.searchsorted(ts, float(t), side="right")) - 1, 0)
        return vs[k].copy()

    def course_changes(
        self, t_a: float, t_b: float, side: float | None = None
    ) -> NDArray[np.float64]:
        """The start times of the legs in ``(max(t_a, t0), t_b]`` (every leg of an
        arc included), s, shape ``(n,)``."""
        lo = max(float(t_a), self.t0)
        if not float(t_b) > lo:
            return np.zeros(0)
        if not math.isfinite(t_b):
            fail("t_b", "must be finite (a manoeuvring target turns for ever)", t_b)
        ts, _, _ = self._legs(float(t_b), side)
        a = int(np.searchsorted(ts, lo, side="right"))
        b = int(np.searchsorted(ts, float(t_b), side="right"))
        return ts[max(a, 1) : b].copy()

    def turns(self, t_a: float, t_b: float, side: float | None = None) -> Turns:
        """The turns started in ``(t_a, t_b]`` (:class:`Turns`; finite ``t_b``)."""
        if not math.isfinite(t_b):
            fail("t_b", "must be finite", t_b)
        plan = self._plan(side)
        plan.extend(float(t_b))
        rows = [r for r in plan.turns if t_a < r[0] <= t_b]
        arr = np.array(rows, dtype=float).reshape(-1, 3)
        return Turns(arr[:, 0].copy(), arr[:, 1].copy(), arr[:, 2].copy())

    def exit_time(self, side: float) -> float:
        """The first time after ``t0`` at which the target leaves ``[0, side]^2`` (a
        path touching the boundary at a turn counts as leaving), s.

        Raises
        ------
        mpsensor.errors.InvalidArgumentError
            If the path is still inside S after the most legs generated.
        """
        L = float(side)
        plan = self._plan(side)
        horizon = max(L / self.speed, 1.0)
        while True:
            try:
                ts, ps, vs = self._legs(self.t0 + horizon, side)
            except InvalidArgumentError:
                fail("side", f"the target is still inside S after {_MAX_LEGS} legs", side)
            ends = np.append(ts[1:], plan.next_turn)
            s = geometry.ray_exit(ps, vs, L)
            hit = np.flatnonzero(ts + s <= ends)
            if hit.size:
                k = int(hit[0])
                return float(ts[k] + s[k])
            horizon *= 2.0


register_motion(TargetMotion.MANOEUVRE, Manoeuvre)
