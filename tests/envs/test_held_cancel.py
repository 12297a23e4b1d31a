"""A policy pursuer whose track an agent's capture deletes is logged ``cancel`` (issue 25)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from mpsensor.envs.held import HeldSensors
from mpsensor.sim.records import Event, EventKind


class _Game:
    """The parts of a GameState that drop_captured_tracks reads and calls."""

    def __init__(self, pursuing):
        self.sensors = [SimpleNamespace(pursuing=p) for p in pursuing]
        self.config = SimpleNamespace(resolved_capture_radius=lambda side: 0.3)
        self.side = 10.0
        est = SimpleNamespace(position_at=lambda t: np.array([5.0, 5.0]))
        self.live_tracks = {7: SimpleNamespace(track=SimpleNamespace(estimate=est))}
        self.book = SimpleNamespace(
            settings=SimpleNamespace(speed_max=1.0, noise=0.0),
            gate_radius=lambda tid, t: 0.1,
            target_of=lambda tid: 2,
        )
        self.events = [Event(EventKind.CAPTURE, 3.0, (5.0, 5.0), 0, 2, "", (5.1, 5.0), None)]
        self.counts = {"cancelled": 0}
        self.dropped, self.logged = [], []

    def drop_track(self, track, reason):
        self.dropped.append((track, reason))
        for s in self.sensors:  # as GameState._gone does for a capture: no log
            if s.pursuing == track:
                s.pursuing = None
        return []

    def log(self, kind, position, sensor, target, detail="", *, track=None):
        self.logged.append((kind, sensor, target, detail, track))


def test_a_policy_pursuer_of_the_captured_track_is_logged_cancel():
    game = _Game([None, 7, None, 7])  # sensor 0 (the agent's) captured; 1 and 3 pursued 7
    HeldSensors().drop_captured_tracks(game, 0)
    assert game.dropped == [(7, "captured")]
    assert [(k, i, j, tr) for k, i, j, _, tr in game.logged] == [
        (EventKind.CANCEL, 1, 2, 7),
        (EventKind.CANCEL, 3, 2, 7),
    ]
    assert all("captured by sensor 1" in d for _, _, _, d, _ in game.logged)
    assert game.counts["cancelled"] == 2


def test_no_cancel_without_another_pursuer():
    game = _Game([7, None])  # the captor itself pursued the track: nothing to cancel
    HeldSensors().drop_captured_tracks(game, 0)
    assert game.dropped == [(7, "captured")] and game.logged == []
    assert game.counts["cancelled"] == 0
