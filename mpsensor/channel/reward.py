r"""Rewards of moving a sensor between cells (3.1): :math:`P_R` (3.15) and the
coverage gain :math:`\Delta P_S^k` (3.11), all cells at once."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from mpsensor._validation import check_instance, check_positive, fail
from mpsensor.coverage import CoverageProblem
from mpsensor.decomposition import CellDecomposition

__all__ = ["RewardFn", "cell_rewards", "uniform_track_reward"]

#: ``p_reward(dec, cell) -> P_R`` of a cell.
RewardFn = Callable[[CellDecomposition, int], float]


def uniform_track_reward(p_detect: float = 1.0) -> RewardFn:
    """:math:`P_R` uniform over each C-target (3.15), the paper's choice.

    A cell inside the C-targets of the tracks ``J`` gets
    :math:`1 - (1 - p)^{|J|}`: the probability of at least one new detection
    when each target is detected with probability ``p_detect`` once within
    range; void cells get 0.
    """
    p = check_positive("p_detect", p_detect)
    if p > 1:
        fail("p_detect", "must be <= 1", p_detect)

    def reward(dec: CellDecomposition, cell: int) -> float:
        m = len(dec.graph.nodes[cell]["track"])
        return 1.0 - (1.0 - p) ** m

    return reward


def cell_rewards(
    dec: CellDecomposition,
    problem: CoverageProblem,
    positions: np.ndarray,
    sensor: int,
    *,
    p_reward: RewardFn | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """:math:`P_R` and the coverage gain of moving ``sensor`` to each cell.

    Parameters
    ----------
    dec : CellDecomposition
        The cells (their centroids are the candidate positions).
    problem : CoverageProblem
        The network's coverage problem (square, radii, ``k``, settings).
    positions : array_like, shape (N, 2)
        The sensors' positions now, metres.
    sensor : int
        The sensor that moves.
    p_reward : callable, optional
        ``p_reward(dec, cell) -> P_R``; default :func:`uniform_track_reward`.

    Returns
    -------
    p_r : ndarray, shape (n_cells,)
        :math:`P_R(\\kappa)` (3.15).
    gain : ndarray, shape (n_cells,)
        :math:`P_S^k(\\mathcal X_\\kappa) - P_S^k(\\mathcal X)`, the sensor
        moved to the cell's centroid (3.11), one vectorized call.
    """
    check_instance("dec", dec, CellDecomposition)
    check_instance("problem", problem, CoverageProblem)
    if p_reward is not None and not callable(p_reward):
        fail("p_reward", "must be a callable p_reward(dec, cell) -> P_R or None", p_reward)
    reward = uniform_track_reward() if p_reward is None else p_reward
    n = dec.graph.number_of_nodes()
    p_r = np.array([reward(dec, i) for i in range(n)])
    return p_r, problem.gain(positions, sensor, dec.centroids)
