"""Legs of tracks (issue 21, manoeuvres): one detection after a turn as a
confirmed track's provisional estimate (``AssociationSettings.provisional_legs``)."""

from __future__ import annotations

import dataclasses
import math
import sys

import numpy as np
import pytest
from conftest import BENCHMARKS

from mpsensor.association import AssociationSettings, Associator, TrackEvent
from mpsensor.association.provisional import turn_point
from mpsensor.errors import InvalidArgumentError
from mpsensor.tracks import Detection

sys.path.insert(0, str(BENCHMARKS))
import _streams as S  # noqa: E402
import _trackers as T  # noqa: E402


def _settings(**kw):
    kw.setdefault("manoeuvres", True)
    return AssociationSettings(k=3, speed_min=0.2, speed_max=1.0, side=10.0, **kw)


# along y = 5 at 0.5 m/s, confirmed at t = 10 s at (5, 5); it turns there by
# +90 degrees: at t = 12 s it is at (5, 6), at 14 s at (5, 7)
LINE = [
    Detection(2.0, (1.0, 5.0), 0),
    Detection(6.0, (3.0, 5.0), 1),
    Detection(10.0, (5.0, 5.0), 2),
]
TURNED = [Detection(12.0, (5.0, 6.0), 3), Detection(14.0, (5.0, 7.0), 4)]


def _after_turn(settings):
    a = Associator(settings)
    for d in LINE:
        a.update(d)
    return a, a.update(TURNED[0])


@pytest.mark.parametrize(
    ("z", "t", "tau", "w"),
    [
        ((1.0, 1.0), 2.0, 1.0, (0.0, 1.0)),  # a right angle at t = 1 s
        ((2.0, 0.0), 2.0, 0.0, (1.0, 0.0)),  # still on the line: the chord, the old velocity
        ((-1.0, 0.0), 2.0, 0.5, (-1.0, 0.0)),  # a U-turn at 0.5 s
    ],
)
def test_turn_point_closed_form(z, t, tau, w):
    got_tau, got_w = turn_point(np.zeros(2), np.array([1.0, 0.0]), 0.0, np.array(z), t, 1.0)
    assert got_tau == pytest.approx(tau, abs=1e-9)
    assert got_w == pytest.approx(w, abs=1e-9)


def test_turn_point_root_and_out_of_reach():
    rng = np.random.default_rng(4)
    for _ in range(50):
        v = rng.normal(size=2)
        s = float(np.hypot(*v))
        z = rng.uniform(-1, 1, 2) * 0.5 * s
        tau, w = turn_point(np.zeros(2), v, 0.0, z, 1.0, s)
        assert 0.0 <= tau <= 1.0
        assert math.hypot(*(z - v * tau)) == pytest.approx(s * (1.0 - tau), abs=1e-9)
        assert math.hypot(*w) == pytest.approx(s, rel=1e-9)
    # farther than one turn at speed 1 reaches in 1 s: the chord from the last point
    tau, w = turn_point(np.zeros(2), np.array([1.0, 0.0]), 0.0, np.array([0.0, 3.0]), 1.0, 1.0)
    assert tau == 0.0
    assert w == pytest.approx([0.0, 3.0])


def test_a_detection_after_a_turn_is_the_provisional_estimate():
    a, u = _after_turn(_settings(provisional_legs=True))
    assert (1, TrackEvent.PROVISIONAL) in [(c.track, c.event) for c in u.changes]
    tr = a.track(1)
    assert len(tr.detections) == 3  # only what is reported changed
    assert tr.estimate.position_at(12.0) == pytest.approx([5.0, 6.0])
    assert tr.estimate.velocity == pytest.approx([0.0, 0.5])  # turned at t = 10 s
    assert tr.estimate.position_at(13.0) == pytest.approx([5.0, 6.5])
    # the second detection after the turn starts the new leg: its own estimate
    u = a.update(TURNED[1])
    assert TrackEvent.MANOEUVRED in [c.event for c in u.changes if c.track == 1]
    est = a.track(1).estimate
    assert est.n_detections == 2 and est.position_at(14.0) == pytest.approx([5.0, 7.0])


