r"""Optimal initial placement, eq. (3.2), as a CasADi NLP (layer 3).

Problem (3.2): choose the sensor positions :math:`\mathcal X` that maximize
the track coverage :math:`P_S^k(\mathcal X)` (sec. 3.1) with every sensor in
the square.  :math:`P_S^k` is piecewise smooth with kinks and jumps, so the
NLP maximizes a **smoothed surrogate** and every result is **re-scored
exactly** with :func:`mpsensor.coverage.track_coverage` at the problem's
boundary step.

Surrogate
    A fixed set of :math:`T` sample tracks :math:`(b_t, \hat u_t)`: entry
    points of the problem's boundary discretization (every ``stride``-th
    intercept) times ``n_headings`` headings at the midpoints of a uniform
    grid of the model's heading coordinate (the angle for ``"paper"``, its
    sine for ``"isotropic"``).  With :math:`\sigma(z) = (1 + \tanh(z/2))/2`
    (bounded: no overflow), track :math:`t` "hits" disk :math:`i` softly with

    .. math::
        h_{ti} = \sigma\!\Big(\frac{r_i^2 - d_{ti}^2}{2 r_i \varepsilon}\Big)\,
                 \sigma\!\Big(\frac{s_{ti} + r_i}{\varepsilon}\Big)

    (:math:`d` the distance from :math:`p_i` to the track's line and
    :math:`s` the position of its foot along the track; for
    ``geometry="chord"`` a third factor requires :math:`s \le \ell_t + r_i`,
    :math:`\ell_t` the chord length), and is detected at least :math:`k`
    times softly with :math:`\sigma((\sum_i h_{ti} - k + \tfrac12)/\tau)`.
    The surrogate is the mean over tracks.  It uses no square root, arcsine
    or unbounded exponential, so it is smooth everywhere the solver goes.
    The smoothing ``s`` sets :math:`\varepsilon = 0.25\,s\,\bar r` and
    :math:`\tau = 0.5\,s`; as :math:`s \to 0` every factor tends to the exact
    indicator (up to the :math:`r_i` slack behind the entry point, which only
    matters for disks behind it), so the surrogate tends to the fraction of
    the sample tracks detected at least :math:`k` times, which converges to
    :math:`P_S^k` at the problem's step as ``n_headings`` grows and
    ``stride`` is 1.  A continuation loop solves at ``s = 1, 0.35, 0.12``
    (coarse to sharp; :data:`SMOOTHING_SCHEDULE`), warm-starting each stage.

Constraints
    The box :math:`0 \le x_i, y_i \le L`, shrunk by the sensor's platform
    so that the platform lies in S (the configuration space; simple bounds);
    ``min_separation``
    (a distance, or ``"disjoint"`` for :math:`r_i + r_j`) as
    :math:`\lVert p_i - p_j\rVert^2 \ge s_{ij}^2`; with obstacles, each
    platform (at its fixed heading) outside every C-obstacle (App. D,
    :func:`mpsensor.geometry.c_obstacle`), written as a log-sum-exp smooth
    max over the C-obstacle's edge half-planes that is conservative by at most
    ``1e-3 L``.  Every returned placement is checked exactly against these
    constraints (tolerance :data:`FEASIBILITY_TOL` times ``L``); a violated
    one gives status ``INFEASIBLE``.

The CasADi function of the surrogate and the solver are built once per
problem and reused across starts and continuation stages.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import optimize
from scipy.spatial import cKDTree

from mpsensor._casadi import in_jit_dir, jit_options
from mpsensor._validation import check_choice, check_int, check_positive, check_radii
from mpsensor.bounds import boundary_configuration, total_coverage_count
from mpsensor.coverage import (
    GEOMETRIES,
    MODELS,
    boundary_intercepts,
    coverage_gain,
    track_coverage,
)
from mpsensor.geometry import c_obstacle, halfplanes
from mpsensor.scenario import Platform, Scenario, Workspace
from mpsensor.status import SolverStats, Status, from_nlpsol

__all__ = [
    "FEASIBILITY_TOL",
    "METHODS",
    "PlacementProblem",
    "PlacementResult",
    "feasibility",
    "smoothed_coverage",
    "solve_placement",
]

#: Relative tolerance (times the side L) of the feasibility checks.
FEASIBILITY_TOL = 1e-6

METHODS = ("ipopt", "sqp", "boundary", "lattice", "lloyd", "greedy", "differential_evolution")

#: Continuation schedule of the smoothing parameter (coarse to sharp).
SMOOTHING_SCHEDULE = (1.0, 0.35, 0.12)


# ---------------------------------------------------------------- problem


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
        Required detections (the paper places with ``k = 2``).
    boundary_step : float
        Step of the exact objective (must divide the side), metres.
    model, geometry : str
        Track model and geometry (see :mod:`mpsensor.coverage`).
    min_separation : float, "disjoint" or None
        Minimum distance between sensor centres, metres; ``"disjoint"`` means
        :math:`r_i + r_j` (spatially distributed detections).
    platforms : Platform, sequence of Platform, or None
        Footprints (at heading 0) that must not overlap obstacles; ``None``
        treats the sensors as points.
    """

    workspace: Workspace
    radii: tuple[float, ...]
    k: int
    boundary_step: float
    model: str = "paper"
    geometry: str = "ray"
    min_separation: float | str | None = None
    platforms: tuple[Platform | None, ...] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.workspace, Workspace):
            raise ValueError(
                f"workspace: must be a mpsensor.scenario.Workspace, got {self.workspace!r}"
            )
        radii = np.atleast_1d(np.asarray(self.radii, dtype=float))
        if radii.ndim != 1 or len(radii) < 1:
            raise ValueError(f"radii: must be a non-empty 1-d array, got {self.radii!r}")
        radii = check_radii("radii", radii, len(radii))
        object.__setattr__(self, "radii", tuple(float(r) for r in radii))
        k = check_int("k", self.k, minimum=1)
        if k > len(radii):
            raise ValueError(f"k: must be <= the number of sensors ({len(radii)}), got {k}")
        side = self.workspace.side
        step = check_positive("boundary_step", self.boundary_step)
        boundary_intercepts(side, step)  # validates that the step divides the side
        check_choice("model", self.model, MODELS)
        check_choice("geometry", self.geometry, GEOMETRIES)
        sep = self.min_separation
        if sep is not None and sep != "disjoint":
            check_positive("min_separation", sep, allow_zero=True)
        plats = self.platforms
        if plats is not None:
            if isinstance(plats, Platform):
                plats = (plats,) * len(radii)
            plats = tuple(plats)
            if len(plats) != len(radii):
                raise ValueError(
                    f"platforms: must be one Platform or {len(radii)} of them, got {len(plats)}"
                )
            for i, p in enumerate(plats):
                if p is not None and not isinstance(p, Platform):
                    raise ValueError(f"platforms[{i}]: must be a Platform or None, got {p!r}")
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
            positions,
            np.asarray(self.radii),
            self.side,
            self.k,
            boundary_step=self.boundary_step,
            model=self.model,
            geometry=self.geometry,
        )


