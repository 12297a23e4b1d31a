"""The sensing-footprint seam (mpsensor.footprint).

References: closed forms (the pill's area 2 r l + pi r^2, the entry
fraction of a line through the centre, asin(r / d)), the engine's own
functions for the straight-step questions, coverage's cone arithmetic and
the engine's false-alarm draw, written out here independently.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from mpsensor.errors import InvalidArgumentError
from mpsensor.footprint import (
    FOOTPRINTS,
    DiskFootprint,
    Footprint,
    FootprintKind,
    cone_intervals,
    containment,
    entry_fractions,
    footprint_from,
    register_footprint,
)

RNG = np.random.default_rng(20261223)


def _entry_fraction(d0, d1, r):
    """The engine's entry fraction before the seam (written out: the reference)."""
    e = d1 - d0
    a = np.sum(e * e, axis=-1)
    b = np.sum(d0 * e, axis=-1)
    c = np.sum(d0 * d0, axis=-1) - r * r
    disc = b * b - a * c
    with np.errstate(invalid="ignore", divide="ignore"):
        s = (-b - np.sqrt(np.maximum(disc, 0.0))) / a
    ok = (c > 0) & (a > 0) & (disc >= 0) & (s >= 0) & (s <= 1)
    return np.where(ok, s, np.nan)


def _inside_interval(d0, d1, r):
    """The engine's capture interval before the seam (written out: the reference)."""
    e = d1 - d0
    a = float(e @ e)
    b = float(d0 @ e)
    c = float(d0 @ d0) - r * r
    if a <= 0:
        return (0.0, 1.0) if c < 0 else None
    disc = b * b - a * c
    if disc <= 0:
        return None
    sq = math.sqrt(disc)
    lo, hi = (-b - sq) / a, (-b + sq) / a
    lo, hi = max(lo, 0.0), min(hi, 1.0)
    return (lo, hi) if lo < hi else None


# -- record ---------------------------------------------------------------------


@pytest.mark.parametrize("bad", [-1, 0, math.nan, math.inf, "1"])
def test_radius_is_validated(bad):
    with pytest.raises(InvalidArgumentError, match="radius: must be"):
        DiskFootprint(bad)


def test_radius_message_grammar():
    with pytest.raises(InvalidArgumentError, match=r"^radius: must be > 0, got -1$"):
        DiskFootprint(-1)


def test_record_is_frozen_and_hashable():
    fp = DiskFootprint(2)
    assert fp.radius == 2.0 and isinstance(fp.radius, float)
    assert fp.max_reach == 2.0 and fp.area == pytest.approx(4 * math.pi)
    assert fp == DiskFootprint(2.0) and hash(fp) == hash(DiskFootprint(2.0))
    with pytest.raises(AttributeError):
        fp.radius = 3.0
    assert isinstance(fp, Footprint) and fp.kind == FootprintKind.DISK == "disk"


# -- contains -------------------------------------------------------------------


def test_contains_on_and_off_the_circle():
    fp = DiskFootprint(1.5)
    c = np.array([2.0, -1.0])
    ang = RNG.uniform(0, 2 * math.pi, 200)
    ring = c + 1.5 * np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    assert fp.contains(c, ring, rtol=1e-12).all()  # on the circle, within rounding
    assert fp.contains(c, c + 0.999 * (ring - c)).all()
    assert not fp.contains(c, c + 1.001 * (ring - c)).any()
    assert fp.contains(c, c + 1.001 * (ring - c), rtol=2e-3).all()


def test_contains_broadcasts_and_matches_hypot():
    fp = DiskFootprint(1.0)
    centres = RNG.uniform(-2, 2, (5, 1, 2))
    pts = RNG.uniform(-2, 2, (1, 7, 2))
    got = fp.contains(centres, pts)
    assert got.shape == (5, 7)
    d = pts - centres
    assert np.array_equal(got, np.sqrt(d[..., 0] ** 2 + d[..., 1] ** 2) <= 1.0)


