"""motion = "avoid" (issue 22, the paper's exception of sec. 2): detours around
margin-buffered obstacles, separation from targets with right of way, the
errors of impossible cases, the scenario file and a full game.

Reference values are independent of the code under test: the obstacle
checks use shapely distances of each leg's segment to the unbuffered
obstacle, the separation check solves each pair of legs' closest approach
in the test itself, the detection check solves the disk-entry quadratic.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import warnings

import numpy as np
import pytest
import shapely
from conftest import PROBLEMS
from shapely import LineString, Polygon

from mpsensor.errors import ScenarioError
from mpsensor.io import dumps_scenario, load_scenario, parse_scenario
from mpsensor.scenario import GameConfig, Scenario, Sensor, Target, TargetMotion, Workspace
from mpsensor.scenario.avoid import Avoid, AvoidParams, ConflictRule, PathMotion
from mpsensor.scenario.motion import Straight
from mpsensor.sim import simulate

L = 10.0
_FAST = Sensor((0.5, 9.5), 0.3, v_max=2.0, omega_max=2.0)  # out of the way: V_p,max > V_tau


def _sc(obstacles, targets, sensors=(_FAST,), k=2):
    return Scenario(Workspace(L, obstacles), sensors, tuple(targets), k=k)


def _t(origin, heading, speed=0.5, t0=0.0, **params):
    kw = {"start": origin} if not _on_wall(origin) else {}
    entry = None if kw else origin
    params = AvoidParams(**params)
    return Target(entry, heading, speed, t0, motion="avoid", motion_params=params, **kw)


def _on_wall(p):
    return min(p[0], p[1], L - p[0], L - p[1]) == 0.0


def _game(sc):
    return [t.trajectory.in_game(sc, j) for j, t in enumerate(sc.targets)]


def _legs(m):
    """(start times, end times, start points, velocities) of a game motion's legs."""
    if isinstance(m, PathMotion):
        return m.times[:-1], m.times[1:], m.points[:-1], m.velocities
    t_end = m.exit_time(L)
    return np.array([m.t0]), np.array([t_end]), m.origin[None], m.v0[None]


_SQUARE = [(4.0, 4.0), (6.0, 4.0), (6.0, 6.0), (4.0, 6.0)]


# -- obstacles ---------------------------------------------------------------


def test_nothing_in_the_way_is_the_cross_motion_exactly():
    sc = _sc([_SQUARE], [_t((0.0, 1.0), 0.0), _t((0.0, 9.0), -0.1, t0=2.0)])
    for m, t in zip(_game(sc), sc.targets, strict=True):
        assert type(m) is Straight
        cross = Straight(t.origin, t.heading, t.speed, t.t0)
        ts = np.linspace(0.0, 30.0, 301)
        np.testing.assert_array_equal(m.position(ts, L), cross.position(ts, L))
        assert m.exit_time(L) == cross.exit_time(L)
        assert m.course_changes(0.0, 50.0, L).size == 0


def test_a_blocked_line_goes_around_the_buffer_and_back_onto_its_line():
    sc = _sc([_SQUARE], [_t((0.0, 5.3), 0.0, margin=0.25)])
    (m,) = _game(sc)
    # the shorter way: north (the line is 0.3 m above the centre)
    expected = [[0, 5.3], [3.75, 5.3], [3.75, 6.25], [6.25, 6.25], [6.25, 5.3], [10, 5.3]]
    np.testing.assert_allclose(m.points, expected, atol=1e-12)
    assert m.exit_time(L) == pytest.approx((3.75 + 0.95 + 2.5 + 0.95 + 3.75) / 0.5, abs=1e-12)
    assert np.allclose(np.linalg.norm(m.velocities, axis=1), 0.5, rtol=1e-14)
    below = _sc([_SQUARE], [_t((0.0, 4.7), 0.0, margin=0.25)])
    assert _game(below)[0].points[2].tolist() == pytest.approx([3.75, 3.75])  # south


