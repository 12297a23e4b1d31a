"""The pursuit fallback (issue 22, ``[game] fallback``; :mod:`mpsensor.sim.guidance`).

References are independent: the pure-pursuit capture time against the
pursuit curve integrated numerically; the commanded heading against
``atan2`` of the line of sight; the interception point of (3.16) against the
quadratic of a straight-line pursuer; which games the fallback changes against
the paper's rule on the same seeds."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from mpsensor.decomposition import decompose
from mpsensor.errors import ScenarioError
from mpsensor.scenario import (
    Controller,
    GameConfig,
    Obstacle,
    PursuitFallback,
    Scenario,
    Sensor,
    Target,
    Workspace,
)
from mpsensor.sim import simulate
from mpsensor.sim.guidance import (
    GuidancePlan,
    early_replan,
    pure_pursuit_plan,
    pure_pursuit_time,
)
from mpsensor.sim.stepping import GameRun
from mpsensor.status import Status

L = 10.0


def _pursuit_curve_time(p, q, v_target, u, dt=1e-4, eps=1e-3):
    """The pure-pursuit curve integrated (midpoint rule) until the distance is < eps."""
    p, q, vt = (np.asarray(a, dtype=float) for a in (p, q, v_target))
    t = 0.0
    while True:
        d = q - p
        r = math.hypot(*d)
        if r < eps:
            return t + r / (u + 1e-12)  # the last sliver, head-on
        mid_p = p + 0.5 * dt * u * d / r
        mid_d = q + 0.5 * dt * vt - mid_p
        p = p + dt * u * mid_d / math.hypot(*mid_d)
        q = q + dt * vt
        t += dt


@pytest.mark.parametrize(
    ("p", "q", "vt"),
    [
        ((0.0, 0.0), (3.0, 0.0), (0.5, 0.0)),  # straight away: r / (u - v)
        ((0.0, 0.0), (2.0, 1.0), (0.0, 0.6)),  # crossing
        ((1.0, 4.0), (3.0, 1.0), (-0.3, 0.4)),  # oblique, coming closer
    ],
)
def test_pure_pursuit_time_is_that_of_the_integrated_pursuit_curve(p, q, vt):
    u = 1.0
    los = np.subtract(q, p)
    closed = pure_pursuit_time(math.hypot(*los), u, los, np.asarray(vt))
    assert closed == pytest.approx(_pursuit_curve_time(p, q, vt, u), rel=2e-3)


def test_pure_pursuit_time_is_inf_for_a_target_as_fast():
    assert pure_pursuit_time(2.0, 1.0, np.array([1.0, 0.0]), np.array([0.0, 1.0])) == math.inf


def test_the_plan_in_the_open_heads_along_the_line_of_sight():
    dec = decompose(Workspace(L), None, 0.3)
    start, q, v = np.array([2.0, 3.0]), np.array([6.0, 7.5]), np.array([0.2, -0.1])
    plan = pure_pursuit_plan(dec, start, 1.0, q, v, L)
    assert isinstance(plan, GuidancePlan) and plan.status is Status.OPTIMAL_INACCURATE
    assert plan.law is PursuitFallback.PURE_PURSUIT and plan.status.ok
    np.testing.assert_allclose(plan.waypoints, [start, q])
    d = plan.waypoints[1] - plan.waypoints[0]
    assert math.atan2(d[1], d[0]) == pytest.approx(math.atan2(7.5 - 3.0, 6.0 - 2.0))
    los = q - start
    u, w = 1.0, math.hypot(*v)
    cos = float(los @ v) / (math.hypot(*los) * w)
    assert plan.time == pytest.approx(math.hypot(*los) * (u + w * cos) / (u * u - w * w))
    assert pure_pursuit_plan(dec, start, 0.2, q, v, L) is None  # not slower than the pursuer


def test_the_plan_goes_around_an_obstacle():
    box = Obstacle([[4, 4], [6, 4], [6, 6], [4, 6]])
    dec = decompose(Workspace(L, [box]), None, 0.3)
    plan = pure_pursuit_plan(dec, np.array([5.0, 1.0]), 1.0, np.array([5.0, 9.0]), np.zeros(2), L)
    assert plan is not None and len(plan.waypoints) > 2
    poly = shapely.Polygon(box.vertices)
    assert not shapely.LineString(plan.waypoints).intersects(poly)


def _chase(fallback, *, noise=0.0, controller="exact"):
    """A target east along y = 5 at 0.5 m/s, fully observed at t = 15 (x = 7.5, two
    static disks); a pursuer at (4.8, 5.3) of 1 m/s is too far behind for
    (3.16) to have a root in S (the target leaves at t = 20), but a pursuer
    steering at it comes within the capture radius 0.5 m before it leaves."""
    sensors = (
        Sensor((6.5, 5.0), 0.5),
        Sensor((8.0, 5.0), 0.5),
        Sensor((4.8, 5.3), 0.05, v_max=1.0, omega_max=2.0),
    )
    sc = Scenario(Workspace(L), sensors, (Target((0.0, 5.0), 0.0, 0.5, t0=0.0),), k=2)
    cfg = GameConfig(
        dt=0.05,
        t_max=30.0,
        policy="static",
        capture_radius=0.5,
        capture_timeframe=0.0,
        measurement_noise=noise,
        seed=3,
        fallback=fallback,
        controller=controller,
    )
    return sc, cfg


def _interception_time_from_behind():
    """The straight-line pursuer's (3.16) root: |tau(15) + t v - p| = u t."""
    w, v, u = np.array([7.5 - 4.8, 5.0 - 5.3]), np.array([0.5, 0.0]), 1.0
    a, b, c = v @ v - u * u, 2 * w @ v, w @ w
    return (-b - math.sqrt(b * b - 4 * a * c)) / (2 * a)


