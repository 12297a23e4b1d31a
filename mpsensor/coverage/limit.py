"""The :math:`\\delta b \\to 0` limit of (3.10) by adaptive quadrature.

Selected by ``CoverageSettings(boundary_step=LIMIT)``: the integral of the
detected fraction along each side (``scipy.integrate.quad``, split at the
points where a circle crosses the side, absolute error ~1e-10).
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from mpsensor.coverage.discrete import _fractions
from mpsensor.coverage.intercepts import _side_line
from mpsensor.geometry import INWARD_NORMALS, SQUARE_SIDES
from mpsensor.scenario.settings import LIMIT

__all__ = ["LIMIT"]


def _side_breakpoints(positions, radii, side, s_index):
    """Arc-length positions on side ``s_index`` where a circle crosses the side
    line (the k-coverage measure jumps there)."""
    axis, value = _side_line(s_index, side)
    off = positions[:, axis] - value
    along = positions[:, 1 - axis]
    h2 = radii**2 - off**2
    ok = h2 >= 0
    h = np.sqrt(np.where(ok, h2, 0.0))
    pts = np.concatenate([(along - h)[ok], (along + h)[ok]])
    pts = pts[(pts > 0) & (pts < side)]
    return np.unique(pts)


def _coverage_limit(
    problem: Any, positions: np.ndarray, radii: np.ndarray, method: Any
) -> tuple[float, float]:
    """The db -> 0 limit: (1 / 4L) * sum over sides of the integral of the
    detected fraction along the side.  Returns (value, abs error estimate).

    ``problem`` a CoverageProblem, ``positions`` (N, 2) and ``radii`` (N,)
    checked, ``method`` a CoverageMethod."""
    side = problem.side
    total = 0.0
    err = 0.0
    for s_index in range(len(SQUARE_SIDES)):
        normal = INWARD_NORMALS[s_index : s_index + 1]
        axis, value = _side_line(s_index, side)

        def f(s, normal=normal, axis=axis, value=value):
            b = np.empty((1, 2))
            b[0, axis], b[0, 1 - axis] = value, s
            return float(_fractions(b, normal, positions, radii, problem, method)[0])

        from scipy import integrate  # here: scipy.integrate costs start-up time

        bps = _side_breakpoints(positions, radii, side, s_index)
        with warnings.catch_warnings():
            # QUADPACK warns when rounding stops it short of the (tight)
            # tolerance; the error estimate is returned either way.
            warnings.simplefilter("ignore", integrate.IntegrationWarning)
            value_s, e = integrate.quad(
                f,
                0.0,
                side,
                points=bps if len(bps) else None,
                epsabs=1e-10 * side,
                epsrel=1e-10,
                limit=max(200, 4 * len(bps) + 50),
            )
        total += value_s
        err += e
    return total / (4.0 * side), err / (4.0 * side)
