r"""Pursuit when the interception point is unreachable: the fallback guidance law.

The paper's pursuer (sec. 3.3) flies to the interception point
:math:`\delta` of (3.16) for the current leg of its track.  When (3.16) has
no root inside S (the target leaves S first, ``INFEASIBLE``), no root at all
(``NO_SOLUTION``), or no free path leads to :math:`\delta`, the game today
starts no pursuit (the track waits, retried every ``replan_interval``) and a
pursuer already chasing keeps its last path, stops at its end and waits.
With ``[game] fallback = "pure_pursuit"`` (:class:`~mpsensor.scenario.PursuitFallback`),
when the leg has no interception point in S that the pursuer can reach
((3.16) has no root, its root lies outside S, the path/time iteration does
not settle, or no path exists; not when the point lies inside S in an
obstacle's C-space: :func:`fallback_applies`):

Pure pursuit
    The pursuer steers at the track's current estimate (the tracker's
    prediction, or the pursuer's own measurement of it: never the truth),
    along the A* channel of its obstacle-only cells
    (:func:`mpsensor.channel.plan_pursuit_path`), so the law is
    obstacle-aware; its commanded heading in the open is the line of sight
    :math:`\operatorname{atan2}(\hat\tau - p)`.  It is re-planned at every
    step end (with ``controller = "mpc"``: every ``control_steps`` steps, at
    the MPC's period), and the pursuer goes back to the interception point
    as soon as one is reachable again (each re-plan tries (3.16) first).
    A pursuer whose periodic re-plan finds no reachable point keeps the
    interception path it is moving along (its end may still lie within the
    capture radius of the target) and switches to the law when it arrives;
    after a new leg of its track (:meth:`~mpsensor.sim.state.GameState.replan_on_leg`)
    the law replaces the stale path at once.
    Why pure pursuit and not proportional navigation: the game's controllers
    follow waypoint references (turn at :math:`\omega_{\max}`, then
    straight), and pure pursuit *is* such a reference, re-aimed; PN commands
    a turn rate :math:`N \dot\lambda` that saturates at
    :math:`\omega_{\max}` close to the target (where the line of sight turns
    fastest), has no obstacle-aware form, and its lead needs the target's
    velocity, which is what is wrong when (3.16) failed.  Against a target
    slower than the pursuer pure pursuit always closes in the open
    (classical result; :func:`pure_pursuit_time`).

Moving interception point
    A pursuer that follows an interception point also re-plans between
    ``replan_interval``\ s (at the same period as above) when the point of its
    track's predicted estimate has moved by more than :data:`POINT_TOL`
    capture radii from the point it follows; the new reference starts from
    its current pose (with the MPC: a new reference, the MPC reset).

With ``fallback = "none"`` (the default) nothing here acts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpsensor.channel import PursuitPlan, plan_pursuit_path
from mpsensor.decomposition import CellDecomposition
from mpsensor.scenario import Controller, PursuitFallback
from mpsensor.status import SolverStats, Status

__all__ = [
    "POINT_TOL",
    "GuidancePlan",
    "early_replan",
    "fallback_applies",
    "follow_plan",
    "pure_pursuit_plan",
    "pure_pursuit_time",
    "reachable",
]

#: A pursuer re-plans early when its interception point moves by more than
#: this many capture radii (half: the old reference would end outside the
#: capture disk of the new point's half-width).
POINT_TOL = 0.5


@dataclass(frozen=True)
class GuidancePlan(PursuitPlan):
    """A :class:`~mpsensor.channel.PursuitPlan` of the fallback law.

    ``point`` is the aim (the track's current estimate), ``waypoints`` the A*
    path to it, ``time`` the closed-form pure-pursuit capture time
    (:func:`pure_pursuit_time`) over the path's length; ``status`` is
    ``OPTIMAL_INACCURATE`` (usable, not an interception).

    Attributes
    ----------
    law : PursuitFallback
    """

    law: PursuitFallback = PursuitFallback.PURE_PURSUIT

    @property
    def note(self) -> str:
        """What the pursuit event says of the plan (``", pure_pursuit fallback"``)."""
        return f", {self.law} fallback"


def reachable(plan: PursuitPlan | None) -> bool:
    """Whether a plan is one to follow: ok status and a finite time."""
    return plan is not None and plan.status.ok and math.isfinite(plan.time)


def fallback_applies(plan: PursuitPlan | None, dec: CellDecomposition, side: float) -> bool:
    """Whether the fallback law may replace an interception plan.

    When the plan is not :func:`reachable` and its point is not one that
    lies inside S but outside :math:`\\mathcal C_{free}` (the target crosses
    an obstacle, which targets may: the point becomes reachable when it
    comes out, and pure pursuit would chase it into the obstacle's shadow).
    """
    if reachable(plan):
        return False
    if plan is None:
        return True
    d = np.asarray(plan.point, dtype=float)
    inside = bool(np.all(np.isfinite(d)) and np.all(d >= 0) and np.all(d <= side))
    return not (inside and int(dec.locate(d[None])[0]) < 0)


def pure_pursuit_time(
    distance: float, v_max: float, los: np.ndarray, velocity: np.ndarray
) -> float:
    r"""Capture time of pure pursuit against a straight target, s.

    :math:`T = r (u + v\cos\theta) / (u^2 - v^2)` for a holonomic pursuer of
    speed :math:`u` always heading at a target of constant velocity of speed
    :math:`v < u`, at distance :math:`r`, :math:`\theta` the angle between
    the target's velocity and the line of sight (pursuer to target); inf
    when :math:`v \ge u`.  (Moving straight away: :math:`r / (u - v)`.)

    Parameters
    ----------
    distance : float
        :math:`r`, m.
    v_max : float
        :math:`u`, m/s.
    los : ndarray, shape (2,)
        The line of sight, any length (zero: :math:`\cos\theta = 0`).
    velocity : ndarray, shape (2,)
        The target's velocity, m/s.

    Examples
    --------
    >>> import numpy as np
    >>> pure_pursuit_time(3.0, 1.0, np.array([1.0, 0.0]), np.array([0.5, 0.0]))
    6.0
    """
    u, v = float(v_max), float(np.hypot(*velocity))
    if v >= u:
        return math.inf
    n = float(np.hypot(*los))
    cos = 0.0 if n == 0 or v == 0 else float(np.dot(los, velocity)) / (n * v)
    return float(distance) * (u + v * cos) / (u * u - v * v)


def pure_pursuit_plan(
    dec: CellDecomposition,
    start: np.ndarray,
    v_max: float,
    position: np.ndarray,
    velocity: np.ndarray,
    reach: float,
) -> GuidancePlan | None:
    """The pure-pursuit plan of a pursuer at ``start`` to a track's estimate now.

    Parameters
    ----------
    dec : CellDecomposition
        The pursuer's obstacle-only cells.
    start : ndarray, shape (2,)
        Where its plans start (in a cell), m.
    v_max : float
        Its speed, m/s.
    position, velocity : ndarray, shape (2,)
        The track's estimate now (m, m/s).
    reach : float
        An aim outside :math:`\\mathcal C_{free}` moves to the nearest free
        point within ``reach``, m (e.g. the side of S).

    Returns
    -------
    GuidancePlan or None
        None when the target is not slower than the pursuer or no path
        leads to the aim.
    """
    aim = dec.free_start(np.asarray(position, dtype=float), reach=reach)
    if aim is None:
        return None
    path = plan_pursuit_path(dec, start, aim)
    t = pure_pursuit_time(path.length, v_max, aim - start, velocity)
    if not path.status.ok or not math.isfinite(t):
        return None
    return GuidancePlan(
        t,
        aim,
        path.waypoints,
        path.cells,
        0,
        status=Status.OPTIMAL_INACCURATE,
        message=f"pure pursuit of the estimate at ({aim[0]:.4g}, {aim[1]:.4g})",
        stats=SolverStats("pure_pursuit"),
    )


def follow_plan(
    game: Any, sensor: int, plan: PursuitPlan | None, kind: Any, *, keep: bool = False
) -> bool:
    """A pursuer follows a re-planned pursuit (a
    :class:`~mpsensor.sim.state.GameState`'s ``follow``) if it is
    :func:`reachable`, and the planner remembers it (``planner.following``);
    whether it does.

    ``keep`` (the periodic re-plans): a :class:`GuidancePlan` does not
    replace an interception path the pursuer is still moving along (its end
    may still be within the capture radius of the target; the law takes
    over when the pursuer arrives).  After a new leg (``keep=False``) the
    old path is stale and the law replaces it at once.
    """
    if not reachable(plan):
        return False
    assert plan is not None
    last = game.planner.following.get(sensor)
    if keep and isinstance(plan, GuidancePlan) and not isinstance(last, GuidancePlan):
        if last is not None and game.is_moving(sensor):
            return False
    game.planner.following[sensor] = plan
    return bool(game.follow(sensor, plan.waypoints, kind))


def early_replan(game: Any, sensor: int, t: float) -> bool:
    """Whether a pursuer re-plans at ``t`` before its ``replan_interval``.

    Only with a fallback law: at most every step (``controller = "mpc"``:
    every ``control_steps`` steps) since its last plan, when it follows a
    :class:`GuidancePlan`, or when the interception point of its track's
    predicted estimate (no measurement is drawn) lies more than
    :data:`POINT_TOL` capture radii from the point it follows, or that point
    became unreachable and the pursuer has arrived at the end of its path
    (the fallback takes over).
    """
    cfg = game.config
    if cfg.fallback is PursuitFallback.NONE:
        return False
    s = game.sensors[sensor]
    steps = cfg.control_steps() if cfg.controller is Controller.MPC else 1
    if t - s.last_plan + 1e-9 < steps * cfg.dt:
        return False
    last = game.planner.following.get(sensor)
    if last is None or isinstance(last, GuidancePlan):
        return last is not None
    est = game.book.estimate(s.pursuing)
    if est is None:
        return False
    known = (est.position_at(t), est.velocity, False)
    plan = game.planner.plan_interception(sensor, s.pursuing, known)
    if not reachable(plan) or isinstance(plan, GuidancePlan):
        # the fallback takes over once the pursuer has arrived (follow_plan's keep)
        return isinstance(plan, GuidancePlan) and not game.is_moving(sensor)
    assert plan is not None
    tol = POINT_TOL * cfg.resolved_capture_radius(game.scenario.side)
    return float(np.hypot(*(plan.point - last.point))) > tol
