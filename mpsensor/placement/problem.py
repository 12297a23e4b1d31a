r"""The placement problem (3.2) as data, its result record and its constraints (layer 3).

:class:`PlacementProblem` holds what the problem depends on (workspace,
radii, ``k``, the coverage settings of the exact objective, separation,
platforms); :class:`PlacementResult` is what every method of
:func:`mpsensor.placement.solve_placement` returns; :func:`feasibility` is
the exact check of the constraints that every returned placement goes
through (tolerance :data:`FEASIBILITY_TOL` times ``L``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from mpsensor._validation import (
    as_float_array,
    check_choice,
    check_instance,
    check_int,
    check_positive,
    check_radii,
    fail,
)
from mpsensor.coverage import boundary_intercepts, track_coverage
from mpsensor.geometry import c_obstacle, halfplanes
from mpsensor.scenario import (
    CoverageModel,
    CoverageSettings,
    PlacementMethod,
    Platform,
    Scenario,
    TrackGeometry,
    Workspace,
)
from mpsensor.status import SolverResult

__all__ = [
    "FEASIBILITY_TOL",
    "PlacementProblem",
    "PlacementResult",
    "feasibility",
]

#: Relative tolerance (times the side L) of the feasibility checks.
FEASIBILITY_TOL = 1e-6


@dataclass(frozen=True)
class PlacementProblem:
    """Where to put N sensors to maximize :math:`P_S^k` (eq. 3.2).  Pure data.

    Parameters
    ----------
    workspace : Workspace
        The square and its obstacles.
    radii : array_like, shape (N,)
        Sensing radii, metres.
    k : int
        Required detections (the paper places with ``k = 2``), ``1 <= k <= N``.
    boundary_step : float
        Step of the exact objective (must divide the side), metres.
    model : CoverageModel or {"paper", "isotropic"}
        Track model (see :mod:`mpsensor.coverage`); stored as the enum member.
    geometry : TrackGeometry or {"ray", "chord"}
        Track geometry; stored as the enum member.
    min_separation : float, "disjoint" or None
        Minimum distance between sensor centres, metres; ``"disjoint"`` means
        :math:`r_i + r_j` (spatially distributed detections).
    platforms : Platform, sequence of Platform, or None
        Footprints (at heading 0) that must not overlap obstacles; ``None``
        treats the sensors as points.

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        Naming the first bad field.
    """

    workspace: Workspace
    radii: tuple[float, ...]
    k: int
    boundary_step: float
    model: CoverageModel = CoverageModel.PAPER
    geometry: TrackGeometry = TrackGeometry.RAY
    min_separation: float | str | None = None
    platforms: tuple[Platform | None, ...] | None = None

    def __post_init__(self) -> None:
        check_instance("workspace", self.workspace, Workspace, "mpsensor.scenario.Workspace")
        radii = np.atleast_1d(as_float_array("radii", self.radii, finite=False))
        if radii.ndim != 1 or len(radii) < 1:
            fail("radii", "must be a non-empty 1-d array", self.radii)
        radii = check_radii("radii", radii, len(radii))
        object.__setattr__(self, "radii", tuple(float(r) for r in radii))
        k = check_int("k", self.k, minimum=1)
        if k > len(radii):
            fail("k", f"must be <= the number of sensors ({len(radii)})", k)
        step = check_positive("boundary_step", self.boundary_step)
        boundary_intercepts(self.workspace.side, step)  # the step must divide the side
        object.__setattr__(self, "model", check_choice("model", self.model, CoverageModel))
        object.__setattr__(self, "geometry", check_choice("geometry", self.geometry, TrackGeometry))
        sep = self.min_separation
        if sep is not None and sep != "disjoint":
            check_positive("min_separation", sep, allow_zero=True)
        plats = self.platforms
        if plats is not None:
            if isinstance(plats, Platform):
                plats = (plats,) * len(radii)
            plats = tuple(plats)
            if len(plats) != len(radii):
                fail("platforms", f"must be one Platform or {len(radii)} of them", len(plats))
            for i, p in enumerate(plats):
                if p is not None:
                    check_instance(f"platforms[{i}]", p, Platform, "Platform or None")
            object.__setattr__(self, "platforms", plats)

    @classmethod
    def from_scenario(
        cls,
        scenario: Scenario,
        *,
        k: int | None = None,
        min_separation: float | str | None = None,
    ) -> PlacementProblem:
        """The placement problem of a scenario's sensors (radii, platforms,
        workspace, coverage settings); ``k`` defaults to ``scenario.k_partial``
        (the paper places with k = 2)."""
        return cls(
            scenario.workspace,
            tuple(scenario.radii),
            scenario.k_partial if k is None else k,
            boundary_step=scenario.boundary_step,
            model=scenario.coverage.model,
            geometry=scenario.coverage.geometry,
            min_separation=min_separation,
            platforms=tuple(s.platform for s in scenario.sensors),
        )

    @property
    def n_sensors(self) -> int:
        """Number of sensors N."""
        return len(self.radii)

    @property
    def side(self) -> float:
        """Side L of the square, metres."""
        return self.workspace.side

    @functools.cached_property
    def coverage(self) -> CoverageSettings:
        """The coverage settings of the exact objective (step, model, geometry)."""
        return CoverageSettings(self.boundary_step, self.model, self.geometry)

    def position_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Box of each sensor's centre, shapes (N, 2) and (N, 2), metres.

        The configuration space C: the square shrunk by the sensor's platform
        (at heading 0), so that the whole platform lies in S; the square
        itself for a point sensor.
        """
        n, side = self.n_sensors, self.side
        lo, hi = np.zeros((n, 2)), np.full((n, 2), side)
        for i in range(n):
            plat = None if self.platforms is None else self.platforms[i]
            if plat is not None:
                v = plat.placed((0.0, 0.0), 0.0)
                lo[i], hi[i] = -v.min(axis=0), side - v.max(axis=0)
        return lo, hi

    def separation_matrix(self) -> np.ndarray | None:
        """Required pairwise distances, shape (N, N) (``None`` without)."""
        if self.min_separation is None:
            return None
        r = np.asarray(self.radii)
        if self.min_separation == "disjoint":
            return r[:, None] + r[None, :]
        return np.full((len(r), len(r)), float(self.min_separation))

    def c_obstacles(self) -> list[list[np.ndarray]]:
        """C-obstacle vertex arrays per sensor (platform at heading 0)."""
        out = []
        for i in range(self.n_sensors):
            plat = None if self.platforms is None else self.platforms[i]
            shape = None if plat is None else plat.placed((0.0, 0.0), 0.0)
            out.append([c_obstacle(o.array, shape) for o in self.workspace.obstacles])
        return out

    def objective(self, positions: np.ndarray) -> float:
        """Exact :math:`P_S^k` of ``positions`` (N, 2) at the problem's step."""
        return track_coverage(
            positions, np.asarray(self.radii), self.side, self.k, coverage=self.coverage
        )


