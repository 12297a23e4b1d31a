"""The game with data association (issue 13, phase B).

References (none comes from the code under test):
- The ground truth the simulator keeps (which target made each detection)
  and the game played with the ground-truth oracle
  (``association = "truth"``): with noise and false alarms off the game with
  the associator must be the same game, event for event, except where the
  detections are genuinely ambiguous (one straight target could have made
  what the associator grouped: :func:`mpsensor.association.consistent`).
- Closed forms: the exit time of a straight target from S, its position at
  a bounce; Poisson counts of false alarms (mean ``rate * sensors * time``,
  standard deviation its square root) and binomial counts of scan
  detections (``p_detect`` per scan).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from mpsensor.association import Associator, consistent
from mpsensor.io import load_scenario
from mpsensor.scenario import GameConfig, Platform, Scenario, Sensor, Target, Workspace
from mpsensor.sim import GameState, StaticPolicy, network, simulate
from mpsensor.sim.network import TrackBook, association_settings
from mpsensor.sweep import SweepSpec
from mpsensor.sweep.games import make_game
from mpsensor.tracks import Detection

PLAT = Platform.square(0.25)


def _key(e):
    """An event as the two games must agree on it (the track ids may differ)."""
    return (str(e.kind), e.time, e.position, e.sensor, e.target, e.sensor_position)


def _spied_games(scenario, config):
    """Both games, with every grouping of each tracker after every update:
    (tracker result, truth result, [(partition, book)] of each)."""
    logs: dict[int, list] = {}
    orig = TrackBook.refresh

    def spy(self, update, now):
        out = orig(self, update, now)
        part = frozenset(
            frozenset((d.time, d.position, d.sensor) for d in rec.track.detections)
            for rec in self.live.values()
        )
        logs.setdefault(id(self), []).append((part, {k: r.track for k, r in self.live.items()}))
        return out

    TrackBook.refresh = spy
    try:
        a = simulate(scenario, dataclasses.replace(config, association="tracker"))
        book_a = logs.pop(next(iter(logs))) if logs else []
        b = simulate(scenario, dataclasses.replace(config, association="truth"))
        book_b = logs.pop(next(iter(logs))) if logs else []
    finally:
        TrackBook.refresh = orig
    return a, b, book_a, book_b


def _same_tracks(a, b):
    """The track ids of two logs with the same events map one to one."""
    pairs = {(x.track, y.track) for x, y in zip(a.events, b.events, strict=True)}
    pairs = {p for p in pairs if p != (None, None)}
    return len({x for x, _ in pairs}) == len(pairs) == len({y for _, y in pairs})


@pytest.mark.parametrize("name", ["scenario2", "scenario1"])
def test_association_changes_nothing_in_the_papers_scenarios(name):
    """With noise and false alarms off: every event of the game with the
    associator is the event of the game with ground-truth association."""
    sc = load_scenario(f"problems/{name}.toml")
    cfg = GameConfig.from_scenario(sc)
    assert cfg.association == "tracker"  # the default
    a = simulate(sc, cfg)
    b = simulate(sc, dataclasses.replace(cfg, association="truth"))
    assert [_key(e) for e in a.events] == [_key(e) for e in b.events]
    assert _same_tracks(a, b) and a.terminated
    assert np.array_equal(a.sensor_states, b.sensor_states)
    m = a.summary.association.metrics
    assert (m.purity, m.swaps, m.false_tracks, m.missed_targets) == (1.0, 0, 0, 0)


def _random_games(seeds):
    spec = SweepSpec(n_sensors=(9,), n_targets=(3,), seeds=tuple(seeds), t_max=(120.0,))
    for params in spec.games():
        cfg = GameConfig(
            dt=params.dt,
            t_max=params.t_max,
            capture_timeframe=params.capture_timeframe,
            replan_interval=params.replan_interval,
            seed=params.seed,
        )
        yield make_game(params), cfg


def _check_departures(seeds):
    """Each random game is the ground truth's, or departs from it only where the
    detections are ambiguous; until then the events agree.  Returns the
    number of identical games."""
    identical = 0
    for sc, cfg in _random_games(seeds):
        a, b, la, lb = _spied_games(sc, cfg)
        if [_key(e) for e in a.events] == [_key(e) for e in b.events]:
            assert _same_tracks(a, b)
            identical += 1
            continue
        # the first update where the trackers group the detections differently
        settings = association_settings(sc, cfg)
        at = next(k for k, (x, y) in enumerate(zip(la, lb, strict=False)) if x[0] != y[0])
        groups = la[at][1].values()
        mixed = [
            tr for tr in groups if len({(d.time, d.position) for d in tr.detections}) > 1
        ]  # every track is checked: those of one target are consistent by construction
        for tr in mixed:
            assert consistent(list(tr.detections), settings), (cfg.seed, tr)
        assert any(len(tr.detections) > 1 for tr in mixed), cfg.seed
        # and until the departure the games are the same
        t_dep = max(d.time for tr in groups for d in tr.detections)
        before_a = [_key(e) for e in a.events if e.time < t_dep]
        before_b = [_key(e) for e in b.events if e.time < t_dep]
        assert before_a == before_b, cfg.seed
    return identical


def test_random_games_depart_from_the_ground_truth_only_where_ambiguous():
    seeds = range(12)
    assert _check_departures(seeds) >= 10


@pytest.mark.slow
def test_random_games_depart_from_the_ground_truth_only_where_ambiguous_long():
    seeds = range(12, 112)
    assert _check_departures(seeds) >= 85


def test_detections_reach_the_associator_without_their_target(monkeypatch):
    seen = []
    orig = Associator.update

    def spy(self, detections):
        seen.extend([detections] if isinstance(detections, Detection) else detections)
        return orig(self, detections)

    monkeypatch.setattr(Associator, "update", spy)
    sc = load_scenario("problems/scenario2.toml")
    res = simulate(sc, GameConfig.from_scenario(sc, false_alarm_rate=0.1, t_max=12.0, seed=3))
    assert len(seen) == res.summary.detections + res.summary.false_alarms > 10
    assert all(d.target is None for d in seen)
    # the log keeps the truth, and the track each detection went to
    dets = res.events_of("detect")
    assert all(e.target is not None and e.track is not None for e in dets)
    assert all(e.target is None for e in res.events_of("false_alarm"))


# ---------------------------------------------------------------- tracks that go away


def _line_of_detectors(v_max=1.2, target=None, t_max=40.0, **game):
    """Three static detectors along y = 5 and a mobile pursuer; a target along
    y = 5.2 at 0.3 m/s from the left wall (it leaves S at t = 33.3 s)."""
    sensors = tuple(Sensor((x, 5.0), 0.8, platform=PLAT) for x in (1.5, 3.0, 4.5))
    sensors += (Sensor((9.0, 9.0), 0.6, platform=PLAT, v_max=v_max, omega_max=2.0),)
    target = target or Target((0.0, 5.2), 0.0, 0.3)
    sc = Scenario(Workspace(10.0), sensors, (target,), k=3)
    return sc, GameConfig(dt=0.1, t_max=t_max, policy="static", **game)


@pytest.mark.parametrize("association", ["tracker", "truth"])
def test_a_pursuit_ends_when_the_track_says_its_target_left_s(association):
    """A capture needs 30 s close to the target, longer than it stays in S:
    when the target leaves S the network is not told; the track's estimate
    leaves S at the same moment (noise-free: the line is exact), the track is
    deleted then and the pursuit cancelled; the game ends at once (nothing
    left to do)."""
    sc, cfg = _line_of_detectors(capture_timeframe=30.0, association=association)
    res = simulate(sc, cfg)
    (pursue,) = res.events_of("pursue")
    (esc,) = res.events_of("escape")
    assert esc.time == pytest.approx(10.0 / 0.3)
    (cancel,) = res.events_of("cancel")
    assert cancel.sensor == pursue.sensor and cancel.track == pursue.track
    assert "left S by its estimate" in cancel.detail
    assert cancel.time == pytest.approx(esc.time, abs=1e-6)
    k = int(np.searchsorted(res.times, cancel.time))
    assert res.sensor_modes[k, 3] == "detection"
    assert res.summary.end_reason == "cleared" and not res.terminated
    assert res.end_time == pytest.approx(esc.time) and res.times[-1] < esc.time + 0.1 + 1e-9
    (o,) = res.summary.outcomes
    assert (o.fate, o.stage) == ("escaped", "pursued")


def _bounce_game(monkeypatch=None, *, manoeuvres=True):
    """A reflecting target turns at the right wall while it is pursued (a
    capture needs 5 s close to it)."""
    if not manoeuvres:
        plain = network.association_settings
        monkeypatch.setattr(
            network,
            "association_settings",
            lambda sc, cfg: dataclasses.replace(plain(sc, cfg), manoeuvres=False),
        )
    target = Target(None, 0.0, 0.45, start=(0.5, 5.2), motion="reflect")
    sensors = tuple(Sensor((x, 5.0), 0.8, platform=PLAT) for x in (4.0, 6.0, 8.0))
    sensors += (Sensor((9.0, 8.5), 0.6, platform=PLAT, v_max=1.0, omega_max=2.0),)
    sc = Scenario(Workspace(10.0), sensors, (target,), k=3)
    cfg = GameConfig(dt=0.1, t_max=40.0, policy="static", capture_timeframe=5.0)
    return simulate(sc, cfg)


def test_a_bounce_drops_the_pursued_track_and_a_new_one_starts(monkeypatch):
    """Without legs (``manoeuvres=False``): the associator is not told, the
    estimate leaves S at the wall, the pursuit is cancelled there; the
    detections of the way back make a new track."""
    res = _bounce_game(monkeypatch, manoeuvres=False)
    bounce = res.events_of("bounce")[0]
    assert bounce.time == pytest.approx(9.5 / 0.45)
    (first, *_) = res.events_of("pursue")
    cancels = res.events_of("cancel")
    assert cancels and cancels[0].time == pytest.approx(bounce.time, abs=1e-6)
    assert cancels[0].track == first.track
    back = [e for e in res.events_of("detect") if e.time > bounce.time]
    assert back and all(e.track != first.track for e in back)
    assert not res.events_of("manoeuvre")


def test_a_bounce_is_a_new_leg_of_the_pursued_track():
    """With legs: the pursuit is cancelled when the estimate leaves S at the
    wall; the second detection of the way back makes a new leg of the same
    track, from the bounce (logged "manoeuvre"), and it is pursued again
    and captured."""
    res = _bounce_game()
    bounce = res.events_of("bounce")[0]
    (first, *later) = res.events_of("pursue")
    (leg,) = res.events_of("manoeuvre")
    assert leg.track == first.track and leg.target == 0
    tau = float(leg.detail.split("t = ")[1].split(" s")[0])
    assert tau == pytest.approx(bounce.time, abs=1e-4)
    back = [e for e in res.events_of("detect") if e.time > bounce.time]
    assert back[1].time == leg.time and all(e.track == first.track for e in back[1:])
    assert later and later[0].time == leg.time and later[0].track == first.track
    (cap,) = res.events_of("capture")
    assert cap.track == first.track and res.summary.end_reason == "captured"


class _FalseTrackPolicy(StaticPolicy):
    """At its first three coverage ticks a false alarm of sensor 0, the three
    on a line (a target at 0.2 m/s along y = 8 that is not there): a
    confirmed track for the network; the static policy's pursuer goes after
    it."""

    def __init__(self):
        self.ticks = 0

    def on_coverage_update(self, game):
        self.ticks += 1
        if self.ticks > 3:
            return
        t = game.time
        decide = game.observe([Detection(t, (1.0 + 0.2 * t, 8.0), 0, None)])[1]
        for tid in decide:
            if game.live_tracks[tid].mode == "fully_observed":
                assert self.on_fully_observed(game, tid)


def test_a_pursuit_gives_up_when_nothing_is_where_its_track_says():
    """The pursuer catches up with the false track's prediction: inside its
    disk by more than the gate, no target there; after ``pursuit_timeout``
    it gives up, the track is dropped, the pursuer returns to detection mode."""
    sensors = (
        Sensor((0.5, 0.5), 0.5, platform=PLAT),
        Sensor((6.0, 6.0), 1.0, platform=PLAT, v_max=1.0, omega_max=2.0),
    )
    # never seen, in S until t_max; straight (legs off: with legs the silence
    # refutes the track first, tests/association/test_legs_refuted.py)
    target = Target(None, math.pi, 0.2, start=(9.0, 1.0))
    sc = Scenario(Workspace(10.0), sensors, (target,), k=3)
    cfg = GameConfig(dt=0.1, t_max=30.0, coverage_update_interval=3.0, pursuit_timeout=1.5)
    res = simulate(sc, cfg, policy=_FalseTrackPolicy())
    (pursue,) = res.events_of("pursue")
    assert pursue.target is None  # the truth: a track of false alarms
    (cancel,) = res.events_of("cancel")
    assert cancel.sensor == 1 and "saw nothing" in cancel.detail
    assert pursue.time + 1.5 <= cancel.time <= pursue.time + 12.0
    k = int(np.searchsorted(res.times, cancel.time + 1e-9))
    assert set(res.sensor_modes[k:, 1]) == {"detection"}
    assoc = res.summary.association
    assert (assoc.lost, assoc.pursuits, assoc.false_pursuits) == (1, 1, 1)
    assert res.tracks[pursue.track][-1] == (pytest.approx(cancel.time), None)
    assert res.summary.end_reason == "t_max" and not res.events_of("capture")


def test_a_deployment_for_a_deleted_track_is_cancelled():
    """The faithful policy deploys a sensor for a partially observed track;
    the target leaves S before the sensor arrives: when the track's estimate
    leaves S the deployment is cancelled (the sensor stops)."""
    sensors = (
        Sensor((8.5, 5.0), 1.0, platform=PLAT),
        Sensor((9.5, 5.2), 1.0, platform=PLAT),
        Sensor((1.0, 1.0), 0.5, platform=PLAT, v_max=0.6, omega_max=2.0),
    )
    target = Target(None, 0.0, 0.45, start=(7.0, 5.1))  # leaves S at t = 6.67 s
    far = Target(None, 0.3, 0.2, start=(9.0, 1.0), motion="reflect")  # unseen, keeps the game on
    sc = Scenario(Workspace(10.0), sensors, (target, far), k=3)
    res = simulate(sc, GameConfig(dt=0.1, t_max=30.0, policy="faithful"))
    (deploy,) = res.events_of("deploy")
    (esc,) = res.events_of("escape")
    (cancel,) = res.events_of("cancel")
    assert cancel.sensor == deploy.sensor == 2 and cancel.track == deploy.track
    assert cancel.time == pytest.approx(esc.time, abs=1e-6) and "deployment" in cancel.detail
    k = int(np.searchsorted(res.times, cancel.time))
    assert np.allclose(res.sensor_states[k + 1 :, 2], res.sensor_states[k + 1, 2])


# ---------------------------------------------------------------- the end of a game


def test_the_game_ends_when_every_target_is_captured_or_gone():
    """Two targets: the first captured, the second leaves S unseen; the game
    ends when it leaves, long before t_max.  A reflecting target never
    leaves: that game runs to t_max."""
    sensors = tuple(Sensor((x, 5.0), 0.8, platform=PLAT) for x in (1.5, 3.0, 4.5))
    sensors += (Sensor((9.0, 9.0), 0.6, platform=PLAT, v_max=1.2, omega_max=2.0),)
    targets = (Target((0.0, 5.2), 0.0, 0.3), Target((3.0, 0.0), math.pi / 2 - 0.2, 0.4))
    sc = Scenario(Workspace(10.0), sensors, targets, k=3)
    res = simulate(sc, GameConfig(dt=0.1, t_max=200.0, policy="static"))
    fates = [o.fate for o in res.summary.outcomes]
    assert fates == ["captured", "escaped"]
    exit_2 = sc.targets[1].exit_time(10.0)
    cap = res.events_of("capture")[0].time
    assert res.end_time == pytest.approx(max(cap, exit_2))
    assert res.summary.end_reason == "cleared" and res.times[-1] < 200.0
    stuck = Scenario(
        Workspace(10.0),
        sensors[3:],
        (Target(None, 0.3, 0.2, start=(9.0, 1.0), motion="reflect"),),
        k=3,
    )
    res = simulate(stuck, GameConfig(dt=0.5, t_max=50.0, policy="static"))
    assert res.summary.end_reason == "t_max" and res.times[-1] == 50.0
    assert res.summary.outcomes[0].fate == "inside"


def test_k_beyond_reach_ends_when_the_targets_are_gone(monkeypatch):
    """The audit's ``k = 10**18``: no track can be fully observed, the game ends
    when both targets have left S (not at t_max).

    The work budget refuses this game at factor 1: its estimate charges a
    re-plan per expected detection event over all of ``t_max`` (5.7e7 units),
    while the straight targets leave S by 40 s and the game takes under a
    second (an over-estimate stated in problems/README.md); the test raises the
    budget as a user who means it does."""
    monkeypatch.setenv("MPSENSOR_WORK_BUDGET", "10")
    sc = load_scenario("problems/scenario2.toml")
    sc = dataclasses.replace(sc, k=10**18)
    res = simulate(sc, GameConfig.from_scenario(sc, t_max=1000.0))
    assert res.summary.end_reason == "cleared" and res.end_time < 40.0
    exits = sorted(t.exit_time(10.0) for t in sc.targets)
    assert res.end_time == pytest.approx(exits[-1])
    assert [o.fate for o in res.summary.outcomes] == ["escaped", "escaped"]


# ---------------------------------------------------------------- the detection models


class _Watch(StaticPolicy):
    """Watch only: nobody pursues, nobody moves."""

    def on_fully_observed(self, game, track):
        return False


def test_scan_model_detections():
    """Scans at multiples of ``scan_interval``; each detection is a target
    inside the disk then, detected with probability ``p_detect`` per scan
    (binomial count, 4 standard deviations); false alarms per scan are
    Poisson of mean ``false_alarm_rate * scan_interval`` per sensor."""
    target = Target(None, 0.0, 0.1, start=(4.0, 5.0), motion="reflect")
    # a static disk the target crosses (inside it for 40 s
    # each way) and a pursuer in a corner that never sees it
    sensors = (Sensor((5.0, 5.0), 2.0), Sensor((0.5, 0.5), 0.3, v_max=1.0, omega_max=2.0))
    sc = Scenario(Workspace(10.0), sensors, (target,), k=3)
    cfg = GameConfig(
        dt=0.1,
        t_max=200.0,
        detection_model="scan",
        scan_interval=0.5,
        p_detect=0.7,
        false_alarm_rate=0.4,
        seed=5,
    )
    res = simulate(sc, cfg, policy=_Watch())
    dets = res.events_of("detect")
    assert dets and not res.events_of("escape")
    for e in dets + res.events_of("false_alarm"):
        assert e.time / 0.5 == pytest.approx(round(e.time / 0.5), abs=1e-9)
    for e in dets:  # the target inside the disk at the scan, exact (no noise)
        q = sc.targets[0].position(e.time, 10.0)
        assert e.position == pytest.approx(tuple(q), abs=1e-12)
        assert math.dist(q, (5.0, 5.0)) <= 2.0
    inside = [
        t
        for t in np.arange(0, 200.0, 0.5)
        if math.dist(sc.targets[0].position(t, 10.0), (5.0, 5.0)) <= 2.0
    ]
    n, p = len(inside), 0.7
    assert abs(len(dets) - n * p) <= 4 * math.sqrt(n * p * (1 - p))
    fa = len(res.events_of("false_alarm"))
    mean = 0.4 * 0.5 * 400 * 2  # per sensor and scan, 400 scans, 2 sensors
    assert abs(fa - mean) <= 4 * math.sqrt(mean)


def test_entry_model_false_alarms_are_poisson_per_sensor_second():
    sc, cfg = _line_of_detectors(t_max=100.0, false_alarm_rate=0.25, seed=2)
    sc = dataclasses.replace(sc, targets=())
    with pytest.warns(UserWarning):
        res = simulate(sc, cfg)
    assert res.summary.false_alarms == 0  # no target: nothing is played
    target = Target(None, 0.3, 0.2, start=(9.0, 1.0), motion="reflect")
    sc = dataclasses.replace(sc, targets=(target,), k=10**6)
    res = simulate(sc, dataclasses.replace(cfg, t_max=100.0))
    mean = 0.25 * 4 * 100.0
    assert abs(res.summary.false_alarms - mean) <= 4 * math.sqrt(mean)
    for e in res.events_of("false_alarm"):
        c = res.sensor_states[int(np.searchsorted(res.times, e.time)) - 1, e.sensor, :2]
        assert math.dist(e.position, c) <= sc.sensors[e.sensor].radius + 1e-9


def test_association_settings_of_a_game():
    """The speed bounds are the targets' (or the [game] keys); the entry gate
    only when S is empty at t = 0."""
    sc, cfg = _line_of_detectors()
    s = association_settings(sc, cfg)
    assert (s.speed_min, s.speed_max, s.t_start, s.k, s.noise) == (0.3, 0.3, 0.0, 3, 0.0)
    s = association_settings(sc, dataclasses.replace(cfg, target_speed_max=2.0))
    assert (s.speed_min, s.speed_max) == (0.3, 2.0)
    inside = dataclasses.replace(sc, targets=(Target(None, 0.0, 0.3, start=(5.0, 5.0)),))
    assert association_settings(inside, cfg).t_start is None
    with pytest.raises(ValueError, match="target_speed_max"):
        GameConfig(target_speed_min=1.0, target_speed_max=0.5)
    g = GameState(sc, cfg)
    assert g.book.settings == s.__class__(**{**dataclasses.asdict(association_settings(sc, cfg))})


def test_a_pursuit_is_replanned_on_a_new_leg():
    """A target at 0.45 m/s along y = 2 turns by 90 degrees at t = 9 s while it
    is pursued: the second detection after the turn makes a new leg of its
    track (from t = 9 s); the game logs "manoeuvre" with the pursuer and the
    pursuer re-plans at once (a ``replan`` path), still after that track."""
    from mpsensor.sim.records import PathKind

    sc = load_scenario("problems/scenario2.toml")
    # targets that may manoeuvre: the network's prior turns legs on
    sc = dataclasses.replace(
        sc, targets=tuple(dataclasses.replace(t, motion="manoeuvre") for t in sc.targets)
    )
    g = GameState(sc, GameConfig(dt=0.1))

    def pos(t):
        return (1.0 + 0.45 * t, 2.0) if t <= 9 else (5.05, 2.0 + 0.45 * (t - 9))

    for k, t in enumerate((1.0, 4.0, 7.0)):
        g.time = t
        g.observe([Detection(t, pos(t), k, target=0)])
    plan = g.planner.plan_interception(1, 1)
    assert plan is not None and plan.status.ok and g.pursue(1, 1, plan)
    for k, t in enumerate((11.0, 13.0)):
        g.time = t
        _, decide = g.observe([Detection(t, pos(t), 3 + k, target=0)])
    assert decide == [1]
    (leg,) = [e for e in g.journal.events if e.kind == "manoeuvre"]
    assert (leg.time, leg.sensor, leg.track, leg.target) == (13.0, 1, 1, 0)
    assert "new leg from t = 9 s" in leg.detail
    paths = [(p.time, p.sensor, p.kind) for p in g.journal.planned_paths(20.0)]
    assert paths == [(7.0, 1, PathKind.PURSUE), (13.0, 1, PathKind.REPLAN)]
    assert g.sensors[1].pursuing == 1 and g.book.live[1].pursuer == 1
    tr = g.book.live[1].track
    assert [leg.start for leg in tr.legs] == [1.0, 9.0] and tr.estimate.speed == pytest.approx(0.45)
    assert list(g.book.live) == [1]  # the tentative track of t = 11 s is explained otherwise


def test_legs_follow_the_scenarios_motion_model():
    """The motion model is the network's prior: straight ("cross") targets
    give one line per track, any other model turns legs on."""
    sc = load_scenario("problems/scenario2.toml")
    assert network.association_settings(sc, sc.game).manoeuvres is False
    bouncing = dataclasses.replace(
        sc, targets=tuple(dataclasses.replace(t, motion="reflect") for t in sc.targets)
    )
    assert network.association_settings(bouncing, bouncing.game).manoeuvres is True
