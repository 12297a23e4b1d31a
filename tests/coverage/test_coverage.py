"""Tests of mpsensor.coverage against independent references.

References used (none comes from the code under test):
- Crofton's formula: under the isotropic line measure a line meeting the
  square S meets a disk inside S with probability 2 pi r / (4 L).
- For one disk strictly inside S (paper model, ray geometry) the cone at an
  entry point b has opening 2 asin(r / |p - b|); the tests integrate that
  closed form with scipy (limit) or sum it over intercepts they build
  themselves with the corner rule of DESIGN.md (discretized value).
- Monte Carlo over sampled tracks, tested directly against the disks
  (point-to-ray / point-to-segment distance), within 4 standard errors.
- Total coverage, monotonicity, symmetry and [0, 1] invariants.
"""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest
from conftest import ROOT
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import integrate

import mpsensor.coverage as cov
from mpsensor.bounds import boundary_configuration
from mpsensor.coverage import (
    LIMIT,
    CoverageSettings,
    boundary_intercepts,
    coverage_gain,
    coverage_profile,
    coverage_report,
    track_coverage,
    track_coverage_montecarlo,
)
from mpsensor.errors import InvalidArgumentError

L = 10.0


def cs(step, model="paper", geometry="ray"):
    """The settings record (a step in metres or LIMIT)."""
    return CoverageSettings(step, model, geometry)


def _corner_rule_points(side, n):
    """Intercepts of DESIGN.md sec. 2, built independently of the module."""
    db = side / n
    pts = []
    pts += [(0.0, i * db) for i in range(1, n + 1)]
    pts += [(i * db, 0.0) for i in range(0, n)]
    pts += [(side, side - i * db) for i in range(1, n + 1)]
    pts += [(side - i * db, side) for i in range(0, n)]
    return np.array(pts)


# ---------------------------------------------------------------- references


@pytest.mark.parametrize(
    "centre, radius",
    [((5.0, 5.0), 1.0), ((2.0, 7.5), 1.5), ((8.0, 3.0), 0.4), ((5.0, 5.0), 4.9)],
)
def test_crofton_isotropic_single_disk(centre, radius):
    value = track_coverage([centre], radius, L, 1, coverage=cs(LIMIT, "isotropic"))
    assert value == pytest.approx(2 * math.pi * radius / (4 * L), abs=1e-9)


@pytest.mark.parametrize("geometry", ["ray", "chord"])
def test_crofton_discretized_converges(geometry):
    exact = 2 * math.pi * 1.3 / (4 * L)
    errs = [
        abs(track_coverage([[4.0, 6.0]], 1.3, L, 1, coverage=cs(db, "isotropic", geometry)) - exact)
        for db in (1.0, 0.1, 0.01)
    ]
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 1e-5


def _single_disk_paper_limit(p, r, side):
    def side_integral(f):
        return integrate.quad(f, 0, side, epsabs=1e-12, limit=200)[0]

    px, py = p
    total = 0.0
    total += side_integral(lambda s: 2 * math.asin(r / math.hypot(px, py - s)))  # left
    total += side_integral(lambda s: 2 * math.asin(r / math.hypot(px - s, py)))  # bottom
    total += side_integral(lambda s: 2 * math.asin(r / math.hypot(side - px, py - s)))
    total += side_integral(lambda s: 2 * math.asin(r / math.hypot(px - s, side - py)))
    return total / (4 * math.pi * side)


@pytest.mark.parametrize("centre, radius", [((5.0, 5.0), 1.0), ((3.0, 6.5), 2.0)])
def test_paper_model_single_disk_limit_matches_closed_form_integral(centre, radius):
    ref = _single_disk_paper_limit(centre, radius, L)
    assert track_coverage([centre], radius, L, 1, coverage=cs(LIMIT)) == pytest.approx(
        ref, abs=1e-9
    )


@pytest.mark.parametrize("n", [4, 10, 37])
def test_paper_model_single_disk_discretized_matches_corner_rule_sum(n):
    p, r = np.array([3.0, 6.5]), 2.0
    pts = _corner_rule_points(L, n)
    ref = sum(2 * math.asin(r / np.linalg.norm(p - b)) for b in pts) / (4 * math.pi * L) * (L / n)
    assert track_coverage([p], r, L, 1, coverage=cs(L / n)) == pytest.approx(ref, abs=1e-14)


