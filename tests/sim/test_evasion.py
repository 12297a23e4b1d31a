"""Reactive evaders in the game (:mod:`mpsensor.sim.evasion`, issue 22): they turn
only when a mobile sensor is within their radius, at step boundaries, and the
engine plays the new legs with exact event times.

References are closed forms: a 3-4-5 triangle for the flee direction, straight
legs ``p + (t - t_k) v``, the entry time of a line into a circle (the smaller
root of a quadratic) and the exit time through a wall."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from conftest import PROBLEMS  # noqa: E402

from mpsensor.io import load_scenario
from mpsensor.scenario import EvadeParams, GameConfig, Scenario, Sensor, Target, Workspace
from mpsensor.scenario.steered import Steered
from mpsensor.sim.evasion import Evasion
from mpsensor.sim.outcomes import GameEnd
from mpsensor.sim.stepping import GameRun

L = 10.0
_PURSUER = np.array([5.0, 3.0])  # mobile (v_max > 0): the evader flees it
_STATIC = np.array([2.0, 6.4])  # v_max = 0: no pursuer, but it detects


def _entry_time(p, v, t0, centre, r):
    w = np.asarray(p) - centre
    a, b, c = v @ v, 2 * w @ v, w @ w - r * r
    disc = b * b - 4 * a * c
    s = (-b - math.sqrt(disc)) / (2 * a)
    return t0 + s


def _run(motion="evade", policy="static"):
    sensors = (
        Sensor(tuple(_PURSUER), 1.0, v_max=1.0, omega_max=2.0),
        Sensor(tuple(_STATIC), 0.5),
    )
    params = EvadeParams(radius=2.6, exit_bias=0.0, flee_speed=0.8) if motion == "evade" else None
    target = Target((0.0, 5.0), 0.0, 0.5, motion=motion, motion_params=params)
    sc = Scenario(Workspace(L), sensors, (target,), k=2)
    return GameRun(sc, GameConfig(dt=0.5, t_max=30.0, policy=policy))


def test_the_evader_turns_once_when_the_pursuer_comes_within_its_radius():
    run = _run()
    assert run.evasion is not None and run.evasion.mobile.tolist() == [0]
    res = run.run()
    m = run.state.targets[0].motion
    # distance to (5, 3) from (x, 5): <= 2.6 first at the step boundary t = 7 (x = 3.5,
    # distance 2.5; at t = 6.5 it is 2.66); after the turn it is never within 2.6 again
    assert isinstance(m, Steered) and m.times == [7.0] and run.evasion.changes == 1
    v = np.array([-0.6, 0.8]) * 0.8  # away from the pursuer: the 3-4-5 triangle, flee speed
    np.testing.assert_allclose(m.velocities[0], v, atol=1e-12)
    np.testing.assert_allclose(m.points[0], [3.5, 5.0], atol=1e-12)
    # the turn is logged as a course change (a bounce) where it happened
    (turn,) = res.events_of("bounce")
    assert turn.time == 7.0 and turn.position == pytest.approx([3.5, 5.0])
    assert turn.detail == "evasive turn" and res.summary.outcomes[0].track_restarts == 1
    # the static sensor detects it at the closed-form entry of the new leg
    (det,) = [e for e in res.events_of("detect") if e.sensor == 1]
    assert det.time == pytest.approx(_entry_time([3.5, 5.0], v, 7.0, _STATIC, 0.5), abs=1e-9)
    # it leaves S through the left wall (x = 0) where the new leg does
    (esc,) = res.events_of("escape")
    assert esc.time == pytest.approx(7.0 + 3.5 / 0.48, abs=1e-9)
    assert esc.position == pytest.approx([0.0, 5.0 + 0.64 * 3.5 / 0.48], abs=1e-9)
    # speeds: its own before, the flee speed after, both below the pursuer's v_max
    assert np.hypot(*m.velocity(3.0, L)) == pytest.approx(0.5)
    assert np.hypot(*m.velocity(8.0, L)) == pytest.approx(0.8) and 0.8 < 1.0


def test_without_a_pursuer_in_sight_it_is_the_straight_target():
    far = _run()
    straight = _run(motion="cross")
    assert straight.evasion is None  # no evader: nothing is called
    sc = dataclasses.replace(
        far.scenario,
        targets=(dataclasses.replace(far.scenario.targets[0], start=None, entry_point=(0.0, 9.5)),),
    )
    run = GameRun(sc, far.config)
    res = run.run()
    assert run.evasion.changes == 0 and not isinstance(run.state.targets[0].motion, Steered)
    (esc,) = res.events_of("escape")
    assert esc.time == pytest.approx(20.0) and esc.position == pytest.approx([10.0, 9.5])


def test_the_evader_sees_the_truth_not_the_network():
    run = _run()
    for _ in range(14):  # to t = 7
        run.step()
    g = run.state
    view = run.evasion.view(g, 0)
    assert view.time == 7.0 and view.position == pytest.approx([3.5, 5.0])
    np.testing.assert_array_equal(view.pursuers, [g.pose(0)[:2]])  # the true pose
    assert view.heading == 0.0 and view.speed == pytest.approx(0.5) and view.last_change == 0.0


def test_a_game_against_the_problem_files_evaders_ends_cleanly():
    sc = load_scenario(PROBLEMS / "evade.toml")
    run = GameRun(sc, GameConfig.from_scenario(sc))
    res = run.run()
    assert run.done and run.end_reason in (GameEnd.CAPTURED, GameEnd.CLEARED)
    assert run.evasion.changes >= 2
    fastest = max(s.v_max for s in sc.sensors)
    for j, tg in enumerate(run.state.targets):
        assert isinstance(tg.motion, Steered)  # both saw a sensor and turned
        p = sc.targets[j].motion_params
        for t_k, v in zip(tg.motion.times, tg.motion.velocities, strict=True):
            assert np.hypot(*v) == pytest.approx(p.flee_speed) and p.flee_speed < fastest
            # a change only with a mobile sensor within the radius at that time
            pos = tg.motion.position(t_k, sc.side)
            k = int(round(t_k / run.config.dt))  # the recorded step end at t_k
            assert res.times[k] == pytest.approx(t_k)
            mobile = [i for i, s in enumerate(sc.sensors) if s.v_max > 0]
            dist = np.hypot(*(res.sensor_states[k][mobile, :2] - pos).T)
            assert dist.min() <= p.radius + 1e-9
        gaps = np.diff(tg.motion.times)
        assert np.all(gaps >= p.reaction_time - 1e-9)
    # the figures draw the recorded positions: they follow the bent tracks
    for k, t in enumerate(res.times):
        for j, tg in enumerate(run.state.targets):
            if not np.isnan(res.target_positions[k, j, 0]):
                np.testing.assert_allclose(
                    res.target_positions[k, j], tg.motion.position(t, sc.side), atol=1e-9
                )
    assert isinstance(Evasion.of(run.state), Evasion)


def test_with_the_ground_truth_oracle_the_turn_restarts_the_track():
    sc = load_scenario(PROBLEMS / "evade.toml")
    run = GameRun(sc, GameConfig.from_scenario(sc, association="truth"))
    res = run.run()
    turns = res.events_of("bounce")
    assert len(turns) == run.evasion.changes >= 2
    assert all(e.detail == "evasive turn; track restarted (ground truth)" for e in turns)
    assert run.done