def test_containment_equals_the_engine_test_bit_for_bit():
    # the engine: np.hypot(d[:, 0], d[:, 1]) <= radii * (1 + 1e-9), d = target - sensor
    radii = RNG.uniform(0.5, 2.0, 8)
    sensors = RNG.uniform(0, 5, (8, 2))
    target = RNG.uniform(0, 5, 2)
    d = target[None, :] - sensors
    ref = np.hypot(d[:, 0], d[:, 1]) <= radii * (1 + 1e-9)
    fps = [DiskFootprint(r) for r in radii]
    assert np.array_equal(containment(fps, sensors, target[None, :], rtol=1e-9), ref)
    ring = sensors + radii[:, None] * np.array([0.6, 0.8])  # on every circle
    assert containment(fps, sensors, ring, rtol=1e-12).all()
    assert not containment(fps, sensors, sensors + 1.01 * (ring - sensors)).any()
    for a, fp in enumerate(fps):
        assert fp.contains(sensors[a], target, rtol=1e-9) == ref[a]


def test_contains_rejects_bad_shapes():
    with pytest.raises(InvalidArgumentError, match="points: must be points of shape"):
        DiskFootprint(1.0).contains([0.0, 0.0], [1.0, 2.0, 3.0])
    with pytest.raises(InvalidArgumentError, match="rtol: must be >= 0"):
        DiskFootprint(1.0).contains([0.0, 0.0], [1.0, 2.0], rtol=-1.0)


# -- entry fraction and inside interval --------------------------------------------


def test_entry_fraction_of_a_line_through_the_centre():
    # from (-a, 0) to (b, 0): enters at x = -r, i.e. s = (a - r) / (a + b)
    fp = DiskFootprint(0.5)
    a, b = 3.0, 1.0
    s = fp.entry_fraction([-a, 0.0], [b, 0.0])
    assert float(s) == pytest.approx((a - 0.5) / (a + b), abs=1e-15)
    iv = fp.inside_interval([-a, 0.0], [b, 0.0])
    assert iv == pytest.approx(((a - 0.5) / (a + b), (a + 0.5) / (a + b)), abs=1e-15)


def test_entry_fraction_of_an_offset_chord():
    # the line y = h enters at x = -sqrt(r^2 - h^2)
    r, h = 2.0, 1.2
    fp = DiskFootprint(r)
    s = float(fp.entry_fraction([-5.0, h], [5.0, h]))
    assert -5.0 + 10.0 * s == pytest.approx(-math.sqrt(r * r - h * h), abs=1e-12)


def test_no_entry_from_inside_missing_or_standing():
    fp = DiskFootprint(1.0)
    assert np.isnan(fp.entry_fraction([0.2, 0.0], [5.0, 0.0]))  # starts inside
    assert np.isnan(fp.entry_fraction([-5.0, 1.5], [5.0, 1.5]))  # misses
    assert np.isnan(fp.entry_fraction([-5.0, 0.0], [-3.0, 0.0]))  # stops short
    assert np.isnan(fp.entry_fraction([2.0, 0.0], [2.0, 0.0]))  # does not move
    assert fp.inside_interval([0.1, 0.0], [0.1, 0.0]) == (0.0, 1.0)
    assert fp.inside_interval([2.0, 0.0], [2.0, 0.0]) is None
    assert fp.inside_interval([-5.0, 1.0], [5.0, 1.0]) is None  # tangent: never strictly inside


def test_entry_fraction_equals_the_engine_bit_for_bit():
    d0 = RNG.uniform(-3, 3, (400, 6, 2))
    d1 = RNG.uniform(-3, 3, (400, 6, 2))
    radii = RNG.uniform(0.2, 2.5, 6)
    ref = _entry_fraction(d0, d1, radii)
    assert np.isfinite(ref).sum() > 100  # the sample has entries
    fps = [DiskFootprint(r) for r in radii]
    assert np.array_equal(entry_fractions(fps, d0, d1), ref, equal_nan=True)
    for a, fp in enumerate(fps):
        got = fp.entry_fraction(d0[:, a], d1[:, a])
        assert np.array_equal(got, _entry_fraction(d0[:, a], d1[:, a], radii[a]), equal_nan=True)
        assert np.array_equal(got, ref[:, a], equal_nan=True)


