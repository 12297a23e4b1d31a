"""Tests of mpsensor.interception (eq. 3.16, errata C1-C3, App. C (C.5)-(C.6)).

References, independent of the module's geometry:

- a time-stepping simulation (RK4 on the unicycle x' = V cos th, y' = V sin th,
  th' = +-omega) that turns until the heading points at the interception point
  (bisection to 1e-12 rad), then goes straight at V;
- hand-solved cases (head-on, receding, quarter circles, (C.6));
- the (C.5) equation of the paper for the zero-turn-radius pursuer;
- cvxpy + Clarabel against the closed form of the holonomic problem;
- the three root finders against each other on random problems.
"""

from __future__ import annotations

import dataclasses
import doctest
import math

import cvxpy
import numpy as np
import pytest

import mpsensor
import mpsensor._casadi as casadi_helpers
import mpsensor.interception as interception
from mpsensor.bounds import worst_case_capture_time
from mpsensor.errors import InvalidArgumentError
from mpsensor.interception import (
    HolonomicSolver,
    InterceptMethod,
    InterceptOptions,
    InterceptSolution,
    TurnRule,
    holonomic,
    intercept,
    intercept_holonomic,
    records,
    rootfinder,
    turn_straight,
    turn_straight_path,
    unicycle,
)
from mpsensor.scenario import Workspace
from mpsensor.status import SolverStats, Status

# --------------------------------------------------------------------------
# independent reference: time-stepping simulation


def simulate(pose, v_max, omega, delta, turn, n_steps=1024):
    """Time for a unicycle to reach ``delta`` by turning on side ``turn`` then going straight.

    RK4 steps of dt = (2 pi / omega) / n_steps; the turn stops at the first
    time the heading points at ``delta`` (cross product of the heading and
    ``delta - x`` changes sign with a positive dot product), refined by
    bisection of the last step.  Returns ``inf`` if that never happens within
    one revolution (``delta`` inside the turn circle).  Arrays over cases.
    """
    pose = np.atleast_2d(np.asarray(pose, dtype=float))
    delta = np.atleast_2d(np.asarray(delta, dtype=float))
    m = max(len(pose), len(delta))
    pose = np.broadcast_to(pose, (m, 3))
    delta = np.broadcast_to(delta, (m, 2))
    v = np.broadcast_to(np.asarray(v_max, dtype=float), (m,))
    om = np.broadcast_to(np.asarray(omega, dtype=float), (m,))
    sgn = np.where(np.broadcast_to(np.asarray(turn), (m,)) == "L", 1.0, -1.0)
    dt = _TWO_PI / om / n_steps

    def rk4(x, y, th, h):
        w = sgn * om
        k1x, k1y = v * np.cos(th), v * np.sin(th)
        k2x, k2y = v * np.cos(th + w * h / 2), v * np.sin(th + w * h / 2)
        k4x, k4y = v * np.cos(th + w * h), v * np.sin(th + w * h)
        return (
            x + h / 6 * (k1x + 4 * k2x + k4x),  # k2 == k3 for th' = const
            y + h / 6 * (k1y + 4 * k2y + k4y),
            th + w * h,
        )

    def bearing(x, y, th):
        ex, ey = delta[:, 0] - x, delta[:, 1] - y
        return np.cos(th) * ey - np.sin(th) * ex, np.cos(th) * ex + np.sin(th) * ey

    x, y, th = pose[:, 0].copy(), pose[:, 1].copy(), pose[:, 2].copy()
    g, d = bearing(x, y, th)
    dist0 = np.hypot(delta[:, 0] - x, delta[:, 1] - y)
    t_turn = np.where((np.abs(g) <= 1e-12 * (1 + dist0)) & (d >= 0), 0.0, np.nan)
    stop = np.zeros((m, 3))
    stop[:] = np.column_stack([x, y, th])
    for k in range(int(n_steps * 1.01) + 1):
        todo = np.isnan(t_turn)
        if not todo.any():
            break
        xn, yn, thn = rk4(x, y, th, dt)
        gn, dn = bearing(xn, yn, thn)
        hit = todo & (g * gn <= 0) & (d + dn > 0)
        if hit.any():
            lo, hi = np.zeros(m), dt.copy()
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                gm, _ = bearing(*rk4(x, y, th, mid))
                same = np.sign(gm) == np.sign(g)
                lo, hi = np.where(same, mid, lo), np.where(same, hi, mid)
            h = 0.5 * (lo + hi)
            xs, ys, ths = rk4(x, y, th, h)
            t_turn = np.where(hit, k * dt + h, t_turn)
            stop[hit] = np.column_stack([xs, ys, ths])[hit]
        x, y, th, g, d = xn, yn, thn, gn, dn
    straight = np.hypot(delta[:, 0] - stop[:, 0], delta[:, 1] - stop[:, 1]) / v
    return np.where(np.isnan(t_turn), np.inf, t_turn + straight)


_TWO_PI = 2 * math.pi


