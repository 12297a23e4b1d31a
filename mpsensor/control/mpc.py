r"""Tracking MPC of the unicycle (2.1), built once and warm-started.

* :class:`UnicycleMPC` is a tracking MPC built once (CasADi ``nlpsol``,
  through :func:`mpsensor._casadi.build_once`) and solved many times with
  warm starts; :class:`MPCWeights` are its cost weights and
  :class:`MPCStep` the outcome of one step.
* :func:`simulate_tracking` runs it in closed loop on the exact model
  (:func:`mpsensor.control.unicycle.unicycle_step`) and returns a
  :class:`TrackingResult`.

Statuses come from :func:`mpsensor.status.from_nlpsol` only; a solution the
solver calls optimal is checked independently (dynamics residual, corridor
excess, bounds) and downgraded to ``SOLVER_ERROR`` above
:data:`FEASIBILITY_TOL`.

Solver choice (measured by ``benchmarks/pursuit_mpc.py``)
    The default ``solver="sqp"`` is CasADi's ``sqpmethod`` (line search) with
    the exact Hessian of the Lagrangian, no convexification, and the sparse
    active-set QP solver ``qrqp``; tolerances 1e-6 (``tol_pr``, ``tol_du``).
    From a warm start it needs one or two SQP iterations per step and is
    several times faster than IPOPT, which stays available as
    ``solver="ipopt"`` (exact Hessian, tolerance 1e-6,
    ``warm_start_init_point`` when multipliers are available): an
    interior-point method needs several iterations even from a good guess.
    A Gauss-Newton Hessian (positive semidefinite by construction) was tried
    and failed to converge from large initial errors; a regularized exact
    Hessian converged only linearly.  Warm starts (shifted primal and
    multipliers) save iterations, but for SQP not time: its per-call
    overhead dominates at one or two iterations.  The NLP is built from
    ``SX`` expressions, so evaluations are cheap in CasADi's virtual machine;
    ``jit=True`` compiles them with the system C compiler, a slow build for
    a small gain at this size, so it is off by default.

This module is longer than ~600 lines because it is one controller: its
records, its NLP (whose stage layout ``_NX``/``_NU``/``_STAGE`` the
controller's warm starts, fallbacks and feasibility checks index) and its
closed loop; splitting them would spread that private layout over modules.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mpsensor._casadi import build_once, check_solver_options, in_jit_dir, jit_options
from mpsensor._validation import check_choice, check_int, check_positive, fail
from mpsensor.control.unicycle import Reference, unicycle_step
from mpsensor.status import SolverResult, SolverStats, Status, from_nlpsol

__all__ = [
    "FEASIBILITY_TOL",
    "SOLVERS",
    "MPCStep",
    "MPCWeights",
    "TrackingResult",
    "UnicycleMPC",
    "simulate_tracking",
]

#: Solvers of :class:`UnicycleMPC`.
SOLVERS = ("sqp", "ipopt")

#: Largest accepted constraint violation of a solution the solver calls
#: optimal (dynamics residual and corridor excess, metres or radians).
FEASIBILITY_TOL = 1e-5

_NX, _NU = 3, 2
_STAGE = _NX + _NU  # decision variables per stage: (v_k, omega_k, x_{k+1}, y_{k+1}, theta_{k+1})


# ---------------------------------------------------------------- helpers


def _step_raw(s: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
    """:func:`unicycle_step` for float arrays of shapes (k, 3) and (k, 2) (or
    (3,) and (2,)) without checks: the MPC's hot path."""
    half = (0.5 * dt) * u[..., 1]
    chord = dt * u[..., 0] * np.sinc(half / np.pi)
    mid = s[..., 2] + half
    out = np.empty(s.shape)
    out[..., 0] = s[..., 0] + chord * np.cos(mid)
    out[..., 1] = s[..., 1] + chord * np.sin(mid)
    out[..., 2] = s[..., 2] + 2.0 * half
    return out


def _unwrap(theta: np.ndarray) -> np.ndarray:
    """``numpy.unwrap`` of a 1-d array (jumps > pi folded), without its overhead."""
    d = np.diff(theta)
    d -= (2.0 * np.pi) * np.round(d / (2.0 * np.pi))
    out = np.empty_like(theta)
    out[0] = theta[0]
    np.cumsum(d, out=out[1:])
    out[1:] += theta[0]
    return out


def _sinc_series(h):
    """sin(h)/h as its Taylor polynomial to h**14 (CasADi expressions or floats).

    The truncation error is below h**16/17! < 4e-12 for |h| <= pi/2, i.e. for
    ``omega_max * dt <= pi``, which the MPC requires; unlike sin(h)/h it is
    smooth and defined at 0, as the NLP needs.
    """
    h2 = h * h
    coeffs = [(-1.0) ** n / math.factorial(2 * n + 1) for n in range(8)]
    out = coeffs[-1]
    for c in reversed(coeffs[:-1]):
        out = out * h2 + c
    return out


