"""The vectorised reference sampler equals the step-by-step integration it replaced, bit for bit.

``_old_sample_pieces`` is a verbatim copy of the loop of
:func:`mpsensor.control.unicycle._sample_pieces` before it was vectorised
(one :func:`unicycle_step` per sample); the tests swap it in and compare
every array of the references on random waypoint lists.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from mpsensor.control import (
    Reference,
    collides,
    collision_safe_reference,
    trajectory_from_waypoints,
    unicycle_step,
)
from mpsensor.control import unicycle as uni
from mpsensor.scenario import Obstacle, Platform, Workspace


def _old_sample_pieces(start, pieces, dt):
    times = [0.0]
    states = [start]
    controls = []
    for duration, pv, pw in pieces:
        n = max(1, math.ceil(duration / dt - 1e-9))
        h = duration / n
        for _ in range(n):
            states.append(unicycle_step(states[-1], (pv, pw), h))
            times.append(times[-1] + h)
            controls.append((pv, pw))
    controls.append((0.0, 0.0))
    return Reference(np.array(times), np.array(states), np.array(controls))


def _same(a: Reference, b: Reference) -> bool:
    return all(
        x.shape == y.shape and np.array_equal(x, y)
        for x, y in ((a.times, b.times), (a.states, b.states), (a.controls, b.controls))
    )


def _both(monkeypatch, fn, *args, **kwargs):
    new = fn(*args, **kwargs)
    with monkeypatch.context() as m:
        m.setattr(uni, "_sample_pieces", _old_sample_pieces)
        old = fn(*args, **kwargs)
    return new, old


def _random_case(rng):
    m = int(rng.integers(1, 9))
    wps = rng.uniform(0.0, 10.0, size=(m, 2))
    if m > 2 and rng.random() < 0.3:
        wps[2] = wps[1]  # a duplicate waypoint
    if m > 2 and rng.random() < 0.2:
        wps[2] = wps[0]  # a reversal
    v_max = float(rng.uniform(0.2, 2.0))
    omega_max = float(rng.uniform(0.3, 4.0))
    dt = float(rng.choice([0.01, 0.05, 0.1, 0.37, 2.0]))
    heading = None if rng.random() < 0.3 else float(rng.uniform(-4.0, 4.0))
    v_ref = None if rng.random() < 0.5 else v_max * float(rng.uniform(0.3, 1.0))
    return wps, v_max, omega_max, dt, heading, v_ref


@pytest.mark.parametrize("seed", range(4))
def test_vectorised_trajectory_is_bit_identical_to_the_loop(monkeypatch, seed):
    rng = np.random.default_rng(seed)
    differ = 0
    for _ in range(50):
        wps, v_max, omega_max, dt, heading, v_ref = _random_case(rng)
        new, old = _both(
            monkeypatch,
            trajectory_from_waypoints,
            wps,
            v_max,
            omega_max,
            dt=dt,
            start_heading=heading,
            v_ref=v_ref,
        )
        differ += not _same(new, old)
    assert differ == 0


def test_vectorised_collision_safe_reference_is_bit_identical(monkeypatch):
    """Both branches: the filleted reference and the segment-by-segment fallback."""
    rng = np.random.default_rng(11)
    ws = Workspace(10.0, [Obstacle([[4, 4], [6, 4], [6, 6], [4, 6]])])
    platform = Platform.square(0.3)
    fallbacks = 0
    for k in range(60):
        pose = np.array([*rng.uniform(0.5, 3.5, 2), rng.uniform(-3.0, 3.0)])
        wps = rng.uniform(0.5, 9.5, size=(int(rng.integers(1, 6)), 2))
        wps = wps[~((wps > 3.8) & (wps < 6.2)).all(axis=1)]
        if len(wps) == 0:
            continue
        if k % 2:
            wps = np.vstack([pose[:2], wps])  # planned from the pose
        plat = platform if k % 3 == 0 else None
        new, old = _both(
            monkeypatch,
            collision_safe_reference,
            pose,
            wps,
            1.0,
            1.5,
            dt=0.1,
            workspace=ws,
            platform=plat,
        )
        assert _same(new, old)
        full = trajectory_from_waypoints(
            np.vstack([pose[:2], wps]), 1.0, 1.5, dt=0.1, start_heading=float(pose[2])
        )
        fallbacks += collides(full, ws, plat)
    assert fallbacks > 0  # the fallback branch was exercised


def test_vectorised_sampler_matches_the_closed_form_arc():
    """An independent check: a quarter circle from the closed-form arc of (2.1)."""
    ref = trajectory_from_waypoints([[0, 0], [2, 0], [2, 2]], 1.0, 2.0, dt=0.01)
    on_arc = np.abs(ref.controls[:-1, 1]) > 0
    assert on_arc.any()
    # the fillet of radius 0.5 around the centre (1.5, 0.5)
    first = int(np.argmax(on_arc))
    last = len(on_arc) - int(np.argmax(on_arc[::-1]))
    arc = ref.states[first : last + 1]
    r = np.hypot(arc[:, 0] - 1.5, arc[:, 1] - 0.5)
    np.testing.assert_allclose(r, 0.5, atol=1e-12)
    np.testing.assert_allclose(ref.states[-1], [2.0, 2.0, math.pi / 2], atol=1e-12)


def _old_collides(reference, workspace, platform=None):
    """Verbatim copy of :func:`collides` before the bounding-box prefilter."""
    side = workspace.side
    obstacles = [o.polygon for o in workspace.obstacles]
    tol = 1e-9 * side
    if platform is None:
        pts = reference.states[:, :2]
        if np.any(pts < -tol) or np.any(pts > side + tol):
            return True
        if not obstacles:
            return False
        inside = shapely.contains_xy(shapely.union_all(obstacles), pts[:, 0], pts[:, 1])
        return bool(np.any(inside))
    verts = platform.placed(reference.states[:, :2], reference.states[:, 2])
    if np.any(verts < -tol) or np.any(verts > side + tol):
        return True
    if not obstacles:
        return False
    polys = shapely.polygons(verts)
    area = shapely.area(shapely.intersection(polys[:, None], np.array(obstacles)[None]))
    return bool(np.any(area > 1e-12 * side**2))


def test_prefiltered_collides_gives_the_unfiltered_answer():
    """Random references against touching obstacles, point robots and footprints,
    a workspace rebuilt each round (the per-workspace index is not stale)."""
    rng = np.random.default_rng(5)
    answers = []
    for k in range(120):
        a, b = rng.uniform(2.0, 5.0, 2)
        ws = Workspace(
            10.0,
            [
                Obstacle([[a, b], [a + 2, b], [a + 2, b + 1], [a, b + 1]]),
                Obstacle([[a + 2, b], [a + 3, b], [a + 3, b + 1], [a + 2, b + 1]]),  # touches
            ],
        )
        wps = rng.uniform(0.2, 9.8, size=(int(rng.integers(2, 5)), 2))
        if k % 4 == 0:  # along the shared edge
            wps = np.array([[a + 2, b - 1.0], [a + 2, b + 0.5]])
        ref = trajectory_from_waypoints(wps, 1.0, 2.0, dt=0.2)
        plat = None if k % 2 else Platform.square(float(rng.uniform(0.05, 0.6)))
        new = collides(ref, ws, plat)
        assert new == _old_collides(ref, ws, plat)
        answers.append(new)
    assert 10 < sum(answers) < 110  # both answers occur


def test_built_references_are_read_only_and_unwrapped():
    # heading -pi + 0.01, then a right turn of about 0.22 rad across the +-pi cut
    ref = trajectory_from_waypoints([[5, 5], [4, 4.99], [3, 5.2]], 1.0, 1.0, dt=0.05)
    for a in (ref.times, ref.states, ref.controls):
        assert not a.flags.writeable
    assert np.all(np.abs(np.diff(ref.states[:, 2])) < math.pi)
    assert ref.states[:, 2].min() < -math.pi  # unwrapped past the cut, not folded back
    with pytest.raises(ValueError):
        ref.states[0, 0] = 1.0


def _old_integrate(state, ref, a, b):
    """Verbatim copy of ``mpsensor.sim.agents.integrate_reference`` before it was vectorised."""
    if ref is None or b <= a or a >= ref.t_end:
        return state, 0.0
    times = ref.times
    cuts = times[(times > a) & (times < b)]
    pts = [a, *cuts.tolist(), b]
    dist = 0.0
    for lo, hi in zip(pts[:-1], pts[1:], strict=True):
        u = ref.sample_controls(lo)
        if u[0] == 0.0 and u[1] == 0.0:
            continue
        state = unicycle_step(state, u, hi - lo)
        dist += abs(float(u[0])) * (hi - lo)
    return state, dist


def test_reference_integrate_is_bit_identical_to_the_step_loop():
    rng = np.random.default_rng(3)
    moved = 0
    for _ in range(300):
        wps, v_max, omega_max, dt, heading, v_ref = _random_case(rng)
        ref = trajectory_from_waypoints(
            wps, v_max, omega_max, dt=dt, start_heading=heading, v_ref=v_ref
        )
        state = ref.states[0] + rng.normal(0.0, 0.1, 3)
        span = ref.t_end + 1.0
        a = float(rng.uniform(-0.5, span))
        # within one sample interval, across a few, beyond the end, or backwards
        b = a + float(rng.choice([1e-3, 0.05, 0.5, 5.0, -0.1])) * float(rng.uniform(0.1, 1.0))
        if rng.random() < 0.2:
            a = float(ref.times[int(rng.integers(len(ref.times)))])  # at a sample
        new, old = ref.integrate(state, a, b), _old_integrate(state, ref, a, b)
        assert np.array_equal(new[0], old[0]) and new[1] == old[1]
        moved += new[1] > 0
    assert moved > 100