def _check_clear(m, polys, margin):
    """Every leg's segment at least ``margin`` from every obstacle (exact, shapely),
    and a dense sampling of the positions too."""
    t_a, t_b, p, v = _legs(m)
    for ta, tb, pa, va in zip(t_a, t_b, p, v, strict=True):
        seg = LineString([pa, pa + (tb - ta) * va])
        for poly in polys:
            assert seg.distance(poly) >= margin - 1e-9
    ts = np.linspace(m.t0, m.exit_time(L), 2001)
    pts = shapely.points(m.position(ts, L))
    for poly in polys:
        assert shapely.distance(pts, poly).min() >= margin - 1e-9


_FIELD = [
    [(2.0, 2.0), (3.5, 2.2), (3.0, 3.5)],
    [(6.0, 1.0), (8.0, 1.0), (8.0, 2.5), (6.0, 2.5)],
    [(5.5, 5.0), (7.0, 5.0), (6.25, 6.5)],
    [(2.0, 6.0), (3.0, 5.5), (4.0, 6.0), (4.0, 7.5), (3.0, 8.0), (2.0, 7.5)],
    [(7.5, 7.5), (8.5, 7.2), (8.8, 8.6), (7.9, 8.9)],
]


@pytest.mark.parametrize("margin", [0.0, 0.2, 0.35])
def test_many_lines_through_a_field_stay_clear_and_exit_where_their_line_does(margin):
    rng = np.random.default_rng(7)
    polys = [Polygon(o) for o in _FIELD]
    made = 0
    for _ in range(60):
        side, u = int(rng.integers(4)), float(rng.uniform(0.3, 9.7))
        origin, inward = [((u, 0.0), 90.0), ((L, u), 180.0), ((u, L), 270.0), ((0.0, u), 0.0)][side]
        heading = math.radians(inward + float(rng.uniform(-60.0, 60.0)))
        sc = _sc(_FIELD, [_t(origin, heading, margin=margin)])
        try:
            (m,) = _game(sc)
        except ScenarioError as exc:  # a start or exit within the margin: stated errors
            assert exc.problems[0].path == "targets[0]"
            continue
        made += 1
        _check_clear(m, polys, margin)
        line = Straight(origin, heading, 1.0, 0.0)
        end, here = line.position(line.exit_time(L)), m.position(m.exit_time(L), L)
        if not np.allclose(here, end, atol=1e-9):  # the line's exit inside a buffer
            assert min(*here, *(L - here)) == pytest.approx(0.0, abs=1e-9)  # on the wall
            continue
        if isinstance(m, PathMotion):  # the last leg is on the line, with its heading
            np.testing.assert_allclose(m.velocities[-1] / 0.5, line.direction, atol=1e-9)
            rel, (dx, dy) = m.points[[0, -2, -1]] - origin, line.direction
            assert np.all(np.abs(rel[:, 0] * dy - rel[:, 1] * dx) < 1e-9)
    assert made >= 40


def test_a_grid_of_many_obstacles_is_passed_clear():
    ang = 2 * np.pi * np.arange(16) / 16 + 0.1
    obs = [
        [(i + 0.5 + 0.3 * math.cos(a), j + 0.5 + 0.3 * math.sin(a)) for a in ang]
        for i in range(10)
        for j in range(10)
    ]
    targets = [_t((0.0, y), 0.0, margin=0.1) for y in np.linspace(0.55, 9.55, 10)]
    corner = Sensor((0.01, 9.99), 0.01, v_max=2.0, omega_max=2.0)
    ms = _game(_sc(obs, targets, sensors=(corner,)))
    for m in ms:
        assert len(m.points) > 20  # around every obstacle of its row
        _check_clear(m, [Polygon(o) for o in obs], 0.1)


def test_touching_obstacles_are_passed_as_one():
    a = [(4.0, 4.0), (5.0, 4.0), (5.0, 6.0), (4.0, 6.0)]
    b = [(5.0, 4.5), (6.0, 4.5), (6.0, 5.5), (5.0, 5.5)]  # touches a along x = 5
    sc = _sc([a, b], [_t((0.0, 5.0), 0.0, margin=0.2)])
    (m,) = _game(sc)
    _check_clear(m, [Polygon(a), Polygon(b)], 0.2)
    on_line = np.abs(m.points[:, 1] - 5.0) < 1e-12
    assert on_line.tolist() == [True, True] + [False] * (len(m.points) - 4) + [True, True]


