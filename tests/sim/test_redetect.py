"""Re-detection sweeps (``[game] redetect``, :mod:`mpsensor.sim.redetect`)."""

from __future__ import annotations

import dataclasses
import tomllib

import pytest

from mpsensor import simulate
from mpsensor.errors import ScenarioError
from mpsensor.io import load_scenario, parse_scenario
from mpsensor.scenario import GAME_KEYS, GameConfig, Scenario, Sensor, Target, Workspace


def _line_game() -> Scenario:
    """Three sensors along a target's track (the ``simulate`` docstring's game)."""
    sensors = tuple(Sensor((x, 5.0), 1.0, v_max=1.0, omega_max=2.0) for x in (2.0, 4.0, 6.0))
    return Scenario(Workspace(10.0), sensors, (Target((0.0, 5.5), 0.0, 0.5),), k=3, k_partial=2)


def _play(redetect: bool, *, seed: int = 2, p: float = 0.6):
    cfg = GameConfig(
        dt=0.1, t_max=30.0, policy="faithful", p_detect=p, seed=seed, redetect=redetect
    )
    return simulate(_line_game(), cfg)


def _kinds(res):
    return [(str(e.kind), e.sensor) for e in res.events if e.kind in ("detect", "deploy")]


def test_a_track_seen_once_is_swept_and_detected_again():
    # seed 2: without the rule sensor 1 detects the target at 2.27 s, sensor 2 at
    # 6.27 s, and sensor 3's planned entry draws a miss: the target leaves S
    off = _play(False)
    assert _kinds(off) == [("detect", 0), ("detect", 1), ("deploy", 2)]
    assert not off.terminated
    on = _play(True)
    first = next(e for e in on.events if "re-detection" in e.detail)
    # the first act: a seen-once sweep at the first tick after the one detection
    assert first.detail.startswith("re-detection (seen once)")
    assert first.kind == "deploy" and first.time == pytest.approx(2.5)
    assert [e for e in on.events if e.time < first.time] == [
        e for e in off.events if e.time < first.time
    ]
    # the sweeping sensor's disk moves onto the target: the second detection,
    # earlier than the natural one
    second = [e for e in on.events if e.kind == "detect"][1]
    assert second.sensor == first.sensor and first.time < second.time < 6.27
    assert second.track == first.track
    assert on.terminated and any(e.kind == "capture" for e in on.events)


def test_seen_once_fan_is_the_inward_admissible_velocities():
    from mpsensor.sim.redetect_seen import hypotheses
    from mpsensor.sim.state import GameState

    sc = _line_game()
    cfg = GameConfig(dt=0.1, t_max=30.0, policy="faithful", p_detect=0.6, seed=2, redetect=True)
    game = GameState(sc, cfg)
    from mpsensor.tracks import Detection, DiskEntry

    # sensor 1 at (2, 5) r = 1, at rest: the target entered its disk at (1, 5)
    # at 3 s; the game's targets enter S through its boundary after t = 0
    # (t_start = 0) at 0.5 m/s, so it came from x = 0 at most 1.5 m back
    assert game.book.settings.t_start == 0.0
    game.time = 3.0
    game.observe([Detection(3.0, (1.0, 5.0), 0, 0, DiskEntry((2.0, 5.0), (0.0, 0.0)))])
    (tid,) = game.live_tracks
    t1, q, v, w = hypotheses(game, tid)
    assert t1 == 3.0 and tuple(q) == (1.0, 5.0)
    speed = (v**2).sum(axis=1) ** 0.5
    s = game.book.settings
    assert (speed >= s.speed_min - 1e-12).all() and (speed <= s.speed_max + 1e-12).all()
    assert (v[:, 0] > 0).all()  # into the disk: a positive x component
    # headings on the 5 degree grid with 1.5 cos(theta) >= 1: |theta| <= 45 deg
    assert len(v) == 19 * len(set(speed.round(9)))
    assert ((w > 0) & (w <= 1)).all()


