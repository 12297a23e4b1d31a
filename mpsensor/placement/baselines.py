r"""Baselines of the placement problem (3.2): constructions and differential evolution.

:data:`BASELINES` is the one table ``{PlacementMethod: function}`` of the
methods that are not the smoothed NLP; every function has the signature
``f(problem, *, initial, options, rng) -> Layout``:

``boundary``
    The App. B/C perimeter layout (:func:`perimeter_layout`).
``lattice``
    The best regular grid by the exact objective.
``lloyd``
    Area coverage: Lloyd's algorithm (centroidal Voronoi) on a grid.
``greedy``
    Sensor by sensor over a candidate grid, each where it adds the most
    :math:`P_S^{\min(k, m)}` (:func:`mpsensor.coverage.coverage_gain`).
``differential_evolution``
    :func:`scipy.optimize.differential_evolution` on the exact objective
    (slow, a strong global reference); its status comes from
    :func:`mpsensor.status.from_scipy`.

The constructions ignore ``initial`` and ``options``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import optimize
from scipy.spatial import cKDTree

from mpsensor import budget
from mpsensor.bounds import boundary_configuration, total_coverage_count
from mpsensor.coverage import boundary_intercepts, coverage_cones, coverage_gain, track_coverage
from mpsensor.geometry import halfplanes
from mpsensor.placement.problem import PlacementProblem, Progress, feasibility
from mpsensor.scenario import PlacementMethod
from mpsensor.status import Status, from_scipy

__all__ = ["BASELINES", "CandidateGains", "Layout", "free_grid", "perimeter_layout"]

#: Iterations of Lloyd's algorithm (it stops earlier once the sites are fixed).
LLOYD_ITERATIONS = 100
#: Points per side of the density grid of Lloyd's algorithm.
LLOYD_GRID = 120
#: Points per side of the candidate grid of the greedy placement.
GREEDY_GRID = 41


@dataclass(frozen=True)
class Layout:
    """What a baseline returns, before the exact re-scoring and checks.

    Attributes
    ----------
    positions : ndarray, shape (N, 2)
        Sensor centres, metres.
    iterations : int
        Solver iterations (0 for a construction).
    message : str
        The solver's own text (empty for a construction).
    status : Status or None
        The solver's own verdict (differential evolution, through
        :func:`mpsensor.status.from_scipy`); ``None`` for a construction,
        which is ``OPTIMAL`` once its placement is feasible.
    """

    positions: np.ndarray
    iterations: int = 0
    message: str = ""
    status: Status | None = None


Baseline = Callable[..., Layout]


def perimeter_layout(problem: PlacementProblem) -> np.ndarray:
    """App. B/C boundary layout, shape (N, 2): the provable 'sides' layout when
    there are enough sensors (the rest on an inner lattice), else N equally
    spaced by arc length along the perimeter."""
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


def free_grid(problem: PlacementProblem, per_side: int) -> np.ndarray:
    """Grid points of S (``per_side`` per side) whose centre position is
    obstacle-feasible for sensor 0, shape (P, 2)."""
    side = problem.side
    g = np.linspace(0.0, side, per_side)
    pts = np.array(np.meshgrid(g, g)).reshape(2, -1).T
    ok = np.ones(len(pts), dtype=bool)
    for i_cobs in problem.c_obstacles()[:1]:
        for poly in i_cobs:
            nrm, off = halfplanes(poly)
            ok &= np.max(pts @ nrm.T - off, axis=1) >= 0
    return pts[ok]


def _boundary(problem: PlacementProblem, **_: Any) -> Layout:
    return Layout(perimeter_layout(problem))


def _lattice(problem: PlacementProblem, **_: Any) -> Layout:
    """Best regular grid (nx x ny cells, margins) by the exact objective."""
    n, side = problem.n_sensors, problem.side
    grids = []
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
            if not feasibility(problem, pts) > 0:
                grids.append(pts)
    best = None
    if grids:  # one batch for every feasible grid; the first of the best
        best = grids[int(np.argmax(problem.objectives(np.stack(grids))))]
    if best is None:  # no feasible grid: the best infeasible one is reported
        best = np.array([((i % n) + 0.5) / n * side for i in range(n)])[:, None].repeat(2, 1)
    return Layout(best)


def _lloyd(problem: PlacementProblem, *, rng: np.random.Generator, **_: Any) -> Layout:
    """Area coverage by Lloyd's algorithm (centroidal Voronoi) on a density grid."""
    dens = free_grid(problem, LLOYD_GRID)
    p = dens[rng.choice(len(dens), problem.n_sensors, replace=False)]
    tree_pts = cKDTree(dens)
    for _ in range(LLOYD_ITERATIONS):
        owner = cKDTree(p).query(dens)[1]
        new = np.array(
            [dens[owner == i].mean(axis=0) if np.any(owner == i) else p[i] for i in range(len(p))]
        )
        new = dens[tree_pts.query(new)[1]]  # stay on free points
        if np.allclose(new, p):
            break
        p = new
    return Layout(p)


