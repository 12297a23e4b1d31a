r"""The MPC's condensed Gauss-Newton solver (``solver="gn"``, issue 23).

The tracking cost of :class:`~mpsensor.control.mpc.UnicycleMPC` is a sum
of squared residuals :math:`J(U) = \lVert r(U)\rVert^2` of the controls
alone once the states are eliminated (single shooting through the exact
discretization, the degree-14 sinc polynomial of
``mpsensor.control.nlp.sinc_series``), and its only constraints
without a corridor are the control bounds.  So each iteration is one
Gauss-Newton step: the residuals and their dense Jacobian (one CasADi
``SX`` function, called through a ``FunctionBuffer`` on preallocated numpy
arrays: no ``DM`` conversion), then the box-constrained QP
:math:`\min_d \lVert r + J d\rVert^2,\ lo \le U + d \le hi` by a
primal-dual active set (Hintermueller, Ito and Kunisch 2002) on the
40 x 40 normal equations (Cholesky, LAPACK).  It stops when the projected
gradient of :math:`J` is below ``tol`` (the same 1e-6 as ``sqpmethod``'s
``tol_du``) and then has the same minimizer as the exact-Hessian SQP
(Gauss-Newton differs only in the Hessian).

It never decides a step alone: ``CondensedGN.solve`` returns ``None``
when it does not converge within ``max_iter`` iterations, the normal
equations are singular or the active set cycles, and the MPC then solves
the same step with ``sqpmethod`` (the corridor constraints, state
constraints, are likewise left to ``sqpmethod`` when the Gauss-Newton plan
violates one).
"""

from __future__ import annotations

import hashlib
import math
import os
import stat
import subprocess

import numpy as np

from mpsensor._casadi import JIT_COMPILER_PATHS, _jit_dir, build_once
from mpsensor.control.nlp import NU, NX, sinc_series
from mpsensor.control.records import MPCWeights

__all__: list[str] = []

#: The whole environment of the compiler (a constant: ``gcc`` finds ``as``
#: and ``ld`` on this fixed ``PATH``; nothing comes from the caller's environment).
_COMPILER_ENV = {"PATH": "/usr/bin:/bin", "LC_ALL": "C"}
#: The compiler's flags (-ffp-contract=off: no fused multiply-adds, so the VM's
#: floats on every target).
_FLAGS = ("-O2", "-ffp-contract=off", "-shared", "-fPIC")


