"""A pursuer whose track another sensor's capture dropped says why it stopped.

The toy of ``tests/sim/test_capture_track.py`` with a second pursuer: pursuer
1 (index 0, at (5, 1), 1 m/s) pursues B's track; A, coming south along
x = 5 from (5, 5.5) at 0.2 m/s, is fully observed by three static disks
(radius 1.05 m at x = 6, y = 4.6, 3.6, 3.2) after that, so the slow pursuer
2 (index 7, at (9, 1), 0.4 m/s) pursues A's track.  Pursuer 1 meets A head-on
on its way to B and catches it: the network drops A's track (the one nearest
the capture point), and pursuer 2 stops.  Before, it stopped without an
event; now a ``"cancel"`` names the capture.

References (none from the code under test): A's third entry time, a vertical
line 1 m from a disk's centre entering it ``sqrt(r^2 - 1)`` above the centre.
"""

from __future__ import annotations

import math

import pytest

from mpsensor import simulate
from mpsensor.scenario import GameConfig, Scenario, Sensor, Target, Workspace
from mpsensor.sim import StaticPolicy

DY = math.sqrt(1.05**2 - 1.0)
SLOW = 7  # index of the second pursuer


def _game():
    south = -math.pi / 2
    disks = [(6.0, y) for y in (9.0, 8.0, 7.0, 4.6, 3.6, 3.2)]
    sensors = (
        Sensor((5.0, 1.0), 0.3, heading=math.pi / 2, v_max=1.0, omega_max=2.0),
        *(Sensor(c, 1.05) for c in disks),
        Sensor((9.0, 1.0), 0.3, heading=math.pi, v_max=0.4, omega_max=2.0),
    )
    targets = (
        Target(None, south, 0.2, start=(5.0, 5.5)),  # A
        Target(None, south, 0.3, start=(5.0, 9.9)),  # B
    )
    sc = Scenario(Workspace(10.0), sensors, targets, k=3)
    return simulate(sc, GameConfig(dt=0.05, t_max=40.0), policy=StaticPolicy())


@pytest.fixture(scope="module")
def res():
    return _game()


def test_the_second_pursuer_goes_for_the_track_the_first_one_catches(res):
    first, second = res.events_of("pursue")
    assert (first.sensor, first.track, first.target) == (0, 1, 1)
    assert (second.sensor, second.track, second.target) == (SLOW, 2, 0)
    assert second.time == pytest.approx((5.5 - 3.2 - DY) / 0.2, abs=1e-6)
    cap = res.events_of("capture")[0]
    assert (cap.sensor, cap.target, cap.track) == (0, 0, 2)


def test_the_pursuer_of_the_dropped_track_logs_a_cancel_at_the_capture(res):
    cap = res.events_of("capture")[0]
    (cancel,) = res.events_of("cancel")
    assert (cancel.sensor, cancel.track, cancel.target) == (SLOW, 2, 0)
    assert cancel.time == cap.time
    assert res.events.index(cancel) == res.events.index(cap) + 1
    assert cancel.detail == "pursuit: track 2 dropped: sensor 1's capture was nearest it"
    assert res.summary.association.cancelled == 1


def test_the_capturing_pursuer_goes_on_and_the_stopped_one_stays_free(res):
    cap_a, cap_b = res.events_of("capture")
    assert (cap_b.sensor, cap_b.target, cap_b.track, cap_b.detail) == (0, 1, 1, "")
    assert not [e for e in res.events if e.sensor == SLOW and e.time > cap_a.time]
    assert res.terminated
