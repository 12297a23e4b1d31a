"""The numpy surrogate skipping far pairs (mpsensor.placement.pairs) against CasADi's."""

from __future__ import annotations

import numpy as np
import pytest

from mpsensor.placement import NLPSettings, PlacementProblem, solve_placement
from mpsensor.placement.nlp import _Surrogate
from mpsensor.placement.pairs import CUTOFF, PairSurrogate
from mpsensor.placement.problem import (
    move_violation,
    sensor_violations,
    sensor_violations_many,
)
from mpsensor.scenario import Obstacle, Workspace


def _problems() -> list[PlacementProblem]:
    tri = Obstacle([[4.0, 4.0], [8.0, 4.0], [6.0, 7.0]])
    return [
        PlacementProblem(Workspace(10.0), (1.5, 1.0, 1.0), 2, boundary_step=0.25),
        PlacementProblem(Workspace(40.0), (3.0,) * 4, 1, boundary_step=1.0),
        PlacementProblem(
            Workspace(12.0, [tri]),
            (1.8,) * 3,
            2,
            boundary_step=0.2,
            model="isotropic",
            geometry="chord",
        ),
    ]


@pytest.mark.parametrize("problem", _problems(), ids=["paper", "sparse", "chord"])
@pytest.mark.parametrize("smoothing", [1.0, 0.35])
def test_value_and_gradient_match_casadi(problem, smoothing):
    import casadi as ca

    sur = _Surrogate(problem, 8, 400)
    grad = ca.Function("g", [sur.x, sur.p], [sur.value, ca.gradient(sur.value, sur.x)])
    ev = PairSurrogate(sur.tracks, problem.radii, problem.k, problem.geometry == "chord")
    rng = np.random.default_rng(7)
    for _ in range(3):
        x = rng.uniform(0.0, problem.side, 2 * problem.n_sensors)
        v0, g0 = grad(x, sur.params(smoothing))
        v1, g1 = ev.evaluate(x, *sur.params(smoothing))
        assert v1 == pytest.approx(float(v0), abs=1e-12)
        np.testing.assert_allclose(g1, np.asarray(g0).ravel(), rtol=0, atol=1e-11)


def test_far_pairs_are_skipped_and_the_last_point_is_kept():
    problem = _problems()[1]  # L = 40 m, r = 3 m: most tracks miss each disk by far
    sur = _Surrogate(problem, 8, 400)
    ev = PairSurrogate(sur.tracks, problem.radii, problem.k, False)
    x = np.array([10.0, 10.0, 30.0, 10.0, 10.0, 30.0, 30.0, 30.0])
    ev.value(x, *sur.params(0.35))
    assert 0 < ev.pairs < 0.6 * len(sur.tracks) * problem.n_sensors
    ev.gradient(x, *sur.params(0.35))  # the same point: no second pass
    assert ev.evaluations == 1
    assert CUTOFF >= 25.0  # exp(-25) ~ 1e-11: skipped hits are negligible


def test_far_pairs_setting_solves_the_same_placement_value():
    problem = _problems()[0]
    settings = {"constructive": False, "n_headings": 8, "max_tracks": 400}
    fast = solve_placement(problem, rng=3, n_starts=2, nlp=NLPSettings(**settings))
    slow = solve_placement(problem, rng=3, n_starts=2, nlp=NLPSettings(**settings, far_pairs=True))
    assert fast.feasible and slow.feasible
    assert fast.objective == pytest.approx(slow.objective, abs=1e-6)


def test_far_pairs_must_be_a_bool():
    with pytest.raises(Exception, match="far_pairs: must be True or False"):
        NLPSettings(far_pairs="yes")


def test_sensor_violations_many_is_each_placement_s():
    problem = PlacementProblem(
        Workspace(10.0, [Obstacle([[3.0, 3.0], [6.0, 3.0], [6.0, 5.0]])]),
        (1.0, 1.5, 1.0),
        2,
        boundary_step=0.5,
        min_separation=2.0,
    )
    xs = np.random.default_rng(1).uniform(-1.0, 11.0, (20, 3, 2))
    many = sensor_violations_many(problem, xs)
    assert many.shape == (20, 3) and np.any(many > 0) and np.any(many == 0)
    for x, row in zip(xs, many, strict=True):
        np.testing.assert_array_equal(row, sensor_violations(problem, x))
        # an independent code path: each sensor's own move onto where it is
        own = [move_violation(problem, x, i, x[i][None])[0] for i in range(3)]
        np.testing.assert_allclose(row, own, rtol=0, atol=1e-12)


def test_callback_buffers_give_the_evaluators_numbers_exactly():
    """The copy-free ``eval_buffer`` path: value and Jacobian through CasADi
    equal ``-scale`` times the evaluator's own, to the last bit."""
    import casadi as ca

    from mpsensor.placement.pairs import surrogate_callback

    problem = _problems()[0]
    sur = _Surrogate(problem, 8, 400)
    ev = PairSurrogate(sur.tracks, problem.radii, problem.k, False)
    f = surrogate_callback(ev, 2.5)
    X, P = ca.MX.sym("x", 2 * problem.n_sensors), ca.MX.sym("p", 2)
    fg = ca.Function("fg", [X, P], [f(X, P), ca.jacobian(f(X, P), X)])
    ref = PairSurrogate(sur.tracks, problem.radii, problem.k, False)
    x = np.random.default_rng(3).uniform(0.0, problem.side, 2 * problem.n_sensors)
    p = np.asarray(sur.params(0.35), dtype=float)
    v, g = fg(x, p)
    v0, g0 = ref.evaluate(x, *p)
    assert float(v) == -2.5 * v0
    assert np.array_equal(np.asarray(g).ravel(), -2.5 * g0)
    assert ev.evaluations == 1  # value and gradient from one pass
