"""Tests of mpsensor.sim: the hybrid detection-pursuit game (sec. 5, Algorithm 1).

References: the scenario's ground truth (target tracks, obstacles) checked
independently with numpy and shapely; Table 5.1 of the paper for the first
detections of Scenario 2 (the whole table: tests/sim/test_table_5_1.py);
Theorem 4.1 (mpsensor.bounds.n_min) for a network too small to terminate.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from conftest import PROBLEMS

from mpsensor import placement
from mpsensor.bounds import n_min
from mpsensor.errors import InvalidArgumentError
from mpsensor.io import load_scenario
from mpsensor.scenario import PlacementMethod, Platform, Scenario, Sensor, Target, Workspace
from mpsensor.sim import (
    MODULES,
    PAPER_TABLE_5_1,
    Event,
    EventKind,
    FaithfulPolicy,
    GameConfig,
    GameState,
    GameSummary,
    PathKind,
    PlacementSummary,
    PlannedPath,
    Policy,
    QueueKind,
    RewardPolicy,
    SensorMode,
    StaticPolicy,
    TargetMode,
    event_table,
    observation_mode,
    simulate,
)
from mpsensor.tracks import Detection, TrackState, distinct_times, track_state


@pytest.fixture(scope="module")
def scenario2():
    return load_scenario(PROBLEMS / "scenario2.toml")


@pytest.fixture(scope="module")
def game2(scenario2):
    return simulate(scenario2, GameConfig(dt=0.05, t_max=30.0, policy="faithful"))


# ---------------------------------------------------------------- Scenario 2


def test_scenario2_terminates_with_both_targets_captured(game2, scenario2):
    assert game2.terminated
    captures = game2.events_of("capture")
    assert sorted(e.target for e in captures) == [0, 1]
    assert game2.end_time == pytest.approx(max(e.time for e in captures))
    assert game2.times[-1] == pytest.approx(game2.end_time, abs=0.05 + 1e-9)
    assert game2.summary.terminated is True and game2.summary.captures == 2
    # each capture follows k detections of that target at distinct times
    for cap in captures:
        times = [
            e.time
            for e in game2.events
            if e.kind in ("detect", "false_alarm") and e.target == cap.target and e.time < cap.time
        ]
        assert len(distinct_times(times)) >= scenario2.k
        pursue = [e for e in game2.events_of("pursue") if e.target == cap.target]
        assert len(pursue) == 1 and pursue[0].sensor == cap.sensor
        assert pursue[0].time >= sorted(distinct_times(times))[scenario2.k - 1] - 1e-9
        # the capture position is the true target position, within epsilon of the
        # pursuer, whose position is the event's sensor_position
        truth = scenario2.targets[cap.target].position(cap.time)
        assert np.allclose(cap.position, truth)
        k = int(np.searchsorted(game2.times, cap.time))
        assert math.dist(cap.sensor_position, truth) <= 0.2 + 1e-9  # epsilon = 0.02 L
        assert math.dist(cap.sensor_position, game2.sensor_states[k, cap.sensor, :2]) <= 0.05


def test_scenario2_first_detections_match_table_5_1(game2):
    first_deploy = min(e.time for e in game2.events_of("deploy"))
    early = [(e.time, e.sensor, e.target) for e in game2.events_of("detect")]
    early = [d for d in early if d[0] <= first_deploy + 1e-9]
    # Table 5.1 (1-based): 0.40 s target 2 by sensor 1, 1.70 s target 1 by
    # sensor 4, 5.45 s target 1 by sensor 3 (these rows do not depend on the
    # capture settings that differ from the file's in game2)
    table = [(0.40, 0, 1), (1.70, 3, 0), (5.45, 2, 0)]
    assert [(s, t) for _, s, t in early] == [(s, t) for _, s, t in table]
    for (t, _, _), (ref, _, _) in zip(early, table, strict=True):
        assert abs(t - ref) <= 0.1
    first = game2.events_of("deploy")[0]
    assert (first.sensor, first.target) == (0, 0)  # Table 5.1: sensor 1 for target 1


def test_detections_are_exact_entry_times(game2, scenario2):
    """Each detection is where the true track enters the (moving) disk."""
    for e in game2.events_of("detect"):
        truth = scenario2.targets[e.target].position(e.time)
        assert np.allclose(e.position, truth, atol=1e-12)
        k = int(np.searchsorted(game2.times, e.time))
        # the sensor position at the detection, interpolated within its step
        t0, t1 = game2.times[k - 1], game2.times[k]
        if any(p.sensor == e.sensor and t0 < p.time < t1 for p in game2.paths):
            continue  # re-planned inside the step: two chords, not one
        w = (e.time - t0) / (t1 - t0)
        p = (1 - w) * game2.sensor_states[k - 1, e.sensor, :2] + w * game2.sensor_states[
            k, e.sensor, :2
        ]
        r = scenario2.sensors[e.sensor].radius
        assert math.hypot(*(truth - p)) == pytest.approx(r, abs=1e-6)


def test_every_event_once_and_in_order(game2):
    keys = [(e.kind, round(e.time, 12), e.sensor, e.target) for e in game2.events]
    assert len(keys) == len(set(keys))
    assert all(isinstance(e.kind, EventKind) for e in game2.events)
    times = [e.time for e in game2.events]
    assert times == sorted(times)
    assert game2.summary.detections == len(game2.events_of("detect"))


def test_platforms_never_overlap_obstacles(game2, scenario2):
    obstacles = np.array([o.polygon for o in scenario2.workspace.obstacles])
    side = scenario2.side
    for i, s in enumerate(scenario2.sensors):
        states = game2.sensor_states[:, i]
        verts = s.platform.placed(states[:, :2], states[:, 2])
        polys = shapely.polygons(verts)
        area = shapely.area(shapely.intersection(polys[:, None], obstacles[None, :]))
        assert area.max() <= 1e-12 * side**2
        assert verts.min() >= -1e-9 and verts.max() <= side + 1e-9


def test_sensors_move_as_unicycles(game2, scenario2):
    """Speed within v_max and turn rate within omega_max at every step."""
    dt = np.diff(game2.times)
    for i, s in enumerate(scenario2.sensors):
        xy = game2.sensor_states[:, i, :2]
        th = game2.sensor_states[:, i, 2]
        step = np.linalg.norm(np.diff(xy, axis=0), axis=1)
        assert np.all(step <= s.v_max * dt + 1e-9)
        assert np.all(np.abs(np.diff(th)) <= s.omega_max * dt + 1e-9)
    assert game2.summary.distance_travelled[0] > 0
    assert "pursuit" in set(game2.sensor_modes.ravel())


def test_target_records(game2, scenario2):
    cap = {e.target: e.time for e in game2.events_of("capture")}
    for j, tgt in enumerate(scenario2.targets):
        before = game2.times < cap[j] - 1e-9
        pos = game2.target_positions[:, j]
        assert np.allclose(pos[before], tgt.position(game2.times[before]))
        assert np.all(np.isnan(pos[~before]))
        assert game2.target_states[-1, j] == TargetMode.CAPTURED
        assert TargetMode.FULLY_OBSERVED in set(game2.target_states[:, j])
        (tid,) = [t for t, who in game2.track_targets.items() if who == j]
        assert game2.tracks[tid], "every target got a track estimate"
        (t_fit, est), (t_gone, gone) = game2.tracks[tid][-2:]
        assert est.speed == pytest.approx(tgt.speed, rel=1e-6)
        assert gone is None and t_gone == pytest.approx(cap[j])  # deleted: captured


def test_same_seed_same_game(scenario2):
    cfg = GameConfig(dt=0.1, t_max=15.0, false_alarm_rate=0.05, measurement_noise=0.01, seed=3)
    a = simulate(scenario2, cfg)
    b = simulate(scenario2, cfg)
    assert a.events == b.events
    assert np.array_equal(a.sensor_states, b.sensor_states)
    c = simulate(scenario2, GameConfig(dt=0.1, t_max=15.0, false_alarm_rate=0.05, seed=4))
    assert c.events != a.events
    assert a.summary.false_alarms > 0


def test_missed_detections(scenario2):
    full = simulate(scenario2, GameConfig(dt=0.1, t_max=8.0))
    low = simulate(scenario2, GameConfig(dt=0.1, t_max=8.0, p_detect=0.3, seed=1))
    assert low.summary.detections < full.summary.detections


def test_outputs(game2, tmp_path):
    table = game2.event_table()
    lines = table.splitlines()
    assert lines[0].split() == ["Event", "Time", "(s)", "Position", "(m)", "Sensor", "Target"]
    assert len(lines) == len(game2.events) + 2
    assert lines[2].split() == ["Detect", "0.40", "(3.46,9.78)", "1", "2"]
    assert lines[-1].startswith("Capture")
    rows = list(csv.DictReader(game2.to_csv(tmp_path / "events.csv").open()))
    assert len(rows) == len(game2.events) and rows[0]["kind"] == "detect"
    # numbered from 1 in the file (sensor 1 sees target 2 first), 0-based in the API
    assert (rows[0]["sensor"], rows[0]["target"]) == ("1", "2")
    assert (game2.events[0].sensor, game2.events[0].target) == (0, 1)
    data = json.loads(game2.to_json(tmp_path / "game.json").read_text())
    assert data["summary"]["terminated"] is True
    assert len(data["events"]) == len(game2.events)
    assert set(data["summary"]["module_time"]) >= {"decomposition", "plan_interception"}


# ---------------------------------------------------------------- other games


def test_small_network_does_not_terminate():
    """N < N_min (Thm 4.1) and a track no sensor sees: the game runs to t_max."""
    ws = Workspace(10.0)
    sensor = Sensor((8.0, 8.0), 0.5, platform=Platform.square(0.2), v_max=1.0, omega_max=2.0)
    target = Target((0.0, 2.0), 0.0, 0.3)
    sc = Scenario(ws, (sensor,), (target,), k=3, k_partial=2)
    assert sc.n_sensors < n_min(sc.side, 0.5, 3)
    res = simulate(sc, GameConfig(dt=0.1, t_max=20.0))
    assert res.terminated is False and res.summary.terminated is False
    assert res.end_time == 20.0 and res.times[-1] == pytest.approx(20.0)
    assert not res.events_of("capture") and not res.events_of("detect")
    assert res.target_states[-1, 0] == TargetMode.UNOBSERVED


def test_escape_is_logged():
    sc = Scenario(
        Workspace(4.0),
        (Sensor((3.0, 3.0), 0.5, v_max=1.0, omega_max=2.0),),
        (Target((0.0, 1.0), 0.0, 0.5),),
        k=3,
    )
    res = simulate(sc, GameConfig(dt=0.1, t_max=10.0))
    (esc,) = res.events_of("escape")
    assert esc.time == pytest.approx(8.0) and esc.position == pytest.approx((4.0, 1.0))
    assert res.target_states[-1, 0] == TargetMode.ESCAPED and not res.terminated


def test_static_policy_pursues_only():
    """Three static detectors on a track and one mobile pursuer: no deployment,
    the static sensors never move, the pursuer captures."""
    plat = Platform.square(0.25)
    sensors = tuple(Sensor((x, 5.0), 1.0, platform=plat) for x in (2.0, 4.0, 6.0))
    sensors += (Sensor((8.0, 8.0), 1.0, platform=plat, v_max=1.0, omega_max=2.0),)
    sc = Scenario(Workspace(10.0), sensors, (Target((0.0, 5.5), 0.0, 0.3),), k=3)
    res = simulate(sc, GameConfig(dt=0.1, t_max=40.0), policy=StaticPolicy())
    for i in range(3):
        assert np.all(res.sensor_states[:, i] == res.sensor_states[0, i])
        assert set(res.sensor_modes[:, i]) == {"detection"}
    assert not res.events_of("deploy") and not res.events_of("update")
    assert [e.sensor for e in res.events_of("pursue")] == [3]
    assert res.terminated and res.summary.policy == "static"


def test_scenario1_static_detectors_and_the_reward_policy():
    """Scenario 1 (sec. 5.1): static detectors never move; the reward policy
    sends the one pursuer to observe the partial track, then to capture it."""
    sc = load_scenario(PROBLEMS / "scenario1.toml")
    assert sc.game.policy == "reward"
    res = simulate(sc, GameConfig.from_scenario(sc, dt=0.1))
    pursuer = sc.n_sensors - 1
    for i in range(pursuer):
        assert sc.sensors[i].v_max == 0
        assert np.all(res.sensor_states[:, i] == res.sensor_states[0, i])
    kinds = [(e.kind.value, e.sensor) for e in res.events]
    assert kinds.index(("deploy", pursuer)) < kinds.index(("pursue", pursuer))
    assert "reward" in res.events_of("deploy")[0].detail  # the channel's reward (3.1)
    assert res.terminated and res.summary.policy == "reward"


def test_coverage_updates_move_idle_sensors(scenario2):
    res = simulate(scenario2, GameConfig(dt=0.1, t_max=4.0, coverage_update_interval=1.0))
    updates = res.events_of("update")
    assert updates, "an idle sensor moves to improve P_S^k"
    assert all(e.sensor is not None and e.position is not None for e in updates)


def test_area_coverage_updates_spread_overlapping_disks():
    """Alg. 1 l. 29-34 with coverage_objective = "area": one idle sensor per
    interval moves to the map cell that adds the most covered area; the area
    of the union of the disks (shapely, independent of the game's grid) grows."""
    plat = Platform.square(0.25)
    sensors = tuple(
        Sensor(p, 1.0, platform=plat, v_max=1.0, omega_max=2.0)
        for p in ((4.0, 4.0), (4.5, 4.0), (4.0, 4.5))
    )
    sc = Scenario(Workspace(10.0), sensors, (Target((0.0, 9.5), 0.0, 0.1),), k=3)
    cfg = GameConfig(dt=0.1, t_max=20.0, coverage_update_interval=5.0, coverage_objective="area")
    res = simulate(sc, cfg)
    updates = res.events_of("update")
    assert [round(e.time, 6) for e in updates] == [5.0, 10.0, 15.0][: len(updates)]
    assert len(updates) >= 2 and all("area gain" in e.detail for e in updates)

    def area(xy):
        return shapely.union_all([shapely.Point(p).buffer(1.0, quad_segs=64) for p in xy]).area

    assert area(res.sensor_states[-1, :, :2]) > area(res.sensor_states[0, :, :2]) + 1.0


def test_initial_placement(scenario2):
    res = simulate(scenario2, GameConfig(dt=0.1, t_max=1.0, placement="boundary"))
    info = res.summary.placement
    assert info.method == "boundary" and info.status
    if info.used:
        assert not np.allclose(res.sensor_states[0, :, :2], scenario2.positions)


def test_policies_implement_the_protocol():
    for cls in (FaithfulPolicy, RewardPolicy, StaticPolicy):
        assert isinstance(cls(), Policy)
    assert tuple(m.value for m in PlacementMethod) == placement.METHODS


def test_progress_callback(scenario2):
    seen = []
    simulate(scenario2, GameConfig(dt=0.1, t_max=1.0), progress=lambda t, T: seen.append((t, T)))
    assert len(seen) == 10 and seen[-1] == pytest.approx((1.0, 1.0))


# ---------------------------------------------------------------- configuration


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"dt": -1.0}, "dt: must be > 0, got -1.0"),
        ({"dt": 2.0, "t_max": 1.0}, "dt: must be <= t_max (1.0), got 2.0"),
        ({"p_detect": 1.5}, "p_detect: must be <= 1, got 1.5"),
        ({"p_detect": 0.0}, "p_detect: must be > 0, got 0.0"),
        ({"capture_radius": 0.0}, "capture_radius: must be > 0"),
        ({"capture_timeframe": -0.1}, "capture_timeframe: must be >= 0"),
        ({"false_alarm_rate": float("nan")}, "false_alarm_rate: must be finite"),
        ({"measurement_noise": "big"}, "measurement_noise: must be a number"),
        ({"placement": "magic"}, "placement: must be one of"),
        ({"seed": -1}, "seed: must be >= 0, got -1"),
        ({"seed": 1.5}, "seed: must be an integer"),
        ({"replan_interval": None}, "replan_interval: must not be None"),
        ({"coverage_update_interval": 0}, "coverage_update_interval: must be > 0"),
        ({"policy": "paper"}, "policy: must be one of"),
        ({"controller": "pid"}, "controller: must be one of"),
        ({"mpc_horizon": 0}, "mpc_horizon: must be >= 1"),
        ({"mpc_horizon": 500}, "mpc_horizon: must be <= 200"),
        ({"mpc_period": 0.0}, "mpc_period: must be > 0"),
        ({"map_cell": -0.5}, "map_cell: must be > 0"),
        ({"target_speed_max": 1e308}, "target_speed_max: must be <= 2.99792e+08"),  # overflowed
        ({"target_speed_min": 3e8}, "target_speed_min: must be <= 2.99792e+08"),
        ({"coverage_objective": "volume"}, "coverage_objective: must be one of"),
        ({"final_rearrangement": 1}, "final_rearrangement: must be a boolean"),
        ({"final_rearrangement": True}, "final_rearrangement: needs a coverage_update_interval"),
    ],
)
def test_game_config_validation(kwargs, message):
    with pytest.raises(ValueError, match=None) as info:
        GameConfig(**kwargs)
    assert message in str(info.value)


