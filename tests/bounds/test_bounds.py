"""Tests of mpsensor.bounds (Theorem 4.1, App. C, errata B1-B8).

References: hand-evaluated formulas of the paper, an independent numerical
maximisation of (C.5) over the pursuer heading, dimensional analysis, and
track_coverage (an independent module) for the boundary layouts of B2.
"""

from __future__ import annotations

import itertools
import math
import re

import numpy as np
import pytest
from scipy import optimize

from mpsensor import bounds
from mpsensor.bounds import (
    Speeds,
    boundary_configuration,
    capture_time_anywhere,
    check_speeds,
    ell_max,
    n_ell,
    n_min,
    t_ell,
    t_u,
    t_u_terms,
    total_coverage_count,
    worst_case_capture_time,
)
from mpsensor.coverage import LIMIT, CoverageSettings, track_coverage, track_coverage_montecarlo
from mpsensor.errors import InvalidArgumentError

SPEEDS = dict(v_target_min=0.3, v_target_mean=0.4, v_pursuer_mean=0.8, v_pursuer_max=1.0)
SP = Speeds(**SPEEDS)


def test_n_min_hand_values():
    assert n_min(10.0, 1.0, 3) == 21  # floor(20) + 1
    assert n_min(10.0, 3.0, 3) == 7  # floor(6.67) + 1
    assert n_min(10.0, 3.0, 12) == 10  # k - 2 dominates
    assert n_min(0.7, 0.1, 3) == 15  # 2 * 0.7 / 0.1 = 13.999999999999998 in floats


def test_n_min_equals_printed_max_form():
    # (4.1) = (1/2)[f + k - 1 + |f - k + 3|] with f = floor(2L/r)
    for side, radius, k in itertools.product([10, 33, 100], [0.7, 2.0, 9.0], range(2, 60, 7)):
        f = math.floor(2 * side / radius)
        printed = (f + k - 1 + abs(f - k + 3)) / 2
        assert n_min(side, radius, k) == printed


