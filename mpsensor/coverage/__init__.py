r"""Track coverage :math:`P_S^k(\mathcal X)` (sec. 3.1, Theorem 3.6) and its gains.

The probability that a straight target track is detected by at least ``k``
sensors of a network of disks :math:`\mathcal D(p_i, r_i)` in the square
:math:`\mathcal S = [0, L]^2`.

Track model
    ``"paper"`` (default, sec. 3.1 / App. B): the entry point :math:`b` is
    uniform on the perimeter and the heading uniform on the inward
    half-circle, i.e. the angle :math:`\theta'` between the heading and the
    inward normal is uniform on :math:`(-\pi/2, \pi/2)`.
    ``"isotropic"``: the motion-invariant line measure; the entry point is
    uniform on the perimeter and :math:`\sin\theta'` is uniform on
    :math:`(-1, 1)` (density :math:`\cos\theta'/2`).  By Crofton's formula a
    line meeting :math:`\mathcal S` meets a disk inside it with probability
    :math:`2\pi r / 4L`.
Track geometry
    ``"ray"`` (default, the paper's cones): the half-line from the entry
    point; ``"chord"``: the segment inside :math:`\mathcal S`, which counts
    disk :math:`i` only if it meets :math:`\mathcal D_i \cap \mathcal S`.
    They differ only for disks that stick out of :math:`\mathcal S` (a ray
    continues past the far side, so under ``"ray"`` even a disk wholly outside
    S can be hit; positions are not required to lie in S).

For an entry point :math:`b` the headings whose track meets disk :math:`i`
form its *coverage cone* (3.4)-(3.6) (:mod:`~mpsensor.coverage.cones`);
the *k-coverage measure* at :math:`b` is the measure of the headings in at
least ``k`` cones (:class:`CoverageMethod`, three algorithms with one
value), and :math:`P_S^k` is its sum (3.10) over the entry points of the
step ``boundary_step`` :math:`= \delta b` (the corner rule of erratum A5,
:mod:`~mpsensor.coverage.intercepts`) or, for :data:`LIMIT`, its
:math:`\delta b \to 0` limit by adaptive quadrature along each side.

Coverage settings
    One :class:`~mpsensor.scenario.CoverageSettings` record (``settings`` of
    :class:`CoverageProblem`, ``coverage=`` of the verbs), such as
    :attr:`mpsensor.scenario.Scenario.coverage`.  Its ``boundary_step`` is a
    step in metres, :data:`LIMIT` (the :math:`\delta b \to 0` limit) or
    ``None``, which means only ``side / 100``
    (:func:`~mpsensor.scenario.resolve_boundary_step`).  The vocabularies are
    :class:`~mpsensor.scenario.CoverageModel` and
    :class:`~mpsensor.scenario.TrackGeometry` and :class:`CoverageMethod`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mpsensor._lazy import lazy_namespace

if TYPE_CHECKING:
    from mpsensor.coverage.cones import INSIDE_RTOL, coverage_cones
    from mpsensor.coverage.discrete import CoverageProfile
    from mpsensor.coverage.gradient import CoverageGradient
    from mpsensor.coverage.intercepts import (
        MAX_STEPS_PER_SIDE,
        BoundaryIntercepts,
        boundary_intercepts,
    )
    from mpsensor.coverage.measures import MAX_INCLUSION_EXCLUSION_SUBSETS, METHODS, CoverageMethod
    from mpsensor.coverage.montecarlo import MonteCarloEstimate
    from mpsensor.coverage.problem import CoverageProblem
    from mpsensor.coverage.report import CoverageReport, coverage_report
    from mpsensor.coverage.verbs import (
        coverage_gain,
        coverage_profile,
        track_coverage,
        track_coverage_gradient,
        track_coverage_montecarlo,
    )
    from mpsensor.scenario import (
        CoverageModel,
        CoverageSettings,
        TrackGeometry,
    )
    from mpsensor.scenario.settings import LIMIT, BoundaryLimit

_LAZY = {
    "INSIDE_RTOL": "mpsensor.coverage.cones",
    "coverage_cones": "mpsensor.coverage.cones",
    "CoverageProfile": "mpsensor.coverage.discrete",
    "CoverageGradient": "mpsensor.coverage.gradient",
    "MAX_STEPS_PER_SIDE": "mpsensor.coverage.intercepts",
    "BoundaryIntercepts": "mpsensor.coverage.intercepts",
    "boundary_intercepts": "mpsensor.coverage.intercepts",
    "MAX_INCLUSION_EXCLUSION_SUBSETS": "mpsensor.coverage.measures",
    "METHODS": "mpsensor.coverage.measures",
    "CoverageMethod": "mpsensor.coverage.measures",
    "MonteCarloEstimate": "mpsensor.coverage.montecarlo",
    "CoverageProblem": "mpsensor.coverage.problem",
    "CoverageReport": "mpsensor.coverage.report",
    "coverage_report": "mpsensor.coverage.report",
    "coverage_gain": "mpsensor.coverage.verbs",
    "coverage_profile": "mpsensor.coverage.verbs",
    "track_coverage": "mpsensor.coverage.verbs",
    "track_coverage_gradient": "mpsensor.coverage.verbs",
    "track_coverage_montecarlo": "mpsensor.coverage.verbs",
    "CoverageModel": "mpsensor.scenario",
    "CoverageSettings": "mpsensor.scenario",
    "TrackGeometry": "mpsensor.scenario",
    "LIMIT": "mpsensor.scenario.settings",
    "BoundaryLimit": "mpsensor.scenario.settings",
}

__all__ = [
    "INSIDE_RTOL",
    "LIMIT",
    "MAX_INCLUSION_EXCLUSION_SUBSETS",
    "MAX_STEPS_PER_SIDE",
    "METHODS",
    "BoundaryIntercepts",
    "BoundaryLimit",
    "CoverageGradient",
    "CoverageMethod",
    "CoverageModel",
    "CoverageProblem",
    "CoverageProfile",
    "CoverageReport",
    "CoverageSettings",
    "MonteCarloEstimate",
    "TrackGeometry",
    "boundary_intercepts",
    "coverage_cones",
    "coverage_gain",
    "coverage_profile",
    "coverage_report",
    "track_coverage",
    "track_coverage_gradient",
    "track_coverage_montecarlo",
]

__getattr__, __dir__ = lazy_namespace(__name__, _LAZY, globals())
