"""Early sweeps of partial tracks (rule 3b of :mod:`mpsensor.sim.redetect`) and the
step-backs of a seen-once track's sensor (rule 2b of :mod:`mpsensor.sim.redetect_seen`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpsensor.scenario import GameConfig, Scenario, Sensor, Target, Workspace
from mpsensor.sim import redetect as R
from mpsensor.sim import redetect_seen as RS
from mpsensor.sim.records import TargetMode
from mpsensor.sim.state import GameState
from mpsensor.tracks import Detection, DiskEntry


def _cfg() -> GameConfig:
    return GameConfig(
        dt=0.05,
        p_detect=0.7,
        redetect=True,
        policy="faithful",
        target_speed_min=0.3,
        target_speed_max=0.7,
    )


def _state() -> GameState:
    sensors = (Sensor((5.0, 5.0), 1.0, heading=0.0, v_max=1.0, omega_max=2.0),)
    sc = Scenario(Workspace(10.0), sensors, (Target((0.0, 5.0), 0.0, 0.5),), k=3, k_partial=2)
    cfg = _cfg()
    return GameState(sc, cfg)


def test_a_step_back_ahead_of_the_line_lets_it_enter_again():
    # sensor at (5, 5), r = 1, heading 0, v_max 1, at rest; one line entered its
    # disk now at (4, 5) moving +x at 0.5 m/s.  Stepping back d = 0.25 m along +x
    # (no turn): the centre is at 5 + t for t <= 0.25 s (the line outside, at
    # distance 1 + 0.5 t > 1), then at rest at 5.25; the line is within
    # (1 - MARGIN) = 0.95 m of it when 5.25 - (4 + 0.5 t) <= 0.95, t >= 0.6 s:
    # an entry by the second tick (1.0 s), the whole fan (share 1)
    game = _state()
    game.time = 2.0
    fan = (2.0, np.array([4.0, 5.0]), np.array([[0.5, 0.0]]), np.ones(1))
    opts = RS._bounce_options(game, fan, 0)
    best = min(opts, key=lambda o: (o[0], o[1]))
    assert best[0] == -1.0 and best[1] == pytest.approx(3.0)
    assert np.allclose(best[3], [5.25, 5.0])
    # no option claims an entry before the first at 0.6 s (the first tick after it)
    assert all(o[1] >= 3.0 - 1e-9 for o in opts)


def test_no_step_back_for_a_disk_that_holds_no_line():
    game = _state()
    game.time = 2.0
    fan = (2.0, np.array([1.0, 5.0]), np.array([[0.5, 0.0]]), np.ones(1))
    assert RS._bounce_options(game, fan, 0) == []


def _game(x: float, y: float) -> GameState:
    """Sensor 0 at (x, y), r = 1, at rest; sensors 1 and 2 (r = 1) gave a track's
    two detections: at (1, 5), 2 s and (1.5, 5), 3 s, both disk entries (the line
    entered S at x = 0 at t = 0: the game's targets enter S after t = 0)."""
    sensors = (
        Sensor((x, y), 1.0, heading=0.0, v_max=1.0, omega_max=2.0),
        Sensor((2.0, 5.0), 1.0, v_max=1.0, omega_max=2.0),
        Sensor((2.3, 5.6), 1.0, v_max=1.0, omega_max=2.0),
    )
    sc = Scenario(Workspace(10.0), sensors, (Target((0.0, 5.0), 0.0, 0.5),), k=3, k_partial=2)
    return GameState(sc, _cfg())


def _partial(game: GameState) -> int:
    """The track of :func:`_game`'s two detections (along y = 5 at 0.5 m/s)."""
    for t, x, i in ((2.0, 1.0, 1), (3.0, 1.5, 2)):
        game.time = t
        entry = DiskEntry(game.scenario.sensors[i].position, (0.0, 0.0))
        game.observe([Detection(t, (x, 5.0), i, 0, entry)])
    (tid,) = game.live_tracks
    assert game.live_tracks[tid].mode is TargetMode.PARTIALLY_OBSERVED
    return tid


def test_first_entry_is_the_predicted_crossing_of_the_gated_disk(monkeypatch):
    game = _game(6.0, 5.0)
    tid = _partial(game)
    monkeypatch.setattr(R, "planned_sensors", lambda g, t: [0])
    gate = game.book.gate_radius(tid, game.time)
    # the estimate reaches x = 6 - (1 - gate) at 3 + (5 + gate - 1.5) / 0.5 s;
    # the first sample of the dt grid from now at or after it
    exact = 3.0 + (6.0 - (1.0 - gate) - 1.5) / 0.5
    t = R.first_entry(game, tid)
    assert exact - 1e-9 <= t <= exact + game.config.dt + 1e-9
    assert R.early_tracks(game) == [tid]  # a round planned: a candidate for rule 3b


def test_first_entry_is_inf_when_the_line_misses_every_planned_disk(monkeypatch):
    game = _game(6.0, 8.0)
    tid = _partial(game)
    monkeypatch.setattr(R, "planned_sensors", lambda g, t: [0])
    assert math.isinf(R.first_entry(game, tid))
    assert R.early_tracks(game) == []