def _controls_from_states(states: np.ndarray, dt: float) -> np.ndarray:
    """Controls (n-1, 2) that move the unicycle exactly between consecutive
    states (n, 3) in ``dt``, if it can: omega from the heading change, v from
    the chord (inverse of :func:`unicycle_step`; v >= 0 by construction)."""
    theta = _unwrap(states[:, 2])
    omega = np.diff(theta) / dt
    chord = np.linalg.norm(np.diff(states[:, :2], axis=0), axis=1)
    v = chord / (dt * np.sinc(0.5 * omega * dt / np.pi))
    return np.column_stack([v, omega])


# ---------------------------------------------------------------- MPC records


@dataclass(frozen=True)
class MPCWeights:
    r"""Weights of the tracking cost of :class:`UnicycleMPC`.

    The cost over the horizon is

    .. math::
        \sum_{k=1}^{N} c_k\big(q_p \lVert p_k - p^r_k\rVert^2
            + q_\theta\, 2(1 - \cos(\theta_k - \theta^r_k))\big)
        + \sum_{k=0}^{N-1} \big(r_v (v_k - v^r_k)^2 + r_\omega(\omega_k - \omega^r_k)^2
            + s_v (v_k - v_{k-1})^2 + s_\omega(\omega_k - \omega_{k-1})^2\big)

    with :math:`c_k = 1` and :math:`c_N =` ``terminal``; :math:`u^r_k` are the
    feed-forward controls that move the unicycle exactly along the reference
    window (control effort is measured from them, so that tracking a moving
    reference costs no effort) and :math:`u_{-1}` is the control applied at the
    previous step (smoothness).  The heading term is :math:`\approx e_\theta^2`
    and blind to :math:`2\pi` wraps.

    Attributes
    ----------
    position : float
        :math:`q_p`, 1/m^2.
    heading : float
        :math:`q_\theta`, 1/rad^2.
    v, omega : float
        :math:`r_v` (s^2/m^2) and :math:`r_\omega` (s^2/rad^2), effort.
    dv, domega : float
        :math:`s_v`, :math:`s_\omega`, smoothness (same units).
    terminal : float
        Factor of the state terms at the last predicted step.
    """

    position: float = 20.0
    heading: float = 1.0
    v: float = 0.05
    omega: float = 0.02
    dv: float = 0.5
    domega: float = 0.05
    terminal: float = 5.0

    def __post_init__(self) -> None:
        for name in ("position", "heading", "v", "omega", "dv", "domega", "terminal"):
            check_positive(f"weights.{name}", getattr(self, name), allow_zero=True)


@dataclass(frozen=True)
class MPCStep(SolverResult):
    """Outcome of one :meth:`UnicycleMPC.step` (on the :class:`~mpsensor.status.SolverResult` core).

    Attributes
    ----------
    control : ndarray, shape (2,)
        ``[v, omega]`` to apply now (m/s, rad/s), always within the limits.
    predicted : ndarray, shape (N + 1, 3)
        The plan's predicted states from the current state, metres/radians
        (the solver's, or the fallback plan rolled out exactly).
    solve_time : float
        Wall time of the solver call, seconds (0 when it was skipped).
    consecutive_failures : int
        Failed steps in a row up to and including this one (0 on success).
    iterations : int
        Solver iterations.
    fallback : str
        ``"none"`` (solution used), ``"shifted_plan"`` (next control of the
        last successful plan) or ``"stop"`` (plan exhausted: ``v = omega = 0``).
    planned_controls : ndarray, shape (N, 2)
        The plan's controls; row 0 is ``control`` (a fallback plan is the
        rest of the last successful one, padded with zeros).
    status : Status
        The solver's status; not ``ok`` means a fallback control was used
        (keyword-only, like ``message`` and ``stats``).
    message : str
        Solver's return status text and notes.
    stats : SolverStats
        Solver name, iterations and ``solve_time``.
    """

    control: np.ndarray
    predicted: np.ndarray
    solve_time: float
    consecutive_failures: int
    iterations: int = 0
    fallback: str = "none"
    planned_controls: np.ndarray | None = field(default=None, repr=False)


@dataclass(frozen=True)
class TrackingResult(SolverResult):
    """Outcome of :func:`simulate_tracking` (K closed-loop steps), on the
    :class:`~mpsensor.status.SolverResult` core.

    Attributes
    ----------
    times : ndarray, shape (K + 1,)
        Seconds.
    states : ndarray, shape (K + 1, 3)
        Closed-loop states (exact unicycle), metres/radians.
    controls : ndarray, shape (K, 2)
        Applied controls.
    statuses : tuple of Status, length K
    rms_position_error, max_position_error : float
        Over all K + 1 states, metres.
    failures : int
        Steps whose status was not ``ok``.
    reference_states : ndarray, shape (K + 1, 3)
        The reference at ``times``.
    position_errors : ndarray, shape (K + 1,)
        ``|p(t) - p_ref(t)|``, metres.
    solve_times : ndarray, shape (K,)
        Seconds.
    iterations : ndarray, shape (K,)
    status : Status
        ``OPTIMAL`` when every step was solved, else the status of the first
        step that fell back (keyword-only, like ``message`` and ``stats``).
    message : str
        How many steps fell back.
    stats : SolverStats
        The MPC's solver, total iterations and total solve time.
    """

    times: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    statuses: tuple[Status, ...]
    rms_position_error: float
    max_position_error: float
    failures: int
    reference_states: np.ndarray = field(repr=False)
    position_errors: np.ndarray = field(repr=False)
    solve_times: np.ndarray = field(repr=False)
    iterations: np.ndarray = field(repr=False)

    def rms_after(self, t: float) -> float:
        """RMS position error over the states at times >= ``t``, metres."""
        e = self.position_errors[self.times >= t]
        return float(np.sqrt(np.mean(e**2))) if len(e) else math.nan


