"""Tests of issue 23: the compass gains kept per placement
(``mpsensor.placement.memo.GainMemo``) change no bit.

The reference is ``CoverageProblem.gain`` on every candidate; the refinement
with the memo is compared with the refinement whose memo computes every
candidate (its ``plan`` returns all of them).
"""

from __future__ import annotations

import numpy as np
import pytest

from mpsensor.placement import PlacementProblem, refine_exact
from mpsensor.placement import memo as memo_module
from mpsensor.placement.refine import COARSE_STEPS, PATTERN_STEPS, _offsets
from mpsensor.scenario import Obstacle, Workspace


def _bits(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a, dtype=float).tobytes()


def _problems() -> dict[str, PlacementProblem]:
    box = Workspace(10.0)
    field = Workspace(12.0, [Obstacle([[4.0, 4.0], [8.0, 4.0], [6.0, 7.0]])])
    return {
        "ray": PlacementProblem(box, (1.0, 1.25, 1.5, 1.0), 2, boundary_step=0.1),
        "chord": PlacementProblem(
            field, (1.8,) * 5, 2, boundary_step=0.3, model="isotropic", geometry="chord"
        ),
    }


@pytest.mark.parametrize("name", ["ray", "chord"])
def test_subset_gains_are_bit_identical(name):
    """A candidate's gain does not depend on which others share the call."""
    problem = _problems()[name]
    cover = problem.coverage_problem
    rng = np.random.default_rng(4)
    lo, hi = problem.position_bounds()
    for _ in range(3):
        x = rng.uniform(lo, hi, size=(problem.n_sensors, 2))
        i = int(rng.integers(problem.n_sensors))
        cand = x[i] + _offsets(problem.side, PATTERN_STEPS)
        full = cover.gain(x, i, cand)
        for size in (2, 3, 56, 200):
            sub = np.sort(rng.choice(len(cand), size, replace=False))
            assert _bits(cover.gain(x, i, cand[sub])) == _bits(full[sub])


def test_memo_reuses_the_coarse_gains_on_the_same_placement():
    problem = _problems()["ray"]
    cover = problem.coverage_problem
    x = np.array([[2.0, 2.0], [8.0, 2.5], [5.0, 8.0], [3.0, 6.0]])
    memo = memo_module.GainMemo(cover)
    coarse = x[1] + _offsets(problem.side, COARSE_STEPS)
    full = x[1] + _offsets(problem.side, PATTERN_STEPS)
    assert _bits(memo.gain(x, 1, coarse)) == _bits(cover.gain(x, 1, coarse))
    assert _bits(memo.gain(x, 1, full)) == _bits(cover.gain(x, 1, full))
    assert memo.hits == len(coarse)  # every coarse step is one of the full steps
    y = x.copy()
    y[0] += 0.01  # another placement: nothing is reused
    assert _bits(memo.gain(y, 1, full)) == _bits(cover.gain(y, 1, full))
    assert memo.hits == len(coarse)


@pytest.mark.parametrize("name", ["ray", "chord"])
def test_refinement_with_the_memo_is_bit_identical(name, monkeypatch):
    problem = _problems()[name]
    rng = np.random.default_rng(11)
    lo, hi = problem.position_bounds()
    x = rng.uniform(lo + 1.0, hi - 1.0, size=(problem.n_sensors, 2))
    new = refine_exact(problem, x, global_moves=False, max_evaluations=60)
    with monkeypatch.context() as m:
        m.setattr(memo_module.GainMemo, "plan", lambda self, x, i, cand: np.arange(len(cand)))
        ref = refine_exact(problem, x, global_moves=False, max_evaluations=60)
    assert new.evaluations > new.gradient_steps + 1  # compass sweeps ran
    assert _bits(new.positions) == _bits(ref.positions)
    assert new.objective == ref.objective