def test_the_sweep_is_repeated_while_the_track_is_in_s():
    # seed 38: two sweeps miss too; the third detects
    on = _play(True, seed=38)
    sweeps = [e for e in on.events if e.kind == "deploy" and "re-detection" in e.detail]
    assert len(sweeps) >= 2
    assert on.terminated


def test_deterministic():
    assert _play(True).events == _play(True).events
    assert _play(True, seed=38).events == _play(True, seed=38).events


def test_never_acts_at_p_detect_1_line_game():
    off, on = _play(False, p=1.0), _play(True, p=1.0)
    assert on.events == off.events
    assert not any("re-detection" in e.detail for e in on.events)


def test_never_acts_at_p_detect_1_scenario2_log_identical():
    sc = load_scenario("problems/scenario2.toml")
    base = simulate(sc)
    on = simulate(sc, GameConfig.from_scenario(sc, redetect=True))
    assert on.events == base.events
    assert on.end_time == base.end_time
    assert not any("re-detection" in e.detail for e in on.events)


def test_off_by_default_and_a_game_key():
    assert GameConfig().redetect is False
    assert "redetect" in GAME_KEYS
    with pytest.raises(ScenarioError, match=r"redetect: .*got 1"):
        GameConfig(redetect=1)
    text = (
        "schema_version = 1\nk = 3\n[workspace]\nside = 10.0\n"
        "[[sensors]]\nposition = [5.0, 5.0]\nradius = 2.0\nv_max = 1.0\nomega_max = 2.0\n"
        "[[targets]]\nentry_point = [0.0, 5.0]\nheading = 0.0\nspeed = 0.1\n"
        "[game]\nredetect = true\n"
    )
    assert parse_scenario(tomllib.loads(text)).game.redetect is True
    with pytest.raises(ScenarioError, match="redetect"):
        parse_scenario(tomllib.loads(text.replace("redetect = true", 'redetect = "yes"')))


def test_five_missed_sweeps_keep_the_true_track(monkeypatch):
    # the negative evidence weighs a silent entry by (1 - p) = 0.3 and drops a
    # hypothesis below 1e-3: five silent entries (0.3^5 = 2.4e-3) must leave the
    # true track alive, so that the sixth entry's detection joins it
    from mpsensor.sim import events

    seen = {"n": 0}
    detect = events.EventSources._detect

    def scripted(self, i, j, true_pos, *, entry=True):
        seen["n"] += 1
        if 2 < seen["n"] <= 7:  # the planned entry and four sweeps miss
            self.g.rng.random()
            return
        cfg, self.cfg = self.cfg, dataclasses.replace(self.cfg, p_detect=1.0)
        try:
            detect(self, i, j, true_pos, entry=entry)  # a sure detection
        finally:
            self.cfg = cfg

    monkeypatch.setattr(events.EventSources, "_detect", scripted)
    sensors = tuple(Sensor((x, 5.0), 1.0, v_max=1.0, omega_max=2.0) for x in (2.0, 4.0, 6.0))
    sc = Scenario(Workspace(20.0), sensors, (Target((0.0, 5.5), 0.0, 0.3),), k=3, k_partial=2)
    cfg = GameConfig(dt=0.1, t_max=80.0, policy="faithful", p_detect=0.7, seed=0, redetect=True)
    res = simulate(sc, cfg)
    dets = [e for e in res.events if e.kind == "detect"]
    assert seen["n"] >= 8 and len(dets) == 3
    assert len({e.track for e in dets}) == 1  # the third joined the first two
    sweeps = [e for e in res.events if "re-detection" in e.detail]
    # the first sweep is sensor 1's step-back (redetect_seen rule 2b), which
    # gives the second detection; the five misses then fall on later entries
    assert sweeps[0].sensor == 0 and "seen once" in sweeps[0].detail
    assert len(sweeps) >= 3
    assert res.terminated
