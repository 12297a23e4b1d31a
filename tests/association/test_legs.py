"""Legs of tracks (issue 21, manoeuvres): the change-point test of
mpsensor.association.legs on synthetic detection streams (no game)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpsensor.association import (
    AssociationSettings,
    Associator,
    Gates,
    TrackEvent,
    continuity,
)
from mpsensor.association.gates import fit_line
from mpsensor.errors import InvalidArgumentError
from mpsensor.tracks import Detection


def _rot(v, deg):
    a = math.radians(deg)
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]]) @ v


def _turning(times, *, p0, v0, turn_at, turn_deg, noise=0.0, rng=None, target=0):
    """Detections of a target at ``p0 + v0 t`` that turns by ``turn_deg`` at ``turn_at``."""
    p0, v0 = np.asarray(p0, float), np.asarray(v0, float)
    v1 = _rot(v0, turn_deg)
    out = []
    for k, t in enumerate(times):
        p = p0 + v0 * t if t <= turn_at else p0 + v0 * turn_at + v1 * (t - turn_at)
        if noise:
            p = p + noise * rng.standard_normal(2)
        out.append(Detection(float(t), (float(p[0]), float(p[1])), k, target=target))
    return out


def _run(settings, dets):
    a = Associator(settings)
    updates = [a.update(d) for d in sorted(dets, key=lambda d: d.time)]
    return a, updates


def _settings(noise=0.0, **kw):
    kw.setdefault("manoeuvres", True)
    return AssociationSettings(k=3, speed_min=0.1, speed_max=1.0, side=10.0, noise=noise, **kw)


TIMES = (1.0, 5.0, 9.0, 15.0, 19.0, 23.0)
TURN = dict(p0=(0.5, 2.0), v0=(0.3, 0.0), turn_at=12.0, turn_deg=60.0)


@pytest.mark.parametrize("noise", [0.0, 0.02])
def test_a_60_degree_turn_is_one_track_with_two_legs(noise):
    """One track; its legs split at the turn (noise-free: exactly; with 2 cm
    noise within 1 s); the estimate is the new leg's; the update that made
    the leg says MANOEUVRED."""
    rng = np.random.default_rng(3)
    dets = _turning(TIMES, noise=noise, rng=rng, **TURN)
    a, updates = _run(_settings(noise), dets)
    (tr,) = a.tracks
    assert tr.n_times == 6 and len(tr.detections) == 6
    first, second = tr.legs
    assert [d.time for d in first.detections] == [1.0, 5.0, 9.0]
    assert [d.time for d in second.detections] == [15.0, 19.0, 23.0]
    assert first.end == second.start and second.end is None
    assert second.start == pytest.approx(12.0, abs=1e-9 if noise == 0 else 1.0)
    assert tr.estimate is second.estimate and tr.current_detections == second.detections
    v = _rot(np.array(TURN["v0"]), 60.0)
    assert np.allclose(tr.estimate.velocity, v, atol=1e-9 if noise == 0 else 0.05)
    events = [(u.time, c.event) for u in updates for c in u.changes if c.track == tr.id]
    assert (19.0, TrackEvent.MANOEUVRED) in events
    assert sum(e is TrackEvent.MANOEUVRED for _, e in events) == 1


def test_without_manoeuvres_the_turn_is_two_tracks():
    dets = _turning(TIMES, **TURN)
    a, updates = _run(_settings(manoeuvres=False), dets)
    assert all(not tr.legs for tr in a.all_tracks)
    assert not any(c.event is TrackEvent.MANOEUVRED for u in updates for c in u.changes)
    (old,) = [tr for tr in a.tracks if tr.n_times == 3 and tr.detections[0].time == 1.0]
    assert [d.time for d in old.detections] == [1.0, 5.0, 9.0]


def test_a_track_whose_line_left_s_comes_back_on_its_new_leg():
    """The old line leaves S (at x = 10, t = 19.5 s) before the second
    detection after the turn: the track is deleted then, and comes back with
    its id on the new leg (MANOEUVRED, 'back after its line left S')."""
    dets = _turning(
        (1.0, 5.0, 9.0, 14.0, 21.0), p0=(0.5, 2.0), v0=(0.5, 0.0), turn_at=12.0, turn_deg=90.0
    )
    a, updates = _run(_settings(), dets)
    (tr,) = a.tracks
    assert tr.id == 1 and len(tr.legs) == 2 and tr.legs[1].start == pytest.approx(12.0)
    changes = [(u.time, c.event, c.detail) for u in updates for c in u.changes]
    assert (21.0, TrackEvent.DELETED, "left S by its estimate") in changes
    (leg,) = [c for c in changes if c[1] is TrackEvent.MANOEUVRED]
    assert leg[0] == 21.0 and "back after its line left S" in leg[2]
    assert tr.alive and tr.deleted is None


@pytest.mark.parametrize("seed", range(20))
def test_a_straight_target_with_2_cm_noise_keeps_one_leg(seed):
    rng = np.random.default_rng(seed)
    times = np.sort(rng.uniform(0.0, 30.0, 8))
    dets = _turning(
        times, p0=(0.2, 1.0), v0=(0.3, 0.2), turn_at=1e9, turn_deg=0.0, noise=0.02, rng=rng
    )
    a, updates = _run(_settings(0.02), dets)
    assert all(not tr.legs for tr in a.all_tracks)
    assert not any(c.event is TrackEvent.MANOEUVRED for u in updates for c in u.changes)


def test_two_crossing_targets_steal_no_leg():
    """Two targets cross at (5, 5) at t = 11.25 s: two tracks, one leg each,
    each with its own target's detections only."""
    rng = np.random.default_rng(1)
    a_times = (1.0, 6.0, 10.0, 14.0, 19.0)
    b_times = (2.5, 7.5, 12.0, 16.0, 20.5)
    da = _turning(
        a_times, p0=(0.5, 5.0), v0=(0.4, 0.0), turn_at=1e9, turn_deg=0, noise=0.02, rng=rng
    )
    db = _turning(
        b_times,
        p0=(5.0, 0.5),
        v0=(0.0, 0.4),
        turn_at=1e9,
        turn_deg=0,
        noise=0.02,
        rng=rng,
        target=1,
    )
    strip = [Detection(d.time, d.position, d.sensor) for d in da + db]
    truth = {(d.time, d.position): d.target for d in da + db}
    a, updates = _run(_settings(0.02), strip)
    confirmed = [tr for tr in a.tracks if tr.confirmed is not None]
    assert len(confirmed) == 2 and all(not tr.legs for tr in confirmed)
    for tr in confirmed:
        assert len({truth[(d.time, d.position)] for d in tr.detections}) == 1
        assert len(tr.detections) == 5


