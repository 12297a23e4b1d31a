"""Per-target outcome records and the files the game writes (issue 12).

Every target gets a frozen :class:`TargetOutcome`: its fate, the stage it had
reached when it left the game, and its milestones.  The rule of sec. 2,
detections "obtained at different moments in time", is explicit: detections
at the same moment count once.  Files number sensors and targets from 1.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math

import pytest

from mpsensor.scenario import GameConfig, Platform, Scenario, Sensor, Target, Workspace
from mpsensor.sim import (
    CSV_COLUMNS,
    SAME_TIME_TOL,
    TargetFate,
    TargetOutcome,
    TargetStage,
    distinct_detection_times,
    simulate,
)

L = 10.0
PLAT = Platform.square(0.25)


def _game(sensors, targets, **cfg):
    sc = Scenario(Workspace(L), tuple(sensors), tuple(targets), k=3, k_partial=2)
    return simulate(sc, GameConfig(dt=0.1, **cfg))


def test_distinct_detection_times_rule():
    assert SAME_TIME_TOL == 1e-9
    assert distinct_detection_times([2.0, 1.0, 1.0 + 1e-10, 1.0 + 2e-10]) == (1.0, 2.0)
    assert distinct_detection_times([1.0, 1.0 + 5e-9]) == (1.0, 1.0 + 5e-9)
    assert distinct_detection_times([]) == ()


def test_simultaneous_detections_count_once():
    """Two disks mirrored about the track: the target enters both at the same
    instant (two detect events, one detection time), so it is only seen; the
    third disk's detection is its second distinct time: partially observed."""
    sensors = (
        Sensor((4.0, 5.6), 1.0, platform=PLAT),
        Sensor((4.0, 4.4), 1.0, platform=PLAT),
        Sensor((8.0, 5.0), 0.5, platform=PLAT),
        Sensor((2.0, 9.0), 0.5, platform=PLAT, v_max=1.0, omega_max=2.0),
    )
    res = _game(sensors, (Target((0.0, 5.0), 0.0, 0.5),), t_max=30.0, policy="static")
    d1, d2, d3 = res.events_of("detect")
    assert (d1.sensor, d2.sensor) == (0, 1)
    assert d1.time == pytest.approx(d2.time, abs=SAME_TIME_TOL)
    k = int(math.ceil(d2.time / 0.1))
    assert res.target_states[k, 0] == "seen"  # two detections, one moment: not partial
    k3 = int(math.ceil(d3.time / 0.1))
    assert res.target_states[k3, 0] == "partially_observed"
    (o,) = res.summary.outcomes
    assert o.detection_times == pytest.approx((d1.time, d3.time))
    assert o.second_detection == pytest.approx(d3.time) and math.isnan(o.kth_detection)
    assert (o.fate, o.stage) == ("escaped", "partially_observed")


def test_escaped_target_keeps_its_stage_at_the_exit():
    sensors = (Sensor((4.0, 5.0), 1.0), Sensor((2.0, 9.0), 0.5, v_max=1.0, omega_max=2.0))
    res = _game(sensors, (Target((0.0, 5.0), 0.0, 0.5),), t_max=30.0)
    (esc,) = res.events_of("escape")
    (o,) = res.summary.outcomes
    assert (o.fate, o.stage) == (TargetFate.ESCAPED, TargetStage.SEEN)
    assert o.end_time == pytest.approx(esc.time) == pytest.approx(20.0)
    assert o.entry_time == 0.0 and len(o.detection_times) == 1
    assert math.isnan(o.capture_time) and o.capturing_sensor is None


