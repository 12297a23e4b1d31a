"""Tests of issue 11: placement that never loses to a baseline, ends at a
local maximum of the exact objective, reports stacked sensors, and writes
the placed scenario back as TOML.

Independent references: finite differences of ``track_coverage`` for the
analytic gradient; ``track_coverage`` itself (not the refinement's
``coverage_gain``) for the local-maximum check, with step lengths that are
not the refinement's own; the baselines called on their own; ``tomllib``
and ``load_scenario`` for the written files.
"""

from __future__ import annotations

import glob
import math
import tomllib

import numpy as np
import pytest
from conftest import ROOT

from mpsensor._casadi import check_solver_options
from mpsensor.cli import main
from mpsensor.control import UnicycleMPC
from mpsensor.coverage import (
    LIMIT,
    CoverageSettings,
    coverage_gain,
    track_coverage,
    track_coverage_gradient,
)
from mpsensor.errors import InvalidArgumentError, ScenarioError
from mpsensor.io import dumps_scenario, load_scenario, parse_scenario, write_scenario
from mpsensor.placement import (
    NLPSettings,
    PlacementProblem,
    feasibility,
    place_scenario,
    refine_exact,
    solve_placement,
    stacked_pairs,
)
from mpsensor.placement.baselines import CandidateGains, free_grid
from mpsensor.scenario import GameConfig, Obstacle, Platform, Scenario, Sensor, Target, Workspace

SC2 = str(ROOT / "problems" / "scenario2.toml")

#: 8 directions and steps from 1e-3 L to 1e-1 L that are not the refinement's
#: own steps (PATTERN_STEPS), plus its two ends.
DIRECTIONS = [(math.cos(a), math.sin(a)) for a in np.arange(8) * math.pi / 4]
STEPS = (1e-3, 1.7e-3, 4.3e-3, 8.9e-3, 0.0155, 0.0377, 0.0611, 0.1)


def _worst_move_gain(problem, positions):
    """Largest exact gain of moving one sensor by one of the test moves that
    keeps every constraint, by ``track_coverage`` from scratch."""
    base = problem.objective(positions)
    worst = -np.inf
    for i in range(problem.n_sensors):
        for d in DIRECTIONS:
            for s in STEPS:
                moved = positions.copy()
                moved[i] += s * problem.side * np.asarray(d)
                if feasibility(problem, moved) > 0:
                    continue
                worst = max(worst, problem.objective(moved) - base)
    return worst


LOCAL_MAX_PROBLEMS = {
    "box, no separation": PlacementProblem(Workspace(10.0), (1.5, 1.0, 1.2, 1.0), 2, 0.25),
    "obstacles, platforms, disjoint": PlacementProblem(
        Workspace(10.0, [Obstacle([[4.0, 4.0], [6.0, 4.0], [6.0, 6.0], [4.0, 6.0]])]),
        (1.5, 1.0, 1.0, 1.25),
        2,
        0.25,
        min_separation="disjoint",
        platforms=Platform.square(0.5),
    ),
    "k = 3, separation 1 m, obstacle": PlacementProblem(
        Workspace(12.0, [Obstacle([[2.0, 7.0], [5.0, 7.0], [3.5, 9.5]])]),
        (2.0, 1.5, 1.5, 1.0, 1.0),
        3,
        0.3,
        min_separation=1.0,
    ),
    "isotropic, chord": PlacementProblem(
        Workspace(10.0), (1.5, 1.5, 1.0), 2, 0.25, model="isotropic", geometry="chord"
    ),
}


@pytest.mark.parametrize("name", sorted(LOCAL_MAX_PROBLEMS))
def test_default_placement_is_a_local_maximum_of_the_exact_objective(name):
    problem = LOCAL_MAX_PROBLEMS[name]
    res = solve_placement(problem, rng=0, n_starts=2)
    assert res.feasible and res.stats.extra["certified"]
    assert _worst_move_gain(problem, res.positions) <= 1e-4


