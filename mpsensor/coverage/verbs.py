r"""The free functions of the coverage: each builds a :class:`CoverageProblem` and asks it.

Settings as in :mod:`mpsensor.coverage` (``coverage=``, default
``CoverageSettings()``); results are those of the problem's methods, bit for bit.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mpsensor._validation import check_instance
from mpsensor.coverage.discrete import CoverageProfile
from mpsensor.coverage.gradient import CoverageGradient
from mpsensor.coverage.measures import CoverageMethod
from mpsensor.coverage.montecarlo import MonteCarloEstimate
from mpsensor.coverage.problem import CoverageProblem
from mpsensor.scenario import CoverageSettings

__all__ = [
    "coverage_gain",
    "coverage_profile",
    "track_coverage",
    "track_coverage_gradient",
    "track_coverage_montecarlo",
]


def _problem(side: Any, radii: Any, k: Any, coverage: Any) -> CoverageProblem:
    """The problem of a verb's arguments (its settings argument is ``coverage``)."""
    if coverage is not None:
        check_instance("coverage", coverage, CoverageSettings, "CoverageSettings or None")
    return CoverageProblem(side, radii, k, coverage)


def track_coverage(
    positions: np.ndarray,
    radii: float | np.ndarray,
    side: float,
    k: int,
    *,
    coverage: CoverageSettings | None = None,
    method: CoverageMethod | str = CoverageMethod.SWEEP,
) -> float:
    r"""Probability :math:`P_S^k` that a track is detected by at least ``k`` sensors.

    Parameters
    ----------
    positions : array_like, shape (N, 2)
        Sensor positions (disk centres), metres.
    radii : float or array_like, shape (N,)
        Sensing radii, metres (heterogeneous radii allowed).
    side : float
        Side :math:`L` of the square workspace :math:`[0, L]^2`, metres.
    k : int
        Required number of detections, ``k >= 1``; ``k > N`` gives 0.
    coverage : CoverageSettings, optional
        Step, track model and geometry (module docstring).  With a step
        (metres, dividing ``side``) the value is exact for that
        discretisation of (3.10); with ``LIMIT`` it is the
        :math:`\delta b \to 0` limit by adaptive quadrature
        (``scipy.integrate.quad``, absolute error ~1e-10).
    method : CoverageMethod or {"sweep", "cone_union", "inclusion_exclusion"}
        ``"sweep"`` (fast, O(N log N) per intercept); the paper's union of
        k-subset cones (App. D); the literal inclusion-exclusion of (3.10)
        (needs ``C(N, k) <= 20``).  All give the same value up to rounding.

    Returns
    -------
    float
        :math:`P_S^k \in [0, 1]`.

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        Naming the bad argument.

    Examples
    --------
    >>> import numpy as np
    >>> from mpsensor.coverage import LIMIT, track_coverage
    >>> from mpsensor.scenario import CoverageSettings
    >>> limit = CoverageSettings(boundary_step=LIMIT, model="isotropic")
    >>> p = track_coverage([[5.0, 5.0]], 1.0, 10.0, 1, coverage=limit)
    >>> round(p, 6), round(2 * np.pi * 1.0 / 40.0, 6)   # Crofton
    (0.15708, 0.15708)
    """
    return _problem(side, radii, k, coverage).value(positions, method=method)


def coverage_profile(
    positions: np.ndarray,
    radii: float | np.ndarray,
    side: float,
    k: int,
    *,
    coverage: CoverageSettings | None = None,
    method: CoverageMethod | str = CoverageMethod.SWEEP,
) -> CoverageProfile:
    """k-coverage of every intercept of the discretised perimeter.

    Parameters are those of :func:`track_coverage` (the step must be a number).

    Returns
    -------
    CoverageProfile
    """
    return _problem(side, radii, k, coverage).profile(positions, method=method)


