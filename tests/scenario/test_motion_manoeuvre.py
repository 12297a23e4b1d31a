"""The random-manoeuvre motion (``motion = "manoeuvre"``) and motion parameters
on the seam (``Target.motion_params``, the scenario file's table named after
the model).

References: counts and moments of the Poisson / normal laws (tolerances of
4 standard deviations of the estimate), the path rebuilt from the public
``course_changes`` and ``velocity`` alone (the sum of leg displacements),
``Straight`` for a path without turns, and brute-force sampling of the path
for its exit from S.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib

import numpy as np
import pytest
from conftest import PROBLEMS

from mpsensor.errors import InvalidArgumentError, ScenarioError
from mpsensor.io import dumps_scenario, load_scenario, parse_scenario
from mpsensor.scenario import GameConfig, Scenario, Sensor, Target, TargetMotion, Workspace
from mpsensor.scenario.manoeuvre import Manoeuvre, ManoeuvreParams, poisson_at_least
from mpsensor.scenario.motion import Straight
from mpsensor.sim import simulate

L = 10.0


def _m(seed=0, origin=(0.0, 5.0), heading=0.0, speed=1.0, t0=0.0, **kw):
    return Manoeuvre(origin, heading, speed, t0, ManoeuvreParams(seed=seed, **kw))


def _headings(m, t_end, side=None):
    """Leg start times (first at t0) and the heading of each leg (unwrapped)."""
    starts = np.concatenate([[m.t0], m.course_changes(m.t0, t_end, side)])
    v = np.array([m.velocity(t, side) for t in starts])
    return starts, np.unwrap(np.arctan2(v[:, 1], v[:, 0])), np.hypot(v[:, 0], v[:, 1])


# -- the laws ---------------------------------------------------------------


def test_turns_start_at_poisson_times_of_the_rate():
    rate, horizon, seeds = 0.3, 100.0, range(300)
    counts = np.array([_m(s, rate=rate).turns(0.0, horizon).times.size for s in seeds])
    expected = rate * horizon * len(counts)
    assert abs(counts.sum() - expected) <= 4 * math.sqrt(expected)
    # Poisson: the variance of the count equals its mean (sd of the sample variance
    # of n Poisson(mu) counts ~ sqrt(2 mu^2 / n) for mu = 30)
    mu = rate * horizon
    assert abs(counts.var(ddof=1) - mu) <= 4 * math.sqrt(2 * mu**2 / len(counts))
    gaps = np.concatenate([np.diff(_m(s, rate=rate).turns(0.0, 50.0).times) for s in range(40)])
    assert abs(gaps.mean() - 1 / rate) <= 4 * (1 / rate) / math.sqrt(gaps.size)


def test_turn_angles_are_normal_with_the_stated_sd_and_realised_exactly():
    sd = 0.7
    angles = np.concatenate(
        [_m(s, rate=0.5, turn_sd=sd).turns(0.0, 40.0).angles for s in range(100)]
    )
    n = angles.size
    assert n > 1500
    assert abs(angles.mean()) <= 4 * sd / math.sqrt(n)
    assert abs(angles.std(ddof=1) - sd) <= 4 * sd / math.sqrt(2 * n)
    m = _m(3, rate=0.5, turn_sd=sd)  # instantaneous turns: the heading jumps by the angle
    turns = m.turns(0.0, 40.0)
    _, h, _ = _headings(m, 40.0)
    np.testing.assert_allclose(np.diff(h), turns.angles, atol=1e-12)


def test_the_turn_rate_is_bounded_and_every_turn_is_completed_or_cut():
    w, step = 0.5, 0.2
    kinds = []
    for seed in range(20):
        m = _m(seed, rate=0.2, turn_sd=1.0, max_turn_rate=w, arc_step=step)
        starts, h, _ = _headings(m, 60.0)
        assert np.all(np.abs(np.diff(h)) <= w * step + 1e-12)
        grid = np.linspace(0.0, 60.0, 601)
        k = np.searchsorted(starts, grid, side="right") - 1
        hg = h[k]
        for lag in (1, 5, 20):  # over any dt: at most w (dt + arc_step)
            dt = grid[lag] - grid[0]
            assert np.all(np.abs(hg[lag:] - hg[:-lag]) <= w * (dt + step) + 1e-9)
        turns = m.turns(0.0, 60.0)
        ends = np.append(turns.times[1:], 60.0)
        done = ends - turns.times > np.abs(turns.angles) / w + 1e-9  # completed turns
        for q in range(1, len(done)):
            if done[q] and done[q - 1]:  # from one final heading to the next: the angle
                i, j = np.searchsorted(starts, [turns.times[q], ends[q]], side="left")
                assert h[j - 1] - h[i - 1] == pytest.approx(turns.angles[q], abs=1e-9)
        kinds += [done.sum(), (~done).sum()]
    assert kinds[0::2] and sum(kinds[0::2]) > 50 and sum(kinds[1::2]) > 5  # both kinds seen


@pytest.mark.parametrize("w", [5e-324, 1e-310, 1e-300])
def test_a_turn_too_slow_to_count_its_legs_is_a_near_straight_path(w):
    """|D| / (max_turn_rate arc_step) overflows or divides by zero (a numeric
    sweep of session 39: ZeroDivisionError, OverflowError): the turn outlasts
    the game, flown as legs of arc_step on a course that does not turn."""
    m = _m(3, rate=1.0, turn_sd=1.0, max_turn_rate=w, arc_step=0.25)
    starts, h, v = _headings(m, 5.0)
    assert len(starts) > 10 and np.all(np.isfinite(h)) and np.allclose(v, 1.0)
    assert np.all(np.diff(starts) <= 0.25 + 1e-12)  # legs of at most arc_step
    assert np.all(np.abs(h - h[0]) <= 1e-15)  # not turned (heading 0 at t0)
    assert np.all(np.isfinite(m.position(5.0)))


def test_legs_too_short_to_advance_time_are_refused_not_a_hang():
    """arc_step = 1e-300 s: legs of no duration at t > 0 never end (it hung);
    now the legs' cap or the arc_step rule refuses it in one line."""
    m = _m(0, rate=1.0, turn_sd=1.0, max_turn_rate=1.0, arc_step=1e-300)
    with pytest.raises(InvalidArgumentError, match="arc_step|legs"):
        m.position(5.0)


