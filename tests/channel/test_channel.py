"""Channel search (3.3), rewards (3.1) and pursuit paths (3.17).

References: brute force over all simple paths (networkx.all_simple_paths)
with the same costs, Dijkstra for the A* optimum, shapely for staying in
C_free, full re-evaluation of P_S^k for the coverage gains.
"""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
import shapely

from mpsensor.channel import (
    PursuitPlan,
    cell_rewards,
    plan_detection,
    plan_interception,
    plan_pursuit_path,
    uniform_track_reward,
)
from mpsensor.coverage import CoverageProblem, track_coverage
from mpsensor.decomposition import decompose
from mpsensor.errors import InvalidArgumentError
from mpsensor.scenario import CoverageSettings, Obstacle, Platform, Workspace
from mpsensor.status import SolverResult, Status

L = 10.0
POS = np.array([[2.0, 2.0], [8.0, 2.0], [2.0, 8.0], [8.5, 8.0]])
RADII = np.array([1.5, 1.0, 1.2, 1.0])
#: the network's coverage problem (k = 2, a 0.25 m boundary step)
PROBLEM = CoverageProblem(L, RADII, 2, CoverageSettings(0.25))


TRACK = np.array([[0.0, 5.0], [10.0, 7.0]])


def _dec(tracks=(TRACK,)):
    ws = Workspace(
        L, [Obstacle([[4, 3], [6, 3], [6, 5], [4, 5]]), Obstacle([[6, 7], [7, 6], [7, 8]])]
    )
    return decompose(ws, Platform.square(0.4), 1.0, list(tracks))


def _in_free(dec, wps):
    free = dec.free_space.buffer(1e-7)
    return all(
        free.covers(shapely.LineString([a, b])) for a, b in zip(wps[:-1], wps[1:], strict=True)
    )


def test_rewards_match_full_evaluations():
    dec = _dec()
    p_r, gain = cell_rewards(dec, PROBLEM, POS, 1)
    base = track_coverage(POS, RADII, L, 2, coverage=CoverageSettings(0.25))
    for i in range(0, dec.graph.number_of_nodes(), 3):
        moved = POS.copy()
        moved[1] = dec.graph.nodes[i]["centroid"]
        assert gain[i] == pytest.approx(
            track_coverage(moved, RADII, L, 2, coverage=CoverageSettings(0.25)) - base, abs=1e-12
        )
        assert p_r[i] == (1.0 if dec.graph.nodes[i]["track"] else 0.0)


def test_detection_channel_equals_brute_force_optimum():
    dec = _dec()
    res = plan_detection(dec, PROBLEM, POS, 1)
    assert res.status is Status.OPTIMAL
    p_r, gain, r_max = res.p_r, res.gain, res.r_max
    g = dec.graph
    assert min(p_r[v] + gain[v] - gain[u] for u, v in g.edges()) <= r_max  # R_max bounds R

    def cost(path):
        return sum(
            g.edges[u, v]["distance"] + L * (r_max - (p_r[v] + gain[v] - gain[u]))
            for u, v in zip(path, path[1:], strict=False)
        )

    start = res.cells[0]
    brute = min(cost(p) for p in nx.all_simple_paths(g, start, res.goal_cell, cutoff=12))
    assert res.cost == pytest.approx(brute, rel=1e-12)
    assert g.nodes[res.goal_cell]["kind"] == "observation"
    assert _in_free(dec, res.waypoints)
    assert np.allclose(res.waypoints[0], POS[1])


def test_goal_maximizes_reward_plus_coverage():
    dec = _dec()
    res = plan_detection(dec, PROBLEM, POS, 1)
    p_r, gain = res.p_r, res.gain
    obs = dec.observation_cells()
    assert res.goal_cell in obs
    assert p_r[res.goal_cell] + gain[res.goal_cell] == pytest.approx(max(p_r[obs] + gain[obs]))


def test_without_tracks_the_goal_improves_coverage_or_stays():
    dec = _dec(tracks=())
    res = plan_detection(dec, PROBLEM, POS, 0)
    gain = res.gain
    if gain.max() > 0:
        assert gain[res.goal_cell] == pytest.approx(gain.max())
    else:
        assert res.cells == [res.goal_cell]


