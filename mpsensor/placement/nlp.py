r"""The smoothed placement NLP: surrogate, constraints, one CasADi solver (layer 3).

:math:`P_S^k` is piecewise smooth with kinks and jumps, so the NLP maximizes
a **smoothed surrogate**; the multistart driver
(:mod:`mpsensor.placement.multistart`) scores every point it keeps with the
exact objective and refines the best ones on it.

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
    ``stride`` is 1.  The continuation schedule is :data:`SMOOTHING_SCHEDULE`
    (``s = 1, 0.35``).  A sharper stage (``s = 0.12``, the earlier default)
    is not in it: measured on three suite problems it ran into its
    iteration limit with 250-300 function evaluations and changed the exact
    objective by -0.008 to +0.002; the exact refinement does that job.

Objective scale
    The NLP minimizes ``-objective_scale(problem) * surrogate`` (``N`` times
    the mean radius): unscaled, the gradient is about ``1 / (N r)`` per
    metre and IPOPT's acceptable-tolerance test stopped it at points where
    its barrier had only pulled the sensors inwards (measured on N = 50,
    r = 5, L = 100: P_S^2 0.72 -> 0.21 in 20 iterations).

Constraints
    The box :math:`0 \le x_i, y_i \le L`, shrunk by the sensor's platform
    so that the platform lies in S (the configuration space; simple bounds);
    ``min_separation`` (a distance, or ``"disjoint"`` for :math:`r_i + r_j`)
    as :math:`\lVert p_i - p_j\rVert^2 \ge s_{ij}^2`; with obstacles, each
    platform (at its fixed heading) outside every C-obstacle (App. D,
    :func:`mpsensor.geometry.c_obstacle`), written as a log-sum-exp smooth
    max over the C-obstacle's edge half-planes that is conservative by at most
    ``1e-3 L``.  Every returned placement is checked exactly against these
    constraints (:func:`mpsensor.placement.problem.feasibility`).

The CasADi function of the surrogate and the solver are built once per
problem and solver settings (:func:`mpsensor._casadi.build_once`) and reused
across starts and continuation stages.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpsensor import _casadi, _interrupt
from mpsensor._casadi import build_once, in_jit_dir, jit_options
from mpsensor._validation import check_instance, check_int, check_points, check_positive, fail
from mpsensor.coverage import boundary_intercepts
from mpsensor.geometry import halfplanes, ray_exit
from mpsensor.placement.pairs import PairSurrogate, surrogate_callback
from mpsensor.placement.problem import PlacementProblem
from mpsensor.scenario import PlacementMethod
from mpsensor.status import Status, from_nlpsol

__all__ = [
    "NLP_METHODS",
    "NLPSettings",
    "SMOOTHING_SCHEDULE",
    "check_schedule",
    "check_surrogate",
    "objective_scale",
    "smoothed_coverage",
]

#: Continuation schedule of the smoothing parameter (coarse to sharp).
SMOOTHING_SCHEDULE = (1.0, 0.35)

#: The methods solved as the smoothed NLP (CasADi ``nlpsol`` plugins).
NLP_METHODS: tuple[PlacementMethod, ...] = (PlacementMethod.IPOPT, PlacementMethod.SQP)

#: Iterations of one continuation stage, at most (solver option ``max_iter``).
STAGE_ITERATIONS = 60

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


@dataclass(frozen=True)
class NLPSettings:
    """Settings of the NLP methods (``"ipopt"``, ``"sqp"``) of
    :func:`~mpsensor.placement.solve_placement`; the defaults rarely need changing.

    Attributes
    ----------
    constructive : bool
        Also start the NLP from the constructive baselines (lloyd, boundary,
        lattice, greedy), so that its answer is never below theirs.
        ``False``: random starts (and ``initial``) only.
    n_headings, max_tracks : int
        Sample tracks of the surrogate (:func:`smoothed_coverage`), >= 1; at
        most :data:`MAX_TRACKS` tracks in all (checked against the problem
        by ``solve_placement``).
    smoothing : tuple of float
        Continuation schedule, 1 to :data:`MAX_STAGES` numbers > 0, strictly
        decreasing (coarse to sharp).
    coarse_tracks : int or None
        Largest number of sample tracks of the coarse stages (every stage
        but the sharpest), >= 1: a lighter surrogate where the smoothing is
        wide.  ``None`` (default): ``max_tracks`` for every stage.
    far_pairs : bool
        ``False`` (default): the solver evaluates the surrogate in numpy and
        skips the sensor-track pairs whose hit is below ``exp(-30)``
        (:mod:`mpsensor.placement.pairs`; the same value and gradient to
        ~1e-15, 1.6-3x less CPU per NLP solve on the suite).  ``True``: every
        pair, the CasADi expression (JIT-compiled where the JIT works), the
        solver before issue 23's pair skipping.
    parallel : bool
        ``True`` (default): a second core runs every second random start,
        warm start and exact gain in a forked helper process
        (:mod:`mpsensor.placement.parallel`; Linux, main process, 2 or more
        cores, no other threads); the placement is bit-identical to
        ``False``, the serial solve.

    Examples
    --------
    >>> NLPSettings(smoothing=(1.0,)).smoothing
    (1.0,)
    >>> NLPSettings(n_headings=0)
    Traceback (most recent call last):
    ...
    mpsensor.errors.InvalidArgumentError: n_headings: must be >= 1, got 0
    """

    constructive: bool = True
    n_headings: int = 24
    max_tracks: int = 2000
    smoothing: tuple[float, ...] = SMOOTHING_SCHEDULE
    coarse_tracks: int | None = None
    far_pairs: bool = False
    parallel: bool = True

    def __post_init__(self) -> None:
        for name in ("constructive", "far_pairs", "parallel"):
            value = getattr(self, name)
            if not isinstance(value, (bool, np.bool_)):
                fail(name, "must be True or False", value)
            object.__setattr__(self, name, bool(value))
        n_headings = check_int("n_headings", self.n_headings, minimum=1, maximum=MAX_HEADINGS)
        object.__setattr__(self, "n_headings", n_headings)
        object.__setattr__(self, "max_tracks", check_int("max_tracks", self.max_tracks, minimum=1))
        object.__setattr__(self, "smoothing", check_schedule(self.smoothing))
        if self.coarse_tracks is not None:
            light = check_int("coarse_tracks", self.coarse_tracks, minimum=1)
            object.__setattr__(self, "coarse_tracks", light)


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
        pairs: bool = False,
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
        nlp = {"x": X, "p": P, "f": self._objective(problem, pairs)}
        if g:
            nlp["g"] = ca.vertcat(*g)
        self.lbg = np.array(lbg)
        self.ubg = np.full(len(lbg), np.inf)
        lo, hi = problem.position_bounds()
        self.lbx = lo.ravel()
        self.ubx = hi.ravel()
        self.method = method
        jit = {} if pairs else jit_options()  # (a callback cannot be compiled)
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
            opts.update({k if _nlpsol_own(k) else f"ipopt.{k}": v for k, v in options.items()})
            self.solver = _nlpsol(nlp, "ipopt", opts)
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
            self.solver = _nlpsol(nlp, "sqpmethod", opts)

    def _objective(self, problem: PlacementProblem, pairs: bool) -> Any:
        """The NLP's objective ``-objective_scale * surrogate`` (MX of ``x, p``):
        with ``pairs`` a callback of :class:`mpsensor.placement.pairs.PairSurrogate`
        (far pairs skipped, kept alive on ``self``), else the CasADi expression."""
        self.pairs = None
        if not pairs:
            return -objective_scale(problem) * self.surrogate.value
        chord = problem.geometry == "chord"
        self.pairs = PairSurrogate(self.surrogate.tracks, problem.radii, problem.k, chord)
        self._f = surrogate_callback(self.pairs, objective_scale(problem))
        return self._f(self.surrogate.x, self.surrogate.p)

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


#: CasADi's own (``nlpsol``-level) options among the names that start with
#: ``print``; IPOPT's (``print_level``, ``print_timing_statistics``, ...) are
#: the others.
_CASADI_PRINT_OPTIONS = frozenset({"print_time", "print_in", "print_out", "print_canonical"})


def _nlpsol_own(key: str) -> bool:
    """Whether a user option of the IPOPT method is CasADi's (passed as is:
    ``ipopt.``-prefixed names, the JIT's, ``print_time`` and its kin, and the
    ``nlpsol`` options of the plugin) rather than IPOPT's (given the
    ``ipopt.`` prefix)."""
    import casadi as ca

    return (
        key.startswith(("ipopt.", "jit", "compiler"))
        or key in _CASADI_PRINT_OPTIONS
        or key in ca.nlpsol_options("ipopt")
    )


def _nlpsol(nlp: dict[str, Any], plugin: str, opts: dict[str, Any]) -> Any:
    """``casadi.nlpsol`` of the placement NLP; when the JIT's C compile fails
    (CasADi runs the compiler through ``system()``, so a Ctrl-C kills the
    compiler, not this process): ``KeyboardInterrupt`` under the command line's
    :func:`mpsensor._interrupt.catching` when the compiler still works (the
    Ctrl-C was meant for the command), else the same solver on CasADi's virtual
    machine, with a warning.  Any other error (an option CasADi rejects)
    propagates."""
    import casadi as ca

    try:
        with in_jit_dir():
            return ca.nlpsol("placement", plugin, nlp, opts)
    except RuntimeError as exc:
        if not opts.get("jit") or "Compilation failed" not in str(exc):
            raise
    # the command line: the compiler died although it works (a probe compiles):
    # the Ctrl-C that killed it was meant for the command
    if _interrupt.active() and _casadi._probe_jit():
        raise KeyboardInterrupt
    warnings.warn(
        f"placement ({plugin}): the JIT's C compile failed (interrupted?); "
        "solving the same NLP on CasADi's virtual machine (slower)",
        RuntimeWarning,
        stacklevel=4,
    )
    vm = {k: v for k, v in opts.items() if k not in ("jit", "compiler", "jit_options")}
    return ca.nlpsol("placement", plugin, nlp, vm)


def _get_nlp(
    problem: PlacementProblem,
    method: PlacementMethod,
    options: dict[str, Any],
    n_headings: int,
    max_tracks: int,
    pairs: bool = True,
) -> _NLP:
    """Build once per problem (shape, data and solver settings), reuse after
    (``pairs``: the numpy surrogate skipping far pairs, else CasADi's)."""
    key = (problem, method, repr(sorted(options.items())), n_headings, max_tracks, pairs)
    try:
        return build_once(
            "placement_nlp",
            key,
            lambda: _NLP(problem, method, options, n_headings, max_tracks, pairs),
            max_size=_NLP_CACHE_SIZE,
        )
    except RuntimeError as exc:  # CasADi rejects unknown or ill-typed options
        # ... or wraps a Ctrl-C that came while it built the NLP (its callbacks'
        # Jacobians run Python): the command's interrupt, not an option's fault
        _interrupt.check()
        reason = str(exc)
    fail("options", f"not accepted by {method}: {reason}", options)