def test_boundary_intercepts_corner_rule():
    ib = boundary_intercepts(L, 2.5)
    np.testing.assert_array_equal(ib.points, _corner_rule_points(L, 4))
    corners = [(0, 0), (L, 0), (L, L), (0, L)]
    for c in corners:  # every corner exactly once
        assert np.sum(np.all(ib.points == c, axis=1)) == 1
    assert ib.weight == pytest.approx(1 / len(ib.points))


# ---------------------------------------------------------------- invariants


@pytest.mark.parametrize("k", [1, 2, 3])
@pytest.mark.parametrize("model", ["paper", "isotropic"])
@pytest.mark.parametrize("geometry", ["ray", "chord"])
def test_total_coverage_is_exactly_one(k, model, geometry):
    # k copies of a disk that contains S: every track is seen k times.
    positions = np.full((k, 2), L / 2)
    for step in (L / 7, L / 40, None):
        value = track_coverage(positions, L, L, k, coverage=cs(step, model, geometry))
        if step is None:
            assert value == pytest.approx(1.0, abs=1e-12)
        else:
            assert value == 1.0


@pytest.mark.parametrize("side, radius", [(10.0, 1.0), (10.0, 3.0), (12.0, 1.7), (100.0, 5.0)])
def test_provable_boundary_layout_gives_total_two_coverage(side, radius):
    positions = boundary_configuration(side, radius, layout="sides")
    value = track_coverage(positions, radius, side, 2, coverage=cs(side / 200))
    assert value == pytest.approx(1.0, abs=1e-12)
    # independent check: no sampled track is seen fewer than twice
    est = track_coverage_montecarlo(
        positions, radius, side, 2, n_tracks=100_000, rng=3, coverage=cs(LIMIT)
    )
    assert est.estimate == 1.0


def test_k_larger_than_n_is_zero():
    assert track_coverage([[5, 5], [6, 6]], 3.0, L, 3, coverage=cs(0.5)) == 0.0


positions_st = st.lists(st.tuples(st.floats(0, L), st.floats(0, L)), min_size=1, max_size=5).map(
    np.array
)


@settings(max_examples=60, deadline=None)
@given(
    positions=positions_st,
    radii=st.lists(st.floats(0.2, 6.0), min_size=5, max_size=5),
    k=st.integers(1, 3),
    n=st.sampled_from([4, 5, 8]),
    model=st.sampled_from(["paper", "isotropic"]),
    geometry=st.sampled_from(["ray", "chord"]),
)
def test_sweep_equals_cone_union_equals_inclusion_exclusion(
    positions, radii, k, n, model, geometry
):
    radii = np.array(radii[: len(positions)])
    vals = [
        track_coverage(positions, radii, L, k, coverage=cs(L / n, model, geometry), method=m)
        for m in ("sweep", "cone_union", "inclusion_exclusion")
    ]
    assert vals[1] == pytest.approx(vals[0], abs=1e-12)
    assert vals[2] == pytest.approx(vals[0], abs=1e-12)
    assert 0.0 <= vals[0] <= 1.0


@settings(max_examples=40, deadline=None)
@given(
    positions=positions_st,
    extra=st.tuples(st.floats(0, L), st.floats(0, L)),
    r_extra=st.floats(0.1, 4.0),
    k=st.integers(1, 4),
    model=st.sampled_from(["paper", "isotropic"]),
    geometry=st.sampled_from(["ray", "chord"]),
)
def test_monotone_when_a_sensor_is_added(positions, extra, r_extra, k, model, geometry):
    radii = np.linspace(0.5, 2.5, len(positions))
    kw = dict(coverage=cs(0.5, model, geometry))
    before = track_coverage(positions, radii, L, k, **kw)
    after = track_coverage(np.vstack([positions, extra]), np.append(radii, r_extra), L, k, **kw)
    assert after >= before - 1e-15
    assert 0.0 <= before and after <= 1.0