def test_the_nlp_alone_is_not_a_local_maximum_and_the_refinement_fixes_it():
    # the property above can fail: the surrogate's optimum is not the exact one
    problem = LOCAL_MAX_PROBLEMS["box, no separation"]
    res = solve_placement(problem, rng=0, n_starts=1, nlp=NLPSettings(constructive=False))
    start = np.array([[2.0, 2.5], [7.0, 3.0], [5.0, 8.0], [1.0, 7.0]])
    rough = solve_placement(problem, method="lattice").positions
    for x in (start, rough):
        before = _worst_move_gain(problem, x)
        ref = refine_exact(problem, x)
        assert before > 1e-4  # not a local maximum
        assert ref.certified and ref.objective >= problem.objective(x)
        assert _worst_move_gain(problem, ref.positions) <= 1e-4
    assert res.stats.extra["refined_from"] <= res.objective


NEVER_BELOW = {
    "scenario2 box": PlacementProblem.from_scenario(load_scenario(SC2), k=2),
    "obstacle field, stacking": PlacementProblem(
        Workspace(10.0, [Obstacle([[3.0, 3.0], [6.0, 3.0], [6.0, 5.0], [3.0, 5.0]])]),
        (1.0,) * 6,
        2,
        0.25,
    ),
    "dense, N = 12": PlacementProblem(Workspace(20.0), (2.5,) * 12, 2, 0.5),
}


@pytest.mark.parametrize("name", sorted(NEVER_BELOW))
def test_the_nlp_is_never_below_a_constructive_baseline(name):
    problem = NEVER_BELOW[name]
    for seed in (0, 1):
        res = solve_placement(problem, rng=seed, n_starts=1)
        for m in ("lloyd", "boundary", "lattice", "greedy"):
            base = solve_placement(problem, method=m, rng=seed)
            if base.feasible:
                assert res.objective >= base.objective - 1e-12, (m, seed)


def test_stacked_sensors_are_reported_and_a_separation_removes_them():
    # four r = 1 disks in a 10 m square with k = 2: the greedy stacks them in pairs
    problem = PlacementProblem(Workspace(10.0), (1.0,) * 4, 2, 0.25)
    res = solve_placement(problem, method="greedy")
    assert res.stacked and all(i < j for i, j in res.stacked)
    d = [np.linalg.norm(res.positions[i] - res.positions[j]) for i, j in res.stacked]
    assert max(d) < 0.1
    assert "near-coincident" in res.message and "min_separation" in res.message
    apart = solve_placement(
        PlacementProblem(Workspace(10.0), (1.0,) * 4, 2, 0.25, min_separation="disjoint"),
        method="greedy",
    )
    assert apart.stacked == () and "near-coincident" not in apart.message
    # the rule itself: closer than 0.1 of the smaller radius
    p = np.array([[1.0, 1.0], [1.05, 1.0], [5.0, 5.0], [5.0, 5.2]])
    two = PlacementProblem(Workspace(10.0), (1.0, 0.6, 1.0, 1.0), 2, 0.25)
    assert stacked_pairs(two, p) == ((0, 1),)


def test_cli_place_reports_stacking(capsys, tmp_path):
    path = tmp_path / "four.toml"
    sc = Scenario(Workspace(10.0), tuple(Sensor((1.0 + i, 5.0), 1.0) for i in range(4)), k=2)
    write_scenario(path, sc)
    assert main(["place", str(path), "--method", "greedy"]) == 0
    err = capsys.readouterr().err  # a warning: on stderr, through the logger (-q keeps it)
    assert "warning: greedy: sensors" in err and "stacked" in err and "--separation" in err
    assert main(["place", str(path), "-q", "--method", "greedy"]) == 0
    assert "stacked" in capsys.readouterr().err
    assert main(["place", str(path), "--method", "greedy", "--separation", "disjoint"]) == 0
    assert "stacked" not in capsys.readouterr().err


# ---------------------------------------------------------------- the exact gradient


@pytest.mark.parametrize("geometry", ["ray", "chord"])
@pytest.mark.parametrize("model", ["paper", "isotropic"])
@pytest.mark.parametrize("k", [1, 2, 3])
def test_exact_gradient_matches_finite_differences(geometry, model, k):
    rng = np.random.default_rng(k)
    kw = dict(coverage=CoverageSettings(0.25, model, geometry))
    for _ in range(4):
        pos = rng.uniform(-1.0, 11.0, (5, 2))  # disks partly outside S too
        radii = rng.uniform(0.5, 2.5, 5)
        value, grad = track_coverage_gradient(pos, radii, 10.0, k, **kw)
        assert value == pytest.approx(track_coverage(pos, radii, 10.0, k, **kw), abs=1e-15)
        for i in range(5):
            for j in range(2):
                fds = []
                for h in (1e-7, 1e-8):  # the second for points near a kink
                    up, down = pos.copy(), pos.copy()
                    up[i, j] += h
                    down[i, j] -= h
                    diff = track_coverage(up, radii, 10.0, k, **kw) - track_coverage(
                        down, radii, 10.0, k, **kw
                    )
                    fds.append(diff / (2 * h))
                assert min(abs(grad[i, j] - fd) for fd in fds) <= 1e-6 + 1e-4 * abs(grad[i, j])


