"""The run-time seam of reactive targets: :class:`~mpsensor.scenario.steered.Steered`
and :func:`~mpsensor.sim.steering.steer_target` (issue 22).

References are closed forms: straight legs ``p + (t - t_k) v`` and the entry
time of a line into a circle (the smaller root of a quadratic)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpsensor.errors import InvalidArgumentError
from mpsensor.scenario import GameConfig, Scenario, Sensor, Target, Workspace
from mpsensor.scenario.motion import Reflect, Straight
from mpsensor.scenario.steered import Steered
from mpsensor.sim.steering import steer_target
from mpsensor.sim.stepping import GameRun

L = 10.0


def _entry_time(p, v, t0, centre, r):
    w = np.asarray(p) - centre
    a, b, c = v @ v, 2 * w @ v, w @ w - r * r
    disc = b * b - 4 * a * c
    if disc < 0:
        return None
    s = (-b - math.sqrt(disc)) / (2 * a)
    return t0 + s if s >= 0 else None


def test_steered_is_its_base_until_the_first_steer():
    base = Reflect((1.0, 2.0), 0.3, 1.5, 0.5)
    m = Steered(base)
    t = np.linspace(0.5, 30.0, 77)
    np.testing.assert_array_equal(m.position(t, L), base.position(t, L))
    np.testing.assert_array_equal(m.course_changes(0.0, 30.0, L), base.course_changes(0.0, 30.0, L))
    assert m.exit_time(L) == base.exit_time(L) == math.inf


def test_legs_after_steers_are_straight_lines_and_their_times_are_the_changes():
    base = Reflect((1.0, 2.0), 0.3, 1.5, 0.0)
    m = Steered(base)
    p4 = base.position(4.0, L)
    m.steer(4.0, math.pi / 2, 0.5, L)
    m.steer(6.0, math.pi, 1.0, L)
    p6 = p4 + 2.0 * np.array([0.0, 0.5])
    np.testing.assert_allclose(m.position(5.0, L), p4 + [0.0, 0.5], atol=1e-12)
    np.testing.assert_allclose(m.position([6.0, 7.5], L), [p6, p6 + [-1.5, 0.0]], atol=1e-12)
    # the base's bounces before the first steer, then the steer times
    before = base.course_changes(0.0, 4.0, L)
    before = before[before < 4.0]
    np.testing.assert_allclose(m.course_changes(0.0, 9.0, L), [*before, 4.0, 6.0])
    np.testing.assert_allclose(m.course_changes(4.0, 9.0, L), [6.0])  # (t_a, t_b]
    assert m.velocity(6.0, L) == pytest.approx([-1.0, 0.0])
    assert m.velocity(5.9, L) == pytest.approx([0.0, 0.5])
    # no walls after a steer: it leaves S where the last leg does
    assert m.exit_time(L) == pytest.approx(6.0 + p6[0] / 1.0)


def test_a_steer_at_the_last_time_replaces_it_and_time_only_moves_on():
    m = Steered(Straight((0.0, 5.0), 0.0, 1.0, 0.0))
    m.steer(2.0, 0.5, 1.0)
    m.steer(2.0, math.pi / 2, 1.0)
    assert m.times == [2.0] and m.position(3.0).tolist() == pytest.approx([2.0, 6.0])
    with pytest.raises(InvalidArgumentError, match="t: must be >= the last steer time 2.0, got 1"):
        m.steer(1.0, 0.0, 1.0)
    with pytest.raises(InvalidArgumentError, match="speed: must be > 0, got 0"):
        m.steer(3.0, 0.0, 0.0)
    with pytest.raises(InvalidArgumentError, match="heading: must be finite, got nan"):
        m.steer(3.0, math.nan, 1.0)


def _game():
    sensors = (Sensor((5.0, 8.0), 1.0), Sensor((1.0, 1.0), 0.5, v_max=2.0, omega_max=2.0))
    target = Target((0.0, 5.0), 0.0, 1.0, t0=0.0)
    sc = Scenario(Workspace(L), sensors, (target,), k=2)
    return GameRun(sc, GameConfig(dt=0.5, t_max=30.0, policy="static"))


def test_a_steered_target_is_detected_at_the_closed_form_entry_of_its_new_leg():
    run = _game()
    for _ in range(6):  # to t = 3 s
        run.step()
    g = run.state
    assert g.time == pytest.approx(3.0)
    p3 = g.target_position(0)
    assert p3 == pytest.approx([3.0, 5.0])
    assert steer_target(g, 0, math.atan2(3.0, 2.0), 1.0)  # towards sensor 0 at (5, 8)
    while not run.done:
        run.step()
    res = run.result()
    v = np.array([2.0, 3.0]) / math.sqrt(13.0)
    expect = _entry_time(p3, v, 3.0, np.array([5.0, 8.0]), 1.0)
    (det,) = [e for e in res.events_of("detect") if e.sensor == 0]
    assert det.time == pytest.approx(expect, abs=1e-9)
    # it leaves S through the top wall, where the new leg does
    (esc,) = res.events_of("escape")
    assert esc.time == pytest.approx(3.0 + (L - 5.0) / v[1], abs=1e-9)
    assert esc.position == pytest.approx(p3 + (L - 5.0) / v[1] * v, abs=1e-9)


def test_the_unsteered_game_is_the_scenario_motion_and_bad_steers_fail():
    run = _game()
    while not run.done:
        run.step()
    (esc,) = run.result().events_of("escape")
    assert esc.time == pytest.approx(10.0) and esc.position == pytest.approx([10.0, 5.0])
    g = _game().state
    with pytest.raises(InvalidArgumentError, match=r"target: must be an int in \[0, 0\], got 1"):
        steer_target(g, 1, 0.0, 1.0)
    with pytest.raises(InvalidArgumentError, match="speed: must be > 0, got -1"):
        steer_target(g, 0, 0.0, -1.0)
    with pytest.raises(InvalidArgumentError, match="heading: must be a finite number, got inf"):
        steer_target(g, 0, math.inf, 1.0)


def test_a_target_not_in_the_game_is_not_steered():
    sensors = (Sensor((5.0, 8.0), 1.0), Sensor((1.0, 1.0), 0.5, v_max=2.0, omega_max=2.0))
    sc = Scenario(Workspace(L), sensors, (Target((0.0, 5.0), 0.0, 1.0, t0=5.0),), k=1)
    run = GameRun(sc, GameConfig(dt=0.5, t_max=30.0, policy="static"))
    assert not steer_target(run.state, 0, 1.0, 1.0)  # enters at t = 5 s
    assert not isinstance(run.state.targets[0].motion, Steered)


def test_a_target_steered_out_on_the_boundary_leaves_at_once():
    run = _game()
    for _ in range(2):
        run.step()  # t = 1: at (1, 5)
    assert steer_target(run.state, 0, math.pi, 1.0)  # back out through x = 0 at t = 2
    while not run.done:
        run.step()
    (esc,) = run.result().events_of("escape")
    assert esc.time == pytest.approx(2.0) and esc.position == pytest.approx([0.0, 5.0])