def test_fully_observed_but_no_feasible_interception():
    """Three detectors near the exit wall: the track is fully observed too late
    for the one, slow, far pursuer; the target escapes fully observed."""
    sensors = (
        Sensor((7.0, 5.0), 0.5),
        Sensor((8.0, 5.0), 0.5),
        Sensor((9.0, 5.0), 0.5),
        Sensor((0.5, 0.5), 0.5, v_max=0.6, omega_max=1.0),
    )
    res = _game(sensors, (Target((0.0, 5.0), 0.0, 0.5),), t_max=30.0)
    assert not res.events_of("pursue") and res.events_of("escape")
    (o,) = res.summary.outcomes
    assert (o.fate, o.stage) == ("escaped", "fully_observed")
    assert o.fully_observed_time == pytest.approx(o.kth_detection)
    assert math.isnan(o.pursuit_time)


def test_inside_at_t_max_and_never_entered():
    sensors = (Sensor((3.0, 5.0), 1.0), Sensor((6.0, 5.0), 1.0, v_max=1.0, omega_max=2.0))
    targets = (Target((0.0, 5.0), 0.0, 0.5), Target((0.0, 2.0), 0.0, 0.5, t0=50.0))
    res = _game(sensors, targets, t_max=12.0, policy="static")
    a, b = res.summary.outcomes
    assert (a.fate, a.stage, a.end_time) == ("inside", "partially_observed", 12.0)
    assert len(a.detection_times) == 2
    assert (b.fate, b.stage, b.entry_time) == ("not_entered", "unobserved", 50.0)
    assert math.isnan(b.end_time) and b.detection_times == ()


def test_outcome_is_frozen_and_numbered_from_1_in_files(tmp_path):
    sensors = tuple(
        Sensor((x, 5.0), 1.0, platform=PLAT, v_max=1.0, omega_max=2.0) for x in (2.0, 4.0, 6.0)
    )
    res = _game(sensors, (Target((0.0, 5.5), 0.0, 0.5),), t_max=20.0)
    (o,) = res.summary.outcomes
    assert isinstance(o, TargetOutcome) and o.fate == "captured" and o.stage == "pursued"
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.fate = TargetFate.ESCAPED  # type: ignore[misc]
    assert o.to_dict()["target"] == 0 and o.to_dict(one_based=True)["target"] == 1
    data = json.loads(res.to_json(tmp_path / "s.json").read_text())
    (jo,) = data["summary"]["outcomes"]
    assert jo["target"] == 1 and jo["capturing_sensor"] == o.capturing_sensor + 1
    assert "numbered from 1" in data["numbering"]
    rows = list(csv.DictReader(res.to_csv(tmp_path / "e.csv").open()))
    assert tuple(rows[0]) == CSV_COLUMNS
    for row, e in zip(rows, res.events, strict=True):
        assert row["sensor"] == ("" if e.sensor is None else str(e.sensor + 1))
        assert row["target"] == ("" if e.target is None else str(e.target + 1))
        if e.sensor_position is not None:
            assert float(row["sensor_x"]) == e.sensor_position[0]
    cap = [r for r in rows if r["kind"] == "capture"][0]
    assert cap["sensor"] == str(o.capturing_sensor + 1) and cap["target"] == "1"


def test_one_vocabulary_for_what_becomes_of_a_target():
    """The stages are the tracker's observation states (one name for "no
    detection": UNOBSERVED) plus PURSUED; the enums print their values."""
    from mpsensor.sim import TargetMode
    from mpsensor.sim.outcomes import STAGE_RENAMES
    from mpsensor.tracks import TrackState

    names = [s.name for s in TargetStage]
    assert names == [*(s.name for s in TrackState), "PURSUED"]
    assert TargetStage.UNOBSERVED.value == TrackState.UNOBSERVED.value == "unobserved"
    assert TargetStage.UNOBSERVED.value == TargetMode.UNOBSERVED.value
    assert "NEVER_DETECTED" not in names and STAGE_RENAMES == {"never_detected": "unobserved"}
    assert {TargetFate.CAPTURED.value, TargetFate.ESCAPED.value} <= {m.value for m in TargetMode}
    assert [str(f) for f in TargetFate] == ["captured", "escaped", "inside", "not_entered"]
    assert f"{TargetStage.PURSUED}" == "pursued"
