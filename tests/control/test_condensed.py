"""The condensed Gauss-Newton solver of the MPC (``solver="gn"``, issue 23).

Its box QP is checked against CasADi's own QP solver, its Gauss-Newton
matrix against the full Jacobian, its steps against ``sqpmethod`` on the
same problems, its fallback to ``sqpmethod`` (corridors, iteration limits)
and its compiled functions against the virtual machine's floats.
"""

from __future__ import annotations

import os
import stat

import casadi as ca
import numpy as np
import pytest

from mpsensor import _casadi
from mpsensor.control import UnicycleMPC, condensed, trajectory_from_waypoints, unicycle_step
from mpsensor.control.condensed import CondensedGN, _functions, box_qp, compiled, get_gn
from mpsensor.control.records import FEASIBILITY_TOL, MPCSolver, MPCWeights
from mpsensor.status import Status

WAYPOINTS = np.array([[0.5, 0.5], [6.0, 0.5], [6.0, 4.0], [2.0, 4.0]])


def _qp_reference(h, g, lo, hi):
    """The same box QP by CasADi's ``qrqp`` (an independent active-set code)."""
    n = len(g)
    qp = {"h": ca.Sparsity.dense(n, n), "a": ca.Sparsity(0, n)}
    solver = ca.conic("ref", "qrqp", qp, {"print_iter": False, "print_header": False})
    sol = solver(h=h, g=g, lbx=lo, ubx=hi, lba=np.zeros(0), uba=np.zeros(0))
    return np.array(sol["x"]).ravel()


@pytest.mark.parametrize("seed", range(12))
def test_box_qp_matches_an_independent_qp_solver(seed):
    rng = np.random.default_rng(seed)
    n = 12
    a = rng.normal(size=(2 * n, n))
    h = a.T @ a + 0.1 * np.eye(n)
    g = rng.normal(0.0, 3.0 if seed % 2 else 0.3, n)  # many or few active bounds
    lo, hi = -rng.uniform(0.0, 1.0, n), rng.uniform(0.0, 1.0, n)
    lo[0] = 0.0  # a bound at the current point, as v = 0 is
    d = box_qp(h, g, lo, hi)
    assert d is not None
    np.testing.assert_allclose(d, _qp_reference(h, g, lo, hi), rtol=0, atol=1e-9)
    assert np.all(d >= lo) and np.all(d <= hi)


def test_box_qp_refuses_an_indefinite_matrix():
    h = np.diag([1.0, -1.0])
    assert box_qp(h, np.ones(2), -np.ones(2), np.ones(2)) is None


def test_gauss_newton_matrix_is_the_full_jacobians_product():
    n, w = 6, MPCWeights(heading=2.0, terminal=3.0)
    gn = CondensedGN(n, 0.1, w)
    jac = _functions(n, 0.1, w)[2]
    rng = np.random.default_rng(1)
    for _ in range(5):
        gn.u[:] = rng.normal(0.5, 0.8, 2 * n)
        gn.p[:] = rng.normal(0.0, 1.0, gn.n_p)
        gn._full[1]()
        j = np.array(jac(gn.u, gn.p))
        np.testing.assert_allclose(gn.jpt @ gn.jpt.T + gn.constant, j.T @ j, rtol=0, atol=1e-12)


def _loop(mpc, steps=90, corridor=None, seed=5):
    ref = trajectory_from_waypoints(WAYPOINTS, 0.8, 1.6, dt=0.1)
    rng = np.random.default_rng(seed)
    x = ref.states[0] + np.array([-0.1, -0.25, 0.6])
    out = []
    for j in range(steps):
        window = ref.window(j * 0.1, mpc.horizon, 0.1)
        spec = corridor(window) if corridor else None
        res = mpc.step(x, window, spec)
        out.append((x, window, spec, res))
        x = unicycle_step(x, res.control, 0.1) + rng.normal(0.0, [0.005, 0.005, 0.01])
    return out


