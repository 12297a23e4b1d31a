"""Which track a capture drops (issue 21: seeds 729 and 744 of Scenario 2).

A pursuer that catches another target on its way to its own must drop the
track of the target it caught, not the one it pursues
(:meth:`mpsensor.sim.events.EventSources.captured_track`).

The toy (the smallest game that shows it): one mobile pursuer at (5, 1)
facing north; target B comes south along x = 5 from (5, 9.9) at 0.3 m/s and
is detected three times by static disks (radius 1.05 m at x = 6, y = 9, 8, 7),
so the pursuer pursues B's track; target A comes south along x = 5 from
(5, 5.5) at 0.2 m/s, detected twice (disks at y = 4.6 and 3.6): a track with
an estimate, partially observed, that nobody pursues.  The pursuer meets A
head-on on its way to B.

References (none from the code under test): the closed-form positions of the
straight targets, ``y(t) = y0 - v t``; the entry times of a vertical line into
a disk of radius r centred 1 m off it, ``y = y_c + sqrt(r^2 - 1)``; the
default capture radius ``0.02 * side``.
"""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest

from mpsensor import simulate
from mpsensor.io import load_scenario
from mpsensor.scenario import GameConfig, Scenario, Sensor, Target, Workspace
from mpsensor.sim import StaticPolicy
from mpsensor.sim.events import EventSources

SIDE = 10.0
EPS = 0.02 * SIDE  # the default capture radius, m
V_A, Y_A = 0.2, 5.5  # target A (index 0): speed (m/s), start y (m)
V_B, Y_B = 0.3, 9.9  # target B (index 1)
DY = math.sqrt(1.05**2 - 1.0)  # a line 1 m from a disk's centre enters it DY above


def _toy(a_sensors: bool = True) -> Scenario:
    south = -math.pi / 2
    sensors = [
        Sensor((5.0, 1.0), 0.3, heading=math.pi / 2, v_max=1.0, omega_max=2.0),
        Sensor((6.0, 9.0), 1.05),
        Sensor((6.0, 8.0), 1.05),
        Sensor((6.0, 7.0), 1.05),
    ]
    if a_sensors:
        sensors += [Sensor((6.0, 4.6), 1.05), Sensor((6.0, 3.6), 1.05)]
    targets = (
        Target(None, south, V_A, start=(5.0, Y_A)),
        Target(None, south, V_B, start=(5.0, Y_B)),
    )
    return Scenario(Workspace(SIDE), tuple(sensors), targets, k=3)


def _play(association: str = "tracker", **kw):
    cfg = GameConfig(dt=0.05, t_max=40.0, association=association, **kw)
    return simulate(_toy(), cfg, policy=StaticPolicy())


def _captures(res):
    return [(e.target, e.track) for e in res.events_of("capture")]


def test_the_toy_is_what_it_says():
    res = _play()
    dets = [(e.target, e.sensor, e.time) for e in res.events_of("detect")][:5]
    # B enters the disks at y = 9 + DY, 8 + DY, 7 + DY; A at 4.6 + DY, 3.6 + DY
    t_b = [(Y_B - y - DY) / V_B for y in (9.0, 8.0, 7.0)]
    t_a = [(Y_A - y - DY) / V_A for y in (4.6, 3.6)]
    expect = sorted([(1, s, t) for s, t in zip((1, 2, 3), t_b, strict=True)], key=lambda x: x[2])
    expect = sorted(
        expect + [(0, s, t) for s, t in zip((4, 5), t_a, strict=True)], key=lambda x: x[2]
    )
    assert [(j, s) for j, s, _ in dets] == [(j, s) for j, s, _ in expect]
    assert [t for *_, t in dets] == pytest.approx([t for *_, t in expect], abs=1e-6)
    (first, *_) = res.events_of("pursue")
    assert first.track == 1 and first.target == 1  # the pursuer goes for B's track
    assert first.time == pytest.approx(t_b[-1], abs=1e-6)


