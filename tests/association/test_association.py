"""Tests of mpsensor.association (data association without ground truth).

References (none comes from the code under test):
- Hand-computed geometry: speeds, lines, residuals of the cases below.
- Least-squares theory for the 3-point case: with the last of three equally
  spaced points offset by d from a line, the residual sum of squares of the
  fitted line is d^2 / 6 (hat-matrix diagonal 5/6), and the fitted line
  predicts an offset of 4 d / 3 one step later with variance
  sigma^2 (1/3 + 4/2) per coordinate.
- The ground truth the synthetic streams carry (tests/streams.py, written
  from sec. 2 independently of the game engine), and the ground-truth twin
  GroundTruthAssociator.
"""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest
from streams import entry_stream, grid, random_lines, scan_stream, scenario2

import mpsensor.association as association
from mpsensor.association import (
    AssociationSettings,
    Associator,
    GroundTruthAssociator,
    Track,
    associate_stream,
    association_metrics,
    consistent,
)
from mpsensor.errors import InvalidArgumentError
from mpsensor.status import Status
from mpsensor.tracks import Detection, DiskEntry, TrackState

S = AssociationSettings(k=3, speed_min=0.2, speed_max=1.0, side=10.0)


def _det(t, x, y, sensor=0, target=None, entry=None):
    return Detection(float(t), (float(x), float(y)), sensor, target, entry)


def _events(update):
    return [(c.track, str(c.event)) for c in update.changes]


@pytest.mark.parametrize(
    "module",
    [
        association,
        association.associator,
        association.base,
        association.stream,
        association.gates,
        association.records,
        association.truth,
        association.metrics,
    ],
)
def test_doctests(module):
    result = doctest.testmod(module)
    assert result.failed == 0


# ---------------------------------------------------------------- settings


@pytest.mark.parametrize(
    "field, value",
    [
        ("k", 0),
        ("k", 2.5),
        ("speed_min", -1.0),
        ("speed_max", 0.1),  # not > speed_min = 0.2
        ("side", math.inf),
        ("noise", -0.1),
        ("gate_probability", 1.0),
        ("gate_probability", 0.0),
        ("time_tol", math.nan),
        ("max_hypotheses", 0),
        ("t_start", math.inf),
        ("robust", "yes"),
        ("max_age", 0.0),
    ],
)
def test_settings_reject_bad_fields(field, value):
    kw = dict(k=3, speed_min=0.2, speed_max=1.0, side=10.0)
    kw[field] = value
    with pytest.raises(InvalidArgumentError) as err:
        AssociationSettings(**kw)
    assert err.value.argument == field


def test_settings_robust_default_follows_noise():
    assert not S.robust_fit
    assert AssociationSettings(k=3, speed_min=0, speed_max=1, side=10, noise=0.1).robust_fit


# ---------------------------------------------------------------- gates


def test_gates_straight_line_and_speed_bounds():
    # 0.5 m/s along y = 5: in [0.2, 1]
    assert consistent([_det(t, 0.5 * t, 5) for t in (2, 4, 6)], S)
    # 1.5 m/s is too fast, 0.1 m/s too slow
    assert not consistent([_det(0, 1, 5), _det(2, 4, 5)], S)
    assert not consistent([_det(0, 1, 5), _det(10, 2, 5)], S)
    # a bend of 1 m is not a straight line without noise ...
    assert not consistent([_det(2, 1, 5), _det(4, 2, 5), _det(6, 3, 6)], S)
    # ... nor of 6 sigma with noise sigma (SSR = 36/6 sigma^2 ... d^2/6 for the
    # last of 3 points: d = 6 sigma -> 6 < chi2_2(0.9999) = 18.4: consistent;
    # d = 12 sigma -> 24 > 18.4: not)
    noisy = AssociationSettings(k=3, speed_min=0.2, speed_max=1.0, side=10.0, noise=0.05)
    assert consistent([_det(2, 1, 5), _det(4, 2, 5), _det(6, 3, 5 + 6 * 0.05)], noisy)
    assert not consistent([_det(2, 1, 5), _det(4, 2, 5), _det(6, 3, 5 + 12 * 0.05)], noisy)