# ---------------------------------------------------------------- NLP


class _NLP:
    """The MPC's NLP for one shape (horizon, dt, weights, half-planes, solver).

    Decision variables, stage by stage: ``w = [u_0, x_1, u_1, x_2, ...,
    u_{N-1}, x_N]`` (5 per stage); constraints per stage: the 3 dynamics
    residuals ``x_{k+1} - F(x_k, u_k)`` (= 0) and ``M`` corridor rows
    ``A_k p_{k+1}`` (<= b, given as ``ubg``; +inf for padded rows).
    Parameters: ``x_0`` (3), the reference states 1..N (3N), feed-forward
    controls (2N), the previous control (2) and the corridor normals (2MN).
    Positions are relative to the current position (conditioning).
    """

    def __init__(
        self,
        horizon: int,
        dt: float,
        weights: MPCWeights,
        n_halfplanes: int,
        solver: str,
        options: dict[str, Any],
        jit: bool,
    ) -> None:
        import casadi as ca

        n, m = horizon, n_halfplanes
        self.horizon, self.n_halfplanes, self.solver_name = n, m, solver
        x0 = ca.SX.sym("x0", _NX)
        ref = ca.SX.sym("ref", _NX, n)
        uref = ca.SX.sym("uref", _NU, n)
        uprev = ca.SX.sym("uprev", _NU)
        normals = ca.SX.sym("A", 2 * m, n) if m else ca.SX(0, n)
        w, g, res = [], [], []
        x, u_last = x0, uprev
        for k in range(n):
            u = ca.SX.sym(f"u{k}", _NU)
            xn = ca.SX.sym(f"x{k + 1}", _NX)
            w += [u, xn]
            half = 0.5 * dt * u[1]
            chord = dt * u[0] * _sinc_series(half)
            step = ca.vertcat(
                x[0] + chord * ca.cos(x[2] + half),
                x[1] + chord * ca.sin(x[2] + half),
                x[2] + dt * u[1],
            )
            g.append(xn - step)
            if m:
                a = ca.reshape(normals[:, k], m, 2)
                g.append(ca.mtimes(a, xn[:2]))
            # the cost is a sum of squared residuals; 2 (1 - cos e) is the
            # squared chord between the unit heading vectors
            c = weights.terminal if k == n - 1 else 1.0
            sp, sh = math.sqrt(c * weights.position), math.sqrt(c * weights.heading)
            res += [
                sp * (xn[:2] - ref[:2, k]),
                sh * (ca.cos(xn[2]) - ca.cos(ref[2, k])),
                sh * (ca.sin(xn[2]) - ca.sin(ref[2, k])),
                math.sqrt(weights.v) * (u[0] - uref[0, k]),
                math.sqrt(weights.omega) * (u[1] - uref[1, k]),
                math.sqrt(weights.dv) * (u[0] - u_last[0]),
                math.sqrt(weights.domega) * (u[1] - u_last[1]),
            ]
            x, u_last = xn, u
        p = ca.vertcat(x0, ca.vec(ref), ca.vec(uref), uprev, ca.vec(normals))
        wv = ca.vertcat(*w)
        residual = ca.vertcat(*res)
        nlp = {"x": wv, "p": p, "f": ca.sumsqr(residual), "g": ca.vertcat(*g)}
        self.n_w = n * _STAGE
        self.n_g = n * (_NX + m)
        self.n_p = int(p.shape[0])
        lbg = np.full((n, _NX + m), -np.inf)
        lbg[:, :_NX] = 0.0
        self.lbg = ca.DM(lbg.ravel())
        jit_opts = jit_options() if jit else {}
        with in_jit_dir():
            if solver == "ipopt":
                base = {
                    "print_time": False,
                    "ipopt.print_level": 0,
                    "ipopt.sb": "yes",
                    "ipopt.tol": 1e-6,
                    "ipopt.acceptable_tol": 1e-4,
                    "ipopt.max_iter": 100,
                    "calc_lam_p": False,
                }
                base.update(jit_opts)
                base.update(options)
                self.cold = ca.nlpsol("unicycle_mpc", "ipopt", nlp, base)
                warm = dict(base)
                warm.update(
                    {
                        "ipopt.warm_start_init_point": "yes",
                        "ipopt.mu_init": 1e-4,
                        "ipopt.warm_start_bound_push": 1e-6,
                        "ipopt.warm_start_slack_bound_push": 1e-6,
                        "ipopt.warm_start_mult_bound_push": 1e-6,
                    }
                )
                warm.update(options)
                self.warm = ca.nlpsol("unicycle_mpc_warm", "ipopt", nlp, warm)
            else:
                base = {
                    "print_time": False,
                    "print_header": False,
                    "print_iteration": False,
                    "print_status": False,
                    "error_on_fail": False,
                    "max_iter": 50,
                    "tol_pr": 1e-6,
                    "tol_du": 1e-6,
                    "calc_lam_p": False,
                    "qpsol": "qrqp",
                    "qpsol_options": {
                        "print_iter": False,
                        "print_header": False,
                        "print_info": False,
                        "error_on_fail": False,
                    },
                }
                base.update(jit_opts)
                base.update(options)
                self.cold = ca.nlpsol("unicycle_mpc", "sqpmethod", nlp, base)
                self.warm = self.cold

    def solve(self, w0, p, lbx, ubx, ubg, lam_x0=None, lam_g0=None):
        """One solve; returns (w, lam_x, lam_g, stats).  May raise RuntimeError."""
        args = {"x0": w0, "p": p, "lbx": lbx, "ubx": ubx, "lbg": self.lbg, "ubg": ubg}
        fn = self.cold
        if lam_x0 is not None:
            args["lam_x0"], args["lam_g0"] = lam_x0, lam_g0
            fn = self.warm
        sol = fn.call(args)  # constant inputs are DM already: each conversion costs ~20 us
        stats = fn.stats()
        return (
            np.array(sol["x"].nonzeros()),
            np.array(sol["lam_x"].nonzeros()),
            np.array(sol["lam_g"].nonzeros()),
            stats,
        )