def test_a_capture_on_the_way_drops_the_caught_targets_track():
    res = _play()
    cap_a, cap_b = res.events_of("capture")
    # A is caught first, on the way; the network drops A's track (2), not B's (1)
    assert (cap_a.target, cap_a.track) == (0, 2)
    assert cap_a.position[1] == pytest.approx(Y_A - V_A * cap_a.time, abs=1e-9)
    d = math.dist(cap_a.position, cap_a.sensor_position)
    assert d <= EPS + 1e-9  # the caught target is within the capture radius
    assert "track 2 dropped" in cap_a.detail and "pursuit of track 1 goes on" in cap_a.detail
    # the pursuit of B's track goes on and catches B: no cancel, no new track
    assert (cap_b.target, cap_b.track) == (1, 1)
    assert cap_b.position[1] == pytest.approx(Y_B - V_B * cap_b.time, abs=1e-9)
    assert not res.events_of("cancel")
    assert res.terminated and cap_b.time < 15.0


def test_the_old_rule_drops_the_pursued_track(monkeypatch):
    """Today's rule (the pursued track is dropped) loses B's track: the network
    keeps a track for the caught A and B leaves its pursuer's mind."""
    monkeypatch.setattr(
        EventSources, "captured_track", lambda self, i, t: (self.g.sensors[i].pursuing, "")
    )
    res = _play()
    cap_a = res.events_of("capture")[0]
    assert (cap_a.target, cap_a.track) == (0, 1)  # A caught, B's track dropped
    after = [e for e in res.events if e.time > cap_a.time and e.kind == "pursue"]
    assert after[0].track == 2 and after[0].target == 0  # pursues the captured target
    assert [e.track for e in res.events_of("cancel")] == [2]  # ... in vain
    monkeypatch.undo()
    fixed = _play()
    assert res.end_time > fixed.end_time + 5.0


def test_ground_truth_association_plays_the_same_rule_and_the_same_game():
    """The oracle drops the caught target's track too (the rule reads only the
    network's tracks, not the association), so the two games' event logs are
    the same when the groupings are (issue 21's random game 12 departed only
    by this: before, the oracle always dropped the pursued track)."""
    truth, tracker = _play("truth"), _play()
    assert _captures(truth) == [(0, 2), (1, 1)]
    assert "track 2 dropped" in truth.events_of("capture")[0].detail
    assert [_key(e) for e in truth.events] == [_key(e) for e in tracker.events]


def _key(e):
    return (str(e.kind), e.time, e.position, e.sensor, e.target, e.track, e.detail)


def test_random_game_12_is_identical_to_ground_truth():
    """Issue 21's random game 12 (``SweepSpec(n_sensors=9, n_targets=3,
    t_max=120)``, restricted prior): pursuer 9 catches target 2 at 39.24 s on
    its way to target 3.  Both associations drop target 2's track and go on
    to catch target 3 (before, the oracle dropped the pursued track and the
    game ended at 58.74 s, target 3 escaped, against 39.77 s)."""
    from mpsensor.sweep import SweepSpec
    from mpsensor.sweep.games import make_game

    spec = SweepSpec(
        n_sensors=(9,), n_targets=(3,), seeds=(12,), t_max=(120.0,), target_prior=("restricted",)
    )
    (params,) = spec.games()
    sc, cfg = make_game(params), params.game_config()
    games = [simulate(sc, dataclasses.replace(cfg, association=a)) for a in ("tracker", "truth")]
    logs = [[_key(e) for e in r.events] for r in games]
    assert logs[0] == logs[1]
    caps = games[1].events_of("capture")
    assert [(e.sensor, e.target) for e in caps] == [(8, 0), (8, 1), (8, 2)]  # sensor 9
    assert "track 2 dropped" in caps[1].detail and caps[1].time == pytest.approx(39.239, abs=1e-3)
    assert games[1].terminated and games[1].end_time == pytest.approx(39.766, abs=1e-3)


def test_no_track_within_the_gate_drops_the_pursued_track():
    """Without A's disks A has one detection (the pursuer's own entry), so no
    estimate: no candidate, and the pursued track is dropped (the old rule)."""
    cfg = GameConfig(dt=0.05, t_max=40.0)
    res = simulate(_toy(a_sensors=False), cfg, policy=StaticPolicy())
    cap = res.events_of("capture")[0]
    assert (cap.target, cap.track, cap.detail) == (0, 1, "")