def test_t_u_hand_value_corrected_and_printed():
    side, radius, k, m, n = 10.0, 1.0, 3, 5, 2
    s = SPEEDS
    sp = Speeds(**s)
    vt, vp, vmax = s["v_target_mean"], s["v_pursuer_mean"], s["v_pursuer_max"]
    anywhere = side * (vt + math.sqrt(2 * vmax**2 - vt**2)) / (vmax**2 - vt**2)
    detect = (math.sqrt(2) * side - 2 * radius) / s["v_target_min"]
    obs_leg = (math.sqrt(2) * side - radius) / vp
    corrected = detect + math.ceil(5 / 2) * obs_leg + radius / (vmax - vt) + 2 * anywhere
    printed = detect + (5 // 2 + 1) * obs_leg + radius / (vmax**2 - vt**2) + 2 * anywhere
    assert t_u(side, radius, k, m, n, sp) == pytest.approx(corrected, rel=1e-14)
    assert t_u(side, radius, k, m, n, sp, as_printed=True) == pytest.approx(printed, rel=1e-14)
    terms = t_u_terms(side, radius, k, m, n, sp)
    assert sum(terms[:4]) == pytest.approx(terms.total, rel=1e-15)


def test_b7_integer_round_counts():
    # (k - 2) M = N exactly: one round of extra detections, not two.
    terms = t_u_terms(10.0, 1.0, 4, 3, 6, SP)
    printed = t_u_terms(10.0, 1.0, 4, 3, 6, SP, as_printed=True)
    leg = (math.sqrt(2) * 10.0 - 1.0) / SPEEDS["v_pursuer_mean"]
    assert terms.observe == pytest.approx(leg)
    assert printed.observe == pytest.approx(2 * leg)
    # M = N: one capture round, no later rounds.
    assert t_u_terms(10.0, 1.0, 3, 4, 4, SP).capture_rest == 0.0
    assert t_u_terms(10.0, 1.0, 3, 4, 4, SP, as_printed=True).capture_rest > 0.0
    # k = 2: no extra detections needed.
    assert t_u_terms(10.0, 1.0, 2, 4, 4, SP).observe == 0.0


def test_c6_worst_case_capture_time_by_independent_maximisation():
    radius, vp, vt = 2.0, 1.5, 0.6

    def capture_time(theta_p):  # positive root of (C.5)
        a, b, c = vp**2 - vt**2, 2 * radius * vt * math.cos(theta_p), -(radius**2)
        return (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)

    res = optimize.minimize_scalar(lambda th: -capture_time(th), bounds=(0, 2 * math.pi))
    assert res.x == pytest.approx(math.pi, abs=1e-4)
    assert worst_case_capture_time(radius, vp, vt) == pytest.approx(-res.fun, rel=1e-9)
    assert worst_case_capture_time(radius, vp, vt) == pytest.approx(radius / (vp - vt))


def test_t_u_reduces_to_c6_when_other_terms_vanish():
    # r = L / sqrt2 makes the detection term sqrt2 L - 2 r vanish; k = 2 needs
    # no extra detections; M <= N needs one capture round: T_u = (C.6).
    side = 10.0
    radius = side / math.sqrt(2)
    value = t_u(side, radius, 2, 1, 3, SP)
    vt, vmax = SPEEDS["v_target_mean"], SPEEDS["v_pursuer_max"]
    assert value == pytest.approx(radius / (vmax - vt), rel=1e-12)


def test_capture_time_anywhere_is_root_of_quadratic():
    side, vp, vt = 7.0, 2.0, 1.2
    t = capture_time_anywhere(side, vp, vt)
    assert (vp**2 - vt**2) * t**2 - 2 * side * vt * t - 2 * side**2 == pytest.approx(0, abs=1e-9)
    # a target at sqrt2 L receding at 45 degrees: |delta - p| = V_p t
    delta = np.array([side, side]) + vt * t * np.array([1.0, 0.0])
    assert np.linalg.norm(delta) == pytest.approx(vp * t, rel=1e-12)


@pytest.mark.parametrize("as_printed", [False, True])
def test_dimensional_scaling(as_printed):
    c, s = 37.0, 0.25  # lengths x c, speeds x s: times x c / s
    base = dict(side=10.0, radius=1.3)
    sp = {name: v * s for name, v in SPEEDS.items()}
    for k, m, n in [(3, 2, 5), (4, 7, 3), (2, 1, 1)]:
        t0 = t_u(base["side"], base["radius"], k, m, n, SP, as_printed=as_printed)
        t1 = t_u(c * base["side"], c * base["radius"], k, m, n, Speeds(**sp), as_printed=as_printed)
        if not as_printed:  # the printed third term has wrong units (B3)
            assert t1 == pytest.approx(c / s * t0, rel=1e-12)
        else:
            assert t1 != pytest.approx(c / s * t0, rel=1e-6)
    for ell in (1, 2):
        a = t_ell(10.0, 1.0, ell, SP, as_printed=as_printed)
        b = t_ell(10.0 * c, c, ell, Speeds(**sp), as_printed=as_printed)
        assert b == pytest.approx(c / s * a, rel=1e-12)
    assert n_min(10.0 * c, 1.3 * c, 3) == n_min(10.0, 1.3, 3)


def _grid():
    for side, radius, k, m in itertools.product(
        [10.0, 37.0, 100.0], [0.5, 1.0, 2.5], [2, 3, 4, 5], [1, 3, 10]
    ):
        for vt_min, vt, vp, vmax in [(0.3, 0.4, 0.8, 1.0), (2.0, 3.0, 4.0, 9.0), (1, 1, 1, 1.1)]:
            for ell in range(1, ell_max(side, radius) + 1):
                yield side, radius, k, m, ell, (vt_min, vt, vp, vmax)


def test_t_ell_below_t_u_on_a_grid_corrected():
    count = 0
    for side, radius, k, m, ell, speeds in _grid():
        n = n_ell(side, radius, k, m, ell)
        assert n >= n_min(side, radius, k) - 1  # the l = 1 ring is floor(2L/r)
        assert (
            t_ell(side, radius, ell, Speeds(*speeds), k=k)
            <= t_u(side, radius, k, m, n, Speeds(*speeds)) + 1e-9
        )
        count += 1
    assert count > 500


def test_printed_t_u_violates_t_ell_below_t_u_b6():
    side, radius, k, m, ell = 10.0, 1.0, 3, 1, 1
    speeds = (2.0, 3.0, 4.0, 9.0)  # V_p,max + mean V_tau > 1: printed capture term too small
    n = n_ell(side, radius, k, m, ell, as_printed=True)
    assert t_ell(side, radius, ell, Speeds(*speeds), as_printed=True) > t_u(
        side, radius, k, m, n, Speeds(*speeds), as_printed=True
    )
    violations = sum(
        t_ell(s, r, e, Speeds(*sp), as_printed=True)
        > t_u(s, r, kk, mm, n_ell(s, r, kk, mm, e, as_printed=True), Speeds(*sp), as_printed=True)
        for s, r, kk, mm, e, sp in _grid()
    )
    assert violations > 0


def test_t_ell_equals_t_u_for_ell_1_and_k_3():
    # "T_l = T_u when l = 1 and k = 3" (with M < N so no later capture rounds)
    side, radius, m = 10.0, 1.0, 2
    n = n_ell(side, radius, 3, m, 1)
    assert t_ell(side, radius, 1, SP) == pytest.approx(t_u(side, radius, 3, m, n, SP), rel=1e-14)


def test_t_ell_printed_abs_form_is_the_max_b5():
    for side, radius, k, _m, ell, speeds in _grid():
        if k == 2:
            continue
        assert t_ell(side, radius, ell, Speeds(*speeds), as_printed=True) == pytest.approx(
            t_ell(side, radius, ell, Speeds(*speeds)), rel=1e-12
        )


def test_n_ell_hand_values_and_printed_form():
    # L = 100, r = 5: floor(2L/r) = 40; N_l = 40 l - 4 l (l - 1)
    assert [n_ell(100.0, 5.0, 3, 1, e) for e in range(1, 6)] == [40, 72, 96, 112, 120]
    assert n_ell(100.0, 5.0, 3, 100, 1) == 100  # (k - 2) M dominates
    assert n_ell(100.0, 5.0, 2, 100, 1) == 100  # corrected keeps M (C.8)
    assert n_ell(100.0, 5.0, 2, 100, 1, as_printed=True) == 40  # (4.4) drops it
    assert n_ell(100.0, 5.0, 4, 30, 2, as_printed=True) == n_ell(100.0, 5.0, 4, 30, 2)


def test_ell_range_is_enforced():
    assert ell_max(100.0, 5.0) == 5
    with pytest.raises(ValueError, match="ell: must be in 1..floor"):
        n_ell(100.0, 5.0, 3, 1, 6)
    with pytest.raises(ValueError, match="none: radius > side / 4"):
        t_ell(10.0, 3.0, 1, SP)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(v_pursuer_max=0.4, v_pursuer_mean=0.3), "v_pursuer_max: must be > v_target_mean"),
        (dict(v_target_min=0.5), "v_target_mean: must be >= v_target_min"),
        (dict(v_pursuer_mean=1.5), "v_pursuer_mean: must be <= v_pursuer_max"),
        (dict(v_target_min=0.0), "v_target_min: must be > 0"),
        (dict(v_target_min=float("nan")), "v_target_min: must be finite"),
    ],
)
def test_t_u_rejects_bad_speeds(kwargs, message):
    speeds = dict(SPEEDS, **kwargs)
    with pytest.raises(ValueError, match=message):
        t_u(10.0, 1.0, 3, 1, 21, Speeds(**speeds))


