"""Tests of mpsensor.control (unicycle model, references, tracking MPC).

Independent references: a fine fixed-step RK4 integration of eq. (2.1);
closed-form straight-line and circle references; shapely for the polyline
and corridor geometry; hand-written rectangle half-planes.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
import shapely

from mpsensor.control import (
    MPCFallback,
    MPCSolver,
    MPCWeights,
    Reference,
    TrackingResult,
    UnicycleMPC,
    collides,
    collision_safe_reference,
    simulate_tracking,
    trajectory_from_waypoints,
    unicycle_step,
)
from mpsensor.errors import InvalidArgumentError
from mpsensor.scenario import Obstacle, Platform, Workspace
from mpsensor.status import SolverResult, Status

V_MAX, OMEGA_MAX, DT, N = 1.0, 2.0, 0.1, 20


# ---------------------------------------------------------------- helpers


def _rhs(s, u):
    return np.stack([u[..., 0] * np.cos(s[..., 2]), u[..., 0] * np.sin(s[..., 2]), u[..., 1]], -1)


def _rk4(state, control, duration, substeps):
    """Fine fixed-step RK4 of (2.1) with constant controls (vectorized)."""
    s = np.array(state, dtype=float)
    u = np.asarray(control, dtype=float)
    h = duration / substeps
    for _ in range(substeps):
        k1 = _rhs(s, u)
        k2 = _rhs(s + 0.5 * h * k1, u)
        k3 = _rhs(s + 0.5 * h * k2, u)
        k4 = _rhs(s + h * k3, u)
        s = s + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return s


def _rect(xmin, ymin, xmax, ymax):
    """Half-planes A p <= b of an axis-aligned rectangle (written by hand)."""
    a = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    return a, np.array([xmax, -xmin, ymax, -ymin])


def _line_reference(speed=0.8, duration=8.0):
    t = np.arange(0.0, duration + 1e-9, 0.05)
    states = np.column_stack([speed * t, np.zeros_like(t), np.zeros_like(t)])
    controls = np.column_stack([np.full_like(t, speed), np.zeros_like(t)])
    return Reference(t, states, controls)


def _circle_reference(radius=1.0, speed=0.8, duration=10.0):
    t = np.arange(0.0, duration + 1e-9, 0.05)
    w = speed / radius
    states = np.column_stack(
        [radius * np.sin(w * t), radius * (1.0 - np.cos(w * t)), w * t]
    )  # counter-clockwise around (0, radius), starting at the origin heading +x
    controls = np.column_stack([np.full_like(t, speed), np.full_like(t, w)])
    return Reference(t, states, controls)


L_WAYPOINTS = np.array([[0.5, 0.5], [3.5, 0.5], [3.5, 3.5]])  # channel through two rectangles
RECT_1 = (0.0, 0.0, 4.0, 1.0)
RECT_2 = (3.0, 0.0, 4.0, 4.0)


def _assert_bounds(controls, v_max=V_MAX, omega_max=OMEGA_MAX):
    assert np.all(controls[:, 0] >= 0.0)
    assert np.all(controls[:, 0] <= v_max)
    assert np.all(np.abs(controls[:, 1]) <= omega_max)


# ---------------------------------------------------------------- model


def test_unicycle_step_matches_fine_rk4():
    rng = np.random.default_rng(1)
    states = np.column_stack(
        [rng.uniform(-5, 5, 64), rng.uniform(-5, 5, 64), rng.uniform(-7, 7, 64)]
    )
    controls = np.column_stack([rng.uniform(0, 2, 64), rng.uniform(-3, 3, 64)])
    controls[:8, 1] = 0.0  # straight lines
    controls[8:16, 1] = rng.uniform(-1e-9, 1e-9, 8)  # nearly straight
    for dt in (0.1, 0.7):
        exact = unicycle_step(states, controls, dt)
        ref = _rk4(states, controls, dt, 400)
        assert exact.shape == (64, 3)
        np.testing.assert_allclose(exact, ref, atol=1e-11, rtol=0)


def test_unicycle_step_closed_forms_and_broadcasting():
    # a full circle returns to the start; a half circle ends 2 v/omega to the side
    s0 = np.array([1.0, 2.0, 0.3])
    full = unicycle_step(s0, [0.5, 1.0], 2 * math.pi)
    np.testing.assert_allclose(full[:2], s0[:2], atol=1e-13)
    assert full[2] == pytest.approx(0.3 + 2 * math.pi)
    half = unicycle_step([0.0, 0.0, 0.0], [1.0, 0.5], math.pi / 0.5)
    np.testing.assert_allclose(half, [0.0, 4.0, math.pi], atol=1e-13)
    straight = unicycle_step([0.0, 0.0, math.pi / 3], [2.0, 0.0], 1.5)
    np.testing.assert_allclose(straight[:2], [1.5, 1.5 * math.sqrt(3)], atol=1e-14)
    # shapes broadcast: (5, 1, 3) states with (4, 2) controls
    out = unicycle_step(np.zeros((5, 1, 3)), np.ones((4, 2)), 0.2)
    assert out.shape == (5, 4, 3)
    with pytest.raises(ValueError, match="state"):
        unicycle_step([0.0, 0.0], [1.0, 0.0], 0.1)
    with pytest.raises(ValueError, match="control"):
        unicycle_step([0.0, 0.0, 0.0], [1.0], 0.1)


# ---------------------------------------------------------------- references


def test_reference_sample_unwraps_heading_and_clamps():
    ref = Reference([0.0, 1.0], [[0.0, 0.0, 3.0], [1.0, 0.0, -3.0]], [[1.0, 0.0], [0.0, 0.0]])
    mid = ref.sample(0.5)
    assert mid[0] == pytest.approx(0.5)
    # the short way from 3 to -3 rad crosses pi, not 0
    assert math.cos(mid[2]) == pytest.approx(-1.0, abs=1e-12)
    np.testing.assert_allclose(ref.sample([-1.0, 5.0])[:, 0], [0.0, 1.0])
    np.testing.assert_allclose(ref.sample_controls([0.2, 1.0, 9.0]), [[1, 0], [0, 0], [0, 0]])
    assert ref.window(0.0, 4, 0.25).shape == (5, 3)
    with pytest.raises(ValueError, match="increasing"):
        Reference([0.0, 0.0], np.zeros((2, 3)), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="states"):
        Reference([0.0, 1.0], np.zeros((2, 2)), np.zeros((2, 2)))


WAYPOINT_SETS = {
    "L": L_WAYPOINTS,
    "zigzag": np.array([[0, 0], [2, 0], [2.3, 1.0], [4.0, 1.2], [4.1, 3.0], [1.0, 3.2]]),
    "short_segments": np.array([[0, 0], [1.0, 0], [1.0, 0.15], [0.0, 0.15], [0.0, 1.0]]),
    "reversal": np.array([[0, 0], [2.0, 0.0], [1.0, 0.0]]),
    "duplicates": np.array([[0, 0], [0, 0], [1.0, 1.0], [1.0, 1.0], [2.0, 0.5]]),
}


def _fillet_deviation(w, rho):
    """Largest distance from the polyline of a fillet of radius rho (bound)."""
    seg = np.diff(w, axis=0)
    seg = seg[np.linalg.norm(seg, axis=1) > 0]
    psi = np.arctan2(seg[:, 1], seg[:, 0])
    turn = np.abs((np.diff(psi) + np.pi) % (2 * np.pi) - np.pi)
    turn = turn[turn < np.pi - 1e-9]
    return float(np.max(rho * (1 / np.cos(turn / 2) - 1), initial=0.0))


@pytest.mark.parametrize("name", list(WAYPOINT_SETS))
@pytest.mark.parametrize("start_heading", [None, 2.5])
def test_trajectory_from_waypoints(name, start_heading):
    w = WAYPOINT_SETS[name]
    v_max, omega_max, v_ref, dt = 1.0, 1.5, 0.8, 0.1
    ref = trajectory_from_waypoints(
        w, v_max, omega_max, dt=dt, start_heading=start_heading, v_ref=v_ref
    )
    # limits
    _assert_bounds(ref.controls, v_ref, omega_max * (1 + 1e-12))
    assert np.max(np.diff(ref.times)) <= dt * (1 + 1e-9)
    # its controls integrated independently (fine RK4) reproduce its states
    x = ref.states[0]
    for j in range(len(ref.times) - 1):
        x = _rk4(x, ref.controls[j], ref.times[j + 1] - ref.times[j], 40)
        np.testing.assert_allclose(x, ref.states[j + 1], atol=1e-9)
    # ... and so does the exact step, in one vectorized call
    np.testing.assert_allclose(
        unicycle_step(ref.states[:-1], ref.controls[:-1], np.diff(ref.times)),
        ref.states[1:],
        atol=1e-12,
    )
    np.testing.assert_array_equal(ref.controls[-1], [0.0, 0.0])
    # geometry: from the first to the last waypoint, close to the polyline
    np.testing.assert_allclose(ref.states[0, :2], w[0], atol=1e-12)
    np.testing.assert_allclose(ref.states[-1, :2], w[-1], atol=1e-9)
    poly = shapely.LineString(w)
    bound = _fillet_deviation(w, v_ref / omega_max) + 1e-9
    dist = shapely.distance(shapely.points(ref.states[:, :2]), poly)
    assert np.max(dist) <= bound
    if start_heading is not None:
        assert ref.states[0, 2] == pytest.approx(start_heading)
    # no turning in place except at the start and at reversals
    turning_in_place = (ref.controls[:-1, 0] == 0) & (ref.controls[:-1, 1] != 0)
    if name != "reversal":
        start_turn = ref.times[:-1] < (math.pi / omega_max + 1e-9)
        assert not np.any(turning_in_place & ~start_turn)


def test_trajectory_slows_down_when_the_fillet_does_not_fit():
    w = WAYPOINT_SETS["short_segments"]  # a 0.15 m segment between two right angles
    ref = trajectory_from_waypoints(w, 1.0, 1.0, dt=0.1)  # nominal radius 1 m
    arcs = ref.controls[:-1][ref.controls[:-1, 1] != 0]
    assert np.all(arcs[:, 0] > 0)
    assert np.min(arcs[:, 0]) <= 0.075 + 1e-12  # radius <= half the short segment
    assert np.max(ref.controls[:, 0]) == pytest.approx(1.0)


def test_trajectory_single_waypoint_and_errors():
    ref = trajectory_from_waypoints([[1.0, 2.0], [1.0, 2.0]], 1.0, 1.0, dt=0.1)
    assert ref.states.shape == (1, 3)
    with pytest.raises(ValueError, match="v_ref"):
        trajectory_from_waypoints(L_WAYPOINTS, 1.0, 1.0, dt=0.1, v_ref=2.0)
    with pytest.raises(ValueError, match="omega_max"):
        trajectory_from_waypoints(L_WAYPOINTS, 1.0, 0.0, dt=0.1)


# ---------------------------------------------------------------- MPC tracking


@pytest.fixture(scope="module")
def mpc():
    return UnicycleMPC(V_MAX, OMEGA_MAX, horizon=N, dt=DT)


def test_tracks_straight_line(mpc):
    ref = _line_reference()
    res = simulate_tracking(mpc, ref, [0.0, 0.3, 0.0])
    assert res.failures == 0 and all(s.ok for s in res.statuses)
    _assert_bounds(res.controls)
    assert res.max_position_error == pytest.approx(0.3)  # the initial offset
    assert res.rms_after(2.0) < 0.01
    # steady state, before the reference stops dead (which the MPC previews
    # and, with its smoothness cost, follows with a few cm of lag)
    middle = (res.times >= 3.0) & (res.times <= ref.t_end - 2.5)
    assert np.max(res.position_errors[middle]) < 1e-3
    assert res.position_errors[-1] < 0.05


def test_tracks_circle(mpc):
    ref = _circle_reference()  # radius 1 m at 0.8 m/s: omega 0.8 rad/s <= 2
    res = simulate_tracking(mpc, ref, [-0.2, 0.1, 0.3])
    assert res.failures == 0
    _assert_bounds(res.controls)
    assert res.rms_after(3.0) < 0.01
    middle = (res.times >= 3.0) & (res.times <= ref.t_end - 2.5)
    assert np.max(res.position_errors[middle]) < 1e-3
    # on the circle: the distance to its centre stays at the radius
    r = np.linalg.norm(res.states[middle, :2] - [0.0, 1.0], axis=1)
    assert np.max(np.abs(r - 1.0)) < 1e-3


def test_tracks_polyline_through_waypoints(mpc):
    ref = trajectory_from_waypoints(L_WAYPOINTS, 0.8, 1.6, dt=DT)
    res = simulate_tracking(mpc, ref, [0.4, 0.3, 0.4])
    assert res.failures == 0
    _assert_bounds(res.controls)
    assert res.rms_after(2.0) < 0.05
    assert np.linalg.norm(res.states[-1, :2] - L_WAYPOINTS[-1]) < 0.05


def test_heading_wrap_does_not_change_the_control(mpc):
    ref = _circle_reference()
    window = ref.window(1.0, N, DT)
    state = ref.sample(1.0) + [0.05, -0.05, 0.1]
    mpc.reset()
    a = mpc.step(state, window)
    mpc.reset()
    b = mpc.step(state + [0.0, 0.0, 4 * math.pi], window - [0.0, 0.0, 2 * math.pi])
    assert a.status.ok and b.status.ok
    np.testing.assert_allclose(a.control, b.control, atol=1e-7)


def test_predicted_states_follow_the_exact_model(mpc):
    ref = _circle_reference()
    mpc.reset()
    s = mpc.step([0.1, -0.1, 0.2], ref.window(0.0, N, DT))
    assert s.predicted.shape == (N + 1, 3) and s.planned_controls.shape == (N, 2)
    rolled = [s.predicted[0]]
    for k in range(N):
        rolled.append(_rk4(rolled[-1], s.planned_controls[k], DT, 20))
    np.testing.assert_allclose(np.array(rolled), s.predicted, atol=1e-6)


# ---------------------------------------------------------------- corridor


def _corridor_by_reference(t, window, state):
    """Per step: the later rectangle (along the channel) containing the
    reference point, so the switch happens in the overlap."""
    a1, b1 = _rect(*RECT_1)
    a2, b2 = _rect(*RECT_2)
    out = []
    for p in window[1:, :2]:
        out.append((a2, b2) if np.all(a2 @ p <= b2 + 1e-12) else (a1, b1))
    return out


def test_corridor_keeps_positions_in_the_union():
    union = shapely.union(shapely.box(*RECT_1), shapely.box(*RECT_2))
    ref = trajectory_from_waypoints(L_WAYPOINTS, 0.8, 1.6, dt=DT)
    x0 = [0.3, 0.9, 1.2]  # near the upper wall, heading out of the corridor
    free = simulate_tracking(UnicycleMPC(V_MAX, OMEGA_MAX), ref, x0)
    outside = ~shapely.contains_xy(union, free.states[:, 0], free.states[:, 1])
    assert outside.any()  # without the corridor it leaves the channel
    mpc = UnicycleMPC(V_MAX, OMEGA_MAX, corridor_halfplanes=6)  # 4 rows used, 2 padded
    res = simulate_tracking(mpc, ref, x0, corridor=_corridor_by_reference)
    assert res.failures == 0
    _assert_bounds(res.controls)
    inside = shapely.contains_xy(union.buffer(1e-6), res.states[:, 0], res.states[:, 1])
    assert inside.all()
    assert res.rms_after(3.0) < 0.05


def test_corridor_formats_are_equivalent():
    ref = trajectory_from_waypoints(L_WAYPOINTS, 0.8, 1.6, dt=DT)
    a, b = _rect(0.0, 0.0, 4.0, 0.45)  # below the reference (y = 0.5): active
    mpc = UnicycleMPC(V_MAX, OMEGA_MAX, corridor_halfplanes=4, warm_start=False)
    state, window = [0.5, 0.2, 1.2], ref.window(0.0, N, DT)

    def fresh(corridor):  # reset: the previous control enters the smoothness term
        mpc.reset()
        return mpc.step(state, window, corridor)

    assert np.max(fresh(None).predicted[:, 1]) > 0.5  # the free solution
    one = fresh((a, b))
    stacked = fresh((np.repeat(a[None], N, 0), np.repeat(b[None], N, 0)))
    pairs = fresh([(a[:3], b[:3]), *[(a, b)] * (N - 1)])
    for s in (one, stacked, pairs):
        assert s.status.ok
    np.testing.assert_allclose(one.predicted, stacked.predicted, atol=1e-8)
    assert np.max(one.predicted[1:, 1]) == pytest.approx(0.45, abs=1e-6)
    assert np.max(pairs.predicted[2:, 1]) <= 0.45 + 1e-6
    with pytest.raises(ValueError, match="corridor_halfplanes"):
        mpc.step(state, window, (np.zeros((5, 2)), np.ones(5)))
    with pytest.raises(ValueError, match="corridor"):
        UnicycleMPC(V_MAX, OMEGA_MAX).step(state, window, (a, b))


# ---------------------------------------------------------------- failures


def _run(mpc, ref, x, steps, t0=0.0, corridor=None):
    out = []
    for j in range(steps):
        s = mpc.step(x, ref.window(t0 + j * DT, N, DT), corridor)
        x = unicycle_step(x, s.control, DT)
        out.append(s)
    return out, x


def test_fallback_shifts_the_plan_then_stops():
    ref = _circle_reference()
    mpc = UnicycleMPC(V_MAX, OMEGA_MAX)
    ok, x = _run(mpc, ref, np.array([0.1, -0.1, 0.2]), 5)
    assert all(s.status.ok and s.consecutive_failures == 0 for s in ok)
    plan = ok[-1].planned_controls
    mpc.force_failure = N + 2
    failed, x = _run(mpc, ref, x, N + 2, t0=5 * DT)
    for j, s in enumerate(failed, start=1):
        assert s.status == Status.SOLVER_ERROR and not s.status.ok
        assert s.consecutive_failures == j
        if j < N:
            assert s.fallback == "shifted_plan"
            np.testing.assert_array_equal(s.control, plan[j])
        else:
            assert s.fallback == "stop"
            np.testing.assert_array_equal(s.control, [0.0, 0.0])
    # the solver is back: success resets the count
    back, _ = _run(mpc, ref, x, 1, t0=(N + 7) * DT)
    assert back[0].status.ok and back[0].consecutive_failures == 0


def test_real_solver_failures_never_raise(monkeypatch):
    ref = _circle_reference()
    # iteration limit 0 from an off-reference state: LIMIT_REACHED, no plan: stop
    mpc0 = UnicycleMPC(V_MAX, OMEGA_MAX, max_iter=0)
    steps, _ = _run(mpc0, ref, np.array([0.3, -0.2, 0.5]), 3)
    assert [s.status for s in steps] == [Status.LIMIT_REACHED] * 3
    assert [s.consecutive_failures for s in steps] == [1, 2, 3]
    assert all(s.fallback == "stop" and not s.control.any() for s in steps)
    # an infeasible corridor (far away) after a success: the shifted plan is used
    # (sqpmethod's failures: the default "gn" hands such steps to it)
    mpc = UnicycleMPC(V_MAX, OMEGA_MAX, corridor_halfplanes=4, solver="sqp")
    ok, x = _run(mpc, ref, np.array([0.0, 0.0, 0.0]), 2)
    far = _rect(10.0, 10.0, 11.0, 11.0)
    bad, x = _run(mpc, ref, x, 2, t0=2 * DT, corridor=far)
    assert all(not s.status.ok for s in bad)
    assert [s.consecutive_failures for s in bad] == [1, 2]
    np.testing.assert_array_equal(bad[1].control, ok[-1].planned_controls[2])

    # an exception inside the solver call, and a non-finite solution
    def boom(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(mpc._nlp, "solve", boom)
    s = mpc.step(x, ref.window(0.4, N, DT))
    assert s.status == Status.SOLVER_ERROR and "boom" in s.message
    assert s.consecutive_failures == 3
    np.testing.assert_array_equal(s.control, ok[-1].planned_controls[3])

    def nan_solution(w0, p, limits, ubg, *duals):
        return np.full_like(w0, np.nan), np.zeros_like(w0), np.zeros(len(ubg)), {}

    monkeypatch.setattr(mpc._nlp, "solve", nan_solution)
    s = mpc.step(x, ref.window(0.5, N, DT))
    assert s.status == Status.SOLVER_ERROR and s.consecutive_failures == 4
    mpc.reset()
    assert mpc.consecutive_failures == 0 and mpc.last_control is None


# ---------------------------------------------------------------- warm start


def test_warm_start_saves_iterations_same_solution():
    ref = trajectory_from_waypoints(L_WAYPOINTS, 0.8, 1.6, dt=DT)
    # sqpmethod's warm start (primal and multipliers); gn: tests/control/test_condensed.py
    warm = UnicycleMPC(V_MAX, OMEGA_MAX, warm_start=True, solver="sqp")
    cold = UnicycleMPC(V_MAX, OMEGA_MAX, warm_start=False, solver="sqp")
    x = np.array([0.4, 0.3, 0.4])
    it_w, it_c, t_w, t_c = [], [], [], []
    for j in range(60):
        window = ref.window(j * DT, N, DT)
        sw, sc = warm.step(x, window), cold.step(x, window)
        assert sw.status.ok and sc.status.ok
        np.testing.assert_allclose(sw.control, sc.control, atol=1e-6)
        np.testing.assert_allclose(sw.predicted, sc.predicted, atol=1e-6)
        it_w.append(sw.iterations)
        it_c.append(sc.iterations)
        t_w.append(sw.solve_time)
        t_c.append(sc.solve_time)
        x = unicycle_step(x, sw.control, DT)
    print(
        f"\nwarm: {np.mean(it_w):.2f} iterations, median {1e3 * np.median(t_w):.3f} ms; "
        f"cold: {np.mean(it_c):.2f} iterations, median {1e3 * np.median(t_c):.3f} ms"
    )
    assert sum(it_w) < sum(it_c)


def test_ipopt_gives_the_same_solution():
    ref = _circle_reference()
    state, window = [0.1, -0.1, 0.2], ref.window(0.0, N, DT)
    a = UnicycleMPC(V_MAX, OMEGA_MAX, solver="ipopt").step(state, window)
    b = UnicycleMPC(V_MAX, OMEGA_MAX, solver="sqp").step(state, window)
    assert a.status.ok and b.status.ok
    np.testing.assert_allclose(a.predicted, b.predicted, atol=1e-5)


# ---------------------------------------------------------------- API


def test_build_once_and_argument_checks(mpc):
    other = UnicycleMPC(V_MAX, OMEGA_MAX, horizon=N, dt=DT)
    assert other._nlp is mpc._nlp  # same shape: the NLP is shared, not rebuilt
    with pytest.raises(ValueError, match="omega_max \\* dt"):
        UnicycleMPC(1.0, 40.0, dt=0.1)
    with pytest.raises(ValueError, match="solver"):
        UnicycleMPC(1.0, 1.0, solver="acados")
    with pytest.raises(ValueError, match="weights.position"):
        UnicycleMPC(1.0, 1.0, weights={"position": -1.0})
    assert UnicycleMPC(1.0, 1.0, weights={"position": 5.0}).weights == MPCWeights(position=5.0)
    with pytest.raises(ValueError, match="reference_window"):
        mpc.step([0, 0, 0], np.zeros((N, 3)))
    with pytest.raises(ValueError, match="state"):
        mpc.step([0, 0, np.nan], np.zeros((N + 1, 3)))


def test_control_stays_below_the_planning_layers():
    code = (
        "import sys, mpsensor.control; "
        "bad = [m for m in ('mpsensor.decomposition', 'mpsensor.channel', 'mpsensor.sim') "
        "if m in sys.modules]; assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_misuse_names_the_argument():
    import pytest as _pytest

    from mpsensor.control import UnicycleMPC as _MPC
    from mpsensor.control import trajectory_from_waypoints as _traj

    with _pytest.raises(ValueError, match="waypoints: must have at least one point"):
        _traj(np.zeros((0, 2)), 1.0, 1.0, dt=0.1)
    with _pytest.raises(ValueError, match="weights: keys must be among"):
        _MPC(1.0, 2.0, weights={"pos": 1.0})


# ---------------------------------------------------------------- collision safety

_WS = Workspace(10.0, [Obstacle([[3.5, 1.3], [4.7, 1.3], [4.7, 2.5], [3.5, 2.5]])])
_CORNER = [[1.0, 1.0], [5.0, 1.0], [5.0, 5.0]]


def test_collides_checks_every_sample_with_the_true_platform():
    """The fillet of the corner at (5, 1) clips the obstacle with a 0.5 m
    square platform (checked here against shapely directly); the reference
    point alone stays clear, and so does the platform without the obstacle."""
    plat = Platform.square(0.5)
    ref = trajectory_from_waypoints(_CORNER, 1.0, 2.0, dt=0.05, start_heading=0.0)
    polys = shapely.polygons(plat.placed(ref.states[:, :2], ref.states[:, 2]))
    overlap = shapely.area(shapely.intersection(polys, _WS.obstacles[0].polygon))
    assert overlap.max() > 1e-6
    assert collides(ref, _WS, plat)
    assert not collides(ref, _WS)  # point robot
    assert not collides(ref, Workspace(10.0), plat)
    out = trajectory_from_waypoints([[1.0, 1.0], [1.0, 10.0]], 1.0, 2.0, dt=0.5)
    assert collides(out, Workspace(10.0), plat)  # the platform leaves S at the end


def test_collision_safe_reference_falls_back_to_segments():
    plat = Platform.square(0.5)
    ref = collision_safe_reference(
        [1.0, 1.0, 0.0], _CORNER, 1.0, 2.0, dt=0.05, workspace=_WS, platform=plat
    )
    assert not collides(ref, _WS, plat)
    # turn in place, then straight: never moving and turning at once, and on the polyline
    assert np.all(ref.controls[:, 0] * ref.controls[:, 1] == 0.0)
    line = shapely.LineString(_CORNER)
    assert max(line.distance(shapely.Point(p)) for p in ref.states[:, :2]) < 1e-9
    assert ref.states[-1, :2] == pytest.approx([5.0, 5.0])
    # without the obstacle the filleted reference is kept
    free = collision_safe_reference(
        [1.0, 1.0, 0.0], _CORNER, 1.0, 2.0, dt=0.05, workspace=Workspace(10.0), platform=plat
    )
    assert free.t_end < ref.t_end and np.any(free.controls[:, 0] * free.controls[:, 1] != 0)


def test_collision_safe_reference_starts_at_the_pose():
    ws = Workspace(10.0)
    # the plan starts 0.5 m away (planned from the nearest free point): drive there first
    ref = collision_safe_reference(
        [0.5, 1.0, 0.0], [[1.0, 1.0], [5.0, 1.0]], 1.0, 2.0, dt=0.1, workspace=ws
    )
    assert ref.states[0].tolist() == [0.5, 1.0, 0.0] and ref.t_end == pytest.approx(4.5)
    # the plan starts at the pose: the pose replaces its first point
    same = collision_safe_reference(
        [1.0, 1.0, 0.0], [[1.0, 1.0], [5.0, 1.0]], 1.0, 2.0, dt=0.1, workspace=ws
    )
    assert same.t_end == pytest.approx(4.0)
    # nothing besides the pose: a stationary one-sample reference
    still = collision_safe_reference([1.0, 1.0, 0.3], [[1.0, 1.0]], 1.0, 2.0, dt=0.1, workspace=ws)
    assert len(still.times) == 1 and still.states[0].tolist() == [1.0, 1.0, 0.3]


def test_collision_checks_name_the_argument():
    ws = Workspace(10.0)
    ref = trajectory_from_waypoints(_CORNER, 1.0, 2.0, dt=0.5)
    cases = [
        (lambda: collides("ref", ws), "reference"),
        (lambda: collides(ref, 10.0), "workspace"),
        (lambda: collides(ref, ws, "square"), "platform"),
        (lambda: collision_safe_reference([1, 1], _CORNER, 1, 2, dt=0.1, workspace=ws), "pose"),
        (lambda: collision_safe_reference([1, 1, 0], [], 1, 2, dt=0.1, workspace=ws), "waypoints"),
        (lambda: collision_safe_reference([1, 1, 0], _CORNER, 0, 2, dt=0.1, workspace=ws), "v_max"),
        (
            lambda: collision_safe_reference([1, 1, 0], _CORNER, 1, 2, dt=0.1, workspace=None),
            "workspace",
        ),
        (lambda: unicycle_step([0, 0], [1, 0], 0.1), "state"),
        (lambda: Reference([0.0, 0.0], np.zeros((2, 3)), np.zeros((2, 2))), "times"),
    ]
    for call, name in cases:
        with pytest.raises(InvalidArgumentError) as info:
            call()
        assert info.value.argument == name, name


# ---------------------------------------------------------------- result records


def test_mpc_results_share_the_solver_result_core(mpc):
    ref = _line_reference()
    step = mpc.step(ref.states[0], ref.window(0.0, N, DT))
    assert isinstance(step, SolverResult) and step.ok
    assert step.stats.solver == "gn" and step.stats.iterations == step.iterations
    assert step.stats.wall_time == step.solve_time
    res = simulate_tracking(mpc, ref, ref.states[0], steps=5)
    assert isinstance(res, TrackingResult) and res.ok and res.status is Status.OPTIMAL
    assert res.message == "0 of 5 steps fell back"
    assert res.stats.iterations == int(res.iterations.sum())
    mpc.force_failure = 1
    bad = simulate_tracking(mpc, ref, ref.states[0], steps=3)
    assert not bad.ok and bad.status is Status.SOLVER_ERROR and bad.failures == 1


def test_mpc_nlp_is_built_once_through_the_shared_cache(mpc):
    from mpsensor import _casadi

    assert mpc._nlp in _casadi._CACHE["mpc_nlp"].values()


# ---------------------------------------------------------------- issue 19: modules, enums


def test_mpc_vocabularies_are_enums_accepting_plain_strings(mpc):
    assert tuple(m.value for m in MPCSolver) == ("sqp", "ipopt", "gn")
    assert tuple(m.value for m in MPCFallback) == ("none", "shifted_plan", "stop")
    assert mpc.solver is MPCSolver.GN  # the default
    assert UnicycleMPC(V_MAX, OMEGA_MAX, solver=MPCSolver.IPOPT).solver is MPCSolver.IPOPT
    with pytest.raises(InvalidArgumentError) as info:
        UnicycleMPC(V_MAX, OMEGA_MAX, solver="acados")
    assert info.value.argument == "solver"
    assert "sqp" in str(info.value) and "ipopt" in str(info.value)


def test_step_fallback_is_a_member_and_the_stats_solver_a_plain_string(mpc):
    ref = _line_reference()
    ok = mpc.step(ref.states[0], ref.window(0.0, N, DT))
    assert ok.fallback is MPCFallback.NONE and type(ok.stats.solver) is str
    mpc.force_failure = 1
    bad = mpc.step(ref.states[1], ref.window(DT, N, DT))
    assert bad.fallback is MPCFallback.SHIFTED_PLAN
    np.testing.assert_array_equal(bad.control, ok.planned_controls[1])


def test_mpc_modules_split_along_the_nlp_layout(mpc):
    from mpsensor.control import inputs, nlp

    assert nlp.STAGE == nlp.NX + nlp.NU == 5
    assert mpc._nlp.n_w == N * nlp.STAGE
    normals, offsets = inputs.corridor_arrays(None, N, 0)
    window, feed = np.zeros((N + 1, 3)), np.zeros((N, 2))
    p = nlp.step_parameters(np.zeros(3), window, feed, np.zeros(2), normals)
    assert p.shape == (mpc._nlp.n_p,)
    ubg, corr = nlp.constraint_bounds(normals, offsets, np.zeros(2))
    assert ubg.shape == (mpc._nlp.n_g,) and corr.shape == (N, 0)
    with pytest.raises(InvalidArgumentError, match="^corridor"):
        inputs.corridor_arrays((np.eye(2), np.ones(2)), N, 0)


def test_waypoint_pieces_are_the_straights_and_fillets():
    from mpsensor.control.unicycle import _fillets, _pieces

    length = np.array([2.0, 2.0])
    psi = np.array([0.0, math.pi / 2])
    corners = _fillets(length, psi, 0.5, 2.0)
    np.testing.assert_allclose(corners[0], [0.0, 0.5, 0.0])  # d = rho tan(45 deg)
    pieces = _pieces(length, psi, corners, (1.0, 2.0), None, 2.0)
    assert [round(d, 12) for d, _, _ in pieces] == [1.5, round(math.pi / 4, 12), 1.5]
    assert [w for _, _, w in pieces] == [0.0, 2.0, 0.0]