def test_game_config_defaults_and_scenario(scenario2):
    cfg = GameConfig()
    assert (cfg.dt, cfg.t_max, cfg.capture_timeframe, cfg.replan_interval) == (
        0.05,
        60.0,
        0.1,
        0.5,
    )
    assert cfg.resolved_capture_radius(10.0) == pytest.approx(0.2)
    assert (cfg.policy, cfg.controller, cfg.coverage_objective) == ("reward", "exact", "track")
    assert cfg.resolved_map_cell(10.0) == pytest.approx(0.5) and cfg.control_steps() == 2
    file = GameConfig.from_scenario(scenario2)  # the file's [game] table
    assert file == scenario2.game and file != cfg
    assert (file.policy, file.map_cell, file.coverage_objective) == ("faithful", 0.5, "area")
    assert file.final_rearrangement and file.coverage_update_interval == 10.0
    assert GameConfig.from_scenario(scenario2, seed=5).seed == 5
    with pytest.raises(ValueError, match="config: must be a GameConfig"):
        simulate(scenario2, {"dt": 0.1})  # type: ignore[arg-type]


def test_sensors_on_the_boundary_can_pursue():
    """Sensors whose platform sticks out of S plan from the nearest free point."""
    plat = Platform.square(0.25)
    sensors = tuple(
        Sensor((x, 0.0), 1.0, platform=plat, v_max=1.0, omega_max=2.0) for x in (2.0, 4.0, 6.0)
    )
    sc = Scenario(Workspace(10.0), sensors, (Target((0.0, 0.8), 0.0, 0.3),), k=3)
    res = simulate(sc, GameConfig(dt=0.1, t_max=40.0))
    assert [e.sensor for e in res.events_of("detect")][:3] == [0, 1, 2]
    (pursue,) = res.events_of("pursue")
    assert res.terminated and res.events_of("capture")[0].sensor == pursue.sensor


