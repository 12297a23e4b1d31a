r"""The discretised (3.10): the sum of the detected fractions over the intercepts.

With step ``boundary_step`` :math:`= \delta b` the perimeter has
:math:`n_b = 4L/\delta b` intercepts (:mod:`mpsensor.coverage.intercepts`),
each of weight :math:`1/n_b`; :math:`P_S^k` is the mean over the intercepts
of the measure of the headings covered at least ``k`` times
(:mod:`mpsensor.coverage.measures`) divided by the measure of all inward
headings.  One configuration, or a batch of them with the same radii.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpsensor.coverage.cones import _cones
from mpsensor.coverage.intercepts import BoundaryIntercepts
from mpsensor.coverage.measures import _MEASURES, CoverageMethod
from mpsensor.scenario import CoverageModel, TrackGeometry

__all__ = ["CoverageProfile"]

#: Largest (configurations x intercepts x sensors) of one block of the batch,
#: the chord geometry counting its 14 candidate points per element.  Small:
#: one configuration of 800 intercepts x 5 sensors is already vectorised
#: enough, and larger blocks fall out of the cache (measured: a block of 8
#: such configurations took 1.4x the time of 8 single evaluations), while
#: many small configurations gain (16 of 80 x 3: 3x faster than one by one).
_BATCH_BLOCK = 4096


@dataclass(frozen=True)
class CoverageProfile:
    """k-coverage per intercept.

    Attributes
    ----------
    intercepts : BoundaryIntercepts
    fraction : ndarray, shape (n_b,)
        Probability that a track entering at each intercept (heading drawn
        from the model) is detected by at least ``k`` sensors.
    value : float
        :math:`P_S^k` = ``fraction.sum() / n_b``.
    model : CoverageModel
    geometry : TrackGeometry
    """

    intercepts: BoundaryIntercepts
    fraction: np.ndarray
    value: float
    model: CoverageModel
    geometry: TrackGeometry


def _half_range(model: str) -> float:
    """Half-length of the heading coordinate: pi/2 (angle) or 1 (sine)."""
    return math.pi / 2 if model == "paper" else 1.0


def _fractions(
    points: np.ndarray,
    normals: np.ndarray,
    positions: np.ndarray,
    radii: np.ndarray,
    problem: Any,
    method: CoverageMethod,
) -> np.ndarray:
    """Detected fraction of the headings at each entry point, shape (n_b,).

    ``points``, ``normals`` (n_b, 2); ``positions`` (N, 2) or, one per entry
    point, (n_b, N, 2); ``radii`` (N,); ``problem`` a CoverageProblem.
    """
    centres = positions[None] if positions.ndim == 2 else positions
    lo, hi = _cones(points, normals, centres, radii, problem)
    return _MEASURES[method](lo, hi, problem.k) / (2.0 * _half_range(problem.model))


def _value(problem: Any, positions: np.ndarray, radii: np.ndarray, method: CoverageMethod) -> float:
    """:math:`P_S^k` of one checked configuration at the problem's step."""
    ib = problem.intercepts
    frac = _fractions(ib.points, ib.normals, positions, radii, problem, method)
    return float(frac.sum() / len(frac))  # weight db / (4L) = 1 / n_b


def _values(
    problem: Any, configurations: np.ndarray, radii: np.ndarray, method: CoverageMethod
) -> np.ndarray:
    """:math:`P_S^k` of each of ``configurations`` (M, N, 2), shape (M,).

    The configurations of a block are stacked along the intercepts (ray
    cones broadcast, chord cones repeat each intercept once per
    configuration), so every element goes through the arithmetic of
    :func:`_value`: the values are bit-identical.
    """
    ib = problem.intercepts
    m, n = configurations.shape[:2]
    n_b = len(ib.points)
    out = np.empty(m)
    chord = problem.geometry == "chord"
    block = max(1, _BATCH_BLOCK // (n_b * max(1, n) * (14 if chord else 1)))
    scale = 2.0 * _half_range(problem.model)
    for s in range(0, m, block):
        conf = configurations[s : s + block]
        b = len(conf)
        if chord:  # the chord cones take one row of centres per entry point
            points = np.tile(ib.points, (b, 1))
            normals = np.tile(ib.normals, (b, 1))
            lo, hi = _cones(points, normals, np.repeat(conf, n_b, axis=0), radii, problem)
        else:  # the ray cones broadcast: (b, 1, N, 2) against (n_b, 2)
            lo, hi = _cones(ib.points, ib.normals, conf[:, None], radii, problem)
            lo, hi = lo.reshape(b * n_b, n), hi.reshape(b * n_b, n)
        frac = (_MEASURES[method](lo, hi, problem.k) / scale).reshape(b, n_b)
        out[s : s + b] = [float(f.sum() / n_b) for f in frac]
    return out


def _profile(
    problem: Any, positions: np.ndarray, radii: np.ndarray, method: CoverageMethod
) -> CoverageProfile:
    """The k-coverage of every intercept of one checked configuration."""
    ib = problem.intercepts
    frac = _fractions(ib.points, ib.normals, positions, radii, problem, method)
    value = float(frac.sum() / len(frac))
    return CoverageProfile(ib, frac, value, problem.model, problem.geometry)