def _get_nlp(horizon, dt, weights, n_halfplanes, solver, options, jit) -> _NLP:
    """Build once per shape and settings (:func:`mpsensor._casadi.build_once`);
    reused by every MPC of that shape."""
    key = (horizon, dt, weights, n_halfplanes, solver, repr(sorted(options.items())), jit)
    return build_once(
        "mpc_nlp", key, lambda: _NLP(horizon, dt, weights, n_halfplanes, solver, options, jit)
    )


# ---------------------------------------------------------------- MPC


CorridorSpec = Any  # (A, b), stacked (A (N, m, 2), b (N, m)), or N pairs; see UnicycleMPC.step


class UnicycleMPC:
    r"""Tracking MPC of the unicycle (2.1), built once and warm-started.

    At every step it solves, over the horizon :math:`N` with step
    :math:`\Delta t`,

    .. math::
        \min_{u_0..u_{N-1},\,x_1..x_N} J \quad\text{s.t.}\quad
        x_{k+1} = F(x_k, u_k),\ 0 \le v_k \le v_{\max},\
        |\omega_k| \le \omega_{\max},\ A_k p_{k+1} \le b_k

    with :math:`x_0` the measured state, :math:`F` the exact discretization
    of :func:`unicycle_step` (its sinc as a degree-14 polynomial, exact to
    4e-12 for :math:`\omega_{\max}\Delta t \le \pi`, which is required), the
    cost :math:`J` of :class:`MPCWeights` and the optional convex corridor
    :math:`A_k p \le b_k` on every predicted position (not on :math:`x_0`,
    which is measured).  Multiple shooting; the NLP is built once per shape
    (and shared between instances of the same shape) and solved with the
    previous solution shifted by one step as the initial guess, primal and
    dual.  The first step, and every step after a failure, starts from the
    reference window instead (see :meth:`step`).

    Parameters
    ----------
    v_max : float
        Speed limit, m/s.
    omega_max : float
        Turn-rate limit, rad/s.
    horizon : int
        Number of steps :math:`N`.
    dt : float
        Step, seconds.
    weights : MPCWeights, dict or None
        Cost weights (a dict overrides the defaults field by field).
    corridor_halfplanes : int, optional
        Largest number of half-planes of one corridor polygon.  The NLP then
        has that many corridor rows per step; polygons with fewer edges are
        padded with inactive rows, so the NLP is built once.  ``None``: no
        corridor constraints (``step(corridor=...)`` is then an error).
    max_iter : int
        Iteration limit of the solver; 0 forces a ``LIMIT_REACHED`` failure
        unless the initial guess is already optimal (for tests).
    solver : {"sqp", "ipopt"}
        ``sqpmethod`` + ``qrqp`` with exact Hessian (default, fastest with
        warm starts) or IPOPT with exact Hessian.
    warm_start : bool
        Initialize each solve from the shifted previous solution (primal and
        multipliers); ``False`` initializes every solve from the reference
        window (for comparisons).
    jit : bool
        Compile the NLP's functions with the system C compiler, if one
        works (slow build, little gain at this size).
    solver_options : dict, optional
        Extra CasADi/solver options (e.g. ``{"qpsol": "osqp"}`` or
        ``{"ipopt.tol": 1e-6}``).

    Attributes
    ----------
    force_failure : int
        Test hook: the next ``force_failure`` calls of :meth:`step` skip the
        solver and report ``SOLVER_ERROR`` (message ``"forced failure"``),
        exercising the fallback; decremented by each such call.
    """

    def __init__(
        self,
        v_max: float,
        omega_max: float,
        horizon: int = 20,
        dt: float = 0.1,
        weights: MPCWeights | dict[str, float] | None = None,
        *,
        corridor_halfplanes: int | None = None,
        max_iter: int = 50,
        solver: str = "sqp",
        warm_start: bool = True,
        jit: bool = False,
        solver_options: dict[str, Any] | None = None,
    ) -> None:
        self.v_max = check_positive("v_max", v_max)
        self.omega_max = check_positive("omega_max", omega_max)
        self.horizon = check_int("horizon", horizon, minimum=1)
        self.dt = check_positive("dt", dt)
        if self.omega_max * self.dt > math.pi:
            fail(
                "omega_max * dt",
                "must be <= pi (at most half a turn per step)",
                self.omega_max * self.dt,
            )
        if weights is None:
            weights = MPCWeights()
        elif isinstance(weights, dict):
            try:
                weights = MPCWeights(**weights)
            except TypeError:
                allowed = ", ".join(f.name for f in dataclasses.fields(MPCWeights))
                fail("weights", f"keys must be among {allowed}", sorted(weights))
        elif not isinstance(weights, MPCWeights):
            fail("weights", "must be MPCWeights, a dict or None", weights)
        self.weights = weights
        if corridor_halfplanes is None:
            self.corridor_halfplanes = 0
        else:
            self.corridor_halfplanes = check_int(
                "corridor_halfplanes", corridor_halfplanes, minimum=1
            )
        self.max_iter = check_int("max_iter", max_iter, minimum=0)
        self.solver = check_choice("solver", solver, SOLVERS)
        self.warm_start = bool(warm_start)
        options = check_solver_options("solver_options", solver_options)
        options["ipopt.max_iter" if self.solver == "ipopt" else "max_iter"] = self.max_iter
        self._nlp = _get_nlp(
            self.horizon,
            self.dt,
            self.weights,
            self.corridor_halfplanes,
            self.solver,
            options,
            bool(jit),
        )
        n = self.horizon
        lbx = np.full((n, _STAGE), -np.inf)
        ubx = np.full((n, _STAGE), np.inf)
        lbx[:, 0], ubx[:, 0] = 0.0, self.v_max
        lbx[:, 1], ubx[:, 1] = -self.omega_max, self.omega_max
        import casadi as ca

        self._lbx, self._ubx = ca.DM(lbx.ravel()), ca.DM(ubx.ravel())
        self._u_lo = np.array([0.0, -self.omega_max])
        self._u_hi = np.array([self.v_max, self.omega_max])
        self.force_failure = 0
        self.reset()

    # ------------------------------------------------------------ state

    def reset(self) -> None:
        """Forget the previous plan, multipliers, control and failure count."""
        self._plan_u: np.ndarray | None = None  # (N, 2) last successful plan
        self._plan_index = 0  # index in _plan_u of the control applied last
        self._guess: tuple[np.ndarray, np.ndarray] | None = None  # (U (N,2), X (N,3)) absolute
        self._duals: tuple[np.ndarray, np.ndarray] | None = None
        self._last_control: np.ndarray | None = None
        self._failures = 0

    @property
    def consecutive_failures(self) -> int:
        """Failed steps in a row so far."""
        return self._failures

    @property
    def last_control(self) -> np.ndarray | None:
        """The control returned by the last step, shape (2,), or ``None``."""
        return None if self._last_control is None else self._last_control.copy()

    # ------------------------------------------------------------ helpers

    def _corridor_arrays(self, corridor: CorridorSpec) -> tuple[np.ndarray, np.ndarray]:
        """Normals (N, M, 2) and offsets (N, M) with padded rows (A = 0, b = inf)."""
        n, m = self.horizon, self.corridor_halfplanes
        normals = np.zeros((n, m, 2))
        offsets = np.full((n, m), np.inf)
        if corridor is None:
            return normals, offsets  # every row inactive
        if m == 0:
            fail(
                "corridor",
                "needs an MPC built with corridor rows (pass corridor_halfplanes=... "
                "to the constructor)",
                "a corridor",
            )
        single = None
        if isinstance(corridor, tuple | list) and len(corridor) == 2:
            try:
                a0 = np.asarray(corridor[0], dtype=float)
                b0 = np.asarray(corridor[1], dtype=float)
            except (TypeError, ValueError):
                a0 = b0 = None
            if a0 is not None and a0.ndim in (2, 3) and a0.shape[-1] == 2:
                single = (a0, b0)
        if single is not None and single[0].ndim == 2:  # one polygon for every step
            a, b = self._polygon("corridor", *single)
            normals[:, : len(a)] = a
            offsets[:, : len(a)] = b
        elif single is not None:  # stacked
            a0, b0 = single
            if a0.shape[0] != n or b0.shape != a0.shape[:2]:
                fail(
                    "corridor",
                    f"stacked half-planes must have shapes ({n}, m, 2) and ({n}, m)",
                    f"shapes {a0.shape} and {b0.shape}",
                )
            self._polygon("corridor", a0.reshape(-1, 2), b0.ravel(), rows=a0.shape[1])
            normals[:, : a0.shape[1]] = a0
            offsets[:, : a0.shape[1]] = b0
        else:  # one pair per step; each distinct pair object is checked once
            pairs = list(corridor)
            if len(pairs) != n:
                fail(
                    "corridor",
                    f"must be (A, b), stacked (A, b) or {n} pairs (one per predicted step)",
                    f"{len(pairs)} entries",
                )
            seen: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
            for k, pair in enumerate(pairs):
                key = (id(pair[0]), id(pair[1]))
                if key not in seen:
                    seen[key] = self._polygon(f"corridor[{k}]", pair[0], pair[1])
                a, b = seen[key]
                normals[k, : len(a)] = a
                offsets[k, : len(a)] = b
        return normals, offsets

    def _polygon(self, name, a, b, rows=None):
        """Checked half-planes ``A`` (m, 2) and ``b`` (m,) of one polygon."""
        a = np.asarray(a, dtype=float)
        b = np.asarray(b, dtype=float)
        if a.ndim != 2 or a.shape[1] != 2 or b.shape != (a.shape[0],):
            fail(
                name, "A must have shape (m, 2) and b shape (m,)", f"shapes {a.shape} and {b.shape}"
            )
        m = a.shape[0] if rows is None else rows
        if m > self.corridor_halfplanes:
            fail(name, f"at most corridor_halfplanes = {self.corridor_halfplanes} half-planes", m)
        if not np.isfinite(a).all() or np.isnan(b).any():
            fail(name, "A must be finite and b not NaN", "non-finite values")
        return a, b

    def _initial_guess(self, state, ref_rel, uref, origin):
        """Primal guess (U (N, 2), X (N, 3)) relative to ``origin``: the shifted
        previous plan if there is one (and warm starts are on), else the
        reference window."""
        if self.warm_start and self._guess is not None:
            u_prev, x_prev = self._guess
            u = np.vstack([u_prev[1:], u_prev[-1:]])
            x_last = _step_raw(x_prev[-1], u_prev[-1], self.dt)
            x = np.vstack([x_prev[1:], x_last[None]])
            x[:, :2] -= origin
            # same branch of the heading as the measured state
            x[:, 2] += 2.0 * np.pi * np.round((state[2] - x[0, 2]) / (2.0 * np.pi))
            return u, x, True
        x = ref_rel[1:].copy()
        x[:, 2] += 2.0 * np.pi * np.round((state[2] - ref_rel[0, 2]) / (2.0 * np.pi))
        return uref.copy(), x, False

    def _shifted_duals(self):
        lam_x, lam_g = self._duals
        n = self.horizon
        lx = lam_x.reshape(n, _STAGE)
        lg = lam_g.reshape(n, -1)
        return (
            np.vstack([lx[1:], lx[-1:]]).ravel(),
            np.vstack([lg[1:], lg[-1:]]).ravel(),
        )

    def _fallback(self, state, status, message, solve_time, iterations) -> MPCStep:
        self._failures += 1
        n = self.horizon
        self._duals = None
        if self._plan_u is not None and self._plan_index + 1 < n:
            self._plan_index += 1
            remaining = self._plan_u[self._plan_index :]
            u_plan = np.vstack([remaining, np.zeros((n - len(remaining), 2))])
            kind = "shifted_plan"
        else:
            self._plan_u = None
            u_plan = np.zeros((n, 2))
            kind = "stop"
        predicted = [np.asarray(state, dtype=float)]
        for k in range(n):
            predicted.append(unicycle_step(predicted[-1], u_plan[k], self.dt))
        predicted = np.array(predicted)
        control = u_plan[0].copy()
        self._guess = (u_plan, predicted[1:]) if kind == "shifted_plan" else None
        # the guess is stored as "the plan applied now"; _initial_guess shifts it
        self._last_control = control
        note = "shifted previous plan" if kind == "shifted_plan" else "plan exhausted: stop"
        return MPCStep(
            control,
            predicted,
            solve_time,
            self._failures,
            iterations,
            kind,
            u_plan,
            status=status,
            message=f"{message}; fallback: {note}",
            stats=SolverStats(self.solver, iterations, solve_time),
        )

    # ------------------------------------------------------------ step

    def step(
        self,
        state: ArrayLike,
        reference_window: ArrayLike,
        corridor: CorridorSpec = None,
        *,
        reference_controls: ArrayLike | None = None,
    ) -> MPCStep:
        """Solve the MPC from ``state`` and return the control to apply now.

        Parameters
        ----------
        state : array_like, shape (3,)
            Measured ``[x, y, theta]``, metres and radians.
        reference_window : array_like, shape (N + 1, 3)
            Reference states at ``t, t + dt, ..., t + N dt`` (row 0 is the
            current time: it only enters the feed-forward of ``u_0``), e.g.
            :meth:`Reference.window`.
        corridor : optional
            Convex polygon(s) ``A p <= b`` (``A`` outward normals, shape
            (m, 2); ``b`` offsets, shape (m,); metres) that the predicted
            positions 1..N must stay in, with ``m <= corridor_halfplanes``:
            one pair ``(A, b)`` for every step, a stacked pair with shapes
            (N, m, 2) and (N, m), or a sequence of N pairs (entry k - 1
            constrains predicted position k; their m may differ).  Offsets
            of +inf mark inactive rows.  E.g.
            ``mpsensor.geometry.halfplanes(vertices)``.
        reference_controls : array_like, shape (N, 2), optional
            Feed-forward controls; default: the controls that move the
            unicycle exactly between consecutive window states, clipped to
            the limits.

        Returns
        -------
        MPCStep
            A solver failure (status not ok, exception, non-finite or
            infeasible solution) never raises: the control is then the next
            one of the last successful plan, shifted by one step per failure,
            and ``(0, 0)`` once that plan is exhausted.

        Raises
        ------
        ValueError
            For malformed or non-finite inputs.
        """
        n = self.horizon
        x0 = np.asarray(state, dtype=float)
        if x0.shape != (3,) or not np.all(np.isfinite(x0)):
            fail("state", "must be 3 finite numbers", state)
        ref = np.asarray(reference_window, dtype=float)
        if ref.shape != (n + 1, 3) or not np.all(np.isfinite(ref)):
            fail(
                "reference_window",
                f"must be a finite array of shape ({n + 1}, 3)",
                f"array of shape {ref.shape}",
            )
        ref = ref.copy()
        ref[:, 2] = _unwrap(ref[:, 2])
        if reference_controls is None:
            uref = _controls_from_states(ref, self.dt)
        else:
            uref = np.asarray(reference_controls, dtype=float)
            if uref.shape != (n, 2) or not np.all(np.isfinite(uref)):
                fail(
                    "reference_controls",
                    f"must be a finite array of shape ({n}, 2)",
                    f"array of shape {uref.shape}",
                )
        uref = np.clip(uref, self._u_lo, self._u_hi)
        normals, offsets = self._corridor_arrays(corridor)

        if self.force_failure > 0:
            self.force_failure -= 1
            return self._fallback(x0, Status.SOLVER_ERROR, "forced failure", 0.0, 0)

        origin = x0[:2].copy()
        ref_rel = ref.copy()
        ref_rel[:, :2] -= origin
        x0_rel = np.array([0.0, 0.0, x0[2]])
        u_prev = uref[0] if self._last_control is None else self._last_control
        with np.errstate(invalid="ignore"):
            ubg_corr = offsets - np.einsum("kmi,i->km", normals, origin)
        ubg = np.hstack([np.zeros((n, _NX)), ubg_corr]).ravel()
        p = np.concatenate(
            [
                x0_rel,
                ref_rel[1:].ravel(),  # column-major (3, N) == row-major (N, 3)
                uref.ravel(),
                u_prev,
                normals.transpose(0, 2, 1).ravel(),  # per step: reshape(A_k column, m, 2)
            ]
        )
        u_guess, x_guess, warm = self._initial_guess(x0, ref_rel, uref, origin)
        w0 = np.hstack([u_guess, x_guess]).ravel()
        duals = self._shifted_duals() if (warm and self._duals is not None) else (None, None)

        t0 = time.perf_counter()
        try:
            w, lam_x, lam_g, stats = self._nlp.solve(w0, p, self._lbx, self._ubx, ubg, *duals)
        except Exception as exc:  # CasADi raises RuntimeError on hard failures
            solve_time = time.perf_counter() - t0
            return self._fallback(x0, Status.SOLVER_ERROR, f"{self.solver}: {exc}", solve_time, 0)
        solve_time = time.perf_counter() - t0
        iterations = int(stats.get("iter_count", 0) or 0)
        status = from_nlpsol(self.solver, stats)
        message = f"{self.solver}: {stats.get('return_status', '')}"
        if not (np.all(np.isfinite(w)) and np.all(np.isfinite(lam_x))):
            return self._fallback(
                x0, Status.SOLVER_ERROR, message + " (non-finite solution)", solve_time, iterations
            )
        stage = w.reshape(n, _STAGE)
        u_sol = stage[:, :_NU].copy()
        x_sol = stage[:, _NU:].copy()
        if status.ok:
            violation = self._violation(x0_rel, u_sol, x_sol, normals, ubg_corr)
            if violation > FEASIBILITY_TOL:
                status = Status.SOLVER_ERROR
                message += f" (constraint violation {violation:.3g} > {FEASIBILITY_TOL:g})"
        if not status.ok:
            return self._fallback(x0, status, message, solve_time, iterations)

        u_sol[:, 0] = np.clip(u_sol[:, 0], 0.0, self.v_max)
        u_sol[:, 1] = np.clip(u_sol[:, 1], -self.omega_max, self.omega_max)
        x_abs = x_sol.copy()
        x_abs[:, :2] += origin
        self._plan_u = u_sol
        self._plan_index = 0
        self._guess = (u_sol, x_abs)
        self._duals = (lam_x, lam_g)
        self._failures = 0
        control = u_sol[0].copy()
        self._last_control = control
        predicted = np.vstack([x0[None], x_abs])
        return MPCStep(
            control,
            predicted,
            solve_time,
            0,
            iterations,
            "none",
            u_sol.copy(),
            status=status,
            message=message,
            stats=SolverStats(self.solver, iterations, solve_time),
        )

    def _violation(self, x0, u, x, normals, ubg_corr) -> float:
        """Largest dynamics residual and corridor excess of a solution."""
        prev = np.vstack([x0[None], x[:-1]])
        dyn = np.max(np.abs(x - _step_raw(prev, u, self.dt)))
        worst = float(dyn)
        if self.corridor_halfplanes:
            excess = np.einsum("kmi,ki->km", normals, x[:, :2]) - ubg_corr
            worst = max(worst, float(np.max(excess, initial=0.0)))
        bound = max(
            float(np.max(-u[:, 0], initial=0.0)),
            float(np.max(u[:, 0] - self.v_max, initial=0.0)),
            float(np.max(np.abs(u[:, 1]) - self.omega_max, initial=0.0)),
        )
        return max(worst, bound)