def test_no_targets_game_is_over_at_once():
    sc = Scenario(Workspace(5.0), (Sensor((1.0, 1.0), 1.0),))
    with pytest.warns(UserWarning, match="has no targets"):
        res = simulate(sc, GameConfig(dt=0.1, t_max=5.0))
    assert res.terminated and res.end_time == 0.0 and res.events == ()
    assert res.summary.end_reason == "no_targets"
    assert res.sensor_states.shape == (1, 1, 3) and res.target_positions.shape == (1, 0, 2)


# ---------------------------------------------------------------- records and vocabularies


def test_vocabularies_are_enums():
    assert tuple(k.value for k in EventKind) == (
        "detect",
        "false_alarm",
        "deploy",
        "pursue",
        "capture",
        "escape",
        "update",
        "bounce",
        "cancel",
        "manoeuvre",
    )
    assert tuple(m.value for m in SensorMode) == ("detection", "pursuit")
    assert [k.value for k in PathKind] == ["deploy", "pursue", "replan", "update", "agent"]
    assert EventKind.FALSE_ALARM.title == "False alarm" and str(EventKind.DETECT) == "detect"
    assert [int(q) for q in QueueKind] == [0, 1, 2, 3, 4, 5, 6]
    assert QueueKind.CAPTURE < QueueKind.DETECT < QueueKind.FALSE_ALARM < QueueKind.BOUNCE
    assert QueueKind.BOUNCE < QueueKind.EXIT < QueueKind.SCAN < QueueKind.EXPIRE


