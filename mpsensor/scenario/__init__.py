"""Validated, immutable description of a game scenario (layer 1).

=======================  ===================================================
module                   holds
=======================  ===================================================
``scenario.records``     :class:`Obstacle`, :class:`Workspace`,
                         :class:`Platform`, :class:`Sensor`,
                         :class:`Scenario`
``scenario.target``      :class:`Target` (its track and motion model)
``scenario.motion``      the motion models (``Motion``, ``Straight``,
                         ``Reflect``, their registry) and :class:`TargetMotion`
``scenario.settings``    :class:`CoverageSettings`, :class:`GameConfig` and
                         the vocabularies (:class:`CoverageModel`,
                         :class:`TrackGeometry`, :class:`PlacementMethod`,
                         :class:`PolicyName`,
                         :class:`Controller`, :class:`CoverageObjective`,
                         :class:`DetectionModel`,
                         :class:`AssociationMode`)
``scenario.rules``       :class:`~mpsensor.scenario.rules.Rule` and its
                         kinds: each field of :class:`GameConfig`
                         declares its own
``scenario.checks``      the cross-object checks (:func:`scenario_problems`)
=======================  ===================================================

Every name is importable from ``mpsensor.scenario`` itself, but the rules
(from ``mpsensor.scenario.rules``).
"""

from mpsensor.scenario.checks import scenario_problems, workspace_problems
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
    DetectionModel,
    GameConfig,
    PlacementMethod,
    PolicyName,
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
    "DetectionModel",
    "GameConfig",
    "Obstacle",
    "PlacementMethod",
    "Platform",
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
