"""The motion-model seam (:mod:`mpsensor.scenario.motion`).

References: closed forms independent of the implementation: the straight
line, the reflected motion as the line folded modulo 2L written as
``L - |mod(u, 2L) - L|`` with the velocity sign from which half-period the
unfolded coordinate is in, the bounce times checked by their defining
properties (the velocity flips there, the motion is affine between them),
and a toy third motion (a regular hexagon, a left turn of 60 degrees every
2 s) registered here: a closed polygon whose vertices are known, played by
:class:`~mpsensor.scenario.Target` and the game without editing either.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpsensor.errors import InvalidArgumentError, ScenarioError
from mpsensor.scenario import GameConfig, Scenario, Sensor, Target, TargetMotion, Workspace
from mpsensor.scenario import motion as motion_module
from mpsensor.scenario.motion import (
    MOTIONS,
    Motion,
    Reflect,
    Straight,
    motion_class,
    motion_names,
    register_motion,
)
from mpsensor.sim import simulate

L = 10.0
RNG = np.random.default_rng(1919)
CASES = [
    (tuple(RNG.uniform(0.0, L, 2)), float(RNG.uniform(-math.pi, math.pi)), float(s), float(t0))
    for s, t0 in zip(RNG.uniform(0.2, 2.0, 6), RNG.uniform(0.0, 3.0, 6), strict=True)
]


def _unfolded(origin, heading, speed, t0, t):
    v = speed * np.array([math.cos(heading), math.sin(heading)])
    return np.asarray(origin) + (np.asarray(t)[..., None] - t0) * v, v


def _segments_affine(m: Motion, cuts, side=L, n=40):
    """Largest deviation of the motion from the straight line through its
    positions at the ends of each piece ``[cuts[i], cuts[i+1]]``."""
    worst = 0.0
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        s = np.linspace(a, b, n)
        w = (s - a) / (b - a) if b > a else np.zeros_like(s)
        line = m.position(a, side) + w[:, None] * (m.position(b, side) - m.position(a, side))
        worst = max(worst, float(np.abs(m.position(s, side) - line).max()))
    return worst


# ---------------------------------------------------------------- Straight and Reflect


@pytest.mark.parametrize(("origin", "heading", "speed", "t0"), CASES)
def test_straight_is_the_line(origin, heading, speed, t0):
    m = Straight(origin, heading, speed, t0)
    t = np.linspace(0.0, 40.0, 81)
    u, v = _unfolded(origin, heading, speed, t0, t)
    np.testing.assert_allclose(m.position(t), u, rtol=0, atol=1e-12)
    np.testing.assert_allclose(m.velocity(7.0), v, rtol=0, atol=1e-15)
    assert m.course_changes(0.0, 40.0, L).size == 0 and not m.stays_inside
    # the exit: the first time a coordinate reaches a wall it moves towards
    hits = [((L if vc > 0 else 0.0) - oc) / vc for oc, vc in zip(origin, v, strict=True) if vc]
    assert m.exit_time(L) == pytest.approx(t0 + min(hits), abs=1e-12)


@pytest.mark.parametrize(("origin", "heading", "speed", "t0"), CASES)
def test_reflect_is_the_line_folded_modulo_2L(origin, heading, speed, t0):
    m = Reflect(origin, heading, speed, t0)
    t = np.linspace(0.0, 80.0, 1601)
    u, v = _unfolded(origin, heading, speed, t0, t)
    want = L - np.abs(np.mod(u, 2 * L) - L)
    np.testing.assert_allclose(m.position(t, L), want, rtol=0, atol=1e-12)
    # velocity: +v in the first half period of the unfolded coordinate, -v in the second
    for s, us in zip(t[1::37], u[1::37], strict=True):
        if np.min(np.abs(np.mod(us + 1e-9, L))) < 1e-6:
            continue  # on a wall: the leg after the bounce is asked for
        sign = np.where(np.mod(us, 2 * L) < L, 1.0, -1.0)
        np.testing.assert_allclose(m.velocity(s, L), sign * v, rtol=0, atol=1e-15)
    assert m.stays_inside and m.exit_time(L) == math.inf
    with pytest.raises(InvalidArgumentError, match="side: is required"):
        m.position(1.0)


@pytest.mark.parametrize(("origin", "heading", "speed", "t0"), CASES)
def test_reflect_course_changes_are_exactly_the_bounces(origin, heading, speed, t0):
    m = Reflect(origin, heading, speed, t0)
    t_a, t_b = 1.3, 61.7
    changes = m.course_changes(t_a, t_b, L)
    assert changes.size > 3 and np.all(np.diff(changes) > 0)
    assert np.all((changes > max(t_a, t0)) & (changes <= t_b))
    for c in changes:  # on a wall, and a velocity component reverses there
        p = m.position(c, L)
        assert min(np.abs(p).min(), np.abs(p - L).min()) < 1e-9
        before, after = m.velocity(c - 1e-7, L), m.velocity(c + 1e-7, L)
        assert np.any(np.sign(before) != np.sign(after))
    # no bounce missed: the motion is affine between consecutive changes
    cuts = [max(t_a, t0), *changes.tolist(), t_b]
    assert _segments_affine(m, cuts) < 1e-9
    unsplit = [max(t_a, t0), t_b]
    assert _segments_affine(m, unsplit) > 1e-3  # (the check can fail)


def test_a_corner_is_one_course_change():
    m = Reflect((0.0, 0.0), math.pi / 4, math.sqrt(2.0), 0.0)
    np.testing.assert_allclose(m.course_changes(0.0, 35.0, L), [10.0, 20.0, 30.0], atol=1e-12)
    assert m.velocity(10.5, L) == pytest.approx([-1.0, -1.0])


def test_target_delegates_to_its_motion():
    for name, cls in ((TargetMotion.CROSS, Straight), (TargetMotion.REFLECT, Reflect)):
        t = Target(None, 0.4, 0.7, t0=2.0, start=(3.0, 4.0), motion=name)
        m = cls(t.origin, 0.4, 0.7, 2.0)
        assert type(t.trajectory) is cls and t.motion is name
        s = np.linspace(0.0, 50.0, 11)
        np.testing.assert_array_equal(t.position(s, L), m.position(s, L))
        np.testing.assert_array_equal(t.velocity_at(33.0, L), m.velocity(33.0, L))
        np.testing.assert_array_equal(t.course_changes(0, 50, L), m.course_changes(0, 50, L))
        assert t.exit_time(L) == m.exit_time(L)
        np.testing.assert_array_equal(t.chord(L), m.first_chord(L))


# ---------------------------------------------------------------- the registry


def test_every_member_is_registered_and_unknown_names_fail():
    assert set(motion_names()) >= {m.value for m in TargetMotion}
    assert motion_class("cross") is Straight and motion_class(TargetMotion.REFLECT) is Reflect
    with pytest.raises(InvalidArgumentError, match=r'target_motion: must be one of "cross"'):
        motion_class("orbit", "target_motion")
    with pytest.raises(InvalidArgumentError, match="name: is registered already"):
        register_motion("reflect", Reflect)
    with pytest.raises(InvalidArgumentError, match="cls: must be a subclass of Motion"):
        register_motion("orbit", object)  # type: ignore[arg-type]
    with pytest.raises(ScenarioError, match="motion: must be one of"):
        Target((0.0, 1.0), 0.0, 1.0, motion="orbit")


# ---------------------------------------------------------------- a third motion


class Hexagon(Motion):
    """A left turn of 60 degrees every 2 s: a regular hexagon of side 2 speed."""

    period, turn = 2.0, math.pi / 3
    stays_inside = True  # (the hexagons of these tests lie in S)

    def _leg(self, t):
        return np.floor(np.maximum(np.asarray(t, dtype=float) - self.t0, 0.0) / self.period)

    def position(self, t, side=None):
        t = np.asarray(t, dtype=float)
        n = self._leg(t)
        w = np.exp(1j * self.turn)
        z = complex(*self.origin) + self.speed * self.period * np.exp(1j * self.heading) * (
            (1 - w**n) / (1 - w)
        )
        z = z + (t - self.t0 - n * self.period) * self.speed * np.exp(
            1j * (self.heading + n * self.turn)
        )
        return np.stack([z.real, z.imag], axis=-1)

    def velocity(self, t, side=None):
        h = self.heading + float(self._leg(t)) * self.turn
        return self.speed * np.array([math.cos(h), math.sin(h)])

    def course_changes(self, t_a, t_b, side=None):
        lo = max(t_a, self.t0)
        k = np.arange(
            math.floor((lo - self.t0) / self.period) + 1, (t_b - self.t0) // self.period + 1
        )
        times = self.t0 + k * self.period
        return times[(times > lo) & (times <= t_b)]

    def exit_time(self, side):
        return math.inf


@pytest.fixture
def hexagon(monkeypatch):
    monkeypatch.setattr(motion_module, "MOTIONS", dict(MOTIONS))
    register_motion("hexagon", Hexagon)
    return "hexagon"


def _entry_time(p, v, t0, centre, r):
    w = p - centre
    a, b, c = v @ v, 2 * w @ v, w @ w - r * r
    disc = b * b - 4 * a * c
    if disc < 0:
        return None
    s = (-b - math.sqrt(disc)) / (2 * a)
    return t0 + s if s >= 0 else None


def test_a_registered_motion_is_a_target_motion(hexagon):
    t = Target(None, 0.0, 0.5, t0=1.0, start=(4.0, 3.0), motion=hexagon)
    assert t.motion == "hexagon" and isinstance(t.trajectory, Hexagon)
    corners = [(4.0, 3.0), (5.0, 3.0), (5.5, 3.0 + math.sqrt(0.75)), (5.0, 3.0 + math.sqrt(3.0))]
    got = t.position(1.0 + 2.0 * np.arange(4), L)
    np.testing.assert_allclose(got, corners, atol=1e-12)
    assert t.position(13.0, L) == pytest.approx([4.0, 3.0], abs=1e-12)  # closed after six legs
    np.testing.assert_allclose(t.course_changes(0.0, 9.5, L), [3.0, 5.0, 7.0, 9.0])
    assert t.velocity_at(3.0, L) == pytest.approx([0.25, 0.5 * math.sqrt(0.75)])
    assert t.exit_time(L) == math.inf
    with pytest.raises(
        ScenarioError, match='motion: must be one of "cross", "reflect", .*"hexagon"'
    ):
        Target(None, 0.0, 0.5, start=(4.0, 3.0), motion="orbit")


def test_the_game_splits_its_steps_at_any_course_change(hexagon):
    """Steps of 0.7 s with turns every 2 s (inside steps): each turn is logged
    and restarts the track, and the detections are the closed-form entries of
    the leg they lie on into the disks."""
    t = Target(None, 0.0, 0.5, start=(4.0, 3.0), motion=hexagon)
    detectors = [((5.3, 3.3), 0.25), ((5.38, 4.37), 0.3), ((3.8, 4.4), 0.25)]
    pursuer = Sensor((1.0, 8.5), 0.5, v_max=1.0, omega_max=2.0)
    sensors = (*(Sensor(c, r) for c, r in detectors), pursuer)
    sc = Scenario(Workspace(L), sensors, (t,), k=3)
    res = simulate(sc, GameConfig(dt=0.7, t_max=12.0, policy="static"))
    turns = [e.time for e in res.events_of("bounce")]
    np.testing.assert_allclose(turns, 2.0 * np.arange(1, 7), atol=1e-12)  # t_max included
    (o,) = res.summary.outcomes
    assert o.track_restarts == len(turns)
    dets = [e for e in res.events_of("detect") if e.sensor != 3]
    assert [e.sensor for e in dets] == [0, 1, 2]
    for e in dets:
        leg = math.floor(e.time / 2.0) * 2.0
        c, r = np.array(sensors[e.sensor].position), sensors[e.sensor].radius
        p, v = t.position(leg, L), t.velocity_at(leg, L)
        assert e.time == pytest.approx(_entry_time(p, v, leg, c, r), abs=1e-9)
        assert e.position == pytest.approx(t.position(e.time, L), abs=1e-12)