def test_no_reachable_point_gets_the_guidance_law_and_a_capture():
    t_hit = _interception_time_from_behind()
    assert 7.5 + 0.5 * t_hit > L  # the point lies outside S: no root inside S
    kinds = {}
    for fb in ("none", "pure_pursuit"):
        res = simulate(*_chase(fb))
        kinds[fb] = [(str(e.kind), round(e.time, 2), e.detail) for e in res.events]
    assert [k for k, _, _ in kinds["none"]] == ["detect", "detect", "escape"]
    pursue = [e for e in kinds["pure_pursuit"] if e[0] == "pursue"]
    assert len(pursue) == 1 and pursue[0][1] == 15.0 and "pure_pursuit fallback" in pursue[0][2]
    capture = [e for e in kinds["pure_pursuit"] if e[0] == "capture"]
    assert len(capture) == 1 and 15.0 < capture[0][1] < 20.0


def test_the_law_steers_at_the_estimate_and_leaves_it_when_a_point_is_reachable():
    run = GameRun(*_chase("pure_pursuit", noise=0.02))  # seed 3
    while run.state.time < 15.0 - 1e-9:
        run.step()
    g = run.state
    plan = g.planner.following[2]
    assert isinstance(plan, GuidancePlan)
    tid = g.sensors[2].pursuing
    est = g.book.estimate(tid)
    # the aim is the tracker's prediction (the pursuer sees nothing yet), not the truth
    np.testing.assert_allclose(plan.point, est.position_at(g.time), atol=1e-12)
    assert not np.allclose(plan.point, g.target_position(0), atol=1e-6)
    d = plan.waypoints[-1] - plan.waypoints[0]
    p = g.pose(2)[:2]
    assert math.atan2(d[1], d[0]) == pytest.approx(
        math.atan2(plan.point[1] - p[1], plan.point[0] - p[0])
    )
    assert early_replan(g, 2, g.time + g.config.dt)  # guided: every step
    # a leg towards the pursuer has a point in S again: (3.16) wins over the law
    back = g.planner.plan_interception(2, tid, (est.position_at(g.time), -est.velocity, False))
    assert back is not None and back.status.ok and not isinstance(back, GuidancePlan)
    same = g.planner.plan_interception(2, tid, (est.position_at(g.time), est.velocity, False))
    assert isinstance(same, GuidancePlan)