def test_gradient_needs_a_step():
    with pytest.raises(InvalidArgumentError) as err:
        track_coverage_gradient([[1.0, 1.0]], 1.0, 10.0, 1, coverage=CoverageSettings(LIMIT))
    assert err.value.argument == "boundary_step"


def test_candidate_gains_equal_coverage_gain():
    problem = PlacementProblem.from_scenario(load_scenario(SC2), k=2)
    cand = free_grid(problem, 21)
    table = CandidateGains(problem, cand)
    rng = np.random.default_rng(0)
    pos = rng.uniform(0.0, 10.0, (4, 2))
    radii = np.asarray(problem.radii)
    for k in (1, 2, 3):
        mine = table.gains(pos, radii[:4], k, float(radii[4]))
        base = track_coverage(pos, radii[:4], 10.0, k, coverage=problem.coverage)
        for c in rng.choice(len(cand), 12, replace=False):
            moved = np.vstack([pos, cand[c]])
            ref = track_coverage(moved, radii, 10.0, k, coverage=problem.coverage) - base
            assert mine[c] == pytest.approx(ref, abs=1e-12)
    # and coverage_gain agrees (a sensor parked far away: its cone is empty)
    parked = np.vstack([pos, [[-1e4, -1e4]]])
    far = coverage_gain(parked, radii, 10.0, 2, 4, cand, coverage=problem.coverage)
    shift = track_coverage(parked, radii, 10.0, 2, coverage=problem.coverage) - track_coverage(
        pos, radii[:4], 10.0, 2, coverage=problem.coverage
    )
    np.testing.assert_allclose(
        table.gains(pos, radii[:4], 2, float(radii[4])), far + shift, atol=1e-12
    )


# ---------------------------------------------------------------- arguments


@pytest.mark.parametrize(
    "kwargs, argument",
    [
        (dict(smoothing=(-1.0,)), "smoothing"),
        (dict(smoothing=()), "smoothing"),
        (dict(smoothing=(0.1, 0.5)), "smoothing"),
        (dict(smoothing=(1.0, math.nan)), "smoothing"),
        (dict(smoothing="1.0"), "smoothing"),
        (dict(max_tracks=0), "max_tracks"),
        (dict(max_tracks=10**6, n_headings=4096), "max_tracks"),
        (dict(n_headings=0), "n_headings"),
        (dict(n_starts=10**6), "n_starts"),
        (dict(constructive="yes"), "constructive"),
        (dict(progress=3), "progress"),
        (dict(options={"compiler": "rm -rf /tmp/x"}), "options"),
        (dict(options={"jit_options": {"compiler": "sh -c 'touch /tmp/x'"}}), "options"),
        (dict(options={"jit": True, "jit_options": {"flags": ["-O2; touch /tmp/x"]}}), "options"),
    ],
)
def test_bad_nlp_arguments_are_rejected_before_solving(kwargs, argument):
    problem = PlacementProblem(Workspace(10.0), (1.0, 1.2), 2, 0.5)
    nlp_keys = {"constructive", "n_headings", "max_tracks", "smoothing"}
    settings = {k: kwargs.pop(k) for k in list(kwargs) if k in nlp_keys}
    with pytest.raises(InvalidArgumentError) as err:
        solve_placement(problem, **kwargs, nlp=NLPSettings(**settings) if settings else None)
    assert err.value.argument.split("[")[0] == argument


def test_solver_options_keep_plain_values_and_allowed_compilers():
    opts = {"max_iter": 5, "jit": False, "jit_options": {"compiler": "gcc", "flags": ["-O1"]}}
    assert check_solver_options("options", opts, trusted=True) == opts
    with pytest.raises(InvalidArgumentError, match="jit_options"):  # not without the switch
        check_solver_options("options", opts, trusted=False)
    assert check_solver_options("options", None) == {}
    with pytest.raises(InvalidArgumentError):
        check_solver_options("options", {"qpsol_options": {"compiler": "bash"}}, trusted=True)


