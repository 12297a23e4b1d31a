"""Legs of tracks (issue 21, manoeuvres): a confirmed track whose current leg
the silence refutes after its latest detection is deleted (its target turned
or left S) and comes back on its id with detections its line explains."""

from __future__ import annotations

import pytest

from mpsensor.association import AssociationSettings, Associator, TrackEvent
from mpsensor.association.manoeuvre import TURNED
from mpsensor.scenario import GameConfig, Platform, Scenario, Sensor, Target, Workspace
from mpsensor.sim import StaticPolicy, simulate
from mpsensor.tracks import Detection, TrackState


class _SilentAfter:
    """A silence model: one silent entry for a line followed past ``t_silent``."""

    def __init__(self, t_silent: float) -> None:
        self.t_silent = t_silent

    def __call__(self, line, t0: float, t1: float) -> int:
        return int(t1 > self.t_silent)


def _settings(manoeuvres: bool) -> AssociationSettings:
    return AssociationSettings(k=3, speed_min=0.2, speed_max=1.0, side=10.0, manoeuvres=manoeuvres)


# along y = 5 at 0.5 m/s: confirmed at t = 10 s
LINE = [
    Detection(2.0, (1.0, 5.0), 0),
    Detection(6.0, (3.0, 5.0), 1),
    Detection(10.0, (5.0, 5.0), 2),
]


def _confirmed(manoeuvres: bool, t_silent: float = 11.0) -> Associator:
    a = Associator(_settings(manoeuvres), silence=_SilentAfter(t_silent))
    for d in LINE:
        a.update(d)
    assert a.track(1).state is TrackState.FULLY_OBSERVED
    return a


def test_a_refuted_leg_deletes_the_track_with_legs_on():
    a = _confirmed(True)
    u = a.advance(12.0)
    deleted = [(c.track, c.detail) for c in u.changes if c.event is TrackEvent.DELETED]
    assert deleted == [(1, TURNED)]
    assert a.tracks == ()


def test_without_legs_the_silence_does_not_delete_a_confirmed_track():
    a = _confirmed(False)
    u = a.advance(12.0)
    assert not [c for c in u.changes if c.event is TrackEvent.DELETED]
    assert [t.id for t in a.tracks] == [1]


def test_no_silence_keeps_the_track():
    a = _confirmed(True, t_silent=1e9)
    a.advance(12.0)
    assert [t.id for t in a.tracks] == [1]


def test_a_refuted_track_comes_back_on_its_id_with_a_detection_on_its_line():
    """Deleted at 12 s; at 14 s a detection at (7, 5), on its line: the same
    track, extended (4 detection times, one leg)."""
    a = _confirmed(True)
    a.advance(12.0)
    u = a.update(Detection(14.0, (7.0, 5.0), 3))
    assert [t.id for t in a.tracks] == [1]
    tr = a.track(1)
    assert tr.n_times == 4 and tr.legs == () and tr.deleted is None
    assert (1, TrackEvent.EXTENDED) in {(c.track, c.event) for c in u.changes}


def test_a_detection_off_its_line_does_not_bring_it_back_as_the_same_leg():
    a = _confirmed(True)
    a.advance(12.0)
    u = a.update(Detection(14.0, (2.0, 9.0), 3))
    # (2, 9) is 4 m off the line y = 5: track 1 stays deleted, nothing extends it
    assert 1 not in [t.id for t in a.tracks]
    assert list(u.assigned) != [1]  # the detection is not given to track 1
    assert (1, TrackEvent.EXTENDED) not in {(c.track, c.event) for c in u.changes}


class _FalseTrackPolicy(StaticPolicy):
    """Three false alarms of sensor 0 on a line (a target at 0.2 m/s along
    y = 8 that is not there) at its first coverage ticks: a confirmed track;
    the static policy's pursuer goes after it."""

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


def test_in_a_game_with_legs_the_pursuers_silence_refutes_a_false_track():
    """tests/sim/test_game_association.py's false track, the unseen target now
    reflecting (legs on): when the pursuer's disk covers the track's
    prediction and reports nothing, the track is deleted (TURNED), before the
    policy's ``pursuit_timeout`` (1.5 s) would have given up."""
    plat = Platform.square(0.25)
    sensors = (
        Sensor((0.5, 0.5), 0.5, platform=plat),
        Sensor((6.0, 6.0), 1.0, platform=plat, v_max=1.0, omega_max=2.0),
    )
    target = Target(None, 0.3, 0.2, start=(9.0, 1.0), motion="reflect")  # never seen
    sc = Scenario(Workspace(10.0), sensors, (target,), k=3)
    cfg = GameConfig(dt=0.1, t_max=30.0, coverage_update_interval=3.0, pursuit_timeout=1.5)
    res = simulate(sc, cfg, policy=_FalseTrackPolicy())
    (pursue,) = res.events_of("pursue")
    (cancel,) = res.events_of("cancel")
    assert cancel.sensor == 1 and TURNED in cancel.detail
    assert pursue.time < cancel.time < pursue.time + 12.0
    assoc = res.summary.association
    assert (assoc.lost, assoc.pursuits, assoc.false_pursuits) == (0, 1, 1)
    assert res.tracks[pursue.track][-1] == (pytest.approx(cancel.time), None)