@settings(max_examples=40, deadline=None)
@given(
    positions=positions_st,
    k=st.integers(1, 3),
    model=st.sampled_from(["paper", "isotropic"]),
)
def test_chord_never_exceeds_ray(positions, k, model):
    radii = np.full(len(positions), 2.0)
    prof_ray = coverage_profile(positions, radii, L, k, coverage=cs(0.5, model))
    prof_chord = coverage_profile(positions, radii, L, k, coverage=cs(0.5, model, "chord"))
    assert np.all(prof_chord.fraction <= prof_ray.fraction + 1e-12)


def test_chord_equals_ray_for_disks_inside_the_square():
    positions = np.array([[2.0, 2.0], [5.0, 6.0], [7.5, 3.0], [3.0, 8.0]])
    radii = np.array([1.0, 1.5, 0.8, 1.2])
    for k in (1, 2, 3):
        a = track_coverage(positions, radii, L, k, coverage=cs(0.25))
        b = track_coverage(positions, radii, L, k, coverage=cs(0.25, "paper", "chord"))
        assert a == pytest.approx(b, abs=1e-12)


def _dyadic_config(rng, n):
    return np.round(rng.uniform(0, L, (n, 2)) * 8) / 8, np.round(rng.uniform(0.5, 3, n) * 8) / 8


@pytest.mark.parametrize("model", ["paper", "isotropic"])
@pytest.mark.parametrize("geometry", ["ray", "chord"])
def test_exact_invariance_under_180_degree_rotation(model, geometry):
    rng = np.random.default_rng(11)
    pos, radii = _dyadic_config(rng, 6)
    rotated = L - pos  # exact for dyadic coordinates
    for k in (1, 2, 3):
        kw = dict(coverage=cs(0.5, model, geometry))
        a = track_coverage(pos, radii, L, k, **kw)
        b = track_coverage(rotated, radii, L, k, **kw)
        assert a == pytest.approx(b, abs=1e-14)


@pytest.mark.parametrize(
    "transform",
    [
        lambda p: np.column_stack([L - p[:, 1], p[:, 0]]),  # rotate 90 degrees
        lambda p: np.column_stack([L - p[:, 0], p[:, 1]]),  # mirror x
        lambda p: p[:, ::-1],  # mirror in the diagonal
    ],
)
def test_invariance_under_square_symmetries(transform):
    rng = np.random.default_rng(5)
    pos, radii = _dyadic_config(rng, 5)
    for k in (1, 2):
        lim_a = track_coverage(pos, radii, L, k, coverage=cs(LIMIT))
        lim_b = track_coverage(transform(pos), radii, L, k, coverage=cs(LIMIT))
        assert lim_a == pytest.approx(lim_b, abs=1e-8)
        # discretized: the corner rule breaks these symmetries by O(db)
        d_a = track_coverage(pos, radii, L, k, coverage=cs(0.05))
        d_b = track_coverage(transform(pos), radii, L, k, coverage=cs(0.05))
        assert abs(d_a - d_b) < 0.05 / L


def test_discretization_converges_to_the_limit():
    rng = np.random.default_rng(2)
    pos = rng.uniform(0, L, (6, 2))
    radii = rng.uniform(0.8, 2.5, 6)
    for k in (1, 2, 3):
        lim = track_coverage(pos, radii, L, k, coverage=cs(LIMIT))
        errs = [
            abs(track_coverage(pos, radii, L, k, coverage=cs(db)) - lim)
            for db in (1.0, 0.1, 0.01, 0.001)
        ]
        assert errs[-1] < 2e-4
        assert errs[-1] < errs[0]
        assert max(errs[2:]) <= 0.02 * 0.01 / L * 100  # O(db) once resolved


# ---------------------------------------------------------------- Monte Carlo