def test_t_u_rejects_bad_counts():
    with pytest.raises(ValueError, match="k: must be >= 2"):
        t_u(10.0, 1.0, 1, 1, 21, SP)
    with pytest.raises(ValueError, match="n_sensors: must be >= 1"):
        t_u(10.0, 1.0, 3, 1, 0, SP)
    with pytest.raises(ValueError, match="radius: must be > 0"):
        n_min(10.0, -1.0, 3)


# ------------------------------------------------------------------ B2


@pytest.mark.parametrize(
    "side, radius",
    [(10.0, 1.0), (10.0, 1.25), (10.0, 2.5), (10.0, 3.0), (12.0, 1.7), (100.0, 5.0), (9.0, 2.0)],
)
def test_b2_true_p_s2_of_the_boundary_layouts(side, radius, capsys):
    """Report the true P_S^2 of App. C's boundary layouts (erratum B2)."""
    step = side / 400
    floor_n = math.floor(2 * side / radius + 1e-9)
    paper = track_coverage(
        boundary_configuration(side, radius), radius, side, 2, coverage=CoverageSettings(step)
    )
    paper1 = track_coverage(
        boundary_configuration(side, radius, floor_n + 1),
        radius,
        side,
        2,
        coverage=CoverageSettings(step),
    )
    sides = boundary_configuration(side, radius, layout="sides")
    provable = track_coverage(sides, radius, side, 2, coverage=CoverageSettings(step))
    with capsys.disabled():
        print(
            f"\n  B2 L={side:g} r={radius:g}: floor(2L/r)={floor_n} on the perimeter: "
            f"P_S^2={paper:.6f}; +1: {paper1:.6f}; 'sides' layout ({len(sides)} sensors): "
            f"{provable:.6f}"
        )
    assert len(sides) == total_coverage_count(side, radius)
    assert provable == pytest.approx(1.0, abs=1e-12)
    integral = abs(side / (2 * radius) - round(side / (2 * radius))) < 1e-9
    if integral:  # tangent chain: the paper's claim holds
        assert total_coverage_count(side, radius) == floor_n
        assert paper == pytest.approx(1.0, abs=1e-12)
    else:  # gaps or corner cuts: detected fewer than twice
        assert paper < 1.0 - 1e-3
        assert total_coverage_count(side, radius) > floor_n