def _functions(horizon: int, dt: float, weights: MPCWeights):
    """CasADi ``SX`` functions ``(U, p) -> (g, J_p)``, ``(U, p, lo, hi) ->
    (kkt, X)`` and ``(U, p) -> J``.

    ``U`` (2N,) stacks ``u_0..u_{N-1}``; ``p`` is the first
    ``3 + 3N + 2N + 2`` entries of the NLP's parameter vector (``x_0``
    relative, reference states 1..N, feed-forward controls, previous
    control).  The residuals ``r`` (8N,) are those of
    :func:`mpsensor.control.nlp._nlp_expressions`, the N position pairs
    first; ``g = J^T r`` (2N,) is half the cost's gradient, ``J_p`` (2N, 2N)
    the dense Jacobian of the position residuals, ``kkt`` the largest
    magnitude of the cost's gradient projected on the bounds ``lo``, ``hi``
    (2N,), ``X`` the predicted states (3, N), ``J`` the dense Jacobian of all residuals (8N, 2N).
    """
    import casadi as ca

    n = horizon
    u_all = ca.SX.sym("U", NU * n)
    x0 = ca.SX.sym("x0", NX)
    ref = ca.SX.sym("ref", NX, n)
    uref = ca.SX.sym("uref", NU, n)
    uprev = ca.SX.sym("uprev", NU)
    x, u_last = x0, uprev
    res_pos, res, states, scales = [], [], [], []
    d_v, d_omega, turn = [], [], []  # per stage: dp/dv_k, own dp/domega_k, later dp/domega_k
    for k in range(n):
        u = u_all[NU * k : NU * (k + 1)]
        half = 0.5 * dt * u[1]
        sinc = sinc_series(half)
        chord = dt * u[0] * sinc
        mid = x[2] + half
        heading = ca.vertcat(ca.cos(mid), ca.sin(mid))
        normal = ca.vertcat(-heading[1], heading[0])
        x = ca.vertcat(x[0] + chord * heading[0], x[1] + chord * heading[1], x[2] + dt * u[1])
        states.append(x)
        # the position Jacobian by hand (single shooting): p_{m} for m > k moves
        # with v_k along the chord, with omega_k by the chord's own turn and, for
        # m > k + 1, by the turn of every later chord (theta_i, i > k, gains dt)
        d_v.append(dt * sinc * heading)
        d_chord = dt * u[0] * ca.jacobian(sinc, u[1])
        d_omega.append(d_chord * heading + (0.5 * dt) * chord * normal)
        turn.append(dt * chord * normal)
        c = weights.terminal if k == n - 1 else 1.0
        sp, sh = math.sqrt(c * weights.position), math.sqrt(c * weights.heading)
        scales.append(sp)
        res_pos.append(sp * (x[:2] - ref[:2, k]))
        res += [
            sh * (ca.cos(x[2]) - ca.cos(ref[2, k])),
            sh * (ca.sin(x[2]) - ca.sin(ref[2, k])),
            math.sqrt(weights.v) * (u[0] - uref[0, k]),
            math.sqrt(weights.omega) * (u[1] - uref[1, k]),
            math.sqrt(weights.dv) * (u[0] - u_last[0]),
            math.sqrt(weights.domega) * (u[1] - u_last[1]),
        ]
        u_last = u
    r_pos = ca.vertcat(*res_pos)
    r = ca.vertcat(r_pos, *res)
    p = ca.vertcat(x0, ca.vec(ref), ca.vec(uref), uprev)
    g = ca.jtimes(r, u_all, r, True)
    x_all = ca.horzcat(*states)
    j_pos = _position_jacobian(scales, d_v, d_omega, turn)
    full = ca.Function("mpc_gn", [u_all, p], [g, j_pos])
    # the projected gradient of the cost r^T r (2 g), zero where a bound holds it
    lo, hi = ca.SX.sym("lo", NU * n), ca.SX.sym("hi", NU * n)
    held = ca.logic_or(ca.logic_and(u_all <= lo, g > 0.0), ca.logic_and(u_all >= hi, g < 0.0))
    projected = ca.if_else(held, 0.0, 2.0 * g)
    # its largest magnitude; + 0 * sum: a NaN anywhere is NaN (fmax would drop it)
    kkt = ca.mmax(ca.fabs(projected)) + 0.0 * ca.sum1(projected)
    grad = ca.Function("mpc_gn_grad", [u_all, p, lo, hi], [kkt, x_all])
    jac = ca.Function("mpc_gn_jac", [u_all, p], [ca.densify(ca.jacobian(r, u_all))])
    return full, grad, jac


def _position_jacobian(scales, d_v, d_omega, turn):
    """The dense (2N, 2N) Jacobian of the position residuals (``SX``) from the
    per-stage derivatives of :func:`_functions`: row pair k (position k + 1,
    scaled by ``scales[k]``) has ``d_v[j]`` and ``d_omega[j] + sum(turn[j+1..k])``
    in the columns of ``v_j`` and ``omega_j`` for j <= k, zeros after."""
    import casadi as ca

    n = len(scales)
    rows = []
    for k in range(n):
        cols, later = [None] * n, ca.SX.zeros(2, 1)
        for j in range(k, -1, -1):
            cols[j] = ca.horzcat(d_v[j], d_omega[j] + later)
            later = later + turn[j]
        block = ca.horzcat(*cols[: k + 1], ca.SX.zeros(2, 2 * (n - k - 1)))
        rows.append(scales[k] * block)
    return ca.densify(ca.vertcat(*rows))


def compiled(functions):
    """``functions`` (CasADi functions) compiled to one shared library,
    once per machine and content, and loaded back; ``None`` when no C
    compiler or private folder is available (the caller keeps the VM).

    The C source is CasADi's own code generation of ``functions`` (their
    names are fixed in this module; numbers come from the shape); the
    library is named after the SHA-256 of that source and kept in the JIT
    folder of :mod:`mpsensor._casadi` (``mpsensor-jit-<uid>``, mode 0700,
    never ``TMPDIR``), so later processes load it without compiling.  The
    compiler is run by absolute path (:data:`~mpsensor._casadi.JIT_COMPILER_PATHS`)
    with an argument list, no shell, and no text from the environment or the
    caller (its environment is the constant :data:`_COMPILER_ENV`); a
    library is loaded only if it is a regular file owned by this user and
    writable by nobody else.
    """
    import casadi as ca

    folder = _jit_dir()
    compiler = next((c for c in JIT_COMPILER_PATHS if os.access(c, os.X_OK)), None)
    if folder is None or compiler is None:
        return None
    gen = ca.CodeGenerator("mpsensor_mpc_gn", {"with_header": False})
    for fn in functions:
        gen.add(fn)
    source = gen.dump()
    # the library's name: its source and compiler flags (a change of either rebuilds)
    digest = hashlib.sha256("\0".join([source, *_FLAGS]).encode()).hexdigest()[:24]
    lib = os.path.join(folder, f"mpsensor_mpc_gn_{digest}.so")
    if not _trusted_file(lib):
        tmp = os.path.join(folder, f"mpsensor_mpc_gn_{digest}_{os.getpid()}")
        with open(tmp + ".c", "w") as fh:
            fh.write(source)
        cmd = [compiler, *_FLAGS, "-o", tmp + ".so", tmp + ".c"]
        try:
            subprocess.run(cmd, check=True, capture_output=True, env=_COMPILER_ENV, timeout=300)
            os.replace(tmp + ".so", lib)
        except (OSError, subprocess.SubprocessError):
            return None
        finally:
            for leftover in (tmp + ".c", tmp + ".so"):
                if os.path.exists(leftover):
                    os.remove(leftover)
        if not _trusted_file(lib):
            return None
    return [ca.external(fn.name(), lib) for fn in functions]


