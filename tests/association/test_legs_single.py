"""Legs of tracks (issue 21, manoeuvres), ``bridge_single``: a target that turns
between its first and second detection times is confirmed at ``k`` times (a
one-detection first leg bridged to a two-time line), not one detection time later."""

from __future__ import annotations

import math

import pytest

from mpsensor.association import AssociationSettings, Associator, TrackEvent
from mpsensor.errors import InvalidArgumentError
from mpsensor.tracks import Detection, TrackState


def _settings(side=20.0, **kw):
    kw.setdefault("manoeuvres", True)
    kw.setdefault("bridge_single", True)
    return AssociationSettings(k=3, speed_min=0.2, speed_max=1.0, side=side, **kw)


def _det(t, x, y, sensor=0):
    return Detection(float(t), (float(x), float(y)), sensor)


def _run(settings, dets):
    a = Associator(settings)
    ups = [a.update(d) for d in dets]
    return a, ups


# at 0.5 m/s along +x from (1.5, 5); at t = 2 it turns by 90 degrees at
# (2.5, 5) and goes up: detections at 0 (first leg) and at 3, 4 (second leg)
FIRST = _det(0, 1.5, 5)
SECOND = [_det(3, 2.5, 5.5, 1), _det(4, 2.5, 6.0, 2)]


def test_a_turn_after_the_first_detection_is_confirmed_at_k_times():
    """One track, confirmed at its third detection time, with two legs: the
    first ends at its detection (0 s), the second starts at its first (3 s)."""
    a, ups = _run(_settings(), [FIRST, *SECOND])
    confirmed = [c.track for c in ups[-1].changes if c.event is TrackEvent.CONFIRMED]
    assert len(confirmed) == 1
    tr = a.track(confirmed[0])
    assert tr.state is TrackState.FULLY_OBSERVED and len(tr.detections) == 3
    assert [(leg.start, leg.end) for leg in tr.legs] == [(0.0, 0.0), (3.0, None)]
    assert tr.estimate.velocity == pytest.approx((0.0, 0.5), abs=1e-9)


def test_without_legs_the_same_detections_are_not_confirmed():
    """manoeuvres = False (straight targets): no line explains the three."""
    a, ups = _run(_settings(manoeuvres=False), [FIRST, *SECOND])
    assert all(c.event is not TrackEvent.CONFIRMED for u in ups for c in u.changes)
    assert all(t.state is not TrackState.FULLY_OBSERVED for t in a.tracks)


def test_off_by_default_the_same_detections_wait_for_a_fourth():
    """bridge_single = False (the default): not confirmed at three times."""
    assert AssociationSettings(k=3, speed_min=0.2, speed_max=1.0, side=20.0).bridge_single is False
    a, ups = _run(_settings(bridge_single=False), [FIRST, *SECOND])
    assert all(c.event is not TrackEvent.CONFIRMED for u in ups for c in u.changes)


def test_bridge_single_must_be_a_bool():
    with pytest.raises(InvalidArgumentError, match="bridge_single: must be True or False"):
        _settings(bridge_single=1)


def test_a_first_detection_out_of_reach_is_not_joined():
    """The first detection 3.6 m away: out of reach (R = 0.5 m/s * 3 s)."""
    far = _det(0, 1.5, 2)
    a, ups = _run(_settings(), [far, *SECOND])
    assert all(c.event is not TrackEvent.CONFIRMED for u in ups for c in u.changes)


def test_a_first_detection_too_far_for_the_new_speed_is_not_joined():
    """At (0.9, 5), 1.68 m from the new line's start: within v_max = 1 m/s
    times 3 s, but not within the new leg's own speed times 3 s (1.5 m): one
    turn at one speed cannot join it."""
    a, ups = _run(_settings(), [_det(0, 0.9, 5), *SECOND])
    assert all(c.event is not TrackEvent.CONFIRMED for u in ups for c in u.changes)


def test_the_bridge_needs_the_odds():
    """Reach R = 0.5 m/s * 3 s = 1.5 m: the factor L^2 / (pi R^2) is 56.6 on
    a 20 m square (>= the default odds 30) and 14.1 on a 10 m one (short)."""
    assert 400 / (math.pi * 2.25) >= 30 > 100 / (math.pi * 2.25)
    a, ups = _run(_settings(side=10.0), [FIRST, *SECOND])
    assert all(c.event is not TrackEvent.CONFIRMED for u in ups for c in u.changes)
