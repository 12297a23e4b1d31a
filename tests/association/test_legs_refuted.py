"""Legs of tracks (issue 21, manoeuvres): a confirmed track whose current leg
the silence refutes after its latest detection is deleted (its target turned
or left S) and comes back on its id with detections its line explains."""

from __future__ import annotations

from mpsensor.association import AssociationSettings, Associator, TrackEvent
from mpsensor.association.manoeuvre import TURNED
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
    a.update(Detection(14.0, (2.0, 9.0), 3))
    assert 1 not in [t.id for t in a.tracks]