def test_target_mode_is_track_state_plus_the_end_states():
    assert [m.name for m in TargetMode] == [s.name for s in TrackState] + ["CAPTURED", "ESCAPED"]
    for s in TrackState:
        assert TargetMode(s.value) == s and str(TargetMode(s.value)) == s.value
    assert TargetMode.CAPTURED == "captured" and TargetMode.__module__ == "mpsensor.sim.records"


@pytest.mark.parametrize(
    ("k", "k_partial", "expected"),
    [
        (3, 2, ["unobserved", "seen", "partially_observed", "fully_observed", "fully_observed"]),
        (4, 3, ["unobserved", "seen", "seen", "partially_observed", "fully_observed"]),
        (1, 2, ["unobserved", *["fully_observed"] * 4]),
        (2, 2, ["unobserved", "seen", "fully_observed", "fully_observed", "fully_observed"]),
    ],
)
def test_observation_mode_follows_track_state(k, k_partial, expected):
    got = [str(observation_mode(n, k, k_partial)) for n in range(5)]
    assert got == expected
    for n in range(5):  # where the game's thresholds are the defaults, it is track_state
        if k >= 2 and k_partial == 2:
            assert observation_mode(n, k, 2).value == track_state(n, k).value


def test_event_coerces_its_kind_and_rejects_unknown_ones():
    e = Event("detect", 1.0, (1.0, 2.0), 0, 1)
    assert e.kind is EventKind.DETECT
    with pytest.raises(InvalidArgumentError) as info:
        Event("pursuit", 1.0, None, 0, 1)
    assert info.value.argument == "kind"