def test_speeds_stay_in_their_range_and_are_redrawn():
    lo, hi = 0.2, 0.35
    speeds = []
    for seed in range(30):
        m = _m(seed, speed=0.3, rate=0.3, speed_min=lo, speed_max=hi, max_turn_rate=2.0)
        _, _, v = _headings(m, 50.0)
        speeds.append(v[1:])
    v = np.concatenate(speeds)
    assert np.all((v >= lo - 1e-12) & (v <= hi + 1e-12))
    assert np.unique(v.round(12)).size > 100
    assert abs(v.mean() - (lo + hi) / 2) < 0.01
    constant = _headings(_m(1, speed=0.3, rate=0.3), 50.0)[2]
    np.testing.assert_allclose(constant, 0.3, rtol=1e-12)


# -- the path ---------------------------------------------------------------


@pytest.mark.parametrize("w", [math.inf, 0.8])
def test_the_path_is_the_sum_of_its_straight_legs_and_continuous(w):
    m = _m(5, origin=(1.0, 2.0), heading=0.4, speed=0.7, t0=2.0, rate=0.4, max_turn_rate=w)
    changes = m.course_changes(0.0, 40.0)
    assert changes.size > 10 and np.all(np.diff(changes) > 0) and changes[0] > 2.0
    starts = np.concatenate([[2.0], changes])
    vel = np.array([m.velocity(t) for t in starts])
    corners = np.array([1.0, 2.0]) + np.vstack(
        [[0.0, 0.0], np.cumsum(np.diff(starts)[:, None] * vel[:-1], axis=0)]
    )
    np.testing.assert_allclose(m.position(starts), corners, atol=1e-9)
    eps = 1e-7  # from the left: the end of the leg before each change
    left = m.position(changes - eps) + eps * np.array([m.velocity(t - eps) for t in changes])
    np.testing.assert_allclose(left, m.position(changes), atol=1e-9)
    t = np.linspace(2.0, 40.0, 77).reshape(7, 11)  # vectorised, any shape
    assert m.position(t).shape == (7, 11, 2)
    np.testing.assert_allclose(m.position(t)[3, 4], m.position(t[3, 4]), atol=0)
    assert m.position(0.0) == pytest.approx(
        [1.0 - 2 * 0.7 * math.cos(0.4), 2.0 - 1.4 * math.sin(0.4)]
    )


