"""The MPC's fast path (issue 23) changes no value.

The packed solver call (one vector in, one out, bounds built inside) must
return what the plain ``nlpsol`` call returns, floats and statuses, for every
solver outcome; and closed loops must track as before the change.
"""

import casadi as ca
import numpy as np
import pytest

from mpsensor.control import UnicycleMPC, trajectory_from_waypoints, unicycle_step
from mpsensor.control.inputs import controls_from_states, step_inputs, unwrap
from mpsensor.control.nlp import STAGE, get_nlp, step_raw
from mpsensor.control.records import MPCSolver, MPCWeights
from mpsensor.status import Status, from_nlpsol

WAYPOINTS = np.array([[0.5, 0.5], [6.0, 0.5], [6.0, 4.0], [2.0, 4.0]])
A_BOX = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
RECTS = [
    (A_BOX, np.array([6.5, -0.0, 0.56, 0.0])),
    (A_BOX, np.array([6.5, -5.5, 4.5, 0.0])),
    (A_BOX, np.array([6.5, -1.5, 4.5, -3.5])),
]


def _corridor(window):
    out = []
    for p in window[1:, :2]:
        j = next((j for j in (2, 1, 0) if np.all(RECTS[j][0] @ p <= RECTS[j][1] + 1e-12)), 0)
        out.append(RECTS[j])
    return out


# ---------------------------------------------------------------- the packed call


def _plain_call(nlp, w0, p, limits, ubg, duals):
    """The solver called the way it was before the packed call."""
    n = nlp.horizon
    lbx = np.tile([0.0, -limits[1], -np.inf, -np.inf, -np.inf], n)
    ubx = np.tile([limits[0], limits[1], np.inf, np.inf, np.inf], n)
    args = {"x0": w0, "p": p, "lbx": lbx, "ubx": ubx, "lbg": nlp.lbg, "ubg": ubg}
    fn = nlp.cold
    if duals is not None:
        args["lam_x0"], args["lam_g0"] = duals
        fn = nlp.warm
    sol = fn.call({k: ca.DM(v) for k, v in args.items()})
    out = [np.array(sol[k].nonzeros()) for k in ("x", "lam_x", "lam_g")]
    return out, fn.stats()


@pytest.mark.parametrize(
    ("solver", "max_iter", "corridor", "expected"),
    [
        ("sqp", 50, None, Status.OPTIMAL),
        ("sqp", 0, None, Status.LIMIT_REACHED),
        ("sqp", 50, "infeasible", None),
        ("ipopt", 100, None, Status.OPTIMAL),
        ("ipopt", 1, None, Status.LIMIT_REACHED),
    ],
)
def test_packed_call_returns_what_the_plain_call_returns(solver, max_iter, corridor, expected):
    n, m = 8, 4
    key = "ipopt.max_iter" if solver == "ipopt" else "max_iter"
    nlp = get_nlp(n, 0.1, MPCWeights(), m, MPCSolver(solver), {key: max_iter}, False)
    rng = np.random.default_rng(3)
    w0 = rng.normal(0.0, 0.3, n * STAGE)
    p = np.concatenate([[0.0, 0.0, 0.1], rng.normal(0.0, 0.5, nlp.n_p - 3)])
    ubg = np.zeros((n, 3 + m))
    ubg[:, 3:] = np.inf
    if corridor == "infeasible":  # x_k <= -1 and -x_k <= -1 at once
        normals = np.zeros((n, m, 2))
        normals[:, 0, 0], normals[:, 1, 0] = 1.0, -1.0
        p[5 + 5 * n :] = normals.transpose(0, 2, 1).ravel()  # after x0, ref, uref, uprev
        ubg[:, 3], ubg[:, 4] = -1.0, -1.0
    ubg = ubg.ravel()
    limits = np.array([1.0, 2.0])
    for duals in (None, (rng.normal(0.0, 0.1, nlp.n_w), rng.normal(0.0, 0.1, nlp.n_g))):
        args = (w0, p, limits, ubg) + (() if duals is None else duals)
        w, lam_x, lam_g, stats = nlp.solve(*args)
        (w_ref, lx_ref, lg_ref), stats_ref = _plain_call(nlp, w0, p, limits, ubg, duals)
        np.testing.assert_array_equal(w, w_ref)
        np.testing.assert_array_equal(lam_x, lx_ref)
        np.testing.assert_array_equal(lam_g, lg_ref)
        for k in ("return_status", "success", "iter_count"):
            assert stats[k] == stats_ref[k]
        status = from_nlpsol(solver, stats)
        assert status == from_nlpsol(solver, stats_ref)
        if expected is not None:
            assert status == expected
        else:  # the solver gives up; UnicycleMPC.step's feasibility check rejects it
            assert status is not Status.OPTIMAL, stats["return_status"]


