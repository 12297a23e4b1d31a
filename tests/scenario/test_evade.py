"""The reactive evader's rule (motion ``"evade"``, issue 22): its parameters, its
geometry (closed-form flee directions, ties), its timing and its files.

References are hand computations: unit vectors of simple configurations and
their ``atan2``."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
from conftest import PROBLEMS  # noqa: E402

from mpsensor.errors import ScenarioError
from mpsensor.io import dumps_scenario, load_scenario, parse_scenario
from mpsensor.scenario import EvadeParams, Target, TargetMotion
from mpsensor.scenario.evade import Course, Evade, EvaderView, flee_heading
from mpsensor.scenario.motion import Straight

L = 10.0


def _view(t, pos, heading, pursuers, last=0.0, speed=0.5):
    p = np.asarray(pursuers, dtype=float).reshape(-1, 2)
    return EvaderView(t, np.asarray(pos, dtype=float), heading, speed, last, p)


# -- the geometry ------------------------------------------------------------


def test_flee_heading_closed_forms():
    # pursuer due -x: away is +x; nearest wall the bottom (y = 2): exit -y
    assert flee_heading((5.0, 2.0), [(3.0, 2.0)], L, 0.0) == pytest.approx(0.0)
    assert flee_heading((5.0, 2.0), [(3.0, 2.0)], L, 0.5) == pytest.approx(-math.pi / 4)
    assert flee_heading((5.0, 2.0), [(3.0, 2.0)], L, 1.0) == pytest.approx(-math.pi / 2)
    # bias 0.25: the heading of 0.75 (1, 0) + 0.25 (0, -1)
    assert flee_heading((5.0, 2.0), [(3.0, 2.0)], L, 0.25) == pytest.approx(math.atan2(-1, 3))
    # a 3-4-5 triangle: away = (-0.6, 0.8)
    assert flee_heading((3.5, 5.0), [(5.0, 3.0)], L, 0.0) == pytest.approx(math.atan2(0.8, -0.6))


def test_several_pursuers_push_by_inverse_distance():
    # from (5, 2): (3, 2) pushes (1, 0) / 2, (5, 4) pushes (0, -1) / 2: a = (1, -1) / sqrt 2;
    # the nearest wall (bottom, -y) is not towards them: blend 0.5 a + 0.5 (0, -1)
    a = np.array([1.0, -1.0]) / math.sqrt(2)
    want = 0.5 * a + 0.5 * np.array([0.0, -1.0])
    got = flee_heading((5.0, 2.0), [(3.0, 2.0), (5.0, 4.0)], L, 0.5)
    assert got == pytest.approx(math.atan2(want[1], want[0]))
    assert flee_heading((5.0, 2.0), [(3.0, 2.0), (5.0, 4.0)], L, 0.0) == pytest.approx(-math.pi / 4)
    # a nearer pursuer pushes harder: (4, 5) at 1 m and (5, 7) at 2 m from (5, 5)
    push = np.array([1.0, 0.0]) / 1.0 + np.array([0.0, -1.0]) / 2.0
    got = flee_heading((5.0, 5.0), [(4.0, 5.0), (5.0, 7.0)], L, 0.0)
    assert got == pytest.approx(math.atan2(push[1], push[0]))


def test_the_exit_is_not_preferred_when_it_lies_towards_the_pursuer():
    # evader (5, 1), pursuer (5, 0.5) between it and the bottom wall: straight away (+y)
    assert flee_heading((5.0, 1.0), [(5.0, 0.5)], L, 0.9) == pytest.approx(math.pi / 2)
    # exactly opposite at bias 0.5 would cancel: flees away too
    assert flee_heading((5.0, 1.0), [(5.0, 0.5)], L, 0.5) == pytest.approx(math.pi / 2)


def test_ties_break_by_tolerance_then_index():
    # pursuers at equal distance on either side: the first (sensor order) is fled
    assert flee_heading((5.0, 5.0), [(4.0, 5.0), (6.0, 5.0)], L, 0.0) == pytest.approx(0.0)
    assert flee_heading((5.0, 5.0), [(6.0, 5.0), (4.0, 5.0)], L, 0.0) == pytest.approx(math.pi)
    # the second nearer by 1e-12 m only: still a tie, the first wins
    assert flee_heading((5.0, 5.0), [(4.0, 5.0), (6.0 - 1e-12, 5.0)], L, 0.0) == pytest.approx(0)
    # a real difference decides
    assert flee_heading((5.0, 5.0), [(4.0, 5.0), (5.9, 5.0)], L, 0.0) == pytest.approx(math.pi)
    # walls at equal distance (the centre): the first of left, bottom, right, top
    # (pursuer below-right: away = (-1, 1)/sqrt2, exit left (-1, 0))
    h = flee_heading((5.0, 5.0), [(6.0, 4.0)], L, 0.5)
    want = 0.5 * np.array([-1.0, 1.0]) / math.sqrt(2) + 0.5 * np.array([-1.0, 0.0])
    assert h == pytest.approx(math.atan2(want[1], want[0]))


def test_no_pursuer_or_one_on_the_evader_gives_no_heading():
    assert flee_heading((5.0, 5.0), np.zeros((0, 2)), L, 0.5) is None
    assert flee_heading((5.0, 5.0), [(5.0, 5.0)], L, 0.5) is None


def test_sees_is_the_closed_disk_of_the_radius():
    m = Evade((0.0, 5.0), 0.0, 0.5, 0.0, EvadeParams(radius=2.0))
    seen = m.sees((3.0, 5.0), [(5.0, 5.0), (5.1, 5.0), (3.0, 3.0), (1.0, 5.0)])
    assert seen.tolist() == [True, False, True, True]


# -- the decision --------------------------------------------------------------


def test_before_it_sees_a_pursuer_it_is_the_straight_line():
    m = Evade((0.0, 5.0), 0.3, 0.5, 1.0, EvadeParams())
    s = Straight((0.0, 5.0), 0.3, 0.5, 1.0)
    t = np.linspace(1.0, 20.0, 39)
    np.testing.assert_array_equal(m.position(t), s.position(t))
    assert m.exit_time(L) == s.exit_time(L) and m.course_changes(0, 20, L).size == 0
    assert m.decide(_view(3.0, m.position(3.0), 0.3, []), L) is None


def test_decide_turns_away_at_flee_speed_after_the_reaction_time():
    p = EvadeParams(radius=2.0, exit_bias=0.0, flee_speed=0.7, reaction_time=0.5)
    m = Evade((0.0, 5.0), 0.0, 0.5, 0.0, p)
    c = m.decide(_view(2.0, (1.0, 5.0), 0.0, [(2.0, 5.0)]), L)
    assert c == Course(math.pi, 0.7)
    # a change 0.4 s ago: too early; 0.5 s ago: allowed
    assert m.decide(_view(2.0, (1.0, 5.0), 0.0, [(2.0, 5.0)], last=1.6), L) is None
    assert m.decide(_view(2.0, (1.0, 5.0), 0.0, [(2.0, 5.0)], last=1.5), L) is not None
    # already fleeing at flee speed along the right heading: no change
    assert m.decide(_view(2.0, (1.0, 5.0), math.pi, [(2.0, 5.0)], speed=0.7), L) is None
    # a turn below min_turn (0.02 rad) is not made, unless the speed changes
    near = m.decide(_view(2.0, (1.0, 5.0), math.pi - 0.01, [(2.0, 5.0)], speed=0.7), L)
    assert near is None
    c = m.decide(_view(2.0, (1.0, 5.0), math.pi - 0.01, [(2.0, 5.0)], speed=0.5), L)
    assert c == Course(pytest.approx(math.pi), 0.7)
    # no flee_speed: its own speed
    own = Evade((0.0, 5.0), 0.0, 0.5, 0.0, EvadeParams(exit_bias=0.0))
    assert own.decide(_view(2.0, (1.0, 5.0), 0.0, [(2.0, 5.0)]), L).speed == 0.5


def test_a_finite_turn_rate_bounds_the_turn_by_the_time_since_the_last_change():
    p = EvadeParams(radius=2.0, exit_bias=0.0, max_turn_rate=0.5, reaction_time=0.0)
    m = Evade((0.0, 5.0), 0.0, 0.5, 0.0, p)
    # wants pi (pursuer ahead); 1 s since the last change: 0.5 rad at most, either side
    c = m.decide(_view(3.0, (1.0, 5.0), 0.0, [(1.5, 5.0)], last=2.0), L)
    assert abs(c.heading) == pytest.approx(0.5)
    # wants +pi/2 (pursuer below): turns left by 0.5 rad
    c = m.decide(_view(3.0, (1.0, 5.0), 0.0, [(1.0, 4.0)], last=2.0), L)
    assert c.heading == pytest.approx(0.5)
    c = m.decide(_view(10.0, (1.0, 5.0), 0.0, [(1.0, 4.0)], last=2.0), L)
    assert c.heading == pytest.approx(math.pi / 2)  # 4 rad allowed: the whole turn


# -- parameters and files --------------------------------------------------------


@pytest.mark.parametrize(
    ("kw", "path", "rule"),
    [
        ({"radius": 0.0}, "radius", "must be > 0, got 0.0"),
        ({"radius": math.nan}, "radius", "must be finite, got nan"),
        ({"exit_bias": 1.5}, "exit_bias", "must be <= 1, got 1.5"),
        ({"exit_bias": -0.1}, "exit_bias", "must be >= 0"),
        ({"flee_speed": 0.0}, "flee_speed", "must be > 0"),
        ({"reaction_time": -1}, "reaction_time", "must be >= 0"),
        ({"max_turn_rate": -1.0}, "max_turn_rate", "must be > 0"),
        ({"max_turn_rate": math.nan}, "max_turn_rate", "must be a number > 0 or inf, got nan"),
        ({"min_turn": 4.0}, "min_turn", "must be <= 3.14159"),
        ({"radius": "a"}, "radius", "must be a number"),
    ],
)
def test_bad_parameters_are_clear_errors(kw, path, rule):
    with pytest.raises(ScenarioError) as info:
        EvadeParams(**kw)
    assert [p.path for p in info.value.problems] == [path]
    assert f"{path}: {rule}" in str(info.value)  # the grammar: name: rule, got value


_HEAD = """
schema_version = 1
k = 2
[workspace]
side = 10.0
[[sensors]]
position = [5.0, 5.0]
radius = 1.0
v_max = 1.0
omega_max = 2.0
"""


def _loads(targets: str):
    return parse_scenario(tomllib.loads(_HEAD + targets))


def _target(extra: str) -> str:
    return f"[[targets]]\nentry_point = [0.0, 5.0]\nheading = 0.0\nspeed = 0.5\n{extra}\n"


def test_a_scenario_file_with_evaders_round_trips():
    sc = _loads(
        _target(
            'motion = "evade"\nevade = { radius = 1.5, exit_bias = 0.25, flee_speed = 0.8, '
            "reaction_time = 1.0, max_turn_rate = 2.0 }"
        )
        + _target('motion = "evade"')
    )
    a, b = sc.targets
    assert a.motion is TargetMotion.EVADE and isinstance(a.trajectory, Evade)
    assert a.motion_params == EvadeParams(
        radius=1.5, exit_bias=0.25, flee_speed=0.8, reaction_time=1.0, max_turn_rate=2.0
    )
    assert b.motion_params == EvadeParams()
    text = dumps_scenario(sc)
    assert text.count("evade = {") == 1  # defaults are not written
    assert parse_scenario(tomllib.loads(text)) == sc


def test_the_problem_file_round_trips():
    sc = load_scenario(PROBLEMS / "evade.toml")
    assert all(t.motion is TargetMotion.EVADE for t in sc.targets)
    assert parse_scenario(tomllib.loads(dumps_scenario(sc))) == sc


@pytest.mark.parametrize(
    ("extra", "path", "rule"),
    [
        ('motion = "evade"\nevade = { radius = -1 }', "targets[0].evade.radius", "must be > 0"),
        (
            'motion = "evade"\nevade = { flee_speed = 1.0 }',
            "targets[0].evade.flee_speed",
            "must be < the fastest sensor's v_max (1.0)",
        ),
        (
            'motion = "evade"\nevade = { sight = 2 }',
            "targets[0].evade.sight",
            "unknown key (allowed: radius, exit_bias",
        ),
        (
            "evade = { radius = 1 }",
            "targets[0].evade",
            'is the parameter table of motion = "evade", not of "cross"',
        ),
    ],
)
def test_bad_tables_are_reported_with_their_paths(extra, path, rule):
    with pytest.raises(ScenarioError) as info:
        _loads(_target(extra))
    assert [p.path for p in info.value.problems] == [path]
    assert info.value.problems[0].rule.startswith(rule)


def test_a_target_record_takes_the_parameters():
    t = Target((0.0, 5.0), 0.0, 0.5, motion="evade", motion_params=EvadeParams(radius=3.0))
    assert t.trajectory.params.radius == 3.0
