"""Tests of mpsensor.tracks against independent references.

References used (none comes from the code under test):
- Noise-free straight lines: the fit must return the generating line.
- Least-squares theory for p(t) = p0 + v (t - mean t) with i.i.d. N(0, s^2)
  noise per coordinate: Var(x0) = s^2 / n, Var(vx) = s^2 / sum (t - mean)^2,
  and the RMS heading error ~ s / (speed sqrt(sum (t - mean)^2)); also the
  empirical covariance of repeated noisy fits (Monte Carlo).
- Ground truth of simulated false alarms (which detections are outliers).
- Brute-force sampling of the line on a fine grid for ray()/chord().
- The definitions 2.2-2.4 (with DESIGN.md's l = 1 and k >= 2 rules) written
  out as a table.
- cvxpy's status strings, forced by Clarabel's iteration limit or by
  patching ``cvxpy.Problem.solve``.
"""

from __future__ import annotations

import dataclasses
import doctest
import math

import cvxpy
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import mpsensor.tracks as tracks
from mpsensor.errors import InvalidArgumentError
from mpsensor.status import SolverResult, SolverStats, Status
from mpsensor.tracks import (
    Detection,
    DetectionArrays,
    TrackEstimate,
    TrackRay,
    TrackState,
    associate,
    detection_arrays,
    distinct_times,
    fit_track,
    track_state,
)

L = 10.0


def _angle_error(a, b):
    return abs(math.remainder(a - b, 2 * math.pi))


@pytest.mark.parametrize(
    "module",
    [tracks.detections, tracks.states, tracks.estimate, tracks.lines, tracks.robust, tracks.fit],
    ids=lambda m: m.__name__,
)
def test_doctests(module):
    result = doctest.testmod(module)
    assert result.failed == 0


def test_doctests_exist():
    assert sum(doctest.testmod(m).attempted for m in (tracks.states, tracks.fit)) >= 3


def test_every_submodule_name_is_re_exported():
    for module in (tracks.detections, tracks.states, tracks.estimate, tracks.fit, tracks.robust):
        for name in module.__all__:
            assert getattr(tracks, name) is getattr(module, name), name


# ---------------------------------------------------------------- detections


def test_detection_normalises_and_is_frozen():
    d = Detection(np.float64(1.5), np.array([1, 2]), np.int64(3), target="a")
    assert d.position == (1.0, 2.0) and type(d.position[0]) is float
    assert d.sensor == 3 and type(d.sensor) is int
    assert d == Detection(1.5, (1.0, 2.0), 3, "a")
    assert hash(d) == hash(Detection(1.5, (1.0, 2.0), 3, "a"))
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.time = 2.0  # type: ignore[misc]


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"time": -1.0}, "time"),
        ({"time": math.nan}, "time"),
        ({"time": math.inf}, "time"),
        ({"time": "1"}, "time"),
        ({"position": (1.0,)}, "position"),
        ({"position": (1.0, 2.0, 3.0)}, "position"),
        ({"position": (math.nan, 1.0)}, "position"),
        ({"position": (1.0, math.inf)}, "position"),
        ({"position": "ab"}, "position"),
        ({"sensor": 1.5}, "sensor"),
        ({"sensor": None}, "sensor"),
        ({"sensor": True}, "sensor"),
        ({"target": 2.5}, "target"),
    ],
)
def test_detection_bad_inputs(kwargs, name):
    args = {"time": 1.0, "position": (1.0, 2.0), "sensor": 0, "target": None} | kwargs
    with pytest.raises(ValueError, match=rf"^{name}: "):
        Detection(**args)


def test_associate_groups_sorts_and_drops_unassigned():
    dets = [
        Detection(3.0, (0, 0), 0, target=1),
        Detection(1.0, (0, 0), 1, target="b"),
        Detection(2.0, (0, 0), 2, target=None),
        Detection(1.0, (1, 1), 0, target=1),
        Detection(1.0, (2, 2), 1, target=1),
    ]
    groups = associate(dets)
    assert list(groups) == [1, "b"]
    assert [d.time for d in groups[1]] == [1.0, 1.0, 3.0]
    assert [d.position for d in groups[1]] == [(1.0, 1.0), (2.0, 2.0), (0.0, 0.0)]  # stable
    assert sum(len(g) for g in groups.values()) == 4
    with_none = associate(iter(dets), include_unassigned=True)
    assert [d.time for d in with_none[None]] == [2.0]
    with pytest.raises(ValueError, match=r"detections\[1\]"):
        associate([dets[0], (1.0, (0, 0), 0)])  # type: ignore[list-item]