def random_problems(n, seed, fast_fraction=0.0, side=100.0):
    rng = np.random.default_rng(seed)
    pose = np.column_stack([rng.uniform(0, side, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
    v_max = rng.uniform(1.0, 3.0, n)
    omega = rng.uniform(0.05, 2.0, n)
    tau0 = rng.uniform(0, side, (n, 2))
    speed = v_max * rng.uniform(0.0, 0.95, n)
    fast = rng.random(n) < fast_fraction
    speed[fast] = v_max[fast] * rng.uniform(1.0, 2.0, fast.sum())
    ang = rng.uniform(-np.pi, np.pi, n)
    vel = np.column_stack([speed * np.cos(ang), speed * np.sin(ang)])
    return pose, v_max, omega, tau0, vel


def statuses(sol):
    return np.array([str(s) for s in sol.status])


# --------------------------------------------------------------------------
# the simulation reaches delta at the returned time


def test_simulation_reference_sanity():
    # quarter circle to the left, then nothing: t = r (pi/2) / V
    t = simulate([0, 0, 0], 2.0, 1.0, [2.0, 2.0 + 3.0], "L")  # r = 2: top of quarter + 3 m
    assert t[0] == pytest.approx((2 * math.pi / 2 + 3.0) / 2.0, abs=1e-9)
    assert np.isinf(simulate([0, 0, 0], 1.0, 1.0, [0.0, 1.0], "L"))[0]  # centre of c_L


def test_random_problems_match_simulation():
    pose, v, om, tau0, vel = random_problems(150, seed=11, fast_fraction=0.1)
    sol = intercept(pose, v, om, tau0, vel)
    ok = sol.ok & sol.exact_root
    assert ok.sum() > 100
    np.testing.assert_allclose(sol.point[ok], tau0[ok] + sol.time[ok, None] * vel[ok])
    t_sim = simulate(pose[ok], v[ok], om[ok], sol.point[ok], sol.turn[ok])
    np.testing.assert_allclose(t_sim, sol.time[ok], rtol=0, atol=1e-6)
    # "shortest": the other turn is never faster to the same point
    other = np.where(sol.turn[ok] == "L", "R", "L")
    t_other = simulate(pose[ok], v[ok], om[ok], sol.point[ok], other)
    assert np.all(t_other >= t_sim - 1e-7)
    # arc and path length are consistent with the simulated turn time
    r = v / om
    np.testing.assert_allclose(sol.path_length[ok], v[ok] * sol.time[ok], rtol=1e-8)
    assert np.all((sol.arc[ok] >= 0) & (sol.arc[ok] < _TWO_PI))
    assert np.all(sol.arc[ok] * r[ok] <= sol.path_length[ok] + 1e-9)


def test_no_earlier_interception_by_simulation():
    pose, v, om, tau0, vel = random_problems(30, seed=5)
    sol = intercept(pose, v, om, tau0, vel)
    assert sol.ok.all()
    frac = np.linspace(0.0, 0.999, 15)
    rows = np.repeat(np.arange(30), len(frac))
    t_early = (sol.time[:, None] * frac).ravel()
    delta = tau0[rows] + t_early[:, None] * vel[rows]
    best = np.minimum(
        simulate(pose[rows], v[rows], om[rows], delta, "L", n_steps=512),
        simulate(pose[rows], v[rows], om[rows], delta, "R", n_steps=512),
    )
    assert np.all(best > t_early - 1e-9)


# --------------------------------------------------------------------------
# branch cut (C1), turn rule


@pytest.mark.parametrize(
    "theta", [math.pi, -math.pi, math.pi - 1e-13, -math.pi + 1e-13, 3 * math.pi]
)
@pytest.mark.parametrize("behind", [(-10.0, 0.5), (-10.0, -0.5), (-3.0, 0.0), (-0.5, 4.0)])
def test_branch_cut_headings_and_targets_behind(theta, behind):
    # target "behind" the pursuer in its body frame, pursuer heading across the cut
    c, s = math.cos(theta), math.sin(theta)
    p0 = np.array([50.0, 50.0])
    b = np.array(behind)
    tau0 = p0 + np.array([c * b[0] - s * b[1], s * b[0] + c * b[1]])
    vel = 0.2 * np.array([-s, c])
    sol = intercept([*p0, theta], 1.0, 0.5, tau0, vel)
    assert sol.status == Status.OPTIMAL and sol.exact_root
    t_sim = simulate([*p0, theta], 1.0, 0.5, sol.point, sol.turn)[0]
    assert t_sim == pytest.approx(sol.time, abs=1e-6)
    assert sol.arc < _TWO_PI and sol.arc >= 0.0
    # the paper's |atan2 - atan2| (erratum C1) is not what is used: rotation invariance
    for alpha in (0.3, -2.0, math.pi):
        ca, sa = math.cos(alpha), math.sin(alpha)
        rot = np.array([[ca, -sa], [sa, ca]])
        rsol = intercept([*(rot @ p0), theta + alpha], 1.0, 0.5, rot @ tau0, rot @ vel)
        assert rsol.time == pytest.approx(sol.time, rel=1e-9)
        assert rsol.turn == sol.turn


def test_turn_rules_paper_and_shortest_pick_the_same_turn():
    # the nearest centre is the circle on delta's side; outside it, it is never
    # the longer path (module docstring), so the two rules agree but for ties
    rng = np.random.default_rng(0)
    pts = rng.uniform(-4, 4, (20000, 2))
    short = turn_straight_path([0, 0, 0], 1.0, pts)
    paper = turn_straight_path([0, 0, 0], 1.0, pts, turn_rule="paper")
    np.testing.assert_allclose(paper.length, short.length, rtol=1e-12)
    left_side = pts[:, 1] > 0
    inside_l = np.hypot(pts[:, 0], pts[:, 1] - 1) < 1
    inside_r = np.hypot(pts[:, 0], pts[:, 1] + 1) < 1
    assert np.all((paper.turn == "L") == ((left_side & ~inside_l) | inside_r))
    # behind and just outside c_L: both turns go nearly all the way round, the
    # left (nearest) one is shorter; the simulation confirms both lengths
    target = [-0.3, 0.02]
    sol = intercept(
        [0, 0, 0], 1.0, 1.0, target, [0, 0], options=InterceptOptions(turn_rule="paper")
    )
    assert sol.turn == "L" and sol.arc > 5.7
    assert sol.time == pytest.approx(simulate([0, 0, 0], 1, 1, target, "L")[0], abs=1e-6)
    assert simulate([0, 0, 0], 1, 1, target, "R")[0] > sol.time
    pose, v, om, tau0, vel = random_problems(200, seed=3)
    s = intercept(pose, v, om, tau0, vel)
    p = intercept(pose, v, om, tau0, vel, options=InterceptOptions(turn_rule="paper"))
    np.testing.assert_array_equal(statuses(p), statuses(s))
    np.testing.assert_allclose(p.time, s.time, rtol=1e-12)


# --------------------------------------------------------------------------
# C2: delta inside a turn circle


def test_stationary_target_inside_left_circle_uses_right_turn():
    target = [0.5, 1.0]  # inside c_L = (0, 1), r = 1
    sol = intercept([0, 0, 0], 1.0, 1.0, target, [0, 0])
    assert sol.turn == "R" and sol.exact_root and sol.status == Status.OPTIMAL
    assert np.isinf(simulate([0, 0, 0], 1, 1, target, "L")[0])
    assert sol.time == pytest.approx(simulate([0, 0, 0], 1, 1, target, "R")[0], abs=1e-6)


@pytest.mark.parametrize("method", ["newton", "bracket", "casadi"])
def test_jump_over_zero_returns_earliest_feasible_time(method):
    # target at the centre of c_L leaves the circle at (1, 1) at t = 10/3; before,
    # only the long right turn is available (F > 0); after, a quarter circle left
    sol = intercept(
        [0, 0, 0], 1.0, 1.0, [0.0, 1.0], [0.3, 0.0], options=InterceptOptions(method=method)
    )
    assert sol.status == Status.OPTIMAL
    assert not sol.exact_root
    assert sol.time == pytest.approx(1 / 0.3, rel=1e-12)
    assert sol.turn == "L" and sol.arc == pytest.approx(math.pi / 2, rel=1e-9)
    assert sol.path_length == pytest.approx(math.pi / 2, rel=1e-9)
    assert sol.residual == pytest.approx(1 / 0.3 - math.pi / 2, rel=1e-9)
    assert "C2" in sol.message
    # just before the jump the right turn cannot make it: simulation
    t = sol.time * (1 - 1e-6)
    delta = np.array([0.3 * t, 1.0])
    assert simulate([0, 0, 0], 1, 1, delta, "R")[0] > t
    assert np.isinf(simulate([0, 0, 0], 1, 1, delta, "L")[0])


def test_target_passing_through_the_pursuer():
    # inside c_L until it reaches p0 at t = 5 (where both circles touch)
    sol = intercept([0, 0, 0], 1.0, 1.0, [0.0, 1.5], [0.0, -0.3])
    assert sol.status == Status.OPTIMAL and not sol.exact_root
    assert sol.time == pytest.approx(5.0, abs=1e-9)
    ref = intercept(
        [0, 0, 0], 1.0, 1.0, [0.0, 1.5], [0.0, -0.3], options=InterceptOptions(method="bracket")
    )
    assert ref.time == pytest.approx(5.0, abs=1e-9)


# --------------------------------------------------------------------------
# tangent and degenerate cases


@pytest.mark.parametrize("method", ["newton", "bracket", "casadi"])
@pytest.mark.parametrize("velocity", [(0.0, 0.0), (0.4, -0.2), (3.0, 1.0)])
def test_target_at_the_pursuer(method, velocity):
    sol = intercept(
        [3.0, 4.0, 1.0], 1.0, 2.0, [3.0, 4.0], velocity, options=InterceptOptions(method=method)
    )
    assert sol.time == 0.0 and sol.exact_root and sol.status == Status.OPTIMAL
    assert sol.path_length == 0.0 and sol.arc == 0.0
    np.testing.assert_array_equal(sol.point, [3.0, 4.0])
    hol = intercept_holonomic([3.0, 4.0], 1.0, [3.0, 4.0], velocity)
    assert hol.time == 0.0


def test_zero_target_speed():
    rng = np.random.default_rng(2)
    pose = np.column_stack([rng.uniform(-5, 5, (20, 2)), rng.uniform(-4, 4, 20)])
    tau0 = rng.uniform(-5, 5, (20, 2))
    sol = intercept(pose, 1.5, 0.7, tau0, [0.0, 0.0])
    path = turn_straight_path(pose, 1.5 / 0.7, tau0)
    np.testing.assert_allclose(sol.time, path.length / 1.5, rtol=1e-12)
    np.testing.assert_array_equal(sol.point, tau0)
    t_sim = simulate(pose, 1.5, 0.7, tau0, sol.turn)
    np.testing.assert_allclose(t_sim, sol.time, atol=1e-6)
    # the tangent point is on the circle and on the final heading line
    np.testing.assert_allclose(np.hypot(*(path.tangent_point - path.centre).T), 1.5 / 0.7)
    u = np.column_stack([np.cos(path.final_heading), np.sin(path.final_heading)])
    d = tau0 - path.tangent_point
    np.testing.assert_allclose(d[:, 0] * u[:, 1] - d[:, 1] * u[:, 0], 0.0, atol=1e-9)


def test_point_on_the_circle_quarter_turn():
    sol = intercept([0, 0, 0], 2.0, 1.0, [2.0, 2.0], [0, 0])  # r = 2: quarter circle left
    assert sol.turn == "L" and sol.arc == pytest.approx(math.pi / 2)
    assert sol.time == pytest.approx(math.pi / 2 * 2.0 / 2.0, rel=1e-12)


def test_parallel_tracks():
    # straight ahead, receding: t = d / (V - v), no turn
    sol = intercept([0, 0, 0], 1.0, 1.0, [10.0, 0.0], [0.5, 0.0])
    assert sol.time == pytest.approx(20.0, rel=1e-12) and sol.arc == pytest.approx(0.0, abs=1e-9)
    # head-on: t = d / (V + v)
    sol = intercept([0, 0, 0], 1.0, 1.0, [10.0, 0.0], [-0.5, 0.0])
    assert sol.time == pytest.approx(10 / 1.5, rel=1e-12)
    # parallel track offset to the side, either direction; also the paper rule
    for vx in (0.5, -0.5):
        for rule in ("shortest", "paper"):
            sol = intercept(
                [0, 0, 0], 1.0, 0.4, [0.0, 6.0], [vx, 0.0], options=InterceptOptions(turn_rule=rule)
            )
            assert sol.exact_root and sol.turn == "L"
            t_sim = simulate([0, 0, 0], 1.0, 0.4, sol.point, sol.turn)[0]
            assert t_sim == pytest.approx(sol.time, abs=1e-6)


def test_fast_target_coming_towards_is_intercepted():
    sol = intercept([0, 0, 0], 1.0, 1.0, [20.0, 0.0], [-2.0, 0.0])
    assert sol.status == Status.OPTIMAL and sol.time == pytest.approx(20 / 3, rel=1e-12)
    sol = intercept([0, 0, 0.3], 1.0, 0.5, [15.0, 10.0], [-1.5, -1.2])
    assert sol.status == Status.OPTIMAL and sol.exact_root
    assert simulate([0, 0, 0.3], 1.0, 0.5, sol.point, sol.turn)[0] == pytest.approx(
        sol.time, abs=1e-6
    )


@pytest.mark.parametrize("method", ["newton", "bracket", "casadi"])
def test_no_solution_when_faster_target_moves_away(method):
    sol = intercept(
        [0, 0, 0], 1.0, 1.0, [10.0, 0.0], [1.5, 0.2], options=InterceptOptions(method=method)
    )
    assert sol.status == Status.NO_SOLUTION and not sol.ok
    assert math.isnan(sol.time) and np.isnan(sol.point).all() and sol.turn == ""
    assert "no interception" in sol.message
    # equal speed, receding: no solution either
    sol = intercept(
        [0, 0, 0], 1.0, 1.0, [10.0, 0.0], [1.0, 0.0], options=InterceptOptions(method=method)
    )
    assert sol.status == Status.NO_SOLUTION
    hol = intercept_holonomic([0, 0], 1.0, [10.0, 0.0], [1.5, 0.2])
    assert hol.status == Status.NO_SOLUTION and math.isnan(hol.time)


def test_fast_target_that_only_a_holonomic_pursuer_catches():
    # crosses 1 m behind the pursuer at 2 m/s; the holonomic pursuer (turning
    # instantly) can meet it, the pursuer with a 20 m turn radius cannot
    args = ([0, 0, 0], 1.0, 0.05, [-1.0, 10.0], [0.0, -2.0])
    sol = intercept(*args)
    assert intercept(*args[:2], math.inf, *args[3:]).ok
    assert sol.status == Status.NO_SOLUTION
    assert intercept(*args, options=InterceptOptions(method="bracket")).status == Status.NO_SOLUTION


# --------------------------------------------------------------------------
# App. C: (C.5) and the worst case (C.6)


@pytest.mark.parametrize("v_target", [0.1, 0.5, 0.9])
def test_worst_case_capture_c6(v_target):
    r, vp = 5.0, 1.0
    # pursuer straight behind the target (theta_p = pi w.r.t. the track), the
    # target moving directly away; zero turn radius, any heading
    for heading in (0.0, 2.0, -3.0):
        sol = intercept([-r, 0.0, heading], vp, math.inf, [0.0, 0.0], [v_target, 0.0])
        assert sol.time == pytest.approx(worst_case_capture_time(r, vp, v_target), rel=1e-12)
    # with a finite turn radius and heading along the track there is no turn
    sol = intercept([-r, 0.0, 0.0], vp, 0.3, [0.0, 0.0], [v_target, 0.0])
    assert sol.time == pytest.approx(r / (vp - v_target), rel=1e-12)
    # (C.5) holds for every theta_p and theta_p = pi is the maximum
    theta_p = np.linspace(-np.pi, np.pi, 721)
    p0 = np.column_stack([r * np.cos(theta_p), r * np.sin(theta_p), np.zeros_like(theta_p)])
    sol = intercept(p0, vp, math.inf, [0.0, 0.0], [v_target, 0.0])
    t = sol.time
    lhs = (vp * t) ** 2
    rhs = (v_target * t) ** 2 - 2 * t * r * v_target * np.cos(theta_p) + r**2
    np.testing.assert_allclose(lhs, rhs, rtol=1e-10)
    assert t.max() == pytest.approx(worst_case_capture_time(r, vp, v_target), rel=1e-12)
    assert abs(theta_p[np.argmax(t)]) == pytest.approx(math.pi)


# --------------------------------------------------------------------------
# methods agree; holonomic; zero turn radius


def test_newton_bracket_casadi_agree_on_random_problems():
    pose, v, om, tau0, vel = random_problems(500, seed=2024, fast_fraction=0.15)
    res = {
        m: intercept(pose, v, om, tau0, vel, options=InterceptOptions(method=m))
        for m in ("newton", "bracket", "casadi")
    }
    base = res["newton"]
    assert base.ok.sum() > 400
    assert (~base.exact_root & base.ok).any()  # some C2 jumps are in the sample
    for m in ("bracket", "casadi"):
        np.testing.assert_array_equal(statuses(res[m]), statuses(base))
        np.testing.assert_array_equal(res[m].exact_root, base.exact_root)
        ok = base.ok
        np.testing.assert_allclose(res[m].time[ok], base.time[ok], rtol=0, atol=1e-7)
        np.testing.assert_array_equal(res[m].turn[ok], base.turn[ok])
    ex = base.exact_root
    size = np.hypot(*(tau0 - pose[:, :2]).T) + v / om + base.path_length
    assert (base.residual[ex] <= 1e-9 * size[ex]).all()


def test_holonomic_closed_form_matches_socp():
    pose, v, _, tau0, vel = random_problems(40, seed=8, fast_fraction=0.3)
    cf = intercept_holonomic(pose[:, :2], v, tau0, vel)
    so = intercept_holonomic(pose[:, :2], v, tau0, vel, solver="socp")
    np.testing.assert_array_equal(statuses(cf), statuses(so))
    ok = cf.ok
    assert ok.sum() >= 20 and (~ok).sum() >= 3
    np.testing.assert_allclose(so.time[ok], cf.time[ok], rtol=1e-6, atol=1e-6)
    # the closed form solves |tau0 + t v - p0| = V t
    gap = np.hypot(*(cf.point[ok] - pose[ok, :2]).T) - v[ok] * cf.time[ok]
    np.testing.assert_allclose(gap, 0.0, atol=1e-9)
    assert np.all(cf.residual[ok] <= 1e-9)


def test_holonomic_hand_values_and_lower_bound():
    assert intercept_holonomic([0, 0], 2.0, [6, 8], [0, 0]).time == pytest.approx(5.0)
    assert intercept_holonomic([0, 0], 2.0, [10, 0], [-1, 0]).time == pytest.approx(10 / 3)
    assert intercept_holonomic([0, 0], 1.0, [10, 0], [0.5, 0]).time == pytest.approx(20.0)
    # equal speeds coming straight in: t = d / (2 V)
    assert intercept_holonomic([0, 0], 1.0, [10, 0], [-1, 0]).time == pytest.approx(5.0)
    pose, v, om, tau0, vel = random_problems(200, seed=9)
    lb = intercept_holonomic(pose[:, :2], v, tau0, vel).time
    assert np.all(intercept(pose, v, om, tau0, vel).time >= lb - 1e-9)


def test_zero_turn_radius_limit_equals_holonomic():
    pose, v, _, tau0, vel = random_problems(200, seed=10, fast_fraction=0.2)
    hol = intercept_holonomic(pose[:, :2], v, tau0, vel)
    inf = intercept(pose, v, math.inf, tau0, vel)
    np.testing.assert_array_equal(statuses(inf), statuses(hol))
    ok = hol.ok
    np.testing.assert_allclose(inf.time[ok], hol.time[ok], rtol=1e-12)
    big = intercept(pose, v, 1e9, tau0, vel)
    np.testing.assert_allclose(big.time[ok], hol.time[ok], rtol=0, atol=1e-6)
    # the "arc" of a zero-radius turn is the heading change
    bearing = np.arctan2(*(inf.point[ok] - pose[ok, :2]).T[::-1])
    change = np.where(inf.turn[ok] == "L", 1, -1) * inf.arc[ok]
    diff = np.angle(np.exp(1j * (pose[ok, 2] + change - bearing)))
    np.testing.assert_allclose(diff, 0.0, atol=1e-9)


# --------------------------------------------------------------------------
# workspace, vectorization, statuses, inputs


def test_workspace_status():
    ws = Workspace(side=20.0)
    # the target leaves S through x = 20 at t = 2 before the pursuer (far behind) gets it
    sol = intercept([1.0, 10.0, 0.0], 1.0, 1.0, [18.0, 10.0], [0.9, 0.0], workspace=ws)
    assert sol.status == Status.INFEASIBLE
    assert sol.message.startswith("target leaves S before interception at t = ")
    assert sol.time == pytest.approx(17 / 0.1, rel=1e-9) and sol.point[0] > 20
    inside = intercept([1.0, 10.0, 0.0], 1.0, 1.0, [10.0, 10.0], [-0.5, 0.0], workspace=ws)
    assert inside.status == Status.OPTIMAL
    free = intercept([1.0, 10.0, 0.0], 1.0, 1.0, [18.0, 10.0], [0.9, 0.0])
    assert free.status == Status.OPTIMAL and free.time == sol.time
    for solver in ("closed_form", "socp"):
        hol = intercept_holonomic([1, 10], 1.0, [18, 10], [0.9, 0], workspace=ws, solver=solver)
        assert hol.status == Status.INFEASIBLE
        assert hol.time == pytest.approx(170.0, rel=1e-6)
        assert hol.message.startswith("target leaves S before interception")
        hol = intercept_holonomic([1, 10], 1.0, [10, 10], [-0.5, 0], workspace=ws, solver=solver)
        assert hol.status == Status.OPTIMAL and hol.time == pytest.approx(6.0, rel=1e-6)


def test_vectorized_equals_per_problem_and_broadcasting():
    pose, v, om, tau0, vel = random_problems(25, seed=12, fast_fraction=0.2)
    vec = intercept(pose, v, om, tau0, vel)
    for i in range(25):
        one = intercept(pose[i], v[i], om[i], tau0[i], vel[i])
        assert isinstance(one.time, float) and isinstance(one.status, Status)
        assert isinstance(one.turn, str) and isinstance(one.exact_root, bool)
        assert one.point.shape == (2,)
        assert one.status == vec.status[i] and one.turn == vec.turn[i]
        np.testing.assert_allclose(one.time, vec.time[i], rtol=1e-13)
        np.testing.assert_allclose(one.point, vec.point[i], rtol=1e-13)
    # one pursuer, many targets; many pursuers, one target
    many = intercept(pose[0], v[0], om[0], tau0, vel)
    loop = [intercept(pose[0], v[0], om[0], tau0[i], vel[i]).time for i in range(25)]
    np.testing.assert_allclose(many.time, loop, rtol=1e-13)
    many = intercept(pose, 2.0, 0.5, tau0[0], vel[0])
    loop = [intercept(pose[i], 2.0, 0.5, tau0[0], vel[0]).time for i in range(25)]
    np.testing.assert_allclose(many.time, loop, rtol=1e-13)
    assert many.time.shape == (25,) and many.point.shape == (25, 2)
    assert isinstance(many, InterceptSolution)
    with pytest.raises(ValueError):
        many.time[0] = 1.0  # read-only result arrays


def test_tolerance_below_rounding_is_inaccurate_not_an_error():
    pose, v, om, tau0, vel = random_problems(50, seed=13)
    sol = intercept(pose, v, om, tau0, vel, options=InterceptOptions(tol=1e-300))
    ref = intercept(pose, v, om, tau0, vel)
    assert set(statuses(sol)) <= {"optimal", "optimal_inaccurate"}
    np.testing.assert_allclose(sol.time, ref.time, rtol=1e-9)
    np.testing.assert_array_equal(sol.exact_root, ref.exact_root)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"pursuer_pose": [0, 0]}, "pursuer_pose"),
        ({"pursuer_pose": [[0, 0, np.nan]]}, "pursuer_pose"),
        ({"pursuer_pose": "abc"}, "pursuer_pose"),
        ({"v_max": 0.0}, "v_max"),
        ({"v_max": -1.0}, "v_max"),
        ({"v_max": math.inf}, "v_max"),
        ({"omega_max": 0.0}, "omega_max"),
        ({"omega_max": math.nan}, "omega_max"),
        ({"omega_max": [1.0, -1.0]}, "omega_max"),
        ({"target_position": [1, 2, 3]}, "target_position"),
        ({"target_position": [[1, 2], [3, 4], [5, 6]]}, "target_position"),
        ({"target_velocity": [math.inf, 0]}, "target_velocity"),
        ({"workspace": 10.0}, "workspace"),
        ({"options": "newton"}, "options"),
    ],
)
def test_bad_inputs_raise_invalid_argument_error_naming_the_argument(kwargs, name):
    args = {
        "pursuer_pose": [[0, 0, 0], [1, 1, 1]],
        "v_max": 1.0,
        "omega_max": 1.0,
        "target_position": [5, 5],
        "target_velocity": [0.1, 0],
    }
    args.update(kwargs)
    with pytest.raises(InvalidArgumentError, match=rf"^{name}"):
        intercept(**args)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"method": "secant"}, "method"),
        ({"turn_rule": "nearest"}, "turn_rule"),
        ({"tol": 0.0}, "tol"),
    ],
)
def test_bad_options_raise_invalid_argument_error_naming_the_field(kwargs, name):
    with pytest.raises(InvalidArgumentError, match=rf"^{name}"):
        InterceptOptions(**kwargs)


