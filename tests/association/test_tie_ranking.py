"""A tie between two-point tentative hypotheses goes to the one already reported.

A line through two points has no residual degree of freedom: its residual
sum of squares is zero in exact arithmetic, so it must not rank two such
hypotheses (floating-point round-off did, ahead of "reported already", and
changed a reported track's pairing on an update that brought no detection).

Reference: the detections are the first five of benchmark stream
``entry/fa0/sd0.02/cross`` seed 1079 (a development seed), with their ground
truth: 7.87 s and 9.34 s are target 0, 11.42 s and 12.76 s target 2, 12.06 s
target 1.  Exactly, the hypotheses {11.42, 12.76} (reported) and {7.87, 12.76}
both fit with zero residual; the reported one must stay.
"""

from __future__ import annotations

from mpsensor.association import AssociationSettings, Associator
from mpsensor.tracks import Detection, DiskEntry

S = AssociationSettings(k=3, speed_min=0.4, speed_max=0.5, side=10.0, noise=0.02, t_start=0.0)

_ROWS = [  # time, position, sensor, target, entry (centre, velocity)
    (7.868785069852654, (8.299890365652026, 9.543636269403146), 8, 0,
     (8.456635034929732, 8.288455184117872), (-0.9396926207859083, 0.3420201433256689)),
    (9.335871209497672, (8.861932534189911, 9.093667632836473), 8, 0,
     (7.709256409646826, 8.560478757447644), (0.9396926207859083, -0.3420201433256689)),
    (11.420546107471093, (6.055416753792965, 9.022491755123465), 7, 2,
     (5.44388743441543, 7.960867550831117), (-0.7660444431189779, 0.6427876096865395)),
    (12.062422325083743, (9.551242782685998, 2.1007346904976893), 2, 1,
     (8.3811516085903, 1.7067909637983218), (0.766044443118978, 0.6427876096865393)),
    (12.755565452066206, (6.381809678551083, 8.501003390484653), 8, 2,
     (7.6233340535059515, 8.591751937540941), (-0.9396926207859083, 0.3420201433256689)),
]  # fmt: skip


def _detections() -> list[Detection]:
    return [
        Detection(t, p, s, target=g, entry=DiskEntry(centre=c, velocity=v, radius=1.25))
        for t, p, s, g, c, v in _ROWS
    ]


def _track_of(assoc: Associator, time: float) -> tuple[int, frozenset[float]]:
    for tr in assoc.tracks:
        times = frozenset(round(d.time, 2) for d in tr.detections)
        if round(time, 2) in times:
            return tr.id, times
    raise AssertionError(f"no live track holds the detection at {time}")


def test_reported_two_point_track_keeps_its_pairing_on_an_empty_step():
    assoc = Associator(S)
    for d in _detections():
        assoc.update(d)
    tid, times = _track_of(assoc, 12.76)
    assert times == {11.42, 12.76}  # the true pairing (target 2), as reported
    for t in (13.0, 14.0, 15.0):  # no detection: nothing may change the pairing
        assoc.advance(t)
        assert _track_of(assoc, 12.76) == (tid, times)
