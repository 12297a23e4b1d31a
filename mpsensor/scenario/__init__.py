"""Validated, immutable description of a game scenario (layer 1).

Records (:mod:`~mpsensor.scenario.records`), the target and its motion models
(:mod:`~mpsensor.scenario.target`, :mod:`~mpsensor.scenario.motion`,
:mod:`~mpsensor.scenario.manoeuvre`, :mod:`~mpsensor.scenario.evade`), the
settings and vocabularies (:mod:`~mpsensor.scenario.settings`, its field
rules in :mod:`~mpsensor.scenario.rules`) and the cross-object checks
(:mod:`~mpsensor.scenario.checks`), re-exported here but the rules.
"""

from mpsensor.scenario.checks import scenario_problems, workspace_problems
from mpsensor.scenario.evade import EvadeParams
from mpsensor.scenario.manoeuvre import ManoeuvreParams
from mpsensor.scenario.motion import TargetMotion
from mpsensor.scenario.records import Obstacle, Platform, Scenario, Sensor, Target, Workspace
from mpsensor.scenario.settings import (
    GAME_KEYS,
    MAX_GAME_STEPS,
    AssociationMode,
    Controller,
    CoverageModel,
    CoverageObjective,
    CoverageSettings,
    DetectionDraws,
    DetectionModel,
    GameConfig,
    PlacementMethod,
    PolicyName,
    PursuitFallback,
    TrackGeometry,
    game_problems,
    resolve_boundary_step,
)

__all__ = [
    "GAME_KEYS",
    "MAX_GAME_STEPS",
    "AssociationMode",
    "Controller",
    "CoverageModel",
    "CoverageObjective",
    "CoverageSettings",
    "DetectionDraws",
    "DetectionModel",
    "EvadeParams",
    "GameConfig",
    "ManoeuvreParams",
    "Obstacle",
    "PlacementMethod",
    "Platform",
    "PursuitFallback",
    "PolicyName",
    "Scenario",
    "Sensor",
    "Target",
    "TargetMotion",
    "TrackGeometry",
    "Workspace",
    "game_problems",
    "resolve_boundary_step",
    "scenario_problems",
    "workspace_problems",
]