def test_gates_simultaneous_detections_are_one_point():
    assert consistent([_det(3, 2, 5, 0), _det(3, 2, 5, 1)], S)
    assert not consistent([_det(3, 2, 5, 0), _det(3, 2.5, 5, 1)], S)
    # two at one time plus one later: a line with the time counted once
    assert consistent([_det(3, 2, 5, 0), _det(3, 2, 5, 1), _det(5, 3, 5, 2)], S)


def test_gate_entry_into_s_after_t_start():
    s = AssociationSettings(k=3, speed_min=0.2, speed_max=1.0, side=10.0, t_start=0.0)
    # 0.5 m/s along y = 5 through (1, 5) at t = 2: at t = 0 it was at (0, 5),
    # on the boundary: fine
    assert consistent([_det(2, 1, 5), _det(4, 2, 5)], s)
    # the same motion seen at t = 12, 14 (at (1, 5) at t = 12): at t = 0 it
    # would have been at (-5, 5): outside, fine
    assert consistent([_det(12, 1, 5), _det(14, 2, 5)], s)
    # at (6, 5) at t = 2 moving +x at 0.5 m/s: at t = 0 at (5, 5), inside S:
    # no target of the game enters S that way
    assert not consistent([_det(2, 6, 5), _det(4, 7, 5)], s)
    assert consistent([_det(2, 6, 5), _det(4, 7, 5)], S)  # without the gate


def test_gate_disk_entry_direction():
    # a disk at (2, 5) entered at (1, 5) by a target moving +x: inward
    inward = DiskEntry((2.0, 5.0))
    assert consistent([_det(2, 1, 5, entry=inward), _det(4, 2, 5)], S)
    # moving -x at (1, 5) leaves a disk centred at (2, 5): not an entry
    assert not consistent([_det(2, 1, 5, entry=inward), _det(4, 0, 5)], S)
    # unless the disk moves faster towards -x (1 m/s): the relative velocity
    # (-0.5 + 1, 0) points into it
    chasing = DiskEntry((2.0, 5.0), (-1.0, 0.0))
    assert consistent([_det(2, 1, 5, entry=chasing), _det(4, 0, 5)], S)


def test_consistent_rejects_bad_input():
    with pytest.raises(InvalidArgumentError):
        consistent([], S)
    with pytest.raises(InvalidArgumentError):
        consistent([object()], S)
    with pytest.raises(InvalidArgumentError):
        consistent([_det(1, 1, 1)], "S")


# ---------------------------------------------------------------- the associator


def test_update_checks_its_input():
    a = Associator(S)
    a.update(_det(5, 1, 5))
    with pytest.raises(InvalidArgumentError, match="earlier than the last update"):
        a.update(_det(4, 1, 5))
    with pytest.raises(InvalidArgumentError, match="one time"):
        a.update([_det(6, 1, 5), _det(7, 1, 5)])
    with pytest.raises(InvalidArgumentError):
        a.update([])
    with pytest.raises(InvalidArgumentError):
        a.update("detection")
    with pytest.raises(InvalidArgumentError):
        a.track(99)
    with pytest.raises(InvalidArgumentError):
        a.advance(1.0)


def test_simultaneous_detections_count_once():
    a = Associator(S)
    u = a.update([_det(2, 1, 5, 0), _det(2, 1, 5, 1)])
    assert u.assigned == (1, 1)
    tr = a.track(1)
    assert (tr.n_times, len(tr.detections), tr.state) == (1, 2, TrackState.SEEN)
    a.update(_det(4, 2, 5, 2))
    # the same point seen later by a third sensor at the same time: still 2 times
    u = a.update(_det(4, 2, 5, 3))
    assert _events(u) == [(1, "extended")]
    assert (a.track(1).n_times, a.track(1).state) == (2, TrackState.PARTIALLY_OBSERVED)
    u = a.update(_det(6, 3, 5, 4))
    assert _events(u) == [(1, "extended"), (1, "confirmed")]
    assert a.track(1).n_times == 3


