"""The do-mpc peer of ``benchmarks/pursuit_mpc.py``: the same tracking MPC in do-mpc.

The same problem as :class:`mpsensor.control.UnicycleMPC` with default
weights: a discrete-time model with the same exact discretization (the
degree-14 sinc polynomial of :func:`mpsensor.control.nlp.sinc_series`), the
same horizon, step and input bounds, and the same cost (stage terms on the
predicted states 1..N-1, the terminal weight on state N, the feed-forward
terms on every control and do-mpc's ``rterm`` on the control changes from
the last applied control).  The reference window and the feed-forward
controls enter as time-varying parameters, set before each ``make_step``.
do-mpc solves with IPOPT (its default) and warm-starts from its previous
solution (its default).  Optional: ``available()`` is False without do-mpc.
"""

from __future__ import annotations

import contextlib
import io
import math
import time
import warnings

import numpy as np

from mpsensor.control import MPCWeights
from mpsensor.control.inputs import controls_from_states, unwrap
from mpsensor.control.nlp import sinc_series

__all__ = ["DoMPCPeer", "available", "version"]

# do-mpc calls numpy on CasADi values: CasADi 3.8 warns once about its legacy behaviour
warnings.filterwarnings("ignore", category=FutureWarning, module="casadi")


def _import():
    with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
        warnings.simplefilter("ignore")
        import do_mpc

    return do_mpc


def available() -> bool:
    try:
        _import()
    except ImportError:
        return False
    return True


def version() -> str | None:
    return _import().__version__ if available() else None


class DoMPCPeer:
    """do-mpc's ``MPC`` of the benchmark's problem; ``step`` returns (control, seconds, ok)."""

    def __init__(self, v_max: float, omega_max: float, horizon: int, dt: float) -> None:
        import casadi as ca

        do_mpc = _import()
        w = MPCWeights()
        self.n, self.dt = horizon, dt
        self.lo, self.hi = np.array([0.0, -omega_max]), np.array([v_max, omega_max])
        model = do_mpc.model.Model("discrete")
        p = model.set_variable("_x", "p", (2, 1))
        th = model.set_variable("_x", "th")
        u = model.set_variable("_u", "u", (2, 1))
        pr = model.set_variable("_tvp", "pr", (2, 1))
        thr = model.set_variable("_tvp", "thr")
        ur = model.set_variable("_tvp", "ur", (2, 1))
        half = 0.5 * dt * u[1]
        chord = dt * u[0] * sinc_series(half)
        model.set_rhs("p", p + chord * ca.vertcat(ca.cos(th + half), ca.sin(th + half)))
        model.set_rhs("th", th + dt * u[1])
        model.setup()
        track = w.position * ca.sumsqr(p - pr) + w.heading * (
            (ca.cos(th) - ca.cos(thr)) ** 2 + (ca.sin(th) - ca.sin(thr)) ** 2
        )
        feed = w.v * (u[0] - ur[0]) ** 2 + w.omega * (u[1] - ur[1]) ** 2
        mpc = do_mpc.controller.MPC(model)
        mpc.settings.n_horizon = horizon
        mpc.settings.t_step = dt
        mpc.settings.n_robust = 0
        mpc.settings.store_full_solution = False
        mpc.settings.nlpsol_opts = {
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "print_time": 0,
            "ipopt.tol": 1e-6,
        }
        mpc.set_objective(lterm=track + feed, mterm=w.terminal * track)
        mpc.set_rterm(u=np.array([w.dv, w.domega]))
        mpc.bounds["lower", "_u", "u"] = self.lo
        mpc.bounds["upper", "_u", "u"] = self.hi
        self._tvp = mpc.get_tvp_template()
        mpc.set_tvp_fun(lambda t_now: self._tvp)
        with contextlib.redirect_stdout(io.StringIO()):
            mpc.setup()
        self.mpc = mpc
        self.started = False

    def step(self, x: np.ndarray, window: np.ndarray) -> tuple[np.ndarray, float, bool]:
        """Solve from ``x`` (3,) with the reference ``window`` (N + 1, 3)."""
        ref = np.array(window, dtype=float)
        ref[:, 2] = unwrap(ref[:, 2])
        ref[:, 2] += 2.0 * math.pi * round((x[2] - ref[0, 2]) / (2.0 * math.pi))
        uref = np.clip(controls_from_states(ref, self.dt), self.lo, self.hi)
        tvp = self._tvp
        for k in range(self.n + 1):  # stage k's lterm sees x_k; mterm sees x_N
            tvp["_tvp", k, "pr"] = ref[k, :2]
            tvp["_tvp", k, "thr"] = ref[k, 2]
            tvp["_tvp", k, "ur"] = uref[min(k, self.n - 1)]
        x0 = np.asarray(x, dtype=float).reshape(-1, 1)
        if not self.started:
            self.mpc.x0 = x0
            self.mpc.u0 = uref[0].reshape(-1, 1)
            self.mpc.set_initial_guess()
            self.started = True
        t0 = time.perf_counter()
        u = np.asarray(self.mpc.make_step(x0), dtype=float).ravel()
        seconds = time.perf_counter() - t0
        ok = bool(self.mpc.solver_stats.get("success", False))
        return np.clip(u, self.lo, self.hi), seconds, ok
