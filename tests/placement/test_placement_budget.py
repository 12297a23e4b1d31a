"""Placement decisions that do not depend on the clock (issue 23, determinism).

The early refinement of the multistart (``EARLY_REFINE``) and
``refine_exact(max_evaluations=...)`` count evaluations instead of reading
the clock: a fake clock that runs ever faster (a machine that gets slower
and slower) must give the same placement as the real one.  The reference is
the same call under the real clock; the test has teeth because the old,
timed budget stopped at the first check under such a clock.
"""

from __future__ import annotations

import itertools
import time

import numpy as np
import pytest

from mpsensor.errors import InvalidArgumentError
from mpsensor.placement import NLPSettings, PlacementProblem, refine_exact, solve_placement
from mpsensor.placement.refine import GLOBAL_MAX
from mpsensor.scenario import Workspace


def _slow_clock(monkeypatch):
    """Patch ``time.perf_counter`` with a clock whose n-th reading is the real
    one plus 1000 n^2 s: every interval is longer than every earlier one, so a
    time budget taken from an earlier interval runs out at its first check."""
    calls = itertools.count(1)
    real = time.perf_counter
    monkeypatch.setattr(time, "perf_counter", lambda: real() + 1000.0 * next(calls) ** 2)


def _small():
    return PlacementProblem(Workspace(10.0), (1.5,) * 5, 2, boundary_step=0.2)


def test_refine_evaluation_budget_gives_the_same_placement_under_a_slow_clock(monkeypatch):
    problem = _small()
    start = np.random.default_rng(3).uniform(1.0, 9.0, (5, 2))
    free = refine_exact(problem, start, global_moves=False)
    assert free.evaluations > 20  # the budget below stops it early
    real = refine_exact(problem, start, global_moves=False, max_evaluations=20)
    # stops after the phase that reaches the budget: at most one sweep (5 sensors) more
    assert 20 <= real.evaluations <= 20 + problem.n_sensors
    assert real.objective <= free.objective and not real.certified
    _slow_clock(monkeypatch)
    slow = refine_exact(problem, start, global_moves=False, max_evaluations=20)
    np.testing.assert_array_equal(slow.positions, real.positions)
    assert slow.evaluations == real.evaluations
    # teeth: under the same clock a time limit stops at its first check
    timed = refine_exact(problem, start, global_moves=False, time_limit=1.0)
    assert timed.evaluations <= 1


@pytest.mark.parametrize("bad", [0, -3, 2.5, True, float("nan")])
def test_refine_rejects_a_bad_evaluation_budget(bad):
    with pytest.raises(InvalidArgumentError, match="max_evaluations"):
        refine_exact(_small(), np.full((5, 2), 5.0), max_evaluations=bad)


@pytest.mark.slow
def test_early_refinement_gives_the_same_placement_under_a_slow_clock(monkeypatch):
    """The paper's N = 50 case from random starts, seed 2: the first start's
    NLP outcome (0.9959) is refined at once to P_S^2 = 1 and the search ends."""
    problem = PlacementProblem(Workspace(100.0), (5.0,) * 50, 2, boundary_step=1.0)
    nlp = NLPSettings(constructive=False)
    real = solve_placement(problem, rng=2, nlp=nlp)
    assert real.stats.extra["starts"] == 1 and real.objective >= GLOBAL_MAX
    assert "(the global maximum)" in real.message  # the early refinement's verdict
    _slow_clock(monkeypatch)
    slow = solve_placement(problem, rng=2, nlp=nlp)
    np.testing.assert_array_equal(slow.positions, real.positions)
    assert slow.stats.extra["start_labels"] == real.stats.extra["start_labels"]
    assert slow.message == real.message