def test_a_later_detection_overturns_a_track_built_on_a_false_alarm():
    # target: 0.5 m/s along y = 5 from (0, 5) at t = 0.  F is a false alarm
    # that one target at 0.3 m/s could have made after A (a pair is always a line).
    a = Associator(S)
    assert _events(a.update(_det(2, 1, 5))) == [(1, "created")]
    u = a.update(_det(3, 1.0, 5.3))  # F: |F - A| = 0.3 m in 1 s
    assert _events(u) == [(1, "extended")] and a.track(1).state is TrackState.PARTIALLY_OBSERVED
    # B (t = 6) fits A but not {A, F} (speed 0.3 vs 0.5, direction): the
    # reported pair stays {A, F}; {A, B} competes as a hypothesis
    u = a.update(_det(6, 3, 5))
    assert [d.position for d in a.track(1).detections] == [(1.0, 5.0), (1.0, 5.3)]
    assert a.n_hypotheses >= 5  # {A} {F} {B} {A,F} {A,B}
    # C (t = 10) confirms {A, B, C}: track 1 keeps its id, loses F
    u = a.update(_det(10, 5, 5))
    events = _events(u)
    assert {(1, "extended"), (1, "overturned"), (1, "confirmed")} <= set(events)
    assert (2, "deleted") in events  # {B}: now in track 1
    tr = a.track(1)
    assert tr.state is TrackState.FULLY_OBSERVED
    assert [d.position for d in tr.detections] == [(1.0, 5.0), (3.0, 5.0), (5.0, 5.0)]
    assert tr.estimate.speed == pytest.approx(0.5, abs=1e-12)
    # F is a track of its own, seen once
    assert [(t.n_times, t.detections[0].position) for t in a.tracks if t.id != 1] == [
        (1, (1.0, 5.3))
    ]


def test_robust_refit_rejects_a_false_alarm_inside_the_gate():
    # noise sigma = 5 cm; true target along y = 5 at 1 m/s (within [0.2, 2]);
    # A, B exact at t = 1, 2; F at t = 3 offset by d = 5 sigma (the triple's
    # SSR = d^2/6 = 4.2 sigma^2 < 18.4: confirmed).  C at t = 4 is predicted
    # 4d/3 = 6.7 sigma off, variance sigma^2 (1 + 1/3 + 2): m^2 = 13.3 < 18.4,
    # so C joins; the robust re-fit then finds F 5 sigma off the A-B-C line,
    # beyond its gate sqrt(18.4) sigma = 4.29 sigma.
    sigma, d = 0.05, 0.25
    s = AssociationSettings(k=3, speed_min=0.2, speed_max=2.0, side=10.0, noise=sigma)
    a = Associator(s)
    a.update(_det(1, 1, 5, 0, target=0))
    a.update(_det(2, 2, 5, 1, target=0))
    u = a.update(_det(3, 3, 5 + d, 2))
    assert (1, "confirmed") in _events(u)
    u = a.update(_det(4, 4, 5, 3, target=0))
    assert (1, "extended") in _events(u) and (1, "overturned") in _events(u)
    tr = a.track(1)
    assert tr.state is TrackState.FULLY_OBSERVED
    assert [d.target for d in tr.detections] == [0, 0, 0]
    assert tr.estimate.velocity == pytest.approx([1.0, 0.0], abs=1e-9)


def test_assignment_of_simultaneous_detections_to_crossing_tracks():
    # two confirmed targets crossing at (5, 5) at t = 10: one along y = x, one
    # along y = 10 - x, both at 0.5 m/s per axis; at t = 9.8 they are 0.28 m
    # apart, and a greedy nearest-track choice in the wrong order could swap
    # them; the assignment must not.
    s = AssociationSettings(k=3, speed_min=0.2, speed_max=1.0, side=10.0)
    a = Associator(s)
    for t in (2.0, 4.0, 6.0, 9.8):
        p = (0.5 * t, 0.5 * t)
        q = (0.5 * t, 10 - 0.5 * t)
        a.update([_det(t, *q, 1, target=1), _det(t, *p, 0, target=0)])
    tracks = {tr.id: {d.target for d in tr.detections} for tr in a.tracks}
    assert sorted(tracks.values(), key=str) == [{0}, {1}]
    assert all(tr.state is TrackState.FULLY_OBSERVED for tr in a.tracks)


