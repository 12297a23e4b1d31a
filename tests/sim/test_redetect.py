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


def test_a_missed_planned_entry_is_swept_again_and_detected():
    # seed 2: sensors 1 and 2 detect the target (2.27 s, 6.27 s), sensor 3 is
    # deployed for the third detection and its planned entry draws a miss
    off = _play(False)
    assert _kinds(off) == [("detect", 0), ("detect", 1), ("deploy", 2)]
    assert not off.terminated  # never retried: the target leaves S
    on = _play(True)
    assert on.terminated
    sweeps = [e for e in on.events if e.kind == "deploy" and e.detail.startswith("re-detection")]
    assert sweeps, "no re-plan after the missed entry"
    first = sweeps[0]
    assert first.track is not None and first.time > 6.27
    # the same log up to the sweep: the rule changed nothing before the miss
    head = [e for e in on.events if e.time < first.time]
    assert head == [e for e in off.events if e.time < first.time]
    later = [e for e in on.events if e.kind == "detect" and e.time > first.time]
    assert later and later[0].sensor == first.sensor  # the sweeping sensor detects it
    assert any(e.kind == "pursue" for e in on.events)
    assert any(e.kind == "capture" for e in on.events)


def test_the_sweep_is_repeated_while_the_track_is_in_s():
    # seed 38: two sweeps miss too; the third detects
    on = _play(True, seed=38)
    sweeps = [e for e in on.events if e.kind == "deploy" and "re-detection" in e.detail]
    assert len(sweeps) >= 2
    assert on.terminated


def test_deterministic():
    assert _play(True).events == _play(True).events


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
    assert len(sweeps) >= 4
    assert res.terminated