def test_b2_floor_plus_one_on_the_perimeter_is_not_total_coverage():
    # Independent check by Monte Carlo: some tracks are seen at most once.
    side, radius = 10.0, 1.0
    pos = boundary_configuration(side, radius, n_min(side, radius, 3))
    est = track_coverage_montecarlo(pos, radius, side, 2, n_tracks=50_000, rng=1)
    assert est.estimate < 0.99


def test_boundary_configuration_geometry():
    pos = boundary_configuration(10.0, 1.0, layout="sides")
    on_boundary = np.isclose(pos, 0).any(axis=1) | np.isclose(pos, 10).any(axis=1)
    assert on_boundary.all()
    for corner in [(0, 0), (10, 0), (10, 10), (0, 10)]:
        dists = np.linalg.norm(pos - corner, axis=1)
        assert np.sum(np.isclose(dists, 1.0)) == 2  # every corner on two disks
    paper = boundary_configuration(10.0, 1.0)
    gaps = np.linalg.norm(np.diff(np.vstack([paper, paper[:1]]), axis=0), axis=1)
    assert len(paper) == 20
    assert np.allclose(gaps[gaps > 1.9], 2.0)  # tangent chain along each side
    with pytest.raises(ValueError, match="layout 'sides' has total_coverage_count = 20"):
        boundary_configuration(10.0, 1.0, 21, layout="sides")


# ------------------------------------------------------ App. C's integer exception


def test_n_min_integer_exception_hand_values():
    # 2L/r = 8 (an integer): N_min = 9 by (4.1), 8 with App. C's exception
    assert n_min(10.0, 2.5, 3) == 9 and n_min(10.0, 2.5, 3, integer_exception=True) == 8
    # 2L/r = 6.67: no exception
    assert n_min(10.0, 3.0, 3) == n_min(10.0, 3.0, 3, integer_exception=True) == 7
    # the k - 2 branch is the proof's second case: the exception does not apply
    assert n_min(10.0, 5.0, 8) == n_min(10.0, 5.0, 8, integer_exception=True) == 6
    assert n_min(10.0, 2.5, 12, integer_exception=True) == 10  # k - 2 = 10 > 8
    assert n_min(10.0, 2.5, 11, integer_exception=True) == 9  # max(8, 9)
    # 2 * 0.7 / 0.1 = 13.999999999999998 in floats is the integer 14
    assert n_min(0.7, 0.1, 3) == 15 and n_min(0.7, 0.1, 3, integer_exception=True) == 14
    assert n_min(5.0, 10.0, 2, integer_exception=True) == 1  # 2L/r = 1: max{1, 0, 1}


