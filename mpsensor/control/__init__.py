"""Unicycle model, references and tracking MPC (layer 3).

:mod:`mpsensor.control.unicycle` holds the unicycle (2.1), time-parametrized
references and waypoint trajectories, :mod:`mpsensor.control.safety` the
collision check and the collision-safe reference the game's sensors follow;
:mod:`mpsensor.control.mpc` the tracking MPC and its closed
loop, whose NLP and stage layout are in :mod:`mpsensor.control.nlp`, its
records and vocabularies in :mod:`mpsensor.control.records` and the checks of
a step's inputs in :mod:`mpsensor.control.inputs`.  Every public name is
re-exported here.
"""

from __future__ import annotations

from mpsensor.control.mpc import UnicycleMPC, simulate_tracking
from mpsensor.control.records import (
    FEASIBILITY_TOL,
    MPCFallback,
    MPCSolver,
    MPCStep,
    MPCWeights,
    TrackingResult,
)
from mpsensor.control.safety import collides, collision_safe_reference
from mpsensor.control.unicycle import (
    Reference,
    trajectory_from_waypoints,
    unicycle_step,
)

__all__ = [
    "FEASIBILITY_TOL",
    "MPCFallback",
    "MPCSolver",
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
