"""Target motion models: targets that start inside S, and targets reflected at
the walls of S (``motion = "reflect"``: the target stays in S, each reflection
restarting its track; a stand-in for App. C's maintained straight track).

References: an independent event-by-event reflection (time to the next wall,
flip the velocity component, repeat) for positions and bounce times, and the
closed-form entry time of a straight leg into a disk for detections across
a bounce.
"""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from mpsensor.errors import ScenarioError
from mpsensor.io import parse_scenario
from mpsensor.scenario import GameConfig, Platform, Scenario, Sensor, Target, Workspace
from mpsensor.sim import GameState, simulate
from mpsensor.tracks import Detection

L = 10.0


def _reflect_reference(origin, velocity, t_end, side=L):
    """Legs of a specular reflection, event by event: [(t_start, p_start, v)]."""
    legs = [(0.0, np.array(origin, float), np.array(velocity, float))]
    t = 0.0
    while True:
        t0, p, v = legs[-1]
        hits = []
        for c in range(2):
            if v[c] > 0:
                hits.append((side - p[c]) / v[c])
            elif v[c] < 0:
                hits.append(-p[c] / v[c])
        dt = min(h for h in hits if h > 1e-12)
        t = t0 + dt
        if t > t_end:
            return legs
        q = p + dt * v
        w = v.copy()
        for c in range(2):
            if abs(q[c]) < 1e-9 or abs(q[c] - side) < 1e-9:
                w[c] = -w[c]
        legs.append((t, q, w))


def _position(legs, t):
    t0, p, v = [leg for leg in legs if leg[0] <= t][-1]
    return p + (t - t0) * v


def _entry_time(p, v, t0, centre, r):
    """First time >= t0 at which p + (t - t0) v enters the disk (closed form)."""
    w = p - centre
    a, b, c = v @ v, 2 * w @ v, w @ w - r * r
    disc = b * b - 4 * a * c
    if disc < 0:
        return None
    s = (-b - math.sqrt(disc)) / (2 * a)
    return t0 + s if s >= 0 else None


# ---------------------------------------------------------------- the record


def test_start_inside_and_entry_point_are_exclusive():
    t = Target(None, 0.3, 0.5, start=(4.0, 5.0))
    assert t.origin.tolist() == [4.0, 5.0] and t.entry_point is None
    assert t.position(2.0) == pytest.approx([4.0 + math.cos(0.3), 5.0 + math.sin(0.3)])
    for kwargs in ({}, {"start": (1.0, 1.0)}):
        entry = (0.0, 1.0) if "start" in kwargs else None
        with pytest.raises(ScenarioError, match="exactly one of entry_point"):
            Target(entry, 0.0, 1.0, **kwargs)
    with pytest.raises(ScenarioError, match="motion: must be one of"):
        Target((0.0, 1.0), 0.0, 1.0, motion="bounce")


def test_scenario_checks_a_start_point():
    sensors = (Sensor((5.0, 5.0), 1.0, v_max=1.0, omega_max=1.0),)
    with pytest.raises(ScenarioError, match=r"targets\[0\]\.start: must lie in the workspace"):
        Scenario(Workspace(L), sensors, (Target(None, 0.0, 0.5, start=(11.0, 5.0)),))
    with pytest.raises(ScenarioError, match=r"targets\[0\]\.heading: .*\(start on the left side"):
        Scenario(Workspace(L), sensors, (Target(None, math.pi, 0.5, start=(0.0, 5.0)),))
    # any heading from a point strictly inside
    Scenario(Workspace(L), sensors, (Target(None, math.pi, 0.5, start=(3.0, 5.0)),))


def test_toml_keys_start_and_motion():
    text = """
schema_version = 1
k = 2
[workspace]
side = 10.0
[[sensors]]
position = [5.0, 5.0]
radius = 1.0
v_max = 1.0
omega_max = 2.0
[[targets]]
start = [2.0, 3.0]
heading = 0.5
speed = 0.4
motion = "reflect"
[[targets]]
entry_point = [0.0, 3.0]
heading = 0.0
speed = 0.4
"""
    sc = parse_scenario(tomllib.loads(text))
    a, b = sc.targets
    assert a.start == (2.0, 3.0) and a.motion == "reflect" and a.exit_time(L) == math.inf
    assert b.entry_point == (0.0, 3.0) and b.motion == "cross" and b.exit_time(L) == 25.0
    with pytest.raises(ScenarioError, match=r"targets\[0\]\.motion"):
        parse_scenario(tomllib.loads(text.replace('"reflect"', '"orbit"')))