def test_bad_holonomic_inputs():
    with pytest.raises(ValueError, match="^solver"):
        intercept_holonomic([0, 0], 1.0, [1, 1], [0, 0], solver="qp")
    with pytest.raises(ValueError, match="^pursuer_position"):
        intercept_holonomic([0, 0, 0], 1.0, [1, 1], [0, 0])
    with pytest.raises(ValueError, match="^turn_radius"):
        turn_straight_path([0, 0, 0], -1.0, [1, 1])


def test_socp_with_workspace_reports_waiting_as_not_an_exact_root():
    from mpsensor.interception import intercept_holonomic
    from mpsensor.scenario import Workspace

    sol = intercept_holonomic(
        [0.0, 0.0], 1.0, [-5.0, 5.0], [0.3, 0.0], solver="socp", workspace=Workspace(10.0)
    )
    # the target reaches the square's edge first: the pursuer must wait there
    assert sol.residual > 1.0 and not sol.exact_root
    free = intercept_holonomic([0.0, 0.0], 1.0, [-5.0, 5.0], [0.3, 0.0])
    assert free.exact_root and free.residual < 1e-9


# --------------------------------------------------------------------------
# issue 10: one validation kit, one status map, build once, the result core


def test_doctests():
    attempted = 0
    for module in (records, turn_straight, holonomic, unicycle):
        result = doctest.testmod(module)
        assert result.failed == 0, module.__name__
        attempted += result.attempted
    assert attempted >= 6