def test_off_or_without_legs_the_estimate_stays_on_the_old_leg():
    for settings in (_settings(), _settings(manoeuvres=False, provisional_legs=True)):
        a, u = _after_turn(settings)
        assert TrackEvent.PROVISIONAL not in [c.event for c in u.changes]
        assert a.track(1).estimate.position_at(12.0) == pytest.approx([6.0, 5.0])


def test_a_detection_out_of_reach_gives_no_provisional_estimate():
    a = Associator(_settings(provisional_legs=True))
    for d in LINE:
        a.update(d)
    u = a.update(Detection(11.0, (5.0, 8.0), 3))  # 3 m in 1 s: over speed_max
    assert TrackEvent.PROVISIONAL not in [c.event for c in u.changes]
    assert a.track(1).estimate.position_at(11.0) == pytest.approx([5.5, 5.0])


def test_setting_is_checked():
    with pytest.raises(InvalidArgumentError, match="provisional_legs"):
        _settings(provisional_legs=1)


@pytest.mark.parametrize("seed", [1000, 1003])
def test_the_association_is_the_same_with_provisional_estimates(seed):
    """Only what is reported changes: on a manoeuvring scan stream the final
    tracks hold the same detections with and without provisional estimates."""
    st = S.make_stream(S.StreamSpec(model="scan", motion="manoeuvre"), seed)
    out = []
    for prov in (False, True):
        book = T.TrackBook(st.scenario, st.scenario.game)
        book.settings = dataclasses.replace(book.settings, provisional_legs=prov)
        book.tracker = Associator(book.settings, silence=book.trail)
        for t, batch in T._steps(st):
            for i in range(len(st.fld.centres())):
                book.trail.record(i, t, st.fld.sensor_position(i, t))
            book.update(batch, t) if batch else book.advance(t)
        out.append(
            [
                (tr.id, [(d.time, d.position) for d in tr.detections])
                for tr in book.tracker.final_tracks
            ]
        )
    assert out[0] == out[1]


class _SilentProvisional:
    """A silence model: one silent scan for a line through (5, 6) heading +y
    (the provisional one) followed past ``t_silent``; none for the others."""

    def __init__(self, t_silent: float) -> None:
        self.t_silent = t_silent

    def __call__(self, line, t0: float, t1: float) -> int:
        provisional = abs(line.v[0]) < 1e-9 and line.v[1] > 0
        return int(provisional and t0 >= 12.0 and t1 > self.t_silent)


def test_the_silence_refutes_a_provisional_estimate():
    a = Associator(_settings(provisional_legs=True), silence=_SilentProvisional(12.5))
    for d in LINE:
        a.update(d)
    a.update(TURNED[0])
    assert a.track(1).estimate.position_at(12.0) == pytest.approx([5.0, 6.0])
    u = a.advance(13.0)
    words = [c.detail for c in u.changes if c.event is TrackEvent.PROVISIONAL]
    assert words and "refuted by silence" in words[0]
    assert a.track(1).estimate.position_at(13.0) == pytest.approx([6.5, 5.0])  # the old leg


def test_an_entry_the_provisional_velocity_would_leave_gives_none():
    """Entry model: the detection is a disk entry; a provisional velocity that
    moves out of the disk (relative to its motion) is no entry there."""
    from mpsensor.tracks import DiskEntry

    a = Associator(_settings(provisional_legs=True))
    for d in LINE:
        a.update(d)
    # at (5, 6), moving +y after the turn: entering a disk centred above it
    # (5, 7) is possible; one centred below it (5, 5) the target would leave
    inside = Detection(12.0, (5.0, 6.0), 3, entry=DiskEntry((5.0, 7.0), (0.0, 0.0), 1.0))
    assert TrackEvent.PROVISIONAL in [c.event for c in a.update(inside).changes]
    b = Associator(_settings(provisional_legs=True))
    for d in LINE:
        b.update(d)
    leaving = Detection(12.0, (5.0, 6.0), 3, entry=DiskEntry((5.0, 5.0), (0.0, 0.0), 1.0))
    assert TrackEvent.PROVISIONAL not in [c.event for c in b.update(leaving).changes]