def test_inside_interval_equals_the_engine_bit_for_bit():
    seen = 0
    for _ in range(2000):
        d0, d1 = RNG.uniform(-3, 3, (2, 2))
        if RNG.random() < 0.05:
            d1 = d0.copy()
        r = float(RNG.uniform(0.1, 2.5))
        ref = _inside_interval(d0, d1, r)
        assert DiskFootprint(r).inside_interval(d0, d1) == ref
        seen += ref is not None
    assert seen > 200


def test_inside_interval_endpoints_are_on_the_circle():
    fp = DiskFootprint(1.3)
    d0, d1 = np.array([-4.0, 0.7]), np.array([3.0, -0.2])
    lo, hi = fp.inside_interval(d0, d1)
    for s in (lo, hi):
        assert np.linalg.norm(d0 + s * (d1 - d0)) == pytest.approx(1.3, abs=1e-12)


def test_generic_batch_loops_over_footprints():
    # the base-class batch (mixed classes) gives the per-footprint values
    @dataclass(frozen=True)
    class Other(DiskFootprint):
        """A disk of another class."""

    fps = [DiskFootprint(1.0), Other(2.0)]
    d0 = RNG.uniform(-3, 3, (50, 2, 2))
    d1 = RNG.uniform(-3, 3, (50, 2, 2))
    ref = _entry_fraction(d0, d1, np.array([1.0, 2.0]))
    assert np.array_equal(entry_fractions(fps, d0, d1), ref, equal_nan=True)
    b = RNG.uniform(0, 5, (30, 1, 2))
    p = RNG.uniform(0, 5, (1, 2, 2))
    lo, hi = cone_intervals(fps, b, p)
    lo1, hi1 = cone_intervals([DiskFootprint(1.0), DiskFootprint(2.0)], b, p)
    assert lo.shape == (30, 2) and np.array_equal(lo, lo1) and np.array_equal(hi, hi1)
    inside = containment(fps, p, b)
    assert inside.shape == (30, 2)
    assert np.array_equal(inside, containment([DiskFootprint(1.0), DiskFootprint(2.0)], p, b))


# -- sample ----------------------------------------------------------------------


def test_sample_is_uniform_in_the_disk():
    fp = DiskFootprint(2.0)
    pts = fp.sample([1.0, 1.0], 20000, 7)
    d = np.hypot(*(pts - 1.0).T)
    assert pts.shape == (20000, 2) and (d <= 2.0).all()
    # uniform: P(|z - c| <= rho) = (rho / r)^2, and no preferred direction
    for rho in (0.5, 1.0, 1.5):
        assert np.mean(d <= rho) == pytest.approx((rho / 2.0) ** 2, abs=0.015)
    assert np.mean(pts[:, 0] > 1.0) == pytest.approx(0.5, abs=0.015)


def test_sample_repeats_the_engine_draw():
    # the engine's false alarm: rho = r sqrt(u), phi = 2 pi v, drawn in that order
    rng_a, rng_b = np.random.default_rng(3), np.random.default_rng(3)
    got = DiskFootprint(1.7).sample([4.0, 5.0], 5, rng_a)
    for m in range(5):
        rho = 1.7 * math.sqrt(float(rng_b.random()))
        phi = 2 * math.pi * float(rng_b.random())
        want = np.array([4.0, 5.0]) + rho * np.array([math.cos(phi), math.sin(phi)])
        assert np.array_equal(got[m], want)
    assert DiskFootprint(1.0).sample([0.0, 0.0], 0, 1).shape == (0, 2)