@dataclass(frozen=True)
class PlacementResult:
    """Outcome of :func:`solve_placement`.

    Attributes
    ----------
    positions : ndarray, shape (N, 2)
        The placement, metres (the best feasible one found).
    objective : float
        Exact :math:`P_S^k` of ``positions`` (sweep at the problem's step).
    surrogate_objective : float
        The smoothed surrogate at ``positions`` (sharpest smoothing used);
        NaN for methods without a surrogate.
    status : Status
        ``OPTIMAL`` / ``OPTIMAL_INACCURATE`` (solver converged, placement
        feasible), ``LIMIT_REACHED``, ``INFEASIBLE`` (the placement violates a
        constraint beyond tolerance), ``SOLVER_ERROR``.  For the constructive
        baselines (boundary, lattice, lloyd, greedy) ``OPTIMAL`` only means
        that the construction completed with a feasible placement: they
        make no optimality claim.
    message : str
        The solver's own status text and any notes.
    stats : SolverStats
        Solver name, iterations (summed over starts and stages), wall time,
        ``extra["starts"]`` tried, ``extra["objectives"]`` per start.
    method : str
    max_violation : float
        Largest constraint violation of ``positions``, metres (0 if none).
    """

    positions: np.ndarray
    objective: float
    surrogate_objective: float
    status: Status
    message: str
    stats: SolverStats
    method: str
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
    for i, planes in enumerate(_cobstacle_halfplanes(problem)):
        for n, b in planes:
            inside = -float(np.max(n @ p[i] - b))  # > 0: depth inside
            worst = max(worst, inside)
    return worst - tol if worst > tol else 0.0


