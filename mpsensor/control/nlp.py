"""The NLP of the tracking MPC and its stage layout, written once.

The decision vector of :class:`~mpsensor.control.mpc.UnicycleMPC`'s NLP is
laid out stage by stage (:data:`STAGE` variables per stage), and so are its
constraints and parameters; everything that indexes that layout lives here.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mpsensor._casadi import build_once, in_jit_dir, jit_options
from mpsensor.control.records import MPCSolver, MPCWeights

__all__: list[str] = []

NX, NU = 3, 2
STAGE = NX + NU  # decision variables per stage: (v_k, omega_k, x_{k+1}, y_{k+1}, theta_{k+1})


def step_raw(s: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
    """:func:`unicycle_step` for float arrays of shapes (k, 3) and (k, 2) (or
    (3,) and (2,)) without checks: the MPC's hot path (the same floats as
    ``numpy.sinc``, with fewer temporaries)."""
    half = (0.5 * dt) * u[..., 1]
    x = half / np.pi  # numpy.sinc(x)
    x = x + (x == 0.0) * 1.0e-20  # numpy.sinc's where(x == 0, 1e-20, x)
    x *= np.pi
    chord = dt * u[..., 0]
    chord *= np.sin(x) / x
    mid = s[..., 2] + half
    out = np.empty(s.shape)
    out[..., 0] = s[..., 0] + chord * np.cos(mid)
    out[..., 1] = s[..., 1] + chord * np.sin(mid)
    out[..., 2] = s[..., 2] + 2.0 * half
    return out


def sinc_series(h):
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


class StageNLP:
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
        solver: MPCSolver,
        options: dict[str, Any],
        jit: bool,
    ) -> None:
        import casadi as ca

        n, m = horizon, n_halfplanes
        self.horizon, self.n_halfplanes, self.solver_name = n, m, solver
        nlp = _nlp_expressions(horizon, dt, weights, n_halfplanes)
        self.n_w = n * STAGE
        self.n_g = n * (NX + m)
        self.n_p = int(nlp["p"].shape[0])
        lbg = np.full((n, NX + m), -np.inf)
        lbg[:, :NX] = 0.0
        self.lbg = ca.DM(lbg.ravel())
        jit_opts = jit_options() if jit else {}
        with in_jit_dir():
            if solver == MPCSolver.IPOPT:
                base, warm = _ipopt_options(jit_opts, options)
                self.cold = ca.nlpsol("unicycle_mpc", "ipopt", nlp, base)
                self.warm = ca.nlpsol("unicycle_mpc_warm", "ipopt", nlp, warm)
            else:
                base = _sqp_options(jit_opts, options)
                self.cold = ca.nlpsol("unicycle_mpc", "sqpmethod", nlp, base)
                self.warm = self.cold
        self._packed = {
            True: _packed(self.warm, self.lbg, True),
            False: _packed(self.cold, self.lbg, False),
        }

    def solve(self, w0, p, limits, ubg, lam_x0=None, lam_g0=None):
        """One solve; returns (w, lam_x, lam_g, stats).  May raise RuntimeError.

        ``w0`` (n_w,), ``p`` (n_p,), ``ubg`` (n_g,) and the multipliers are
        float arrays, ``limits = (v_max, omega_max)`` the control bounds.  They
        cross into CasADi as one packed vector (:func:`_packed`): each
        numpy -> ``DM`` conversion has a fixed cost and a cost per element.
        """
        warm = lam_x0 is not None
        parts = [w0, p, limits, ubg] + ([lam_x0, lam_g0] if warm else [])
        packed = self._packed[warm]
        out = np.array(packed(np.concatenate(parts)).nonzeros())
        n_w = self.n_w
        stats = packed.stats()  # the solver's own stats (of the call inside)
        return out[:n_w], out[n_w : 2 * n_w], out[2 * n_w :], stats


def _packed(solver, lbg, warm: bool):
    """``solver`` as a CasADi ``Function`` of one vector ``[x0, p, v_max,
    omega_max, ubg(, lam_x0, lam_g0)]`` returning ``[x, lam_x, lam_g]``.

    ``lbg`` is fixed; the bounds on the decision variables are built inside
    from the two limits (``0 <= v <= v_max``, ``|omega| <= omega_max``, states
    free).  Built once with the NLP; its ``stats()`` are the solver's, of the
    last call.
    """
    import casadi as ca

    n_w, n_p, n_g = solver.size1_in("x0"), solver.size1_in("p"), solver.size1_in("lbg")
    sizes = [n_w, n_p, 2, n_g] + ([n_w, n_g] if warm else [])
    z = ca.MX.sym("z", sum(sizes))
    parts = ca.vertsplit(z, np.cumsum([0, *sizes]).tolist())
    v_max, omega_max = ca.vertsplit(parts[2])
    free = [-np.inf] * NX
    lo = ca.vertcat(0.0, -omega_max, *free)
    hi = ca.vertcat(v_max, omega_max, *(-f for f in free))
    args = {"x0": parts[0], "p": parts[1], "ubg": parts[3], "lbg": lbg}
    args["lbx"], args["ubx"] = ca.repmat(lo, n_w // STAGE, 1), ca.repmat(hi, n_w // STAGE, 1)
    if warm:
        args["lam_x0"], args["lam_g0"] = parts[4], parts[5]
    sol = solver.call(args)
    out = ca.vertcat(sol["x"], sol["lam_x"], sol["lam_g"])
    return ca.Function(f"{solver.name()}_packed", [z], [out])


def _nlp_expressions(horizon: int, dt: float, weights: MPCWeights, m: int) -> dict[str, Any]:
    """The NLP's ``x``, ``p``, ``f`` and ``g`` (CasADi ``SX``) in the stage layout."""
    import casadi as ca

    n = horizon
    x0 = ca.SX.sym("x0", NX)
    ref = ca.SX.sym("ref", NX, n)
    uref = ca.SX.sym("uref", NU, n)
    uprev = ca.SX.sym("uprev", NU)
    normals = ca.SX.sym("A", 2 * m, n) if m else ca.SX(0, n)
    w, g, res = [], [], []
    x, u_last = x0, uprev
    for k in range(n):
        u = ca.SX.sym(f"u{k}", NU)
        xn = ca.SX.sym(f"x{k + 1}", NX)
        w += [u, xn]
        half = 0.5 * dt * u[1]
        chord = dt * u[0] * sinc_series(half)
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
    residual = ca.vertcat(*res)
    return {"x": ca.vertcat(*w), "p": p, "f": ca.sumsqr(residual), "g": ca.vertcat(*g)}