def test_sample_rejects_bad_arguments():
    with pytest.raises(InvalidArgumentError, match="n: "):
        DiskFootprint(1.0).sample([0.0, 0.0], -1, 0)
    with pytest.raises(InvalidArgumentError, match="centre: must be a point"):
        DiskFootprint(1.0).sample([[0.0, 0.0]], 1, 0)
    with pytest.raises(InvalidArgumentError, match="rng: "):
        DiskFootprint(1.0).sample([0.0, 0.0], 1, "seed")


# -- cone ------------------------------------------------------------------------


def test_cone_half_angle_is_asin():
    fp = DiskFootprint(1.0)
    b = np.array([0.0, 0.0])
    for d, ang in ((2.0, 0.3), (5.0, -2.0), (1.0 + 1e-6, 1.0)):
        p = d * np.array([math.cos(ang), math.sin(ang)])
        lo, hi = fp.cone(b, p)
        assert (hi - lo) / 2 == pytest.approx(math.asin(1.0 / d), abs=1e-12)
        assert (hi + lo) / 2 == pytest.approx(ang, abs=1e-12)


def test_cone_is_the_whole_circle_inside():
    fp = DiskFootprint(1.0)
    lo, hi = fp.cone([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]], [[0.0, 0.0]])
    assert lo.tolist() == [-math.pi] * 3 and hi.tolist() == [math.pi] * 3


def test_cone_in_a_rotated_frame():
    # the frame's x-axis along the inward normal (0, 1) of the bottom side
    fp = DiskFootprint(1.0)
    lo, hi = fp.cone([5.0, 0.0], [5.0, 3.0], normals=[0.0, 1.0])
    assert (lo, hi) == pytest.approx((-math.asin(1 / 3), math.asin(1 / 3)), abs=1e-15)
    lo, hi = fp.cone([5.0, 0.0], [8.0, 0.0], normals=[0.0, 1.0])  # to the right: -pi/2
    assert (hi + lo) / 2 == pytest.approx(-math.pi / 2, abs=1e-15)


def test_cone_reproduces_the_coverage_arithmetic():
    # coverage._cone_angles (ray geometry): frame components, asin(min(r / d, 1)),
    # clipped to [-pi/2, pi/2], empty as lo == hi, inside the closed disk whole
    half = math.pi / 2
    nb, n = 60, 5
    points = RNG.uniform(0, 10, (nb, 2))
    ang = RNG.uniform(0, 2 * math.pi, nb)
    normals = np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    centres = RNG.uniform(0, 10, (1, n, 2))
    radii = RNG.uniform(0.5, 4.0, n)
    vx = centres[..., 0] - points[:, None, 0]
    vy = centres[..., 1] - points[:, None, 1]
    nx, ny = normals[:, None, 0], normals[:, None, 1]
    vn, vt = vx * nx + vy * ny, vy * nx - vx * ny
    d = np.sqrt(vn * vn + vt * vt)
    inside = d <= radii * (1.0 + 1e-12)
    phi = np.arctan2(vt, vn)
    alpha = np.arcsin(np.minimum(radii / d, 1.0))
    lo_ref = np.maximum(phi - alpha, -half)
    hi_ref = np.minimum(phi + alpha, half)
    lo_ref = np.minimum(lo_ref, hi_ref)
    lo_ref[inside], hi_ref[inside] = -half, half
    assert inside.any() and (~inside).any()

    fps = [DiskFootprint(r) for r in radii]
    lo, hi = cone_intervals(fps, points[:, None, :], centres, normals[:, None, :])
    lo, hi = np.maximum(lo, -half), np.minimum(hi, half)
    lo = np.minimum(lo, hi)
    assert np.array_equal(lo, lo_ref) and np.array_equal(hi, hi_ref)
    for a, fp in enumerate(fps):  # one footprint at a time: the same bits
        la, ha = fp.cone(points, centres[0, a], normals)
        assert np.array_equal(np.minimum(np.maximum(la, -half), np.minimum(ha, half)), lo[:, a])