def test_deletion_when_the_estimate_leaves_s_and_on_request():
    a = Associator(S)
    for t in (2, 4, 6):
        a.update(_det(t, 0.5 * t, 5))
    assert a.track(1).state is TrackState.FULLY_OBSERVED
    assert a.advance(19.0).changes == ()  # at (9.5, 5): inside
    u = a.advance(20.5)  # at (10.25, 5): left
    assert _events(u) == [(1, "deleted")] and "left S" in u.changes[0].detail
    assert a.tracks == () and a.all_tracks[0].deleted == 20.5
    # deleted on request: its detections are retired
    b = Associator(S)
    b.update(_det(2, 1, 5))
    b.update(_det(4, 2, 5))
    u = b.delete(1, "captured")
    assert _events(u) == [(1, "deleted")] and b.all_tracks[0].reason == "captured"
    u = b.update(_det(6, 3, 5))  # would have confirmed track 1: a new track now
    assert _events(u) == [(2, "created")] and b.track(2).n_times == 1


def test_a_single_detection_goes_stale():
    # from (5, 5) a target at >= 0.2 m/s is out of S within 5 sqrt(2) / 0.2 = 35.4 s
    a = Associator(S)
    a.update(_det(1, 5, 5))
    assert a.advance(36.0).changes == ()
    u = a.advance(36.5)
    assert _events(u) == [(1, "deleted")] and "stale" in u.changes[0].detail
    assert a.n_hypotheses == 0


def test_the_expiry_of_a_single_detection_is_a_time_it_has_gone():
    """``next_expiry`` returns a time at which ``advance`` deletes the track:
    ``nextafter(last + age) - last`` can round back to ``age`` (it did at
    t = 58.6 s in a game, which then queued the same expiry for ever)."""
    from mpsensor.association.gates import Gates

    rng = np.random.default_rng(0)
    gates = Gates(S)
    for _ in range(2000):
        first = rng.uniform(0.0, 10.0, 2)
        last = float(rng.uniform(0.0, 100.0))
        te = gates.expiry(None, last, last + 1e3, first, last)
        assert te is not None and gates.has_left(None, te, first, last)
        assert last + gates.age(first) < te <= last + gates.age(first) + 1e-9
    for _ in range(50):  # and the associator deletes it there
        a = Associator(S)
        t0 = float(rng.uniform(0.0, 60.0))
        a.update(_det(t0, *rng.uniform(0.5, 9.5, 2)))
        te = a.next_expiry(t0 + 100.0)
        assert _events(a.advance(te)) == [(1, "deleted")]


def test_max_hypotheses_bounds_the_pool():
    rng = np.random.default_rng(3)
    dets = [_det(0.1 * i, *rng.uniform(4, 6, 2), i % 5) for i in range(300)]
    s = AssociationSettings(k=3, speed_min=0.0, speed_max=5.0, side=10.0, max_hypotheses=50)
    a = Associator(s)
    pruned = 0
    for d in dets:
        pruned += a.update(d).pruned
        assert a.n_hypotheses <= 50
    assert pruned > 0
    res = associate_stream(dets, s)
    assert res.status is Status.LIMIT_REACHED and "pruned" in res.message


# ---------------------------------------------------------------- ground truth


