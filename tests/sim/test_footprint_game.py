"""The footprint seam in the game: a non-disk footprint needs no edit in sim/.

A toy footprint, an axis-aligned square (:class:`Square`, registered as
``"square-test"``), is carried by the sensors of short games; the game's
detections, scans and false alarms are the square's, not the disk's of the
sensor's radius.  References: the closed-form times at which a straight
line enters and leaves the square.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import pytest
import shapely

import mpsensor
from mpsensor.footprint import FOOTPRINTS, DiskFootprint, Footprint, register_footprint
from mpsensor.scenario import GameConfig, Scenario, Sensor, Target, Workspace
from mpsensor.sim import StaticPolicy


@dataclass(frozen=True)
class Square(Footprint):
    """The closed square of half-side ``half`` centred on the sensor (axis-aligned)."""

    half: float
    kind: ClassVar[str] = "square-test"

    @property
    def max_reach(self) -> float:
        return self.half * math.sqrt(2.0)

    def contains(self, centre: Any, points: Any, *, rtol: float = 0.0) -> np.ndarray:
        d = np.abs(np.asarray(points, float) - np.asarray(centre, float))
        return np.all(d <= self.half * (1 + rtol), axis=-1)

    def _slab(self, d0: np.ndarray, d1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Where ``d0 + s (d1 - d0)`` is inside the open square: ``(s_in, s_out)``."""
        e = d1 - d0
        with np.errstate(divide="ignore", invalid="ignore"):
            a = (-self.half - d0) / e
            b = (self.half - d0) / e
        lo = np.where(e == 0, np.where(np.abs(d0) < self.half, -np.inf, np.inf), np.minimum(a, b))
        hi = np.where(e == 0, np.where(np.abs(d0) < self.half, np.inf, -np.inf), np.maximum(a, b))
        return lo.max(axis=-1), hi.min(axis=-1)

    def entry_fraction(self, d0: Any, d1: Any) -> np.ndarray:
        d0, d1 = np.asarray(d0, float), np.asarray(d1, float)
        s_in, s_out = self._slab(d0, d1)
        outside = ~self.contains(np.zeros(2), d0)
        ok = outside & (s_in <= s_out) & (s_in >= 0) & (s_in <= 1)
        return np.where(ok, s_in, np.nan)

    def inside_interval(self, d0: Any, d1: Any) -> tuple[float, float] | None:
        s_in, s_out = self._slab(np.asarray(d0, float), np.asarray(d1, float))
        lo, hi = max(float(s_in), 0.0), min(float(s_out), 1.0)
        return (lo, hi) if lo < hi else None

    def sample(self, centre: Any, n: int, rng: Any) -> np.ndarray:
        gen = np.random.default_rng(rng)
        return np.asarray(centre, float) + gen.uniform(-self.half, self.half, (n, 2))

    def cone(self, points: Any, centre: Any, normals: Any = None):
        raise NotImplementedError("not needed by these games")

    def grow(self, segment: Any, *, quad_segs: int = 8) -> shapely.Polygon:
        seg = np.asarray(segment, float)
        boxes = [shapely.box(*(p - self.half), *(p + self.half)) for p in seg]
        return shapely.union_all(boxes).convex_hull

    def inset(self, distance: float) -> Square | None:
        h = self.half - float(distance)
        return Square(h) if h > 0 else None

    def patch(self, centre: Any, **style: Any) -> Any:
        from matplotlib.patches import Rectangle

        c = np.asarray(centre, float)
        return Rectangle(c - self.half, 2 * self.half, 2 * self.half, **style)


@pytest.fixture(autouse=True)
def _registered():
    register_footprint("square-test", Square)
    yield
    del FOOTPRINTS["square-test"]


HALF = 1.0
LINE_Y = 5.5  # the target's line: it crosses the square x in [4, 6]
SPEED = 0.5


def _scenario(sensing: Footprint | None) -> Scenario:
    """A static sensor at (5, 5) with ``sensing``, a target along y = 5.5 from
    the left wall, and a pursuer in a corner that never sees it (a disk)."""
    sensors = (
        Sensor((5.0, 5.0), HALF, sensing=sensing),
        Sensor((0.5, 0.5), 0.3, v_max=1.0, omega_max=2.0),
    )
    target = Target((0.0, LINE_Y), 0.0, SPEED)
    return Scenario(Workspace(10.0), sensors, (target,), k=3)