def test_mpc_rejects_a_compiler_command():
    with pytest.raises(InvalidArgumentError) as err:
        UnicycleMPC(1.0, 2.0, solver_options={"compiler": "touch /tmp/mpsensor-pwned"})
    assert err.value.argument.split("[")[0] == "solver_options"


def test_progress_is_reported():
    problem = PlacementProblem(Workspace(10.0), (1.0, 1.2), 2, 0.5)
    calls = []
    solve_placement(problem, rng=0, n_starts=1, progress=lambda d, t: calls.append((d, t)))
    assert calls and calls[-1][0] == calls[-1][1]
    calls.clear()
    solve_placement(problem, method="greedy", progress=lambda d, t: calls.append((d, t)))
    assert calls[-1] == (2, 2)


# ---------------------------------------------------------------- [game] placement


def _without_game() -> str:
    """Scenario 2 as TOML with no [game] table (to append one)."""
    return dumps_scenario(load_scenario(SC2).replace(game=GameConfig()))


def test_game_placement_table_with_a_separation(tmp_path):
    text = _without_game()
    path = tmp_path / "s.toml"
    path.write_text(text + '\n[game]\nplacement = { method = "greedy", min_separation = 1.5 }\n')
    sc = load_scenario(path)
    assert sc.game.placement == "greedy" and sc.game.placement_min_separation == 1.5
    placed = place_scenario(sc)  # the method comes from the caller, the separation from the file
    pos = placed.scenario.positions
    d = np.linalg.norm(pos[:, None] - pos[None], axis=2)[np.triu_indices(5, 1)]
    assert placed.used and d.min() >= 1.5 - 1e-6
    # the round trip keeps it, and "disjoint" is accepted
    assert load_scenario(write_scenario(tmp_path / "b.toml", sc)) == sc
    assert GameConfig(placement="ipopt", placement_min_separation="disjoint").given() == {
        "placement": "ipopt",
        "placement_min_separation": "disjoint",
    }


@pytest.mark.parametrize(
    "placement, path",
    [
        ('{ method = "greedy", min_separation = -1.0 }', "game.placement.min_separation"),
        ('{ method = "greedy", min_separation = "far" }', "game.placement.min_separation"),
        ("{ min_separation = 1.0 }", "game.placement.method"),
        ('{ method = "newton" }', "game.placement.method"),
        ('{ method = "greedy", spacing = 1.0 }', "game.placement.spacing"),
    ],
)
def test_bad_game_placement_tables_are_scenario_errors(tmp_path, placement, path):
    file = tmp_path / "bad.toml"
    file.write_text(_without_game() + f"\n[game]\nplacement = {placement}\n")
    with pytest.raises(ScenarioError) as err:
        load_scenario(file)
    assert path in {p.path for p in err.value.problems}


# ---------------------------------------------------------------- TOML round trip


@pytest.mark.parametrize("path", sorted(glob.glob(str(ROOT / "problems" / "*.toml"))))
def test_every_problem_file_round_trips(path):
    sc = load_scenario(path)
    text = dumps_scenario(sc)
    assert parse_scenario(tomllib.loads(text)) == sc


def test_round_trip_of_every_kind_of_value(tmp_path):
    sc = Scenario(
        Workspace(7.5, [Obstacle([[1.0, 1.0], [2.0, 1.0], [1.5, 2.0]], name='rock "A"\\')]),
        (
            Sensor(
                (0.1 + 1e-13, 3.3),
                1.0 / 3.0,
                heading=-0.1,
                name="s\u00e9 1",
                platform=Platform([[-0.2, -0.1], [0.3, 0.0], [-0.2, 0.1]]),
                v_max=1.0,
                omega_max=2.5,
            ),
            Sensor((6.0, 6.0), 0.7, name="s\t2"),
        ),
        (Target((0.0, 2.0), 0.3, 0.4, t0=1.25, name="t\u007f"),),
        k=2,
        name="all",
        description="line one\nline two",
        game=GameConfig(
            dt=0.1,
            t_max=9.0,
            placement="sqp",
            placement_min_separation=0.25,
            seed=3,
            policy="static",
            controller="mpc",
            map_cell=0.4,
            mpc_horizon=7,
            mpc_period=0.3,
            coverage_update_interval=5.0,
            final_rearrangement=True,
            coverage_objective="area",
        ),
    )
    assert load_scenario(write_scenario(tmp_path / "all.toml", sc)) == sc


