r"""Rewards of moving a sensor between cells (3.1): :math:`P_R` (3.15) and the
coverage gain :math:`\Delta P_S^k` (3.11), all cells at once."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from mpsensor._validation import check_instance, check_positive, fail
from mpsensor.coverage import coverage_gain
from mpsensor.decomposition import CellDecomposition
from mpsensor.scenario import (
    CoverageModel,
    CoverageSettings,
    TrackGeometry,
    resolve_boundary_step,
)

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


def _coverage_settings(
    side: float,
    coverage: CoverageSettings | None,
    boundary_step: float | None,
    model: CoverageModel | str | None,
    geometry: TrackGeometry | str | None,
) -> tuple[float | None, CoverageModel | str, TrackGeometry | str]:
    """``(boundary_step, model, geometry)`` from a record or the keyword form."""
    if coverage is None:
        if boundary_step is None:
            fail("boundary_step", "must be given (or coverage=CoverageSettings(...))")
        return boundary_step, model or CoverageModel.PAPER, geometry or TrackGeometry.RAY
    check_instance("coverage", coverage, CoverageSettings, "CoverageSettings or None")
    given = [
        n
        for n, v in (("boundary_step", boundary_step), ("model", model), ("geometry", geometry))
        if v is not None
    ]
    if given:
        fail("coverage", f"must not be given together with {', '.join(given)}", coverage)
    step = resolve_boundary_step(side, coverage.boundary_step)
    return step, coverage.model, coverage.geometry


def cell_rewards(
    dec: CellDecomposition,
    positions: np.ndarray,
    radii: float | np.ndarray,
    side: float,
    k: int,
    sensor: int,
    *,
    coverage: CoverageSettings | None = None,
    boundary_step: float | None = None,
    p_reward: RewardFn | None = None,
    model: CoverageModel | str | None = None,
    geometry: TrackGeometry | str | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """:math:`P_R` and the coverage gain of moving ``sensor`` to each cell.

    Parameters as in :func:`~mpsensor.channel.plan_detection`; the keyword
    form of ``coverage`` is why it has more than 8 parameters.

    Returns
    -------
    p_r : ndarray, shape (n_cells,)
        :math:`P_R(\\kappa)` (3.15).
    gain : ndarray, shape (n_cells,)
        :math:`P_S^k(\\mathcal X_\\kappa) - P_S^k(\\mathcal X)`, the sensor
        moved to the cell's centroid (3.11), one vectorized call.
    """
    check_instance("dec", dec, CellDecomposition)
    step, model, geometry = _coverage_settings(side, coverage, boundary_step, model, geometry)
    reward = p_reward or uniform_track_reward()
    n = dec.graph.number_of_nodes()
    p_r = np.array([reward(dec, i) for i in range(n)])
    gain = coverage_gain(
        positions,
        radii,
        side,
        k,
        sensor,
        dec.centroids,
        boundary_step=step,
        model=model,
        geometry=geometry,
    )
    return p_r, gain