_POSE, _TAU, _VEL = [0.0, 0.0, 0.0], [5.0, 5.0], [0.1, 0.0]


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: intercept([0, 0], 1.0, 1.0, _TAU, _VEL), "pursuer_pose"),
        (lambda: intercept([[0, 0, math.nan], _POSE], 1.0, 1.0, _TAU, _VEL), "pursuer_pose[0]"),
        (lambda: intercept(_POSE, "fast", 1.0, _TAU, _VEL), "v_max"),
        (lambda: intercept(_POSE, [1.0, 0.0], 1.0, _TAU, _VEL), "v_max[1]"),
        (lambda: intercept(_POSE, 1.0, -1.0, _TAU, _VEL), "omega_max"),
        (lambda: intercept(_POSE, 1.0, 1.0, [[1, 2]] * 3, [[0, 0]] * 2), "target_velocity"),
        (lambda: intercept(_POSE, 1.0, 1.0, _TAU, [math.inf, 0]), "target_velocity"),
        (lambda: intercept(_POSE, 1.0, 1.0, _TAU, _VEL, workspace="S"), "workspace"),
        (
            lambda: intercept(
                _POSE, 1.0, 1.0, _TAU, _VEL, options=InterceptOptions(method="secant")
            ),
            "method",
        ),
        (lambda: intercept(_POSE, 1.0, 1.0, _TAU, _VEL, options=InterceptOptions(tol=-1.0)), "tol"),
        (
            lambda: intercept(
                _POSE, 1.0, 1.0, _TAU, _VEL, options=InterceptOptions(turn_rule="near")
            ),
            "turn_rule",
        ),
        (lambda: intercept_holonomic([0, 0, 0], 1.0, _TAU, _VEL), "pursuer_position"),
        (lambda: intercept_holonomic([0, 0], True, _TAU, _VEL), "v_max"),
        (lambda: intercept_holonomic([0, 0], 1.0, "here", _VEL), "target_position"),
        (lambda: intercept_holonomic([0, 0], 1.0, _TAU, [0, math.nan]), "target_velocity"),
        (lambda: intercept_holonomic([0, 0], 1.0, _TAU, _VEL, workspace=10), "workspace"),
        (lambda: intercept_holonomic([0, 0], 1.0, _TAU, _VEL, solver="qp"), "solver"),
        (lambda: turn_straight_path([0, 0], 1.0, _TAU), "pursuer_pose"),
        (lambda: turn_straight_path(_POSE, -1.0, _TAU), "turn_radius"),
        (lambda: turn_straight_path(_POSE, "big", _TAU), "turn_radius"),
        (lambda: turn_straight_path(_POSE, [[1.0]], _TAU), "turn_radius"),
        (lambda: turn_straight_path(_POSE, 1.0, [1, 2, 3]), "point"),
        (lambda: turn_straight_path(_POSE, 1.0, _TAU, turn_rule="x"), "turn_rule"),
    ],
)
def test_every_argument_error_is_an_invalid_argument_error_naming_it(call, name):
    with pytest.raises(InvalidArgumentError) as info:
        call()
    assert info.value.argument == name
    assert str(info.value).startswith(f"{name}: ") and ", got " in str(info.value)