@pytest.mark.parametrize("model", ["paper", "isotropic"])
@pytest.mark.parametrize("geometry", ["ray", "chord"])
def test_sweep_agrees_with_monte_carlo(model, geometry):
    rng = np.random.default_rng(8)
    pos = rng.uniform(0, L, (7, 2))
    radii = rng.uniform(0.7, 2.5, 7)  # heterogeneous, some sticking out of S
    for k, seed in ((1, 1), (2, 2), (3, 3)):
        step, limit = cs(0.5, model, geometry), cs(LIMIT, model, geometry)
        disc = track_coverage(pos, radii, L, k, coverage=step)
        mc = track_coverage_montecarlo(pos, radii, L, k, n_tracks=200_000, rng=seed, coverage=step)
        assert abs(disc - mc.estimate) < 4 * mc.stderr
        lim = track_coverage(pos, radii, L, k, coverage=limit)
        mc = track_coverage_montecarlo(
            pos, radii, L, k, n_tracks=200_000, rng=seed + 10, coverage=limit
        )
        assert abs(lim - mc.estimate) < 4 * mc.stderr


def test_monte_carlo_is_deterministic_for_a_seed():
    pos = [[3.0, 3.0], [6.0, 7.0]]
    a = track_coverage_montecarlo(pos, 2.0, L, 1, n_tracks=5000, rng=42)
    b = track_coverage_montecarlo(pos, 2.0, L, 1, n_tracks=5000, rng=np.random.default_rng(42))
    assert a == b
    assert 0 < a.stderr < 0.01


# ---------------------------------------------------------------- gains


@pytest.mark.parametrize("k", [1, 2, 3])
@pytest.mark.parametrize("model", ["paper", "isotropic"])
@pytest.mark.parametrize("geometry", ["ray", "chord"])
def test_coverage_gain_equals_difference_of_full_evaluations(k, model, geometry):
    rng = np.random.default_rng(100 + k)
    pos = rng.uniform(0, L, (6, 2))
    radii = rng.uniform(0.8, 2.5, 6)
    cands = np.vstack([rng.uniform(-1, L + 1, (25, 2)), pos[2], pos[0]])
    kw = dict(coverage=cs(0.5, model, geometry))
    gains = coverage_gain(pos, radii, L, k, 2, cands, **kw)
    base = track_coverage(pos, radii, L, k, **kw)
    for c, g in zip(cands, gains, strict=True):
        moved = pos.copy()
        moved[2] = c
        assert g == pytest.approx(track_coverage(moved, radii, L, k, **kw) - base, abs=1e-12)
    assert gains[-2] == pytest.approx(0.0, abs=1e-15)  # staying put


def test_coverage_gain_single_sensor():
    cands = np.array([[5.0, 5.0], [1.0, 1.0]])
    g = coverage_gain([[2.0, 3.0]], 1.0, L, 1, 0, cands, coverage=cs(0.5))
    for c, gi in zip(cands, g, strict=True):
        ref = track_coverage([c], 1.0, L, 1, coverage=cs(0.5))
        ref -= track_coverage([[2.0, 3.0]], 1.0, L, 1, coverage=cs(0.5))
        assert gi == pytest.approx(ref, abs=1e-12)


def test_coverage_gain_many_candidates_matches_in_blocks():
    # more candidates than one block, and more intercepts than one row block
    rng = np.random.default_rng(7)
    pos = rng.uniform(0, 100, (20, 2))
    cands = rng.uniform(0, 100, (3000, 2))
    g = coverage_gain(pos, 5.0, 100.0, 3, 4, cands, coverage=cs(2.0))
    for j in rng.choice(len(cands), 8, replace=False):
        moved = pos.copy()
        moved[4] = cands[j]
        ref = track_coverage(moved, 5.0, 100.0, 3, coverage=cs(2.0))
        ref -= track_coverage(pos, 5.0, 100.0, 3, coverage=cs(2.0))
        assert g[j] == pytest.approx(ref, abs=1e-12)


