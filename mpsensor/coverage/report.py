"""A scenario's coverage, as a record (``mpsensor coverage``)."""

from __future__ import annotations

import time
from dataclasses import dataclass

from mpsensor._validation import check_instance, check_int
from mpsensor.coverage.intercepts import boundary_intercepts
from mpsensor.coverage.measures import CoverageMethod
from mpsensor.coverage.problem import CoverageProblem
from mpsensor.errors import MISSING
from mpsensor.scenario import CoverageModel, CoverageSettings, Scenario, TrackGeometry
from mpsensor.scenario.settings import LIMIT, BoundaryLimit

__all__ = ["CoverageReport", "coverage_report"]


@dataclass(frozen=True)
class CoverageReport:
    """:math:`P_S^k` of a scenario's sensors and the settings it was computed with.

    Attributes
    ----------
    scenario : str or None
        The scenario's name.
    value : float
        :math:`P_S^k`.
    k : int
    model : CoverageModel
    geometry : TrackGeometry
    boundary_step : float or BoundaryLimit
        Metres, or ``LIMIT`` for the :math:`\\delta b \\to 0` limit.
    method : CoverageMethod
    wall_time : float
        Seconds spent in :func:`track_coverage`.
    n_sensors : int
    side : float
        Metres.
    """

    scenario: str | None
    value: float
    k: int
    model: CoverageModel
    geometry: TrackGeometry
    boundary_step: float | BoundaryLimit
    method: CoverageMethod
    wall_time: float
    n_sensors: int
    side: float

    @property
    def n_intercepts(self) -> int | None:
        """Number of boundary intercepts (``None`` for the limit)."""
        if self.boundary_step is LIMIT:
            return None
        return len(boundary_intercepts(self.side, float(self.boundary_step)).points)


def coverage_report(
    scenario: Scenario,
    k: int | None = None,
    *,
    boundary_step: float | BoundaryLimit | None = MISSING,
    model: CoverageModel | str | None = None,
    geometry: TrackGeometry | str | None = None,
    method: CoverageMethod | str = CoverageMethod.SWEEP,
) -> CoverageReport:
    """:math:`P_S^k` of a scenario's sensors, with the scenario's coverage
    settings unless overridden.

    Parameters
    ----------
    scenario : Scenario
    k : int, optional
        Required detections; default the scenario's ``k``.
    boundary_step : float, LIMIT or None, optional
        Default the scenario's step; ``LIMIT`` gives the
        :math:`\\delta b \\to 0` limit, ``None`` the default ``side / 100``.
    model, geometry : str, optional
        Default the scenario's.
    method : CoverageMethod or str

    Returns
    -------
    CoverageReport

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        Naming the bad argument (:class:`~mpsensor.errors.ScenarioError`
        with path ``"k"`` when ``k`` exceeds the number of sensors).
    """
    check_instance("scenario", scenario, Scenario)
    k = scenario.k if k is None else check_int("k", k, minimum=1)
    if k > scenario.n_sensors:
        scenario.replace(k=k).require_k_sensors()
    settings = scenario.coverage
    settings = CoverageSettings(
        settings.boundary_step if boundary_step is MISSING else boundary_step,
        settings.model if model is None else model,
        settings.geometry if geometry is None else geometry,
    )
    t0 = time.perf_counter()
    problem = CoverageProblem(scenario.side, scenario.radii, k, settings)
    value = problem.value(scenario.positions, method=method)
    elapsed = time.perf_counter() - t0
    return CoverageReport(
        scenario=scenario.name,
        value=value,
        k=k,
        model=problem.model,
        geometry=problem.geometry,
        boundary_step=problem.boundary_step,
        method=CoverageMethod(method),
        wall_time=elapsed,
        n_sensors=scenario.n_sensors,
        side=scenario.side,
    )
