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

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import optimize
from scipy.spatial import cKDTree

from mpsensor.bounds import boundary_configuration, total_coverage_count
from mpsensor.coverage import coverage_gain, track_coverage
from mpsensor.geometry import halfplanes
from mpsensor.placement.problem import PlacementProblem, feasibility
from mpsensor.scenario import PlacementMethod
from mpsensor.status import Status, from_scipy

__all__ = ["BASELINES", "Layout", "free_grid", "perimeter_layout"]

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


def _greedy(problem: PlacementProblem, **_: Any) -> Layout:
    """Sensor by sensor: each new sensor where it adds the most P_S^min(k, m)."""
    side = problem.side
    cand = free_grid(problem, GREEDY_GRID)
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
        c = cand[ok] if ok.any() else cand
        gains = coverage_gain(pos, radii[: m + 1], side, k_m, m, c, coverage=cov) + base
        # ties (e.g. no single sensor can add a k-fold detection yet) are
        # broken by the gain in single coverage, then by the distance to the
        # sensors already placed, so sensors do not pile up
        single = coverage_gain(pos, radii[: m + 1], side, 1, m, c, coverage=cov)
        spread = (
            np.min(np.linalg.norm(c[:, None, :] - np.array(placed)[None], axis=2), axis=1)
            if placed
            else np.zeros(len(c))
        )
        best = np.lexsort((spread, np.round(single, 12), np.round(gains, 12)))[-1]
        placed.append(c[int(best)])
    return Layout(np.array(placed))


def _differential_evolution(
    problem: PlacementProblem,
    *,
    initial: np.ndarray | None,
    options: dict[str, Any],
    rng: np.random.Generator,
) -> Layout:
    """scipy's differential evolution on the exact objective (box, and the
    separation and obstacle constraints as one nonlinear constraint)."""
    n, side = problem.n_sensors, problem.side
    bounds = [(0.0, side)] * (2 * n)
    constraints = []
    if problem.separation_matrix() is not None or problem.workspace.obstacles:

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
