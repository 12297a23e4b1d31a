"""OSPA, GOSPA and the track metrics (mpsensor.association.mot), by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpsensor.association import (
    MotFrame,
    Track,
    gospa,
    mot_metrics,
    ospa,
)
from mpsensor.errors import InvalidArgumentError
from mpsensor.tracks import Detection, TrackState


def _det(t, target=None, x=0.0, y=0.0):
    return Detection(float(t), (float(x), float(y)), 0, target, None)


def _track(i, dets):
    return Track(
        i, TrackState.FULLY_OBSERVED, tuple(dets), len({d.time for d in dets}), None, 0.0, 0.0
    )


def _frame(t, truth, est):
    """truth, est: dict id -> (x, y)."""
    return MotFrame(
        time=float(t),
        truth_ids=tuple(truth),
        truth=np.array(list(truth.values()), dtype=float).reshape(-1, 2),
        track_ids=tuple(est),
        estimates=np.array(list(est.values()), dtype=float).reshape(-1, 2),
    )


PTS = np.array([[0.0, 0.0], [3.0, 4.0], [10.0, 1.0]])

# ---------------------------------------------------------------- set distances


@pytest.mark.parametrize("c, p", [(1.0, 2.0), (2.5, 1.0), (0.5, 3.0)])
def test_identical_and_empty(c, p):
    assert ospa(PTS, PTS, c=c, p=p) == 0.0
    assert gospa(PTS, PTS[::-1], c=c, p=p).distance == 0.0
    assert ospa([], [], c=c, p=p) == 0.0 and gospa([], [], c=c, p=p).distance == 0.0
    assert ospa([], PTS, c=c, p=p) == pytest.approx(c)
    assert ospa(PTS, [], c=c, p=p) == pytest.approx(c)
    # GOSPA of n missed points: (n c^p / 2)^(1/p)
    g = gospa(PTS, [], c=c, p=p)
    assert g.distance == pytest.approx((3 * c**p / 2) ** (1 / p))
    assert (g.n_missed, g.n_false, g.localisation, g.false) == (3, 0, 0.0, 0.0)


def test_one_missed_target_defaults():
    # c = 1 m, p = 2 by default: one missed target costs (c^p / 2)^(1/p) = sqrt(1/2)
    g = gospa([[1.0, 2.0]], [])
    assert g.distance == pytest.approx(math.sqrt(0.5))
    assert g.missed == pytest.approx(0.5)
    f = gospa([], [[1.0, 2.0]])
    assert (f.n_false, f.false) == (1, pytest.approx(0.5))


def test_localisation_and_cutoff():
    truth = [[0.0, 0.0], [5.0, 5.0]]
    est = [[0.3, 0.4], [5.0, 5.0 + 1.5]]  # 0.5 m off, and 1.5 m off (beyond c = 1)
    g = gospa(truth, est, c=1.0, p=2)
    assert g.pairs == ((0, 0),)
    assert g.localisation == pytest.approx(0.25)
    assert (g.n_missed, g.n_false) == (1, 1)
    assert g.distance == pytest.approx(math.sqrt(0.25 + 0.5 + 0.5))
    assert g.distance**2 == pytest.approx(g.localisation + g.missed + g.false)
    # OSPA: (1/2 (0.5^2 + min(1.5, 1)^2))^(1/2)
    assert ospa(truth, est, c=1.0, p=2) == pytest.approx(math.sqrt((0.25 + 1.0) / 2))
    # a larger cut-off assigns both pairs
    g3 = gospa(truth, est, c=3.0, p=2)
    assert g3.localisation == pytest.approx(0.25 + 2.25) and g3.n_missed == 0


def test_cardinality_error_ospa():
    # 1 estimate exact on one of 3 points: OSPA = (2 c^p / 3)^(1/p)
    assert ospa(PTS, PTS[:1], c=2.0, p=1) == pytest.approx(2 * 2.0 / 3)


def test_optimal_assignment_not_greedy():
    # greedy nearest would pair truth 0 with est 0 (0.6) and leave truth 1 with 1.0;
    # the optimum pairs crosswise (0.8 + 0.8 in the first power)
    truth = [[0.0, 0.0], [1.2, 0.0]]
    est = [[0.6, 0.0], [-0.8, 0.0]]
    g = gospa(truth, est, c=5.0, p=1)
    assert g.localisation == pytest.approx(0.8 + 0.6)
    assert sorted(g.pairs) == [(0, 1), (1, 0)]


@pytest.mark.parametrize("kwargs", [dict(c=0.0), dict(c=-1.0), dict(p=0.5), dict(p=float("nan"))])
def test_bad_parameters(kwargs):
    with pytest.raises(InvalidArgumentError):
        ospa(PTS, PTS, **kwargs)
    with pytest.raises(InvalidArgumentError):
        gospa(PTS, PTS, **kwargs)


def test_bad_points():
    with pytest.raises(InvalidArgumentError):
        ospa([[0.0, 0.0, 0.0]], [])
    with pytest.raises(InvalidArgumentError):
        gospa([[np.nan, 0.0]], [])


# ---------------------------------------------------------------- over a game


def test_switches_and_fragmentations_by_hand():
    # target "a" matched to track 1, lost for two frames, matched to 1 again
    # (one fragmentation, no switch), then to track 2 (one switch);
    # target "b" is present in frames 0-1 only, matched to 3 then unmatched
    # (no fragmentation: never matched again)
    a = [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0), (5, 0)]
    frames = [
        _frame(0, {"a": a[0], "b": (9, 9)}, {1: a[0], 3: (9, 9)}),
        _frame(1, {"a": a[1], "b": (9, 8)}, {1: a[1]}),
        _frame(2, {"a": a[2]}, {}),
        _frame(3, {"a": a[3]}, {1: (3, 5)}),  # 5 m off: beyond c, unmatched
        _frame(4, {"a": a[4]}, {1: a[4]}),
        _frame(5, {"a": a[5]}, {2: a[5], 1: (50, 50)}),
    ]
    m = mot_metrics(frames, [], [])
    assert (m.id_switches, m.fragmentations, m.n_frames) == (1, 1, 6)
    assert (m.cutoff, m.order) == (1.0, 2.0)
    # per frame GOSPA^2: 0, 0.5, 0.5, 1.0, 0, 0.5 (missed / false at c^2 / 2 each)
    assert m.gospa_missed == pytest.approx((0 + 0.5 + 0.5 + 0.5 + 0 + 0) / 6)
    assert m.gospa_false == pytest.approx((0 + 0 + 0 + 0.5 + 0 + 0.5) / 6)
    assert m.gospa_localisation == 0.0
    expect = [0, math.sqrt(0.5), math.sqrt(0.5), 1.0, 0, math.sqrt(0.5)]
    assert m.gospa == pytest.approx(np.mean(expect))
    assert m.ospa == pytest.approx(np.mean([0, math.sqrt(0.5), 1.0, 1.0, 0, math.sqrt(0.5)]))


def test_switch_back_and_forth():
    frames = [_frame(t, {"a": (t, 0)}, {1 + t % 2: (t, 0)}) for t in range(4)]
    m = mot_metrics(frames, [], [])
    assert (m.id_switches, m.fragmentations) == (3, 0)


def test_purity_and_completeness_by_hand():
    a = [_det(t, "a") for t in (1, 2, 3, 4)]
    b = [_det(t, "b") for t in (1, 2, 3, 4, 5)]
    fa = [_det(2.5), _det(3.5)]
    tracks = [
        _track(1, [a[0], a[1], a[2], fa[0]]),  # dominant a, 3/4
        _track(2, [b[0], b[1], a[3]]),  # dominant b, 2/3
        _track(3, [b[3]]),  # one detection: not in the purity, b's
        _track(4, [fa[1]]),  # false alarms only: no dominant target
    ]
    m = mot_metrics([], tracks, a + b + fa)
    assert m.purity == pytest.approx((3 / 4 + 2 / 3) / 2)
    # a: times 1, 2, 3 covered by its track (4 is in b's track): 3/4
    # b: times 1, 2 (track 2) and 4 (track 3, dominated by b): 3/5
    assert m.completeness == pytest.approx((3 / 4 + 3 / 5) / 2)
    assert (m.ospa, m.gospa, m.n_frames) == (0.0, 0.0, 0)


def test_completeness_counts_distinct_times():
    # two detections of a at one time, both held: one time covered of two
    a = [_det(1, "a", 0, 0), _det(1, "a", 0.1, 0), _det(2, "a")]
    m = mot_metrics([], [_track(1, a[:2])], a)
    assert m.completeness == pytest.approx(1 / 2)
    assert m.purity == 1.0


def test_nothing():
    m = mot_metrics([], [], [])
    assert (m.purity, m.completeness, m.id_switches, m.fragmentations) == (1.0, 1.0, 0, 0)


def test_bad_records():
    with pytest.raises(InvalidArgumentError):
        mot_metrics([object()], [], [])
    with pytest.raises(InvalidArgumentError):
        mot_metrics([], [object()], [])
