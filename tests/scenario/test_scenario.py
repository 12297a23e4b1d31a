"""Tests of mpsensor.geometry and mpsensor.scenario (construction and validation)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from mpsensor import geometry
from mpsensor.errors import ScenarioError
from mpsensor.scenario import (
    CoverageSettings,
    Obstacle,
    Platform,
    Scenario,
    Sensor,
    Target,
    Workspace,
    scenario_problems,
    workspace_problems,
)

SQUARE = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]


def paths(exc: ScenarioError) -> list[str]:
    return [p.path for p in exc.problems]


def rules_at(exc: ScenarioError, path: str) -> list[str]:
    return [p.rule for p in exc.problems if p.path == path]


def basic_scenario(**changes) -> Scenario:
    kwargs = dict(
        workspace=Workspace(10.0, [[[6.0, 6.0], [7.0, 6.0], [7.0, 7.0], [6.0, 7.0]]]),
        sensors=[
            Sensor((2.0, 2.0), 1.5, v_max=1.0, omega_max=2.0),
            Sensor((8.0, 2.0), 1.5, name="east"),
            Sensor((5.0, 9.0), 2.0),
        ],
        targets=[Target((0.0, 6.5), 0.25, 0.4)],
        k=2,
    )
    kwargs.update(changes)
    return Scenario(**kwargs)


# ---------------------------------------------------------------- geometry


class TestGeometry:
    def test_as_points(self):
        a = geometry.as_points([[1, 2], [3, 4]], "v")
        assert a.dtype == float and a.shape == (2, 2)
        assert geometry.as_points([], "v").shape == (0, 2)

    @pytest.mark.parametrize(
        "bad", [[1.0, 2.0], [[1, 2, 3]], [["a", "b"]], [[1, 2], [3]], [[True, False]]]
    )
    def test_as_points_rejects(self, bad):
        with pytest.raises(ScenarioError) as info:
            geometry.as_points(bad, "verts")
        assert info.value.problems[0].path == "verts"

    def test_as_points_copies(self):
        src = np.zeros((3, 2))
        out = geometry.as_points(src, "v")
        out[0, 0] = 5.0
        assert src[0, 0] == 0.0

    def test_signed_area_and_orientation(self):
        assert geometry.polygon_signed_area(SQUARE) == pytest.approx(1.0)
        cw = SQUARE[::-1]
        assert geometry.polygon_signed_area(cw) == pytest.approx(-1.0)
        ccw = geometry.orient_ccw(cw)
        assert geometry.polygon_signed_area(ccw) == pytest.approx(1.0)
        assert geometry.polygon_signed_area([[0, 0], [1, 1]]) == 0.0
        # already CCW: unchanged
        np.testing.assert_array_equal(geometry.orient_ccw(SQUARE), np.array(SQUARE))

    def test_signed_area_far_from_origin(self):
        v = np.array(SQUARE) * 1e-3 + 1e6
        assert geometry.polygon_signed_area(v) == pytest.approx(1e-6, rel=1e-6)

    @pytest.mark.parametrize(
        "vertices",
        [
            SQUARE,
            SQUARE[::-1],
            [[0, 0], [0.5, 0], [1, 0], [1, 1], [0, 1]],  # collinear vertex allowed
            [[0, 0], [2, 0], [1, 1]],
        ],
    )
    def test_convex_ok(self, vertices):
        assert geometry.convex_polygon_problems(vertices, tol=1e-12) == []

    @pytest.mark.parametrize(
        ("vertices", "word"),
        [
            ([[0, 0], [1, 0]], "at least 3 vertices"),
            ([[0, 0], [1, 0], [1, 0], [1, 1]], "repeat a vertex"),
            ([[0, 0], [1, 0], [1, 1], [0, 0]], "repeat a vertex"),
            ([[0, 0], [1, 1], [2, 2]], "degenerate"),
            ([[0, 0], [1, 1], [1, 0], [0, 1]], "self-intersect"),
            ([[0, 0], [2, 0], [1, 0.5], [2, 2], [0, 2]], "convex (reflex vertex 2)"),
            # a pentagram: every turn has the same sign, but it self-intersects
            (
                [[math.cos(a), math.sin(a)] for a in np.arange(5) * 4 * math.pi / 5],
                "self-intersect",
            ),
        ],
    )
    def test_convex_problems(self, vertices, word):
        problems = geometry.convex_polygon_problems(vertices, tol=1e-12)
        assert len(problems) == 1
        assert word in problems[0]

    def test_two_reflex_vertices(self):
        v = [[0, 0], [3, 0], [2, 1], [3, 2], [0, 2], [1, 1]]
        (rule,) = geometry.convex_polygon_problems(v, tol=1e-12)
        assert "reflex vertices 2, 5" in rule

    def test_polygon(self):
        p = geometry.polygon(SQUARE)
        assert isinstance(p, shapely.Polygon)
        assert p.area == pytest.approx(1.0)


# ---------------------------------------------------------------- obstacles, workspace


class TestObstacle:
    def test_stored_ccw_as_tuples(self):
        o = Obstacle(np.array(SQUARE[::-1]), name="box")
        assert isinstance(o.vertices, tuple) and all(isinstance(v, tuple) for v in o.vertices)
        assert geometry.polygon_signed_area(o.vertices) > 0
        assert o.polygon.area == pytest.approx(1.0)
        assert o.array.shape == (4, 2)
        assert o.name == "box"

    def test_equality_and_hash(self):
        a = Obstacle(SQUARE)
        b = Obstacle(tuple(map(tuple, SQUARE)))
        assert a == b and hash(a) == hash(b)
        assert len({a, b}) == 1

    def test_collects_all_problems(self):
        with pytest.raises(ScenarioError) as info:
            Obstacle([[0, 0], [1, 1], [2, 2]], name=3)
        assert paths(info.value) == ["vertices", "name"]

    @pytest.mark.parametrize(
        ("vertices", "rule"),
        [
            ("abc", "must be a list of [x, y] pairs"),
            ([[0, 0], [1, 0], [0, True]], "must be a list of [x, y] pairs"),
            ([[0, 0], [1, 0], [0, math.nan]], "must be finite"),
            ([[0, 0], [1, 0], [math.inf, 1]], "must be finite"),
        ],
    )
    def test_bad_vertices(self, vertices, rule):
        with pytest.raises(ScenarioError) as info:
            Obstacle(vertices)
        assert rules_at(info.value, "vertices") == [rule]

    def test_tolerance_scales_with_size(self):
        # a 1 km square with a 0.1 nm dent: collinear within the tolerance
        big = [[0, 0], [500, 1e-10], [1000, 0], [1000, 1000], [0, 1000]]
        assert Obstacle(big).polygon.area == pytest.approx(1e6)

    def test_frozen(self):
        o = Obstacle(SQUARE)
        with pytest.raises(dataclasses.FrozenInstanceError):
            o.name = "x"  # type: ignore[misc]


class TestWorkspace:
    def test_basic(self):
        ws = Workspace(10, [[[1, 1], [2, 1], [2, 2]], Obstacle([[5, 5], [6, 5], [6, 6]], "b")])
        assert ws.side == 10.0 and isinstance(ws.side, float)
        assert all(isinstance(o, Obstacle) for o in ws.obstacles)
        assert isinstance(ws.obstacles, tuple)
        assert ws.polygon.area == pytest.approx(100.0)
        assert [p.area for p in ws.obstacle_polygons] == pytest.approx([0.5, 0.5])

    def test_contains(self):
        ws = Workspace(10.0)
        pts = np.array([[0, 0], [10, 10], [5, -1e-12], [10 + 1e-6, 5], [-1, 3]])
        np.testing.assert_array_equal(ws.contains(pts), [True, True, True, False, False])
        assert ws.contains([5.0, 5.0]).shape == ()
        assert ws.contains(np.zeros((3, 4, 2))).shape == (3, 4)

    def test_touching_obstacles_are_fine(self):
        a = [[1, 1], [2, 1], [2, 2], [1, 2]]
        b = [[2, 1], [3, 1], [3, 2], [2, 2]]
        assert len(Workspace(10, [a, b]).obstacles) == 2

    def test_obstacle_on_the_boundary_is_fine(self):
        assert Workspace(10, [[[0, 0], [1, 0], [0, 1]], [[9, 10], [10, 9], [10, 10]]])

    @pytest.mark.parametrize("side", [0, -1.0, math.nan, math.inf, True, "10", None])
    def test_bad_side(self, side):
        with pytest.raises(ScenarioError) as info:
            Workspace(side)
        assert paths(info.value) == ["side"]

    def test_all_obstacle_problems_with_indices(self):
        obstacles = [
            [[1, 1], [2, 1], [2, 2], [1, 2]],  # fine
            [[1.5, 1.5], [2.5, 1.5], [2.5, 2.5]],  # overlaps 0
            [[0, 0], [1, 1], [2, 2]],  # degenerate
            [[9, 9], [11, 9], [11, 11]],  # outside
            "nope",  # wrong type
        ]
        with pytest.raises(ScenarioError) as info:
            Workspace(10, obstacles)
        got = sorted(paths(info.value))
        assert got == [
            "obstacles[1].vertices",
            "obstacles[2].vertices",
            "obstacles[3].vertices",
            "obstacles[4]",
        ]
        assert "overlap obstacles[0]" in rules_at(info.value, "obstacles[1].vertices")[0]

    def test_workspace_problems_tolerates_none(self):
        a = Obstacle([[1, 1], [2, 1], [2, 2], [1, 2]])
        b = Obstacle([[1.5, 1.5], [3, 1.5], [3, 3]])
        problems = workspace_problems(10.0, [None, a, None, b])
        assert [p.path for p in problems] == ["obstacles[3].vertices"]
        assert "obstacles[1]" in problems[0].rule
        assert workspace_problems(None, [a, b]) == []


# ---------------------------------------------------------------- platform, sensor, target


class TestPlatform:
    def test_square(self):
        p = Platform.square(0.5)
        assert p.polygon.area == pytest.approx(0.25)
        assert p.circumradius == pytest.approx(0.25 * math.sqrt(2))
        assert p.array.shape == (4, 2)
        assert geometry.polygon_signed_area(p.vertices) > 0

    def test_placed_rotates_then_translates(self):
        p = Platform.square(2.0)  # vertices (+-1, +-1)
        h = math.pi / 6
        world = p.placed((3.0, 4.0), h)
        c, s = math.cos(h), math.sin(h)
        # hand-computed image of the body-frame vertex (1, -1)
        expected = (3.0 + c * 1 - s * (-1), 4.0 + s * 1 + c * (-1))
        i = [tuple(v) for v in p.vertices].index((1.0, -1.0))
        np.testing.assert_allclose(world[i], expected)
        assert world.shape == (4, 2)
        # a quarter turn maps (1, -1) to (1, 1)
        q = p.placed((0.0, 0.0), math.pi / 2)
        np.testing.assert_allclose(q[i], [1.0, 1.0], atol=1e-15)

    def test_placed_broadcasts(self):
        p = Platform([[-0.2, -0.1], [0.3, 0.0], [-0.2, 0.1]])
        pos = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 3.0]])
        hd = np.array([0.0, 1.0, -2.0])
        many = p.placed(pos, hd)
        assert many.shape == (3, 3, 2)
        for m in range(3):
            np.testing.assert_allclose(many[m], p.placed(pos[m], hd[m]))

    def test_origin_on_the_edge_is_fine(self):
        Platform([[0, 0], [1, 0], [1, 1], [0, 1]])

    def test_must_contain_origin(self):
        with pytest.raises(ScenarioError) as info:
            Platform([[0.1, 0.1], [1, 0.1], [1, 1]])
        assert "origin" in rules_at(info.value, "vertices")[0]

    @pytest.mark.parametrize("side", [0.0, -1, math.nan, "1"])
    def test_bad_square(self, side):
        with pytest.raises(ScenarioError) as info:
            Platform.square(side)
        assert paths(info.value) == ["square"]


class TestSensor:
    def test_radius_message(self):
        with pytest.raises(ScenarioError) as info:
            Sensor(position=(0, 0), radius=-1)
        assert "radius: must be > 0, got -1.0" in str(info.value)

    def test_normalised(self):
        s = Sensor(np.array([1, 2]), 3, heading=1, v_max=2, omega_max=4)
        assert s.position == (1.0, 2.0) and isinstance(s.position[0], float)
        assert isinstance(s.radius, float) and isinstance(s.heading, float)
        np.testing.assert_array_equal(s.position_array, [1.0, 2.0])
        assert s.turn_radius == pytest.approx(0.5)
        assert Sensor((0, 0), 1).turn_radius == 0.0
        assert Sensor((0, 0), 1, omega_max=1.0).turn_radius == 0.0

    def test_platform_from_vertex_list(self):
        s = Sensor((0, 0), 1, platform=[[-1, -1], [1, -1], [0, 1]])
        assert isinstance(s.platform, Platform)
        assert s == Sensor((0, 0), 1, platform=Platform([[-1, -1], [1, -1], [0, 1]]))

    def test_all_problems_at_once(self):
        with pytest.raises(ScenarioError) as info:
            Sensor(
                position=(0, math.inf),
                radius=math.nan,
                heading=True,
                platform=[[1, 1], [2, 1], [2, 2]],
                v_max=2.0,
                name=5,
            )
        assert paths(info.value) == [
            "position",
            "radius",
            "heading",
            "platform.vertices",
            "omega_max",
            "name",
        ]
        assert rules_at(info.value, "radius") == ["must be finite"]
        assert rules_at(info.value, "heading") == ["must be a number"]

    @pytest.mark.parametrize(
        ("kwargs", "path", "rule"),
        [
            (dict(radius="1"), "radius", "must be a number"),
            (dict(radius=False), "radius", "must be a number"),
            (dict(radius=0), "radius", "must be > 0"),
            (dict(position=(1, 2, 3)), "position", "must be a list of 2 numbers"),
            (dict(position="ab"), "position", "must be a list of 2 numbers"),
            (dict(position=5.0), "position", "must be a list of 2 numbers"),
            (dict(v_max=-0.1), "v_max", "must be >= 0"),
            (dict(v_max=1.0, omega_max=0.0), "omega_max", "must be > 0"),
            (dict(v_max=1.0), "omega_max", "is required when v_max > 0"),
            (dict(platform=3), "platform", "must be a Platform"),
        ],
    )
    def test_rules(self, kwargs, path, rule):
        args = dict(position=(1.0, 1.0), radius=1.0) | kwargs
        with pytest.raises(ScenarioError) as info:
            Sensor(**args)
        assert paths(info.value) == [path]
        assert rule in info.value.problems[0].rule

    def test_frozen_eq_hash(self):
        a = Sensor([1, 2], 1)
        b = Sensor((1.0, 2.0), 1.0)
        assert a == b and hash(a) == hash(b)
        assert a != Sensor((1, 2), 1, name="x")
        with pytest.raises(dataclasses.FrozenInstanceError):
            a.radius = 2.0  # type: ignore[misc]


class TestTarget:
    def test_motion(self):
        t = Target((0, 2), math.pi / 4, 2.0, t0=1.0)
        np.testing.assert_allclose(t.velocity, [math.sqrt(2), math.sqrt(2)])
        np.testing.assert_allclose(t.position(1.0), [0, 2])
        np.testing.assert_allclose(t.position(2.0), [math.sqrt(2), 2 + math.sqrt(2)])
        ts = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])
        p = t.position(ts)
        assert p.shape == (2, 3, 2)
        np.testing.assert_allclose(p[1, 2], [0, 2] + 5.0 * t.velocity)
        assert t.position([1.0, 2.0]).shape == (2, 2)

    @pytest.mark.parametrize(
        ("kwargs", "path", "rule"),
        [
            (dict(speed=0.0), "speed", "must be > 0"),
            (dict(speed=-1), "speed", "must be > 0"),
            (dict(t0=-0.5), "t0", "must be >= 0"),
            (dict(heading=math.nan), "heading", "must be finite"),
            (dict(entry_point=[0.0]), "entry_point", "must be a list of 2 numbers"),
            (dict(name=None), "name", "must be a string"),
        ],
    )
    def test_rules(self, kwargs, path, rule):
        args = dict(entry_point=(0.0, 1.0), heading=0.0, speed=1.0) | kwargs
        with pytest.raises(ScenarioError) as info:
            Target(**args)
        assert paths(info.value) == [path]
        assert rule in info.value.problems[0].rule


class TestCoverageSettings:
    def test_defaults(self):
        c = CoverageSettings()
        assert (c.boundary_step, c.model, c.geometry) == (None, "paper", "ray")
        assert CoverageSettings(1).boundary_step == 1.0

    def test_all_problems(self):
        with pytest.raises(ScenarioError) as info:
            CoverageSettings(boundary_step=-1, model="uniform", geometry=None)
        assert paths(info.value) == ["boundary_step", "model", "geometry"]


# ---------------------------------------------------------------- scenario


class TestScenario:
    def test_fields_and_defaults(self):
        sc = basic_scenario()
        assert [s.name for s in sc.sensors] == ["sensor1", "east", "sensor3"]
        assert [t.name for t in sc.targets] == ["target1"]
        assert isinstance(sc.sensors, tuple) and isinstance(sc.targets, tuple)
        assert sc.k == 2 and sc.k_partial == 2
        assert sc.coverage == CoverageSettings(0.1, "paper", "ray")
        assert sc.boundary_step == pytest.approx(0.1) and sc.side == 10.0
        assert sc.positions.shape == (3, 2) and sc.radii.shape == (3,)
        np.testing.assert_array_equal(sc.positions[1], [8.0, 2.0])
        np.testing.assert_array_equal(sc.radii, [1.5, 1.5, 2.0])
        assert sc.n_sensors == 3 and sc.n_targets == 1
        assert sc.name == "" and sc.description == ""

    @pytest.mark.parametrize(("k", "expected"), [(1, 1), (2, 2), (5, 2)])
    def test_k_partial_default(self, k, expected):
        assert basic_scenario(k=k).k_partial == expected

    def test_frozen(self):
        sc = basic_scenario()
        with pytest.raises(dataclasses.FrozenInstanceError):
            sc.k = 4  # type: ignore[misc]

    def test_equality_hash_replace(self):
        a, b = basic_scenario(), basic_scenario()
        assert a == b and hash(a) == hash(b)
        c = a.replace(k=3)
        assert c.k == 3 and c != a and a.k == 2
        assert c.replace(k=2) == a
        with pytest.raises(ScenarioError):
            a.replace(k=0)

    def test_require_k_sensors(self):
        sc = basic_scenario(k=3)
        sc.require_k_sensors()  # 3 sensors: fine
        with pytest.raises(ScenarioError) as info:
            basic_scenario(k=4).require_k_sensors()
        (p,) = info.value.problems
        assert p.path == "k" and p.rule == "must be <= the number of sensors (N=3)"

    def test_explicit_boundary_step(self):
        sc = basic_scenario(coverage=CoverageSettings(0.25, "isotropic", "chord"))
        assert sc.coverage == CoverageSettings(0.25, "isotropic", "chord")
        with pytest.raises(ScenarioError) as info:
            basic_scenario(coverage=CoverageSettings(0.3))
        assert paths(info.value) == ["coverage.boundary_step"]
        with pytest.raises(ScenarioError):
            basic_scenario(coverage=CoverageSettings(20.0))  # more than the side

    def test_corner_targets(self):
        ok = Target((0.0, 0.0), math.pi / 4, 0.5)
        basic_scenario(targets=[ok, Target((10, 10), -2.0, 0.5), Target((10, 0), 2.0, 0.5)])
        for heading in (0.0, math.pi / 2, -math.pi / 4, math.pi):
            with pytest.raises(ScenarioError) as info:
                basic_scenario(targets=[Target((0.0, 0.0), heading, 0.5)])
            assert paths(info.value) == ["targets[0].heading"]

    def test_entry_tolerance(self):
        basic_scenario(targets=[Target((1e-10, 5.0), 0.0, 0.5)])
        basic_scenario(targets=[Target((10.0 + 1e-10, 5.0), math.pi, 0.5)])
        with pytest.raises(ScenarioError):
            basic_scenario(targets=[Target((1e-6, 5.0), 0.0, 0.5)])
        with pytest.raises(ScenarioError):
            basic_scenario(targets=[Target((-1.0, 5.0), 0.0, 0.5)])

    def test_every_cross_problem_in_one_error(self):
        ws = Workspace(10.0, [[[2, 2], [3, 2], [3, 3], [2, 3]]])
        sensors = [
            Sensor((2.5, 2.5), 1.0),  # inside the obstacle
            Sensor((3.1, 2.5), 1.0, platform=Platform.square(0.5)),  # platform overlaps
            Sensor((11, 5), 1.0, name="a"),  # outside S
            Sensor((5, 5), 1.0, v_max=1.0, omega_max=1.0, name="a"),  # duplicate name
        ]
        targets = [
            Target((5, 5), 0.0, 0.5),  # not on the boundary
            Target((0, 5), math.pi, 0.5),  # heading out of S
            Target((0, 5), 0.0, 1.5),  # too fast
        ]
        with pytest.raises(ScenarioError) as info:
            Scenario(ws, sensors, targets, k=2, k_partial=3, coverage=CoverageSettings(0.3))
        assert sorted(paths(info.value)) == sorted(
            [
                "k_partial",
                "sensors[0].position",
                "sensors[1].platform",
                "sensors[2].position",
                "sensors[3].name",
                "targets[0].entry_point",
                "targets[1].heading",
                "targets[2].speed",
                "coverage.boundary_step",
            ]
        )
        assert "V_p,max > V_tau,max" in rules_at(info.value, "targets[2].speed")[0]

    def test_wrong_types(self):
        with pytest.raises(ScenarioError) as info:
            Scenario(
                workspace="ws",
                sensors=[Sensor((1, 1), 1), "s"],
                targets=5,
                k=2.0,
                coverage={},
                name=None,
            )
        assert paths(info.value) == [
            "workspace",
            "sensors[1]",
            "targets",
            "k",
            "coverage",
            "name",
        ]

    def test_needs_a_sensor(self):
        with pytest.raises(ScenarioError) as info:
            Scenario(Workspace(10), [])
        assert str(info.value.problems[0]) == "sensors: at least one sensor is required"

    def test_static_sensors_without_targets(self):
        sc = Scenario(Workspace(4), [Sensor((1, 1), 1)], k=1)
        assert sc.n_targets == 0 and sc.coverage.boundary_step == pytest.approx(0.04)

    def test_scenario_problems_tolerates_none(self):
        s = Sensor((11.0, 5.0), 1.0, v_max=1.0, omega_max=1.0, name="s")
        t = Target((5.0, 5.0), 0.0, 2.0, name="t")
        got = scenario_problems(10.0, [None], [None, s], [t, None], None)
        # speed is not checked because a sensor is missing
        assert [p.path for p in got] == ["sensors[1].position", "targets[0].entry_point"]
        assert scenario_problems(None, [], [s], [t], CoverageSettings(0.3)) == []
        assert scenario_problems(None, [], None, None, None) == []


# ---------------------------------------------------------------- properties

# integer grid points: distinct hull vertices are at least 1 apart
_clouds = arrays(
    np.float64,
    st.tuples(st.integers(3, 12), st.just(2)),
    elements=st.integers(-10, 10).map(float),
)


@settings(max_examples=60, deadline=None)
@given(_clouds)
def test_convex_hull_passes_in_both_orientations(points):
    hull = shapely.MultiPoint(points).convex_hull
    if not isinstance(hull, shapely.Polygon) or hull.area < 1e-6:
        return
    v = np.asarray(hull.exterior.coords)[:-1]
    assert geometry.convex_polygon_problems(v, tol=1e-12 * 20**2) == []
    assert geometry.convex_polygon_problems(v[::-1], tol=1e-12 * 20**2) == []
    assert Obstacle(v[::-1]).polygon.area == pytest.approx(hull.area)


@settings(max_examples=60, deadline=None)
@given(
    st.floats(0.01, 5),
    st.tuples(st.floats(-100, 100), st.floats(-100, 100)),
    st.floats(-10, 10),
)
def test_placed_platform_is_a_rigid_motion(side, position, heading):
    p = Platform.square(side)
    w = p.placed(position, heading)
    # distances between vertices and to the reference point are preserved
    d_body = np.linalg.norm(p.array[:, None] - p.array[None], axis=-1)
    d_world = np.linalg.norm(w[:, None] - w[None], axis=-1)
    np.testing.assert_allclose(d_world, d_body, atol=1e-9)
    np.testing.assert_allclose(
        np.linalg.norm(w - np.asarray(position), axis=1), p.circumradius, rtol=1e-9
    )
    # orientation is kept (a rotation, not a reflection)
    assert geometry.polygon_signed_area(w) == pytest.approx(side**2, rel=1e-9)


def test_pickle_and_copy():
    import copy
    import pickle

    sc = basic_scenario()
    _ = sc.workspace.obstacles[0].polygon  # cached shapely geometry travels too
    assert pickle.loads(pickle.dumps(sc)) == sc
    assert copy.deepcopy(sc) == sc


# --------------------------------------------------------------------------
# GameConfig: each field's rule declared beside it


def test_game_config_rules_are_declared_beside_the_fields():
    from mpsensor.errors import ScenarioError
    from mpsensor.scenario import GAME_KEYS, GameConfig, PolicyName, game_problems
    from mpsensor.scenario.rules import Integer, Number, OneOf, Rule, Separation

    fields = {f.name: f.metadata["rule"] for f in dataclasses.fields(GameConfig)}
    assert all(isinstance(rule, Rule) for rule in fields.values())
    # the [game] keys are the fields, in order, but the one given inside `placement`
    assert GAME_KEYS == tuple(name for name in fields if name != "placement_min_separation")
    assert isinstance(fields["placement_min_separation"], Separation)
    assert fields["dt"] == Number(gt=0) and fields["capture_radius"] == Number(gt=0, optional=True)
    assert fields["mpc_horizon"] == Integer(ge=1, le=200)
    assert fields["policy"] == OneOf(enum=PolicyName)
    # None is accepted exactly where the default is None
    for f in dataclasses.fields(GameConfig):
        assert f.metadata["rule"].optional == (f.default is None), f.name
    # the one generic check: every problem at once, grammar "name: rule, got value"
    with pytest.raises(ScenarioError) as info:
        GameConfig(dt=-1, p_detect=3, seed=-4, mpc_horizon=201, policy="x", t_max=None)
    assert [str(p) for p in info.value.problems] == [
        "dt: must be > 0, got -1.0",
        "t_max: must not be None, got None",
        "p_detect: must be <= 1, got 3.0",
        "seed: must be >= 0, got -4",
        'policy: must be one of "faithful", "reward", "static", got \'x\'',
        "mpc_horizon: must be <= 200, got 201",
    ]
    problems, out = game_problems({"replan_interval": "1", "bogus": 1})
    assert [p.path for p in problems] == ["replan_interval", "bogus"] and out == {
        "replan_interval": None
    }
    assert "unknown key (allowed: dt, t_max, " in problems[1].rule