def test_detection_arrays_feed_fit_track():
    dets = [Detection(float(i), (1.0 + 2.0 * i, 3.0 - i), 0, 7) for i in range(4)]
    times, positions = detection_arrays(dets)
    assert times.shape == (4,) and positions.shape == (4, 2)
    est = fit_track(times, positions)
    np.testing.assert_allclose(est.velocity, [2.0, -1.0], rtol=0, atol=1e-12)
    t0, p0 = detection_arrays([])
    assert t0.shape == (0,) and p0.shape == (0, 2)


# ---------------------------------------------------------------- track states


def _state_reference(ell, k):
    """Definitions 2.2-2.4 as a table, with DESIGN.md's rules (l = 1 seen)."""
    if ell == 0:
        return "unobserved"
    if ell == 1:
        return "seen"
    return "partially_observed" if ell < k else "fully_observed"


@pytest.mark.parametrize("k", [2, 3, 4, 7])
def test_track_state_table(k):
    for ell in sorted({0, 1, 2, k - 1, k, k + 1, 3 * k}):
        assert track_state(ell, k).value == _state_reference(ell, k), (ell, k)
    assert track_state(0, k) is TrackState.UNOBSERVED
    assert track_state(1, k) is TrackState.SEEN
    assert track_state(k, k) is TrackState.FULLY_OBSERVED
    assert track_state(np.int64(k - 1), np.int32(k)) is (
        TrackState.SEEN if k == 2 else TrackState.PARTIALLY_OBSERVED
    )


def test_track_state_counts_distinct_times_only():
    # five detections (several sensors at the same moments) at two times
    times = [4.0, 1.0, 1.0, 4.0 + 1e-12, 1.0]
    assert distinct_times(times).tolist() == [1.0, 4.0]
    assert track_state(len(distinct_times(times)), 3) is TrackState.PARTIALLY_OBSERVED
    assert track_state(len(distinct_times(times)), 2) is TrackState.FULLY_OBSERVED
    assert track_state(len(distinct_times([2.0, 2.0, 2.0])), 3) is TrackState.SEEN
    assert track_state(len(distinct_times([])), 3) is TrackState.UNOBSERVED


def test_distinct_times_tolerance_chains():
    assert distinct_times([0.0, 0.4, 0.8, 2.0], tol=0.5).tolist() == [0.0, 2.0]
    assert distinct_times([0.0, 1e-10], tol=0.0).size == 2
    assert distinct_times([0.0, 1e-10]).size == 1


@pytest.mark.parametrize(
    "args, name",
    [
        ((2, 1), "k"),
        ((2, 0), "k"),
        ((2, 2.0), "k"),
        ((2, True), "k"),
        ((-1, 3), "n_detections_at_distinct_times"),
        ((1.0, 3), "n_detections_at_distinct_times"),
    ],
)
def test_track_state_bad_inputs(args, name):
    with pytest.raises(ValueError, match=rf"^{name}: "):
        track_state(*args)


def test_distinct_times_bad_inputs():
    with pytest.raises(ValueError, match=r"^times\[1\]: must be finite"):
        distinct_times([0.0, math.nan])
    with pytest.raises(ValueError, match=r"^tol: "):
        distinct_times([0.0], tol=-1.0)
    with pytest.raises(ValueError, match=r"^times: "):
        distinct_times([[0.0, 1.0]])


# ---------------------------------------------------------------- exact recovery

coord = st.floats(-100.0, 100.0, allow_nan=False)
speed_c = st.floats(-10.0, 10.0, allow_nan=False)


@st.composite
def noise_free_lines(draw):
    p0 = np.array([draw(coord), draw(coord)])
    v = np.array([draw(speed_c), draw(speed_c)])
    times = np.array(draw(st.lists(st.floats(0.0, 100.0), min_size=2, max_size=20)))
    assume(np.ptp(times) >= 0.1)
    return p0, v, times


