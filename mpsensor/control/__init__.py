"""Unicycle model, references and tracking MPC (layer 3).

:mod:`mpsensor.control.unicycle` holds the unicycle (2.1), time-parametrized
references, waypoint trajectories and the collision-safe reference the game's
sensors follow; :mod:`mpsensor.control.mpc` the tracking MPC and its closed
loop.  Every public name of both is re-exported here.
"""

from __future__ import annotations

from mpsensor.control.mpc import (
    FEASIBILITY_TOL,
    SOLVERS,
    MPCStep,
    MPCWeights,
    TrackingResult,
    UnicycleMPC,
    simulate_tracking,
)
from mpsensor.control.unicycle import (
    Reference,
    collides,
    collision_safe_reference,
    trajectory_from_waypoints,
    unicycle_step,
)

__all__ = [
    "FEASIBILITY_TOL",
    "SOLVERS",
    "MPCStep",
    "MPCWeights",
    "Reference",
    "TrackingResult",
    "UnicycleMPC",
    "collides",
    "collision_safe_reference",
    "simulate_tracking",
    "trajectory_from_waypoints",
    "unicycle_step",
]