# ---------------------------------------------------------------- closed loop


def simulate_tracking(
    mpc: UnicycleMPC,
    reference: Reference,
    x0: ArrayLike,
    *,
    steps: int | None = None,
    corridor: CorridorSpec | Callable[[float, np.ndarray, np.ndarray], CorridorSpec] = None,
    disturbance: Callable[[int, np.ndarray], np.ndarray] | None = None,
    reset: bool = True,
) -> TrackingResult:
    """Closed-loop tracking of ``reference`` with the exact unicycle.

    At step j (time ``t_j = reference.t_start + j * mpc.dt``) the MPC gets the
    state and ``reference.window(t_j, mpc.horizon, mpc.dt)``; its control is
    applied for ``mpc.dt`` with :func:`unicycle_step`.

    Parameters
    ----------
    mpc : UnicycleMPC
    reference : Reference
    x0 : array_like, shape (3,)
        Initial state, metres and radians.
    steps : int, optional
        Number of steps K; default ``ceil(reference.duration / mpc.dt)``.
    corridor : optional
        A corridor for :meth:`UnicycleMPC.step`, or a callable
        ``corridor(t, window, state)`` returning one per step.
    disturbance : callable, optional
        ``disturbance(j, state) -> state``: applied after each step (e.g.
        model error or noise), for robustness studies.
    reset : bool
        Call ``mpc.reset()`` first.

    Returns
    -------
    TrackingResult
    """
    x = np.asarray(x0, dtype=float)
    if x.shape != (3,) or not np.all(np.isfinite(x)):
        fail("x0", "must be 3 finite numbers", x0)
    if steps is None:
        steps = max(1, math.ceil(reference.duration / mpc.dt - 1e-9))
    steps = check_int("steps", steps, minimum=1)
    if reset:
        mpc.reset()
    times = reference.t_start + mpc.dt * np.arange(steps + 1)
    states = [x]
    controls, statuses, solve_times, iters = [], [], [], []
    for j in range(steps):
        window = reference.window(times[j], mpc.horizon, mpc.dt)
        spec = corridor(times[j], window, x) if callable(corridor) else corridor
        res = mpc.step(x, window, spec)
        x = unicycle_step(x, res.control, mpc.dt)
        if disturbance is not None:
            x = np.asarray(disturbance(j, x), dtype=float)
        states.append(x)
        controls.append(res.control)
        statuses.append(res.status)
        solve_times.append(res.solve_time)
        iters.append(res.iterations)
    states_a = np.array(states)
    ref_states = reference.sample(times)
    err = np.linalg.norm(states_a[:, :2] - ref_states[:, :2], axis=1)
    failures = sum(not s.ok for s in statuses)
    first_failure = next((s for s in statuses if not s.ok), Status.OPTIMAL)
    return TrackingResult(
        times=times,
        states=states_a,
        controls=np.array(controls),
        statuses=tuple(statuses),
        rms_position_error=float(np.sqrt(np.mean(err**2))),
        max_position_error=float(np.max(err)),
        failures=failures,
        reference_states=ref_states,
        position_errors=err,
        solve_times=np.array(solve_times),
        iterations=np.array(iters),
        status=first_failure,
        message=f"{failures} of {steps} steps fell back",
        stats=SolverStats(mpc.solver, int(sum(iters)), float(sum(solve_times))),
    )
