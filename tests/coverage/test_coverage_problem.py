"""Tests of mpsensor.coverage.CoverageProblem: the record, its batch form, the named limit."""

from __future__ import annotations

import numpy as np
import pytest

from mpsensor.coverage import (
    LIMIT,
    CoverageProblem,
    CoverageSettings,
    coverage_gain,
    track_coverage,
    track_coverage_gradient,
)
from mpsensor.errors import InvalidArgumentError, ScenarioError
from mpsensor.scenario import resolve_boundary_step

L = 10.0
POS = np.array([[1.0, 2.0], [4.5, 6.0], [8.0, 3.5], [6.0, 9.5], [3.0, 4.0]])
RADII = np.array([1.5, 1.0, 2.0, 0.7, 1.2])
CASES = [(m, g) for m in ("paper", "isotropic") for g in ("ray", "chord")]


# ---------------------------------------------------------------- validation, once


@pytest.mark.parametrize(
    "args, argument, rule",
    [
        ((-1.0, RADII, 2), "side", "must be > 0"),
        ((L, [1.0, -2.0], 2), "radii[1]", "must be > 0"),
        ((L, [[1.0]], 2), "radii", "must be a number or a non-empty 1-d array"),
        ((L, RADII, 0), "k", "must be >= 1"),
        ((L, RADII, 1.5), "k", "must be an integer"),
        ((L, RADII, 2, {"boundary_step": 0.5}), "settings", "must be a CoverageSettings"),
        ((L, RADII, 2, CoverageSettings(0.3)), "boundary_step", "must divide side"),
    ],
)
def test_construction_errors_name_the_field(args, argument, rule):
    with pytest.raises(InvalidArgumentError) as err:
        CoverageProblem(*args)
    assert err.value.argument == argument
    assert f"{argument}: {rule}" in str(err.value) and ", got " in str(err.value)


def test_the_record_is_frozen_and_its_radii_read_only():
    problem = CoverageProblem(L, RADII, 2, CoverageSettings(0.5))
    with pytest.raises(AttributeError):
        problem.k = 3  # type: ignore[misc]
    assert isinstance(problem.radii, np.ndarray)
    with pytest.raises(ValueError):
        problem.radii[0] = 5.0
    assert problem.n_sensors == 5 and problem.boundary_step == 0.5
    assert CoverageProblem(L, 1.5, 1).n_sensors is None


def test_settings_are_stored_resolved():
    problem = CoverageProblem(L, RADII, 2)
    assert problem.settings == CoverageSettings(L / 100)
    assert problem.boundary_step == L / 100 and not problem.is_limit
    assert len(problem.intercepts.points) == 400


def test_per_call_arguments_are_checked():
    problem = CoverageProblem(L, RADII, 2, CoverageSettings(0.5))
    with pytest.raises(InvalidArgumentError, match="positions: must have 5 rows"):
        problem.value(POS[:3])
    with pytest.raises(InvalidArgumentError, match="configurations: must have shape"):
        problem.values(POS)
    with pytest.raises(InvalidArgumentError, match="configurations: must be finite"):
        problem.values(np.full((2, 5, 2), np.nan))
    with pytest.raises(InvalidArgumentError, match="sensor: must be < the number"):
        problem.gain(POS, 5, [[1.0, 1.0]])


# ---------------------------------------------------------------- exact equalities


@pytest.mark.parametrize("model, geometry", CASES)
def test_value_is_track_coverage_exactly(model, geometry):
    settings = CoverageSettings(0.5, model, geometry)
    problem = CoverageProblem(L, RADII, 2, settings)
    assert problem.value(POS) == track_coverage(POS, RADII, L, 2, coverage=settings)
    one = CoverageProblem(L, 1.2, 1, settings)  # one radius for any number of sensors
    for n in (1, 3, 5):
        assert one.value(POS[:n]) == track_coverage(POS[:n], 1.2, L, 1, coverage=settings)


@pytest.mark.parametrize("model, geometry", CASES)
@pytest.mark.parametrize("k", [1, 2, 3])
def test_batch_values_equal_the_single_values_exactly(model, geometry, k):
    rng = np.random.default_rng(k)
    conf = rng.uniform(-1.0, L + 1.0, (7, len(RADII), 2))
    problem = CoverageProblem(L, RADII, k, CoverageSettings(0.5, model, geometry))
    batch = problem.values(conf)
    assert batch.shape == (7,)
    np.testing.assert_array_equal(batch, [problem.value(c) for c in conf])
    np.testing.assert_array_equal(problem.values(conf[:0]), np.empty(0))


def test_batch_values_in_several_blocks_and_at_the_limit():
    rng = np.random.default_rng(9)
    conf = rng.uniform(-1.0, L + 1.0, (40, 5, 2))
    for step in (2.5, 0.05):  # several configurations a block; one a block
        for geometry in ("ray", "chord"):
            problem = CoverageProblem(L, RADII, 2, CoverageSettings(step, geometry=geometry))
            expected = [problem.value(c) for c in conf]
            np.testing.assert_array_equal(problem.values(conf), expected)
    limit = CoverageProblem(L, RADII, 2, CoverageSettings(LIMIT))
    np.testing.assert_array_equal(limit.values(conf[:2]), [limit.value(c) for c in conf[:2]])


