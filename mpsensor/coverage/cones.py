"""Coverage cones (3.4)-(3.6) of the disks from the entry points, ray and chord.

For an entry point :math:`b` the set of headings whose track meets disk
:math:`i` is an interval: centred on the direction of :math:`p_i - b` (via
``atan2``, erratum A1) with half-opening :math:`\\arcsin(r_i / \\lVert p_i
- b\\rVert)` for a ray, the directions to :math:`\\mathcal D_i \\cap
\\mathcal S` for a chord; clipped to the inward half-circle (A3); every
inward heading when :math:`b` lies in the closed disk (A2).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mpsensor._validation import check_choice, check_points, check_positive, check_radii, fail
from mpsensor.coverage.intercepts import _side_line
from mpsensor.geometry import SQUARE_SIDES
from mpsensor.scenario import TrackGeometry

__all__ = ["INSIDE_RTOL", "coverage_cones"]

#: Relative tolerance of the "entry point inside the closed disk" test, so
#: that points on a circle computed in floating point count as on it.  The
#: test is a tie where the value jumps: an entry point inside the disk of a
#: centre on its side of S is covered for every inward heading (A2), one just
#: outside for half of them.  Sensors placed on the boundary of S (layout
#: "theorem") put entry points exactly on circles; 1e-9 keeps them on the
#: circle when the inputs move by 1e-12 relative (issue 25; 1e-12 did not).
INSIDE_RTOL = 1e-9


def _to_frame(points: np.ndarray, normals: np.ndarray, centres: np.ndarray):
    """Components of ``centres - points`` along the inward normal and its left
    perpendicular.  ``points``/``normals`` (n_b, 2), ``centres`` (n_b|1, N, 2)."""
    vx = centres[..., 0] - points[:, None, 0]
    vy = centres[..., 1] - points[:, None, 1]
    nx = normals[:, None, 0]
    ny = normals[:, None, 1]
    # vx * nx + vy * ny and vy * nx - vx * ny, the same operations in place
    # (large temporaries cost page faults: measured 1.7x on 400 x 232 cones)
    vn = vx * nx
    tmp = vy * ny
    vn += tmp
    vt = np.multiply(vy, nx, out=vy)
    vt -= np.multiply(vx, ny, out=tmp)
    return vn, vt


def _angles_in_frame(points, normals, pts):
    """Angle relative to the inward normal of ``pts - points``; pts (n_b, N, C, 2)."""
    vx = pts[..., 0] - points[:, None, None, 0]
    vy = pts[..., 1] - points[:, None, None, 1]
    nx = normals[:, None, None, 0]
    ny = normals[:, None, None, 1]
    return np.arctan2(vy * nx - vx * ny, vx * nx + vy * ny)


def _cone_angles(
    points: np.ndarray,
    normals: np.ndarray,
    centres: np.ndarray,
    radii: np.ndarray,
    side: float,
    geometry: str,
) -> tuple[np.ndarray, np.ndarray]:
    """Clipped coverage cones as angle intervals relative to the inward normal.

    Parameters
    ----------
    points, normals : ndarray, shape (n_b, 2)
    centres : ndarray, shape (n_b, N, 2) or (1, N, 2)
    radii : ndarray, shape (N,) or (n_b, N)
    side : float
    geometry : {"ray", "chord"}

    Returns
    -------
    lo, hi : ndarray, shape (n_b, N)
        Interval endpoints in ``[-pi/2, pi/2]``; an empty cone has ``lo == hi``.
    """
    half = math.pi / 2
    vn, vt = _to_frame(points, normals, centres)
    # sqrt(vn * vn + vt * vt) (hypot is ~15x slower here); the buffers are
    # reused below, each once its value is no longer needed
    d = vn * vn
    tmp = np.multiply(vt, vt)
    d += tmp
    np.sqrt(d, out=d)
    inside = d <= radii * (1.0 + INSIDE_RTOL)
    if geometry == "ray":
        phi = np.arctan2(vt, vn, out=vt)
        with np.errstate(divide="ignore"):
            alpha = np.divide(radii, d, out=vn)
        np.minimum(alpha, 1.0, out=alpha)
        np.arcsin(alpha, out=alpha)
        lo = np.subtract(phi, alpha, out=tmp)
        np.maximum(lo, -half, out=lo)
        hi = np.add(phi, alpha, out=phi)
        np.minimum(hi, half, out=hi)
    else:
        lo, hi = _chord_cone_angles(points, normals, centres, radii, side, d)
    np.minimum(lo, hi, out=lo)  # an empty cone becomes lo == hi
    lo[inside] = -half
    hi[inside] = half
    return lo, hi


def _in_square(pts, side, tol):
    """Which candidate points ``pts`` (..., 2) exist (finite) and lie in S = [0,
    side]^2 to ``tol``."""
    return (
        np.isfinite(pts).all(axis=-1)
        & (pts[..., 0] >= -tol)
        & (pts[..., 0] <= side + tol)
        & (pts[..., 1] >= -tol)
        & (pts[..., 1] <= side + tol)
    )


def _cone_extremes(points, normals, pts, valid):
    """[min, max] of the angles of the ``valid`` candidate points ``pts`` (n_b, N,
    C, 2) in each entry point's frame, clipped to [-pi/2, pi/2]; (0, 0) where
    no candidate is valid (an empty cone)."""
    ang = _angles_in_frame(points, normals, np.where(valid[..., None], pts, 0.0))
    ang = np.clip(ang, -math.pi / 2, math.pi / 2)
    lo = np.where(valid, ang, np.inf).min(axis=2)
    hi = np.where(valid, ang, -np.inf).max(axis=2)
    none = ~valid.any(axis=2)
    lo = np.where(none, 0.0, lo)
    hi = np.where(none, 0.0, hi)
    return lo, hi


def _tangent_points(points, centres, r, d):
    """The two tangent points of each circle from ``b``, b + sqrt(d^2 - r^2) *
    direction(phi +- alpha): a list of two (n_b, N, 2) arrays (NaN where d = 0:
    b is inside the disk, which the callers treat apart)."""
    px, py = centres[..., 0], centres[..., 1]
    bx = points[:, None, 0]
    by = points[:, None, 1]
    vx, vy = px - bx, py - by
    out = []
    with np.errstate(divide="ignore", invalid="ignore"):
        sin_a = np.minimum(r / d, 1.0)
        cos_a = np.sqrt(1.0 - sin_a**2)
        ux, uy = vx / d, vy / d
        t = d * cos_a
        for sgn in (1.0, -1.0):
            dx = ux * cos_a - sgn * uy * sin_a
            dy = uy * cos_a + sgn * ux * sin_a
            out.append(np.stack([bx + t * dx, by + t * dy], axis=-1))
    return out


def _chord_candidates(points, centres, radii, side, d, *, jacobian=False):
    """Candidate extreme points of the directions from ``b`` to ``D_i ∩ S``.

    Tangent points of the circle from ``b`` (2), circle / side-line
    intersections (8) and corners of S inside the disk (4): ``pts`` (n_b, N,
    14, 2), NaN where a candidate does not exist, and ``valid`` (n_b, N, 14),
    the candidates that exist and lie in S.  ``centres`` (n_b, N, 2), ``d``
    (n_b, N) the distances from ``b``.  With ``jacobian``, also the
    derivatives d pt / d p (n_b, N, 2, 2) of the 8 side intersections (for
    :func:`_chord_cone_jacobian`; the tangent points' angles have their own
    closed form and corners do not move), else an empty list.
    """
    r = np.broadcast_to(radii, centres.shape[:2])
    px, py = centres[..., 0], centres[..., 1]
    tol = 1e-12 * side
    cands, side_jac = _tangent_points(points, centres, r, d), []
    # Circle / side-line intersections.
    for s_index in range(len(SQUARE_SIDES)):
        axis, value = _side_line(s_index, side)
        c_axis = centres[..., axis]
        c_other = centres[..., 1 - axis]
        with np.errstate(invalid="ignore", divide="ignore"):
            h = np.sqrt(r**2 - (c_axis - value) ** 2)
            dh = -(c_axis - value) / h if jacobian else None  # d h / d p_axis
        for sgn in (1.0, -1.0):
            pt = np.empty(centres.shape)
            pt[..., axis] = value
            pt[..., 1 - axis] = c_other + sgn * h
            cands.append(pt)
            if jacobian:
                dpt = np.zeros(centres.shape + (2,))  # d pt[j] / d p[m]: (..., j, m)
                dpt[..., 1 - axis, 1 - axis] = 1.0
                dpt[..., 1 - axis, axis] = sgn * dh
                side_jac.append(dpt)
    # Corners of S inside the disk.
    for cx, cy in ((0.0, 0.0), (side, 0.0), (side, side), (0.0, side)):
        pt = np.empty(centres.shape)
        pt[..., 0] = cx
        pt[..., 1] = cy
        ok = np.hypot(px - cx, py - cy) <= r * (1.0 + INSIDE_RTOL)
        pt[~ok] = np.nan
        cands.append(pt)
    pts = np.stack(cands, axis=2)  # (n_b, N, 14, 2)
    valid = _in_square(pts, side, tol)
    return pts, valid, side_jac


def _chord_cone_angles(points, normals, centres, radii, side, d):
    """Directions from ``b`` to the convex set ``D_i ∩ S`` (``geometry="chord"``).

    The extreme directions are attained at tangent points of the circle that
    lie in S, at intersections of the circle with the sides of S, or at corners
    of S inside the disk (:func:`_chord_candidates`); the interval is [min,
    max] of their angles.
    """
    n_b = points.shape[0]
    centres = np.broadcast_to(centres, (n_b, centres.shape[1], 2))
    pts, valid, _ = _chord_candidates(points, centres, radii, side, d)
    return _cone_extremes(points, normals, pts, valid)


def _cones(points, normals, centres, radii, problem: Any):
    """Cones in the model's heading coordinate: angle (paper) or sine (isotropic),
    with the side, geometry and model of ``problem`` (a CoverageProblem)."""
    lo, hi = _cone_angles(points, normals, centres, radii, problem.side, problem.geometry)
    if problem.model == "isotropic":
        return np.sin(lo), np.sin(hi)
    return lo, hi


def coverage_cones(
    points: np.ndarray,
    normals: np.ndarray,
    positions: np.ndarray,
    radii: float | np.ndarray,
    *,
    side: float,
    geometry: TrackGeometry | str = TrackGeometry.RAY,
) -> tuple[np.ndarray, np.ndarray]:
    """Coverage cones (3.4)-(3.6) of every disk from every entry point.

    Parameters
    ----------
    points : array_like, shape (n_b, 2)
        Entry points on the perimeter (e.g. ``boundary_intercepts(...).points``).
    normals : array_like, shape (n_b, 2)
        Inward unit normals at the entry points.
    positions : array_like, shape (N, 2)
        Disk centres, metres.
    radii : float or array_like, shape (N,)
        Disk radii, metres.
    side : float
        Side of S (needed by ``geometry="chord"``).
    geometry : {"ray", "chord"}

    Returns
    -------
    lo, hi : ndarray, shape (n_b, N)
        Heading intervals ``[lo, hi]`` in radians *relative to the inward
        normal*, within ``[-pi/2, pi/2]`` (clipped, erratum A3; the full
        interval when the entry point lies in the closed disk, A2; an empty
        cone has ``lo == hi``).  The k-coverage cone of a family of disks
        (Prop. 3.5) is ``[max lo, min hi]`` over the family.
    """
    points = check_points("points", points)
    normals = check_points("normals", normals, n=points.shape[0])
    norms = np.linalg.norm(normals, axis=1)
    if not np.allclose(norms, 1.0, rtol=0, atol=1e-9):
        i = int(np.argmax(np.abs(norms - 1.0)))
        fail(f"normals[{i}]", "must be a unit vector", normals[i].tolist())
    positions = check_points("positions", positions)
    radii = check_radii("radii", radii, positions.shape[0])
    side = check_positive("side", side)
    geometry = check_choice("geometry", geometry, TrackGeometry)
    return _cone_angles(points, normals, positions[None], radii, side, geometry)


_CORNERS = ((0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0))  # times the side


def _present_candidates(centres: np.ndarray, radii: np.ndarray, side: float) -> np.ndarray:
    """Which of the side-line intersections (4 sides) and corners (4) of
    :func:`_chord_candidates` exist, per disk: (N, 8) bools, by the same
    expressions (``centres`` (N, 2), ``radii`` (N,)).  They depend on the
    disk only, not on the entry point; the two tangent points always enter."""
    out = np.zeros((len(centres), 8), dtype=bool)
    with np.errstate(invalid="ignore"):
        for s_index in range(len(SQUARE_SIDES)):
            axis, value = _side_line(s_index, side)
            out[:, s_index] = ~np.isnan(np.sqrt(radii**2 - (centres[:, axis] - value) ** 2))
    for c, (fx, fy) in enumerate(_CORNERS):
        cx, cy = fx * side, fy * side
        ok = np.hypot(centres[:, 0] - cx, centres[:, 1] - cy) <= radii * (1.0 + INSIDE_RTOL)
        out[:, 4 + c] = ok
    return out


def _chord_cone_angles_of(points, normals, centres, radii, side, d, present):
    """:func:`_chord_cone_angles` of disks that share the pattern ``present``
    (8 bools, :func:`_present_candidates`): the same expressions on the two
    tangent points and the present candidates only.  The absent ones are NaN
    (invalid) in :func:`_chord_candidates` for every entry point, and the
    min / max of the valid angles is exact in any order: bit-identical."""
    r = np.broadcast_to(radii, centres.shape[:2])
    tol = 1e-12 * side
    cands = _tangent_points(points, centres, r, d)
    shape = (points.shape[0], centres.shape[1], 2)
    for s_index in range(len(SQUARE_SIDES)):
        if not present[s_index]:
            continue
        axis, value = _side_line(s_index, side)
        c_axis = np.broadcast_to(centres[..., axis], shape[:2])
        c_other = np.broadcast_to(centres[..., 1 - axis], shape[:2])
        with np.errstate(invalid="ignore"):
            h = np.sqrt(r**2 - (c_axis - value) ** 2)
        for sgn in (1.0, -1.0):
            pt = np.empty(shape)
            pt[..., axis] = value
            pt[..., 1 - axis] = c_other + sgn * h
            cands.append(pt)
    for c, (fx, fy) in enumerate(_CORNERS):
        if present[4 + c]:
            pt = np.empty(shape)
            pt[..., 0] = fx * side
            pt[..., 1] = fy * side
            cands.append(pt)
    pts = np.stack(cands, axis=2)  # (n_b, N, C, 2)
    valid = _in_square(pts, side, tol)
    return _cone_extremes(points, normals, pts, valid)


def _split_chord_cone_angles(points, normals, centres, radii, side, d):
    """:func:`_chord_cone_angles`, the disks grouped by which candidates exist
    (:func:`_present_candidates`) and each group through
    :func:`_chord_cone_angles_of`: bit-identical, 2-7x less work (a disk
    inside S has 2 candidates of 14, one across a side 4).  ``centres``
    (1, N, 2), ``radii`` (N,)."""
    present = _present_candidates(centres[0], radii, side)
    patterns, group = np.unique(present, axis=0, return_inverse=True)
    group = np.asarray(group).reshape(-1)
    lo = np.empty(d.shape)
    hi = np.empty(d.shape)
    for g, pattern in enumerate(patterns):
        cols = np.flatnonzero(group == g)
        lo[:, cols], hi[:, cols] = _chord_cone_angles_of(
            points, normals, centres[:, cols], radii[cols], side, d[:, cols], pattern
        )
    return lo, hi


def _cones_split(points, normals, centres, radii, problem: Any):
    """:func:`_cones` (bit-identical) with the chord cones of the disks inside S
    from their two tangent points only (:func:`_split_chord_cone_angles`).
    ``centres`` (1, N, 2), ``radii`` (N,); used by the gain (3.11) of
    :mod:`mpsensor.coverage.gains`."""
    radii = np.asarray(radii, dtype=float)
    if problem.geometry != "chord" or centres.shape[0] != 1 or radii.ndim != 1:
        return _cones(points, normals, centres, radii, problem)
    half = math.pi / 2
    vn, vt = _to_frame(points, normals, centres)
    d = np.sqrt(vn * vn + vt * vt)
    inside = d <= radii * (1.0 + INSIDE_RTOL)
    lo, hi = _split_chord_cone_angles(points, normals, centres, radii, problem.side, d)
    np.minimum(lo, hi, out=lo)  # an empty cone becomes lo == hi
    lo[inside] = -half
    hi[inside] = half
    if problem.model == "isotropic":
        return np.sin(lo), np.sin(hi)
    return lo, hi