@functools.lru_cache(maxsize=32)
def _cobstacle_halfplanes(problem: PlacementProblem) -> list[list[tuple[np.ndarray, np.ndarray]]]:
    """Half-planes of every sensor's C-obstacles (cached per problem)."""
    return [[halfplanes(poly) for poly in cobs] for cobs in problem.c_obstacles()]


# ---------------------------------------------------------------- surrogate


def _sample_tracks(problem: PlacementProblem, n_headings: int, max_tracks: int):
    """Sample tracks (T, 5): bx, by, ux, uy, chord length."""
    ib = boundary_intercepts(problem.side, problem.boundary_step)
    stride = max(1, math.ceil(len(ib.points) * n_headings / max_tracks))
    pts, nrm = ib.points[::stride], ib.normals[::stride]
    grid = -1.0 + (2.0 * np.arange(n_headings) + 1.0) / n_headings  # midpoints in (-1, 1)
    rel = grid * (math.pi / 2) if problem.model == "paper" else np.arcsin(grid)
    base = np.arctan2(nrm[:, 1], nrm[:, 0])
    ang = (base[:, None] + rel[None, :]).ravel()
    b = np.repeat(pts, n_headings, axis=0)
    ux, uy = np.cos(ang), np.sin(ang)
    side = problem.side
    with np.errstate(divide="ignore", invalid="ignore"):
        tx = np.where(
            ux > 1e-15, (side - b[:, 0]) / ux, np.where(ux < -1e-15, -b[:, 0] / ux, np.inf)
        )
        ty = np.where(
            uy > 1e-15, (side - b[:, 1]) / uy, np.where(uy < -1e-15, -b[:, 1] / uy, np.inf)
        )
    chord = np.maximum(np.minimum(tx, ty), 0.0)
    if problem.geometry == "ray":
        chord = np.full_like(chord, 1e3 * side)  # inactive factor
    return np.column_stack([b, ux, uy, chord]), stride


def _sigmoid(z):
    import casadi as ca  # the one import site of casadi is this module

    return 0.5 * (1.0 + ca.tanh(0.5 * z))


class _Surrogate:
    """CasADi surrogate of P_S^k for one problem (built once)."""

    def __init__(self, problem: PlacementProblem, n_headings: int, max_tracks: int):
        import casadi as ca

        self.problem = problem
        n = problem.n_sensors
        radii = np.asarray(problem.radii)
        self.tracks, self.stride = _sample_tracks(problem, n_headings, max_tracks)
        self.n_tracks = len(self.tracks)
        x = ca.SX.sym("x", 2 * n)
        d = ca.SX.sym("d", 5)
        eps = ca.SX.sym("eps")
        tau = ca.SX.sym("tau")
        px, py = x[0::2], x[1::2]
        vx, vy = px - d[0], py - d[1]
        along = vx * d[2] + vy * d[3]
        perp = vx * d[3] - vy * d[2]
        r = ca.DM(radii)
        hit = _sigmoid((r**2 - perp**2) / (2.0 * r * eps)) * _sigmoid((along + r) / eps)
        if problem.geometry == "chord":
            hit = hit * _sigmoid((d[4] - along + r) / eps)
        out = _sigmoid((ca.sum1(hit) - problem.k + 0.5) / tau)
        track = ca.Function("track", [x, d, eps, tau], [out])
        mapped = track.map(self.n_tracks, "thread", 2)
        X = ca.MX.sym("X", 2 * n)
        P = ca.MX.sym("P", 2)
        value = ca.sum2(mapped(X, ca.DM(self.tracks.T), P[0], P[1])) / self.n_tracks
        self.x, self.p, self.value = X, P, value
        self.function = ca.Function("surrogate", [X, P], [value])
        self.r_mean = float(radii.mean())

    def params(self, smoothing: float) -> list[float]:
        return [0.25 * smoothing * self.r_mean, 0.5 * smoothing]

    def __call__(self, positions: np.ndarray, smoothing: float) -> float:
        return float(self.function(np.asarray(positions, float).ravel(), self.params(smoothing)))


