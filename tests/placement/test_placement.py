"""Tests of mpsensor.placement (eq. 3.2).

Independent references: the exact objective re-evaluated with the slow
``method="cone_union"`` and by Monte Carlo; shapely for platform/obstacle
overlap; plain numpy for box and separation; the exact sampled-track
fraction for the surrogate's zero-smoothing limit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from conftest import ROOT

from mpsensor.coverage import CoverageSettings, track_coverage, track_coverage_montecarlo
from mpsensor.io import load_scenario
from mpsensor.placement import (
    FEASIBILITY_TOL,
    NLPSettings,
    PlacementProblem,
    _sample_tracks,
    smoothed_coverage,
    solve_placement,
)
from mpsensor.scenario import Obstacle, Platform, Workspace
from mpsensor.status import Status

OBSTACLE = [[4.0, 4.0], [6.0, 4.0], [6.0, 6.0], [4.0, 6.0]]


def _problem(**kw):
    args = dict(
        workspace=Workspace(10.0, [Obstacle(OBSTACLE)]),
        radii=(1.5, 1.0, 1.0, 1.25),
        k=2,
        boundary_step=0.25,
        min_separation="disjoint",
        platforms=Platform.square(0.5),
    )
    args.update(kw)
    return PlacementProblem(**args)


def _check_feasible(problem, pos):
    tol = FEASIBILITY_TOL * problem.side
    assert np.all(pos >= -tol) and np.all(pos <= problem.side + tol)
    sep = problem.separation_matrix()
    if sep is not None:
        for i in range(len(pos)):
            for j in range(i + 1, len(pos)):
                assert np.linalg.norm(pos[i] - pos[j]) >= sep[i, j] - tol
    for i, p in enumerate(pos):
        plat = problem.platforms[i] if problem.platforms else None
        body = shapely.Polygon(plat.placed(p, 0.0)) if plat is not None else shapely.Point(p)
        for obs in problem.workspace.obstacles:
            assert body.intersection(shapely.Polygon(obs.array)).area <= 1e-9
        square = shapely.box(0, 0, problem.side, problem.side).buffer(tol)
        assert square.covers(body)  # the platform lies in S (configuration space)


@pytest.mark.parametrize(
    "method", ["ipopt", "sqp", "boundary", "lattice", "lloyd", "greedy", "differential_evolution"]
)
def test_every_method_returns_a_feasible_rescored_placement(method):
    problem = _problem()
    opts = {"maxiter": 5, "popsize": 5} if method == "differential_evolution" else None
    res = solve_placement(problem, method=method, rng=1, n_starts=2, options=opts)
    assert res.positions.shape == (4, 2)
    if res.status is Status.INFEASIBLE:  # baselines may not satisfy the constraints
        assert method in ("boundary", "lattice", "lloyd", "greedy") and res.max_violation > 0
        return
    assert res.feasible
    _check_feasible(problem, res.positions)
    # re-scored exactly: equal to an independent evaluation (App. D cone union)
    ref = track_coverage(
        res.positions, problem.radii, 10.0, 2, coverage=CoverageSettings(0.25), method="cone_union"
    )
    assert res.objective == pytest.approx(ref, abs=1e-12)
    assert res.stats.wall_time > 0 and res.method == method


def test_nlp_objective_agrees_with_monte_carlo():
    problem = _problem()
    res = solve_placement(problem, rng=0, n_starts=1)
    mc = track_coverage_montecarlo(
        res.positions,
        problem.radii,
        10.0,
        2,
        n_tracks=100_000,
        rng=4,
        coverage=CoverageSettings(0.25),
    )
    assert abs(res.objective - mc.estimate) < 4 * mc.stderr


def test_nlp_beats_random_starts():
    # seeded (rng=0): unseeded, the random start of n_starts=1 changes from
    # run to run and wins on some seeds (3, 7, 8 of 0-10), so the placement
    # changed between runs.  For a given seed JIT and CasADi's VM give the same
    # margins (seeds 0-10); the margin is >= 0.127 on seeds 0-21 (JIT), so the
    # 0.02 asserted holds for both
    problem = _problem(min_separation=None, platforms=None, workspace=Workspace(10.0))
    rng = np.random.default_rng(3)
    for _ in range(3):
        x0 = rng.uniform(0, 10, (4, 2))
        res = solve_placement(problem, initial=x0, n_starts=1, rng=0)
        assert res.objective > problem.objective(x0) + 0.02
        assert res.status.ok


def test_total_two_coverage_reached_when_n_is_the_boundary_count():
    # L / (2 r) = 2 is an integer: 4 * 2 = 8 boundary sensors give P_S^2 = 1.
    problem = PlacementProblem(Workspace(10.0), (2.5,) * 8, 2, boundary_step=0.1)
    res = solve_placement(problem, rng=0)
    assert res.objective >= 0.999


def test_warm_started_resolve_does_not_get_worse():
    problem = _problem()
    first = solve_placement(problem, rng=2, n_starts=2)
    again = solve_placement(problem, initial=first.positions, n_starts=1)
    assert again.objective >= first.objective - 1e-12
    assert again.feasible


def test_infeasible_separation_is_a_status_not_an_exception():
    # 30 disjoint disks of radius 2 cannot fit in a 10 m square
    problem = PlacementProblem(
        Workspace(10.0), (2.0,) * 30, 2, boundary_step=0.5, min_separation="disjoint"
    )
    res = solve_placement(
        problem, rng=0, n_starts=1, nlp=NLPSettings(constructive=False, smoothing=(1.0,))
    )
    assert res.status is Status.INFEASIBLE
    assert res.max_violation > 0 and not res.feasible
    assert "violation" in res.message
    assert np.all(np.isfinite(res.positions))


def test_iteration_limit_is_reported():
    problem = _problem(min_separation=None)
    res = solve_placement(
        problem, rng=0, n_starts=1, options={"max_iter": 1}, nlp=NLPSettings(smoothing=(1.0,))
    )
    assert res.status is Status.LIMIT_REACHED
    assert "Maximum_Iterations_Exceeded" in res.message
    res = solve_placement(
        problem,
        method="sqp",
        rng=0,
        n_starts=1,
        options={"max_iter": 1},
        nlp=NLPSettings(smoothing=(1.0,)),
    )
    assert res.status is Status.LIMIT_REACHED


def test_surrogate_converges_to_the_sampled_exact_value():
    problem = PlacementProblem(Workspace(10.0), (1.5, 1.0, 1.2), 2, boundary_step=0.5)
    pos = np.array([[3.0, 3.0], [5.0, 6.0], [7.0, 4.0]])
    tracks, stride = _sample_tracks(problem, 64, 10**9)
    assert stride == 1
    # independent: the exact fraction of the same sample tracks hit >= k times
    b, u = tracks[:, :2], tracks[:, 2:4]
    v = pos[None, :, :] - b[:, None, :]
    along = np.einsum("tij,tj->ti", v, u)
    dist = np.where(
        along >= 0,
        np.abs(v[..., 0] * u[:, None, 1] - v[..., 1] * u[:, None, 0]),
        np.linalg.norm(v, axis=2),
    )
    sampled = np.mean((dist <= np.array(problem.radii)).sum(axis=1) >= 2)
    errs = [
        abs(smoothed_coverage(problem, pos, s, n_headings=64, max_tracks=10**9) - sampled)
        for s in (1.0, 0.3, 0.1, 0.03, 0.01)
    ]
    assert all(a >= b - 1e-3 for a, b in zip(errs, errs[1:], strict=False))
    assert errs[-1] < 3e-3
    # and the sampled value approximates the exact P_S^k (heading quadrature)
    assert sampled == pytest.approx(problem.objective(pos), abs=5e-3)


def test_surrogate_gradient_is_finite_at_degenerate_points():
    import casadi as ca

    from mpsensor.placement import _Surrogate

    problem = PlacementProblem(Workspace(10.0), (1.0, 1.0), 2, boundary_step=0.5)
    sur = _Surrogate(problem, 8, 500)
    grad = ca.Function("g", [sur.x, sur.p], [ca.gradient(sur.value, sur.x)])
    b = sur.tracks[0, :2]
    for pos in ([b, b], [[0.0, 0.0], [0.0, 0.0]], [[10.0, 10.0], [5.0, 5.0]]):
        for s in (1.0, 1e-3):
            g = np.asarray(grad(np.ravel(pos), sur.params(s)))
            assert np.all(np.isfinite(g))


def test_nlp_beats_area_coverage_on_scenario2():
    sc = load_scenario(ROOT / "problems" / "scenario2.toml")
    problem = PlacementProblem.from_scenario(sc, k=2)
    nlp = solve_placement(problem, rng=0)
    lloyd = solve_placement(problem, method="lloyd", rng=0)
    assert nlp.objective > lloyd.objective + 0.05


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(k=5), "k: must be <= the number of sensors"),
        (dict(radii=(1.0, -1.0)), "radii[1]: must be > 0"),
        (dict(min_separation=-1.0), "min_separation: must be >= 0"),
        (
            dict(min_separation="disjiont"),
            "min_separation: must be a distance >= 0 (metres), 'disjoint' or None, got 'disjiont'",
        ),
        (dict(boundary_step=0.3), "boundary_step: must divide"),
        (dict(model="flat"), "model: must be one of"),
        (dict(platforms=(Platform.square(0.5),) * 3), "platforms: must be one Platform or 4"),
    ],
)
def test_bad_problems_raise(kwargs, message):
    with pytest.raises(ValueError) as err:
        _problem(**kwargs)
    assert message in str(err.value)


def test_bad_solve_arguments_raise():
    problem = _problem()
    with pytest.raises(ValueError, match="method: must be one of"):
        solve_placement(problem, method="newton")
    with pytest.raises(ValueError, match="initial: must be a finite array of shape"):
        solve_placement(problem, initial=np.zeros((3, 2)))


def test_deterministic_for_a_seed():
    problem = _problem()
    a = solve_placement(problem, rng=5, n_starts=3)
    b = solve_placement(problem, rng=5, n_starts=3)
    np.testing.assert_array_equal(a.positions, b.positions)
    assert math.isclose(a.objective, b.objective)


def test_solving_leaves_the_working_directory_clean(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    problem = PlacementProblem(Workspace(10.0), (1.0, 1.3, 0.7), 2, boundary_step=0.5)
    solve_placement(problem, rng=0, n_starts=1, nlp=NLPSettings(smoothing=(1.0,)))
    assert list(tmp_path.iterdir()) == []


def test_greedy_breaks_ties_instead_of_stacking():
    # 50 sensors, k = 2: after ~40 sensors no single one adds a double
    # detection; ties must not all go to the first candidate
    problem = PlacementProblem(Workspace(100.0), (5.0,) * 50, 2, boundary_step=2.0)
    res = solve_placement(problem, method="greedy")
    assert len(np.unique(np.round(res.positions, 9), axis=0)) >= 20
    assert res.objective > 0.9
    # with disjoint disks, no two sensors share a place
    problem = PlacementProblem(
        Workspace(10.0), (1.0,) * 6, 2, boundary_step=0.1, min_separation="disjoint"
    )
    res = solve_placement(problem, method="greedy")
    assert res.feasible and len(np.unique(np.round(res.positions, 9), axis=0)) == 6


def test_unknown_solver_option_is_a_clear_error():
    problem = PlacementProblem(Workspace(10.0), (1.0, 1.1), 2, boundary_step=0.5)
    with pytest.raises(ValueError, match="options: not accepted by ipopt"):
        solve_placement(
            problem, n_starts=1, initial=[[2.0, 2.0], [6.0, 6.0]], options={"no_such_option": 1}
        )


def test_ipopt_options_that_start_with_print_reach_ipopt(capfd):
    # IPOPT's print_level (and print_timing_statistics, ...) went to CasADi,
    # which rejected it: "options: not accepted by ipopt: Unknown option"
    problem = PlacementProblem(Workspace(10.0), (1.0, 1.1), 2, boundary_step=0.5)
    one = NLPSettings(smoothing=(1.0,), constructive=False, parallel=False)
    kw = dict(n_starts=1, initial=[[2.0, 2.0], [6.0, 6.0]], nlp=one)
    capfd.readouterr()
    solve_placement(problem, options={"max_iter": 3, "print_level": 5}, **kw)
    out = capfd.readouterr().out
    assert "iter    objective" in out  # IPOPT's own iteration table
    res = solve_placement(problem, options={"print_time": True, "max_iter": 3}, **kw)  # CasADi's
    out = capfd.readouterr().out
    assert res.feasible and "nlp_grad_f" in out and "iter    objective" not in out


def test_differential_evolution_budget_is_a_limit_not_optimal():
    problem = PlacementProblem(Workspace(10.0), (1.0, 1.1), 2, boundary_step=0.5)
    res = solve_placement(
        problem, method="differential_evolution", rng=0, options={"maxiter": 2, "popsize": 4}
    )
    assert res.status is Status.LIMIT_REACHED and res.feasible


def test_placements_keep_platforms_inside_the_square():
    problem = PlacementProblem(
        Workspace(10.0), (1.5, 1.5, 1.5), 2, boundary_step=0.5, platforms=Platform.square(1.0)
    )
    res = solve_placement(problem, rng=0, n_starts=2)
    assert np.all(res.positions >= 0.5 - 1e-6) and np.all(res.positions <= 9.5 + 1e-6)
    boundary = solve_placement(problem, method="boundary")
    assert boundary.status is Status.INFEASIBLE  # centres on the perimeter: platforms stick out


# ---------------------------------------------------------------- records and tables


def test_every_placement_method_has_exactly_one_solver():
    from mpsensor.placement import BASELINES, METHODS, NLP_METHODS
    from mpsensor.scenario import PlacementMethod

    assert set(BASELINES) | set(NLP_METHODS) == set(PlacementMethod)
    assert not set(BASELINES) & set(NLP_METHODS)
    assert all(isinstance(m, PlacementMethod) for m in (*BASELINES, *NLP_METHODS))
    assert METHODS == tuple(m.value for m in PlacementMethod)


def test_problem_stores_the_vocabularies_as_enums():
    from mpsensor.scenario import CoverageModel, CoverageSettings, TrackGeometry

    a = _problem(model="isotropic", geometry="chord")
    b = _problem(model=CoverageModel.ISOTROPIC, geometry=TrackGeometry.CHORD)
    assert a.model is CoverageModel.ISOTROPIC and a.geometry is TrackGeometry.CHORD
    assert a == b and hash(a) == hash(b)
    assert a.coverage == CoverageSettings(0.25, "isotropic", "chord")


def test_result_is_a_solver_result_with_keyword_only_core():
    from mpsensor.placement import PlacementResult
    from mpsensor.scenario import PlacementMethod
    from mpsensor.status import SolverResult

    res = solve_placement(_problem(), method="lattice")
    assert isinstance(res, SolverResult) and res.ok
    assert res.method is PlacementMethod.LATTICE
    with pytest.raises(TypeError):
        PlacementResult(res.positions, 0.5, float("nan"), "lattice", 0.0, Status.OPTIMAL)


def test_the_nlp_is_built_once_per_problem_and_settings():
    from mpsensor.placement.nlp import _get_nlp
    from mpsensor.scenario import PlacementMethod

    problem = PlacementProblem(Workspace(10.0), (1.0, 1.1), 2, boundary_step=0.5)
    a = _get_nlp(problem, PlacementMethod.IPOPT, {}, 8, 200)
    assert _get_nlp(problem, PlacementMethod.IPOPT, {}, 8, 200) is a
    assert _get_nlp(problem, PlacementMethod.IPOPT, {"max_iter": 3}, 8, 200) is not a


@pytest.mark.parametrize(
    "call, argument",
    [
        (lambda: _problem(k=5), "k"),
        (lambda: _problem(radii=(1.0, -1.0)), "radii[1]"),
        (lambda: _problem(boundary_step=0.3), "boundary_step"),
        (lambda: _problem(geometry="line"), "geometry"),
        (lambda: _problem(workspace=10.0), "workspace"),
        (lambda: _problem(platforms=(Platform.square(0.5), None, None, "box")), "platforms[3]"),
        (lambda: solve_placement(_problem(), method="newton"), "method"),
        (lambda: solve_placement(_problem(), n_starts=0), "n_starts"),
        (lambda: solve_placement(_problem(), initial=np.zeros((3, 2))), "initial"),
        (lambda: solve_placement("problem"), "problem"),
        (lambda: smoothed_coverage(_problem(), np.zeros((4, 2)), 0.0), "smoothing"),
    ],
)
def test_bad_arguments_are_invalid_argument_errors_naming_the_argument(call, argument):
    from mpsensor.errors import InvalidArgumentError

    with pytest.raises(InvalidArgumentError) as err:
        call()
    assert err.value.argument == argument


def test_rejected_solver_option_names_options():
    from mpsensor.errors import InvalidArgumentError

    problem = PlacementProblem(Workspace(10.0), (1.0, 1.1), 2, boundary_step=0.5)
    with pytest.raises(InvalidArgumentError) as err:
        solve_placement(problem, method="sqp", n_starts=1, options={"no_such_option": 1})
    assert err.value.argument == "options"


def test_differential_evolution_stopped_by_a_callback_is_a_limit():
    # a wall-clock budget (benchmarks/placement.py) stops DE through its callback
    problem = PlacementProblem(Workspace(10.0), (1.0, 1.1), 2, boundary_step=0.5)
    calls = []

    def stop_after_two(intermediate_result):
        calls.append(intermediate_result.fun)
        return len(calls) >= 2

    res = solve_placement(
        problem,
        method="differential_evolution",
        rng=0,
        options={"maxiter": 20, "popsize": 4, "callback": stop_after_two},
    )
    assert res.status is Status.LIMIT_REACHED and "callback" in res.message


def test_coarse_tracks_give_the_coarse_stages_a_lighter_surrogate(monkeypatch):
    from mpsensor.placement import nlp as nlp_module

    seen = []
    solve = nlp_module._NLP.solve

    def spy(self, x0, smoothing):
        seen.append((smoothing, self.surrogate.n_tracks))
        return solve(self, x0, smoothing)

    monkeypatch.setattr(nlp_module._NLP, "solve", spy)
    problem = PlacementProblem(Workspace(10.0), (2.0, 2.0, 2.5), 2, boundary_step=0.5)
    settings = NLPSettings(constructive=False, n_headings=8, max_tracks=320, coarse_tracks=80)
    res = solve_placement(problem, n_starts=2, rng=3, nlp=settings)
    assert res.feasible
    assert {s for s, _ in seen} == {1.0, 0.35}
    # 80 entry points: strides 2 (40 x 8 = 320 tracks) and 8 (10 x 8 = 80)
    assert {t for s, t in seen if s == 1.0} == {80}
    assert {t for s, t in seen if s == 0.35} == {320}
    assert res.stats.extra["n_tracks"] == 320  # the result's surrogate is the sharp one


def test_coarse_tracks_are_checked():
    from mpsensor.errors import InvalidArgumentError

    with pytest.raises(InvalidArgumentError, match=r"^coarse_tracks: must be >= 1, got 0$"):
        NLPSettings(coarse_tracks=0)
    problem = PlacementProblem(Workspace(10.0), (2.0,), 1, boundary_step=0.01)
    with pytest.raises(InvalidArgumentError, match="sample tracks"):  # 4,000 x 64 > MAX_TRACKS
        solve_placement(problem, nlp=NLPSettings(n_headings=64, coarse_tracks=10**9))


def test_an_infeasible_layout_names_the_constraint_it_breaks():
    """Scenario 2's boundary layout puts platforms outside S: the message says
    which constraint, not only by how much (new-user review)."""
    from mpsensor.examples import path
    from mpsensor.io import load_scenario
    from mpsensor.placement.problem import violation_parts

    sc = load_scenario(path("scenario2"))
    problem = PlacementProblem.from_scenario(sc, k=2)
    res = solve_placement(problem, method="boundary", rng=0)
    assert not res.feasible
    assert res.message.endswith(
        f"constraints violated by {res.max_violation:.3g} m: the box (a platform outside S)"
    )
    parts = violation_parts(problem, res.positions)
    assert parts["box"] > 0 and parts["box"] == max(parts.values())