def test_ground_truth_twin():
    g = GroundTruthAssociator(S)
    u = g.update([_det(1, 1, 1, 0, target="b"), _det(1, 9, 9, 1, target=None)])
    assert u.assigned == (1, None) and _events(u) == [(1, "created")]
    g.update(_det(2, 5, 5, 2, target="a"))
    g.update(_det(3, 2, 2, 3, target="b"))
    u = g.update(_det(4, 3, 3, 4, target="b"))
    assert _events(u) == [(1, "extended"), (1, "confirmed")]
    assert [(t.id, t.n_times) for t in g.tracks] == [(1, 3), (2, 1)]
    g.delete(1, "captured")
    # a later detection of its target starts a new track
    u = g.update(_det(5, 4, 4, 0, target="b"))
    assert u.assigned == (3,) and _events(u) == [(3, "created")]
    # told that "b" changed course (a bounce): its track is deleted, the next starts anew
    u = g.restart("b", "bounce")
    assert _events(u) == [(3, "deleted")] and g.all_tracks[2].reason == "bounce"
    assert g.restart("nobody").changes == ()
    assert g.update(_det(6, 4.5, 4, 1, target="b")).assigned == (4,)
    # deletion by time, the associator's rules: one detection time of "a" at
    # (5, 5), t = 2, goes stale after 5 sqrt(2) / 0.2 = 35.36 s
    assert g.next_expiry(30.0) is None
    assert g.next_expiry(40.0) == pytest.approx(2 + 5 * math.sqrt(2) / 0.2)
    u = g.advance(38.0)
    assert _events(u) == [(2, "deleted")] and "stale" in u.changes[0].detail


def _batches(dets, tol=1e-9):
    out, cur = [], []
    for d in sorted(dets, key=lambda d: d.time):
        if cur and d.time - cur[0].time > tol:
            out.append(cur)
            cur = []
        cur.append(d)
    return out + ([cur] if cur else [])


def _partition(assoc):
    return {t.id: (tuple(map(id, t.detections)), t.state) for t in assoc.final_tracks}


def _compare_with_truth(dets, s):
    """Feed both associators; return (identical at every update, departures
    that are not ambiguous: an associator track whose detections of several
    targets one target could not have made)."""
    a, g = Associator(s), GroundTruthAssociator(s)
    same, bad = True, 0
    for batch in _batches(dets):
        a.update(batch)
        g.update(batch)
        if _partition(a) != _partition(g):
            same = False
            for tr in a.final_tracks:
                if len({d.target for d in tr.detections}) > 1 and not consistent(
                    list(tr.detections), s
                ):
                    bad += 1
    return same, bad


# Scenario 2's targets are inside S at t = 0 (they entered at -0.02 s and -0.05 s)
GAME = dict(k=3, speed_min=0.3, speed_max=0.5, side=10.0, t_start=-1.0)


@pytest.mark.parametrize("model", ["entry", "scan"])
def test_without_noise_and_false_alarms_scenario2_is_the_ground_truth(model):
    lay, targets = scenario2()
    s = AssociationSettings(**GAME)
    rng = np.random.default_rng(0)
    if model == "entry":
        dets = entry_stream(lay, targets, rng=rng, t_max=60)
    else:
        dets = scan_stream(lay, targets, rng=rng, t_max=60)
    same, bad = _compare_with_truth(dets, s)
    assert same and bad == 0


@pytest.mark.parametrize("model, seeds", [("entry", range(40)), ("scan", range(15))])
def test_without_noise_and_false_alarms_departures_are_only_ambiguities(model, seeds):
    """Random straight targets: where the associator departs from the truth,
    one straight target could have made what it grouped (two targets' first
    detections at an admissible speed); and its confirmed tracks are pure."""
    lay, _ = scenario2()
    s = AssociationSettings(**GAME)
    n_same = 0
    for seed in seeds:
        rng = np.random.default_rng(seed)
        targets = random_lines(rng, 3, 10.0, 0.3, 0.5, 20.0)
        if model == "entry":
            dets = entry_stream(lay, targets, rng=rng, t_max=60)
        else:
            dets = scan_stream(lay, targets, rng=rng, t_max=60)
        same, bad = _compare_with_truth(dets, s)
        assert bad == 0, seed
        n_same += same
        m = association_metrics(associate_stream(dets, s).tracks, dets, k=3)
        assert m.confirmed_purity == 1.0 and m.false_tracks == 0 and m.missed_targets == 0
    assert n_same >= 0.8 * len(seeds)