def smoothed_coverage(
    problem: PlacementProblem,
    positions: np.ndarray,
    smoothing: float,
    *,
    n_headings: int = 32,
    max_tracks: int = 6000,
) -> float:
    """The placement NLP's smoothed surrogate of :math:`P_S^k` (see module docs).

    Parameters
    ----------
    problem : PlacementProblem
    positions : array_like, shape (N, 2)
    smoothing : float
        Smoothing ``s > 0``; the surrogate tends to the sampled-track
        estimate of :math:`P_S^k` as ``s -> 0``.
    n_headings : int
        Headings per sampled entry point.
    max_tracks : int
        Largest number of sample tracks (entry points are strided to fit).

    Returns
    -------
    float
    """
    check_positive("smoothing", smoothing)
    return _Surrogate(problem, n_headings, max_tracks)(positions, smoothing)


# ---------------------------------------------------------------- NLP


_NLP_CACHE: dict[tuple, _NLP] = {}


def _get_nlp(problem, method, options, n_headings, max_tracks) -> _NLP:
    """Build once per problem (shape, data and solver settings), reuse after."""
    key = (problem, method, repr(sorted(options.items())), n_headings, max_tracks)
    nlp = _NLP_CACHE.get(key)
    if nlp is None:
        if len(_NLP_CACHE) >= 8:
            _NLP_CACHE.pop(next(iter(_NLP_CACHE)))
        try:
            nlp = _NLP(problem, method, options, n_headings, max_tracks)
        except RuntimeError as exc:  # CasADi rejects unknown or ill-typed options
            raise ValueError(f"options: not accepted by {method}: {exc}") from None
        _NLP_CACHE[key] = nlp
    return nlp


class _NLP:
    """The CasADi NLP of one problem: surrogate, constraints, one solver."""

    def __init__(
        self,
        problem: PlacementProblem,
        method: str,
        options: dict[str, Any],
        n_headings: int,
        max_tracks: int,
    ):
        import casadi as ca

        self.problem = problem
        self.surrogate = _Surrogate(problem, n_headings, max_tracks)
        X, P = self.surrogate.x, self.surrogate.p
        n, side = problem.n_sensors, problem.side
        g, lbg = [], []
        sep = problem.separation_matrix()
        if sep is not None:
            for i in range(n):
                for j in range(i + 1, n):
                    dx, dy = X[2 * i] - X[2 * j], X[2 * i + 1] - X[2 * j + 1]
                    g.append(dx * dx + dy * dy)
                    lbg.append(sep[i, j] ** 2)
        margin = 1e-3 * side
        for i, cobs in enumerate(problem.c_obstacles()):
            pi = ca.vertcat(X[2 * i], X[2 * i + 1])
            for poly in cobs:
                nrm, off = halfplanes(poly)
                beta = math.log(len(off)) / margin
                z = ca.mtimes(ca.DM(nrm), pi) - ca.DM(off)
                g.append(ca.logsumexp(beta * z) / beta)  # smooth max >= max
                lbg.append(math.log(len(off)) / beta)  # LSE >= log(m)/beta => max >= 0
        self.n_g = len(g)
        nlp = {"x": X, "p": P, "f": -self.surrogate.value}
        if g:
            nlp["g"] = ca.vertcat(*g)
        self.lbg = np.array(lbg)
        self.ubg = np.full(len(lbg), np.inf)
        lo, hi = problem.position_bounds()
        self.lbx = lo.ravel()
        self.ubx = hi.ravel()
        self.method = method
        jit = jit_options()
        if method == "ipopt":
            opts = {
                "ipopt.print_level": 0,
                "print_time": False,
                "ipopt.sb": "yes",
                "ipopt.hessian_approximation": "limited-memory",
                "ipopt.max_iter": 80,
                "ipopt.tol": 1e-5,
                "ipopt.acceptable_tol": 1e-3,
            }
            opts.update(jit)
            opts.update(
                {
                    f"ipopt.{k}" if not k.startswith(("ipopt.", "print", "jit")) else k: v
                    for k, v in options.items()
                }
            )
            with in_jit_dir():
                self.solver = ca.nlpsol("placement", "ipopt", nlp, opts)
        else:
            opts = {
                "print_time": False,
                "print_header": False,
                "print_iteration": False,
                "print_status": False,
                "hessian_approximation": "limited-memory",
                "max_iter": 100,
                "qpsol": "qrqp",
                "qpsol_options": {
                    "print_iter": False,
                    "print_header": False,
                    "error_on_fail": False,
                },
                "error_on_fail": False,
            }
            opts.update(jit)
            opts.update(options)
            with in_jit_dir():
                self.solver = ca.nlpsol("placement", "sqpmethod", nlp, opts)

    def solve(self, x0: np.ndarray, smoothing: float) -> tuple[np.ndarray, Status, str, int]:
        try:
            sol = self.solver(
                x0=x0,
                p=self.surrogate.params(smoothing),
                lbx=self.lbx,
                ubx=self.ubx,
                lbg=self.lbg if self.n_g else [],
                ubg=self.ubg if self.n_g else [],
            )
        except RuntimeError as exc:  # CasADi raises on hard failures
            return x0, Status.SOLVER_ERROR, f"{self.method}: {exc}", 0
        stats = self.solver.stats()
        x = np.asarray(sol["x"]).ravel()
        if not np.all(np.isfinite(x)):
            return x0, Status.SOLVER_ERROR, f"{self.method}: non-finite iterate", 0
        it = int(stats.get("iter_count", 0) or 0)
        return x, from_nlpsol(self.method, stats), str(stats.get("return_status", "")), it