@dataclass(frozen=True)
class PlacementResult(SolverResult):
    """Outcome of :func:`mpsensor.placement.solve_placement`.

    Attributes
    ----------
    positions : ndarray, shape (N, 2)
        The placement, metres (the best feasible one found).
    objective : float
        Exact :math:`P_S^k` of ``positions`` (sweep at the problem's step).
    surrogate_objective : float
        The smoothed surrogate at ``positions`` (sharpest smoothing used);
        NaN for methods without a surrogate.
    method : PlacementMethod
    max_violation : float
        Largest constraint violation of ``positions``, metres (0 if none).
    status : Status
        ``OPTIMAL`` / ``OPTIMAL_INACCURATE`` (solver converged, placement
        feasible), ``LIMIT_REACHED``, ``INFEASIBLE`` (the placement violates a
        constraint beyond tolerance), ``SOLVER_ERROR``.  For the constructive
        baselines (boundary, lattice, lloyd, greedy) ``OPTIMAL`` only means
        that the construction completed with a feasible placement: they
        make no optimality claim.  Keyword-only, as ``message`` and ``stats``.
    message : str
        The solver's own status text and any notes.
    stats : SolverStats
        Solver name, iterations (summed over starts and stages), wall time,
        ``extra["starts"]`` tried, ``extra["objectives"]`` per start.
    """

    positions: np.ndarray
    objective: float
    surrogate_objective: float
    method: PlacementMethod
    max_violation: float = 0.0

    @property
    def feasible(self) -> bool:
        """True when every constraint holds to the tolerance."""
        return self.max_violation <= 0.0


def feasibility(problem: PlacementProblem, positions: np.ndarray) -> float:
    """Largest violation of the problem's constraints by ``positions``.

    Box (the configuration space: platform inside S), separation and
    obstacles (centre outside each C-obstacle, i.e. platform not
    overlapping the obstacle), each in metres, minus the
    tolerance ``FEASIBILITY_TOL * L``; a value <= 0 means feasible.
    """
    p = np.asarray(positions, dtype=float)
    side = problem.side
    tol = FEASIBILITY_TOL * side
    lo, hi = problem.position_bounds()
    worst = float(max(np.max(lo - p), np.max(p - hi), 0.0))
    sep = problem.separation_matrix()
    if sep is not None and len(p) > 1:
        d = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=2)
        iu = np.triu_indices(len(p), 1)
        worst = max(worst, float(np.max(sep[iu] - d[iu], initial=0.0)))
    for i, planes in enumerate(cobstacle_halfplanes(problem)):
        for n, b in planes:
            inside = -float(np.max(n @ p[i] - b))  # > 0: depth inside
            worst = max(worst, inside)
    return worst - tol if worst > tol else 0.0


@functools.lru_cache(maxsize=32)
def cobstacle_halfplanes(
    problem: PlacementProblem,
) -> list[list[tuple[np.ndarray, np.ndarray]]]:
    """Half-planes (outward normals, offsets) of every sensor's C-obstacles,
    cached per problem."""
    return [[halfplanes(poly) for poly in cobs] for cobs in problem.c_obstacles()]