def _check_exact(est, p0, v, times):
    """The estimate is the generating line p(t) = p0 + v t (tolerances stated)."""
    scale = float(np.max(np.abs(p0 + times[:, None] * v))) + 1.0
    tol_v = 1e-9 * (np.linalg.norm(v) + scale / np.ptp(times))
    np.testing.assert_allclose(est.velocity, v, rtol=0, atol=tol_v)
    np.testing.assert_allclose(
        est.position_at(times), p0 + times[:, None] * v, rtol=0, atol=1e-9 * scale
    )
    assert est.residual_rms <= 1e-9 * scale
    assert est.inliers.all()


@settings(max_examples=150, deadline=None)
@given(noise_free_lines())
def test_least_squares_exact_on_noise_free_lines(line):
    p0, v, times = line
    est = fit_track(times, p0 + times[:, None] * v)
    assert est.status is Status.OPTIMAL and est.method == "lstsq"
    _check_exact(est, p0, v, times)
    assert est.t_ref == pytest.approx(float(np.mean(times)), rel=1e-12, abs=1e-12)
    np.testing.assert_allclose(est.covariance, 0.0, atol=1e-12 * scale_sq(p0, v, times))


def scale_sq(p0, v, times):
    return (float(np.max(np.abs(p0 + times[:, None] * v))) + 1.0) ** 2


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(noise_free_lines(), st.sampled_from(["huber", "l1"]))
def test_robust_exact_on_noise_free_lines(line, loss):
    p0, v, times = line
    est = fit_track(times, p0 + times[:, None] * v, robust=True, loss=loss)
    assert est.status.ok and est.method == loss
    _check_exact(est, p0, v, times)


@pytest.mark.parametrize("loss", ["l1", "huber"])
def test_robust_fit_of_a_point_that_barely_moves(loss):
    """Hypothesis found it: at (0, 2) with a speed of 2.9e-15 m/s the spread is
    a few ulps of the coordinates, and a gate of 1e-5 spreads (2e-20 m)
    rejected a point for its rounding; the gate's floor is the coordinates'
    rounding."""
    p0, v, times = np.array([0.0, 2.0]), np.array([0.0, 2.8598464e-15]), np.array([0.0, 1.0, 2.0])
    est = fit_track(times, p0 + times[:, None] * v, robust=True, loss=loss)
    assert est.status.ok and bool(np.all(est.inliers))
    _check_exact(est, p0, v, times)


def test_two_points_exact_fit_zero_covariance():
    est = fit_track([1.0, 3.0], [[0.0, 0.0], [4.0, 2.0]])
    np.testing.assert_allclose(est.velocity, [2.0, 1.0], atol=1e-14)
    np.testing.assert_allclose(est.position, [2.0, 1.0], atol=1e-14)  # t_ref = 2
    assert est.t_ref == 2.0 and est.dof == 0
    assert np.array_equal(est.covariance, np.zeros((4, 4)))
    assert est.heading == pytest.approx(math.atan2(1.0, 2.0), abs=1e-15)
    assert est.speed == pytest.approx(math.sqrt(5.0), rel=1e-15)
    assert est.n_detections == 2
    # three points at two distinct times: the residual variance is estimable
    est3 = fit_track([0.0, 0.0, 1.0], [[0.0, 0.0], [0.0, 0.2], [1.0, 0.1]])
    assert est3.dof == 2 and np.all(np.isfinite(est3.covariance))
    assert est3.covariance[0, 0] > 0


def test_position_at_is_vectorised_and_arrays_are_read_only():
    est = fit_track([0.0, 1.0, 2.0], [[1.0, 1.0], [2.0, 3.0], [3.0, 5.0]])
    assert est.position_at(0.5).shape == (2,)
    t = np.linspace(-1.0, 4.0, 11)
    np.testing.assert_allclose(est.position_at(t), np.c_[1.0 + t, 1.0 + 2.0 * t], atol=1e-13)
    assert est.position_at(t.reshape(1, 11)).shape == (1, 11, 2)
    for name in ("position", "velocity", "covariance", "inliers"):
        with pytest.raises(ValueError):
            getattr(est, name)[0] = 0


def test_fit_is_well_conditioned_far_from_the_origin():
    rng = np.random.default_rng(5)
    times = np.sort(rng.uniform(0.0, 10.0, 15))
    true = np.c_[times, 0.5 * times]
    noise = 0.01 * rng.standard_normal((15, 2))
    outlier = np.zeros((15, 2))
    outlier[3] = [3.0, -4.0]
    base = fit_track(times, true + noise + outlier, robust=True)
    shifted = fit_track(
        times + 1e4, true + noise + outlier + [1e5, -2e5], robust=True, loss="huber"
    )
    assert base.status is Status.OPTIMAL and shifted.status is Status.OPTIMAL
    assert not base.inliers[3] and np.array_equal(base.inliers, shifted.inliers)
    np.testing.assert_allclose(shifted.velocity, base.velocity, rtol=0, atol=1e-7)
    np.testing.assert_allclose(shifted.position - [1e5, -2e5], base.position, atol=1e-6)