def test_pursuit_astar_equals_dijkstra_and_stays_in_free_space():
    dec = _dec()
    rng = np.random.default_rng(0)
    pts = rng.uniform(0.3, 9.7, (40, 2))
    ids = dec.locate(pts)
    pts = pts[ids >= 0]
    for a, b in zip(pts[::2], pts[1::2], strict=False):
        res = plan_pursuit_path(dec, a, b)
        assert res.status is Status.OPTIMAL
        c0, cf = dec.locate(np.array([a, b]))
        ref = nx.dijkstra_path_length(dec.graph, c0, cf, weight="distance")
        assert res.cost == pytest.approx(ref, rel=1e-12)
        assert _in_free(dec, res.waypoints)
        assert np.allclose(res.waypoints[0], a) and np.allclose(res.waypoints[-1], b)
        assert res.length >= np.linalg.norm(b - a) - 1e-9


def test_path_exists_iff_connected():
    # a wall of two obstacles splits the square into two components
    ws = Workspace(
        L,
        [
            Obstacle([[4.8, 0.0], [5.2, 0.0], [5.2, 5.0], [4.8, 5.0]]),
            Obstacle([[4.8, 5.0], [5.2, 5.0], [5.2, 10.0], [4.8, 10.0]]),
        ],
    )
    dec = decompose(ws, None, 1.0)
    assert nx.number_connected_components(dec.graph) == 2
    res = plan_pursuit_path(dec, [1.0, 1.0], [9.0, 9.0])
    assert res.status is Status.NO_SOLUTION and "not connected" in res.message
    assert plan_pursuit_path(dec, [1.0, 1.0], [1.0, 9.0]).status is Status.OPTIMAL
    out = plan_pursuit_path(dec, [5.0, 2.0], [1.0, 9.0])
    assert out.status is Status.NO_SOLUTION and "outside C_free" in out.message


def test_uniform_track_reward_probability():
    dec = _dec(tracks=(np.array([[0.0, 5.0], [10.0, 7.0]]), np.array([[0.0, 6.0], [10.0, 6.5]])))
    rew = uniform_track_reward(0.5)
    both = [i for i, d in dec.graph.nodes(data=True) if len(d["track"]) == 2]
    assert both and rew(dec, both[0]) == pytest.approx(0.75)
    with pytest.raises(ValueError, match="p_detect: must be <= 1"):
        uniform_track_reward(2.0)


def test_interception_line_of_sight_equals_3_16():
    from mpsensor.channel import plan_interception
    from mpsensor.interception import intercept

    dec = decompose(Workspace(L), None, 1.0)
    pose, tau0, vel = np.array([2.0, 2.0, 0.3]), np.array([8.0, 3.0]), np.array([-0.1, 0.3])
    plan = plan_interception(dec, pose, 1.0, 2.0, tau0, vel)
    ref = intercept(pose, 1.0, 2.0, tau0, vel)
    assert plan.status is Status.OPTIMAL and plan.iterations == 0
    assert plan.time == pytest.approx(float(ref.time))
    assert np.allclose(plan.point, ref.point)


def test_interception_around_an_obstacle_is_consistent():
    from mpsensor.channel import plan_interception

    ws = Workspace(L, [Obstacle([[4.0, 1.0], [6.0, 1.0], [6.0, 9.0], [4.0, 9.0]])])
    dec = decompose(ws, None, 1.0)
    pose, tau0, vel = np.array([2.0, 5.0, 0.0]), np.array([8.0, 5.0]), np.array([0.0, 0.2])
    plan = plan_interception(dec, pose, 1.0, 1e9, tau0, vel)
    assert plan.status is Status.OPTIMAL and plan.iterations >= 1
    # consistent: the pursuer covers the path at v_max exactly when the target is there
    length = np.sum(np.linalg.norm(np.diff(plan.waypoints, axis=0), axis=1))
    assert length / 1.0 == pytest.approx(plan.time, rel=1e-5)
    assert np.allclose(plan.point, tau0 + plan.time * vel, atol=1e-9)
    assert _in_free(dec, plan.waypoints)
    # and later than the obstacle-free interception
    straight = plan_interception(decompose(Workspace(L), None, 1.0), pose, 1.0, 1e9, tau0, vel)
    assert plan.time > straight.time + 1.0


def test_interception_no_solution_when_target_is_faster():
    from mpsensor.channel import plan_interception

    dec = decompose(Workspace(L), None, 1.0)
    plan = plan_interception(dec, [1.0, 1.0, 0.0], 0.5, 2.0, [5.0, 5.0], [1.0, 0.0])
    assert plan.status is Status.NO_SOLUTION