def test_cone_matches_coverage_module():
    from mpsensor.coverage.cones import _cone_angles as fn

    points = RNG.uniform(0, 10, (40, 2))
    normals = np.tile([0.0, 1.0], (40, 1))
    centres = RNG.uniform(0, 10, (1, 4, 2))
    radii = RNG.uniform(0.5, 4.0, 4)
    lo_ref, hi_ref = fn(points, normals, centres, radii, 10.0, "ray")
    lo, hi = cone_intervals(
        [DiskFootprint(r) for r in radii], points[:, None], centres, normals[:, None]
    )
    half = math.pi / 2
    lo, hi = np.maximum(lo, -half), np.minimum(hi, half)
    assert np.array_equal(np.minimum(lo, hi), lo_ref) and np.array_equal(hi, hi_ref)


# -- grow and patch ----------------------------------------------------------------


@pytest.mark.parametrize("quad_segs", [2, 8, 64])
def test_grow_is_the_pill(quad_segs):
    r = 0.8
    seg = np.array([[1.0, 2.0], [4.0, 6.0]])  # length 5
    pill = DiskFootprint(r).grow(seg, quad_segs=quad_segs)
    exact = 2 * r * 5.0 + math.pi * r * r
    # inscribed: a polygon of 4 quad_segs sides inscribed in the circle
    n = 4 * quad_segs
    inscribed = 2 * r * 5.0 + 0.5 * n * r * r * math.sin(2 * math.pi / n)
    assert pill.area == pytest.approx(inscribed, rel=1e-9)
    assert pill.area < exact
    xy = np.asarray(pill.exterior.coords)
    # every vertex on the exact boundary: distance r from the segment
    t = np.clip(((xy - seg[0]) @ (seg[1] - seg[0])) / 25.0, 0, 1)
    dist = np.linalg.norm(xy - (seg[0] + t[:, None] * (seg[1] - seg[0])), axis=1)
    assert dist == pytest.approx(np.full(len(xy), r), abs=1e-12)


def test_grow_of_a_point_is_a_disk():
    disk = DiskFootprint(1.0).grow([[3.0, 3.0], [3.0, 3.0]], quad_segs=16)
    assert disk.area == pytest.approx(0.5 * 64 * math.sin(2 * math.pi / 64), rel=1e-12)
    assert disk.centroid.x == pytest.approx(3.0) and disk.centroid.y == pytest.approx(3.0)
    with pytest.raises(InvalidArgumentError, match="quad_segs: "):
        DiskFootprint(1.0).grow([[0.0, 0.0], [1.0, 0.0]], quad_segs=0)


def test_patch_is_a_circle():
    pytest.importorskip("matplotlib")
    from matplotlib.patches import Circle

    p = DiskFootprint(2.5).patch((1.0, 2.0), fc="red", lw=0.5)
    assert isinstance(p, Circle)
    assert p.radius == 2.5 and tuple(p.center) == (1.0, 2.0) and p.get_linewidth() == 0.5


# -- registry --------------------------------------------------------------------


def test_the_disk_is_registered():
    assert FOOTPRINTS[FootprintKind.DISK] is DiskFootprint
    assert footprint_from("disk", radius=1.5) == DiskFootprint(1.5)
    assert footprint_from(FootprintKind.DISK, radius=2) == DiskFootprint(2.0)


def test_a_new_footprint_is_one_class_and_its_registration():
    @dataclass(frozen=True)
    class Square(DiskFootprint):
        """An axis-aligned square of half-side ``radius`` (a toy)."""

        def contains(self, centre, points, *, rtol=0.0):
            d = np.abs(np.asarray(points, float) - np.asarray(centre, float))
            return np.max(d, axis=-1) <= self.radius * (1 + rtol)

    try:
        assert register_footprint("toy-square", Square) is Square
        fp = footprint_from("toy-square", radius=1.0)
        assert type(fp) is Square and fp.kind == "toy-square"
        assert fp.contains([0.0, 0.0], [[0.9, 0.9], [1.1, 0.0]]).tolist() == [True, False]
        assert register_footprint("toy-square", Square) is Square  # idempotent
        with pytest.raises(InvalidArgumentError, match="kind: is already registered"):
            register_footprint("toy-square", DiskFootprint)
    finally:
        FOOTPRINTS.pop("toy-square", None)
    with pytest.raises(InvalidArgumentError, match="kind: must be one of 'disk'"):
        footprint_from("toy-square", radius=1.0)


