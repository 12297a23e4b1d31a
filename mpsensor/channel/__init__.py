r"""Rewards (3.1), the A* channel (3.3) and pursuit paths (3.17) (layer 4).

Reward of moving a sensor from cell :math:`\kappa_l` to an adjacent cell
:math:`\kappa_r` (3.1): :math:`R = P_R(\kappa_r) + \Delta P_S^k(\kappa_l,
\kappa_r)`, with :math:`P_R` the probability of detecting a partially
observed target from the cell (3.15; uniform over each C-target by default,
pluggable) and :math:`\Delta P_S^k` the change of track coverage (3.11) when
the sensor's disk moves between the cells' centroids, all cells at once with
:func:`mpsensor.coverage.coverage_gain`.

Channel search (docs/DESIGN.md sec. 3): A* cannot take negative costs, and a
reward sum is a longest-path problem; along a channel the
:math:`\Delta P_S^k` terms telescope.  So arcs get the non-negative cost

.. math::  c(\kappa_l, \kappa_r) = w_d\, d(\kappa_l, \kappa_r)
           + w_r\, (R_{\max} - R(\kappa_l, \kappa_r)),

with :math:`d` the distance between centroids (3.17) and :math:`R_{\max}`
the largest arc reward of the graph (an upper bound of every :math:`R`), and
A* uses the heuristic :math:`w_d \lVert \bar q - \bar q_f\rVert`, admissible
because the reward term is never negative.  The final cell (sec. 3) is the
observation cell maximizing :math:`P_R + P_S^k`; without observation cells,
the cell whose centroid most increases :math:`P_S^k` (or the current cell
when no move helps).

Waypoints: :func:`waypoints_through` (the portals' midpoints, shortcut
inside :math:`\mathcal C_{free}`).
"""

from mpsensor.channel.detection import plan_detection
from mpsensor.channel.pursuit import plan_interception, plan_pursuit_path
from mpsensor.channel.records import ChannelResult, PlanIteration, PursuitPlan
from mpsensor.channel.reward import cell_rewards, uniform_track_reward
from mpsensor.channel.waypoints import waypoints_through

__all__ = [
    "ChannelResult",
    "PlanIteration",
    "PursuitPlan",
    "cell_rewards",
    "plan_detection",
    "plan_interception",
    "plan_pursuit_path",
    "uniform_track_reward",
    "waypoints_through",
]