@pytest.mark.parametrize("gap", [0.0, 0.1])  # on the bottom wall, or 0.1 m from it
def test_a_way_that_leaves_S_is_not_taken(gap):
    low = [(4.0, gap), (6.0, gap), (6.0, 3.0), (4.0, 3.0)]
    sc = _sc([low], [_t((0.0, 0.5), 0.0, margin=0.25)])  # shorter way: south, outside S
    (m,) = _game(sc)
    assert m.points[:, 1].min() >= 0.5 - 1e-12 and m.points[:, 1].max() == pytest.approx(3.25)
    _check_clear(m, [Polygon(low)], 0.25)


@pytest.mark.parametrize(
    ("obstacles", "target", "reason"),
    [
        ([[(0.2, 3.0), (9.8, 3.0), (9.8, 4.0), (0.2, 4.0)]], ((5.0, 0.0), math.pi / 2), "blocked"),
        ([_SQUARE], ((3.9, 5.0), 0.0), "lies inside"),  # start within the margin
        (
            [
                [(4.0, 0.0), (6.0, 0.0), (6.0, 4.9), (4.0, 4.9)],
                [(4.0, 5.1), (6.0, 5.1), (6.0, L), (4.0, L)],
            ],
            ((0.0, 3.0), 0.0),
            "blocked",
        ),  # a 0.2 m gap between two obstacles on the walls, closed by the margins
    ],
    ids=["margin-closes-the-wall-gaps", "start-inside", "margins-close-the-passage"],
)
def test_impossible_detours_are_scenario_errors_at_the_game_start(obstacles, target, reason):
    sc = _sc(obstacles, [_t(*target, margin=0.25)])  # the scenario itself is valid
    with pytest.raises(ScenarioError) as info:
        _game(sc)
    (p,) = info.value.problems
    assert p.path == "targets[0]" and reason in p.rule and "margin 0.25 m" in p.rule
    with pytest.raises(ScenarioError):
        simulate(sc, GameConfig(t_max=5.0))


@pytest.mark.parametrize("margin", [2.0 * L, 1e200, 1.7e308])
def test_a_margin_wider_than_S_is_one_problem_not_a_broken_buffer(margin):
    """A margin >= 2 side grows any obstacle over S. 1e200 played a game on
    a NaN clearance with a warning; 1.7e308 raised GEOS's own exception (a
    numeric sweep of session 39). Now it is the start's one problem."""
    sc = _sc([_SQUARE], [_t((0.0, 3.0), 0.0, margin=margin)])
    with pytest.raises(ScenarioError) as info:
        _game(sc)
    (p,) = info.value.problems
    assert p.path == "targets[0]" and "lies inside a buffered obstacle" in p.rule
    assert ">= 2 side" in p.rule


@pytest.mark.parametrize("gap", [0.0, 0.1])  # an obstacle on the wall, or 0.1 m from it
def test_an_exit_inside_a_buffer_leaves_at_the_wall_the_shorter_way(gap):
    block = [(9.0, 4.0), (L - gap, 4.0), (L - gap, 6.0), (9.0, 6.0)]
    sc = _sc([block], [_t((0.0, 5.2), 0.0, margin=0.25)])  # north is shorter
    (m,) = _game(sc)
    np.testing.assert_allclose(m.points, [[0, 5.2], [8.75, 5.2], [8.75, 6.25], [L, 6.25]])
    assert m.exit_time(L) == pytest.approx((8.75 + 1.05 + 1.25) / 0.5)
    _check_clear(m, [Polygon(block)], 0.25)


# -- other targets -----------------------------------------------------------


def _pair_min(ma, mb):
    """Independent: min distance over each pair of legs' common time interval."""
    best = math.inf
    for ta0, ta1, pa, va in zip(*_legs(ma), strict=True):
        for tb0, tb1, pb, vb in zip(*_legs(mb), strict=True):
            lo, hi = max(ta0, tb0), min(ta1, tb1)
            if hi < lo:
                continue
            r0 = (pb + (lo - tb0) * vb) - (pa + (lo - ta0) * va)
            w = vb - va
            s = 0.0 if w @ w == 0 else min(max(-(r0 @ w) / (w @ w), 0.0), hi - lo)
            best = min(best, float(np.linalg.norm(r0 + s * w)))
    return best


