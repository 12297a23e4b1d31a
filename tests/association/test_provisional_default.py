"""The game's rule for ``AssociationSettings.provisional_legs``: on with manoeuvres
under the scan model only (:func:`mpsensor.sim.network.association_settings`)."""

from __future__ import annotations

import dataclasses

import pytest

from mpsensor.association import AssociationSettings
from mpsensor.io import load_scenario
from mpsensor.scenario import DetectionModel, GameConfig, TargetMotion
from mpsensor.sim.network import association_settings


def _game(motion: TargetMotion, model: DetectionModel):
    sc = load_scenario("problems/scenario2.toml")
    sc = dataclasses.replace(
        sc, targets=tuple(dataclasses.replace(t, motion=motion) for t in sc.targets)
    )
    return sc, dataclasses.replace(GameConfig.from_scenario(sc), detection_model=model)


@pytest.mark.parametrize(
    ("motion", "model", "expected"),
    [
        (TargetMotion.CROSS, DetectionModel.ENTRY, (False, False)),
        (TargetMotion.CROSS, DetectionModel.SCAN, (False, False)),
        (TargetMotion.REFLECT, DetectionModel.ENTRY, (True, False)),
        (TargetMotion.REFLECT, DetectionModel.SCAN, (True, True)),
    ],
)
def test_provisional_legs_only_for_turning_targets_under_scans(motion, model, expected):
    s = association_settings(*_game(motion, model))
    assert (s.manoeuvres, s.provisional_legs) == expected


def test_the_settings_default_stays_off():
    assert (
        AssociationSettings(k=3, speed_min=0.1, speed_max=0.2, side=10.0).provisional_legs is False
    )