@pytest.mark.parametrize("model, geometry", CASES)
def test_gradient_matches_central_differences(model, geometry):
    settings = CoverageSettings(0.1, model, geometry)
    problem = CoverageProblem(L, RADII, 2, settings)
    pos = POS + 0.0123  # away from ties
    value, grad = problem.gradient(pos)
    assert value == pytest.approx(problem.value(pos), abs=1e-14)
    h = 1e-6
    fd = np.zeros_like(pos)
    for i in range(len(pos)):
        for j in range(2):
            step = np.zeros_like(pos)
            step[i, j] = h
            fd[i, j] = (problem.value(pos + step) - problem.value(pos - step)) / (2 * h)
    np.testing.assert_allclose(grad, fd, rtol=0, atol=2e-5)
    assert np.abs(grad).max() > 1e-3  # the check is not vacuous
    np.testing.assert_array_equal(
        grad, track_coverage_gradient(pos, RADII, L, 2, coverage=settings).gradient
    )


def test_gain_is_the_difference_of_values():
    problem = CoverageProblem(L, RADII, 2, CoverageSettings(0.5))
    cands = np.array([[5.0, 5.0], [0.5, 9.0], POS[1]])
    gain = problem.gain(POS, 1, cands)
    np.testing.assert_array_equal(
        gain, coverage_gain(POS, RADII, L, 2, 1, cands, coverage=problem.settings)
    )
    moved = np.repeat(POS[None], len(cands), axis=0)
    moved[:, 1] = cands
    np.testing.assert_allclose(gain, problem.values(moved) - problem.value(POS), atol=1e-12)


# ---------------------------------------------------------------- the named limit


def test_the_limit_has_its_own_name():
    assert CoverageSettings("limit").boundary_step is LIMIT
    assert CoverageSettings(LIMIT) == CoverageSettings("limit") != CoverageSettings()
    assert resolve_boundary_step(L, LIMIT) is LIMIT
    assert resolve_boundary_step(L, None) == L / 100  # None: only the default step
    assert str(LIMIT) == "limit"


def test_the_limit_is_the_limit_of_the_steps():
    limit = CoverageProblem(L, RADII, 2, CoverageSettings(LIMIT))
    assert limit.is_limit and limit.boundary_step is LIMIT
    fine = CoverageProblem(L, RADII, 2, CoverageSettings(0.001)).value(POS)
    assert limit.value(POS) == pytest.approx(fine, abs=2e-4)
    assert limit.value(POS) != CoverageProblem(L, RADII, 2).value(POS)


@pytest.mark.parametrize("method", ["gradient", "gain", "profile", "intercepts"])
def test_the_limit_refuses_what_needs_a_step(method):
    problem = CoverageProblem(L, RADII, 2, CoverageSettings(LIMIT))
    calls = {
        "gradient": lambda: problem.gradient(POS),
        "gain": lambda: problem.gain(POS, 0, [[1.0, 1.0]]),
        "profile": lambda: problem.profile(POS),
        "intercepts": lambda: problem.intercepts,
    }
    with pytest.raises(InvalidArgumentError) as err:
        calls[method]()
    assert err.value.argument == "boundary_step" and "got 'limit'" in str(err.value)


def test_the_limit_samples_the_continuous_perimeter():
    limit = CoverageProblem(L, RADII, 1, CoverageSettings(LIMIT))
    est = limit.montecarlo(POS, 100_000, 4)
    assert abs(est.estimate - limit.value(POS)) < 4 * est.stderr


def test_a_scenario_stores_a_step_not_the_limit():
    from mpsensor.scenario import Scenario, Sensor, Workspace

    with pytest.raises(ScenarioError, match="coverage.boundary_step"):
        Scenario(Workspace(L), [Sensor((5.0, 5.0), 1.0)], coverage=CoverageSettings(LIMIT), k=1)


@pytest.mark.parametrize(
    "module", ["problem", "verbs", "report", "intercepts", "cones", "measures", "discrete"]
)
def test_docstring_examples_of_the_submodules_run(module):
    import doctest
    import importlib

    mod = importlib.import_module(f"mpsensor.coverage.{module}")
    failures, _ = doctest.testmod(mod)
    assert failures == 0


def test_placement_problem_holds_one_coverage_problem():
    from mpsensor.placement import PlacementProblem
    from mpsensor.scenario import Workspace

    problem = PlacementProblem(Workspace(L), tuple(RADII), 2, boundary_step=0.5)
    cover = problem.coverage_problem
    assert isinstance(cover, CoverageProblem) and cover is problem.coverage_problem
    assert (cover.side, cover.k, cover.settings) == (L, 2, problem.coverage)
    np.testing.assert_array_equal(cover.radii, RADII)
    conf = np.random.default_rng(1).uniform(0, L, (4, 5, 2))
    np.testing.assert_array_equal(problem.objectives(conf), [problem.objective(c) for c in conf])
    assert problem.objective(POS) == track_coverage(POS, RADII, L, 2, coverage=problem.coverage)
