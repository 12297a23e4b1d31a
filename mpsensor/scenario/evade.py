"""Reactive evaders: a target that flees the pursuers it sees (layer 1).

:class:`Evade` (``motion = "evade"``) is issue 22's "reactive evader" (the
paper's future work, sec. 6: "intelligent evaders that are not restricted
to moving in straight lines").  Until it sees a pursuer it flies its
straight line, exactly as ``"cross"``; the game (:mod:`mpsensor.sim.evasion`)
asks its rule, :meth:`Evade.decide`, at every step boundary what to do, and
steers it (:func:`mpsensor.sim.steering.steer_target`) onto a new straight
leg when it answers.  The rule is a pure function of positions
(:func:`flee_heading`):

- **What it sees**: the positions of the *mobile* sensors (``v_max > 0``)
  within its sensing radius ``radius`` of it, nothing of what the network
  knows or plans.  Every mobile sensor counts, whether it pursues, deploys
  or patrols: an evader sees a vehicle, not its plan, and a patrolling
  sensor may start a pursuit at its next detection.  A sensor that cannot
  move (``v_max = 0``) can capture only a target that runs into it, which a
  fleeing target does not do on purpose; it is not a pursuer.
- **Where it goes**: away from the pursuers it sees, with a preference for
  the nearest exit of S (the outward normal ``n`` of the nearest wall): the
  heading of ``(1 - exit_bias) a + exit_bias n``, where ``a`` is the
  direction of ``sum_i (x - p_i) / |x - p_i|^2`` (each pursuer pushes it
  straight away from itself, the nearer the harder; with one pursuer ``a``
  is straight away from it); when the pushes cancel (pursuers symmetric
  about it, within ``1e-9`` of their sum of ``1 / |x - p_i|``) it flees the
  nearest.  The exit is preferred only when it does not lie towards the
  pursuers (``a . n >= -1e-9``); else (and when the blend vanishes) the evader
  flees along ``a``.  Why: a slower evader (``V_tau < V_p``) maximises the
  time to its capture by one pursuer in the open plane by running straight
  away from it (the distance closes at ``V_p - V_tau``, the slowest rate it
  can close at); in S it escapes for good by leaving, and a path that
  closes on the pursuers only shortens the chase.  Fleeing only the nearest
  of several makes an evader between two sensors turn back and forth
  between them (on ``problems/evade.toml`` with a 1.5 m radius, target 2
  was still inside S at t_max = 60 s after 119 turns; with the weighted
  pushes it escapes at 27.4 s).  ``exit_bias = 0``: pure flight; ``1``:
  straight to the nearest wall whenever that is not towards the pursuers.
- **How fast**: at ``flee_speed`` from its first course change on (``None``:
  its own speed), below the fastest sensor's ``v_max`` (the paper's
  ``V_tau,max < V_p,max``, checked with the scenario).
- **When**: at step boundaries only (piecewise straight: every leg is a
  straight line the engine computes exact entry times on), at least
  ``reaction_time`` after its previous course change, and only when a
  pursuer is within ``radius``; a turn smaller than ``min_turn`` is not
  made.  With a finite ``max_turn_rate`` a course change turns by at most
  ``max_turn_rate`` times the time since the previous one (or since
  ``t0``): the heading's mean rate of change stays bounded.
- **Determinism**: ties (pursuers at equal distances, walls at equal
  distances, within ``1e-9 max(1, radius)`` m) go to the lowest index
  (sensor order; walls in the order of :data:`mpsensor.geometry.SQUARE_SIDES`).
- **Obstacles**: none: the evader, as every target, flies through them.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mpsensor import geometry
from mpsensor._validation import Checker, is_number
from mpsensor.scenario.motion import Straight, TargetMotion, register_motion

__all__ = ["Course", "Evade", "EvadeParams", "EvaderView", "flee_heading"]

_TIE_RTOL = 1e-9  # distances within this (times max(1, radius)) are a tie


@dataclass(frozen=True)
class EvadeParams:
    """The parameters of :class:`Evade` (module docstring), validated.

    Parameters
    ----------
    radius : float
        The evader's sensing radius, m, > 0 (default 2.0).
    exit_bias : float
        Preference for the nearest exit of S over flight straight away, in
        ``[0, 1]`` (default 0.5).
    flee_speed : float or None
        Speed from the first course change on, m/s, > 0; None (default):
        the target's own speed.
    reaction_time : float
        Least time between two course changes, s, >= 0 (default 0.5).
    max_turn_rate : float
        Largest mean turn rate, rad/s, > 0; ``inf`` (default): any turn.
    min_turn : float
        Smallest turn made, rad, in ``[0, pi]`` (default 0.02).

    Raises
    ------
    mpsensor.errors.ScenarioError
        Listing every bad field (``"exit_bias: must be <= 1, got 2.0"``).

    Examples
    --------
    >>> EvadeParams(radius=1.5).exit_bias
    0.5
    """

    radius: float = 2.0
    exit_bias: float = 0.5
    flee_speed: float | None = None
    reaction_time: float = 0.5
    max_turn_rate: float = math.inf
    min_turn: float = 0.02

    def __post_init__(self) -> None:
        chk = Checker()
        values = {
            "radius": chk.number("radius", self.radius, gt=0),
            "exit_bias": chk.number("exit_bias", self.exit_bias, ge=0, le=1),
            "reaction_time": chk.number("reaction_time", self.reaction_time, ge=0),
            "min_turn": chk.number("min_turn", self.min_turn, ge=0, le=math.pi),
        }
        if self.flee_speed is not None:
            values["flee_speed"] = chk.number("flee_speed", self.flee_speed, gt=0)
        w = self.max_turn_rate
        if is_number(w) and float(w) == math.inf:
            values["max_turn_rate"] = math.inf
        elif is_number(w) and math.isfinite(float(w)):
            values["max_turn_rate"] = chk.number("max_turn_rate", w, gt=0)
        else:
            chk.add("max_turn_rate", w, "must be a number > 0 or inf")
        chk.raise_if_any()
        for name, value in values.items():
            object.__setattr__(self, name, value)

    def given(self) -> dict[str, float]:
        """The fields that differ from their defaults (the scenario file's table)."""
        out = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if value is not None and value != f.default:
                out[f.name] = value
        return out


@dataclass(frozen=True)
class EvaderView:
    """What an evader knows when it decides: its own state and what it sees.

    Attributes
    ----------
    time : float
        Now, s.
    position : ndarray, shape (2,)
        Where it is, m.
    heading : float
        Its heading now, rad.
    speed : float
        Its speed now, m/s.
    last_change : float
        Time of its last course change (its ``t0`` if none), s.
    pursuers : ndarray, shape (k, 2)
        Positions of the mobile sensors it sees, m, in sensor order.
    """

    time: float
    position: NDArray[np.float64]
    heading: float
    speed: float
    last_change: float
    pursuers: NDArray[np.float64]


@dataclass(frozen=True)
class Course:
    """A new straight leg: ``heading`` (rad) at ``speed`` (m/s) from now on."""

    heading: float
    speed: float


def _first_min(values: NDArray[np.float64], tol: float) -> int:
    """Index of the smallest value; values within ``tol`` of it: the lowest index."""
    return int(np.flatnonzero(values <= values.min() + tol)[0])


def flee_heading(
    position: ArrayLike, pursuers: ArrayLike, side: float, exit_bias: float, tol: float = 1e-9
) -> float | None:
    """The heading the rule of :mod:`mpsensor.scenario.evade` flees at.

    Parameters
    ----------
    position : array_like, shape (2,)
        The evader, m.
    pursuers : array_like, shape (k, 2)
        The pursuers it sees, m.
    side : float
        L, m.
    exit_bias : float
        In ``[0, 1]``.
    tol : float, optional
        Distances within ``tol`` (m) of the least are a tie (the nearest
        pursuer when the pushes cancel, the nearest wall): lowest index.

    Returns
    -------
    float or None
        rad, in ``(-pi, pi]``; None with no pursuer (or one exactly on the
        evader: no direction is away from it).

    Notes
    -----
    Two sensors ``(3, 2)`` and ``(5, 4)`` seen from ``(5, 2)``: pushes
    ``(1, 0) / 2`` and ``(0, -1) / 2``, ``a = (1, -1) / sqrt 2``.

    Examples
    --------
    >>> round(flee_heading((5.0, 2.0), [(3.0, 2.0)], 10.0, 0.5), 6)  # away (+x), exit (-y)
    -0.785398
    """
    x = np.asarray(position, dtype=float)
    p = np.asarray(pursuers, dtype=float).reshape(-1, 2)
    if len(p) == 0:
        return None
    d = np.hypot(*(x - p).T)
    if d.min() <= 0.0:
        return None
    push = ((x - p) / (d * d)[:, None]).sum(axis=0)  # sum of the unit aways / distance
    if np.hypot(*push) > 1e-9 * float((1.0 / d).sum()):
        away = push / np.hypot(*push)
    else:  # the pushes cancel (pursuers symmetric about it): flee the nearest
        k = _first_min(d, tol)
        away = (x - p[k]) / d[k]
    wall = _first_min(geometry.side_distances(x, side), tol)
    out = -geometry.INWARD_NORMALS[wall]
    want = away
    if float(away @ out) >= -_TIE_RTOL:  # not towards the pursuers (a right angle is not)
        blend = (1.0 - exit_bias) * away + exit_bias * out
        if np.hypot(*blend) > 1e-12:
            want = blend
    return math.atan2(want[1], want[0])


def _wrap(angle: float) -> float:
    """``angle`` in ``(-pi, pi]``."""
    a = math.remainder(angle, 2.0 * math.pi)
    return math.pi if a == -math.pi else a


class Evade(Straight):
    """A reactive evader (module docstring): the straight line of ``"cross"``
    until the game steers it by :meth:`Evade.decide`.

    Examples
    --------
    >>> m = Evade((0.0, 5.0), 0.0, 0.4, 0.0, EvadeParams(radius=1.0, exit_bias=0.0))
    >>> view = EvaderView(2.0, np.array([0.8, 5.0]), 0.0, 0.4, 0.0, np.array([[1.5, 5.0]]))
    >>> m.decide(view, 10.0)
    Course(heading=3.141592653589793, speed=0.4)
    """

    Params = EvadeParams

    def __repr__(self) -> str:
        return f"{super().__repr__()[:-1]}, params={self.params!r})"

    def sees(self, position: ArrayLike, sensors: ArrayLike) -> NDArray[np.bool_]:
        """Which of ``sensors`` (shape (n, 2), m) lie within the sensing radius
        of ``position`` (m): shape ``(n,)``."""
        s = np.asarray(sensors, dtype=float).reshape(-1, 2)
        return np.hypot(*(s - np.asarray(position, dtype=float)).T) <= self.params.radius

    def decide(self, view: EvaderView, side: float) -> Course | None:
        """The new leg the evader takes now, or None (it flies on).

        None when it sees no pursuer, when its last change is less than
        ``reaction_time`` ago (tolerance ``1e-9`` s), or when the turn would
        be smaller than ``min_turn`` and the speed would not change (the
        first change may be one of speed only: to ``flee_speed``); the turn
        is clipped to ``max_turn_rate`` times the time since the last change.
        """
        p = self.params
        if len(view.pursuers) == 0 or view.time - view.last_change < p.reaction_time - 1e-9:
            return None
        tol = _TIE_RTOL * max(1.0, p.radius)
        want = flee_heading(view.position, view.pursuers, side, p.exit_bias, tol)
        if want is None:
            return None
        turn = _wrap(want - view.heading)
        limit = p.max_turn_rate * (view.time - view.last_change)
        if abs(turn) > limit:
            turn = math.copysign(limit, turn)
        speed = self.speed if p.flee_speed is None else p.flee_speed
        if (abs(turn) < p.min_turn or turn == 0.0) and speed == view.speed:
            return None
        return Course(_wrap(view.heading + turn), float(speed))


register_motion(TargetMotion.EVADE, Evade)