def test_exactly_covered_overlap_equals_the_cumulative_measure():
    # |E ∩ [lo, hi]| by the intervals of E (few candidates) and by F(hi) - F(lo)
    # (binary search, and the grid of many candidates): one value to rounding,
    # on random cones with shared endpoints, empty cones and full cones
    from mpsensor.coverage.gains import _ExactlyCovered

    rng = np.random.default_rng(11)
    a = math.pi / 2
    for j in range(4):
        lo = rng.uniform(-a, a, (50, 7))
        hi = np.minimum(lo + rng.uniform(0, 1.5, lo.shape), a)
        hi[:, 0] = lo[:, 0]  # an empty cone
        lo[:, 1], hi[:, 1] = -a, a  # a full one
        lo[:, 2] = hi[:, 3]  # touching cones
        q_lo = rng.uniform(-a, a, (50, 40))
        q_hi = np.minimum(q_lo + rng.uniform(0, 2.0, q_lo.shape), a)
        q_hi[:, :3] = q_lo[:, :3]  # empty queries
        q_lo[:, 3], q_hi[:, 3] = -a, a
        search = _ExactlyCovered(lo, hi, j, a, cells=0)
        grid = _ExactlyCovered(lo, hi, j, a, cells=64)
        ref = search.between(q_lo, q_hi)
        assert search.overlap(q_lo, q_hi) == pytest.approx(ref, abs=1e-12)
        assert grid.between(q_lo, q_hi) == pytest.approx(ref, abs=1e-12)
        # the full query measures all of E_j; an empty one nothing
        assert np.all(search.overlap(q_lo, q_hi)[:, :3] == 0.0)
        assert search.overlap(q_lo, q_hi)[:, 3] == pytest.approx(search.cum[:, -1], abs=1e-12)


def test_cone_frame_in_place_is_the_plain_formula_bit_for_bit():
    # _to_frame reuses its buffers: the same operations as the plain formula
    from mpsensor.coverage.cones import _to_frame

    rng = np.random.default_rng(3)
    points = rng.uniform(0, L, (30, 2))
    normals = rng.normal(size=(30, 2))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    for centres in (rng.uniform(0, L, (1, 9, 2)), rng.uniform(0, L, (30, 9, 2))):
        vx = centres[..., 0] - points[:, None, 0]
        vy = centres[..., 1] - points[:, None, 1]
        nx, ny = normals[:, None, 0], normals[:, None, 1]
        vn, vt = _to_frame(points, normals, centres)
        assert np.array_equal(vn, vx * nx + vy * ny)
        assert np.array_equal(vt, vy * nx - vx * ny)


# ---------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(positions=[[1, 2]], radii=-1.0), "radii[0]: must be > 0"),
        (dict(positions=[[1, float("nan")]], radii=1.0), "positions[0]: must be finite"),
        (dict(positions=[[1, 2]], radii=1.0, k=0), "k: must be >= 1"),
        (dict(positions=[[1, 2]], radii=1.0, k=1.5), "k: must be an integer"),
        (dict(positions=[[1, 2]], radii=1.0, side=-3.0), "side: must be > 0"),
        (dict(positions=[[1, 2]], coverage=dict(boundary_step=0.3)), "boundary_step: must divide"),
        (dict(positions=[[1, 2]], coverage=dict(model="uniform")), "model: must be one of"),
        (dict(positions=[[1, 2]], coverage=dict(geometry="line")), "geometry: must be one of"),
        (dict(positions=[[1, 2]], radii=[1.0, 2.0]), "positions: must have 2 rows"),
        (dict(radii=[[1.0, 2.0]]), "radii: must be a number or a non-empty 1-d array"),
        (dict(positions=[1, 2, 3]), "positions: must have shape"),
        (dict(positions=[[1, 2]], radii=float("inf")), "radii[0]: must be finite"),
    ],
)
def test_bad_input_raises_clear_errors(kwargs, message):
    args = dict(positions=[[1, 2]], radii=1.0, side=L, k=1, coverage=dict(boundary_step=0.5))
    args.update(kwargs)
    with pytest.raises(ValueError) as err:
        args["coverage"] = CoverageSettings(**args["coverage"])
        track_coverage(
            args.pop("positions"),
            args.pop("radii"),
            args.pop("side"),
            args.pop("k"),
            **args,
        )
    assert message in str(err.value)


def test_inclusion_exclusion_refuses_large_problems():
    pos = np.random.default_rng(0).uniform(0, L, (8, 2))
    with pytest.raises(ValueError, match="inclusion_exclusion"):
        track_coverage(pos, 1.0, L, 3, coverage=cs(1.0), method="inclusion_exclusion")


def test_gain_bad_sensor_index():
    with pytest.raises(ValueError, match="sensor: must be < the number of sensors"):
        coverage_gain([[1, 1]], 1.0, L, 1, 3, [[2, 2]], coverage=cs(1.0))


