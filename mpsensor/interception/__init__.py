r"""Interception of a target on a straight track by a unicycle pursuer, eq. (3.16) (layer 2).

The pursuer starts at :math:`p_0` with heading :math:`\theta`, moves at its
maximum speed :math:`V = V_{p,\max}` and turns at its maximum rate
:math:`\omega_{\max}`, i.e. on a circle of radius :math:`r_t = V/\omega_{\max}`:
it turns on the left or the right circle (centres :math:`c_L`, :math:`c_R`)
until it faces the interception point :math:`\delta`, then goes straight.
The target moves on :math:`\delta(t) = \tau_0 + t\,v_\tau`.  The interception
time is the smallest :math:`t \ge 0` with

.. math::
    F(t) = \ell(\delta(t)) - V t = 0,

where :math:`\ell(\delta) = r_t\,\phi + \lVert p_1 - \delta\rVert` is the
length of the turn-then-straight path (the paper's
:math:`r_t\phi + \lVert c-\delta\rVert\cos\alpha`).

Errata (docs/DESIGN.md sec. 4) and choices
------------------------------------------
- **C1**: the arc :math:`\phi` is swept in the *turning* direction:
  :math:`(a_1 - a_0) \bmod 2\pi` for a left turn and
  :math:`(a_0 - a_1) \bmod 2\pi` for a right turn (:math:`a_0`, :math:`a_1`
  the polar angles of :math:`p_0` and of the tangent point :math:`p_1` about
  the centre), not :math:`|{\rm atan2} - {\rm atan2}|`.  Arcs within
  ``1e-10`` rad of :math:`2\pi` are rounding of a zero arc and are set to 0.
- **C2**: if :math:`\delta` lies inside the chosen circle
  (:math:`\lVert c-\delta\rVert < r_t`) the tangent does not exist; the other
  circle is used.  :math:`F` then jumps where :math:`\delta(t)` crosses a
  circle, and may jump over 0: the earliest feasible time (the smallest
  :math:`t` with :math:`F(t) \le 0`) is returned with ``exact_root=False``;
  the pursuer then arrives early (``path_length < v_max * time``) and waits.
- **C3**: the root is found by a safeguarded Newton method on brackets on
  which :math:`F` is continuous, and the residual is verified.
- ``turn_rule="shortest"`` (default) takes the turn with the shorter path,
  time-optimal among turn-then-straight paths; ``turn_rule="paper"`` takes
  the circle whose centre is nearest :math:`\delta` (ties to :math:`c_R`, as
  printed), or the other one when :math:`\delta` is inside it (C2).  The two
  pick the same turn except on ties (checked on random points in the tests).
  Neither gives the true time-optimal (Dubins) path, which may also go
  straight first or turn twice.
- Obstacles are ignored, as in the paper (the channel search routes around
  them); with a ``workspace``, an interception point outside the square
  :math:`S` is reported with status ``INFEASIBLE``.

The top-level verb :func:`mpsensor.intercept` is :func:`intercept`.
Solver outcomes are mapped by :func:`mpsensor.status.from_rootfinder` and
:func:`mpsensor.status.from_cvxpy`; the independent checks of an answer
(residual, bracket, cone constraint) may only downgrade a status.

SI units (m, s, rad), angles counter-clockwise.
"""

from __future__ import annotations

from mpsensor.interception.holonomic import intercept_holonomic
from mpsensor.interception.records import (
    HolonomicSolver,
    InterceptMethod,
    InterceptOptions,
    InterceptSolution,
    TurnRule,
    TurnStraightPath,
)
from mpsensor.interception.turn_straight import turn_straight_path
from mpsensor.interception.unicycle import intercept

__all__ = [
    "HolonomicSolver",
    "InterceptMethod",
    "InterceptOptions",
    "InterceptSolution",
    "TurnRule",
    "TurnStraightPath",
    "intercept",
    "intercept_holonomic",
    "turn_straight_path",
]
