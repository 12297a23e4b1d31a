"""Legs of tracks (issue 21, manoeuvres), the cases found on the benchmark's
manoeuvring streams: two turns between detections (a bridge), a tentative
track that turns before it is confirmed, and the id heir of a turning track."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpsensor.association import AssociationSettings, Associator, Gates, TrackEvent
from mpsensor.association.gates import fit_line
from mpsensor.association.legs import bridge
from mpsensor.tracks import Detection, TrackState


def _settings(side=20.0, **kw):
    kw.setdefault("manoeuvres", True)
    return AssociationSettings(k=3, speed_min=0.2, speed_max=1.0, side=side, **kw)


def _det(t, x, y, sensor=0):
    return Detection(float(t), (float(x), float(y)), sensor)


def _run(settings, dets):
    a = Associator(settings)
    ups = [a.update(d) for d in dets]
    return a, ups


# along y = 5 at 0.5 m/s, confirmed at t = 4; at 4.5 s it turns up, at 5 s
# back to +x: two turns between the detections at 4 and 5.5 s, so the old
# line (y = 5) and the new one (y = 5.25) never meet (no change point)
OLD = [_det(0, 2, 5), _det(2, 3, 5, 1), _det(4, 4, 5, 2)]
BRIDGED = [_det(5.5, 4.5, 5.25, 3), _det(6.5, 5.0, 5.25, 4)]


def test_two_turns_between_detections_are_bridged_as_a_new_leg():
    """One track, two legs: the old one ends at its last detection (4 s), the
    new one starts at its first (5.5 s); the path between is unobserved."""
    a, ups = _run(_settings(), OLD + BRIDGED)
    assert [t.id for t in a.tracks] == [1]
    tr = a.track(1)
    assert tr.state is TrackState.FULLY_OBSERVED and len(tr.detections) == 5
    assert [(leg.start, leg.end) for leg in tr.legs] == [(0.0, 4.0), (5.5, None)]
    assert tr.estimate.velocity == pytest.approx((0.5, 0.0), abs=1e-9)
    assert TrackEvent.MANOEUVRED in {c.event for c in ups[-1].changes}
    words = [c.detail for c in ups[-1].changes if c.event is TrackEvent.MANOEUVRED][0]
    assert "unobserved since t = 4 s" in words


def test_a_bridge_out_of_reach_is_a_new_track():
    """The same new leg 3 m off: out of reach at v_max = 1 m/s in 1.5 s."""
    far = [_det(d.time, d.position[0], d.position[1] + 3.0, d.sensor) for d in BRIDGED]
    a, _ = _run(_settings(), OLD + far)
    assert len(a.tracks) == 2 and a.track(1).legs == ()


def test_a_bridge_needs_the_odds():
    """Reach R = 1.5 m: the bridge's factor L^2 / (pi R^2) is 56.6 on a 20 m
    square (>= the default odds 30) and 14.1 on a 10 m one (short of them)."""
    g = Gates(_settings())
    old = fit_line(np.array([0.0, 2.0, 4.0]), np.array([[2.0, 5], [3, 5], [4, 5]]))
    new = fit_line(np.array([5.5, 6.5]), np.array([[4.5, 5.25], [5.0, 5.25]]))
    cp = bridge(g, old, new, 4.0, 5.5)
    assert cp.ok and cp.start == 5.5 and cp.tau == 4.0
    assert math.exp(cp.log_odds(20.0)) == pytest.approx(400 / (math.pi * 1.5**2))
    assert not bridge(g, old, new, 5.5, 5.5).ok  # no gap
    a, _ = _run(_settings(side=10.0), OLD + BRIDGED)
    assert a.track(1).legs == () and len(a.track(1).detections) == 3


# a tentative track (two detection times) that turns by 90 degrees at t = 3
# at (3.5, 5), then two detections on its new leg
TURNING = [_det(0, 2, 5), _det(2, 3, 5, 1), _det(4, 3.5, 5.5, 2), _det(6, 3.5, 6.5, 3)]


def test_a_tentative_track_that_turns_is_confirmed_with_its_legs():
    a, _ = _run(_settings(), TURNING)
    tr = a.track(1)
    assert tr.state is TrackState.FULLY_OBSERVED and len(tr.detections) == 4
    assert [(leg.start, leg.end) for leg in tr.legs] == [(0.0, 3.0), (3.0, None)]
    assert tr.estimate.velocity == pytest.approx((0.0, 0.5), abs=1e-9)
    assert [t.id for t in a.tracks if t.state is TrackState.FULLY_OBSERVED] == [1]


def test_without_manoeuvres_the_turning_tentative_track_stays_straight():
    a, _ = _run(_settings(manoeuvres=False), TURNING)
    assert a.track(1).state is not TrackState.FULLY_OBSERVED
    assert all(t.legs == () for t in a.tracks)