def test_gn_steps_solve_the_same_problem_as_sqp():
    """On the states of a closed loop, both solvers' plans agree (same minimizer)."""
    gn = UnicycleMPC(1.0, 2.0, 20, 0.1, solver="gn")
    sqp = UnicycleMPC(1.0, 2.0, 20, 0.1, solver="sqp")
    cold = UnicycleMPC(1.0, 2.0, 20, 0.1, solver="gn", warm_start=False)
    kinds = []
    for x, window, _, res in _loop(gn):
        ref, other = sqp.step(x, window), cold.step(x, window)
        assert res.status is Status.OPTIMAL and ref.status is Status.OPTIMAL
        # measured: 1.3e-6 (controls) and 2.3e-7 m apart; 2.2e-6 from the reference start
        np.testing.assert_allclose(res.planned_controls, ref.planned_controls, atol=5e-6)
        np.testing.assert_allclose(res.predicted, ref.predicted, atol=1e-6)
        np.testing.assert_allclose(res.planned_controls, other.planned_controls, atol=5e-6)
        kinds.append(res.message.split(":")[0])
    assert kinds.count("gn") >= 85  # sqpmethod solved the others (cold first steps)


def test_gn_closed_loop_tracks_as_sqp():
    err = {}
    for solver in ("gn", "sqp"):
        run = _loop(UnicycleMPC(1.0, 2.0, 20, 0.1, solver=solver), steps=60)
        err[solver] = [r.control for *_, r in run]
    np.testing.assert_allclose(err["gn"], err["sqp"], atol=5e-6)


A_BOX = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
RECTS = [  # the channel's legs; the first one's ceiling 1 cm above the reference (y = 0.5 m)
    (A_BOX, np.array([6.5, -0.0, 0.51, 0.0])),
    (A_BOX, np.array([6.5, -5.5, 4.5, 0.0])),
    (A_BOX, np.array([6.5, -1.5, 4.5, -3.5])),
]


def _narrow(window):
    out = []
    for p in window[1:, :2]:
        j = next((j for j in (2, 1, 0) if np.all(RECTS[j][0] @ p <= RECTS[j][1] + 1e-12)), 0)
        out.append(RECTS[j])
    return out


def test_gn_leaves_corridor_steps_to_sqp_and_keeps_the_corridor():
    mpc = UnicycleMPC(1.0, 2.0, 20, 0.1, solver="gn", corridor_halfplanes=6)
    kinds = set()
    for _, _, spec, res in _loop(mpc, steps=60, corridor=_narrow):
        assert res.status.ok
        for (a, b), q in zip(spec, res.predicted[1:, :2], strict=True):
            assert np.all(a @ q <= b + FEASIBILITY_TOL)  # sqpmethod's own acceptance
            if res.message.startswith("gn"):
                assert np.all(a @ q <= b)
        kinds.add(res.message.split(":")[0])
    assert kinds == {"gn", "sqp"}  # both solved steps


def test_gn_iteration_limit_zero_falls_back_like_sqp():
    mpc = UnicycleMPC(1.0, 2.0, 10, 0.1, solver="gn", max_iter=0)
    ref = trajectory_from_waypoints(WAYPOINTS, 0.8, 1.6, dt=0.1)
    res = mpc.step(ref.states[0] + 0.2, ref.window(0.0, 10, 0.1))
    assert res.status is Status.LIMIT_REACHED and res.fallback != "none"
    assert res.stats.solver == MPCSolver.GN


# ---------------------------------------------------------------- compiled once, cached


@pytest.fixture
def runs(monkeypatch):
    """The compiler runs of ``compiled`` (the real ones), recorded."""
    calls = []
    real = condensed.subprocess.run

    def run(cmd, **kwargs):
        calls.append((cmd, kwargs))
        return real(cmd, **kwargs)

    monkeypatch.setattr(condensed.subprocess, "run", run)
    return calls


def _compiler():
    if not any(os.access(c, os.X_OK) for c in _casadi.JIT_COMPILER_PATHS):
        pytest.skip("no C compiler here")


@pytest.fixture
def folder(tmp_path, monkeypatch):
    """A private JIT folder of this test's own."""
    out = tmp_path / "jit"
    out.mkdir(mode=0o700)
    monkeypatch.setattr(condensed, "_jit_dir", lambda: str(out))
    return out