def _pooled_purity(streams, s):
    """(purity of the confirmed tracks, their detections, confirmed tracks,
    purity of every track with >= 2 times), pooled over the streams."""
    sums = {True: [0, 0], False: [0, 0]}
    confirmed = 0
    for dets in streams:
        for tr in associate_stream(dets, s).tracks:
            counts = {}
            for d in tr.detections:
                if d.target is not None:
                    counts[d.target] = counts.get(d.target, 0) + 1
            best = max(counts.values(), default=0)
            if tr.n_times < 2 or best == 0:
                continue  # false alarms only: a false track, not in the purity
            for group in {tr.confirmed is not None, False}:
                sums[group][0] += best
                sums[group][1] += len(tr.detections)
            confirmed += tr.confirmed is not None
    (cn, cd), (an, ad) = sums[True], sums[False]
    return (cn / cd if cd else 1.0), cd, confirmed, (an / ad if ad else 1.0)


@pytest.mark.parametrize("noise", [0.0, 0.02])
def test_purity_at_two_false_alarms_per_hundred_sensor_seconds(noise):
    """The issue's target in synthetic streams at 0.02 false alarms per
    sensor-second (entry model): purity of the confirmed tracks >= 99 %.
    Scenario 2's five static disks rarely see a target three times, so the
    confirmed tracks come from a 4 x 4 grid of 1 m disks in the same square
    (three random targets per stream); the Scenario 2 streams check the purity
    of every estimated track."""
    s = AssociationSettings(**GAME, noise=noise)
    lay2, targets2 = scenario2()
    dense, sparse = [], []
    for seed in range(40):
        rng = np.random.default_rng(seed)
        kw = dict(rng=rng, t_max=60, false_alarm_rate=0.02, noise=noise)
        dense.append(entry_stream(grid(), random_lines(rng, 3, 10.0, 0.3, 0.5, 20.0), **kw))
        sparse.append(entry_stream(lay2, targets2, **kw))
    purity, n, confirmed, everything = _pooled_purity(dense, s)
    assert n > 150 and confirmed >= 40  # detections in confirmed tracks
    assert purity >= 0.99
    # tentative pairs {true detection, false alarm} are straight lines too:
    # the purity of every estimated track is lower (benchmarks/robustness.py)
    assert everything >= 0.8
    assert _pooled_purity(sparse, s)[3] >= 0.8


def test_purity_scan_model():
    """Scan model at 1 Hz, p_detect = 0.9 per scan, 0.02 false alarms per scan
    and sensor, 2 cm noise, three random targets: purity of the confirmed
    tracks >= 99 % (of every estimated track >= 95 %)."""
    lay, _ = scenario2()
    s = AssociationSettings(**GAME, noise=0.02)
    streams = []
    for seed in range(40):
        rng = np.random.default_rng(seed)
        targets = random_lines(rng, 3, 10.0, 0.3, 0.5, 20.0)
        streams.append(
            scan_stream(
                lay,
                targets,
                rng=rng,
                t_max=60,
                p_detect=0.9,
                false_alarms_per_scan=0.02,
                noise=0.02,
            )
        )
    purity, n, confirmed, everything = _pooled_purity(streams, s)
    assert n > 300 and confirmed >= 20
    assert purity >= 0.99 and everything >= 0.95


# ---------------------------------------------------------------- metrics


def _track(i, dets, confirmed=True):
    return Track(
        i,
        TrackState.FULLY_OBSERVED if confirmed else TrackState.PARTIALLY_OBSERVED,
        tuple(dets),
        len({d.time for d in dets}),
        None,
        0.0,
        0.0,
        0.0 if confirmed else None,
    )