def test_a_point_inside_an_obstacle_keeps_the_papers_rule():
    """Targets cross obstacles: a point inside one becomes reachable when the
    target comes out; the track waits (pursued at t = 8) with or without the law."""
    ws = Workspace(L, [Obstacle([[3.5, 4], [6, 4], [6, 6], [3.5, 6]])])
    sensors = (
        Sensor((1.5, 5.0), 0.5),
        Sensor((3.0, 5.0), 0.5),
        Sensor((3.0, 2.0), 0.05, v_max=1.0, omega_max=2.0),
    )
    sc = Scenario(ws, sensors, (Target((0.0, 5.0), 0.0, 0.5, t0=0.0),), k=2)
    for fb in ("none", "pure_pursuit"):
        cfg = GameConfig(dt=0.05, t_max=30.0, policy="static", capture_radius=0.3, fallback=fb)
        res = simulate(sc, cfg)
        pursue = [e for e in res.events if str(e.kind) == "pursue"]
        assert [e.time for e in pursue] == [pytest.approx(8.0)]
        assert "fallback" not in pursue[0].detail
        assert sum(str(e.kind) == "capture" for e in res.events) == 1


def test_the_default_is_the_papers_rule_and_the_key_is_validated():
    assert GameConfig().fallback is PursuitFallback.NONE
    a = simulate(*_chase("none"))
    sc, cfg = _chase("none")
    b = simulate(sc, GameConfig(**{**cfg.given(), "fallback": "none"}))
    assert [repr(e) for e in a.events] == [repr(e) for e in b.events]
    with pytest.raises(ScenarioError, match='fallback: must be one of "none", "pure_pursuit"'):
        GameConfig(fallback="proportional")


def test_with_the_mpc_a_guided_pursuer_replans_at_the_mpc_period():
    sc, cfg = _chase("pure_pursuit", controller="mpc")
    assert cfg.controller is Controller.MPC
    run = GameRun(sc, cfg)
    plans = []
    while not run.step():
        g = run.state
        if g.sensors[2].pursuing is not None and (not plans or plans[-1] != g.sensors[2].last_plan):
            plans.append(g.sensors[2].last_plan)
    period = cfg.control_steps() * cfg.dt
    gaps = np.diff(plans)
    assert len(gaps) > 10 and np.all(gaps >= period - 1e-9)
    assert np.all(gaps <= period + 1e-9)


def test_a_periodic_replan_keeps_a_moving_interception_path():
    """follow_plan(keep=True): the law waits until the pursuer has arrived."""
    from types import SimpleNamespace

    from mpsensor.channel import PursuitPlan
    from mpsensor.sim.guidance import follow_plan

    old = PursuitPlan(3.0, np.ones(2), np.zeros((2, 2)), [0], 0, status=Status.OPTIMAL)
    law = GuidancePlan(4.0, np.ones(2), np.zeros((2, 2)), [0], 0, status=Status.OPTIMAL_INACCURATE)
    followed = []

    def game(moving):
        return SimpleNamespace(
            planner=SimpleNamespace(following={0: old}),
            is_moving=lambda i: moving,
            follow=lambda i, w, k: followed.append(i) or True,
        )

    g = game(True)
    assert not follow_plan(g, 0, law, "replan", keep=True) and g.planner.following[0] is old
    assert follow_plan(g, 0, law, "replan") and g.planner.following[0] is law  # a new leg
    g = game(False)
    assert follow_plan(g, 0, law, "replan", keep=True) and g.planner.following[0] is law
    assert followed == [0, 0]