def test_course_changes_are_half_open_and_each_seen_once():
    m = _m(2, rate=0.5, max_turn_rate=1.0)
    whole = m.course_changes(0.0, 30.0)
    edges = np.concatenate([[0.0], np.sort(np.random.default_rng(0).uniform(0, 30, 40)), [30.0]])
    parts = [m.course_changes(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True)]
    np.testing.assert_array_equal(np.concatenate(parts), whole)
    c = whole[3]  # a window edge on a change: it belongs to the window it ends
    assert c in m.course_changes(c - 1.0, c) and c not in m.course_changes(c, c + 1.0)
    assert m.course_changes(5.0, 5.0).size == 0 and m.course_changes(6.0, 5.0).size == 0
    assert m.course_changes(-10.0, 0.0).size == 0  # none before t0


def test_a_path_is_a_function_of_its_seed_not_of_the_queries():
    a, b = _m(7, rate=0.5, max_turn_rate=1.0), _m(7, rate=0.5, max_turn_rate=1.0)
    for t in np.arange(0.5, 200.0, 0.5):  # b generated bit by bit, a at once
        b.position(t)
    np.testing.assert_array_equal(a.course_changes(0.0, 200.0), b.course_changes(0.0, 200.0))
    t = np.linspace(0, 200, 1001)
    np.testing.assert_array_equal(a.position(t), b.position(t))
    assert not np.array_equal(_m(8, rate=0.5).course_changes(0, 200), a.course_changes(0, 200))
    # the speed option does not change the turn times or angles (separate streams)
    c = _m(7, rate=0.5, speed_min=0.5, speed_max=1.5)
    np.testing.assert_array_equal(c.turns(0, 200).angles, a.turns(0, 200).angles)


def test_no_turns_is_the_straight_track():
    m = _m(1, origin=(0.0, 3.0), heading=0.3, speed=0.5, rate=0.0)
    s = Straight((0.0, 3.0), 0.3, 0.5, 0.0)
    t = np.linspace(0, 50, 11)
    np.testing.assert_allclose(m.position(t), s.position(t), atol=1e-12)
    assert m.exit_time(L) == pytest.approx(s.exit_time(L), abs=1e-12)
    assert m.course_changes(0.0, 1e3).size == 0


def test_the_exit_time_is_where_the_path_first_leaves_S():
    for seed in range(25):
        m = _m(seed, origin=(0.0, 5.0), heading=0.2, speed=1.0, rate=0.5, turn_sd=1.2)
        te = m.exit_time(L)
        assert 0.0 < te < math.inf
        q = m.position(te)
        assert min(q.min(), L - q.max()) == pytest.approx(0.0, abs=1e-9)  # on the boundary
        t = np.linspace(1e-6, te - 1e-6, 4001)
        p = m.position(t)
        assert np.all((p >= -1e-9) & (p <= L + 1e-9))  # inside before
        out = m.position(te + 1e-6)
        assert np.any((out < 0) | (out > L))  # outside just after