def test_paper_table_is_events_formatted_by_the_one_formatter():
    assert len(PAPER_TABLE_5_1) == 12 and all(isinstance(e, Event) for e in PAPER_TABLE_5_1)
    first = PAPER_TABLE_5_1[0]
    assert (first.kind, first.time, first.sensor, first.target) == (EventKind.DETECT, 0.4, 0, 1)
    lines = event_table(PAPER_TABLE_5_1).splitlines()
    assert lines[0].split() == ["Event", "Time", "(s)", "Position", "(m)", "Sensor", "Target"]
    assert lines[2].split() == ["Detect", "0.40", "(3.46,9.78)", "1", "2"]
    assert lines[7].split() == ["Pursue", "6.30", "-", "3", "1"]
    assert set(lines[1]) == {"-", " "}


def test_planned_paths_record_when_each_plan_was_followed(game2):
    assert isinstance(game2.paths, tuple) and game2.paths
    by_sensor: dict[int, list[PlannedPath]] = {}
    for p in game2.paths:
        assert isinstance(p, PlannedPath) and isinstance(p.kind, PathKind)
        assert p.waypoints.ndim == 2 and p.waypoints.shape[1] == 2
        assert not p.waypoints.flags.writeable
        assert p.time <= p.end_time <= game2.end_time + 1e-12
        by_sensor.setdefault(p.sensor, []).append(p)
    for paths in by_sensor.values():
        for a, b in zip(paths, paths[1:], strict=False):  # a later plan ends the earlier one
            assert a.end_time <= b.time + 1e-12
    # a pursuer's last path ends at its capture at the latest (it may have
    # arrived at the interception point earlier and waited there)
    for cap in game2.events_of("capture"):
        last = [p for p in by_sensor[cap.sensor] if p.time <= cap.time][-1]
        assert last.kind in (PathKind.PURSUE, PathKind.REPLAN)
        assert last.end_time <= cap.time + 1e-9
    p = game2.paths[0]
    assert p.active(p.time) and not p.active(p.end_time)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.end_time = 0.0  # type: ignore[misc]
    with pytest.raises(InvalidArgumentError):
        PlannedPath(0.0, 0, "pursuit", [[0.0, 0.0]], 1.0)


