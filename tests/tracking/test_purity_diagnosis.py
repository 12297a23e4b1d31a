"""benchmarks/tracking_purity.py (issue 21): purity of every tracker by one function,
and the cause of the impure confirmed tracks on manoeuvring streams (bridge legs)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from mpsensor.association import Track
from mpsensor.tracks import Detection, TrackState

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from benchmarks import tracking_purity as tp  # noqa: E402
from benchmarks._streams import StreamSpec, make_stream  # noqa: E402


def _track(tid, targets):
    dets = tuple(Detection(float(k), (1.0, 1.0), 0, j) for k, j in enumerate(targets))
    return Track(tid, TrackState.FULLY_OBSERVED, dets, len(dets), None, 0.0, 0.0, 0.0)


def test_purity_two_ways_by_hand():
    """Track mean (the table's) and pooled over detections, against hand counts:
    (0, 0, 0, 1) -> 3/4, (1, 1) -> 1; a one-detection track and a track of
    false alarms only are not scored."""
    tracks = [_track(1, (0, 0, 0, 1)), _track(2, (1, 1)), _track(3, (2,)), _track(4, (None,) * 3)]
    p = tp.purities(tracks)
    assert p["track_mean"] == pytest.approx((0.75 + 1.0) / 2)
    assert p["pooled"] == pytest.approx(5 / 6)
    assert (p["n_tracks"], p["n_impure"], p["dets"], p["foreign"]) == (2, 1, 6, 1)


def _impure(stream, rule):
    with tp.rule_off(rule) as book_rule:
        tracks, log = tp.play(stream, book_rule)
    return [tr for tr in tracks if len(tp._counts(tr)) > 1], log


def test_the_mixed_track_of_a_manoeuvring_stream_is_a_bridge():
    """Entry model, dev stream 1000: a confirmed track of target 1 gets target 2's
    detections as a new leg bridged to its refuted line ("unobserved since",
    infinite odds from the old line's silence alone); every foreign detection
    is on such a leg; with bridges off alone the stream's confirmed tracks are pure."""
    st = make_stream(StreamSpec(model="entry", motion="manoeuvre"), 1000)
    bad, log = _impure(st, "none")
    # the case the diagnosis found (tracking_purity.py); a fix of the bridge's
    # odds that makes this stream pure should turn this test into its regression
    assert bad, "seed 1000 is pure now: the bridge mixing is fixed, update this test"
    for tr in bad:
        who = max(tp._counts(tr).items(), key=lambda kv: kv[1])[0]
        legs = tr.legs
        for d in tr.detections:
            if d.target != who:
                # the legs hold the associator's detections (no truth): by time and sensor
                leg = next(
                    lg
                    for lg in legs
                    if (d.time, d.sensor) in {(x.time, x.sensor) for x in lg.detections}
                )
                assert leg.start == min(x.time for x in leg.detections)  # a bridge's start
        assert any("unobserved since" in (w or "") for _, _, w in log[tr.id])
    assert _impure(st, "bridge")[0] == []