def test_registry_errors_are_clear():
    msg = r"^kind: must be one of 'disk'.*, got 'sector'$"
    with pytest.raises(InvalidArgumentError, match=msg):
        footprint_from("sector", radius=1.0)
    with pytest.raises(InvalidArgumentError, match="kind: must be one of"):
        footprint_from(3, radius=1.0)
    with pytest.raises(InvalidArgumentError, match="cls: must be a subclass of Footprint"):
        register_footprint("toy", int)
    with pytest.raises(InvalidArgumentError, match="kind: must be a non-empty string"):
        register_footprint("", DiskFootprint)
    with pytest.raises(InvalidArgumentError, match="radius: must be > 0"):
        footprint_from("disk", radius=0.0)
    with pytest.raises(TypeError):
        footprint_from("disk", size=1.0)


def test_batch_of_no_footprints():
    assert entry_fractions([], np.zeros((3, 0, 2)), np.zeros((3, 0, 2))).shape == (3, 0)
    with pytest.raises(InvalidArgumentError, match="footprints: "):
        entry_fractions([1.0], np.zeros((1, 2)), np.zeros((1, 2)))


def test_a_sensor_has_its_footprint():
    from mpsensor.scenario import Sensor

    s = Sensor([1.0, 2.0], 1.25)
    assert s.footprint == DiskFootprint(1.25)
    assert s.footprint.contains(s.position_array, [[2.25, 2.0], [2.3, 2.0]]).tolist() == [
        True,
        False,
    ]


# -- inset -----------------------------------------------------------------------


def test_inset_shrinks_the_disk():
    fp = DiskFootprint(2.0)
    core = fp.inset(0.5)
    assert core == DiskFootprint(1.5)
    assert fp.inset(0.0) == fp
    assert fp.inset(2.0) is None and fp.inset(3.0) is None and fp.inset(math.inf) is None
    # a point inside the core is inside the disk by more than the distance
    c = np.array([1.0, 1.0])
    pts = c + RNG.uniform(-2.0, 2.0, (500, 2))
    d = np.hypot(*(pts - c).T)
    assert np.array_equal(core.contains(c, pts), d <= 2.0 - 0.5)
    assert (core.contains(c, pts) <= fp.contains(c, pts)).all()


def test_inset_keeps_the_class():
    @dataclass(frozen=True)
    class Other(DiskFootprint):
        """A disk of another class."""

    assert type(Other(1.0).inset(0.25)) is Other


@pytest.mark.parametrize("bad", [-0.1, math.nan, "1", True, None])
def test_inset_distance_is_validated(bad):
    with pytest.raises(InvalidArgumentError, match=r"^distance: must be a real number >= 0, got"):
        DiskFootprint(1.0).inset(bad)


# -- the sensor's footprint --------------------------------------------------------


def test_a_sensor_can_carry_another_footprint():
    from mpsensor.errors import ScenarioError
    from mpsensor.scenario import Sensor

    @dataclass(frozen=True)
    class Other(DiskFootprint):
        """A disk of another class."""

    s = Sensor([1.0, 2.0], 1.25, sensing=Other(1.25))
    assert type(s.footprint) is Other and s.footprint.radius == 1.25
    assert Sensor([1.0, 2.0], 1.25).sensing is None
    with pytest.raises(ScenarioError, match="sensing"):
        Sensor([1.0, 2.0], 1.25, sensing=2.0)
    with pytest.raises(ScenarioError, match="sensing.*radius 1.25"):
        Sensor([1.0, 2.0], 1.25, sensing=DiskFootprint(2.0))