# ---------------------------------------------------------------- noise


def _noisy_trials(sigma, trials, seed, n=10, speed=1.0, heading=0.4):
    """Heading and relative speed errors of LS fits of a fixed line."""
    rng = np.random.default_rng(seed)
    times = np.linspace(0.0, 9.0, n)
    v = speed * np.array([math.cos(heading), math.sin(heading)])
    clean = np.array([0.0, 2.0]) + times[:, None] * v
    dh, ds = [], []
    for _ in range(trials):
        est = fit_track(times, clean + sigma * rng.standard_normal((n, 2)))
        dh.append(_angle_error(est.heading, heading))
        ds.append((est.speed - speed) / speed)
    stt = float(np.sum((times - times.mean()) ** 2))
    return np.sqrt(np.mean(np.square(dh))), np.sqrt(np.mean(np.square(ds))), stt


def test_error_shrinks_proportionally_with_noise():
    # 200 independent trials each; RMS errors have ~5% relative SE
    h_lo, s_lo, stt = _noisy_trials(0.01, 200, seed=1)
    h_hi, s_hi, _ = _noisy_trials(0.1, 200, seed=2)
    assert 7.5 < h_hi / h_lo < 13.3
    assert 7.5 < s_hi / s_lo < 13.3
    # first-order theory: both errors have RMS sigma / (speed sqrt(Stt))
    for sigma, h, s in ((0.01, h_lo, s_lo), (0.1, h_hi, s_hi)):
        expected = sigma / math.sqrt(stt)
        assert h == pytest.approx(expected, rel=0.2)
        assert s == pytest.approx(expected, rel=0.2)


def test_covariance_matches_monte_carlo():
    # 800 LS fits of the same line at fixed times; the variance of an
    # empirical variance has relative SE sqrt(2/800) = 5%, tolerance 20%
    rng = np.random.default_rng(11)
    n, sigma, trials = 12, 0.2, 800
    times = np.sort(rng.uniform(0.0, 10.0, n))
    clean = np.array([1.0, 2.0]) + times[:, None] * np.array([0.8, -0.3])
    params, covs = [], []
    for _ in range(trials):
        est = fit_track(times, clean + sigma * rng.standard_normal((n, 2)))
        params.append(np.r_[est.position, est.velocity])
        covs.append(est.covariance)
        assert est.dof == 2 * n - 4
    empirical = np.cov(np.array(params).T)
    reported = np.mean(covs, axis=0)
    stt = float(np.sum((times - times.mean()) ** 2))
    analytic = np.diag([sigma**2 / n, sigma**2 / n, sigma**2 / stt, sigma**2 / stt])
    np.testing.assert_allclose(np.diag(reported), np.diag(empirical), rtol=0.2)
    np.testing.assert_allclose(np.diag(reported), np.diag(analytic), rtol=0.05)
    np.testing.assert_allclose(np.diag(empirical), np.diag(analytic), rtol=0.2)
    # with t_ref = mean time, every parameter pair is uncorrelated
    off = ~np.eye(4, dtype=bool)
    assert np.max(np.abs(reported[off])) < 1e-12
    corr = empirical / np.sqrt(np.outer(np.diag(empirical), np.diag(empirical)))
    assert np.max(np.abs(corr[off])) < 0.15  # 4 SE of a zero correlation


# ---------------------------------------------------------------- false alarms


def _with_false_alarms(seed, n_true=20, n_false=5, sigma=0.05, speed=1.0):
    """A noisy crossing of S plus 20% false alarms uniform in S and in time."""
    rng = np.random.default_rng(seed)
    heading = rng.uniform(-0.6, 0.6)
    entry = np.array([0.0, rng.uniform(2.0, 8.0)])
    v = speed * np.array([math.cos(heading), math.sin(heading)])
    t_true = np.sort(rng.uniform(0.0, 8.0, n_true))
    p_true = entry + t_true[:, None] * v + sigma * rng.standard_normal((n_true, 2))
    t_false = rng.uniform(0.0, 8.0, n_false)
    p_false = rng.uniform(0.0, L, (n_false, 2))
    order = rng.permutation(n_true + n_false)
    times = np.r_[t_true, t_false][order]
    positions = np.r_[p_true, p_false][order]
    is_false = np.r_[np.zeros(n_true, bool), np.ones(n_false, bool)][order]
    return times, positions, heading, speed, is_false