def test_continuity_of_two_lines_that_meet():
    """Two lines that meet at t = 4 (by construction) and two that miss by 1 m."""
    gates = Gates(_settings())
    old = fit_line(np.array([0.0, 2.0]), np.array([[0.0, 0.0], [1.0, 0.0]]))  # (t/2, 0)
    new = fit_line(np.array([6.0, 8.0]), np.array([[2.0, 1.0], [2.0, 2.0]]))  # (2, (t-4)/2)
    cp = continuity(gates, old, new, 2.0, 6.0)
    assert cp.ok and cp.tau == pytest.approx(4.0) and cp.c2 == pytest.approx(0.0, abs=1e-20)
    far = fit_line(np.array([6.0, 8.0]), np.array([[3.0, 1.0], [3.0, 2.0]]))
    assert not continuity(gates, old, far, 2.0, 6.0).ok
    noisy = Gates(_settings(0.02))
    cp = continuity(noisy, old, new, 2.0, 6.0)
    assert cp.ok and cp.tau == pytest.approx(4.0, abs=(6.0 - 2.0) / 256) and cp.s2 > 0


def test_manoeuvre_settings_are_checked():
    with pytest.raises(InvalidArgumentError, match="manoeuvre_odds: must be > 1"):
        _settings(manoeuvre_odds=1.0)
    with pytest.raises(InvalidArgumentError, match="manoeuvre_odds"):
        _settings(manoeuvre_odds=math.nan)
    with pytest.raises(InvalidArgumentError, match="manoeuvres: must be True or False"):
        _settings(manoeuvres=1)
    plain = AssociationSettings(k=3, speed_min=0.1, speed_max=1.0, side=10.0)
    assert plain.manoeuvres is False and plain.manoeuvre_odds == 30.0  # straight by default