# ---------------------------------------------------------------- baselines


def _perimeter_layout(problem: PlacementProblem) -> np.ndarray:
    """App. B/C boundary layout: the provable 'sides' layout when there are
    enough sensors (the rest on an inner lattice), else N equally spaced by
    arc length along the perimeter."""
    n, side = problem.n_sensors, problem.side
    r = float(min(problem.radii))
    need = total_coverage_count(side, r)
    if n < need:
        return boundary_configuration(side, float(np.mean(problem.radii)), n)
    ring = boundary_configuration(side, r, layout="sides")
    extra = n - need
    if extra == 0:
        return ring
    m = math.ceil(math.sqrt(extra))
    g = (np.arange(m) + 0.5) / m * (side - 4 * r) + 2 * r
    inner = np.array([(x, y) for y in g for x in g])[:extra]
    return np.vstack([ring, inner])


def _lattice(problem: PlacementProblem) -> tuple[np.ndarray, float]:
    """Best regular grid (nx x ny cells, margins) by the exact objective."""
    n, side = problem.n_sensors, problem.side
    best, best_val = None, -1.0
    for nx in range(1, n + 1):
        ny = math.ceil(n / nx)
        for frac in (0.0, 0.25, 0.5):  # margin as a fraction of the spacing
            xs = (
                (np.arange(nx) + frac) / max(nx - 1 + 2 * frac, 1e-12) * side
                if nx > 1
                else [side / 2]
            )
            ys = (
                (np.arange(ny) + frac) / max(ny - 1 + 2 * frac, 1e-12) * side
                if ny > 1
                else [side / 2]
            )
            pts = np.array([(x, y) for y in ys for x in xs])[:n]
            if feasibility(problem, pts) > 0:
                continue
            val = problem.objective(pts)
            if val > best_val:
                best, best_val = pts, val
    if best is None:  # no feasible grid: the best infeasible one is reported
        best = np.array([((i % n) + 0.5) / n * side for i in range(n)])[:, None].repeat(2, 1)
    return best, best_val


def _free_grid(problem: PlacementProblem, per_side: int) -> np.ndarray:
    """Grid points of S whose centre position is obstacle-feasible for sensor 0."""
    side = problem.side
    g = np.linspace(0.0, side, per_side)
    pts = np.array(np.meshgrid(g, g)).reshape(2, -1).T
    ok = np.ones(len(pts), dtype=bool)
    for i_cobs in problem.c_obstacles()[:1]:
        for poly in i_cobs:
            nrm, off = halfplanes(poly)
            ok &= np.max(pts @ nrm.T - off, axis=1) >= 0
    return pts[ok]


def _lloyd(problem: PlacementProblem, rng: np.random.Generator, iters: int = 100) -> np.ndarray:
    """Area coverage by Lloyd's algorithm (centroidal Voronoi) on a density grid."""
    dens = _free_grid(problem, 120)
    p = dens[rng.choice(len(dens), problem.n_sensors, replace=False)]
    tree_pts = cKDTree(dens)
    for _ in range(iters):
        owner = cKDTree(p).query(dens)[1]
        new = np.array(
            [dens[owner == i].mean(axis=0) if np.any(owner == i) else p[i] for i in range(len(p))]
        )
        new = dens[tree_pts.query(new)[1]]  # stay on free points
        if np.allclose(new, p):
            break
        p = new
    return p


