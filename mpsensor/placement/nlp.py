r"""The smoothed placement NLP: surrogate, CasADi NLP, continuation, multistart (layer 3).

:math:`P_S^k` is piecewise smooth with kinks and jumps, so the NLP maximizes
a **smoothed surrogate**, and every result is **re-scored exactly** with
:func:`mpsensor.coverage.track_coverage` at the problem's boundary step.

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
    ``min_separation`` (a distance, or ``"disjoint"`` for :math:`r_i + r_j`)
    as :math:`\lVert p_i - p_j\rVert^2 \ge s_{ij}^2`; with obstacles, each
    platform (at its fixed heading) outside every C-obstacle (App. D,
    :func:`mpsensor.geometry.c_obstacle`), written as a log-sum-exp smooth
    max over the C-obstacle's edge half-planes that is conservative by at most
    ``1e-3 L``.  Every returned placement is checked exactly against these
    constraints (:func:`mpsensor.placement.problem.feasibility`); a violated
    one gives status ``INFEASIBLE``.

Multistart
    The starts are ``initial`` if given, then the App. B/C boundary layout,
    then uniform random placements.  On each start the best feasible point
    seen (the start and every stage), by the exact objective, is kept: a warm
    start never comes back worse.  A feasible start with :math:`P_S^k = 1`
    (the global maximum) ends the search at once.

The CasADi function of the surrogate and the solver are built once per
problem and solver settings (:func:`mpsensor._casadi.build_once`) and reused
across starts and continuation stages.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpsensor._casadi import build_once, in_jit_dir, jit_options
from mpsensor._validation import check_instance, check_int, check_points, check_positive, fail
from mpsensor.coverage import boundary_intercepts
from mpsensor.geometry import halfplanes, ray_exit
from mpsensor.placement.baselines import BASELINES, free_grid
from mpsensor.placement.problem import PlacementProblem, PlacementResult, Progress, feasibility
from mpsensor.placement.refine import refine_exact
from mpsensor.scenario import PlacementMethod
from mpsensor.status import SolverStats, Status, from_nlpsol

__all__ = [
    "CONSTRUCTIVE_STARTS",
    "NLP_METHODS",
    "SMOOTHING_SCHEDULE",
    "check_schedule",
    "check_surrogate",
    "objective_scale",
    "smoothed_coverage",
    "solve_nlp",
]

#: Continuation schedule of the smoothing parameter (coarse to sharp).
SMOOTHING_SCHEDULE = (1.0, 0.35, 0.12)

#: The methods solved as the smoothed NLP (CasADi ``nlpsol`` plugins).
NLP_METHODS: tuple[PlacementMethod, ...] = (PlacementMethod.IPOPT, PlacementMethod.SQP)

#: The constructive baselines that are starts of the NLP (``constructive=True``),
#: in this order (cheapest first).
CONSTRUCTIVE_STARTS: tuple[PlacementMethod, ...] = (
    PlacementMethod.BOUNDARY,
    PlacementMethod.LATTICE,
    PlacementMethod.LLOYD,
    PlacementMethod.GREEDY,
)

#: Random starts (best first, after their coarse stages) that also get the
#: sharpest stage.
EXPLOIT_STARTS = 3

#: Best distinct outcomes of the multistart refined on the exact objective.
REFINE_STARTS = 2

#: Iterations of one continuation stage, at most (solver option ``max_iter``).
STAGE_ITERATIONS = 80

#: Built NLPs kept (:func:`mpsensor._casadi.build_once`).
_NLP_CACHE_SIZE = 8


# ---------------------------------------------------------------- surrogate


def _sample_tracks(
    problem: PlacementProblem, n_headings: int, max_tracks: int
) -> tuple[np.ndarray, int]:
    """Sample tracks (T, 5): bx, by, ux, uy, chord length; and the stride of
    the entry points."""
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
    u = np.column_stack([ux, uy])
    chord = ray_exit(b, np.where(np.abs(u) > 1e-15, u, 0.0), side)  # a tiny component: parallel
    if problem.geometry == "ray":
        chord = np.full_like(chord, 1e3 * side)  # inactive factor
    return np.column_stack([b, ux, uy, chord]), stride


def _sigmoid(z):
    import casadi as ca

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
        # serial: on a shared 2-core machine two threads were 2.3x slower (measured)
        mapped = track.map(self.n_tracks, "serial")
        X = ca.MX.sym("X", 2 * n)
        P = ca.MX.sym("P", 2)
        value = ca.sum2(mapped(X, ca.DM(self.tracks.T), P[0], P[1])) / self.n_tracks
        self.x, self.p, self.value = X, P, value
        self.function = ca.Function("surrogate", [X, P], [value])
        self.r_mean = float(radii.mean())

    def params(self, smoothing: float) -> list[float]:
        """The parameters ``(epsilon, tau)`` of a smoothing ``s``."""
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
    check_instance("problem", problem, PlacementProblem)
    check_positive("smoothing", smoothing)
    n_headings, max_tracks = check_surrogate(problem, n_headings, max_tracks)
    positions = check_points("positions", positions, n=problem.n_sensors)
    return _Surrogate(problem, n_headings, max_tracks)(positions, smoothing)


#: Largest number of sample tracks of the surrogate (memory and time).
MAX_TRACKS = 200_000
#: Largest number of headings per entry point.
MAX_HEADINGS = 4096
#: Largest number of continuation stages.
MAX_STAGES = 20


def check_surrogate(problem: PlacementProblem, n_headings: Any, max_tracks: Any) -> tuple[int, int]:
    """Check the sample-track settings: integers >= 1, at most
    :data:`MAX_HEADINGS` headings and :data:`MAX_TRACKS` tracks in all."""
    n_headings = check_int("n_headings", n_headings, minimum=1, maximum=MAX_HEADINGS)
    max_tracks = check_int("max_tracks", max_tracks, minimum=1)
    n_b = 4 * round(problem.side / problem.boundary_step)
    stride = max(1, math.ceil(n_b * n_headings / max_tracks))
    if math.ceil(n_b / stride) * n_headings > MAX_TRACKS:
        fail(
            "max_tracks",
            f"gives more than {MAX_TRACKS:,} sample tracks ({n_b} entry points x "
            f"{n_headings} headings): lower it or n_headings",
            max_tracks,
        )
    return n_headings, max_tracks


def check_schedule(smoothing: Any) -> tuple[float, ...]:
    """Check a continuation schedule: 1 to :data:`MAX_STAGES` finite numbers
    > 0, strictly decreasing (coarse to sharp)."""
    if isinstance(smoothing, (str, bytes)) or not isinstance(smoothing, Sequence):
        fail("smoothing", "must be a sequence of numbers > 0, coarse to sharp", smoothing)
    if not 1 <= len(smoothing) <= MAX_STAGES:
        fail("smoothing", f"must have 1 to {MAX_STAGES} stages", smoothing)
    out = tuple(check_positive(f"smoothing[{i}]", s) for i, s in enumerate(smoothing))
    if any(b >= a for a, b in zip(out, out[1:], strict=False)):
        fail("smoothing", "must be strictly decreasing (coarse to sharp)", smoothing)
    return out


# ---------------------------------------------------------------- NLP


@dataclass(frozen=True)
class _Stage:
    """One solver call of the continuation: its point and verdict."""

    x: np.ndarray  # (2N,)
    status: Status
    text: str
    iterations: int = 0


def objective_scale(problem: PlacementProblem) -> float:
    """Factor of the NLP objective, ``N * mean(r)`` (metres).

    Moving one of N sensors by its radius changes :math:`P_S^k` by about
    ``1/N``, so the gradient is about ``1 / (N r)`` per metre: for N = 50,
    r = 5 m about 1e-3.  Unscaled, IPOPT's (absolute) acceptable-tolerance
    test then passes after a few iterations at points where its barrier
    has only pulled the sensors inwards (measured: P_S^2 = 0.21 from a
    random start with P_S^2 = 0.72).  Scaled, the gradient is O(1).
    """
    return problem.n_sensors * float(np.mean(problem.radii))


class _NLP:
    """The CasADi NLP of one problem: surrogate, constraints, one solver."""

    def __init__(
        self,
        problem: PlacementProblem,
        method: PlacementMethod,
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
        nlp = {"x": X, "p": P, "f": -objective_scale(problem) * self.surrogate.value}
        if g:
            nlp["g"] = ca.vertcat(*g)
        self.lbg = np.array(lbg)
        self.ubg = np.full(len(lbg), np.inf)
        lo, hi = problem.position_bounds()
        self.lbx = lo.ravel()
        self.ubx = hi.ravel()
        self.method = method
        jit = jit_options()
        if method is PlacementMethod.IPOPT:
            opts = {
                "ipopt.print_level": 0,
                "print_time": False,
                "ipopt.sb": "yes",
                "ipopt.hessian_approximation": "limited-memory",
                "ipopt.max_iter": STAGE_ITERATIONS,
                "ipopt.tol": 1e-5,
                "ipopt.acceptable_tol": 1e-3,
            }
            opts.update(jit)
            own = ("ipopt.", "print", "jit", "compiler")  # nlpsol's own options
            opts.update(
                {f"ipopt.{k}" if not k.startswith(own) else k: v for k, v in options.items()}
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
                "max_iter": STAGE_ITERATIONS,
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

    def solve(self, x0: np.ndarray, smoothing: float) -> _Stage:
        """One solve from ``x0`` (2N,) at smoothing ``s``."""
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
            return _Stage(x0, Status.SOLVER_ERROR, f"{self.method}: {exc}")
        stats = self.solver.stats()
        x = np.asarray(sol["x"]).ravel()
        if not np.all(np.isfinite(x)):
            return _Stage(x0, Status.SOLVER_ERROR, f"{self.method}: non-finite iterate")
        return _Stage(
            x,
            from_nlpsol(self.method.value, stats),
            str(stats.get("return_status", "")),
            int(stats.get("iter_count", 0) or 0),
        )


def _get_nlp(
    problem: PlacementProblem,
    method: PlacementMethod,
    options: dict[str, Any],
    n_headings: int,
    max_tracks: int,
) -> _NLP:
    """Build once per problem (shape, data and solver settings), reuse after."""
    key = (problem, method, repr(sorted(options.items())), n_headings, max_tracks)
    try:
        return build_once(
            "placement_nlp",
            key,
            lambda: _NLP(problem, method, options, n_headings, max_tracks),
            max_size=_NLP_CACHE_SIZE,
        )
    except RuntimeError as exc:  # CasADi rejects unknown or ill-typed options
        reason = str(exc)
    fail("options", f"not accepted by {method}: {reason}", options)


# ---------------------------------------------------------------- multistart


@dataclass(frozen=True)
class _Start:
    """A start of the multistart: where it comes from and where it enters the schedule."""

    label: str  # "initial", a baseline's name, "random 3"
    positions: np.ndarray  # (N, 2)
    warm: bool  # a given or constructive start: enters at the sharpest stage


@dataclass(frozen=True)
class _StartOutcome:
    """The point kept on one start, its verdict and the work done."""

    label: str
    key: tuple[bool, float]  # (feasible, objective if feasible else -violation): max is best
    positions: np.ndarray  # (N, 2)
    status: Status
    text: str
    violation: float
    start_value: float  # exact objective of the start (NaN if infeasible)
    iterations: int = 0
    global_max: bool = False  # the start itself is feasible with P_S^k = 1

    @property
    def objective(self) -> float:
        """Exact objective of the point kept (NaN if infeasible)."""
        return self.key[1] if self.key[0] else float("nan")


def _random_start(
    problem: PlacementProblem, rng: np.random.Generator, band: bool = False
) -> np.ndarray:
    """A random placement (N, 2) on a jittered grid of obstacle-free points:
    uniform in S, or (``band``) each sensor within its radius of the
    perimeter, where the entry points of every track lie (measured on five
    suite problems: the refined median is 1-9 % higher from such starts)."""
    free = free_grid(problem, 60)
    side = problem.side
    jitter = rng.uniform(-0.5, 0.5, (problem.n_sensors, 2)) * side / 60
    if band:
        depth = np.minimum(
            np.minimum(free[:, 0], side - free[:, 0]), np.minimum(free[:, 1], side - free[:, 1])
        )
        pts = np.empty((problem.n_sensors, 2))
        for i, r in enumerate(problem.radii):
            pool = free[depth <= r] if np.any(depth <= r) else free
            pts[i] = pool[rng.integers(len(pool))]
    else:
        pts = free[rng.choice(len(free), problem.n_sensors, replace=len(free) < problem.n_sensors)]
    lo, hi = problem.position_bounds()
    return np.clip(pts + jitter, lo, hi)


def _starts(
    problem: PlacementProblem,
    initial: np.ndarray | None,
    n_starts: int,
    constructive: bool,
    rng: np.random.Generator,
) -> Iterator[_Start]:
    """``initial`` (if given), the constructive baselines (if asked, cheapest
    first, built one by one so that a start at the global maximum spares
    the others), then ``n_starts`` random placements (seeded by ``rng``).

    Lloyd's start draws from a copy of ``rng`` taken before anything else
    uses it, so it is the placement ``solve_placement(problem,
    method="lloyd", rng=rng)`` returns.
    """
    lloyd_rng = copy.deepcopy(rng)
    if initial is not None:
        yield _Start("initial", np.asarray(initial, float), True)
    if constructive:
        for m in CONSTRUCTIVE_STARTS:
            r = lloyd_rng if m is PlacementMethod.LLOYD else rng
            layout = BASELINES[m](problem, initial=None, options={}, rng=r)
            yield _Start(str(m), np.asarray(layout.positions, float), True)
    for i in range(n_starts):  # two near the perimeter, then one uniform, ...
        band = i % 3 != 2
        yield _Start(f"random {i + 1}", _random_start(problem, rng, band), False)


def _score(problem: PlacementProblem, positions: np.ndarray) -> tuple[tuple[bool, float], float]:
    """``(key, violation)`` of a placement, by the exact objective."""
    viol = feasibility(problem, positions)
    if viol <= 0:
        return (True, problem.objective(positions)), viol
    return (False, -viol), viol


def _solve_start(
    problem: PlacementProblem,
    start: _Start,
    schedule: tuple[float, ...],
    get_nlp: Callable[[], _NLP],
) -> _StartOutcome:
    """Continuation from one start.

    A warm start enters at the sharpest stage only (a coarse surrogate
    flattens a good placement: measured on N = 50, P_S^2 1.0 -> 0.44 at
    s = 1).  Every stage starts from the best point so far and is kept
    only if it raises the exact objective (feasible points before
    infeasible ones).  None is run if the start is already at the global
    maximum (feasible with P_S^k = 1).
    """
    lo, hi = problem.position_bounds()
    key, viol = _score(problem, start.positions)
    start_value = key[1] if key[0] else float("nan")
    if key[0] and key[1] >= 1.0:
        text = "the start already has P_S^k = 1 (global maximum)"
        return _StartOutcome(
            start.label, key, start.positions, Status.OPTIMAL, text, viol, start_value, 0, True
        )
    best_x, best_key, best_viol = start.positions, key, viol
    status: Status | None = None
    texts: list[str] = []
    last: _Stage | None = None
    iterations = 0
    x = np.clip(start.positions, lo, hi).ravel()
    for s in schedule[-1:] if start.warm else schedule:
        stage = get_nlp().solve(x, s)
        iterations += stage.iterations
        last = stage
        if stage.status is Status.SOLVER_ERROR:
            texts.append(f"s = {s:g}: {stage.text or 'solver failed'}")
            continue
        pos = stage.x.reshape(-1, 2)
        key, viol = _score(problem, pos)
        if key > best_key:
            best_x, best_key, best_viol = pos, key, viol
            status, text = stage.status, stage.text
            x = stage.x
        else:
            texts.append(f"s = {s:g} not kept ({stage.text}; exact objective not raised)")
    if status is None:  # no stage was kept: report the solver's last verdict
        status = Status.SOLVER_ERROR if last is None else last.status
        text = "kept the start (no stage raised the exact objective)"
    if texts:
        text = f"{text}; " + "; ".join(texts)
    if best_viol > 0:
        status = Status.INFEASIBLE
    return _StartOutcome(
        start.label, best_key, best_x, status, text, best_viol, start_value, iterations
    )


def solve_nlp(
    problem: PlacementProblem,
    method: PlacementMethod,
    *,
    initial: np.ndarray | None,
    n_starts: int,
    constructive: bool,
    options: dict[str, Any],
    rng: np.random.Generator,
    n_headings: int,
    max_tracks: int,
    smoothing: Sequence[float],
    progress: Progress | None = None,
) -> PlacementResult:
    """The smoothed NLP with continuation, multistart and the exact refinement
    (arguments checked by :func:`mpsensor.placement.solve_placement`, which
    documents them)."""
    t0 = time.perf_counter()
    schedule = tuple(smoothing)
    nlp: _NLP | None = None  # built on first use (a start at the global maximum needs none)

    def get_nlp() -> _NLP:
        nonlocal nlp
        if nlp is None:
            nlp = _get_nlp(problem, method, options, n_headings, max_tracks)
        return nlp

    total = (initial is not None) + len(CONSTRUCTIVE_STARTS) * constructive + n_starts + 1
    # Explore: a warm start's sharp stage, a random start's coarse stages.
    outcomes: list[_StartOutcome] = []
    iterations = 0
    t_starts = 0.0  # time building the constructive starts
    starts = _starts(problem, initial, n_starts, constructive, rng)
    for done in range(1, total):
        t = time.perf_counter()
        start = next(starts)
        t_starts += time.perf_counter() - t
        stages = schedule[-1:] if start.warm else schedule[:-1] or schedule
        out = _solve_start(problem, start, stages, get_nlp)
        iterations += out.iterations
        outcomes.append(out)
        if progress is not None:
            progress(done, total)
        if out.global_max:  # nothing to improve, and no later start can do better
            break
    # Exploit: the sharp stage for the best random starts, then the refinement.
    outcomes.sort(key=lambda o: o.key, reverse=True)
    if not outcomes[0].global_max and len(schedule) > 1:
        for i, out in enumerate(outcomes[:EXPLOIT_STARTS]):
            if not out.label.startswith("random"):
                continue
            more = _solve_start(problem, _Start(out.label, out.positions, True), schedule, get_nlp)
            iterations += more.iterations
            if more.key > out.key:
                text = f"{out.text}; then s = {schedule[-1]:g}: {more.text}"
                outcomes[i] = dataclasses.replace(
                    more, start_value=out.start_value, text=text, iterations=out.iterations
                )
    t_nlp = time.perf_counter()
    outcomes.sort(key=lambda o: o.key, reverse=True)
    best = outcomes[0]
    positions, violation = best.positions, best.violation
    status, text = best.status, best.text
    certified = best.global_max
    refined = None
    if best.violation <= 0 and not best.global_max:
        # refine the best few distinct outcomes; keep the best refined one
        chosen: list[_StartOutcome] = []
        for out in outcomes:
            if out.violation <= 0 and all(out.key[1] != c.key[1] for c in chosen):
                chosen.append(out)
            if len(chosen) == REFINE_STARTS:
                break
        pairs = [(o, refine_exact(problem, o.positions)) for o in chosen]
        best, refined = max(pairs, key=lambda p: p[1].objective)
        status, text = best.status, best.text
        positions, certified = refined.positions, refined.certified
        violation = feasibility(problem, positions)
        text += (
            f"; refined on the exact objective: {refined.initial_objective:.6f} -> "
            f"{refined.objective:.6f} ({refined.gradient_steps} gradient steps, "
            f"{refined.pattern_moves} pattern moves, {refined.global_moves} relocations/swaps)"
        )
        if certified:
            text += ", a certified local maximum"
        else:
            text += ", stopped by its limits before certifying a local maximum"
            if status is Status.OPTIMAL:
                status = Status.OPTIMAL_INACCURATE
    if progress is not None:
        progress(total, total)
    message = f"{method}: start {best.label}: {text}"
    if violation > 0:
        message += f"; no feasible placement found (violation {violation:.3g} m)"
        status = Status.INFEASIBLE
    failed = [o.label for o in outcomes if o.status is Status.SOLVER_ERROR]
    if failed:
        message += f"; {method} failed on {len(failed)} of {len(outcomes)} starts"
    return PlacementResult(
        positions=positions,
        objective=problem.objective(positions),
        surrogate_objective=float("nan") if nlp is None else nlp.surrogate(positions, schedule[-1]),
        method=method,
        max_violation=max(violation, 0.0),
        status=status,
        message=message,
        stats=SolverStats(
            str(method),
            iterations,
            time.perf_counter() - t0,
            {
                "starts": len(outcomes),
                "start_labels": [o.label for o in outcomes],
                "start_objectives": [o.start_value for o in outcomes],
                "objectives": [o.objective for o in outcomes],
                "best_start": best.label,
                "refined_from": None if refined is None else refined.initial_objective,
                "certified": bool(certified),
                "n_tracks": 0 if nlp is None else nlp.surrogate.n_tracks,
                "time_starts_s": t_starts,
                "time_nlp_s": t_nlp - t0 - t_starts,
                "time_refine_s": time.perf_counter() - t_nlp,
            },
        ),
    )