def test_summary_is_a_record_with_its_keys_in_to_dict(game2, tmp_path):
    s = game2.summary
    assert isinstance(s, GameSummary) and s.placement is None
    keys = {
        "end_time",
        "terminated",
        "captures",
        "detections",
        "false_alarms",
        "escapes",
        "distance_travelled",
        "wall_time",
        "module_time",
        "module_share",
        "steps",
        "policy",
        "placement",
        "outcomes",
        "control",
        "simulated_time",
        "end_reason",
        "association",
    }
    d = s.to_dict()
    assert set(d) == keys | {"real_time_factor"} and isinstance(d["distance_travelled"], list)
    assert set(s.module_time) == set(MODULES)
    assert sum(s.module_share.values()) <= 1.0
    assert s.module_share["decomposition"] == pytest.approx(
        s.module_time["decomposition"] / s.wall_time
    )
    assert s.captures == 2
    with pytest.raises(TypeError):  # a record, no mapping view
        s["captures"]
    data = json.loads(game2.to_json(tmp_path / "g.json").read_text())
    assert set(data["summary"]) == keys | {"real_time_factor"}
    assert data["summary"]["captures"] == 2
    assert data["events"][0]["kind"] == "detect"
    assert (data["events"][0]["sensor"], data["events"][0]["target"]) == (1, 2)  # from 1
    assert data["events"][0]["track"] == 1  # the tracker's id
    assert data["summary"]["end_reason"] == "captured"
    assoc = data["summary"]["association"]
    assert assoc["mode"] == "tracker" and assoc["metrics"]["purity"] == 1.0


def test_placement_summary():
    p = PlacementSummary("boundary", "optimal", 0.5, True)
    assert p.to_dict() == {
        "method": "boundary",
        "status": "optimal",
        "objective": 0.5,
        "used": True,
    }
    assert PlacementSummary("lloyd", "optimal", 0.5, False, "kept").to_dict()["message"] == "kept"
    assert p.method == "boundary"


def test_placement_time_is_in_the_wall_time_of_the_one_summary(scenario2):
    res = simulate(scenario2, GameConfig(dt=0.1, t_max=0.5, placement="boundary"))
    s = res.summary
    assert s.module_time["placement"] > 0 and s.wall_time >= s.module_time["placement"]
    assert s.module_share["placement"] == pytest.approx(s.module_time["placement"] / s.wall_time)
    assert isinstance(s.placement, PlacementSummary) and s.placement.method == "boundary"


