"""The funnel (shortest path inside a channel) and the exact pursuit path."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
import shapely

from mpsensor.channel import plan_pursuit_path
from mpsensor.channel.waypoints import _length, funnel_waypoints
from mpsensor.decomposition import decompose
from mpsensor.scenario import Obstacle, Workspace

WS = Workspace(10.0, [Obstacle([[4.0, 1.0], [6.0, 1.0], [6.0, 9.0], [4.0, 9.0]])])


def _in_free(dec, wps):
    # the package's padding (1e-9 perimeter): the cells' vertices carry the
    # decomposition's 1e-9 L rounding, and the funnel bends at them
    pad = 1e-9 * dec.configuration_space.length
    return dec.free_space.buffer(pad).covers(shapely.LineString(wps))


@pytest.mark.parametrize("method", ["slab", "sweep"])
def test_funnel_over_the_wall_bends_at_its_two_corners(method):
    dec = decompose(WS, None, 1.0, method=method)
    a, b = np.array([2.0, 8.0]), np.array([8.0, 8.0])
    cells = nx.shortest_path(dec.graph, *(int(c) for c in dec.locate(np.array([a, b]))))
    wps = funnel_waypoints(dec, cells, a, b)
    # the fewest-cells channel goes over or under the wall: its two corners
    y = 9.0 if wps[1, 1] > 5.0 else 1.0
    np.testing.assert_allclose(wps[1:3], [[4.0, y], [6.0, y]], atol=1e-8)
    assert _length(wps) == pytest.approx(2 * np.hypot(2.0, y - 8.0) + 2.0, rel=1e-8)
    assert _in_free(dec, wps)


def test_funnel_is_the_straight_line_when_the_channel_allows_it():
    dec = decompose(Workspace(10.0), None, 1.0, [[[0.0, 5.0], [10.0, 5.0]]])
    a, b = np.array([1.0, 1.0]), np.array([9.0, 9.0])
    c0, cf = (int(c) for c in dec.locate(np.array([a, b])))
    wps = funnel_waypoints(dec, nx.shortest_path(dec.graph, c0, cf), a, b)
    np.testing.assert_allclose(wps, [a, b])


def test_exact_path_is_the_closed_form_and_no_longer_than_the_default():
    # around the 2 x 8 wall from (2, 5) to (8, 5): over a corner pair, length
    # 2 * hypot(2, 4) + 2 (independent of the cells; the cells carry 1e-9 rounding)
    lengths = []
    for method in ("slab", "sweep"):
        dec = decompose(WS, None, 1.0, method=method)
        ex = plan_pursuit_path(dec, [2.0, 5.0], [8.0, 5.0], exact=True)
        old = plan_pursuit_path(dec, [2.0, 5.0], [8.0, 5.0])
        assert _in_free(dec, ex.waypoints)
        assert ex.length <= old.length + 1e-12
        lengths.append(ex.length)
    np.testing.assert_allclose(lengths, 2 * np.hypot(2.0, 4.0) + 2.0, rtol=1e-8)


def test_reflex_chords_keep_the_funnel_out_of_a_poking_corner():
    # one x-monotone, non-convex cell: the floor bends up to (5, 1)
    from mpsensor.channel.funnel import funnel, reflex_chords

    cell = shapely.Polygon([(0, 0), (5, 1), (10, 0), (10, 10), (0, 10)])
    a, b = np.array([0.5, 0.3]), np.array([9.5, 0.3])
    chords = reflex_chords(cell, a[0], b[0])
    assert chords == [((5.0, 10.0), (5.0, 1.0))]
    wps = funnel(a, b, chords, 1e-12)
    np.testing.assert_allclose(wps, [a, [5.0, 1.0], b])
    assert cell.buffer(1e-12).covers(shapely.LineString(wps))
    # walking west the chord is reversed; a convex cell has none
    assert reflex_chords(cell, b[0], a[0]) == [((5.0, 1.0), (5.0, 10.0))]
    assert reflex_chords(shapely.box(0, 0, 10, 10), 0.5, 9.5) == []


def test_exact_path_leaves_no_gap_between_touching_obstacles():
    # two boxes sharing the edge y = 5 and one box standing on the wall y = 0:
    # shrinking the C-obstacles would open a hair-wide gap along each contact
    ws = Workspace(
        10.0,
        [
            Obstacle([[3, 2], [5, 2], [5, 5], [3, 5]]),
            Obstacle([[3, 5], [5, 5], [5, 8], [3, 8]]),
            Obstacle([[7, 0], [8, 0], [8, 3], [7, 3]]),
        ],
    )
    for method in ("slab", "sweep"):
        dec = decompose(ws, None, 1.0, method=method)
        around = plan_pursuit_path(dec, [1.0, 5.0], [9.0, 5.0], exact=True)
        assert around.length == pytest.approx(np.hypot(2, 3) + 2 + 5, rel=1e-9)
        over = plan_pursuit_path(dec, [6.0, 1.0], [9.0, 1.0], exact=True)
        np.testing.assert_allclose(over.waypoints, [[6, 1], [7, 3], [8, 3], [9, 1]], atol=1e-9)
        assert _in_free(dec, around.waypoints) and _in_free(dec, over.waypoints)


@pytest.mark.parametrize("bad", [1, "yes", None])
def test_exact_must_be_a_bool(bad):
    from mpsensor.channel import PlanIteration

    dec = decompose(WS, None, 1.0)
    with pytest.raises(ValueError, match="exact: must be True or False"):
        plan_pursuit_path(dec, [2.0, 5.0], [8.0, 5.0], exact=bad)
    with pytest.raises(ValueError, match="exact: must be True or False"):
        PlanIteration(exact=bad)


def test_exact_interception_reaches_the_fixed_point_as_the_path_shortens():
    # target east of the wall moving north at 0.3 m/s: the path over the top
    # corners (4, 9), (6, 9) shortens as it moves; the interception time solves
    # t = hypot(2, 4) + 2 + hypot(2, 4 - 0.3 t) (v_max = 1)
    from scipy.optimize import brentq

    from mpsensor.channel import PlanIteration, plan_interception

    t_star = brentq(lambda t: np.hypot(2, 4) + 2 + np.hypot(2, 4 - 0.3 * t) - t, 1.0, 20.0)
    for method in ("slab", "sweep"):
        dec = decompose(WS, None, 1.0, method=method)
        plan = plan_interception(
            dec,
            [2.0, 5.0, 0.0],
            1.0,
            2.0,
            [8.0, 5.0],
            [0.0, 0.3],
            iteration=PlanIteration(exact=True),
        )
        assert str(plan.status) == "optimal"
        assert plan.time == pytest.approx(t_star, rel=1e-5)
        np.testing.assert_allclose(plan.point, [8.0, 5.0 + 0.3 * t_star], rtol=1e-5)


@pytest.mark.parametrize("method", ["slab", "sweep"])
def test_clearance_moves_the_bends_off_the_corners_inside_free_space(method):
    dec = decompose(WS, None, 1.0, method=method)
    wall = shapely.box(4.0, 1.0, 6.0, 9.0)
    ex = plan_pursuit_path(dec, [2.0, 5.0], [8.0, 5.0], exact=True)
    off = plan_pursuit_path(dec, [2.0, 5.0], [8.0, 5.0], exact=True, clearance=0.5)
    assert len(off.waypoints) == len(ex.waypoints) == 4
    gaps = [wall.distance(shapely.Point(p)) for p in off.waypoints[1:-1]]
    np.testing.assert_allclose(gaps, 0.5, atol=1e-7)  # the cells carry 1e-9 L rounding
    assert _in_free(dec, off.waypoints)
    assert ex.length < off.length < ex.length + 2.0
    # a wall 0.2 m below the top of C: the full offset leaves C, a halved one fits
    ws = Workspace(10.0, [Obstacle([[4.0, 1.0], [6.0, 1.0], [6.0, 9.8], [4.0, 9.8]])])
    dec = decompose(ws, None, 1.0, method=method)
    tight = plan_pursuit_path(dec, [2.0, 5.0], [8.0, 9.5], exact=True, clearance=0.5)
    assert _in_free(dec, tight.waypoints)
    gaps = [shapely.box(4, 1, 6, 9.8).distance(shapely.Point(p)) for p in tight.waypoints[1:-1]]
    assert all(0.0 < g < 0.5 for g in gaps)


def test_clearance_must_be_finite_and_not_negative():
    from mpsensor.channel import PlanIteration

    dec = decompose(WS, None, 1.0)
    for bad in (-0.1, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="clearance"):
            plan_pursuit_path(dec, [2.0, 5.0], [8.0, 5.0], clearance=bad)
        with pytest.raises(ValueError, match="clearance"):
            PlanIteration(clearance=bad)