def test_solution_carries_the_result_core():
    one = intercept(_POSE, 1.0, 0.5, [0.0, 10.0], [0.0, 0.0])
    assert isinstance(one.stats, SolverStats) and one.stats.solver == "newton"
    assert one.stats.iterations >= 1 and one.stats.wall_time > 0.0
    many = intercept(
        [_POSE] * 3, 1.0, 0.5, [0.0, 10.0], [0.0, 0.0], options=InterceptOptions(method="bracket")
    )
    assert many.stats.solver == "bracket" and many.status.shape == many.message.shape == (3,)
    hol = intercept_holonomic([0, 0], 1.0, _TAU, _VEL, solver="socp")
    assert hol.stats.solver == "socp" and hol.stats.iterations >= 1
    names = [f.name for f in dataclasses.fields(InterceptSolution)]
    assert names[-3:] == ["status", "message", "stats"]
    assert all(f.kw_only for f in dataclasses.fields(InterceptSolution)[-3:])


class _FakeRootfinder:
    """Stands in for the CasADi rootfinder: returns ``x`` and the given stats."""

    def __init__(self, stats, x=None):
        self._stats, self._x = stats, x

    def __call__(self, x0, p):
        return x0 if self._x is None else self._x

    def stats(self):
        return self._stats


@pytest.mark.parametrize(
    "stats, x, expected, words",
    [
        ({"success": False, "return_status": "max_iteration_reached"}, None,
         Status.LIMIT_REACHED, "max_iteration_reached"),
        ({"success": False, "return_status": "non-finite"}, None,
         Status.SOLVER_ERROR, "non-finite"),
        # success, but the root is outside the bracket: the check downgrades it
        ({"success": True, "return_status": "success"}, 1e6,
         Status.SOLVER_ERROR, "outside the bracket"),
    ],
)  # fmt: skip
def test_casadi_outcome_goes_through_from_rootfinder(monkeypatch, stats, x, expected, words):
    fake = _FakeRootfinder(stats, x)
    monkeypatch.setattr(rootfinder, "_casadi_rootfinder", lambda rule, tol: fake)
    sol = intercept(
        _POSE, 1.0, 0.5, [0.0, 10.0], [0.0, 0.0], options=InterceptOptions(method="casadi")
    )
    assert sol.status is expected and words in sol.message