def _ipopt_options(
    jit_opts: dict[str, Any], options: dict[str, Any]
) -> tuple[dict[str, Any], dict[str, Any]]:
    """IPOPT's options, cold and warm (the user's ``options`` win)."""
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
    return base, warm


def _sqp_options(jit_opts: dict[str, Any], options: dict[str, Any]) -> dict[str, Any]:
    """``sqpmethod`` + ``qrqp`` options (the user's ``options`` win)."""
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
    return base


def get_nlp(horizon, dt, weights, n_halfplanes, solver, options, jit) -> StageNLP:
    """Build once per shape and settings (:func:`mpsensor._casadi.build_once`);
    reused by every MPC of that shape."""
    key = (horizon, dt, weights, n_halfplanes, solver, repr(sorted(options.items())), jit)
    return build_once(
        "mpc_nlp", key, lambda: StageNLP(horizon, dt, weights, n_halfplanes, solver, options, jit)
    )


# ---------------------------------------------------------------- one step in the layout


def step_parameters(x0_rel, ref_rel, uref, u_prev, normals) -> np.ndarray:
    """The parameter vector ``p`` of one step (positions relative to the current one)."""
    return np.concatenate(
        [
            x0_rel,
            ref_rel[1:].ravel(),  # column-major (3, N) == row-major (N, 3)
            uref.ravel(),
            u_prev,
            normals.transpose(0, 2, 1).ravel(),  # per step: reshape(A_k column, m, 2)
        ]
    )


def constraint_bounds(normals, offsets, origin) -> tuple[np.ndarray, np.ndarray]:
    """``ubg`` of one step and its corridor part (N, M), relative to ``origin``."""
    n, m = offsets.shape
    ubg = np.zeros((n, NX + m))
    if m == 0:
        return ubg.ravel(), offsets
    with np.errstate(invalid="ignore"):
        ubg_corr = offsets - np.einsum("kmi,i->km", normals, origin)
    ubg[:, NX:] = ubg_corr
    return ubg.ravel(), ubg_corr


def initial_guess(guess, dt, state, ref_rel, uref, origin):
    """Primal guess (U (N, 2), X (N, 3)) relative to ``origin`` and whether it is warm.

    ``guess`` is the previous plan (U, X absolute), shifted by one step, or
    ``None``: the reference window.
    """
    if guess is not None:
        u_prev, x_prev = guess
        u = np.empty_like(u_prev)
        u[:-1] = u_prev[1:]
        u[-1] = u_prev[-1]
        x = np.empty_like(x_prev)
        x[:-1] = x_prev[1:]
        x[-1] = step_raw(x_prev[-1], u_prev[-1], dt)
        x[:, :2] -= origin
        # same branch of the heading as the measured state
        x[:, 2] += 2.0 * np.pi * np.round((state[2] - x[0, 2]) / (2.0 * np.pi))
        return u, x, True
    x = ref_rel[1:].copy()
    x[:, 2] += 2.0 * np.pi * np.round((state[2] - ref_rel[0, 2]) / (2.0 * np.pi))
    return uref.copy(), x, False


def shifted_duals(duals, horizon: int) -> tuple[np.ndarray, np.ndarray]:
    """The multipliers ``(lam_x, lam_g)`` of the last solve, shifted by one stage."""
    out = []
    for lam in duals:
        stage = lam.size // horizon
        shifted = np.empty_like(lam)
        shifted[:-stage] = lam[stage:]
        shifted[-stage:] = lam[-stage:]
        out.append(shifted)
    return out[0], out[1]


def split_solution(w: np.ndarray, horizon: int) -> tuple[np.ndarray, np.ndarray]:
    """Controls (N, 2) and states (N, 3) of a decision vector (copies)."""
    stage = w.reshape(horizon, STAGE)
    return stage[:, :NU].copy(), stage[:, NU:].copy()


def violation(x0, u, x, normals, ubg_corr, dt, limits, has_corridor) -> float:
    """Largest dynamics residual, corridor excess and bound excess of a solution.

    ``limits`` is ``(v_max, omega_max)``; metres or radians.
    """
    v_max, omega_max = limits
    prev = np.empty_like(x)
    prev[0] = x0
    prev[1:] = x[:-1]
    worst = float(np.abs(x - step_raw(prev, u, dt)).max())
    if has_corridor:
        excess = np.einsum("kmi,ki->km", normals, x[:, :2]) - ubg_corr
        worst = max(worst, float(excess.max()))
    v, omega = u[:, 0], u[:, 1]
    bound = max(float(-v.min()), float(v.max()) - v_max, float(np.abs(omega).max()) - omega_max)
    return max(worst, bound, 0.0)
