r"""The placement problem (3.2) as data, its result record and its constraints (layer 3).

Every returned placement goes through :func:`feasibility`, the exact check
of the constraints (tolerance :data:`FEASIBILITY_TOL` times ``L``).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpsensor import budget
from mpsensor._validation import (
    as_float_array,
    check_choice,
    check_instance,
    check_int,
    check_positive,
    check_radii,
    fail,
)
from mpsensor.coverage import CoverageProblem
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
    "COINCIDENT_FRACTION",
    "FEASIBILITY_TOL",
    "PlacementProblem",
    "PlacementResult",
    "feasibility",
    "move_violation",
    "sensor_violations",
    "sensor_violations_many",
    "stacked_pairs",
    "stacking_note",
]

#: Relative tolerance (times the side L) of the feasibility checks.
FEASIBILITY_TOL = 1e-6

#: Two sensors are near-coincident ("stacked") when their centres are closer
#: than this fraction of the smaller radius.
COINCIDENT_FRACTION = 0.1

#: A progress callback, ``progress(done, total)``.
Progress = Callable[[int, int], Any]


def _check_separation(sep: float, problem: PlacementProblem) -> None:
    """Refuse a separation no ``N`` reference points in S can have (at once).

    Two necessary conditions for ``N >= 2`` points of ``[0, L]^2`` at pairwise
    distances ``>= d``: ``d <= L sqrt(2)`` (the diagonal), and the ``N``
    disjoint disks of radius ``d / 2`` about them lie in the square of side
    ``L + d``, so ``N pi d^2 / 4 <= (L + d)^2``.
    """
    n, side = len(problem.radii), problem.workspace.side
    if n < 2 or sep == 0:
        return
    if sep > side * math.sqrt(2) or n * math.pi * sep**2 / 4 > (side + sep) ** 2:
        fail(
            "min_separation",
            f"is infeasible: no {n} points of a square of side {side:g} m are pairwise "
            f"this far apart (needs <= side x sqrt(2) and N pi d^2 / 4 <= (side + d)^2)",
            sep,
        )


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
        budget.check_work(
            "boundary_step",
            step,
            4 * self.workspace.side / step * len(radii),
            budget.MAX_PLACEMENT_PAIRS,
            f"(intercept, sensor) pairs of the placement (4 side / boundary_step x "
            f"{len(radii)} sensors, side = {self.workspace.side!r})",
        )
        object.__setattr__(self, "model", check_choice("model", self.model, CoverageModel))
        object.__setattr__(self, "geometry", check_choice("geometry", self.geometry, TrackGeometry))
        settings = CoverageSettings(step, self.model, self.geometry)
        # the exact objective, checked once (the step must divide the side)
        problem = CoverageProblem(self.workspace.side, radii, k, settings)
        object.__setattr__(self, "_coverage_problem", problem)
        sep = self.min_separation
        if isinstance(sep, str) and sep != "disjoint":
            fail("min_separation", "must be a distance >= 0 (metres), 'disjoint' or None", sep)
        if sep is not None and sep != "disjoint":
            _check_separation(check_positive("min_separation", sep, allow_zero=True), self)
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

    @property
    def coverage(self) -> CoverageSettings:
        """The coverage settings of the exact objective (step, model, geometry)."""
        settings = self.coverage_problem.settings
        assert settings is not None
        return settings

    @property
    def coverage_problem(self) -> CoverageProblem:
        """The exact objective :math:`P_S^k` as a problem, built and checked once."""
        return self._coverage_problem  # type: ignore[attr-defined]

    def position_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Box of each sensor's centre, shapes (N, 2) and (N, 2), metres.

        The configuration space C: the square shrunk by the sensor's platform
        (at heading 0), so that the whole platform lies in S; the square
        itself for a point sensor.
        """
        lo, hi = self._bounds
        return lo.copy(), hi.copy()

    @functools.cached_property
    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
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
        return self.coverage_problem.value(positions)

    def objectives(self, configurations: np.ndarray) -> np.ndarray:
        """Exact :math:`P_S^k` of each of ``configurations`` (M, N, 2), shape (M,),
        vectorised (bit-identical to :meth:`objective`)."""
        return self.coverage_problem.values(configurations)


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
    stacked : tuple of (int, int)
        Pairs ``(i, j)`` (0-based, ``i < j``) of near-coincident sensors
        (:func:`stacked_pairs`): a degenerate optimum of eq. (3.2), which
        counts two coincident disks as two detections; the message says so
        and suggests ``min_separation``.
    status : Status
        NLP methods: the solver's verdict on the stage that produced the
        winning point (``OPTIMAL``, ``OPTIMAL_INACCURATE``,
        ``LIMIT_REACHED``, ``SOLVER_ERROR``), ``OPTIMAL`` becoming
        ``OPTIMAL_INACCURATE`` when the exact refinement stopped before
        certifying a local maximum; ``INFEASIBLE`` when the placement
        violates a constraint beyond tolerance.  For the constructive
        baselines (boundary, lattice, lloyd, greedy) ``OPTIMAL`` only means
        that the construction completed with a feasible placement: they
        make no optimality claim.  Keyword-only, as ``message`` and ``stats``.
    message : str
        The solver's own status text and any notes.
    stats : SolverStats
        Solver name, iterations (summed over starts and stages), wall time;
        for the NLP methods ``extra`` holds ``starts`` (tried),
        ``start_labels``, ``start_objectives`` (exact, before the NLP) and
        ``objectives`` (after it), best first; ``best_start``;
        ``refined_from`` (exact value before the refinement); ``certified``
        (the placement is a certified local maximum of the exact objective,
        :func:`mpsensor.placement.refine_exact`); ``n_tracks``; and the
        seconds spent building the constructive starts, in the NLP and in
        the refinement (``time_starts_s``, ``time_nlp_s``,
        ``time_refine_s``).
    """

    positions: np.ndarray
    objective: float
    surrogate_objective: float
    method: PlacementMethod
    max_violation: float = 0.0
    stacked: tuple[tuple[int, int], ...] = ()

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
    worst = max(violation_parts(problem, positions).values())
    tol = FEASIBILITY_TOL * problem.side
    return worst - tol if worst > tol else 0.0


#: What each part of :func:`violation_parts` is, for messages.
VIOLATION_NAMES = {
    "box": "the box (a platform outside S)",
    "separation": "the separation",
    "obstacles": "an obstacle (a platform overlapping it)",
}


def violation_parts(problem: PlacementProblem, positions: np.ndarray) -> dict[str, float]:
    """The largest violation of each kind of constraint, metres, no tolerance:
    ``{"box": ..., "separation": ..., "obstacles": ...}`` (0 where none is
    broken); :func:`feasibility` is their maximum less the tolerance."""
    p = np.asarray(positions, dtype=float)
    lo, hi = problem.position_bounds()
    parts = {"box": float(max(np.max(lo - p), np.max(p - hi), 0.0))}
    parts["separation"] = 0.0
    sep = problem.separation_matrix()
    if sep is not None and len(p) > 1:
        d = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=2)
        iu = np.triu_indices(len(p), 1)
        parts["separation"] = float(np.max(sep[iu] - d[iu], initial=0.0))
    worst = 0.0
    for i, planes in enumerate(cobstacle_halfplanes(problem)):
        for n, b in planes:
            worst = max(worst, -float(np.max(n @ p[i] - b)))  # > 0: depth inside
    parts["obstacles"] = worst
    return parts


def stacked_pairs(problem: PlacementProblem, positions: np.ndarray) -> tuple[tuple[int, int], ...]:
    """Pairs of near-coincident sensors, 0-based ``(i, j)`` with ``i < j``.

    Sensors ``i`` and ``j`` are stacked when their centres are closer than
    ``COINCIDENT_FRACTION * min(r_i, r_j)``.  Without a separation
    constraint eq. (3.2) rewards such placements (two coincident disks
    detect every track through them twice); the detections are then not
    spatially distributed.
    """
    p = np.asarray(positions, dtype=float)
    r = np.asarray(problem.radii)
    d = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=2)
    close = d < COINCIDENT_FRACTION * np.minimum(r[:, None], r[None, :])
    i, j = np.nonzero(np.triu(close, 1))
    return tuple((int(a), int(b)) for a, b in zip(i, j, strict=True))


def stacking_note(pairs: tuple[tuple[int, int], ...]) -> str:
    """The message about stacked sensors (1-based numbers), or ``""``."""
    if not pairs:
        return ""
    shown = ", ".join(f"{i + 1}&{j + 1}" for i, j in pairs[:8])
    more = f" and {len(pairs) - 8} more" if len(pairs) > 8 else ""
    return (
        f"degenerate placement: {len(pairs)} pair(s) of near-coincident sensors "
        f"({shown}{more}; centres closer than {COINCIDENT_FRACTION:g} r): eq. (3.2) counts "
        "two coincident disks as two detections; set min_separation (a distance in "
        "metres, or 'disjoint') for spatially distributed detections"
    )


def move_violation(
    problem: PlacementProblem, positions: np.ndarray, sensor: int, candidates: np.ndarray
) -> np.ndarray:
    """Largest constraint violation (metres, 0 if none) of moving one sensor.

    Vectorized over candidate positions of sensor ``sensor`` with the
    others at ``positions`` (N, 2): the box of its configuration space,
    its C-obstacles and the separation from every other sensor, each with
    no tolerance.  ``candidates`` (M, 2); returns shape (M,).
    """
    c = np.asarray(candidates, dtype=float)
    lo, hi = problem.position_bounds()
    worst = np.maximum(np.max(lo[sensor] - c, axis=1), np.max(c - hi[sensor], axis=1))
    worst = np.maximum(worst, 0.0)
    for nrm, off in cobstacle_halfplanes(problem)[sensor]:
        worst = np.maximum(worst, -np.max(c @ nrm.T - off, axis=1))
    sep = problem.separation_matrix()
    if sep is not None and len(positions) > 1:
        others = np.delete(np.arange(len(positions)), sensor)
        d = np.linalg.norm(c[:, None, :] - np.asarray(positions)[None, others], axis=2)
        worst = np.maximum(worst, np.max(sep[sensor, others][None] - d, axis=1))
    return worst


def sensor_violations(problem: PlacementProblem, positions: np.ndarray) -> np.ndarray:
    """Largest constraint violation of each sensor (N,), metres, no tolerance.

    Box, C-obstacles and separation (charged to both sensors of a pair);
    vectorized over the sensors (:func:`sensor_violations_many` of one
    placement).
    """
    return sensor_violations_many(problem, np.asarray(positions, dtype=float)[None])[0]


def sensor_violations_many(problem: PlacementProblem, placements: np.ndarray) -> np.ndarray:
    """:func:`sensor_violations` of many placements (S, N, 2) at once: (S, N), metres."""
    p = np.asarray(placements, dtype=float)
    lo, hi = problem.position_bounds()
    worst = np.maximum(np.max(lo - p, axis=2), np.max(p - hi, axis=2))
    worst = np.maximum(worst, 0.0)
    for nrm, off in _stacked_halfplanes(problem):  # (N, m, 2), (N, m) per obstacle
        worst = np.maximum(worst, -np.max(np.einsum("nmj,snj->snm", nrm, p) - off, axis=2))
    sep = problem.separation_matrix()
    if sep is not None and p.shape[1] > 1:
        d = np.linalg.norm(p[:, :, None, :] - p[:, None, :, :], axis=3)
        short = sep - d
        diag = np.arange(p.shape[1])
        short[:, diag, diag] = -np.inf
        worst = np.maximum(worst, np.max(short, axis=2))
    return worst


@functools.lru_cache(maxsize=32)
def _stacked_halfplanes(problem: PlacementProblem) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per obstacle, the half-planes of every sensor's C-obstacle stacked over
    the sensors, padded with copies of an edge: (N, m, 2), (N, m)."""
    per_sensor = cobstacle_halfplanes(problem)
    out = []
    for j in range(len(problem.workspace.obstacles)):
        planes = [per_sensor[i][j] for i in range(problem.n_sensors)]
        m = max(len(off) for _, off in planes)
        nrm = np.stack([np.vstack([n] + [n[:1]] * (m - len(o))) for n, o in planes])
        off = np.stack([np.concatenate([o, np.repeat(o[:1], m - len(o))]) for _, o in planes])
        out.append((nrm, off))
    return out


@functools.lru_cache(maxsize=32)
def cobstacle_halfplanes(
    problem: PlacementProblem,
) -> list[list[tuple[np.ndarray, np.ndarray]]]:
    """Half-planes (outward normals, offsets) of every sensor's C-obstacles,
    cached per problem."""
    return [[halfplanes(poly) for poly in cobs] for cobs in problem.c_obstacles()]