@pytest.mark.parametrize(
    ("origin", "heading"),
    [((2.0, 3.0), 0.5), ((0.0, 7.3), -0.9), ((9.0, 9.0), 2.2), ((0.0, 0.0), math.pi / 4)],
)
def test_reflected_positions_and_bounces_match_an_event_by_event_reference(origin, heading):
    v = 0.7 * np.array([math.cos(heading), math.sin(heading)])
    t = Target(None, heading, 0.7, start=origin, motion="reflect")
    legs = _reflect_reference(origin, v, 200.0)
    times = np.linspace(0.0, 200.0, 997)
    got = t.position(times, side=L)
    want = np.array([_position(legs, s) for s in times])
    assert np.abs(got - want).max() < 1e-9
    assert np.all((got >= 0) & (got <= L))
    bounces = t.course_changes(0.0, 200.0, L)
    assert bounces == pytest.approx([leg[0] for leg in legs[1:]], abs=1e-9)
    # each half-open interval owns the bounces at its end: steps see every bounce once
    steps = np.linspace(0.0, 200.0, 41)
    pieces = [t.course_changes(a, b, L) for a, b in zip(steps[:-1], steps[1:], strict=True)]
    assert np.concatenate(pieces) == pytest.approx(bounces, abs=1e-12)
    for s0, _p, v_leg in legs:  # velocity on each leg
        assert t.velocity_at(s0 + 1e-6, L) == pytest.approx(v_leg)
    with pytest.raises(ValueError, match="side"):
        t.position(1.0)


# ---------------------------------------------------------------- the game


def test_detection_right_after_a_bounce_is_exact():
    """A step of 2 s holds a bounce on the right wall and, 1.56 s later, the
    entry into a disk next to that wall, which the straight line (no bounce)
    never meets: the engine splits the step at the bounce, and the detection
    time is the closed-form root on the post-bounce leg."""
    heading = 0.3
    target = Target(None, heading, 0.5, start=(6.0, 2.0), motion="reflect")
    centre, r = np.array([9.0, 3.9]), 0.5
    sensors = (Sensor(tuple(centre), r), Sensor((2.0, 8.0), 1.0, v_max=1.0, omega_max=2.0))
    sc = Scenario(Workspace(L), sensors, (target,), k=3)
    res = simulate(sc, GameConfig(dt=2.0, t_max=20.0))
    bounce = res.events_of("bounce")[0]
    det = res.events_of("detect")[0]
    v = target.velocity
    t_wall = (L - 6.0) / v[0]
    assert bounce.time == pytest.approx(t_wall, abs=1e-12)
    wall = np.array([L, 2.0 + t_wall * v[1]])
    want = _entry_time(wall, np.array([-v[0], v[1]]), t_wall, centre, r)
    assert want is not None and math.floor(want / 2.0) == math.floor(t_wall / 2.0)  # one step
    assert _entry_time(np.array([6.0, 2.0]), v, 0.0, centre, r) is None  # the unbent line
    assert det.time == pytest.approx(want, abs=1e-9)
    assert det.position == pytest.approx(target.position(want, side=L), abs=1e-12)


def _zigzag():
    """A target that bounces off the top, left and right walls, then crosses three
    detectors on its fourth leg (right to left); a pursuer waits below."""
    plat = Platform.square(0.25)
    detectors = tuple(
        Sensor(p, 0.6, platform=plat) for p in [(7.0, 4.885), (5.0, 4.375), (3.0, 3.865)]
    )
    pursuer = Sensor((1.5, 1.0), 1.0, platform=plat, v_max=1.2, omega_max=2.0)
    target = Target(None, math.pi - 0.25, 0.5, start=(9.0, 9.5), motion="reflect")
    return Scenario(Workspace(L), (*detectors, pursuer), (target,), k=3, k_partial=2)


def test_reflecting_target_bounces_several_times_and_is_captured():
    """The reflecting stand-in: the target stays in S.  It bounces three times
    (each bounce restarts its track) before the three detectors of its fourth
    leg see it at three moments; the pursuer then captures it."""
    sc = _zigzag()
    res = simulate(sc, GameConfig(dt=0.05, t_max=200.0, policy="static"))
    (cap,) = res.events_of("capture")
    bounces = [e for e in res.events_of("bounce") if e.time < cap.time]
    assert len(bounces) == 3
    assert bounces[-1].position[0] == pytest.approx(L)  # off the right wall
    assert res.terminated and not res.events_of("escape")
    (o,) = res.summary.outcomes
    assert o.fate == "captured" and o.track_restarts == 3 and o.capturing_sensor == 3
    leg = [e for e in res.events_of("detect") if bounces[-1].time < e.time <= cap.time]
    assert [e.sensor for e in leg[:3]] == [0, 1, 2]
    assert (
        o.fully_observed_time == pytest.approx(leg[2].time)
        and o.pursuit_time == o.fully_observed_time
    )
    # each detection is the closed-form entry of the fourth leg into the disk
    wall = np.array(bounces[-1].position)
    v4 = sc.targets[0].velocity_at(bounces[-1].time + 1e-9, L)
    for e in leg[:3]:
        c, rad = np.array(sc.sensors[e.sensor].position), sc.sensors[e.sensor].radius
        assert e.time == pytest.approx(_entry_time(wall, v4, bounces[-1].time, c, rad), abs=1e-9)
    pos = res.target_positions[np.isfinite(res.target_positions[:, 0, 0]), 0]
    assert np.all((pos >= 0) & (pos <= L))