def _greedy(problem: PlacementProblem, per_side: int = 41) -> np.ndarray:
    """Sensor by sensor: each new sensor where it adds the most P_S^min(k, m)."""
    side = problem.side
    cand = _free_grid(problem, per_side)
    radii = np.asarray(problem.radii)
    sep = problem.separation_matrix()
    kw = dict(boundary_step=problem.boundary_step, model=problem.model, geometry=problem.geometry)
    placed: list[np.ndarray] = []
    far = np.array([-1e3 * side, -1e3 * side])  # a parked sensor covers (almost) nothing
    for m in range(problem.n_sensors):
        k_m = min(problem.k, m + 1)
        pos = np.array([*placed, far])
        base = track_coverage(pos, radii[: m + 1], side, k_m, **kw)
        ok = np.ones(len(cand), dtype=bool)
        if sep is not None:
            for j, q in enumerate(placed):
                ok &= np.linalg.norm(cand - q, axis=1) >= sep[m, j]
        c = cand[ok] if ok.any() else cand
        gains = coverage_gain(pos, radii[: m + 1], side, k_m, m, c, **kw) + base
        # ties (e.g. no single sensor can add a k-fold detection yet) are
        # broken by the gain in single coverage, then by the distance to the
        # sensors already placed, so sensors do not pile up
        single = coverage_gain(pos, radii[: m + 1], side, 1, m, c, **kw)
        spread = (
            np.min(np.linalg.norm(c[:, None, :] - np.array(placed)[None], axis=2), axis=1)
            if placed
            else np.zeros(len(c))
        )  # and then by the distance to the sensors already placed
        best = np.lexsort((spread, np.round(single, 12), np.round(gains, 12)))[-1]
        placed.append(c[int(best)])
    return np.array(placed)


# ---------------------------------------------------------------- solve


def solve_placement(
    problem: PlacementProblem,
    *,
    method: str = "ipopt",
    initial: np.ndarray | None = None,
    n_starts: int = 4,
    options: dict[str, Any] | None = None,
    rng: np.random.Generator | int | None = None,
    n_headings: int = 24,
    max_tracks: int = 2000,
    smoothing: Sequence[float] = SMOOTHING_SCHEDULE,
) -> PlacementResult:
    """Solve the placement problem (3.2).

    Parameters
    ----------
    problem : PlacementProblem
    method : str
        ``"ipopt"`` (default) or ``"sqp"`` (CasADi ``sqpmethod``): the
        smoothed NLP with continuation and multistart.  Baselines in the same
        API: ``"boundary"`` (App. B/C perimeter layout), ``"lattice"`` (best
        regular grid), ``"lloyd"`` (area-coverage centroidal Voronoi),
        ``"greedy"`` (sensor by sensor over a candidate grid with
        :func:`mpsensor.coverage.coverage_gain`), ``"differential_evolution"``
        (scipy, on the exact objective; slow, strong global reference).
    initial : array_like, shape (N, 2), optional
        First start (NLP methods) / initial population member (DE).
    n_starts : int
        NLP starts: ``initial`` if given, then the App. B/C boundary layout,
        then uniform random placements (seeded by ``rng``).  A feasible start
        with :math:`P_S^k = 1` (the global maximum) ends the search at once.
    options : dict, optional
        Solver options (IPOPT options without the ``ipopt.`` prefix, e.g.
        ``{"max_iter": 50}``; sqpmethod options; for DE the keyword arguments
        of :func:`scipy.optimize.differential_evolution`).
    rng : numpy.random.Generator, int or None
        Random source.
    n_headings, max_tracks : int
        Sample tracks of the surrogate (see :func:`smoothed_coverage`).
    smoothing : sequence of float
        Continuation schedule, coarse to sharp.

    Returns
    -------
    PlacementResult
        Always returned for routine solver failures (status and message);
        only invalid arguments raise.
    """
    if not isinstance(problem, PlacementProblem):
        raise ValueError(f"problem: must be a PlacementProblem, got {problem!r}")
    check_choice("method", method, METHODS)
    n_starts = check_int("n_starts", n_starts, minimum=1)
    rng = np.random.default_rng(rng)
    options = dict(options or {})
    n = problem.n_sensors
    if initial is not None:
        initial = np.asarray(initial, dtype=float)
        if initial.shape != (n, 2) or not np.all(np.isfinite(initial)):
            raise ValueError(f"initial: must be a finite array of shape ({n}, 2), got {initial!r}")
    t0 = time.perf_counter()

    if method in ("ipopt", "sqp"):
        return _solve_nlp(
            problem,
            method,
            initial,
            n_starts,
            options,
            rng,
            n_headings,
            max_tracks,
            tuple(smoothing),
            t0,
        )

    message = ""
    iterations = 0
    if method == "boundary":
        pos = _perimeter_layout(problem)
    elif method == "lattice":
        pos, _ = _lattice(problem)
    elif method == "lloyd":
        pos = _lloyd(problem, rng)
    elif method == "greedy":
        pos = _greedy(problem)
    else:
        pos, iterations, message, de_status = _differential_evolution(
            problem, initial, options, rng
        )
    pos = np.asarray(pos, dtype=float)
    viol = feasibility(problem, pos)
    status = Status.OPTIMAL if viol <= 0 else Status.INFEASIBLE
    if method == "differential_evolution" and viol <= 0:
        status = de_status  # LIMIT_REACHED when scipy stopped at maxiter
    if viol > 0:
        message = (message + "; " if message else "") + f"constraints violated by {viol:.3g} m"
    return PlacementResult(
        positions=pos,
        objective=problem.objective(pos),
        surrogate_objective=float("nan"),
        status=status,
        message=message or f"{method} layout",
        stats=SolverStats(method, iterations, time.perf_counter() - t0, {"starts": 1}),
        method=method,
        max_violation=viol,
    )