def test_min_changes_guarantees_turns_inside_S():
    mus, firsts = [], []
    for seed in range(300):
        m = _m(seed, origin=(0.0, 5.0), heading=0.0, speed=1.0, rate=0.05, min_changes=1)
        turns = m.turns(0.0, 10.0, L)  # the first window: (0, 10) s along y = 5
        assert turns.times.size >= 1
        first = turns.times[0]
        assert first < m.exit_time(L)
        p = m.position(first, L)
        assert 0.0 <= p[0] <= L and p[1] == 5.0
        mus.append(turns.times.size)
        firsts.append(first)
    mu = 0.05 * 10.0  # E[N | N >= 1] = mu / (1 - exp(-mu)), sd <= sqrt of it
    assert np.mean(mus) == pytest.approx(mu / (1 - math.exp(-mu)), abs=4 * 0.75 / math.sqrt(300))
    assert np.mean(firsts) < 10.0 and min(firsts) > 0.0
    assert _m(0, rate=0.0, min_changes=3).course_changes(0.0, 100.0, L).size == 3
    with pytest.raises(InvalidArgumentError, match="side: is required"):
        _m(0, min_changes=1).position(1.0)


def test_the_truncated_poisson_sampler():
    rng = np.random.default_rng(0)
    for mu, m in [(0.5, 2), (3.0, 1), (80.0, 3), (0.01, 1)]:
        draws = np.array([poisson_at_least(rng, mu, m) for _ in range(4000)])
        assert draws.min() >= m
        k = np.arange(m, m + 400)
        logp = k * math.log(mu) - mu - np.array([math.lgamma(x + 1) for x in k])
        p = np.exp(logp - logp.max())
        mean = float((k * p).sum() / p.sum())
        sd = math.sqrt(float(((k - mean) ** 2 * p).sum() / p.sum()))
        assert abs(draws.mean() - mean) <= 4 * sd / math.sqrt(draws.size) + 1e-12


# -- validation -------------------------------------------------------------

_BAD = [
    ("rate", -1.0, "must be >= 0"),
    ("rate", math.nan, "must be finite"),
    ("rate", math.inf, "must be finite"),
    ("rate", "fast", "must be a number"),
    ("rate", True, "must be a number"),
    ("turn_sd", -0.1, "must be >= 0"),
    ("turn_sd", math.nan, "must be finite"),
    ("turn_sd", math.inf, "must be finite"),
    ("turn_sd", "x", "must be a number"),
    ("max_turn_rate", 0.0, "must be > 0"),
    ("max_turn_rate", -1.0, "must be > 0"),
    ("max_turn_rate", math.nan, "must be a number > 0 or inf"),
    ("max_turn_rate", -math.inf, "must be a number > 0 or inf"),
    ("max_turn_rate", "inf", "must be a number > 0 or inf"),
    ("arc_step", 0.0, "must be > 0"),
    ("arc_step", math.inf, "must be finite"),
    ("arc_step", math.nan, "must be finite"),
    ("arc_step", None, "must be a number"),
    ("min_changes", -1, "must be >= 0"),
    ("min_changes", 1.5, "must be an integer"),
    ("min_changes", 1001, "must be <= 1000"),
    ("min_changes", math.inf, "must be an integer"),
    ("seed", -1, "must be >= 0"),
    ("seed", 2.0, "must be an integer"),
    ("seed", math.nan, "must be an integer"),
    ("seed", "1", "must be an integer"),
]


@pytest.mark.parametrize(("key", "value", "rule"), _BAD, ids=lambda x: repr(x))
def test_bad_parameters_are_named(key, value, rule):
    with pytest.raises(ScenarioError) as info:
        ManoeuvreParams(**{key: value})
    (p,) = info.value.problems
    assert p.path == key and p.rule.startswith(rule)


@pytest.mark.parametrize(
    ("kw", "path", "rule"),
    [
        ({"speed_min": 0.1}, "speed_min", "must be given with"),
        ({"speed_max": 0.1}, "speed_max", "must be given with"),
        ({"speed_min": 0.5, "speed_max": 0.4}, "speed_max", "must be >= speed_min"),
        ({"speed_min": -0.5, "speed_max": 0.4}, "speed_min", "must be > 0"),
        ({"speed_min": math.nan, "speed_max": 0.4}, "speed_min", "must be finite"),
        ({"speed_min": 0.1, "speed_max": math.inf}, "speed_max", "must be finite"),
        ({"speed_min": 0.1, "speed_max": "0.2"}, "speed_max", "must be a number"),
    ],
)
def test_bad_speed_ranges_are_named(kw, path, rule):
    with pytest.raises(ScenarioError) as info:
        ManoeuvreParams(**kw)
    assert [(p.path, p.rule.startswith(rule)) for p in info.value.problems] == [(path, True)]


