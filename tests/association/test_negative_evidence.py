"""Missed detections as evidence (issue 21): the silence seam, the game's
sensor trail, and the refutable departures of the random games."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
import pytest

from mpsensor.association import AssociationSettings, Associator
from mpsensor.association.gates import fit_line
from mpsensor.association.silence import SilenceModel, silence_likelihood
from mpsensor.errors import InvalidArgumentError
from mpsensor.scenario import GameConfig, Platform, Scenario, Sensor, Target, Workspace
from mpsensor.sim.network import SensorTrail, TrackBook
from mpsensor.tracks import Detection

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from benchmarks import negative_evidence as ne  # noqa: E402

SETTINGS = AssociationSettings(k=3, speed_min=0.2, speed_max=1.0, side=10.0)


def _play(assoc):
    a = [c.track for c in assoc.update(Detection(2.0, (1.0, 5.0), 0)).changes]
    b = assoc.update(Detection(6.0, (3.0, 5.0), 2))
    return a, b, [len(t.detections) for t in assoc.tracks]


def test_likelihood_and_settings():
    assert silence_likelihood(0, 1.0) == 1.0
    assert silence_likelihood(3, 1.0) == 0.0
    assert silence_likelihood(2, 0.7) == pytest.approx(0.09)
    for bad in (dict(p_detect=0.0), dict(p_detect=1.5), dict(min_silence_likelihood=1.0)):
        with pytest.raises(InvalidArgumentError, match=next(iter(bad))):
            dataclasses.replace(SETTINGS, **bad)
    with pytest.raises(InvalidArgumentError, match="silence"):
        Associator(SETTINGS, silence=3)


def test_a_silent_entry_refutes_a_hypothesis_with_p_detect_one():
    calls = []

    def silent(line, t0, t1):
        calls.append((t0, t1))
        return 1

    assert isinstance(silent, SilenceModel)
    assert _play(Associator(SETTINGS))[2] == [2]  # positive evidence: one track
    assert _play(Associator(SETTINGS, silence=silent))[2] == [1, 1]  # refuted: two
    assert calls and calls[0] == (2.0, 6.0)
    # p_detect < 1: weighed, kept above the threshold, dropped below it
    soft = dataclasses.replace(SETTINGS, p_detect=0.5)
    assert _play(Associator(soft, silence=silent))[2] == [2]
    strict = dataclasses.replace(soft, min_silence_likelihood=0.6)
    assert _play(Associator(strict, silence=silent))[2] == [1, 1]


def _trail(path=((5.0, 5.0), (5.0, 5.0)), detection_model="entry"):
    plat = Platform.square(0.25)
    sc = Scenario(
        Workspace(10.0),
        (Sensor(path[0], 1.0, platform=plat, v_max=1.0, omega_max=2.0),),
        (Target((0.0, 5.0), 0.0, 0.5),),
        k=3,
    )
    cfg = GameConfig(dt=0.1, t_max=40.0, detection_model=detection_model)
    book = TrackBook(sc, cfg)
    for t in np.arange(0.0, 40.01, 0.1):
        w = t / 40.0
        book.trail.record(0, t, (1 - w) * np.array(path[0]) + w * np.array(path[1]))
    return book


def _line(y, t=(0.0, 2.0), x=(1.0, 2.0)):
    return fit_line(np.array(t), np.array([[x[0], y], [x[1], y]]))


def test_the_trail_counts_silent_entries():
    book = _trail()
    assert isinstance(book.tracker, Associator) and book.tracker._silence is book.trail
    # along y = 5 at 0.5 m/s: into the disk at x = 4 (t = 6 s)
    assert book.trail(_line(5.0), 0.0, 5.9) == 0  # not yet
    assert book.trail(_line(5.0), 0.0, 10.0) == 1
    assert book.trail(_line(5.9995), 0.0, 30.0) == 0  # 0.5 mm deep: within 1e-3 r
    assert book.trail(_line(5.99), 0.0, 30.0) == 1  # 10 mm deep
    book.detections.append(Detection(6.0, (4.0, 5.0), 0))  # the sensor reported it
    assert book.trail(_line(5.0), 0.0, 10.0) == 0


def test_the_trail_follows_a_moving_sensor_and_counts_scans():
    # the sensor moves up from (5, 1) to (5, 9) in 40 s: meets y = 5 at t = 20 s
    book = _trail(((5.0, 1.0), (5.0, 9.0)))
    line = _line(5.0, t=(0.0, 2.0), x=(0.0, 0.5))  # 0.25 m/s: at x = 5 at t = 20 s
    assert book.trail(line, 0.0, 15.0) == 0
    assert book.trail(line, 0.0, 40.0) == 1
    scans = _trail(detection_model="scan")
    dt = scans.trail.scan
    n = scans.trail(_line(5.0), 0.0, 10.0)  # inside for 6 < t < 10
    assert n == len([k for k in range(1, 100) if 6.0 < k * dt < 10.0]) > 0


@pytest.mark.parametrize(("seed", "line_term_settles"), [(28, False), (39, False), (67, True)])
def test_the_refutable_departures_are_gone(seed, line_term_settles, monkeypatch):
    """The issue's seeds: without the negative evidence (and the likelihood
    ranking, off), the independent checker (benchmarks/negative_evidence.py:
    sensors' trajectories and the detection log, not the gates) refutes the
    first departure; with it, the game is the ground truth's.  The likelihood's
    line term alone (no silence) settles seed 67 too, not 28 or 39."""
    import mpsensor.sim.network as network

    ((_, sc, cfg),) = list(ne.random_games([seed]))
    same, refuted, (t_a, t_b) = ne.check_game(sc, cfg)
    assert same and not refuted and t_a == t_b
    monkeypatch.setattr(SensorTrail, "__call__", lambda self, line, t0, t1: 0)
    monkeypatch.setattr(
        SensorTrail, "counts", lambda self, lines, t0, t1: np.zeros(len(lines), int)
    )
    same, refuted, _ = ne.check_game(sc, cfg)
    assert bool(same) is line_term_settles and bool(refuted) is not line_term_settles
    orig = network.association_settings
    monkeypatch.setattr(
        network,
        "association_settings",
        lambda *a: dataclasses.replace(orig(*a), likelihood_ties=False),
    )
    same, refuted, (t_a, t_b) = ne.check_game(sc, cfg)
    assert not same and refuted and t_a > t_b


def _uncut(trail):
    """A copy of ``trail`` (the same records) that keeps nothing and never cuts a path:
    every line is in every sensor's box at all times."""
    copy = SensorTrail.__new__(SensorTrail)
    copy.__dict__.update(trail.__dict__, cache=None, _kept={}, _by_sensor={}, _seen=0)

    def everywhere(p0, v, tc, t0, t1):
        shape = (len(tc), len(copy.radii))
        return np.full(shape, -np.inf), np.full(shape, np.inf)

    copy._in_box = everywhere
    return copy


def _three_sensors(rng, detection_model):
    """Three mobile sensors (radii 1, 1.5, 0.8 m) at random places in a 10 m square,
    and the game's book of them (its trail empty)."""
    plat = Platform.square(0.25)
    sensors = tuple(
        Sensor(tuple(rng.uniform(2, 8, 2)), r, platform=plat, v_max=1.0, omega_max=2.0)
        for r in (1.0, 1.5, 0.8)
    )
    sc = Scenario(Workspace(10.0), sensors, (Target((0.0, 5.0), 0.0, 0.5),), k=2)
    return sensors, TrackBook(sc, GameConfig(dt=0.1, t_max=40.0, detection_model=detection_model))


@pytest.mark.parametrize("detection_model", ["entry", "scan"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_trails_batched_counts_are_its_counts(detection_model, seed):
    """``SensorTrail.counts`` (the survival's grid at once) equals the count line by
    line, and both the count over the whole path (no cut to the times a line is
    near the sensor): three sensors on random walks, random reports, a grid of
    lines from two boundary points and lines through random points, intervals
    inside and past the records."""
    rng = np.random.default_rng(seed)
    sensors, book = _three_sensors(rng, detection_model)
    trail = book.trail
    pos = np.array([s.position for s in sensors])
    for t in np.arange(0.0, 30.01, 0.25):
        pos = np.clip(pos + rng.normal(0, 0.04, pos.shape) * (rng.random(3) < 0.7)[:, None], 1, 9)
        for i in range(3):
            trail.record(i, float(t), pos[i])
    for t in np.sort(rng.uniform(0, 30, 12)):
        book.detections.append(
            Detection(float(t), tuple(rng.uniform(0, 10, 2)), int(rng.integers(3)))
        )
    lines = [
        fit_line(np.array([0.0, 1.0]), np.array([[0.0, y], [v * np.cos(a), y + v * np.sin(a)]]))
        for y in (3.0, 5.5)
        for v in (0.2, 0.5, 0.9)
        for a in np.linspace(-1.4, 1.4, 15)
    ]
    lines += [
        fit_line(np.sort(rng.uniform(0, 10, 3)), rng.uniform(0, 10, (3, 2))) for _ in range(20)
    ]
    uncut = _uncut(trail)
    cuts = []
    window = trail._window
    trail._window = lambda i, t0, hi, a, b: (
        cuts.append(t0 < a and b < hi) or window(i, t0, hi, a, b)
    )
    for t0, t1 in ((0.0, 12.0), (1.0, 29.9), (4.0, 45.0)):
        one_by_one = [trail(line, t0, t1) for line in lines]
        assert [uncut(line, t0, t1) for line in lines] == one_by_one
        assert trail.counts(lines, t0, t1).tolist() == one_by_one
        assert sum(one_by_one) > 0  # something to count
    assert any(cuts) and not all(cuts)  # paths cut at both ends, and not
    assert trail.counts([], 0.0, 10.0).shape == (0,)


@pytest.mark.parametrize("detection_model", ["entry", "scan"])
def test_the_trails_kept_counts_follow_the_game(detection_model):
    """``SensorTrail.counts`` asked at every update while the sensors move on and
    report (what the survival grid does): the counts it keeps for lines that
    have left a sensor's box equal a fresh uncut count at every update."""
    rng = np.random.default_rng(7)
    sensors, book = _three_sensors(rng, detection_model)
    trail = book.trail
    lines = [
        fit_line(np.array([0.0, 1.0]), np.array([[0.0, y], [v * np.cos(a), y + v * np.sin(a)]]))
        for y in (3.0, 5.5)
        for v in (0.3, 0.9)
        for a in np.linspace(-1.4, 1.4, 12)
    ]
    pos = np.array([s.position for s in sensors])
    for i in range(3):
        trail.record(i, 0.0, pos[i])
    kept_seen = 0
    for t in np.arange(0.25, 25.01, 0.25):
        pos = np.clip(pos + rng.normal(0, 0.05, pos.shape) * (rng.random(3) < 0.6)[:, None], 1, 9)
        for i in range(3):
            trail.record(i, float(t), pos[i])
        if rng.random() < 0.1:
            book.detections.append(
                Detection(float(t), tuple(rng.uniform(0, 10, 2)), int(rng.integers(3)))
            )
        fresh = _uncut(trail)
        want = [fresh(line, 0.0, float(t)) for line in lines]
        assert trail.counts(lines, 0.0, float(t)).tolist() == want, t
        kept_seen = max(kept_seen, len(trail._kept))
    assert kept_seen > 0 and sum(want) > 0