SEEDS = range(6)


@pytest.mark.parametrize("loss", ["huber", "l1"])
def test_robust_fit_rejects_false_alarms_where_least_squares_fails(loss):
    ls_heading_errors = []
    for seed in SEEDS:
        times, positions, heading, speed, _ = _with_false_alarms(seed)
        rob = fit_track(times, positions, robust=True, loss=loss)
        ls = fit_track(times, positions)
        assert rob.status is Status.OPTIMAL, rob.message
        assert _angle_error(rob.heading, heading) <= 0.02, seed
        assert abs(rob.speed - speed) <= 0.02 * speed, seed
        # on the same data least squares misses the same tolerance ...
        ls_dh = _angle_error(ls.heading, heading)
        ls_ds = abs(ls.speed - speed) / speed
        assert max(ls_dh, ls_ds) > 0.02, seed
        ls_heading_errors.append(ls_dh)
    # ... and its heading is off by more than 0.1 rad RMS over the seeds
    assert math.sqrt(np.mean(np.square(ls_heading_errors))) > 0.1


@pytest.mark.parametrize("loss", ["huber", "l1"])
def test_gating_flags_the_false_alarms(loss):
    tp = fp = fn = 0
    for seed in range(10):
        times, positions, _, _, is_false = _with_false_alarms(100 + seed)
        est = fit_track(times, positions, robust=True, loss=loss)
        flagged = ~est.inliers
        tp += int(np.sum(flagged & is_false))
        fp += int(np.sum(flagged & ~is_false))
        fn += int(np.sum(~flagged & is_false))
        assert est.stats.extra["n_outliers"] == int(flagged.sum())
        assert est.n_detections == times.size
    assert tp / (tp + fp) >= 0.9
    assert tp / (tp + fn) >= 0.9


def test_robust_result_is_the_least_squares_fit_of_its_inliers():
    times, positions, *_ = _with_false_alarms(3)
    est = fit_track(times, positions, robust=True)
    ref = fit_track(times[est.inliers], positions[est.inliers])
    np.testing.assert_allclose(est.position, ref.position, atol=1e-12)
    np.testing.assert_allclose(est.velocity, ref.velocity, atol=1e-12)
    np.testing.assert_allclose(est.covariance, ref.covariance, atol=1e-14)
    assert est.t_ref == pytest.approx(ref.t_ref, abs=1e-12)
    assert est.dof == 2 * int(est.inliers.sum()) - 4


def test_explicit_gate_and_delta():
    times, positions, heading, _, is_false = _with_false_alarms(4)
    keep_all = fit_track(times, positions, robust=True, gate=math.inf, loss="l1")
    assert keep_all.inliers.all() and keep_all.status is Status.OPTIMAL
    # explicit thresholds in metres (noise sigma = 0.05 m): exactly the false
    # alarms are rejected
    tight = fit_track(times, positions, robust=True, gate=0.3, huber_delta=0.1)
    assert np.array_equal(~tight.inliers, is_false)
    assert tight.stats.extra["gate"] == 0.3 and tight.stats.extra["huber_delta"] == 0.1
    assert _angle_error(tight.heading, heading) <= 0.02
    ls_gated = fit_track(times, positions, gate=1e-6)  # would leave < 2 points
    assert ls_gated.inliers.all() and "not applied" in ls_gated.message


# ---------------------------------------------------------------- ray / chord


def _estimate_of_line(point, direction):
    """A TrackEstimate of the line point + s direction (through two points)."""
    point = np.asarray(point, float)
    return fit_track([0.0, 1.0], [point, point + np.asarray(direction, float)])


def _brute_force(point, direction, side, step):
    """Arc-length parameters of grid points of the line inside the closed square."""
    u = np.asarray(direction, float) / np.linalg.norm(direction)
    s = np.arange(-80.0, 80.0, step)
    pts = np.asarray(point, float) + s[:, None] * u
    inside = np.all((pts >= 0.0) & (pts <= side), axis=1)
    return s[inside], u