def test_n_min_integer_exception_against_exact_arithmetic():
    # an independent evaluation of App. C with rational arithmetic
    from fractions import Fraction

    for side, radius, k in itertools.product(
        ["10", "7.5", "12", "0.7"], ["2.5", "3", "1.25", "0.1", "5", "0.35"], range(2, 30, 3)
    ):
        ratio = 2 * Fraction(side) / Fraction(radius)
        first = math.floor(ratio) + 1 - (1 if ratio.denominator == 1 else 0)
        expected = max(first, k - 2, 1)
        got = n_min(float(side), float(radius), k, integer_exception=True)
        assert got == expected, (side, radius, k)
        assert n_min(float(side), float(radius), k) == max(math.floor(ratio) + 1, k - 2)


def test_n_min_integer_exception_must_be_a_bool():
    with pytest.raises(InvalidArgumentError) as info:
        n_min(10.0, 2.5, 3, integer_exception="yes")
    assert info.value.argument == "integer_exception"


# ------------------------------------------------- the concentric packing (C.2)


def _inset(points: np.ndarray, side: float) -> np.ndarray:
    """Distance of each point to the boundary of [0, side]^2."""
    return np.minimum.reduce([points[:, 0], points[:, 1], side - points[:, 0], side - points[:, 1]])


def _arc(points: np.ndarray, side: float, a: float) -> np.ndarray:
    """Arc length of points on the square [a, side - a]^2, counter-clockwise from (a, a)."""
    w = side - 2 * a
    out = []
    for x, y in points:
        if abs(y - a) < 1e-9:
            out.append(x - a)
        elif abs(x - (side - a)) < 1e-9:
            out.append(w + y - a)
        elif abs(y - (side - a)) < 1e-9:
            out.append(2 * w + side - a - x)
        else:
            out.append(3 * w + side - a - y)
    return np.array(out)


@pytest.mark.parametrize(("side", "radius"), [(10.0, 1.25), (20.0, 1.25), (16.0, 1.0)])
def test_concentric_packing_matches_c2_ring_by_ring(side, radius):
    f = math.floor(2 * side / radius)  # L / 2r is an integer: ring 1 is floor(2L/r)
    assert total_coverage_count(side, radius) == f
    for ell in range(1, ell_max(side, radius) + 1):
        n = ell * f - 4 * ell * (ell - 1)  # (C.2)
        assert n == n_ell(side, radius, 2, 1, ell)
        p = bounds.concentric_configuration(side, radius, n)
        assert p.shape == (n, 2)
        start = 0
        for ring in range(1, ell + 1):
            count = f - 8 * (ring - 1)  # ring ring holds 8 (ring - 1) fewer (8 T_{l-1} summed)
            pts = p[start : start + count]
            np.testing.assert_allclose(_inset(pts, side), 2 * radius * (ring - 1), atol=1e-12)
            # a tangent chain: centres 2r apart by arc length around the ring
            arc = np.sort(_arc(pts, side, 2 * radius * (ring - 1)))
            gaps = np.diff(np.concatenate([arc, arc[:1] + 4 * (side - 4 * radius * (ring - 1))]))
            np.testing.assert_allclose(gaps, 2 * radius, atol=1e-9)
            start += count
        assert start == n


def test_concentric_packing_ring_one_is_total_coverage_and_partial_rings():
    side, radius = 20.0, 3.0  # L / 2r not an integer: ring 1 is the provable "sides" ring
    tcc = total_coverage_count(side, radius)
    p = bounds.concentric_configuration(side, radius, tcc + 3)
    np.testing.assert_allclose(p[:tcc], boundary_configuration(side, radius, layout="sides"))
    assert (
        track_coverage(p, radius, side, 2, coverage=CoverageSettings(LIMIT, "paper", "chord"))
        == 1.0
    )
    np.testing.assert_allclose(_inset(p[tcc:], side), 2 * radius)  # the next ring, partly filled
    # no room for more rings: the rest at the centre
    q = bounds.concentric_configuration(10.0, 2.5, 30)
    assert np.allclose(q[8 + 0 :][-1], [5.0, 5.0])
    with pytest.raises(InvalidArgumentError) as info:
        bounds.concentric_configuration(side, radius, tcc - 1)
    assert info.value.argument == "n_sensors"