def track_coverage_gradient(
    positions: np.ndarray,
    radii: float | np.ndarray,
    side: float,
    k: int,
    *,
    coverage: CoverageSettings | None = None,
) -> CoverageGradient:
    r"""Analytic gradient of the discretised :math:`P_S^k` in the sensor positions.

    Exact wherever no two cone endpoints tie, none crosses a clip and no
    entry point lies on a circle (almost everywhere); a one-sided derivative
    at ties (:mod:`mpsensor.coverage.gradient`).

    Parameters
    ----------
    positions, radii, side, k, coverage
        As in :func:`track_coverage`; the step must be a number (the
        :math:`\delta b \to 0` limit has no gradient here).

    Returns
    -------
    CoverageGradient
        ``(value, gradient)``, gradient of shape (N, 2) in 1/m.

    Examples
    --------
    >>> import numpy as np
    >>> from mpsensor.coverage import track_coverage, track_coverage_gradient
    >>> from mpsensor.scenario import CoverageSettings
    >>> pos, step = np.array([[3.0, 4.0], [6.0, 5.5]]), CoverageSettings(0.5)
    >>> value, grad = track_coverage_gradient(pos, 1.0, 10.0, 1, coverage=step)
    >>> h = 1e-6
    >>> moved = pos + [[h, 0.0], [0.0, 0.0]]
    >>> fd = (track_coverage(moved, 1.0, 10.0, 1, coverage=step) - value) / h
    >>> bool(abs(fd - grad[0, 0]) < 1e-5)
    True
    """
    return _problem(side, radii, k, coverage).gradient(positions)


def coverage_gain(
    positions: np.ndarray,
    radii: float | np.ndarray,
    side: float,
    k: int,
    sensor: int,
    candidates: np.ndarray,
    *,
    coverage: CoverageSettings | None = None,
) -> np.ndarray:
    r"""Change of :math:`P_S^k` if sensor ``sensor`` moved to each candidate.

    The gain (3.11) of moving the sensor, for all candidates at once
    (:mod:`mpsensor.coverage.gains`).

    Parameters
    ----------
    positions, radii, side, k
        As in :func:`track_coverage` (current positions); the moved sensor
        keeps its radius.
    sensor : int
        Index of the sensor that moves, ``0 <= sensor < N``.
    candidates : array_like, shape (M, 2)
        Candidate positions, metres.
    coverage : CoverageSettings, optional
        As in :func:`track_coverage`; the step must be a number, and the
        gain is exact for it.

    Returns
    -------
    ndarray, shape (M,)
        ``track_coverage(moved) - track_coverage(positions)`` for each
        candidate (same settings), to rounding.

    Examples
    --------
    >>> from mpsensor.coverage import coverage_gain, track_coverage
    >>> from mpsensor.scenario import CoverageSettings
    >>> pos, step = [[2.0, 2.0], [8.0, 8.0]], CoverageSettings(0.5)
    >>> gain = coverage_gain(pos, 1.0, 10.0, 1, 1, [[8.0, 8.0], [2.0, 2.0], [5.0, 5.0]],
    ...                      coverage=step)
    >>> round(float(gain[0]), 12), bool(gain[1] < 0)   # staying gains nothing, stacking loses
    (0.0, True)
    >>> moved = track_coverage([[2.0, 2.0], [5.0, 5.0]], 1.0, 10.0, 1, coverage=step)
    >>> bool(abs(gain[2] - (moved - track_coverage(pos, 1.0, 10.0, 1, coverage=step))) < 1e-12)
    True
    """
    return _problem(side, radii, k, coverage).gain(positions, sensor, candidates)


def track_coverage_montecarlo(
    positions: np.ndarray,
    radii: float | np.ndarray,
    side: float,
    k: int,
    *,
    n_tracks: int,
    rng: np.random.Generator | int | None = None,
    chunk: int = 200_000,
    coverage: CoverageSettings | None = None,
) -> MonteCarloEstimate:
    """Estimate :math:`P_S^k` by sampling tracks and testing them against the disks.

    Parameters
    ----------
    positions, radii, side, k
        As in :func:`track_coverage`.
    n_tracks : int
        Number of sampled tracks.
    rng : numpy.random.Generator, int or None
        Random source (seed); ``None`` draws a fresh seed.
    chunk : int
        Tracks per vectorised block.
    coverage : CoverageSettings, optional
        As in :func:`track_coverage`: with ``LIMIT`` the entry points are
        uniform on the continuous perimeter (compare with the limit), with
        a step uniform among its intercepts (the estimate converges to the
        discretised value).

    Returns
    -------
    MonteCarloEstimate
        ``(estimate, stderr)``.
    """
    problem = _problem(side, radii, k, coverage)
    return problem.montecarlo(positions, n_tracks, rng, chunk=chunk)
