r"""Rewards (3.1), the A* channel (3.3) and pursuit paths (3.17) (layer 4).

The reward of moving a sensor from cell :math:`\kappa_l` to an adjacent
cell :math:`\kappa_r` is :math:`R = P_R(\kappa_r) + \Delta P_S^k(\kappa_l,
\kappa_r)` (3.1).  A* cannot take negative costs, so arcs get the
non-negative cost

.. math::  c(\kappa_l, \kappa_r) = w_d\, d(\kappa_l, \kappa_r)
           + w_r\, (R_{\max} - R(\kappa_l, \kappa_r)),

with :math:`d` the distance between centroids (3.17) and :math:`R_{\max}`
the largest arc reward of the graph, and the admissible heuristic
:math:`w_d \lVert \bar q - \bar q_f\rVert` (docs/DESIGN.md sec. 3 and the
decomposition guide explain why).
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