class _Watch(StaticPolicy):
    """Watch only: nobody pursues, nobody moves."""

    def on_fully_observed(self, game, track):
        return False


def _play(sensing: Footprint | None, **game: Any):
    cfg = GameConfig(dt=0.1, t_max=25.0, **game)
    return mpsensor.simulate(_scenario(sensing), cfg, policy=_Watch())


def test_the_toy_is_a_footprint_of_the_registry():
    fp = mpsensor.footprint.footprint_from("square-test", half=HALF)
    assert fp == Square(HALF) and fp.kind == "square-test"
    # its closed forms: the line enters at x = 4 and leaves at x = 6
    d0, d1 = np.array([-5.0, 0.5]), np.array([5.0, 0.5])
    assert float(fp.entry_fraction(d0, d1)) == pytest.approx(0.4, abs=1e-15)
    assert fp.inside_interval(d0, d1) == pytest.approx((0.4, 0.6), abs=1e-15)


def test_entry_detection_is_the_squares_entry_time():
    square = _play(Square(HALF))
    disk = _play(None)
    (det,) = square.events_of("detect")
    # x(t) = SPEED t reaches the square's side x = 5 - HALF
    assert det.time == pytest.approx((5.0 - HALF) / SPEED, abs=1e-9)
    assert det.position == pytest.approx((5.0 - HALF, LINE_Y), abs=1e-9)
    # the disk of the same radius: the chord of y = 5.5 starts at 5 - sqrt(r^2 - 0.25)
    (ref,) = disk.events_of("detect")
    assert ref.time == pytest.approx((5.0 - math.sqrt(HALF**2 - 0.25)) / SPEED, abs=1e-9)
    assert det.time < ref.time - 0.2


def test_scans_see_the_square_and_false_alarms_lie_in_it():
    res = _play(
        Square(HALF), detection_model="scan", scan_interval=0.5, false_alarm_rate=4.0, seed=3
    )
    times = sorted({round(e.time, 9) for e in res.events_of("detect")})
    # the target is in the closed square for x in [4, 6]: t in [8, 12], scans every 0.5 s
    assert times == pytest.approx(list(np.arange(8.0, 12.0 + 1e-9, 0.5)), abs=1e-9)
    fa = np.array([e.position for e in res.events_of("false_alarm") if e.sensor == 0])
    assert len(fa) > 50
    assert Square(HALF).contains((5.0, 5.0), fa, rtol=1e-12).all()
    # in the corners of the square, outside the disk of the same radius: the square's draw
    assert (np.hypot(*(fa - 5.0).T) > HALF).any()


def test_a_disk_subclass_is_consulted():
    """A disk that counts its calls: the game asks the sensor's footprint (and
    the game is the disk's: the same detection as the plain disk)."""
    calls: list[str] = []

    @dataclass(frozen=True)
    class Counting(DiskFootprint):
        """A disk that records what it is asked."""

        def contains(self, centre, points, *, rtol=0.0):
            calls.append("contains")
            return super().contains(centre, points, rtol=rtol)

        def entry_fraction(self, d0, d1):
            calls.append("entry_fraction")
            return super().entry_fraction(d0, d1)

    counted = _play(Counting(HALF))
    plain = _play(None)
    assert {"contains", "entry_fraction"} <= set(calls)
    assert [(e.kind, e.time, e.position) for e in counted.events] == [
        (e.kind, e.time, e.position) for e in plain.events
    ]


def test_the_environment_draws_the_footprint(monkeypatch):
    pytest.importorskip("pettingzoo")
    from mpsensor.envs import parallel_env

    drawn = []
    orig = Square.patch

    def spy(self, centre, **style):
        drawn.append(tuple(centre))
        return orig(self, centre, **style)

    monkeypatch.setattr(Square, "patch", spy)
    sc = _scenario(Square(HALF))
    env = parallel_env(sc, config=GameConfig(dt=0.1, t_max=5.0), render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    assert img.ndim == 3 and img.shape[2] == 3
    assert drawn == [(5.0, 5.0)]