def _trusted_file(path: str) -> bool:
    """A regular file (not a link) owned by this user, writable by nobody else."""
    try:
        st = os.lstat(path)
    except OSError:
        return False
    return stat.S_ISREG(st.st_mode) and st.st_uid == os.getuid() and not st.st_mode & 0o022


def _dposv():
    """LAPACK's ``dposv`` (Cholesky solve), imported on first use."""
    global _DPOSV
    if _DPOSV is None:
        from scipy.linalg.lapack import dposv

        _DPOSV = dposv
    return _DPOSV


_DPOSV = None


def box_qp(h: np.ndarray, g: np.ndarray, lo: np.ndarray, hi: np.ndarray, max_iter: int = 20):
    """``argmin 0.5 d^T h d + g^T d`` s.t. ``lo <= d <= hi``.

    ``h`` (n, n) symmetric positive definite, ``g``, ``lo``, ``hi`` (n,)
    with ``lo <= 0 <= hi``.  The unconstrained minimizer when it is in the
    box; else a primal-dual active set (Hintermueller, Ito and Kunisch
    2002: fast, but it may cycle when ``h`` is not an M-matrix) for
    ``max_iter`` iterations, then a primal active set (:func:`_primal_box_qp`,
    finite).  Returns ``d`` (n,), or ``None`` when ``h`` is not positive
    definite on a free set or neither settles.
    """
    dposv = _DPOSV or _dposv()
    _, d, info = dposv(h, g)
    if info != 0:
        return None
    d = -d
    if (d >= lo).all() and (d <= hi).all():
        return d
    mu = np.zeros_like(g)  # h d + g + mu = 0; mu > 0 at upper, < 0 at lower bounds
    upper = lower = None
    for _ in range(max_iter):
        new_upper = mu + (d - hi) > 0.0
        new_lower = mu + (d - lo) < 0.0
        if upper is not None and (new_upper == upper).all() and (new_lower == lower).all():
            return d
        upper, lower = new_upper, new_lower
        fixed = upper | lower
        free = ~fixed
        d = hi * upper + lo * lower
        if free.any():
            rhs = g[free] + h[np.ix_(free, fixed)] @ d[fixed]
            _, sub, info = dposv(h[np.ix_(free, free)], rhs)
            if info != 0:
                return None
            d[free] = -sub
        mu = -(h @ d + g)
        mu[free] = 0.0
    return _primal_box_qp(h, g, lo, hi, 4 * len(g) + 10)


def _primal_box_qp(h, g, lo, hi, max_iter):
    """The box QP of :func:`box_qp` by a primal active set from ``d = 0``
    (Nocedal and Wright, Algorithm 16.3): the cost decreases at every step."""
    dposv = _DPOSV or _dposv()
    n = len(g)
    d = np.zeros(n)
    side = np.zeros(n, dtype=np.int8)  # -1 at lo, +1 at hi (the working set), 0 free
    for _ in range(max_iter):
        grad = h @ d + g
        free = side == 0
        step = np.zeros(n)
        if free.any():
            _, sub, info = dposv(h[np.ix_(free, free)], grad[free])
            if info != 0:
                return None
            step[free] = -sub
        if np.abs(step).max() <= 1e-14 * (1.0 + np.abs(d).max()):
            mult = grad * -side  # >= 0 at an optimum (outward gradient at a bound)
            worst = int(np.argmin(mult))
            if side[worst] == 0 or mult[worst] >= 0.0:
                return d
            side[worst] = 0
            continue
        with np.errstate(divide="ignore", invalid="ignore"):
            room = np.where(step > 0, (hi - d) / step, np.where(step < 0, (lo - d) / step, np.inf))
        room[~free] = np.inf
        block = int(np.argmin(room))
        alpha = min(1.0, float(room[block]))
        d += alpha * step
        if alpha < 1.0:
            side[block] = 1 if step[block] > 0 else -1
            d[block] = hi[block] if step[block] > 0 else lo[block]
    return None


