"""benchmarks/redetection_causes.py (issue 21): the recorder replays the engine's draw,
the classes come from the truth, and a one-change experiment (``--force``) acts."""

from __future__ import annotations

import sys

from conftest import BENCHMARKS

from mpsensor import simulate
from mpsensor.io import load_scenario
from mpsensor.scenario import GameConfig

sys.path.insert(0, str(BENCHMARKS))
import redetection_causes as C  # noqa: E402


def _cfg(sc, seed):
    return GameConfig.from_scenario(sc, p_detect=0.7, seed=seed, detection_model="entry")


def _log(res):
    return [(e.kind, e.time, e.sensor, e.target, e.position, e.detail) for e in res.events]


def test_the_recorder_leaves_the_game_unchanged_and_records_every_entry():
    sc = load_scenario(C.SCENARIO)
    plain = simulate(sc, _cfg(sc, 500))
    with C.Recorder() as rec:
        wrapped = simulate(sc, _cfg(sc, 500))
    assert _log(wrapped) == _log(plain)
    hits = [(e["t"], e["sensor"], e["target"]) for e in rec.entries if e["hit"]]
    dets = [(e.time, e.sensor, e.target) for e in plain.events if e.kind == "detect"]
    assert hits == dets  # every detection is a recorded hit, in order
    assert len(rec.entries) > len(hits)  # and p = 0.7 missed some


def test_classes_and_a_forced_entry():
    sc = load_scenario(C.SCENARIO)
    with C.Recorder() as rec:
        res = simulate(sc, _cfg(sc, 500))
    lost = C.classify(res, rec.entries)
    assert not res.terminated and lost
    for t in lost:  # the class follows from the recorded entries
        n = len(t["detect_times"])
        assert t["class"] in {"pursued", {0: "never_seen", 1: "seen_once"}.get(n, "partial")}
        assert len(t["missed"]) <= t["entries"]
    with C.Recorder(force=100) as rec:  # every miss forced: the p = 1 outcome
        forced = simulate(sc, _cfg(sc, 500))
    assert forced.terminated and all(e["hit"] for e in rec.entries)


def test_recorder_replays_pair_draws_too():
    sc = load_scenario(C.SCENARIO)
    cfg = GameConfig.from_scenario(
        sc, p_detect=0.7, seed=2877, detection_model="entry", detection_draws="pair"
    )
    plain = simulate(sc, cfg)
    with C.Recorder():
        wrapped = simulate(sc, cfg)
    assert _log(wrapped) == _log(plain)


def test_game_settings_and_constants_parse_their_items():
    assert C.game_settings(
        ["late_pursuit=true", "seen_sweeps=2", "detection_draws=pair", "pursuit_timeout=1.5"]
    ) == {"late_pursuit": True, "seen_sweeps": 2, "detection_draws": "pair", "pursuit_timeout": 1.5}
    from mpsensor.sim import redetect_seen, search

    got = C.constants(["redetect_seen.REMAINING=1", "search.N_SPEEDS=3", "redetect_seen.BOUNCE="])
    assert got == [
        (redetect_seen, "REMAINING", True),
        (search, "N_SPEEDS", 3),
        (redetect_seen, "BOUNCE", ()),
    ]
    assert redetect_seen.REMAINING is False  # parsed, not set