def test_with_measurement_noise_the_gate_grows_and_still_finds_the_caught_track():
    res = _play(measurement_noise=0.01, seed=3)
    cap_a = res.events_of("capture")[0]
    assert (cap_a.target, cap_a.track) == (0, 2)
    gate = float(cap_a.detail.split("gate ")[1].split(" m")[0])
    assert gate > EPS  # the track's own uncertainty is added to the capture radius


@pytest.mark.parametrize("seed", [729, 744])
def test_scenario2_seeds_729_744_drop_the_caught_targets_track(seed, monkeypatch):
    """The finding: at p_detect 0.7 (entry, redetect and search on) the pursuer
    of target 2's track caught target 1 at 4.94 s; the fix drops target 1's
    track and the game terminates (before: target 2 left S untracked).  Played
    with the re-detection policy of the finding (no early sweeps, step-backs or
    best-first order, which came later and change these games, and the search's one
    speed per line of that time)."""
    from mpsensor.sim import redetect, redetect_seen, search

    monkeypatch.setattr(search, "N_SPEEDS", 1)
    monkeypatch.setattr(redetect, "EARLY_TICKS", 0.0)
    monkeypatch.setattr(redetect_seen, "BOUNCE", ())
    monkeypatch.setattr(redetect_seen, "BEST_FIRST", False)
    sc = load_scenario("problems/scenario2.toml")
    cfg = GameConfig.from_scenario(
        sc, p_detect=0.7, seed=seed, detection_model="entry", redetect=True, search=True
    )
    res = simulate(sc, cfg)
    first = res.events_of("capture")[0]
    assert first.time == pytest.approx(4.938, abs=1e-3)
    assert first.target == 0
    # the dropped track is target 1's (index 0): every detection it holds is
    in_it = {e.target for e in res.events_of("detect") if e.track == first.track}
    assert in_it == {0}
    assert res.terminated


# --------------------------------------------------------------------------
# the rule itself, on a stub game (distances by hand)


class _Est:
    def __init__(self, x: float, y: float):
        self.p = np.array([x, y])

    def position_at(self, t: float) -> np.ndarray:
        return self.p


def _stub(pursued: int, tracks: dict, gates: dict, truth: bool = False):
    """An EventSources without a game: a pursuer at the origin pursuing
    ``pursued``; ``tracks`` id -> (x, y) or None (no estimate)."""
    live = {
        tid: SimpleNamespace(track=SimpleNamespace(estimate=None if xy is None else _Est(*xy)))
        for tid, xy in tracks.items()
    }
    g = SimpleNamespace(
        sensors=[SimpleNamespace(pursuing=pursued)],
        live_tracks=live,
        pose=lambda i, t: np.array([0.0, 0.0, 0.0]),
        book=SimpleNamespace(gate_radius=lambda tid, t: gates.get(tid, 0.0)),
    )
    return SimpleNamespace(g=g, eps=EPS, truth=truth)


def _rule(*args, **kw):
    return EventSources.captured_track(_stub(*args, **kw), 0, 1.0)


def test_the_pursued_track_within_its_gate_is_dropped_even_if_another_is_nearer():
    assert _rule(1, {1: (0.15, 0.0), 2: (0.05, 0.0)}, {}) == (1, "")


def test_the_nearest_track_within_its_gate_when_the_pursued_one_is_outside():
    drop, detail = _rule(1, {1: (3.0, 0.0), 2: (0.0, 0.19), 3: (0.12, 0.0), 4: None}, {})
    assert drop == 3 and "track 3 dropped" in detail and "(0.12 m, gate 0.2 m)" in detail


def test_the_gate_is_the_capture_radius_plus_the_tracks_gate_radius():
    # 0.25 m away: outside eps = 0.2 alone, inside with a 0.06 m gate radius
    assert _rule(1, {1: (3.0, 0.0), 2: (0.25, 0.0)}, {})[0] == 1
    assert _rule(1, {1: (3.0, 0.0), 2: (0.25, 0.0)}, {2: 0.06})[0] == 2


def test_ties_go_to_the_lowest_id_and_truth_plays_the_same_rule():
    assert _rule(1, {1: (3.0, 0.0), 5: (0.1, 0.0), 4: (0.0, 0.1)}, {})[0] == 4
    for truth in (False, True):
        assert _rule(1, {1: (3.0, 0.0), 2: (0.0, 0.0)}, {}, truth=truth)[0] == 2