def test_ray_and_chord_against_brute_force_sampling():
    rng = np.random.default_rng(21)
    step = 2e-3
    hits = misses = 0
    for _ in range(150):
        point = rng.uniform(-5.0, 15.0, 2)
        angle = rng.uniform(-math.pi, math.pi)
        direction = rng.uniform(0.2, 3.0) * np.array([math.cos(angle), math.sin(angle)])
        est = _estimate_of_line(point, direction)
        s_in, u = _brute_force(point, direction, L, step)
        chord, ray = est.chord(L), est.ray(L)
        if s_in.size == 0:
            # the grid may only miss a chord shorter than one step
            assert chord is None or np.linalg.norm(chord[1] - chord[0]) < step
            misses += 1
            continue
        hits += 1
        assert chord is not None and ray is not None
        entry = point + s_in.min() * u
        exit_ = point + s_in.max() * u
        np.testing.assert_allclose(chord[0], entry, atol=1.01 * step)
        np.testing.assert_allclose(chord[1], exit_, atol=1.01 * step)
        np.testing.assert_allclose(ray[0], chord[0], atol=0)
        np.testing.assert_allclose(ray[1], u, atol=1e-12)
        for end in chord:  # exactly on the boundary of S
            assert np.all((end >= 0.0) & (end <= L))
            assert min(end[0], end[1], L - end[0], L - end[1]) == 0.0
        # the chord lies on the estimated line, pointing forwards
        assert np.dot(chord[1] - chord[0], u) >= 0
        w = chord[0] - point
        assert abs(w[0] * u[1] - w[1] * u[0]) < 1e-9
    assert hits > 40 and misses > 20


def test_ray_and_chord_special_cases():
    # along the left side (closed square: counts), moving down
    est = _estimate_of_line((0.0, 3.0), (0.0, -2.0))
    np.testing.assert_array_equal(est.chord(L), [[0.0, L], [0.0, 0.0]])
    entry, direction = est.ray(L)
    np.testing.assert_array_equal(entry, [0.0, L])
    np.testing.assert_allclose(direction, [0.0, -1.0])
    # touching the corner (0, 0) only
    est = _estimate_of_line((-1.0, 1.0), (1.0, -1.0))
    chord = est.chord(L)
    np.testing.assert_allclose(chord, [[0.0, 0.0], [0.0, 0.0]], atol=1e-12)
    # parallel to a side, outside; diagonal, missing
    assert _estimate_of_line((-0.5, 3.0), (0.0, 1.0)).chord(L) is None
    assert _estimate_of_line((12.0, 0.0), (1.0, 1.0)).ray(L) is None
    # the main diagonal, backwards: enters at (L, L)
    est = _estimate_of_line((5.0, 5.0), (-1.0, -1.0))
    np.testing.assert_array_equal(est.chord(L), [[L, L], [0.0, 0.0]])
    # a stationary estimate has no ray
    still = fit_track([0.0, 1.0, 2.0], [[3.0, 3.0]] * 3)
    assert still.speed == 0.0 and still.ray(L) is None and still.chord(L) is None
    with pytest.raises(ValueError, match=r"^side: "):
        est.chord(0.0)


# ---------------------------------------------------------------- solver status


def test_iteration_limit_is_reported_not_raised():
    times, positions, *_ = _with_false_alarms(0)
    ls = fit_track(times, positions)
    for loss in ("huber", "l1"):
        est = fit_track(times, positions, robust=True, loss=loss, solver_options={"max_iter": 1})
        assert est.status is not Status.OPTIMAL
        assert est.status is Status.LIMIT_REACHED
        assert "user_limit" in est.message
        for a in (est.position, est.velocity, est.covariance):
            assert np.all(np.isfinite(a))
        np.testing.assert_allclose(est.velocity, ls.velocity, atol=1e-12)
        assert est.inliers.all() and est.stats.iterations <= 1


def _patched_solve(monkeypatch, status=None, shift=0.0, error=False):
    original = cvxpy.Problem.solve

    def fake(self, *args, **kwargs):
        if error:
            raise cvxpy.error.SolverError("forced failure")
        result = original(self, *args, **kwargs)
        if status is not None:
            self._status = status
        if shift:
            for var in self.variables():
                var.value = var.value + shift
        return result

    monkeypatch.setattr(cvxpy.Problem, "solve", fake)