# ---------------------------------------------------------------- the numpy helpers


def _unwrap_before(theta):
    """The unwrap of the implementation before issue 23 (numpy's diff, round, cumsum)."""
    d = np.diff(theta)
    d -= 2.0 * np.pi * np.round(d / (2.0 * np.pi))
    return np.concatenate([[theta[0]], theta[0] + np.cumsum(d)])


def test_lean_helpers_give_numpys_floats():
    rng = np.random.default_rng(7)
    for i in range(50):
        w = np.cumsum(rng.normal(0.0, 0.1, (21, 3)), axis=0)
        w[:, 2] *= 30.0
        if i % 3 == 0:
            w[5:9, 2] = w[5, 2]  # omega = 0 exactly: sinc's special case
        th = _unwrap_before(w[:, 2])
        np.testing.assert_array_equal(unwrap(w[:, 2]), th)
        np.testing.assert_allclose(th, np.unwrap(w[:, 2]), rtol=0, atol=1e-12)
        omega = np.diff(_unwrap_before(th)) / 0.1  # controls_from_states unwraps again
        chord = np.linalg.norm(np.diff(w[:, :2], axis=0), axis=1)
        v = chord / (0.1 * np.sinc(0.5 * omega * 0.1 / np.pi))
        ref = w.copy()
        ref[:, 2] = th
        np.testing.assert_array_equal(controls_from_states(ref, 0.1), np.column_stack([v, omega]))
        lo, hi = np.array([0.0, -2.0]), np.array([1.0, 2.0])
        _, _, uref = step_inputs(w[0], w, None, 20, 0.1, (lo, hi))
        np.testing.assert_array_equal(uref, np.clip(np.column_stack([v, omega]), lo, hi))
        u = rng.normal(0.0, 1.0, (20, 2))
        u[::4, 1] = 0.0
        half = 0.05 * u[:, 1]
        chord = 0.1 * u[:, 0] * np.sinc(half / np.pi)
        mid = w[:20, 2] + half
        expected = np.column_stack(
            [w[:20, 0] + chord * np.cos(mid), w[:20, 1] + chord * np.sin(mid), w[:20, 2] + 2 * half]
        )
        np.testing.assert_array_equal(step_raw(w[:20], u, 0.1), expected)


# ---------------------------------------------------------------- closed loops unchanged

# rms and max position error (m) and the final state of 90 closed-loop steps,
# computed with the implementation before issue 23's changes (commit 22df380)
BEFORE = {
    ("sqp", False): (0.03776729899341199, 0.22570726732778684, [5.9927940706376015, 2.408312286625274, 1.5897030991416128]),  # noqa: E501
    ("sqp", True): (0.037767298993411975, 0.2257072673277868, [5.9927940706376015, 2.408312286625274, 1.5897030991416128]),  # noqa: E501
    ("ipopt", False): (0.03776737484867536, 0.22570727051602607, [5.992794069894131, 2.4083122881733154, 1.589703100115313]),  # noqa: E501
}  # fmt: skip


@pytest.mark.parametrize(("solver", "corridor"), list(BEFORE))
def test_closed_loop_tracks_as_before(solver, corridor):
    ref = trajectory_from_waypoints(WAYPOINTS, 0.8, 1.6, dt=0.1)
    mpc = UnicycleMPC(1.0, 2.0, 20, 0.1, corridor_halfplanes=6 if corridor else None, solver=solver)
    rng = np.random.default_rng(5)
    x = ref.states[0] + np.array([-0.1, -0.25, 0.6])
    err = []
    for j in range(90):
        window = ref.window(j * 0.1, 20, 0.1)
        spec = _corridor(window) if corridor else None
        res = mpc.step(x, window, spec)
        assert res.status is Status.OPTIMAL
        if corridor:  # every predicted position in its rectangle
            for (a, b), q in zip(spec, res.predicted[1:, :2], strict=True):
                assert np.all(a @ q <= b + 1e-6)
        x = unicycle_step(x, res.control, 0.1) + rng.normal(0.0, [0.005, 0.005, 0.01])
        err.append(np.linalg.norm(x[:2] - ref.sample((j + 1) * 0.1)[:2]))
    rms, worst, final = BEFORE[(solver, corridor)]
    # bit-identical on this machine; the tolerance allows other BLAS/libm builds
    assert np.sqrt(np.mean(np.square(err))) == pytest.approx(rms, rel=1e-9)
    assert max(err) == pytest.approx(worst, rel=1e-9)
    np.testing.assert_allclose(x, final, rtol=0, atol=1e-9)