def test_metrics_by_hand():
    a = [_det(t, t, 0, target="a") for t in (1, 2, 3, 4)]
    b = [_det(t, t, 9, target="b") for t in (1, 2, 3)]
    c = [_det(t, 0, t, target="c") for t in (1, 2, 3)]
    fa = [_det(t, 5, 5, target=None) for t in (1.5, 2.5, 3.5)]
    tracks = [
        _track(1, [a[0], a[1], a[2], fa[0]]),  # 3/4 pure, target a
        _track(2, [a[3], b[0]], confirmed=False),  # 1/2: false (not > half)
        _track(3, [b[1], b[2], b[0]][:2] + [fa[1]]),  # 2/3 pure, target b
        _track(4, [fa[2], b[0]], confirmed=True),  # false and confirmed
    ]
    m = association_metrics(tracks, a + b + c + fa, k=3)
    # majority counts / lengths: track 1 3/4, 2 1/2, 3 2/3, 4 1/2 (all >= 2 times)
    assert m.purity == pytest.approx((3 + 1 + 2 + 1) / (4 + 2 + 3 + 2))
    assert m.confirmed_purity == pytest.approx((3 + 2 + 1) / (4 + 3 + 2))
    assert m.track_purity == 0.0 and m.confirmed_track_purity == 0.0  # none is pure
    pure = association_metrics([_track(1, a[:3]), _track(2, [a[3], fa[0]])], a + fa, k=3)
    assert (pure.track_purity, pure.confirmed_track_purity) == (0.5, 0.5)
    assert pure.purity == pytest.approx(4 / 5)
    assert m.false_tracks == 1
    assert m.duplicate_tracks == 0
    assert m.missed_targets == 1  # c: three times, in no track
    # a: tracks 1,1,1,2 -> 1 swap; b (times 1,2,3): b0 is in tracks 2 and 4 (the
    # last holder counts: 4), b1, b2 in 3 -> 4,3,3: 1 swap
    assert m.swaps == 2
    assert (m.n_tracks, m.n_confirmed, m.n_targets) == (4, 3, 3)
    assert (m.false_alarms, m.false_alarms_in_confirmed) == (3, 3)


def test_metrics_duplicates_and_empty():
    a = [_det(t, t, 0, target="a") for t in (1, 2, 3, 4, 5, 6)]
    m = association_metrics([_track(1, a[:3]), _track(2, a[3:])], a, k=3)
    assert (m.duplicate_tracks, m.missed_targets, m.swaps) == (1, 0, 1)
    e = association_metrics([], [], k=3)
    assert (e.purity, e.n_tracks, e.missed_targets) == (1.0, 0, 0)
    with pytest.raises(InvalidArgumentError):
        association_metrics([object()], [], k=3)


# ---------------------------------------------------------------- the shared base


def test_both_trackers_share_the_track_book_and_its_queries():
    s = AssociationSettings(k=3, speed_min=0.2, speed_max=1.0, side=10.0)
    dets = [Detection(t, (0.5 * t, 5.0), i, target=0) for i, t in enumerate((2.0, 4.0, 6.0))]
    for cls in (association.Associator, association.GroundTruthAssociator):
        tracker = cls(s)
        assert isinstance(tracker, association.TrackerBase)
        assert tracker.time == -math.inf and tracker.tracks == ()
        for d in dets:
            tracker.update(d)
        (tr,) = tracker.tracks
        assert tracker.track(tr.id) is tr and tracker.final_tracks == tracker.all_tracks
        assert math.isfinite(tracker.gate_radius(tr.id, 7.0))
        with pytest.raises(InvalidArgumentError, match=r"^time: must not be earlier"):
            tracker.advance(1.0)
        with pytest.raises(InvalidArgumentError, match=r"^track_id: "):
            tracker.track(99)


def test_gates_count_distinct_times_by_the_one_rule():
    from mpsensor.association.gates import Gates
    from mpsensor.tracks import distinct_times

    s = AssociationSettings(k=3, speed_min=0.2, speed_max=1.0, side=10.0, time_tol=0.1)
    t = np.array([0.0, 0.05, 1.0, 1.08, 1.16, 3.0])
    assert Gates(s).n_times(t) == distinct_times(t, 0.1).size == 3
    assert Gates(s).n_times(np.array([])) == 0