def test_solver_error_falls_back_to_least_squares(monkeypatch):
    times, positions, *_ = _with_false_alarms(1)
    ls = fit_track(times, positions)
    _patched_solve(monkeypatch, error=True)
    est = fit_track(times, positions, robust=True)
    assert est.status is Status.SOLVER_ERROR and "forced failure" in est.message
    np.testing.assert_allclose(est.velocity, ls.velocity, atol=1e-12)
    assert np.all(np.isfinite(est.covariance)) and est.inliers.all()


def test_inaccurate_solution_is_verified(monkeypatch):
    times, positions, *_ = _with_false_alarms(2)
    good = fit_track(times, positions, robust=True)
    _patched_solve(monkeypatch, status="optimal_inaccurate")
    est = fit_track(times, positions, robust=True)
    assert est.status is Status.OPTIMAL_INACCURATE and est.status.ok
    np.testing.assert_allclose(est.velocity, good.velocity, atol=1e-12)
    assert np.array_equal(est.inliers, good.inliers)


def test_inaccurate_solution_that_fails_verification_is_rejected(monkeypatch):
    times, positions, *_ = _with_false_alarms(2)
    ls = fit_track(times, positions)
    _patched_solve(monkeypatch, status="optimal_inaccurate", shift=0.5)
    est = fit_track(times, positions, robust=True, loss="l1")
    assert est.status is Status.SOLVER_ERROR and "recomputed" in est.message
    np.testing.assert_allclose(est.velocity, ls.velocity, atol=1e-12)


@pytest.mark.parametrize(
    "cvx_status, expected",
    [
        # the one map (status.from_cvxpy): the unconstrained robust fit reported
        # infeasible is INFEASIBLE (SOLVER_ERROR before issue 10)
        ("infeasible", Status.INFEASIBLE),
        ("infeasible_inaccurate", Status.INFEASIBLE),
        ("unbounded", Status.SOLVER_ERROR),
        ("user_limit", Status.LIMIT_REACHED),
        ("something_new", Status.SOLVER_ERROR),
    ],
)
def test_other_solver_statuses(monkeypatch, cvx_status, expected):
    times, positions, *_ = _with_false_alarms(0)
    _patched_solve(monkeypatch, status=cvx_status)
    est = fit_track(times, positions, robust=True)
    assert est.status is expected and cvx_status in est.message
    assert np.all(np.isfinite(est.velocity)) and est.inliers.all()


# ---------------------------------------------------------------- bad inputs

T3 = [0.0, 1.0, 2.0]
P3 = [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]


@pytest.mark.parametrize(
    "args, kwargs, pattern",
    [
        (([[0.0, 1.0]], P3), {}, r"^times: must be a 1-D"),
        (([0.0, math.nan, 2.0], P3), {}, r"^times\[1\]: must be finite"),
        (([0.0, 1.0, math.inf], P3), {}, r"^times\[2\]: must be finite"),
        ((["a", "b", "c"], P3), {}, r"^times: "),
        (([0.0], [[0.0, 0.0]]), {}, r"^times: must have at least 2"),
        (([1.0, 1.0, 1.0], P3), {}, r"^times: must contain at least 2 distinct"),
        ((T3, P3[:2]), {}, r"^positions: must have 3 rows"),
        ((T3, [[0.0, 0.0, 0.0]] * 3), {}, r"^positions: must have shape"),
        ((T3, [[0.0, 0.0], [math.nan, 1.0], [2.0, 2.0]]), {}, r"^positions\[1\]: must be finite"),
        ((T3, P3), {"loss": "l2"}, r"^loss: "),
        ((T3, P3), {"robust": "yes"}, r"^robust: "),
        ((T3, P3), {"huber_delta": 0.0}, r"^huber_delta: "),
        ((T3, P3), {"huber_delta": math.nan}, r"^huber_delta: "),
        ((T3, P3), {"gate": -1.0}, r"^gate: "),
        ((T3, P3), {"gate": math.nan}, r"^gate: "),
        ((T3, P3), {"solver_options": [("max_iter", 1)]}, r"^solver_options: "),
        ((T3, P3), {"solver_options": {1: 2}}, r"^solver_options: "),
    ],
)
def test_fit_track_bad_inputs(args, kwargs, pattern):
    with pytest.raises(InvalidArgumentError, match=pattern):
        fit_track(*args, **kwargs)