def test_an_mpc_period_that_overflows_is_longer_than_any_game(scenario2):
    """mpc_period / dt = inf (fuzz: 1.7e308 gave an OverflowError traceback):
    the MPC period is longer than the game; the exact controller plays the
    game as with any period, the MPC controller refuses it in one line."""
    import sys

    huge = GameConfig(mpc_period=1.7e308, t_max=3.0)
    assert huge.control_steps() == sys.maxsize
    events = [(e.kind, e.time, e.sensor, e.target) for e in simulate(scenario2, huge).events]
    ref = simulate(scenario2, GameConfig(mpc_period=1e6, t_max=3.0)).events
    assert events == [(e.kind, e.time, e.sensor, e.target) for e in ref] and events
    with pytest.raises(InvalidArgumentError, match="at most half a turn per step"):
        simulate(scenario2, GameConfig(controller="mpc", mpc_period=1.7e308, t_max=3.0))


def test_simulate_misuse_names_the_argument(scenario2):
    slow_mpc = GameConfig(controller="mpc", mpc_period=2.0)  # 2 s x 2 rad/s > pi
    with pytest.raises(InvalidArgumentError, match="at most half a turn per step") as info:
        simulate(scenario2, slow_mpc)
    assert info.value.argument == "config.mpc_period"
    cases = [
        (lambda: simulate("scenario2.toml"), "scenario"),
        (lambda: simulate(scenario2, {"dt": 0.1}), "config"),
        (lambda: simulate(scenario2, policy=object()), "policy"),
        (lambda: simulate(scenario2, GameConfig(t_max=1.0)).events_of("pursuit"), "kind"),
    ]
    for call, name in cases:
        with pytest.raises(InvalidArgumentError) as info:
            call()
        assert info.value.argument == name


# ---------------------------------------------------------------- the game state


def test_game_state_tracks_a_target_through_its_detections(scenario2):
    """Detections reach the tracker without their target; the track's record
    and the target's recorded mode follow its distinct detection times, and
    a new time (not a repeat at the same time) is a decision."""
    g = GameState(scenario2, GameConfig())
    assert g.targets[0].t_exit == scenario2.targets[0].exit_time(scenario2.side)
    assert g.targets[0].mode is TargetMode.UNOBSERVED
    tgt = scenario2.targets[0]
    for t, expected, decide in (
        (1.0, TargetMode.SEEN, [1]),
        (1.0, TargetMode.SEEN, []),  # same time: still one time
        (2.0, TargetMode.PARTIALLY_OBSERVED, [1]),
        (2.0, TargetMode.PARTIALLY_OBSERVED, []),  # same time as the last
        (3.0, TargetMode.FULLY_OBSERVED, [1]),
    ):
        g.time = t
        p = tgt.position(t)
        update, got = g.observe([Detection(t, (float(p[0]), float(p[1])), 0, 0)])
        assert update.assigned == (1,) and got == decide
        assert all(d.target is None for d in update.detections)  # the truth stays out
        assert g.targets[0].mode is expected and g.live_tracks[1].mode is expected
    assert [when for when, _ in g.tracks[1]] == [2.0, 2.0, 3.0]  # every fit
    assert g.estimate(1).speed == pytest.approx(tgt.speed)
    assert g.targets[0].fully_observed_at == 3.0 and g.targets[0].all_times == [1, 1, 2, 2, 3]
    assert g.in_game(0, 3.0) and not g.in_game(0, g.targets[0].t_exit)
    assert g.drop_track(1, "captured") == [] and 1 not in g.live_tracks
    assert g.tracks[1][-1] == (3.0, None) and g.targets[0].mode is TargetMode.UNOBSERVED
    assert g.book.metrics().purity == 1.0


def test_game_state_follow_stop_and_planned_paths(scenario2):
    g = GameState(scenario2, GameConfig(dt=0.1))
    start = g.pose(1).copy()
    ahead = np.array([math.cos(start[2]), math.sin(start[2])])  # along its heading
    goal = start[:2] + 0.5 * ahead
    assert g.follow(1, np.vstack([start[:2], goal]), PathKind.DEPLOY)
    assert g.is_moving(1) and g.changed == {1}
    g.time = 0.3
    v = scenario2.sensors[1].v_max
    assert g.pose(1)[:2] == pytest.approx(start[:2] + 0.3 * v * ahead, abs=1e-9)
    g.stop(1)
    assert not g.is_moving(1)
    (path,) = g.journal.planned_paths(10.0)
    assert (path.time, path.sensor, path.kind, path.end_time) == (0.0, 1, PathKind.DEPLOY, 0.3)
    assert not g.follow(1, [g.pose(1)[:2]], PathKind.DEPLOY)  # no motion: nothing changes
    assert g.measure(np.array([1.0, 2.0])).tolist() == [1.0, 2.0]  # no noise configured