def test_compiled_functions_give_the_vms_floats_and_are_built_once(runs, folder):
    _compiler()
    n, w = 3, MPCWeights(position=7.0)
    _casadi.clear_cache("mpc_gn")
    vm, jit = CondensedGN(n, 0.1, w), get_gn(n, 0.1, w, jit=True)
    assert jit.jit and not vm.jit
    rng = np.random.default_rng(2)
    for _ in range(3):
        vm.u[:], vm.p[:] = rng.normal(0.5, 0.5, 2 * n), rng.normal(0.0, 1.0, vm.n_p)
        jit.u[:], jit.p[:] = vm.u, vm.p
        for gn in (vm, jit):
            gn._full[1]()
        np.testing.assert_array_equal(jit.jpt, vm.jpt)
        np.testing.assert_array_equal(jit.g, vm.g)
    ((cmd, kwargs),) = runs  # an argument list by absolute path, no shell, fixed environment
    assert isinstance(cmd, list) and cmd[0] in _casadi.JIT_COMPILER_PATHS
    assert not kwargs.get("shell") and kwargs["env"] == condensed._COMPILER_ENV
    assert {os.path.dirname(a) for a in cmd if a.startswith("/") and a != cmd[0]} == {str(folder)}
    runs.clear()
    assert compiled(_functions(n, 0.1, w)[:2]) is not None and runs == []  # loaded, not compiled
    (lib,) = folder.glob("*.so")
    assert stat.S_IMODE(lib.stat().st_mode) & 0o022 == 0
    assert sorted(p.suffix for p in folder.iterdir()) == [".so"]  # no source left
    _casadi.clear_cache("mpc_gn")


def test_a_library_others_can_write_is_not_loaded(runs, folder):
    _compiler()
    fns = _functions(2, 0.1, MPCWeights())[:2]
    assert compiled(fns) is not None and len(runs) == 1
    (lib,) = folder.glob("*.so")
    lib.chmod(0o666)
    assert compiled(fns) is not None and len(runs) == 2  # compiled again, not loaded
    assert stat.S_IMODE(lib.stat().st_mode) & 0o022 == 0


def test_no_compiler_or_folder_keeps_the_vm(monkeypatch):
    monkeypatch.setattr(condensed, "_jit_dir", lambda: None)
    assert compiled(_functions(2, 0.1, MPCWeights())[:2]) is None
    gn = CondensedGN(2, 0.1, MPCWeights(), jit=True)
    assert not gn.jit


def test_hand_written_position_jacobian_is_the_ad_one():
    n, w = 7, MPCWeights(terminal=4.0)
    gn = CondensedGN(n, 0.1, w)
    jac = _functions(n, 0.1, w)[2]
    rng = np.random.default_rng(4)
    for _ in range(5):
        gn.u[:] = rng.normal(0.5, 1.0, 2 * n)
        gn.u[1::2] *= rng.integers(0, 2, n)  # some omega exactly 0
        gn.p[:] = rng.normal(0.0, 1.0, gn.n_p)
        gn._full[1]()
        j = np.array(jac(gn.u, gn.p))  # CasADi's AD of all residuals, positions first
        np.testing.assert_allclose(gn.jpt.T, j[: 2 * n], rtol=0, atol=1e-12)


def test_gn_is_compiled_by_default_and_sqp_is_not(folder):
    """``jit=None`` (default): gn's two functions compiled once per machine and
    shape (its floats are the VM's, above); sqp and ipopt stay in CasADi's VM."""
    _compiler()
    _casadi.clear_cache("mpc_gn")
    assert UnicycleMPC(1.0, 2.0, horizon=4)._gn.jit
    assert not UnicycleMPC(1.0, 2.0, horizon=4, jit=False)._gn.jit
    assert len(list(folder.glob("*.so"))) == 1  # one library for the shape, reused
    sqp = UnicycleMPC(1.0, 2.0, horizon=4, solver="sqp")
    assert sqp._gn is None and len(list(folder.glob("*.so"))) == 1
    _casadi.clear_cache("mpc_gn")