def test_a_reflecting_target_never_escapes():
    sc = _zigzag()
    sc = sc.replace(sensors=sc.sensors[3:])  # the pursuer alone cannot get k = 3 detections
    res = simulate(sc, GameConfig(dt=0.5, t_max=400.0, policy="static"))
    assert not res.events_of("escape") and len(res.events_of("bounce")) > 15
    (o,) = res.summary.outcomes
    assert (o.fate, o.end_time) == ("inside", 400.0) and o.stage in ("unobserved", "seen")
    assert o.track_restarts == len(res.events_of("bounce"))


@pytest.mark.parametrize("association", ["tracker", "truth"])
def test_a_bounce_restarts_the_track(association):
    """Two detections on the first leg make the track partially observed; the
    bounce off the right wall restarts it, so the next detection (on the way
    back) is its first again, not its third.  With ground-truth association
    the oracle is told of the bounce; the associator is not: the track's
    estimate leaves S at the wall, where the track is deleted."""
    plat = Platform.square(0.25)
    sensors = (
        Sensor((3.0, 5.1), 0.6, platform=plat),
        Sensor((6.0, 5.25), 0.6, platform=plat),
        Sensor((2.0, 8.0), 1.0, platform=plat, v_max=1.0, omega_max=2.0),
    )
    target = Target(None, 0.05, 0.5, start=(1.0, 5.0), motion="reflect")
    sc = Scenario(Workspace(L), sensors, (target,), k=3, k_partial=2)
    res = simulate(sc, GameConfig(dt=0.05, t_max=30.0, policy="static", association=association))
    bounce = res.events_of("bounce")[0]
    dets = res.events_of("detect")
    assert [e.time < bounce.time for e in dets] == [True, True, False]
    k = int(np.searchsorted(res.times, bounce.time))
    assert res.target_states[k - 1, 0] == "partially_observed"
    assert res.target_states[k, 0] == "unobserved"
    assert res.target_states[-1, 0] == "seen"  # one detection on the new leg
    assert not res.events_of("pursue")
    (first, second) = sorted(res.tracks)  # track 1 of the first leg, 2 of the way back
    assert res.tracks[first][-1] == (pytest.approx(bounce.time), None)  # deleted at the wall
    assert res.tracks[second] == []  # seen once: no estimate
    assert [e.track for e in dets] == [first, first, second]
    (o,) = res.summary.outcomes
    assert o.stage == "seen" and len(o.detection_times) == 3 and o.track_restarts == 1


@pytest.mark.parametrize("association", ["tracker", "truth"])
def test_restart_track_frees_the_pursuer_and_the_deployed(association):
    """With ground-truth association a bounce restarts the target's track: its
    pursuer returns to detection mode, the sensor deployed for it is free, each
    cancellation is logged.  The associator is told nothing."""
    plat = Platform.square(0.25)
    sensors = tuple(
        Sensor(p, 1.0, platform=plat, v_max=1.0, omega_max=2.0)
        for p in [(2.0, 2.0), (5.0, 5.0), (8.0, 8.0)]
    )
    target = Target(None, 0.0, 0.3, start=(1.0, 1.0), motion="reflect")
    sc = Scenario(Workspace(L), sensors, (target,), k=3)
    g = GameState(sc, GameConfig(association=association))
    for t in (1.0, 2.0, 3.0):
        g.time = t
        p = g.target_position(0)
        g.observe([Detection(t, (float(p[0]), float(p[1])), 2, 0)])
    (tid,) = g.live_tracks
    g.live_tracks[tid].pursuer = 0
    g.sensors[0].mode, g.sensors[0].pursuing = "pursuit", tid
    g.deployed_for[1] = tid
    g.targets[0].restarts += 1  # the engine counts the bounce
    g.restart_track(0)
    if association == "tracker":
        assert g.sensors[0].mode == "pursuit" and g.deployed_for[1] == tid
        return
    assert tid not in g.live_tracks and g.tracks[tid][-1] == (3.0, None)
    assert g.sensors[0].mode == "detection" and g.deployed_for[1] is None
    (cancel,) = [e for e in g.events if e.kind == "cancel"]
    assert (cancel.sensor, cancel.track, cancel.target) == (0, tid, 0)
    assert g.targets[0].mode == "unobserved" and g.targets[0].restarts == 1