class CandidateGains:
    r"""Exact gains of one more sensor at each of a fixed set of candidates.

    The greedy's inner loop asks, for many configurations of the sensors
    already placed, the gain :math:`\Delta P_S^k` of a new sensor at each of
    the same M candidates.  The gain at an entry point is the overlap of the
    candidate's cone with the set where exactly ``k - 1`` placed sensors
    cover (as in :func:`mpsensor.coverage.coverage_gain`); here the
    candidate cones are computed and sorted once per radius, so one query
    costs a few passes over the (intercepts x candidates) table instead of
    a binary search per candidate and intercept (about 5x faster).  Values
    equal those of ``coverage_gain`` to rounding.
    """

    #: Largest table (intercepts x 2 M) kept; larger problems use coverage_gain.
    MAX_ENTRIES = 4_000_000

    def __init__(self, problem: PlacementProblem, candidates: np.ndarray):
        ib = boundary_intercepts(problem.side, problem.boundary_step)
        self.problem = problem
        self.points, self.normals = ib.points, ib.normals
        self.candidates = candidates
        self.half = math.pi / 2 if problem.model == "paper" else 1.0
        self.ok = len(ib.points) * 2 * len(candidates) <= self.MAX_ENTRIES
        self._tables: dict[float, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def _cones(self, positions: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """Cones (n_b, 2 n) ``[lo | hi]`` in the model's coordinate, in [-a, a]."""
        # chord cones need 14 candidate points per (intercept, disk): chunk them
        per = 14 if self.problem.geometry == "chord" else 1
        chunk = max(1, 2_000_000 // (len(self.points) * per))
        parts = [
            coverage_cones(
                self.points,
                self.normals,
                positions[i : i + chunk],
                radii[i : i + chunk],
                side=self.problem.side,
                geometry=self.problem.geometry,
            )
            for i in range(0, len(positions), chunk)
        ]
        lo = np.concatenate([p[0] for p in parts], axis=1)
        hi = np.concatenate([p[1] for p in parts], axis=1)
        ends = np.concatenate([lo, hi], axis=1)
        if self.problem.model != "paper":
            ends = np.sin(ends)
        return np.clip(ends, -self.half, self.half)  # empty cones stay empty

    def _table(self, radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Per radius: the sorted candidate endpoints shifted row by row (flat),
        their candidate index, the signed endpoints and the signs."""
        if radius not in self._tables:
            m = len(self.candidates)
            q = self._cones(self.candidates, np.full(m, radius))
            order = np.argsort(q, axis=1)
            qs = np.take_along_axis(q, order, axis=1)
            sign = np.where(order >= m, 1.0, -1.0).ravel()
            shifted = (qs + np.arange(len(qs))[:, None] * (4.0 * self.half)).ravel()
            idx = (order % m).ravel().astype(np.int32)
            self._tables[radius] = (shifted, idx, qs.ravel() * sign, sign)
        return self._tables[radius]

    def gains(self, positions: np.ndarray, radii: np.ndarray, k: int, radius: float) -> np.ndarray:
        """P_S^k gain (M,) of adding a sensor of ``radius`` at each candidate to
        the sensors at ``positions`` (n, 2) with ``radii``."""
        shifted, idx, signed_q, sign = self._table(radius)
        n_b = len(self.points)
        width2 = len(shifted) // n_b
        a, n = self.half, len(positions)
        ends = self._cones(positions, radii) if n else np.empty((n_b, 0))
        xs = np.concatenate([np.full((n_b, 1), -a), ends, np.full((n_b, 1), a)], axis=1)
        delta = np.concatenate([[0.0], np.ones(n), -np.ones(n), [0.0]])
        order = np.argsort(xs, axis=1, kind="stable")
        xs = np.take_along_axis(xs, order, axis=1)
        slope = (np.cumsum(delta[order], axis=1)[:, :-1] == k - 1).astype(float)
        cum = np.concatenate(
            [np.zeros((n_b, 1)), np.cumsum(np.diff(xs, axis=1) * slope, axis=1)], axis=1
        )
        # F(q) = cum_j + slope_j (q - x_j) = intercept_j + slope_j q on segment j
        intercept = (cum[:, :-1] - slope * xs[:, :-1]).ravel()
        slope = slope.ravel()
        w = xs.shape[1] - 1  # segments per row
        rows = np.arange(n_b)[:, None]
        # segment of each (sorted) query: the breakpoints at or before it, minus one
        first = np.searchsorted(shifted, (xs[:, :-1] + rows * (4.0 * a)).ravel(), "left")
        seg = np.cumsum(np.bincount(first, minlength=len(shifted) + 1)[:-1]).reshape(n_b, width2)
        seg -= rows * w + 1
        np.clip(seg, 0, w - 1, out=seg)
        seg += rows * w
        flat = seg.ravel()
        weights = intercept[flat] * sign + slope[flat] * signed_q
        total = np.bincount(idx, weights=weights, minlength=len(self.candidates))
        return total / (n_b * 2.0 * a)


@functools.lru_cache(maxsize=1)
def _greedy_gains(problem: PlacementProblem) -> CandidateGains:
    """The greedy's candidates and their cone tables, built once per problem
    (kept for the last problem only, the tables take up to about 100 MB per
    radius): the greedy is a start of every NLP solve, and sorting the
    tables is most of its cost (measured on Scenario 2: 1.0 of 1.2 s)."""
    return CandidateGains(problem, free_grid(problem, GREEDY_GRID))


def _greedy(problem: PlacementProblem, *, progress: Progress | None = None, **_: Any) -> Layout:
    """Sensor by sensor: each new sensor where it adds the most P_S^min(k, m)."""
    side = problem.side
    fixed = _greedy_gains(problem)
    cand = fixed.candidates
    radii = np.asarray(problem.radii)
    sep = problem.separation_matrix()
    cov = problem.coverage
    placed: list[np.ndarray] = []
    far = np.array([-1e3 * side, -1e3 * side])  # a parked sensor covers (almost) nothing
    for m in range(problem.n_sensors):
        k_m = min(problem.k, m + 1)
        pos = np.array([*placed, far])
        base = track_coverage(pos, radii[: m + 1], side, k_m, coverage=cov)
        ok = np.ones(len(cand), dtype=bool)
        if sep is not None:
            for j, q in enumerate(placed):
                ok &= np.linalg.norm(cand - q, axis=1) >= sep[m, j]
        if not ok.any():
            ok[:] = True
        c = cand[ok]
        if fixed.ok:  # the gain over the placed sensors alone (not the parked one)
            raw = fixed.gains(pos[:m], radii[:m], k_m, float(radii[m]))[ok]
            base = track_coverage(pos[:m], radii[:m], side, k_m, coverage=cov) if m else 0.0
        else:
            raw = coverage_gain(pos, radii[: m + 1], side, k_m, m, c, coverage=cov)
        gains = np.round(raw + base, 12)
        # ties (e.g. no single sensor can add a k-fold detection yet) are
        # broken by the gain in single coverage, then by the distance to the
        # sensors already placed, so sensors do not pile up (computed for
        # the tied candidates only)
        tied = np.flatnonzero(gains == gains.max())
        best = tied[-1]
        if len(tied) > 1:
            ct = c[tied]
            if fixed.ok:
                single = fixed.gains(pos[:m], radii[:m], 1, float(radii[m]))[ok][tied]
            else:
                single = coverage_gain(pos, radii[: m + 1], side, 1, m, ct, coverage=cov)
            spread = (
                np.min(np.linalg.norm(ct[:, None, :] - np.array(placed)[None], axis=2), axis=1)
                if placed
                else np.zeros(len(ct))
            )
            best = tied[np.lexsort((spread, np.round(single, 12)))[-1]]
        placed.append(c[int(best)])
        if progress is not None:
            progress(m + 1, problem.n_sensors)
    return Layout(np.array(placed))


def _differential_evolution(
    problem: PlacementProblem,
    *,
    initial: np.ndarray | None,
    options: dict[str, Any],
    rng: np.random.Generator,
    progress: Progress | None = None,
) -> Layout:
    """scipy's differential evolution on the exact objective (box, and the
    separation and obstacle constraints as one nonlinear constraint);
    ``progress(generation, maxiter)`` after each generation."""
    n, side = problem.n_sensors, problem.side
    bounds = [(0.0, side)] * (2 * n)
    constraints = []
    if problem.separation_matrix() is not None or problem.workspace.obstacles:

        def cons(x):
            return -max(feasibility(problem, x.reshape(-1, 2)), 0.0)

        constraints.append(optimize.NonlinearConstraint(cons, 0.0, np.inf))
    kw = dict(maxiter=200, popsize=15, tol=1e-8, polish=False, seed=rng)
    kw.update(options)
    budget.check_differential_evolution(n, round(4 * side / problem.boundary_step), kw)
    if progress is not None:
        user, generation = kw.get("callback"), [0]

        def callback(intermediate_result):
            generation[0] += 1
            progress(generation[0], int(kw["maxiter"]))
            return bool(user(intermediate_result)) if user is not None else False

        kw["callback"] = callback
    if initial is not None and "init" not in kw:
        pop = np.vstack([initial.ravel(), rng.uniform(0, side, (kw["popsize"] * 2 * n - 1, 2 * n))])
        kw["init"] = pop
    res = optimize.differential_evolution(
        lambda x: -problem.objective(x.reshape(-1, 2)),
        bounds,
        constraints=constraints,
        **kw,
    )
    return Layout(
        res.x.reshape(-1, 2),
        iterations=int(res.nit),
        message=f"differential_evolution: {res.message}",
        status=from_scipy(res),
    )


#: The baselines, one function per method (the NLP methods are in
#: :mod:`mpsensor.placement.nlp`).
BASELINES: dict[PlacementMethod, Baseline] = {
    PlacementMethod.BOUNDARY: _boundary,
    PlacementMethod.LATTICE: _lattice,
    PlacementMethod.LLOYD: _lloyd,
    PlacementMethod.GREEDY: _greedy,
    PlacementMethod.DIFFERENTIAL_EVOLUTION: _differential_evolution,
}
