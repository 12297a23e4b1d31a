"""Tests of issue 23: the chord cones of the gain (3.11) from the candidates
that exist only (``mpsensor.coverage.cones._split_chord_cone_angles``).

The reference is the unchanged ``_chord_cone_angles`` (all 14 candidate
points per disk); the split path must give the same bits, and the gains and
refined placements built on it the same bits as with the reference cones.
The gain is also checked against ``track_coverage`` (an independent sum).
"""

from __future__ import annotations

import numpy as np
import pytest

from mpsensor.coverage import cones, gains
from mpsensor.coverage.intercepts import boundary_intercepts
from mpsensor.placement import PlacementProblem, refine_exact
from mpsensor.scenario import Obstacle, Workspace

SIDE = 12.0


def _bits(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a, dtype=float).tobytes()


def _disks(rng: np.random.Generator, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Centres (1, m, 2) and radii (m,): inside S, across sides and corners,
    outside S, tangent to a side (h = 0) and holding the whole square."""
    centres = rng.uniform(-3.0, SIDE + 3.0, size=(1, m, 2))
    radii = rng.uniform(0.1, 4.0, size=m)
    q = m // 5
    centres[0, :q, 0] = rng.choice([0.0, SIDE, 1.8, SIDE - 1.8], q)  # on / tangent to sides
    radii[:q] = 1.8
    radii[q : 2 * q] = 20.0  # holds every corner
    return centres, radii


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_split_chord_cones_are_bit_identical(seed):
    ib = boundary_intercepts(SIDE, 0.3)
    rng = np.random.default_rng(seed)
    for m in (1, 2, 7, 150):
        centres, radii = _disks(rng, m)
        vn, vt = cones._to_frame(ib.points, ib.normals, centres)
        d = np.sqrt(vn * vn + vt * vt)
        ref = cones._chord_cone_angles(ib.points, ib.normals, centres, radii, SIDE, d)
        new = cones._split_chord_cone_angles(ib.points, ib.normals, centres, radii, SIDE, d)
        assert _bits(new[0]) == _bits(ref[0]) and _bits(new[1]) == _bits(ref[1])


def test_present_candidates_match_the_full_candidate_set():
    """A candidate the pattern calls absent is NaN for every entry point."""
    ib = boundary_intercepts(SIDE, 0.5)
    centres, radii = _disks(np.random.default_rng(5), 60)
    vn, vt = cones._to_frame(ib.points, ib.normals, centres)
    d = np.sqrt(vn * vn + vt * vt)
    full = np.broadcast_to(centres, (len(ib.points), 60, 2))
    pts, _, _ = cones._chord_candidates(ib.points, full, radii, SIDE, d)
    exists = np.isfinite(pts).all(axis=-1)  # (n_b, N, 14)
    present = cones._present_candidates(centres[0], radii, SIDE)
    side_points = exists[:, :, 2:10].reshape(len(ib.points), 60, 4, 2).any(axis=(0, 3))
    assert np.array_equal(side_points, present[:, :4])
    assert np.array_equal(exists[:, :, 10:].any(axis=0), present[:, 4:])


def _problem(model: str) -> PlacementProblem:
    return PlacementProblem(
        Workspace(SIDE, [Obstacle([[4.0, 4.0], [8.0, 4.0], [6.0, 7.0]])]),
        (1.8,) * 5,
        2,
        boundary_step=0.3,
        model=model,
        geometry="chord",
    )


@pytest.mark.parametrize("model", ["isotropic", "paper"])
def test_gain_on_split_cones_is_bit_identical_and_exact(model, monkeypatch):
    problem = _problem(model)
    cover = problem.coverage_problem
    x = np.array([[1.0, 1.5], [10.9, 6.0], [6.0, 10.5], [2.5, 9.0], [9.0, 2.0]])
    cand = np.concatenate(
        [x[0] + np.random.default_rng(1).normal(0, 0.8, (40, 2)), [[0.0, 0.0], [SIDE, 5.0]]]
    )
    new = cover.gain(x, 0, cand)
    with monkeypatch.context() as m:
        m.setattr(gains, "_cones_split", cones._cones)
        ref = cover.gain(x, 0, cand)
    assert _bits(new) == _bits(ref)
    base = cover.value(x)
    for j in (0, 17, 40, 41):
        y = x.copy()
        y[0] = cand[j]
        assert new[j] == pytest.approx(cover.value(y) - base, abs=1e-12)


def test_refinement_on_split_cones_is_bit_identical(monkeypatch):
    problem = _problem("isotropic")
    x = np.array([[2.0, 2.0], [10.0, 3.0], [6.0, 10.0], [2.0, 9.0], [9.5, 9.5]])
    new = refine_exact(problem, x, global_moves=False, max_evaluations=40)
    with monkeypatch.context() as m:
        m.setattr(gains, "_cones_split", cones._cones)
        ref = refine_exact(problem, x, global_moves=False, max_evaluations=40)
    assert new.evaluations > new.gradient_steps + 1  # compass sweeps ran on the split cones
    assert _bits(new.positions) == _bits(ref.positions)
    assert new.objective == ref.objective