class CondensedGN:
    r"""The Gauss-Newton solver of one MPC shape (horizon, dt, weights).

    Built once per shape (:func:`get_gn`) and shared by the MPCs of that
    shape; its buffers are overwritten by every call (not thread-safe, like
    the rest of the MPC).

    Only the position residuals' Jacobian changes with ``U``: the control
    residuals are linear, and the two heading residuals of a stage have
    Jacobian rows :math:`s_h(-\sin\theta_k, \cos\theta_k)\,
    \partial\theta_k/\partial U` whose Gauss-Newton product
    :math:`s_h^2\, a_k a_k^T` (:math:`a_k = \partial\theta_k/\partial U`, constant) does
    not depend on :math:`\theta_k`.  So the Gauss-Newton matrix is
    ``J_p^T J_p + C`` with ``C`` computed once (:attr:`constant`).
    """

    def __init__(self, horizon: int, dt: float, weights: MPCWeights, jit: bool = False) -> None:
        n = horizon
        self.horizon = n
        full, grad, jac = _functions(horizon, dt, weights)
        fns = compiled([full, grad]) if jit else None
        self.jit = fns is not None
        if fns is not None:
            full, grad = fns
        self._fns = (full, grad)  # the buffers below point into these
        self.n_p = int(full.size1_in(1))
        self.u = np.zeros(NU * n)
        self.p = np.zeros(self.n_p)
        self.g = np.zeros(NU * n)
        self.jpt = np.zeros((NU * n, NU * n))  # column-major J_p == row-major J_p^T
        self.x = np.zeros((n, NX))  # column-major (3, N) == row-major (N, 3)
        self.lo, self.hi = np.zeros(NU * n), np.zeros(NU * n)
        self.kkt = np.zeros(1)
        self._full = self._buffer(full, (self.u, self.p), (self.g, self.jpt))
        args = (self.u, self.p, self.lo, self.hi)
        self._grad = self._buffer(grad, args, (self.kkt, self.x))
        # C = J_rest^T J_rest, at any U (here 0.1 rad/s turns, so that no sine vanishes)
        j_all = np.array(jac(np.tile([0.5, 0.1], n), np.zeros(self.n_p)))
        rest = j_all[NU * n :]
        self.constant = rest.T @ rest

    @staticmethod
    def _buffer(fn, args, results):
        buf, call = fn.buffer()
        for i, a in enumerate(args):
            buf.set_arg(i, memoryview(a))
        for i, a in enumerate(results):
            buf.set_res(i, memoryview(a))
        return buf, call

    def solve(self, u0, p, lo, hi, tol=1e-6, max_iter=10):
        """Minimize from ``u0`` (2N,) with parameters ``p`` (n_p,) and bounds
        ``lo``, ``hi`` (2N,).

        Returns ``(U (N, 2), X (N, 3), iterations)`` (copies; ``X`` relative
        to the same origin as ``p``) once the projected gradient of the cost
        is below ``tol`` in every component, or ``None``.
        """
        u = self.u
        np.minimum(np.maximum(u0, lo), hi, out=u)
        self.p[:] = p
        self.lo[:], self.hi[:] = lo, hi
        call, check, kkt = self._full[1], self._grad[1], self.kkt
        call()
        jpt = self.jpt
        for it in range(max_iter):
            h = jpt @ jpt.T
            h += self.constant
            d = box_qp(h, self.g, lo - u, hi - u)
            if d is None:
                return None
            u += d
            np.minimum(np.maximum(u, lo), hi, out=u)  # rounding of d = hi - u
            check()
            if kkt[0] <= tol:  # False for NaN
                return u.reshape(-1, NU).copy(), self.x.copy(), it + 1
            call()  # the next linearization
        return None


def get_gn(horizon: int, dt: float, weights: MPCWeights, jit: bool = False) -> CondensedGN:
    """Built once per shape (:func:`mpsensor._casadi.build_once`); ``jit``:
    its functions compiled (:func:`compiled`, cached on disk)."""
    key = (horizon, dt, weights, jit)
    return build_once("mpc_gn", key, lambda: CondensedGN(horizon, dt, weights, jit))