def test_fit_track_has_no_rng_parameter():
    # the fit is deterministic; the unused rng parameter was removed (issue 10)
    with pytest.raises(TypeError):
        fit_track(T3, P3, rng=0)  # type: ignore[call-arg]


def _estimate(**core):
    return TrackEstimate(
        0.0, [0.0, 0.0], [0.0, -2.0], np.zeros((4, 4)), 0.0, [True, True], 0, "lstsq", **core
    )


def test_track_estimate_derived_fields():
    est = _estimate(status="optimal")
    assert est.heading == pytest.approx(-math.pi / 2) and est.speed == 2.0
    assert est.status is Status.OPTIMAL and est.n_detections == 2


def test_track_estimate_is_a_solver_result_with_keyword_core():
    est = _estimate(status=Status.LIMIT_REACHED, message="m", stats=SolverStats("x", 3))
    assert isinstance(est, SolverResult) and not est.ok
    assert (est.message, est.stats.iterations, est.method) == ("m", 3, "lstsq")
    assert _estimate(status=Status.OPTIMAL).stats.solver == "none"  # the core's default
    with pytest.raises(TypeError):  # status, message, stats are keyword-only
        TrackEstimate(0.0, [0, 0], [1, 0], np.zeros((4, 4)), 0.0, [1, 1], 0, "lstsq", "optimal")
    # identity semantics (array fields), hashable as before
    a, b = _estimate(status="optimal"), _estimate(status="optimal")
    assert a == a and a != b and len({a, b}) == 2
    assert dataclasses.replace(a, method="huber").method == "huber"


def test_records_returned_are_named_tuples():
    arrays = detection_arrays([Detection(0.0, (1.0, 2.0), 0), Detection(1.0, (2.0, 2.0), 0)])
    assert isinstance(arrays, DetectionArrays) and arrays.positions.shape == (2, 2)
    ray = fit_track(*arrays).ray(L)
    assert isinstance(ray, TrackRay)
    np.testing.assert_array_equal(ray.entry, [0.0, 2.0])
    np.testing.assert_allclose(ray.direction, [1.0, 0.0])


def test_loss_is_an_enum_and_its_strings_are_accepted():
    a = fit_track(T3, P3, robust=True, loss="l1")
    b = fit_track(T3, P3, robust=True, loss=tracks.Loss.L1)
    assert a.method == b.method == "l1" and str(tracks.Loss.L1) == "l1"
    np.testing.assert_array_equal(a.velocity, b.velocity)
    with pytest.raises(InvalidArgumentError, match=r"^loss: .*'huber'.*'l1'"):
        fit_track(T3, P3, robust=True, loss="l2")


_EST = fit_track(T3, P3)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: Detection(-1.0, (0, 0), 0), "time"),
        (lambda: Detection(1.0, "xy", 0), "position"),
        (lambda: Detection(1.0, (0, 0), 1.5), "sensor"),
        (lambda: Detection(1.0, (0, 0), 0, target=[1]), "target"),
        (lambda: distinct_times("abc"), "times"),
        (lambda: distinct_times([0.0, 1.0], tol=math.nan), "tol"),
        (lambda: track_state(-1, 3), "n_detections_at_distinct_times"),
        (lambda: track_state(2, 1), "k"),
        (lambda: associate([Detection(0.0, (0, 0), 0), "d"]), "detections[1]"),
        (lambda: associate([], include_unassigned="yes"), "include_unassigned"),
        (lambda: detection_arrays([None]), "detections[0]"),
        (lambda: fit_track([0.0, math.nan], P3[:2]), "times[1]"),
        (lambda: fit_track(T3, P3[:2]), "positions"),
        (lambda: fit_track(T3, P3, robust=1), "robust"),
        (lambda: fit_track(T3, P3, loss="l2"), "loss"),
        (lambda: fit_track(T3, P3, huber_delta=-1.0), "huber_delta"),
        (lambda: fit_track(T3, P3, gate=0.0), "gate"),
        (lambda: fit_track(T3, P3, solver_options=3), "solver_options"),
        (lambda: _EST.position_at("now"), "t"),
        (lambda: _EST.ray(-1.0), "side"),
        (lambda: _EST.chord(math.inf), "side"),
    ],
)
def test_every_argument_error_is_an_invalid_argument_error_naming_it(call, name):
    with pytest.raises(InvalidArgumentError) as info:
        call()
    assert info.value.argument == name
    assert str(info.value).startswith(f"{name}: ") and ", got " in str(info.value)