def test_module_docstring_examples_run():
    failures, _ = doctest.testmod(cov)
    assert failures == 0


def test_coverage_cones_match_closed_form_and_conventions():
    # Entry point on the left side, inward normal +x.
    b, n = np.array([[0.0, 5.0]]), np.array([[1.0, 0.0]])
    lo, hi = cov.coverage_cones(b, n, [[4.0, 8.0], [1.0, 5.5], [2.0, 9.9]], [2.0, 1.2, 5.0], side=L)
    phi, alpha = math.atan2(3.0, 4.0), math.asin(2.0 / 5.0)
    assert (lo[0, 0], hi[0, 0]) == pytest.approx((phi - alpha, phi + alpha), abs=1e-15)
    assert (lo[0, 1], hi[0, 1]) == (-math.pi / 2, math.pi / 2)  # b inside the disk (A2)
    assert hi[0, 2] == math.pi / 2  # wider than the half-plane: clipped (A3)
    # opening angles wider than pi/2 are right (A1: asin of a cross product is not)
    lo, hi = cov.coverage_cones(b, n, [[1.2, 5.0]], [1.1], side=L)
    assert hi[0, 0] - lo[0, 0] == pytest.approx(2 * math.asin(1.1 / 1.2))
    assert hi[0, 0] - lo[0, 0] > math.pi / 2


def test_coverage_cones_rejects_non_unit_normals():
    ib = boundary_intercepts(L, 2.5)
    with pytest.raises(ValueError, match=r"normals\[0\]: must be a unit vector"):
        cov.coverage_cones(ib.points, 2 * ib.normals, [[5.0, 5.0]], 1.0, side=L)


# ---------------------------------------------------------------- settings as a record


SCATTER = np.array([[1.0, 2.0], [4.5, 6.0], [8.0, 3.5], [6.0, 9.5], [3.0, 4.0]])
SCATTER_RADII = np.array([1.5, 1.0, 2.0, 0.7, 1.2])


@pytest.mark.parametrize("model", ["paper", "isotropic"])
@pytest.mark.parametrize("geometry", ["ray", "chord"])
def test_the_verbs_equal_the_problem_methods_exactly(model, geometry):
    rec = CoverageSettings(boundary_step=0.5, model=model, geometry=geometry)
    problem = cov.CoverageProblem(L, SCATTER_RADII, 2, rec)
    args = (SCATTER, SCATTER_RADII, L, 2)
    assert track_coverage(*args, coverage=rec) == problem.value(SCATTER)
    prof = coverage_profile(*args, coverage=rec)
    np.testing.assert_array_equal(prof.fraction, problem.profile(SCATTER).fraction)
    assert prof.model == model and prof.geometry == geometry
    cands = np.array([[5.0, 5.0], [0.5, 9.0], [9.5, 0.5]])
    np.testing.assert_array_equal(
        coverage_gain(*args, 1, cands, coverage=rec), problem.gain(SCATTER, 1, cands)
    )
    grad = cov.track_coverage_gradient(*args, coverage=rec)
    np.testing.assert_array_equal(grad.gradient, problem.gradient(SCATTER).gradient)
    a = track_coverage_montecarlo(*args, n_tracks=5000, rng=1, coverage=rec)
    assert a == problem.montecarlo(SCATTER, 5000, 1)


def test_the_coverage_keywords_are_gone():
    for name in ("boundary_step", "model", "geometry"):
        with pytest.raises(TypeError, match=name):
            track_coverage(SCATTER, SCATTER_RADII, L, 2, **{name: 0.5})


def test_coverage_settings_without_a_step_is_side_over_100_not_the_limit():
    args = (SCATTER, SCATTER_RADII, L, 2)
    rec = CoverageSettings()  # boundary_step=None: resolved like a scenario's
    assert rec.boundary_step is None
    assert track_coverage(*args, coverage=rec) == track_coverage(*args, coverage=cs(L / 100))
    limit = track_coverage(*args, coverage=cs(LIMIT))  # the limit has its own name
    assert limit != track_coverage(*args, coverage=rec)
    assert limit == pytest.approx(track_coverage(*args, coverage=rec), abs=5e-3)


