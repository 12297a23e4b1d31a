"""The ties that decided games on the last bits (issue 25).

Sensors placed on the boundary of S (``layout = "theorem"``) put entry points
exactly on their circles; moving them by 1e-12 relative put those points
just outside, which halved their cones (erratum A2) and dropped P_S^3 of the
2-covered square from 1 to 0.99902.  With P_S^k = 1 every observation
cell scores 2 up to rounding, and the goal of the detection channel then
followed the rounding.  Both comparisons are tolerance decisions now.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpsensor.channel.detection import SCORE_TOL, _goal_cell
from mpsensor.coverage import INSIDE_RTOL, CoverageProblem, coverage_cones
from mpsensor.decomposition import decompose
from mpsensor.scenario import CoverageSettings, Workspace

#: The theorem layout of the replay archive's games (N = 9, L = 10, r = 2.5):
#: eight sensors on the sides of S, one in the middle.
THEOREM = [
    [2.5, 0.0], [7.5, 0.0], [10.0, 2.5], [10.0, 7.5],
    [7.5, 10.0], [2.5, 10.0], [0.0, 7.5], [0.0, 2.5], [5.0, 5.0],
]  # fmt: skip


def test_an_entry_point_on_the_circle_stays_on_it_when_the_centre_moves_off_s():
    # entry point (10, 5) on the circle of the disk centred at (10, 2.5)
    b, n = np.array([[10.0, 5.0]]), np.array([[-1.0, 0.0]])
    for centre in ([10.0, 2.5], [10.0 * (1 + 1e-12), 2.5 * (1 - 1e-12)]):
        lo, hi = coverage_cones(b, n, [centre], 2.5, side=10.0)
        assert (lo[0, 0], hi[0, 0]) == (-math.pi / 2, math.pi / 2)
    # a point clearly outside the tolerance band gets the ray's cone, about half
    lo, hi = coverage_cones(b, n, [[10.0, 2.5 - 2.5 * 10 * INSIDE_RTOL]], 2.5, side=10.0)
    assert hi[0, 0] - lo[0, 0] == pytest.approx(math.pi / 2, abs=1e-3)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_theorem_layout_keeps_full_coverage_under_1e12_perturbations(seed):
    problem = CoverageProblem(10.0, 2.5, 2, CoverageSettings(boundary_step=0.1))
    p = np.array(THEOREM)
    assert problem.value(p) == 1.0
    sign = np.random.default_rng(seed).choice([-1.0, 1.0], size=p.shape)
    moved = p * (1.0 + 1e-12 * sign)
    assert np.any(moved > 10.0)  # some sensors left S
    assert problem.value(moved) == pytest.approx(1.0, abs=1e-9)  # was 0.99902


def _dec():
    tracks = [[[0.0, 2.0], [10.0, 2.0]], [[0.0, 5.0], [10.0, 5.0]]]
    return decompose(Workspace(10.0), None, 1.0, tracks)


def test_goal_scores_within_the_tolerance_tie_to_the_lowest_index():
    dec = _dec()
    obs = dec.observation_cells()
    assert len(obs) >= 2
    n = dec.graph.number_of_nodes()
    c0 = obs[0]
    score, gain = np.full(n, 2.0), np.zeros(n)
    score[obs[-1]] += 0.3 * SCORE_TOL  # rounding noise: still a tie
    assert _goal_cell(dec, c0, score, gain) == obs[0]
    score[obs[-1]] += 3.0 * SCORE_TOL  # a real difference wins
    assert _goal_cell(dec, c0, score, gain) == obs[-1]


def test_a_gain_within_the_tolerance_does_not_move_the_sensor():
    dec = decompose(Workspace(10.0), None, 2.5)  # no tracks: no observation cells
    n = dec.graph.number_of_nodes()
    assert n >= 1 and dec.observation_cells() == []
    gain = np.zeros(n)
    gain[n - 1] = 0.5 * SCORE_TOL
    assert _goal_cell(dec, 0, gain, gain) == 0
    gain[n - 1] = 2.0 * SCORE_TOL
    assert _goal_cell(dec, 0, gain, gain) == n - 1