def test_a_later_target_slows_to_keep_the_separation():
    kw = {"margin": 0.2, "separation": 1.0, "speed_min": 0.2, "speed_max": 0.6}
    first = _t((0.0, 5.0), 0.0, 0.5, **kw)
    second = _t((5.0, 0.0), math.pi / 2, 0.5, **kw)  # would meet the first at (5, 5) at t = 10
    sc = _sc([], [first, second])
    ma, mb = _game(sc)
    assert type(ma) is Straight  # right of way: unchanged
    assert 0.2 <= mb.speed < 0.5  # slowed, within its range
    assert _pair_min(ma, mb) >= 1.0
    nominal = Straight(second.origin, second.heading, 0.5, 0.0)
    assert _pair_min(ma, nominal) < 1e-9


def test_separation_holds_among_many_avoiders_in_a_field():
    kw = {"margin": 0.2, "separation": 0.5, "speed_min": 0.2, "speed_max": 0.8}
    kw["on_conflict"] = "error"
    targets = [
        _t((0.0, 6.4), 0.0, 0.5, **kw),
        _t((6.2, 10.0), -math.pi / 2, 0.45, **kw),
        _t((10.0, 5.4), math.pi, 0.5, **kw),
        _t((0.0, 2.0), 0.3, 0.4, **kw),
        _t((3.0, 0.0), 1.2, 0.6, t0=3.0, **kw),
    ]
    sc = _sc(_FIELD, targets)
    ms = _game(sc)
    for m in ms:
        assert 0.2 - 1e-12 <= m.speed <= 0.8 + 1e-12
        if isinstance(m, PathMotion):
            np.testing.assert_allclose(np.linalg.norm(m.velocities, axis=1), m.speed, rtol=1e-12)
        _check_clear(m, [Polygon(o) for o in _FIELD], 0.2)
    for a in range(len(ms)):
        for b in range(a + 1, len(ms)):
            assert _pair_min(ms[a], ms[b]) >= 0.5 - 1e-9


def test_an_avoider_yields_to_a_cross_target_of_higher_index():
    cross = Target((5.0, 0.0), math.pi / 2, 0.5)
    avoider = _t((0.0, 5.0), 0.0, 0.5, separation=1.0, speed_min=0.2, speed_max=0.5)
    sc = _sc([], [avoider, cross])
    ma, mb = _game(sc)
    assert mb is sc.targets[1].trajectory and ma.speed < 0.5
    assert _pair_min(ma, mb) >= 1.0


def test_when_no_speed_keeps_the_separation():
    kw = {"separation": 1.0, "speed_min": 0.49, "speed_max": 0.51, "speed_steps": 2}
    targets = [_t((0.0, 5.0), 0.0, 0.5), _t((5.0, 0.0), math.pi / 2, 0.5, **kw)]
    strict = dataclasses.replace(targets[1], motion_params=AvoidParams(**kw, on_conflict="error"))
    with pytest.raises(ScenarioError) as info:
        _game(_sc([], [targets[0], strict]))
    (p,) = info.value.problems
    assert p.path == "targets[1]" and "of targets[0] at t = " in p.rule
    with pytest.warns(UserWarning, match=r"targets\[1\]: comes within"):
        _, mb = _game(_sc([], targets))
    assert mb.speed in (0.49, 0.51)  # the tried speed that passes farthest


# -- parameters and files ----------------------------------------------------