def test_casadi_rootfinder_is_built_once():
    casadi_helpers.clear_cache("intercept_rootfinder")
    intercept(
        _POSE,
        1.0,
        0.5,
        [0.0, 10.0],
        [0.0, 0.0],
        options=InterceptOptions(method="casadi", tol=1e-8),
    )
    first = rootfinder._casadi_rootfinder(TurnRule.SHORTEST, 1e-8)
    intercept(
        _POSE,
        1.0,
        0.5,
        [0.0, 12.0],
        [0.0, 0.0],
        options=InterceptOptions(method="casadi", tol=1e-8),
    )
    assert rootfinder._casadi_rootfinder(TurnRule.SHORTEST, 1e-8) is first


def _patched_cvxpy_status(monkeypatch, status):
    original = cvxpy.Problem.solve

    def fake(self, *args, **kwargs):
        result = original(self, *args, **kwargs)
        self._status = status
        return result

    monkeypatch.setattr(cvxpy.Problem, "solve", fake)


@pytest.mark.parametrize(
    "cvx_status, expected",
    [
        ("optimal_inaccurate", Status.OPTIMAL_INACCURATE),  # verified, not upgraded
        ("infeasible", Status.NO_SOLUTION),  # the cone alone: the target escapes
        ("user_limit", Status.LIMIT_REACHED),  # status.from_cvxpy, the one map
        ("unbounded", Status.SOLVER_ERROR),
        ("something_new", Status.SOLVER_ERROR),
    ],
)
def test_socp_statuses_go_through_from_cvxpy(monkeypatch, cvx_status, expected):
    _patched_cvxpy_status(monkeypatch, cvx_status)
    sol = intercept_holonomic([0, 0], 1.0, _TAU, _VEL, solver="socp")
    assert sol.status is expected


