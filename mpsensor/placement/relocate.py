r"""The relocations of the refinement's global moves (layer 3).

:func:`mpsensor.placement.refine_exact` tries, at a local maximum, the best
relocation of one sensor to a point of a :data:`RELOCATION_GRID` x
:data:`RELOCATION_GRID` grid of free points or onto another sensor.
:func:`_relocations` scores one sensor's candidates alone (the others
fixed), so the sensors can be scored in any order, or in the solve's helper
process (:mod:`mpsensor.placement.parallel`), and compared in the serial one.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from mpsensor.coverage import track_coverage
from mpsensor.placement.baselines import CandidateGains, free_grid
from mpsensor.placement.problem import FEASIBILITY_TOL, PlacementProblem, move_violation

__all__ = ["GLOBAL_GAIN", "RELOCATION_GRID"]

#: Points per side of the relocation grid of the global moves.
RELOCATION_GRID = 25

#: A relocation or swap is taken only if it raises the exact P_S^k by more than this.
GLOBAL_GAIN = 1e-5


@functools.lru_cache(maxsize=2)
def _relocation_grid(problem: PlacementProblem) -> CandidateGains:
    """The relocation candidates and their cone tables, kept for the last
    problems (the tables are built once per radius)."""
    return CandidateGains(problem, free_grid(problem, RELOCATION_GRID))


def _relocations(
    problem: PlacementProblem, x: np.ndarray, value: float, i: int
) -> list[tuple[float, np.ndarray, float, str]]:
    """Sensor ``i``'s best relocation to a grid point and onto another sensor:
    ``(gain as scored, placement, exact value, what)`` each, the exact value
    computed only if the move could gain more than :data:`GLOBAL_GAIN`
    (else NaN).  Independent of the other sensors' moves, so the sensors can
    be scored in any order and compared in the serial one."""
    tol = FEASIBILITY_TOL * problem.side
    radii = np.asarray(problem.radii)
    cover = problem.coverage_problem
    grid = _relocation_grid(problem)
    n = problem.n_sensors
    out: list[tuple[float, np.ndarray, float, str]] = []
    others = np.delete(np.arange(n), i)
    base = (
        track_coverage(x[others], radii[others], problem.side, problem.k, coverage=problem.coverage)
        if n > 1
        else 0.0
    )
    if grid.ok:
        gains = grid.gains(x[others], radii[others], problem.k, float(radii[i])) + base
    else:  # too many intercepts for the tables: the chunked coverage_gain
        gains = value + cover.gain(x, i, grid.candidates)
    ok = move_violation(problem, x, i, grid.candidates) <= tol
    gains[~ok] = -np.inf
    j = int(np.argmax(gains))
    y = x.copy()
    y[i] = grid.candidates[j]
    v = problem.objective(y) if gains[j] > value + GLOBAL_GAIN else math.nan  # exact
    out.append((float(gains[j]), y, v, f"sensor {i + 1} to a grid point"))
    # onto another sensor: the stacked optima of eq. (3.2) without a separation
    onto = x[others][move_violation(problem, x, i, x[others]) <= tol]
    if len(onto):
        stack = value + cover.gain(x, i, onto)
        j = int(np.argmax(stack))
        y = x.copy()
        y[i] = onto[j]
        v = problem.objective(y) if stack[j] > value + GLOBAL_GAIN else math.nan
        out.append((float(stack[j]), y, v, f"sensor {i + 1} onto another sensor"))
    return out