def _random_start(problem: PlacementProblem, rng: np.random.Generator) -> np.ndarray:
    free = _free_grid(problem, 60)
    jitter = rng.uniform(-0.5, 0.5, (problem.n_sensors, 2)) * problem.side / 60
    pts = free[rng.choice(len(free), problem.n_sensors, replace=len(free) < problem.n_sensors)]
    return np.clip(pts + jitter, 0.0, problem.side)


def _solve_nlp(
    problem, method, initial, n_starts, options, rng, n_headings, max_tracks, schedule, t0
) -> PlacementResult:
    nlp = None  # built on first use (a start at the global maximum needs none)
    starts = []
    if initial is not None:
        starts.append(initial)
    if len(starts) < n_starts:
        starts.append(_perimeter_layout(problem))
    while len(starts) < n_starts:
        starts.append(_random_start(problem, rng))
    best = None
    objectives = []
    iterations = 0
    for x0 in starts:
        lo, hi = problem.position_bounds()
        x = np.clip(np.asarray(x0, float), lo, hi).ravel()
        # the best feasible point seen on this start (start and every stage),
        # by the exact objective: a warm start never comes back worse
        cand = [(x.reshape(-1, 2), None, "initial point")]
        failure = ""
        start_value = problem.objective(x.reshape(-1, 2))
        if start_value >= 1.0 and feasibility(problem, x.reshape(-1, 2)) <= 0:
            # P_S^k = 1 is the global maximum: nothing to improve, and no
            # later start can do better
            objectives.append(start_value)
            best = (
                (True, start_value),
                x.reshape(-1, 2),
                Status.OPTIMAL,
                "the start already has P_S^k = 1 (global maximum)",
                0.0,
            )
            break
        for s in schedule:
            if nlp is None:
                nlp = _get_nlp(problem, method, options, n_headings, max_tracks)
            x, status, text, it = nlp.solve(x, s)
            iterations += it
            if status is Status.SOLVER_ERROR:
                failure = text or "solver failed"
                break
            cand.append((x.reshape(-1, 2), status, text))
        scored = []
        for pos, st, tx in cand:
            viol = feasibility(problem, pos)
            obj = problem.objective(pos) if viol <= 0 else -np.inf
            scored.append(((viol <= 0, obj if viol <= 0 else -viol), pos, st, tx, viol))
        key, pos, st, tx, viol = max(reversed(scored), key=lambda s: s[0])  # ties: latest
        last = cand[-1]
        if st is None:  # the start itself was best: report the solver's last verdict
            st = last[1] if last[1] is not None else Status.SOLVER_ERROR
            tx = f"{last[2] if last[1] is not None else failure}; kept the better initial point"
        elif pos is not last[0]:
            tx = f"{tx}; kept this earlier stage (the last stage: {last[2]})"
        if failure and st is not Status.SOLVER_ERROR:
            tx = f"{tx}; a later stage failed: {failure}"
        if viol > 0:
            st = Status.INFEASIBLE
        objectives.append(key[1] if key[0] else float("nan"))
        if best is None or key > best[0]:
            best = (key, pos, st, tx, viol)
    _, pos, status, text, viol = best
    message = f"{method}: {text}" if text else method
    if viol > 0:
        message += f"; no feasible placement found (violation {viol:.3g} m)"
    return PlacementResult(
        positions=pos,
        objective=problem.objective(pos),
        surrogate_objective=float("nan") if nlp is None else nlp.surrogate(pos, schedule[-1]),
        status=status,
        message=message,
        stats=SolverStats(
            method,
            iterations,
            time.perf_counter() - t0,
            {
                "starts": len(objectives),
                "objectives": objectives,
                "n_tracks": 0 if nlp is None else nlp.surrogate.n_tracks,
            },
        ),
        method=method,
        max_violation=viol,
    )