# --------------------------------------------------------------------------
# issue 19: a package of one algorithm family per module, vocabularies as enums


def test_the_top_level_verb_is_the_function_and_the_package_is_not_callable():
    assert mpsensor.intercept is intercept is interception.intercept
    assert not callable(interception)
    assert interception.__name__ == "mpsensor.interception"


@pytest.mark.parametrize(
    "enum, values",
    [
        (InterceptMethod, ("newton", "bracket", "casadi")),
        (TurnRule, ("shortest", "paper")),
        (HolonomicSolver, ("closed_form", "socp")),
    ],
)
def test_vocabularies_are_enums_with_the_former_values(enum, values):
    assert tuple(m.value for m in enum) == values
    assert all(str(m) == m.value for m in enum)


def test_options_accept_plain_strings_and_store_members():
    opts = InterceptOptions(method="casadi", tol=1e-8, turn_rule="paper")
    assert opts.method is InterceptMethod.CASADI and opts.turn_rule is TurnRule.PAPER
    assert opts == InterceptOptions(InterceptMethod.CASADI, 1e-8, TurnRule.PAPER)
    assert InterceptOptions() == InterceptOptions("newton", 1e-9, "shortest")
    with pytest.raises(dataclasses.FrozenInstanceError):
        opts.tol = 1.0  # type: ignore[misc]