def test_engine_and_policies_use_only_public_game_state():
    """No cross-class private calls: the sim modules touch underscored
    attributes of ``self`` only."""
    import ast

    import mpsensor.sim

    for path in Path(mpsensor.sim.__file__).parent.glob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and node.attr.startswith("_"):
                if node.attr.startswith("__"):
                    continue
                owner = node.value
                assert isinstance(owner, ast.Name) and owner.id == "self", (
                    f"{path.name}:{node.lineno}: {ast.unparse(node)}"
                )


# ---------------------------------------------------------------- the driver and its parts


class _Freeze:
    """A SensorDriver hook that holds some sensors: the game may not move them."""

    def __init__(self, held):
        self.held = set(held)

    def allows(self, sensor):
        return sensor not in self.held


def test_simulate_is_the_step_wise_driver_to_its_end(scenario2):
    """simulate is GameRun run to its end: same events, trajectories and progress calls."""
    from mpsensor.sim import GameRun

    cfg = GameConfig(dt=0.1, t_max=12.0, false_alarm_rate=0.05, seed=2)
    seen_a, seen_b = [], []
    a = simulate(scenario2, cfg, progress=lambda t, T: seen_a.append(t))
    run = GameRun(scenario2, cfg, progress=lambda t, T: seen_b.append(t))
    b = run.run()
    assert a.events == b.events and seen_a == seen_b == list(b.times[1:])
    assert np.array_equal(a.sensor_states, b.sensor_states)
    assert a.summary.steps == b.summary.steps == run.steps == len(run.recorder.times) - 1
    assert run.done and run.step()  # nothing more to play


def test_a_sensor_driver_hook_keeps_the_game_off_its_sensors(scenario2):
    """The state asks the hook wherever the game would move a sensor: a held
    sensor never moves and follows no planned path, the others play on."""
    from mpsensor.sim import GameRun, SensorDriver

    free = simulate(scenario2)
    movers = {p.sensor for p in free.paths}
    held = min(movers)
    hook = _Freeze({held})
    assert isinstance(hook, SensorDriver)
    run = GameRun(scenario2, hooks=hook)
    res = run.run()
    assert type(run.state) is GameState and run.state.hooks is hook
    assert not run.state.may_move(held) and run.state.may_move(held + 1)
    assert np.array_equal(
        res.sensor_states[:, held], res.sensor_states[:1, held].repeat(len(res.times), 0)
    )
    assert held not in {p.sensor for p in res.paths}
    assert {p.sensor for p in res.paths} - {held}  # the game moves the others
    assert not run.state.follow(held, np.array([[1.0, 1.0], [2.0, 2.0]]), PathKind.DEPLOY)
    with pytest.raises(InvalidArgumentError, match="hooks: must implement the SensorDriver"):
        GameRun(scenario2, hooks=object())


def test_course_changes_are_the_bounces_of_a_reflecting_target():
    """The one place the events ask a target's motion where it turns."""
    from mpsensor.sim import Decisions, EventSources

    bouncer = Target(None, 0.3, 0.8, start=(9.0, 9.0), motion="reflect")
    straight = Target((0.0, 5.0), 0.0, 0.5)
    sc = Scenario(
        Workspace(10.0), (Sensor((5.0, 5.0), 1.0, v_max=1.0, omega_max=2.0),), (bouncer, straight)
    )
    g = GameState(sc, GameConfig(dt=0.1, t_max=60.0))
    sources = EventSources(g, Decisions(g, StaticPolicy()))
    turns = sources.course_changes(0, 0.0, 30.0)
    assert turns and turns == [float(b) for b in bouncer.course_changes(0.0, 30.0, 10.0)]
    assert all(0.0 <= t <= 30.0 for t in turns)
    assert sources.course_changes(1, 0.0, 30.0) == []
    res = simulate(sc, GameConfig(dt=0.1, t_max=30.0, policy="static"))
    assert [e.time for e in res.events_of("bounce")] == pytest.approx(turns)


def test_the_recorder_and_the_journal_write_the_result(scenario2):
    """The journal holds the state's log and paths; the recorder one row per step end."""
    from mpsensor.sim import GameRun

    run = GameRun(scenario2, GameConfig(dt=0.2, t_max=10.0))
    for _ in range(20):
        run.step()
    res = run.result()
    assert run.state.events is run.state.journal.events
    assert res.paths == run.state.journal.planned_paths(run.time)
    assert len(res.times) == len(run.recorder.times) == run.steps + 1 == 21
    assert res.times[-1] == pytest.approx(4.0)
    captured = [o for o in res.summary.outcomes if o.fate == "captured"]
    for o in captured:
        assert o.capturing_sensor == run.state.targets[o.target].captured_by