@pytest.mark.parametrize(
    ("kw", "path", "rule"),
    [
        ({"margin": -1.0}, "margin", "must be >= 0"),
        ({"margin": math.nan}, "margin", "must be finite"),
        ({"separation": math.inf}, "separation", "must be finite"),
        ({"speed_steps": 0}, "speed_steps", "must be >= 1"),
        ({"speed_steps": 1.5}, "speed_steps", "must be an integer"),
        ({"on_conflict": "ignore"}, "on_conflict", 'must be one of "error", "closest"'),
        ({"speed_min": 0.3}, "speed_min", "must be given with speed_min and speed_max"),
        ({"speed_min": 0.6, "speed_max": 0.3}, "speed_max", "must be >= speed_min"),
    ],
)
def test_bad_parameters_are_named(kw, path, rule):
    with pytest.raises(ScenarioError) as info:
        AvoidParams(**kw)
    assert [p.path for p in info.value.problems] == [path]
    assert info.value.problems[0].rule.startswith(rule)


_HEAD = """
schema_version = 1
k = 2
[workspace]
side = 10.0
[[workspace.obstacles]]
vertices = [[4, 4], [6, 4], [6, 6], [4, 6]]
[[sensors]]
position = [1.0, 9.0]
radius = 0.5
v_max = 1.0
omega_max = 2.0
[[targets]]
entry_point = [0.0, 5.0]
heading = 0.0
speed = 0.5
motion = "avoid"
"""


def test_a_scenario_file_carries_the_parameters_and_round_trips():
    table = (
        "avoid = { margin = 0.4, separation = 0.8, speed_min = 0.3, speed_max = 0.6, "
        'speed_steps = 3, on_conflict = "error" }\n'
    )
    sc = parse_scenario(tomllib.loads(_HEAD + table))
    assert sc.targets[0].motion is TargetMotion.AVOID
    p = sc.targets[0].motion_params
    assert p == AvoidParams(0.4, 0.8, 0.3, 0.6, 3, ConflictRule.ERROR)
    text = dumps_scenario(sc)
    assert parse_scenario(tomllib.loads(text)) == sc
    plain = parse_scenario(tomllib.loads(_HEAD))
    assert plain.targets[0].motion_params == AvoidParams()
    assert "avoid = {" not in dumps_scenario(plain)
    for bad, path in [
        ("avoid = { margin = -0.1 }\n", "targets[0].avoid.margin"),
        ("avoid = { gap = 1 }\n", "targets[0].avoid.gap"),
        ("avoid = { speed_min = 0.6, speed_max = 0.9 }\n", "targets[0].speed"),
    ]:
        with pytest.raises(ScenarioError) as info:
            parse_scenario(tomllib.loads(_HEAD + bad))
        assert [q.path for q in info.value.problems] == [path]


def test_outside_a_game_an_avoider_is_its_line():
    m = Avoid((0.0, 5.0), 0.0, 0.5, 0.0)
    assert m.position(4.0).tolist() == [2.0, 5.0] and m.exit_time(L) == 20.0


# -- the game ----------------------------------------------------------------