def test_a_bad_vocabulary_value_lists_the_allowed_ones():
    with pytest.raises(InvalidArgumentError) as info:
        InterceptOptions(method="secant")
    assert all(m in str(info.value) for m in ("newton", "bracket", "casadi"))
    with pytest.raises(InvalidArgumentError) as info:
        turn_straight_path(_POSE, 1.0, _TAU, turn_rule="near")
    assert "shortest" in str(info.value) and "paper" in str(info.value)


def test_options_must_be_the_record():
    with pytest.raises(InvalidArgumentError) as info:
        intercept(_POSE, 1.0, 1.0, _TAU, _VEL, options={"method": "bracket"})
    assert info.value.argument == "options"


def test_enum_members_and_strings_give_the_same_solution():
    pose = [1.0, 2.0, 0.3]
    by_name = intercept(pose, 1.0, 0.7, [6.0, 4.0], [0.2, -0.1], options=InterceptOptions("casadi"))
    by_member = intercept(
        pose, 1.0, 0.7, [6.0, 4.0], [0.2, -0.1], options=InterceptOptions(InterceptMethod.CASADI)
    )
    assert by_name.time == by_member.time and by_name.stats.solver == "casadi"
    hol = intercept_holonomic([0, 0], 1.0, _TAU, _VEL, solver=HolonomicSolver.SOCP)
    assert hol.stats.solver == "socp" and type(hol.stats.solver) is str