def test_place_write_scenario_then_coverage_gives_the_same_value(capsys, tmp_path):
    out = tmp_path / "placed.toml"
    assert main(["place", SC2, "--method", "greedy", "--k", "2", "--write-scenario", str(out)]) == 0
    text = capsys.readouterr().out
    placed_value = float(text.split("greedy", 1)[1].split()[0])
    assert "positions (greedy" in text and "     1  sensor1" in text  # 1-based numbers
    assert main(["coverage", str(out), "--k", "2"]) == 0
    cov = capsys.readouterr().out
    value = float(next(line for line in cov.splitlines() if line.startswith("P_S^2")).split()[1])
    assert value == pytest.approx(placed_value, abs=5e-6)
    sc = load_scenario(out)
    assert sc.game.placement is None  # already placed
    res = solve_placement(PlacementProblem.from_scenario(sc, k=2), method="greedy")
    assert sc.positions.tolist() == res.positions.tolist()
    # every other command reads it
    assert main(["decompose", str(out)]) == 0


def test_write_scenario_refuses_a_non_scenario(tmp_path):
    with pytest.raises(InvalidArgumentError):
        dumps_scenario({"k": 2})
    assert not (tmp_path / "x.toml").exists()


def test_refinement_stops_at_the_global_maximum(monkeypatch):
    # 8 boundary sensors with L / (2 r) = 2 give P_S^2 = 1 (App. B/C): no move
    # can raise it, so neither the sweeps nor the global moves run
    import mpsensor.placement.refine as refine

    problem = PlacementProblem(Workspace(10.0), (2.5,) * 8, 2, boundary_step=0.1)
    start = solve_placement(problem, method="boundary").positions
    assert problem.objective(start) >= refine.GLOBAL_MAX

    def no_call(*args, **kwargs):
        raise AssertionError("searched past the global maximum")

    monkeypatch.setattr(refine, "_sweep", no_call)
    monkeypatch.setattr(refine, "_global_move", no_call)
    res = refine_exact(problem, start)
    assert res.certified and res.objective >= refine.GLOBAL_MAX
    np.testing.assert_array_equal(res.positions, start)


def test_seedless_starts_are_computed_once_and_equal_a_fresh_layout():
    from mpsensor.placement.baselines import BASELINES
    from mpsensor.placement.multistart import _SEEDLESS_STARTS, _layout

    problem = PlacementProblem(Workspace(10.0), (1.0, 1.3, 0.7), 2, boundary_step=0.5)
    for method in _SEEDLESS_STARTS:
        fresh = BASELINES[method](problem, initial=None, options={}, rng=None).positions
        cached = _layout(problem, method)
        np.testing.assert_array_equal(cached, fresh)
        assert _layout(problem, method) is cached  # built once
        assert not cached.flags.writeable  # a start may not change the cache
    res = solve_placement(problem, rng=0, n_starts=1, nlp=NLPSettings(smoothing=(1.0,)))
    assert res.positions.flags.writeable


def test_refinement_reports_values_that_bound_its_result():
    # on_value: the exact value of the climb so far after each gradient phase,
    # non-decreasing, from the start's value up to (at most) the result's; a
    # report only (the same refinement without it)
    problem = PlacementProblem(Workspace(10.0), (2.0, 2.0, 1.5), 2, boundary_step=0.5)
    start = np.array([[2.0, 2.0], [5.0, 6.0], [8.0, 3.0]])
    seen: list[float] = []
    res = refine_exact(problem, start, on_value=seen.append)
    plain = refine_exact(problem, start)
    assert res.positions.tobytes() == plain.positions.tobytes()
    assert len(seen) >= 2 and np.all(np.diff(seen) >= 0)
    assert seen[0] > res.initial_objective  # the first gradient phase climbed
    assert seen[-1] <= res.objective
    with pytest.raises(InvalidArgumentError, match="on_value: must be a callable"):
        refine_exact(problem, start, on_value=3)