def test_the_problem_file_plays_to_a_clean_end_on_its_bent_paths():
    sc = load_scenario(PROBLEMS / "avoid.toml")
    assert parse_scenario(tomllib.loads(dumps_scenario(sc))) == sc
    assert all(t.motion is TargetMotion.AVOID for t in sc.targets)
    ms = _game(sc)
    assert all(isinstance(m, PathMotion) for m in ms)  # every line crosses an obstacle
    assert ms[2].speed < sc.targets[2].speed  # target 3 yields
    for m in ms:
        _check_clear(m, sc.workspace.obstacle_polygons, 0.3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = simulate(sc)
    pos = res.target_positions  # (times, M, 2): every pair apart at every recorded time
    for a in range(3):
        for b in range(a + 1, 3):
            gap = np.linalg.norm(pos[:, a] - pos[:, b], axis=1)
            sep = sc.targets[max(a, b)].motion_params.separation
            assert np.nanmin(gap) >= sep - 1e-9 and _pair_min(ms[a], ms[b]) >= sep - 1e-9
    assert all(o is not None for o in res.summary.outcomes)
    for j, m in enumerate(ms):
        logged = [e.time for e in res.events_of("bounce") if e.target == j]
        end = min(res.summary.outcomes[j].end_time, res.summary.simulated_time)
        np.testing.assert_allclose(logged, m.course_changes(0.0, end, L), atol=1e-9)
        recorded = res.target_positions[:, j]  # what the figures draw
        ok = np.all(np.isfinite(recorded), axis=1)
        np.testing.assert_allclose(recorded[ok], m.position(res.times[ok], L), atol=1e-12)


def test_a_detection_is_the_closed_form_entry_of_the_leg_it_lies_on():
    sensors = [Sensor((5.0, 6.6), 0.6), Sensor((6.6, 5.5), 0.5), _FAST]  # by the detour
    t = _t((0.0, 5.3), 0.0, 0.5, margin=0.25)
    sc = _sc([_SQUARE], [t], sensors=sensors, k=3)
    (m,) = _game(sc)
    res = simulate(sc, GameConfig(t_max=30.0))
    detects = res.events_of("detect")
    assert {e.sensor for e in detects} >= {0, 1}
    for e in detects:
        c, r = np.asarray(sensors[e.sensor].position), sensors[e.sensor].radius
        k = int(np.searchsorted(m.times, e.time, side="right")) - 1
        p, v = m.points[k], m.velocities[k]
        d = p - c  # |d + s v|^2 = r^2, the first root
        a, b, cc = v @ v, 2 * d @ v, d @ d - r * r
        s = (-b - math.sqrt(b * b - 4 * a * cc)) / (2 * a)
        assert s > 0.0 and e.time == pytest.approx(m.times[k] + s, abs=1e-9)
        assert e.position == pytest.approx(m.position(e.time, L), abs=1e-9)


def test_random_workspaces_give_clear_paths_or_stated_errors():
    """4000 lines through 200 random workspaces (convex obstacles that do not
    overlap, margins 0 to 0.6 m): every path is inside S, ends on the wall,
    keeps the margin (exact, shapely); the only errors are the stated ones."""
    from mpsensor.scenario.detour import DetourError, clearance, detour

    rng = np.random.default_rng(1)
    counts = {"ok": 0, "inside": 0, "blocked": 0}
    for _ in range(200):
        polys: list[Polygon] = []
        for _ in range(int(rng.integers(1, 12))):
            c, r, n = rng.uniform(0.5, 9.5, 2), rng.uniform(0.2, 1.5), int(rng.integers(3, 9))
            ang = np.sort(rng.uniform(0, 2 * np.pi, n))
            p = Polygon(np.clip(c + r * np.c_[np.cos(ang), np.sin(ang)], 0, L)).convex_hull
            if p.area > 1e-3 and not any(p.intersection(q).area > 0 for q in polys):
                polys.append(p)
        margin = float(rng.choice([0.0, 0.1, 0.3, 0.6]))
        cl = clearance(L, tuple(polys), margin)
        for _ in range(20):
            side, u = int(rng.integers(4)), float(rng.uniform(0.01, 9.99))
            origin, inward = [((u, 0.0), 90.0), ((L, u), 180.0), ((u, L), 270.0), ((0.0, u), 0.0)][
                side
            ]
            try:
                pts, _ = detour(cl, origin, math.radians(inward + float(rng.uniform(-89, 89))))
            except DetourError as exc:
                key = "inside" if "lies inside" in exc.reason else "blocked"
                assert key == "inside" or "both ways around leave S" in exc.reason
                counts[key] += 1
                continue
            counts["ok"] += 1
            assert np.all((pts >= -1e-9) & (pts <= L + 1e-9))
            assert min(*pts[-1], *(L - pts[-1])) < 1e-9
            path = LineString(pts)
            assert all(path.distance(p) >= margin - 1e-9 for p in polys)
    assert counts["ok"] > 3500


def test_the_game_path_is_cached_per_scenario_and_not_pickled():
    import pickle

    sc = _sc([_SQUARE], [_t((0.0, 5.3), 0.0)])
    m = _game(sc)[0]
    assert sc.targets[0].trajectory.in_game(sc, 0) is m  # computed once per scenario
    other = sc.replace(targets=sc.targets)
    assert sc.targets[0].trajectory.in_game(other, 0) is not m
    again = pickle.loads(pickle.dumps(sc))
    assert again == sc and again.targets[0].trajectory._game is None
    np.testing.assert_array_equal(_game(again)[0].points, m.points)
