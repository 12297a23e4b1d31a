"""The paper-faithful policy's rules on small hand-built situations (issue 12).

Each test builds a game state, gives a target the detections that trigger a
round (exact positions on its track), calls the policy and checks its
choice against an independent computation: the map cell of the chord's
midpoint by hand, travel times as straight-line length / v_max plus the
initial turn / omega_max, interception times with
:func:`mpsensor.intercept`.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from mpsensor.decomposition import map_cell_centre
from mpsensor.interception import intercept
from mpsensor.scenario import GameConfig, Obstacle, Scenario, Sensor, Target, Workspace
from mpsensor.sim import (
    FaithfulPolicy,
    GameState,
    RewardPolicy,
    StaticPolicy,
    deployment_goal,
    policy_from_name,
    simulate,
)
from mpsensor.tracks import Detection

L = 10.0


def _detect(g: GameState, target: int, sensor: int, t: float) -> int:
    """``sensor`` detects ``target`` at ``t``: the tracker's update; returns the
    id of the track the detection went to (here the first target's detections go
    to track 1, the second's to track 2)."""
    g.time = t
    p = g.target_position(target, t)
    update, _ = g.observe([Detection(t, (float(p[0]), float(p[1])), sensor, target)])
    return update.assigned[0]


def _mobile(p, heading=0.0, v=1.0, w=1.0, r=0.5):
    return Sensor(p, r, heading=heading, v_max=v, omega_max=w)


def _deployed(g: GameState) -> dict[int, int]:
    return {i: d for i, d in enumerate(g.deployed_for) if isinstance(d, int)}


# ---------------------------------------------------------------- the map grid


def test_map_cells_are_half_open_and_robust_to_rounding():
    c = map_cell_centre([[5.0, 5.5], [2.612, 5.0], [2.612, 5.0 - 1e-14], [0.0, 10.0]], 0.5, L)
    assert c.tolist() == [[5.25, 5.75], [2.75, 5.25], [2.75, 5.25], [0.25, 9.75]]
    # a cell size that does not divide the side: the last cells are narrower
    assert map_cell_centre([9.9, 0.1], 0.75, L).tolist() == [9.875, 0.375]
    with pytest.raises(ValueError, match="cell"):
        map_cell_centre([1.0, 1.0], 0.0, L)


def test_goal_is_the_map_cell_of_the_chord_midpoint():
    """A chord from the top to the bottom wall has its midpoint exactly on the
    grid line y = 5: the goal is the cell above it (Table 5.1's (2.75, 5.25))."""
    tgt = Target((3.0, 10.0), -math.pi / 2 - 0.1, 0.5)  # to the bottom wall
    sc = Scenario(Workspace(L), (_mobile((8.0, 2.0)),), (tgt,), k=3)
    g = GameState(sc, GameConfig())
    _detect(g, 0, 0, 1.0)
    _detect(g, 0, 0, 2.0)
    chord = g.estimate(1).chord(L)
    assert chord[:, 1].tolist() == [10.0, 0.0]  # ends snapped onto the walls
    mid = chord.mean(axis=0)
    assert mid[1] == 5.0
    expected = [0.5 * math.floor(mid[0] / 0.5) + 0.25, 5.25]
    assert deployment_goal(g, 1, 0).tolist() == pytest.approx(expected)


def test_goal_in_an_obstacle_moves_to_the_nearest_free_point():
    obstacle = Obstacle([[4.6, 4.6], [5.6, 4.6], [5.6, 5.6], [4.6, 5.6]])
    tgt = Target((0.0, 5.0), 0.0, 0.5)  # chord midpoint (5, 5): cell centre (5.25, 5.25)
    sc = Scenario(Workspace(L, (obstacle,)), (_mobile((8.0, 8.0)),), (tgt,), k=3)
    g = GameState(sc, GameConfig())
    _detect(g, 0, 0, 1.0)
    _detect(g, 0, 0, 2.0)
    goal = deployment_goal(g, 1, 0)
    assert goal[0] == pytest.approx(5.6, abs=1e-6) or goal[1] == pytest.approx(5.6, abs=1e-6)
    assert math.dist(goal, (5.25, 5.25)) <= 0.5 / math.sqrt(2) * 1.0001


# ---------------------------------------------------------------- who is deployed


def _two_candidates(heading_a: float, *, detector_a: bool = False):
    """Target along y = 5 (goal (5.25, 5.25)); candidate A 2 m above the goal,
    B 4 m below it, B heading straight at it."""
    sensors = (
        Sensor((1.0, 5.0), 0.5),  # static detectors
        Sensor((2.0, 5.0), 0.5),
        _mobile((5.25, 7.25), heading=heading_a),  # A
        _mobile((5.25, 1.25), heading=math.pi / 2),  # B
    )
    sc = Scenario(Workspace(L), sensors, (Target((0.0, 5.0), 0.0, 0.5),), k=3)
    g = GameState(sc, GameConfig())
    _detect(g, 0, 0, 1.0)
    _detect(g, 0, 2 if detector_a else 1, 3.0)
    return g


def _time(p, heading, goal, v=1.0, w=1.0):
    d = np.subtract(goal, p)
    turn = abs(math.remainder(math.atan2(d[1], d[0]) - heading, 2 * math.pi))
    return math.hypot(*d) / v + turn / w


def test_the_sensor_that_gets_there_first_is_deployed_not_the_nearest():
    goal = (5.25, 5.25)
    g = _two_candidates(heading_a=math.pi / 2)  # A faces away: a half turn first
    t_a, t_b = _time((5.25, 7.25), math.pi / 2, goal), _time((5.25, 1.25), math.pi / 2, goal)
    assert t_b < t_a and math.dist((5.25, 7.25), goal) < math.dist((5.25, 1.25), goal)
    FaithfulPolicy().on_partially_observed(g, 1)
    assert _deployed(g) == {3: 1}
    (deploy,) = [e for e in g.events if e.kind == "deploy"]
    assert deploy.position == pytest.approx(goal) and deploy.sensor_position == (5.25, 1.25)
    assert f"in {t_b:.4g} s" in deploy.detail
    # facing the goal, A is quicker (2 s < 4 s) and goes
    g = _two_candidates(heading_a=-math.pi / 2)
    FaithfulPolicy().on_partially_observed(g, 1)
    assert _deployed(g) == {2: 1}


def test_a_sensor_that_detected_the_target_is_not_deployed():
    g = _two_candidates(heading_a=-math.pi / 2, detector_a=True)  # A made detection 2
    FaithfulPolicy().on_partially_observed(g, 1)
    assert _deployed(g) == {3: 1}


def test_a_sensor_inside_the_c_target_is_a_candidate():
    """A sensor whose disk already reaches the track is not excluded."""
    sensors = (
        Sensor((1.0, 5.0), 0.5),
        Sensor((2.0, 5.0), 0.5),
        _mobile((5.25, 6.0), heading=-math.pi / 2, r=1.5),  # its disk crosses y = 5
        _mobile((9.0, 1.0)),
    )
    sc = Scenario(Workspace(L), sensors, (Target((0.0, 5.0), 0.0, 0.2),), k=3)
    g = GameState(sc, GameConfig())
    _detect(g, 0, 0, 1.0)
    _detect(g, 0, 1, 6.0)
    FaithfulPolicy().on_partially_observed(g, 1)
    assert _deployed(g) == {2: 1}


def test_the_round_is_for_the_triggering_track_and_spares_busy_sensors():
    """Two partially observed targets: each round sends a sensor to its own
    track's map cell; a sensor still on its way to one goal is not sent to
    the other, even when it would be first there."""
    sensors = (
        Sensor((1.0, 2.0), 0.5),
        Sensor((2.0, 2.0), 0.5),
        Sensor((1.0, 8.0), 0.5),
        Sensor((2.0, 8.0), 0.5),
        _mobile((5.25, 5.0), heading=0.0),
        _mobile((9.5, 9.5), heading=0.0),
    )
    targets = (Target((0.0, 2.0), 0.0, 0.5), Target((0.0, 8.0), 0.0, 0.5))
    sc = Scenario(Workspace(L), sensors, targets, k=3)
    g = GameState(sc, GameConfig())
    _detect(g, 0, 0, 1.0)
    _detect(g, 0, 1, 3.0)
    FaithfulPolicy().on_partially_observed(g, 1)
    assert _deployed(g) == {4: 1}
    assert g.events[-1].position == pytest.approx((5.25, 2.25))  # target 1's cell
    _detect(g, 1, 2, 3.5)
    _detect(g, 1, 3, 3.6)
    assert g.is_moving(4)
    FaithfulPolicy().on_partially_observed(g, 2)
    assert _deployed(g) == {4: 1, 5: 2}
    assert g.events[-1].position == pytest.approx((5.25, 8.25))  # target 2's cell


# ---------------------------------------------------------------- who pursues


def test_the_pursuer_is_the_least_interception_time_among_sensors_not_in_pursuit():
    sensors = (
        Sensor((1.0, 5.0), 0.5),
        Sensor((2.0, 5.0), 0.5),
        Sensor((3.0, 5.0), 0.5),
        _mobile((6.0, 7.5), heading=0.0, v=1.0, w=2.0),  # nearer, slower
        _mobile((9.0, 1.0), heading=math.pi / 2, v=2.0, w=2.0),  # farther, faster
        _mobile((5.0, 5.5), v=1.0, w=2.0),  # nearest, but already pursuing
    )
    sc = Scenario(Workspace(L), sensors, (Target((0.0, 5.0), 0.0, 0.4),), k=3)
    g = GameState(sc, GameConfig())
    for i, t in enumerate((1.0, 2.0, 3.0)):
        _detect(g, 0, i, t)
    g.sensors[5].mode = "pursuit"
    here, vel = g.target_position(0), sc.targets[0].velocity
    times = {
        i: float(intercept(g.pose(i), sc.sensors[i].v_max, sc.sensors[i].omega_max, here, vel).time)
        for i in (3, 4)
    }
    assert FaithfulPolicy().on_fully_observed(g, 1)
    assert g.live_tracks[1].pursuer == min(times, key=times.get)
    (pursue,) = [e for e in g.events if e.kind == "pursue"]
    assert f"in {times[pursue.sensor]:.4g} s" in pursue.detail


# ---------------------------------------------------------------- the names


def test_policies_by_name():
    assert isinstance(policy_from_name("faithful"), FaithfulPolicy)
    assert isinstance(policy_from_name("reward"), RewardPolicy)
    assert isinstance(policy_from_name("static"), StaticPolicy)
    with pytest.raises(ValueError, match="name: must be one of"):
        policy_from_name("greedy")


def test_game_config_selects_the_policy():
    """The same game under the faithful and the reward policy: each deploys by
    its own rule (the reward policy's detail is the channel's reward (3.1))."""
    sensors = (Sensor((1.0, 5.0), 0.6), Sensor((3.0, 5.0), 0.6), _mobile((6.0, 8.0), v=1.0))
    sc = Scenario(Workspace(L), sensors, (Target((0.0, 5.2), 0.0, 0.3),), k=3)
    for name, word in (("faithful", "goal ("), ("reward", "reward ")):
        res = simulate(sc, GameConfig(dt=0.1, t_max=15.0, policy=name))
        assert res.summary.policy == name
        (deploy,) = res.events_of("deploy")
        assert deploy.sensor == 2 and deploy.detail.startswith(word)
    faithful = simulate(sc, GameConfig(dt=0.1, t_max=15.0, policy="faithful"))
    faithful = faithful.events_of("deploy")[0]
    assert faithful.position == pytest.approx((5.25, 5.25))


def test_simulate_takes_a_policy_by_name():
    # as GameConfig.policy does (a new-user review: simulate(sc, policy="reward") failed)
    from conftest import ROOT

    from mpsensor.io import load_scenario

    sc = load_scenario(ROOT / "problems" / "scenario2.toml")
    config = GameConfig.from_scenario(sc, t_max=12.0)
    by_name = simulate(sc, config, policy="reward")
    by_object = simulate(sc, config, policy=RewardPolicy())
    assert by_name.summary.policy == by_object.summary.policy == "reward"
    assert by_name.events == by_object.events
    rule = "policy: must be one of 'faithful', 'reward', 'static' (did you mean 'reward'?), "
    with pytest.raises(ValueError, match=re.escape(rule)):
        simulate(sc, config, policy="rewrd")
    with pytest.raises(ValueError, match="policy: must implement the Policy protocol or be"):
        simulate(sc, config, policy=3)