@pytest.mark.parametrize(
    "kwargs, argument",
    [
        (dict(coverage={"boundary_step": 0.5}), "coverage"),
        (dict(coverage=cs(0.5), method="exact"), "method"),
    ],
)
def test_coverage_settings_misuse_names_the_argument(kwargs, argument):
    with pytest.raises(InvalidArgumentError) as err:
        track_coverage(SCATTER, SCATTER_RADII, L, 2, **kwargs)
    assert err.value.argument == argument


def test_one_vocabulary_per_concept():
    from mpsensor.scenario import settings

    assert not hasattr(cov, "MODELS") and not hasattr(settings, "GEOMETRIES")
    assert cov.CoverageModel is settings.CoverageModel
    assert cov.METHODS == tuple(m.value for m in cov.CoverageMethod)
    assert cov.METHODS == ("sweep", "cone_union", "inclusion_exclusion")
    prof = coverage_profile(SCATTER, 1.0, L, 1, coverage=cs(1.0, "isotropic"))
    assert prof.model is cov.CoverageModel.ISOTROPIC


def test_coverage_report_of_a_scenario():
    from mpsensor.io import load_scenario, to_jsonable

    sc = load_scenario(ROOT / "problems" / "scenario2.toml")
    rep = coverage_report(sc, 2)
    ref = track_coverage(sc.positions, sc.radii, sc.side, 2, coverage=sc.coverage)
    assert rep.value == ref and rep.k == 2 and rep.boundary_step == sc.boundary_step
    assert rep.n_intercepts == 4 * round(sc.side / sc.boundary_step)
    assert rep.wall_time >= 0 and rep.n_sensors == sc.n_sensors and rep.side == sc.side
    limit = coverage_report(sc, 2, boundary_step=LIMIT, model="isotropic", method="cone_union")
    assert limit.boundary_step is LIMIT and limit.n_intercepts is None
    default = coverage_report(sc, 2, boundary_step=None)  # None: only side / 100
    assert default.boundary_step == sc.side / 100
    assert limit.value == pytest.approx(
        track_coverage(sc.positions, sc.radii, sc.side, 2, coverage=cs(LIMIT, "isotropic")),
        abs=1e-12,
    )
    assert coverage_report(sc).k == sc.k
    data = to_jsonable(limit)
    assert data["model"] == "isotropic" and data["method"] == "cone_union"
    assert data["boundary_step"] == "limit"
    with pytest.raises(InvalidArgumentError) as err:
        coverage_report(sc, sc.n_sensors + 1)
    assert err.value.argument == "k"


@pytest.mark.parametrize(
    "call, argument",
    [
        (lambda: track_coverage([[1, 2]], -1.0, L, 1, coverage=cs(0.5)), "radii[0]"),
        (lambda: track_coverage([[1, 2]], 1.0, L, 1, coverage=cs(0.3)), "boundary_step"),
        (lambda: track_coverage([[1, 2]], 1.0, L, 1, coverage=cs(0.5, "u")), "model"),
        (lambda: coverage_gain([[1, 1]], 1.0, L, 1, 3, [[2, 2]], coverage=cs(1.0)), "sensor"),
        (
            lambda: coverage_gain([[1, 1]], 1.0, L, 1, 0, [[2, 2]], coverage=cs(LIMIT)),
            "boundary_step",
        ),
        (lambda: coverage_profile([[1, 1]], 1.0, L, 1, coverage=cs(LIMIT)), "boundary_step"),
        (lambda: track_coverage_montecarlo([[1, 1]], 1.0, L, 1, n_tracks=0), "n_tracks"),
        (
            lambda: track_coverage(
                np.zeros((8, 2)), 1.0, L, 3, coverage=cs(1.0), method="inclusion_exclusion"
            ),
            "method",
        ),
        (
            lambda: cov.coverage_cones([[0.0, 5.0]], [[2.0, 0.0]], [[5.0, 5.0]], 1.0, side=L),
            "normals[0]",
        ),
    ],
)
def test_bad_arguments_are_invalid_argument_errors_naming_the_argument(call, argument):
    with pytest.raises(InvalidArgumentError) as err:
        call()
    assert err.value.argument == argument