def test_the_target_checks_its_motion_parameters():
    t = Target((0.0, 5.0), 0.0, 0.5, motion="manoeuvre")
    assert t.motion is TargetMotion.MANOEUVRE and t.motion_params == ManoeuvreParams()
    assert isinstance(t.trajectory, Manoeuvre) and t.trajectory.params == ManoeuvreParams()
    assert Target((0.0, 5.0), 0.0, 0.5).motion_params is None
    cases = [
        ({"motion_params": ManoeuvreParams()}, "motion_params", 'must be None (motion "cross"'),
        ({"motion": "reflect", "motion_params": ManoeuvreParams()}, "motion_params", "must be"),
        ({"motion": "manoeuvre", "motion_params": {"rate": 1}}, "motion_params", "must be a"),
        (
            {"motion": "manoeuvre", "motion_params": ManoeuvreParams(speed_min=0.6, speed_max=0.9)},
            "speed",
            "must be in [speed_min, speed_max] = [0.6, 0.9]",
        ),
    ]
    for kw, path, rule in cases:
        with pytest.raises(ScenarioError) as info:
            Target((0.0, 5.0), 0.0, 0.5, **kw)
        assert [p.path for p in info.value.problems] == [path]
        assert info.value.problems[0].rule.startswith(rule)
    with pytest.raises(InvalidArgumentError, match="params: must be None"):
        Straight((0, 0), 0.0, 1.0, 0.0, ManoeuvreParams())


# -- files and the game -----------------------------------------------------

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


def _target_toml(extra: str) -> str:
    return f"[[targets]]\nentry_point = [0.0, 5.0]\nheading = 0.0\nspeed = 0.5\n{extra}\n"


def test_a_scenario_file_carries_the_parameters_and_round_trips():
    sc = _loads(
        _target_toml(
            'motion = "manoeuvre"\nmanoeuvre = { rate = 0.2, max_turn_rate = 1.5, '
            "speed_min = 0.3, speed_max = 0.6, min_changes = 2, seed = 9 }"
        )
        + _target_toml('motion = "manoeuvre"')
        + _target_toml('motion = "manoeuvre"\nmanoeuvre = { max_turn_rate = inf }')
    )
    a, b, c = sc.targets
    assert a.motion_params == ManoeuvreParams(
        rate=0.2, max_turn_rate=1.5, speed_min=0.3, speed_max=0.6, min_changes=2, seed=9
    )
    assert b.motion_params == ManoeuvreParams() == c.motion_params
    text = dumps_scenario(sc)
    assert "manoeuvre = { rate = 0.2, max_turn_rate = 1.5, speed_min = 0.3" in text
    assert text.count("manoeuvre = {") == 1  # defaults are not written
    assert parse_scenario(tomllib.loads(text)) == sc
    again = parse_scenario(tomllib.loads(text))
    t = np.linspace(0, 20, 41)
    np.testing.assert_array_equal(again.targets[0].position(t, L), a.position(t, L))


def test_the_problem_file_round_trips(tmp_path):
    sc = load_scenario(PROBLEMS / "manoeuvre.toml")
    assert all(
        t.motion is TargetMotion.MANOEUVRE and t.motion_params.min_changes == 1 for t in sc.targets
    )
    assert parse_scenario(tomllib.loads(dumps_scenario(sc))) == sc