def test_planning_misuse_names_the_argument():
    from mpsensor.channel import plan_interception

    dec = _dec()
    with pytest.raises(ValueError, match="sensor: must be < the number of sensors"):
        plan_detection(dec, PROBLEM, POS, 9)
    with pytest.raises(ValueError, match="start: must be a point of shape"):
        plan_pursuit_path(dec, [5.0, 4.5, 0.0], [5.0, 4.5])
    with pytest.raises(ValueError, match="pursuer_pose: must have shape"):
        plan_interception(dec, [[5, 4, 0], [5, 4, 0]], 1.0, 2.0, [1.0, 1.0], [0.1, 0.0])
    with pytest.raises(ValueError, match="platform: must be a Platform"):
        decompose(Workspace(L), "square", 1.0)


# ---------------------------------------------------------------- records and settings


def test_the_problem_carries_the_coverage_settings():
    dec = _dec()
    chord = CoverageProblem(L, RADII, 2, CoverageSettings(boundary_step=0.25, geometry="chord"))
    res = plan_detection(dec, chord, POS, 1)
    moved = POS.copy()
    moved[1] = dec.graph.nodes[res.goal_cell]["centroid"]
    settings = CoverageSettings(boundary_step=0.25, geometry="chord")
    base = track_coverage(POS, RADII, L, 2, coverage=settings)
    assert res.gain[res.goal_cell] == pytest.approx(
        track_coverage(moved, RADII, L, 2, coverage=settings) - base, abs=1e-12
    )
    a = cell_rewards(dec, chord, POS, 1)
    assert np.array_equal(a[1], res.gain) and np.array_equal(a[0], res.p_r)
    # a record without a step uses side / 100, as a Scenario does
    default = plan_detection(dec, CoverageProblem(L, RADII, 2, CoverageSettings()), POS, 1)
    explicit = plan_detection(dec, CoverageProblem(L, RADII, 2, CoverageSettings(L / 100)), POS, 1)
    assert np.array_equal(default.gain, explicit.gain)


def test_a_coverage_problem_is_required():
    dec = _dec()
    with pytest.raises(InvalidArgumentError) as info:
        plan_detection(dec, CoverageSettings(0.25), POS, 1)
    assert info.value.argument == "problem"
    with pytest.raises(InvalidArgumentError) as info:
        cell_rewards(dec, {"boundary_step": 0.25}, POS, 1)
    assert info.value.argument == "problem"


def test_results_share_the_solver_result_core():
    dec = _dec()
    ch = plan_detection(dec, PROBLEM, POS, 1)
    assert isinstance(ch, SolverResult) and ch.ok and ch.stats.solver == "astar"
    n = dec.graph.number_of_nodes()
    assert ch.p_r.shape == ch.gain.shape == (n,) and np.isfinite(ch.r_max)
    path = plan_pursuit_path(dec, [1.0, 1.0], [9.0, 9.0])
    assert path.ok and path.p_r is None and path.gain is None and np.isnan(path.r_max)
    out = plan_pursuit_path(dec, [5.0, 4.0], [9.0, 9.0])  # inside an obstacle
    assert not out.ok and out.cells == [] and out.cost == np.inf
    plan = plan_interception(dec, [1.0, 1.0, 0.0], 1.0, 2.0, [9.0, 1.0], [0.0, 0.2])
    assert isinstance(plan, SolverResult) and plan.stats.solver == "plan_interception"
    assert plan.stats.iterations == plan.iterations
    with pytest.raises(TypeError):
        PursuitPlan(1.0, np.zeros(2), np.zeros((1, 2)), [], 0, Status.OPTIMAL, "")  # kw-only core


def test_misuse_raises_invalid_argument_errors():
    dec = _dec()
    cases = [
        (lambda: plan_detection(dec, PROBLEM, POS, 9), "sensor"),
        (lambda: plan_pursuit_path(dec, [5.0, 4.5, 0.0], [5.0, 4.5]), "start"),
        (lambda: plan_interception(dec, [5, 4], 1.0, 2.0, [1.0, 1.0], [0.1, 0.0]), "pursuer_pose"),
        (lambda: plan_interception(dec, [5, 4, 0], 1.0, 2.0, [1.0], [0.1, 0.0]), "target_position"),
        (
            lambda: plan_interception(dec, [5, 4, 0], 1, 2, [1, 1], [0.1, 0], workspace="S"),
            "workspace",
        ),
        (lambda: uniform_track_reward(1.5), "p_detect"),
    ]
    for call, name in cases:
        with pytest.raises(InvalidArgumentError) as info:
            call()
        assert info.value.argument == name