def test_detection_time_bound_is_c3_and_the_first_term_of_t_ell():
    side, radius, v = 10.0, 1.25, 0.1
    for ell in (1, 2):
        hand = max(
            2 * radius, math.sqrt(2) * side - 2 * radius * (2 * math.sqrt(2) * (ell - 1) + 1)
        )
        assert bounds.detection_time_bound(side, radius, ell, v) == pytest.approx(hand / v)
        rest = t_ell(side, radius, ell, SP) - t_ell(side, radius, 1, SP)
        first = bounds.detection_time_bound(side, radius, ell, SPEEDS["v_target_min"])
        first_1 = bounds.detection_time_bound(side, radius, 1, SPEEDS["v_target_min"])
        assert rest == pytest.approx(first - first_1)
        assert bounds.detection_time_bound(side, radius, ell, v, as_printed=True) == pytest.approx(
            hand / v
        )


def test_total_coverage_count_for_a_huge_radius():
    # one disk per side, not zero (L / 2r rounds to 0 within the integer tolerance)
    assert total_coverage_count(10.0, 1e300) == 4
    assert boundary_configuration(10.0, 1e300, layout="sides").shape == (4, 2)


def test_module_exports():
    assert set(bounds.__all__) >= {"n_min", "t_u", "n_ell", "t_ell", "total_coverage_count"}


def test_time_bounds_never_negative_for_huge_radii():
    terms = t_u_terms(10.0, 100.0, 3, 2, 21, SP)
    assert terms.detect == 0.0 and terms.observe == 0.0 and terms.total > 0


# ------------------------------------------------------------------ the Speeds record


def test_time_bounds_take_the_speeds_record_positionally_or_by_keyword():
    for as_printed in (False, True):
        ref = t_u_terms(10.0, 1.0, 4, 3, 6, SP, as_printed=as_printed)
        assert t_u_terms(10.0, 1.0, 4, 3, 6, speeds=SP, as_printed=as_printed) == ref
        assert t_u(10.0, 1.0, 4, 3, 6, SP, as_printed=as_printed) == ref.total
        for k in (None, 2, 3):
            ref_l = t_ell(10.0, 1.0, 2, SP, k=k, as_printed=as_printed)
            assert t_ell(10.0, 1.0, 2, speeds=SP, k=k, as_printed=as_printed) == ref_l
    loose = tuple(SPEEDS.values())
    assert SP.astuple() == loose and all(type(v) is float for v in Speeds(1, 2, 3, 4).astuple())


@pytest.mark.parametrize(
    "kwargs, argument, message",
    [
        (dict(v_pursuer_max=0.4, v_pursuer_mean=0.3), "v_pursuer_max", "must be > v_target_mean"),
        (dict(v_target_min=0.5), "v_target_mean", "must be >= v_target_min (0.5)"),
        (dict(v_pursuer_mean=1.5), "v_pursuer_mean", "must be <= v_pursuer_max (1.0)"),
        (dict(v_target_min=0.0), "v_target_min", "must be > 0"),
        (dict(v_pursuer_max=True), "v_pursuer_max", "must be a real number"),
    ],
)
def test_speeds_record_has_the_rules_of_the_loose_form(kwargs, argument, message):
    speeds = dict(SPEEDS, **kwargs)
    with pytest.raises(InvalidArgumentError, match=re.escape(message)) as err:
        Speeds(**speeds)
    assert err.value.argument == argument


def test_check_speeds_names_the_speeds_as_the_caller_does():
    names = {"v_target_min": "--vt-min", "v_target_mean": "--vt-mean"}
    with pytest.raises(InvalidArgumentError) as err:
        check_speeds(0.5, 0.4, 0.8, 1.0, names=names)
    assert err.value.argument == "--vt-mean"
    assert str(err.value) == "--vt-mean: must be >= --vt-min (0.5), got 0.4"
    assert check_speeds(*SPEEDS.values()) == SP


