"""The tracking metrics of every game: the game summary and the sweep records."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

import mpsensor
from mpsensor.association import MotMetrics, gospa, ospa
from mpsensor.io import load_scenario
from mpsensor.sim.network import TrackBook
from mpsensor.sweep import SweepSpec
from mpsensor.sweep.games import make_game
from mpsensor.sweep.records import GAME_RECORD_FIELDS, GameRecord
from mpsensor.sweep.replay import compare_records
from mpsensor.sweep.run import play_game
from mpsensor.tracks import fit_track

ROOT = Path(__file__).resolve().parents[2]
NEW = (
    "ospa",
    "gospa",
    "gospa_localisation",
    "gospa_missed",
    "gospa_false",
    "track_purity",
    "track_completeness",
    "id_switches",
    "fragmentations",
)


@pytest.fixture(scope="module")
def sc2():
    sc = load_scenario(ROOT / "problems" / "scenario2.toml")
    return sc, mpsensor.simulate(sc)


def test_book_uses_the_estimate_of_the_time():
    """The estimate at a sampled time is the track's last one made at or before it."""
    sc = load_scenario(ROOT / "problems" / "scenario2.toml")
    book = TrackBook(sc, sc.game)
    early = fit_track([0.0, 1.0], [[0.0, 0.0], [1.0, 0.0]])  # x = t
    late = fit_track([0.0, 1.0], [[0.0, 5.0], [1.0, 5.0]])  # y = 5
    book.history = {3: [(1.0, early), (2.0, late), (4.0, None)]}
    times = [0.5, 1.5, 3.0, 5.0]
    truth = [np.array([[t, 0.0], [np.nan, np.nan]]) for t in times]
    m = book.mot(times, truth)
    # 0.5: no estimate yet (missed); 1.5: exact; 3.0: 5 m off (missed + false); 5.0: deleted
    per = [math.sqrt(0.5), 0.0, 1.0, math.sqrt(0.5)]
    assert m.gospa == pytest.approx(np.mean(per))
    assert m.gospa_false == pytest.approx(0.5 / 4)
    assert m.ospa == pytest.approx(np.mean([1.0, 0.0, 1.0, 1.0]))
    assert (m.n_frames, m.fragmentations, m.id_switches) == (4, 0, 0)


def test_game_summary_holds_the_metrics(sc2):
    sc, res = sc2
    mot = res.summary.association.mot
    assert isinstance(mot, MotMetrics)
    assert (mot.cutoff, mot.order, mot.n_frames) == (1.0, 2.0, len(res.times))
    # no noise, no false alarm: exact estimates, pure and complete tracks
    assert mot.gospa_localisation < 1e-12 and mot.gospa_false == 0.0
    assert (mot.purity, mot.completeness, mot.id_switches, mot.fragmentations) == (1.0, 1.0, 0, 0)
    # each frame misses at most the targets in S, at c^2 / 2 each
    present = (~np.isnan(res.target_positions[:, :, 0])).sum(axis=1)
    assert 0 < mot.gospa_missed <= 0.5 * present.mean() + 1e-12
    assert 0 < mot.ospa <= 1.0 and 0 < mot.gospa
    d = res.summary.to_dict()["association"]["mot"]
    assert d["gospa"] == mot.gospa and set(d) >= {"ospa", "purity", "id_switches"}


def test_truth_mode_tracks_perfectly_once_detected(sc2):
    sc, _ = sc2
    res = mpsensor.simulate(sc, dataclasses.replace(sc.game, association="truth"))
    mot = res.summary.association.mot
    assert mot.gospa_localisation < 1e-12 and mot.gospa_false == 0.0
    assert (mot.purity, mot.id_switches) == (1.0, 0)


@pytest.fixture(scope="module")
def game():
    params = next(iter(SweepSpec(n_sensors=9, n_targets=3, t_max=120).games()))
    return params, play_game(params)


def test_sweep_record_has_the_metrics_at_its_end(game):
    params, rec = game
    assert rec["error"] is None
    assert tuple(rec)[-len(NEW) :] == NEW and GAME_RECORD_FIELDS[-len(NEW) :] == NEW
    mot = mpsensor.simulate(make_game(params), params.game_config(120)).summary.association.mot
    assert rec["gospa"] == mot.gospa and rec["ospa"] == mot.ospa
    assert rec["track_purity"] == mot.purity
    assert (rec["id_switches"], rec["fragmentations"]) == (mot.id_switches, mot.fragmentations)
    assert GameRecord.from_dict(rec).to_dict() == rec


def test_old_record_loads_and_replays(game):
    _, rec = game
    old = {k: v for k, v in rec.items() if k not in NEW}
    loaded = GameRecord.from_dict(old)
    assert all(getattr(loaded, k) is None for k in NEW)
    assert compare_records(old, rec).identical
    assert not compare_records(rec, {**rec, "gospa": rec["gospa"] + 1.0}).identical


def test_failed_game_has_no_metrics():
    params = next(iter(SweepSpec(n_sensors=9, n_targets=3, t_max=120).games()))
    failed = GameRecord.failed(params, RuntimeError("boom")).to_dict()
    assert all(failed[k] is None for k in NEW)


def test_metrics_agree_with_the_set_functions():
    truth, est = [[0.0, 0.0], [2.0, 0.0]], [[0.1, 0.0]]
    assert gospa(truth, est).distance == pytest.approx(math.sqrt(0.01 + 0.5))
    assert ospa(truth, est) == pytest.approx(math.sqrt((0.01 + 1.0) / 2))