def _differential_evolution(problem, initial, options, rng):
    n, side = problem.n_sensors, problem.side
    bounds = [(0.0, side)] * (2 * n)
    constraints = []
    sep = problem.separation_matrix()
    if sep is not None or problem.workspace.obstacles:

        def cons(x):
            return -max(feasibility(problem, x.reshape(-1, 2)), 0.0)

        constraints.append(optimize.NonlinearConstraint(cons, 0.0, np.inf))
    kw = dict(maxiter=200, popsize=15, tol=1e-8, polish=False, seed=rng)
    kw.update(options)
    if initial is not None and "init" not in kw:
        pop = np.vstack([initial.ravel(), rng.uniform(0, side, (kw["popsize"] * 2 * n - 1, 2 * n))])
        kw["init"] = pop
    res = optimize.differential_evolution(
        lambda x: -problem.objective(x.reshape(-1, 2)),
        bounds,
        constraints=constraints,
        **kw,
    )
    return (
        res.x.reshape(-1, 2),
        int(res.nit),
        f"differential_evolution: {res.message}",
        Status.OPTIMAL if res.success else Status.LIMIT_REACHED,
    )


@dataclass(frozen=True)
class PlacedScenario:
    """Outcome of :func:`place_scenario`.

    Attributes
    ----------
    scenario : Scenario
        The scenario with its sensors at the placement (unchanged when the
        placement was not used).
    result : PlacementResult
    used : bool
        Whether the sensors were moved (the placement is feasible and the
        moved scenario validates).
    message : str
        Why the placement was not used (empty when it was).
    wall_time : float
        Seconds spent, validation included.
    """

    scenario: Scenario
    result: PlacementResult
    used: bool
    message: str = ""
    wall_time: float = 0.0


def place_scenario(
    scenario: Scenario,
    method: str = "ipopt",
    *,
    rng: np.random.Generator | int | None = None,
    **options: Any,
) -> PlacedScenario:
    """Place a scenario's sensors (eq. 3.2 with ``k = k_partial``) and move them there.

    Parameters
    ----------
    scenario : Scenario
    method : str
        A method of :func:`solve_placement`.
    rng : numpy.random.Generator, int or None
        Seed of the random starts.
    **options
        Passed to :func:`solve_placement`.

    Returns
    -------
    PlacedScenario
        The placement is used only if it is feasible and the moved scenario
        validates (a sensor's platform may not overlap an obstacle at its
        heading); otherwise the scenario is returned unchanged, with the
        reason.
    """
    import dataclasses

    from mpsensor.errors import ScenarioError

    t0 = time.perf_counter()
    problem = PlacementProblem.from_scenario(scenario)
    res = solve_placement(problem, method=method, rng=rng, **options)
    placed, used, message = scenario, False, ""
    if res.feasible:
        sensors = tuple(
            dataclasses.replace(s, position=(float(p[0]), float(p[1])))
            for s, p in zip(scenario.sensors, res.positions, strict=True)
        )
        try:
            placed, used = scenario.replace(sensors=sensors), True
        except ScenarioError as exc:
            message = str(exc)
    else:
        message = f"placement infeasible (max violation {res.max_violation:.3g} m)"
    return PlacedScenario(placed, res, used, message, time.perf_counter() - t0)