def test_loose_speeds_are_no_longer_accepted():
    with pytest.raises(InvalidArgumentError) as err:
        t_ell(10.0, 1.0, 1, 0.3)
    assert err.value.argument == "speeds"
    with pytest.raises(InvalidArgumentError) as err:
        t_u(10.0, 1.0, 3, 1, 21, speeds=tuple(SPEEDS.values()))
    assert err.value.argument == "speeds"
    with pytest.raises(TypeError):
        t_u(10.0, 1.0, 3, 1, 21, 0.3, 0.4, 0.8, 1.0)
    with pytest.raises(TypeError):
        t_u_terms(10.0, 1.0, 3, 1, 21, **SPEEDS)


@pytest.mark.parametrize(
    "call, argument",
    [
        (lambda: n_min(10.0, 1.0, 1), "k"),
        (lambda: n_min(-1.0, 1.0, 3), "side"),
        (lambda: n_ell(100.0, 5.0, 3, 1, 6), "ell"),
        (lambda: t_u(10.0, 1.0, 3, 0, 21, SP), "n_targets"),
        (lambda: bounds.worst_case_capture_time(1.0, 0.3, 0.4), "v_pursuer_max"),
        (lambda: bounds.capture_time_anywhere(10.0, 0.3, 0.4), "v_pursuer_max"),
        (lambda: boundary_configuration(10.0, 1.0, 21, layout="sides"), "n_sensors"),
        (lambda: boundary_configuration(10.0, 1.0, layout="ring"), "layout"),
    ],
)
def test_bad_arguments_are_invalid_argument_errors_naming_the_argument(call, argument):
    with pytest.raises(InvalidArgumentError) as err:
        call()
    assert err.value.argument == argument


def test_boundary_layout_is_an_enum_and_its_strings_are_accepted():
    for layout in bounds.BoundaryLayout:
        a = boundary_configuration(10.0, 1.5, layout=layout)
        np.testing.assert_array_equal(a, boundary_configuration(10.0, 1.5, layout=str(layout)))
    with pytest.raises(InvalidArgumentError, match=r"^layout: .*'paper'.*'sides'"):
        boundary_configuration(10.0, 1.5, layout="ring")


def test_every_submodule_name_is_re_exported():
    from mpsensor.bounds import counts, layouts, rounding, speeds, times

    for module in (counts, layouts, rounding, speeds, times):
        for name in module.__all__:
            assert getattr(bounds, name) is getattr(module, name), name


LAYER_SPEEDS = bounds.Speeds(0.2, 0.5, 1.0, 2.0)
SIDE_RADIUS_CALLS = {
    "n_min": lambda L, r: bounds.n_min(L, r, 3),
    "ell_max": bounds.ell_max,
    "n_ell": lambda L, r: bounds.n_ell(L, r, 3, 2, 1),
    "t_u_terms": lambda L, r: bounds.t_u_terms(L, r, 3, 2, 4, LAYER_SPEEDS),
    "t_ell": lambda L, r: bounds.t_ell(L, r, 1, LAYER_SPEEDS),
    "detection_time_bound": lambda L, r: bounds.detection_time_bound(L, r, 1, 0.2),
    "total_coverage_count": bounds.total_coverage_count,
    "boundary_configuration": bounds.boundary_configuration,
    "concentric_configuration": lambda L, r: bounds.concentric_configuration(L, r, 40),
}


@pytest.mark.parametrize("name", sorted(SIDE_RADIUS_CALLS))
def test_every_bound_checks_side_and_radius_the_same_way(name):
    call = SIDE_RADIUS_CALLS[name]
    with pytest.raises(InvalidArgumentError, match=r"^side: must be > 0, got 0"):
        call(0, 1.0)
    with pytest.raises(InvalidArgumentError, match=r"^radius: must be a real number, got True"):
        call(10.0, True)
    with pytest.raises(InvalidArgumentError, match=r"^radius: must be >= side / 1e\+09"):
        call(10.0, 1e-9)


def test_capture_times_need_a_faster_pursuer():
    for call in (bounds.worst_case_capture_time, bounds.capture_time_anywhere):
        with pytest.raises(InvalidArgumentError, match=r"^v_pursuer_max: must be > v_target"):
            call(1.0, 0.5, 0.5)
        with pytest.raises(InvalidArgumentError, match=r"^v_target: must be > 0"):
            call(1.0, 0.5, -1.0)
