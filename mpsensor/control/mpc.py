r"""Tracking MPC of the unicycle (2.1), built once and warm-started.

:class:`UnicycleMPC` is built once (CasADi ``nlpsol``, through
:func:`mpsensor._casadi.build_once`) and solved many times with warm starts;
:func:`simulate_tracking` runs it in closed loop on the exact model.  The NLP
and everything that indexes its stage layout are in
:mod:`mpsensor.control.nlp`.  Statuses come from
:func:`mpsensor.status.from_nlpsol` only; a solution the solver calls
optimal is checked independently (dynamics residual, corridor excess,
bounds) and downgraded to ``SOLVER_ERROR`` above :data:`FEASIBILITY_TOL`.

Solver choice (measured by ``benchmarks/pursuit_mpc.py``)
    The default ``solver="gn"`` (:mod:`mpsensor.control.condensed`, issue
    23) eliminates the states and takes Gauss-Newton steps on the controls
    alone, each a 2N x 2N box-constrained QP (a primal-dual active set on
    LAPACK's Cholesky), until the projected gradient is below 1e-6, the
    ``tol_du`` of ``sqpmethod``; it has the same minimizer (plans 1e-6
    apart on the benchmark's loop).  Every step it does not converge on
    within 10 iterations, and every step whose plan leaves the corridor (a
    state constraint it ignores), is solved again by ``solver="sqp"``:
    CasADi's ``sqpmethod`` with the exact Hessian and the active-set QP
    solver ``qrqp`` (tolerances 1e-6), which needs one or two SQP
    iterations from a warm start and is several times faster than IPOPT
    (``solver="ipopt"``, exact Hessian, tolerance 1e-6).  ``sqpmethod``'s
    own Gauss-Newton Hessian failed to converge from large initial errors;
    a regularized exact Hessian converged only linearly.
    ``jit=True`` compiles the functions with the system C compiler.  With
    ``"gn"`` they are compiled once per machine and shape and cached in the
    private JIT folder (``mpsensor.control.condensed.compiled``): a
    build of about 1.4 s the first time (quiet machine), then a load of
    0.08 s; the floats are the VM's (bit-identical: ``-ffp-contract=off``).
    That is the default for ``"gn"`` (``jit=None``; CasADi's VM when no
    compiler works): quiet, it makes the warm step 0.137 -> 0.097 ms and the
    ratio to do-mpc 20x -> 35x (``benchmarks/pursuit_mpc.py``).  With
    ``"sqp"``/``"ipopt"`` the NLP is compiled by CasADi in every process (4-7 s
    per shape) for a small gain (about 25 us of a 0.29 ms step): off unless
    ``jit=True``.

Where a warm step's time goes (``benchmarks/pursuit_mpc.py``, issue 23)
    With ``"gn"`` (CPU time of one step on the benchmark's loop, about
    0.1 ms): the step's checks and numpy work around the solver (the
    inputs about 20 us, the independent feasibility check 13 us), then
    about 13 us per Gauss-Newton iteration of numpy and LAPACK (the
    40 x 40 Gauss-Newton matrix, the QP) plus the two CasADi calls (about
    25 us in the VM, 2 us compiled), three iterations at most steps.  With
    ``"sqp"`` about two thirds is the solver itself (two SQP iterations:
    the two QPs about 80 us, the function evaluations about 55 us); the
    rest is the conversion into and out of CasADi (one packed vector each
    way, see ``StageNLP.solve`` in :mod:`mpsensor.control.nlp`; each ``DM``
    conversion has a fixed cost and a cost per element) and the step's own
    numpy work, written with plain ufuncs (the same floats as
    ``numpy.clip``, ``numpy.diff``, ``numpy.sinc``, ...).  Measured and
    slower: ``fatrop`` (interior point, 36 iterations per step from a warm
    start, 5.6 ms), and behind ``sqpmethod`` the QP solvers ``qpoases``
    (14 ms), ``osqp`` and ``proxqp`` (0.5 ms solves vs 0.21 ms); ``daqp``
    failed on every step.  ``hpipm`` rejected the NLP as it is (it needs
    the stage form, and the control-rate terms couple consecutive controls
    across stages: the last control would have to become a state; not
    tried).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mpsensor._casadi import check_solver_options
from mpsensor._validation import check_choice, check_int, check_positive, fail
from mpsensor.control.condensed import get_gn
from mpsensor.control.inputs import CorridorSpec, corridor_arrays, step_inputs
from mpsensor.control.nlp import (
    STAGE,
    constraint_bounds,
    get_nlp,
    initial_guess,
    shifted_duals,
    split_solution,
    step_parameters,
    violation,
)
from mpsensor.control.records import (
    FEASIBILITY_TOL,
    MPCFallback,
    MPCSolver,
    MPCStep,
    MPCWeights,
    TrackingResult,
)
from mpsensor.control.unicycle import Reference, unicycle_step
from mpsensor.status import SolverStats, Status, from_nlpsol

__all__ = ["UnicycleMPC", "simulate_tracking"]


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
    which is measured).  Multiple shooting (``"sqp"``, ``"ipopt"``) or
    the states eliminated (``"gn"``, falling back to ``"sqp"``); the NLP is
    built once per shape (and shared between instances of the same shape)
    and solved with the previous solution shifted by one step as the
    initial guess (primal and dual; ``"gn"``: the controls).  The first
    step, and every step after a failure, starts from the reference window
    instead (see :meth:`step`).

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
        unless the initial guess is already optimal (for tests).  ``"gn"``
        takes at most ``min(max_iter, 10)`` Gauss-Newton steps, then hands
        the step to ``"sqp"`` with ``max_iter``.
    solver : MPCSolver or {"gn", "sqp", "ipopt"}
        The NLP solver (:class:`~mpsensor.control.records.MPCSolver`); ``"gn"``
        hands the steps it does not solve to ``"sqp"`` (module docstring).
    warm_start : bool
        Initialize each solve from the shifted previous solution (primal and
        multipliers); ``False`` initializes every solve from the reference
        window (for comparisons).
    jit : bool or None
        Compile the NLP's functions with the system C compiler, if one works
        (``"gn"``: once per machine and shape, cached on disk; its ``"sqp"``
        fallback stays in CasADi's VM).  ``None`` (default): compiled for
        ``"gn"``, CasADi's VM for ``"sqp"`` and ``"ipopt"``.
    solver_options : dict, optional
        Extra CasADi/solver options (e.g. ``{"qpsol": "osqp"}`` or
        ``{"ipopt.tol": 1e-6}``); with ``"gn"`` those of its ``"sqp"``
        fallback.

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
        solver: MPCSolver | str = MPCSolver.GN,
        warm_start: bool = True,
        jit: bool | None = None,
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
        self.solver = check_choice("solver", solver, MPCSolver)
        self.warm_start = bool(warm_start)
        options = check_solver_options("solver_options", solver_options)
        ipopt = self.solver is MPCSolver.IPOPT
        options["ipopt.max_iter" if ipopt else "max_iter"] = self.max_iter
        gn = self.solver is MPCSolver.GN
        self._nlp = get_nlp(
            self.horizon,
            self.dt,
            self.weights,
            self.corridor_halfplanes,
            MPCSolver.SQP if gn else self.solver,
            options,
            bool(jit) and not gn,
        )
        gn_jit = True if jit is None else bool(jit)  # compiled once per machine, cached
        self._gn = get_gn(self.horizon, self.dt, self.weights, gn_jit) if gn else None
        self._limits = np.array([self.v_max, self.omega_max])
        self._u_lo = np.array([0.0, -self.omega_max])
        self._u_hi = np.array([self.v_max, self.omega_max])
        self._bounds = (np.tile(self._u_lo, self.horizon), np.tile(self._u_hi, self.horizon))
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
        x0, ref, uref = step_inputs(
            state, reference_window, reference_controls, n, self.dt, (self._u_lo, self._u_hi)
        )
        normals, offsets = corridor_arrays(corridor, n, self.corridor_halfplanes)

        if self.force_failure > 0:
            self.force_failure -= 1
            return self._fallback(x0, Status.SOLVER_ERROR, "forced failure", 0.0, 0)

        origin = x0[:2].copy()
        ref_rel = ref  # step_inputs' own copy
        ref_rel[:, :2] -= origin
        x0_rel = np.array([0.0, 0.0, x0[2]])
        u_prev = uref[0] if self._last_control is None else self._last_control
        ubg, ubg_corr = constraint_bounds(normals, offsets, origin)
        p = step_parameters(x0_rel, ref_rel, uref, u_prev, normals)
        guess = self._guess if self.warm_start else None
        gn_time = 0.0
        if self._gn is not None:
            if guess is None:
                u_guess = uref.ravel()
            else:  # initial_guess's controls, without its states
                u_guess = np.empty(2 * n)
                u_guess[:-2] = guess[0][1:].ravel()
                u_guess[-2:] = guess[0][-1]
            done, gn_time = self._solve_gn(x0, origin, u_guess, p, (normals, ubg_corr))
            if done is not None:
                return done
        u_guess, x_guess, warm = initial_guess(guess, self.dt, x0, ref_rel, uref, origin)
        w0 = np.empty((n, STAGE))
        w0[:, :2] = u_guess
        w0[:, 2:] = x_guess
        w0 = w0.ravel()
        use_duals = warm and self._duals is not None
        duals = shifted_duals(self._duals, n) if use_duals else (None, None)

        t0 = time.perf_counter()
        try:
            w, lam_x, lam_g, stats = self._nlp.solve(w0, p, self._limits, ubg, *duals)
        except Exception as exc:  # CasADi raises RuntimeError on hard failures
            solve_time = time.perf_counter() - t0
            return self._fallback(x0, Status.SOLVER_ERROR, f"{self.solver}: {exc}", solve_time, 0)
        solve_time = time.perf_counter() - t0 + gn_time
        iterations = int(stats.get("iter_count", 0) or 0)
        status = from_nlpsol(self.solver, stats)
        message = f"{self._nlp.solver_name}: {stats.get('return_status', '')}"
        if not (np.isfinite(w).all() and np.isfinite(lam_x).all()):
            return self._fallback(
                x0, Status.SOLVER_ERROR, message + " (non-finite solution)", solve_time, iterations
            )
        u_sol, x_sol = split_solution(w, n)
        if status.ok:
            limits = (self.v_max, self.omega_max)
            worst = violation(
                x0_rel, u_sol, x_sol, normals, ubg_corr, self.dt, limits, self.corridor_halfplanes
            )
            if worst > FEASIBILITY_TOL:
                status = Status.SOLVER_ERROR
                message += f" (constraint violation {worst:.3g} > {FEASIBILITY_TOL:g})"
        if not status.ok:
            return self._fallback(x0, status, message, solve_time, iterations)
        plan = (u_sol, x_sol, (lam_x, lam_g))
        return self._accept(x0, origin, plan, status, message, (solve_time, iterations))

    def _solve_gn(self, x0, origin, u_guess, p, corridor):
        """The Gauss-Newton attempt of a step: ``(MPCStep or None, seconds)``;
        ``None`` when ``sqpmethod`` must solve the step: not converged, a
        dynamics or bound violation above :data:`FEASIBILITY_TOL`, or any
        predicted position outside the corridor (which Gauss-Newton ignores)."""
        gn = self._gn
        t0 = time.perf_counter()
        lo, hi = self._bounds
        sol = gn.solve(u_guess, p[: gn.n_p], lo, hi, max_iter=min(self.max_iter, 10))
        seconds = time.perf_counter() - t0
        if sol is None:
            return None, seconds
        u_sol, x_sol, iterations = sol
        normals, ubg_corr = corridor
        x0_rel = np.array([0.0, 0.0, x0[2]])
        limits = (self.v_max, self.omega_max)
        worst = violation(x0_rel, u_sol, x_sol, normals, ubg_corr, self.dt, limits, False)
        if worst > FEASIBILITY_TOL:
            return None, seconds
        if self.corridor_halfplanes:  # the plan ignored the corridor: it must be inside
            excess = np.einsum("kmi,ki->km", normals, x_sol[:, :2]) - ubg_corr
            if excess.max() > 0.0:
                return None, seconds
        plan = (u_sol, x_sol, None)
        timing = (seconds, iterations)
        step = self._accept(x0, origin, plan, Status.OPTIMAL, "gn: converged", timing)
        return step, seconds

    def _accept(self, x0, origin, plan, status, message, timing) -> MPCStep:
        """Store a solved plan ``(U, X relative to origin, duals)``, its controls
        clipped to the limits, and return its step; ``timing = (solve_time, iterations)``."""
        u_sol, x_sol, duals = plan
        solve_time, iterations = timing
        np.maximum(u_sol, self._u_lo, out=u_sol)  # numpy.clip, without its overhead
        np.minimum(u_sol, self._u_hi, out=u_sol)
        x_abs = x_sol  # split_solution's own copy
        x_abs[:, :2] += origin
        self._plan_u = u_sol
        self._plan_index = 0
        self._guess = (u_sol, x_abs)
        self._duals = duals
        self._failures = 0
        control = u_sol[0].copy()
        self._last_control = control
        predicted = np.empty((len(x_abs) + 1, 3))
        predicted[0] = x0
        predicted[1:] = x_abs
        return MPCStep(
            control,
            predicted,
            solve_time,
            0,
            iterations,
            MPCFallback.NONE,
            u_sol.copy(),
            status=status,
            message=message,
            stats=SolverStats(self.solver.value, iterations, solve_time),
        )

    def _fallback(self, state, status, message, solve_time, iterations) -> MPCStep:
        """The step of a failure: the last plan shifted by one step, or stop."""
        self._failures += 1
        n = self.horizon
        self._duals = None
        if self._plan_u is not None and self._plan_index + 1 < n:
            self._plan_index += 1
            remaining = self._plan_u[self._plan_index :]
            u_plan = np.vstack([remaining, np.zeros((n - len(remaining), 2))])
            kind = MPCFallback.SHIFTED_PLAN
        else:
            self._plan_u = None
            u_plan = np.zeros((n, 2))
            kind = MPCFallback.STOP
        predicted = [np.asarray(state, dtype=float)]
        for k in range(n):
            predicted.append(unicycle_step(predicted[-1], u_plan[k], self.dt))
        predicted = np.array(predicted)
        control = u_plan[0].copy()
        self._guess = (u_plan, predicted[1:]) if kind is MPCFallback.SHIFTED_PLAN else None
        # the guess is stored as "the plan applied now"; initial_guess shifts it
        self._last_control = control
        shifted = kind is MPCFallback.SHIFTED_PLAN
        note = "shifted previous plan" if shifted else "plan exhausted: stop"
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
            stats=SolverStats(self.solver.value, iterations, solve_time),
        )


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