@pytest.mark.parametrize(
    ("extra", "path", "rule"),
    [
        (
            'motion = "manoeuvre"\nmanoeuvre = { rate = -1 }',
            "targets[0].manoeuvre.rate",
            "must be >= 0",
        ),
        (
            'motion = "manoeuvre"\nmanoeuvre = { rate = nan }',
            "targets[0].manoeuvre.rate",
            "must be finite",
        ),
        (
            'motion = "manoeuvre"\nmanoeuvre = { seed = "a" }',
            "targets[0].manoeuvre.seed",
            "must be an integer",
        ),
        (
            'motion = "manoeuvre"\nmanoeuvre = { turns = 2 }',
            "targets[0].manoeuvre.turns",
            "unknown key (allowed: rate, turn_sd",
        ),
        ('motion = "manoeuvre"\nmanoeuvre = 3', "targets[0].manoeuvre", "must be a table"),
        (
            "manoeuvre = { rate = 1 }",
            "targets[0].manoeuvre",
            'is the parameter table of motion = "manoeuvre", not of "cross"',
        ),
        (
            'motion = "reflect"\nreflect = { rate = 1 }',
            "targets[0].reflect",
            "unknown key (allowed: name",
        ),
        (
            'motion = "manoeuvre"\nmanoeuvre = { speed_min = 0.6, speed_max = 0.9 }',
            "targets[0].speed",
            "must be in [speed_min",
        ),
        (
            'motion = "manoeuvre"\nmanoeuvre = { speed_min = 0.4, speed_max = 1.2 }',
            "targets[0].manoeuvre.speed_max",
            "must be < the fastest",
        ),
    ],
)
def test_bad_parameter_tables_are_reported_with_their_paths(extra, path, rule):
    with pytest.raises(ScenarioError) as info:
        _loads(_target_toml(extra))
    assert [p.path for p in info.value.problems] == [path]
    assert info.value.problems[0].rule.startswith(rule)


def test_a_game_with_manoeuvring_targets_ends_cleanly_and_logs_every_course_change():
    sc = load_scenario(PROBLEMS / "manoeuvre.toml")
    res = simulate(sc, dataclasses.replace(sc.game, t_max=15.0))
    assert res.end_time <= 15.0
    side = sc.side
    for j, t in enumerate(sc.targets):
        logged = [e.time for e in res.events_of("bounce") if e.target == j]
        end = min(res.summary.outcomes[j].end_time, res.summary.simulated_time)
        np.testing.assert_allclose(logged, t.course_changes(0.0, end, side), atol=1e-9)
        assert len(logged) >= 1
    for e in res.events_of("detect"):
        assert e.position == pytest.approx(sc.targets[e.target].position(e.time, side), abs=1e-9)
    recorded = res.target_positions[:, 0]  # the figures' path: position(t) at every step
    ok = np.all(np.isfinite(recorded), axis=1)
    np.testing.assert_allclose(
        recorded[ok], sc.targets[0].position(res.times[ok], side), atol=1e-12
    )


def test_a_manoeuvring_target_in_a_small_game():
    t = Target(
        (0.0, 5.0),
        0.0,
        0.4,
        motion="manoeuvre",
        motion_params=ManoeuvreParams(
            rate=0.2, turn_sd=0.3, max_turn_rate=1.0, min_changes=1, seed=2
        ),
    )
    sensors = (
        Sensor((3.0, 5.0), 1.5),
        Sensor((6.0, 5.0), 1.5),
        Sensor((5.0, 8.0), 1.0, v_max=1.0, omega_max=2.0),
    )
    res = simulate(Scenario(Workspace(L), sensors, (t,), k=2), GameConfig(t_max=30.0))
    assert res.summary.outcomes[0] is not None and res.end_time <= 30.0


def test_sweep_games_give_each_manoeuvring_target_its_own_seed():
    from mpsensor.sweep import SweepSpec
    from mpsensor.sweep.games import make_game

    def games(motion):
        spec = SweepSpec(n_sensors=(6,), n_targets=(3,), seeds=(4, 5), target_motion=(motion,))
        return [make_game(g) for g in spec.games()]

    man, cross = games("manoeuvre"), games("cross")
    seeds = [t.motion_params.seed for g in man for t in g.targets]
    assert len(set(seeds)) == 6  # per game and target
    assert seeds == [t.motion_params.seed for g in games("manoeuvre") for t in g.targets]
    for a, b in zip(man, cross, strict=True):  # the same entries as the straight games
        assert [(t.origin.tolist(), t.heading, t.speed) for t in a.targets] == [
            (t.origin.tolist(), t.heading, t.speed) for t in b.targets
        ]
