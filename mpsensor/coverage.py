r"""Track coverage :math:`P_S^k(\mathcal X)` (sec. 3.1, Theorem 3.6) and its gains.

The probability that a straight target track is detected by at least ``k``
sensors of a network of disks :math:`\mathcal D(p_i, r_i)` in the square
:math:`\mathcal S = [0, L]^2`.

Track model
    ``"paper"`` (default, sec. 3.1 / App. B): the entry point :math:`b` is
    uniform on the perimeter and the heading uniform on the inward
    half-circle, i.e. the angle :math:`\theta'` between the heading and the
    inward normal is uniform on :math:`(-\pi/2, \pi/2)`.
    ``"isotropic"``: the motion-invariant line measure; the entry point is
    uniform on the perimeter and :math:`\sin\theta'` is uniform on
    :math:`(-1, 1)` (density :math:`\cos\theta'/2`).  By Crofton's formula a
    line meeting :math:`\mathcal S` meets a disk inside it with probability
    :math:`2\pi r / 4L`.
Track geometry
    ``"ray"`` (default, the paper's cones): the half-line from the entry
    point; ``"chord"``: the segment inside :math:`\mathcal S`, which counts
    disk :math:`i` only if it meets :math:`\mathcal D_i \cap \mathcal S`.
    They differ only for disks that stick out of :math:`\mathcal S` (a ray
    continues past the far side, so under ``"ray"`` even a disk wholly outside
    S can be hit; positions are not required to lie in S).

For an entry point :math:`b` the set of headings whose track meets disk
:math:`i` is an interval, the *coverage cone* (3.4)-(3.6): centred on the
direction of :math:`p_i - b` (via ``atan2``, erratum A1) with half-opening
:math:`\arcsin(r_i / \lVert p_i - b\rVert)`, clipped to the inward
half-circle (A3); if :math:`b` lies in the closed disk every inward heading
counts (A2).  The *k-coverage measure* at :math:`b` is the measure of the
headings that lie in at least ``k`` cones; it is computed by sorting the
:math:`2N` endpoints (Klee's measure, ``method="sweep"``), which equals the
union of the :math:`\binom Nk` k-subset cones of App. D
(``method="cone_union"``) and the inclusion-exclusion of (3.10)
(``method="inclusion_exclusion"``, errata A1-A3 fixed); the last two are slow
reference implementations.

Discretization of (3.10) with step ``boundary_step`` :math:`= \delta b`
(docs/DESIGN.md sec. 2, erratum A5): each corner is used exactly once, the left
side at :math:`y = l\,\delta b`, the bottom at :math:`x = l\,\delta b`
(frame :math:`F_S`), the right side at :math:`y = L - l\,\delta b` and the
top at :math:`x = L - l\,\delta b` (frame :math:`F'_S`), with
:math:`l = 1..L/\delta b` on the left and right and
:math:`l = 0..L/\delta b - 1` on the bottom and top, weight
:math:`\delta b / (4 \pi L)`.  Total coverage then gives exactly 1 and the
value is exactly invariant under the 180-degree rotation of the square.
``boundary_step=None`` gives the :math:`\delta b \to 0` limit by adaptive
quadrature along each side.

Coverage settings
    The evaluators take the settings in one of two forms, never both: the
    keywords ``boundary_step``, ``model``, ``geometry`` (as above:
    ``boundary_step=None`` is the :math:`\delta b \to 0` limit), or one
    :class:`~mpsensor.scenario.CoverageSettings` record, ``coverage=``, such
    as :attr:`mpsensor.scenario.Scenario.coverage`.  A record's
    ``boundary_step=None`` means ``side / 100``
    (:func:`~mpsensor.scenario.resolve_boundary_step`, as for a scenario);
    the limit is reached only through the keyword form.  The vocabularies
    are :class:`~mpsensor.scenario.CoverageModel` and
    :class:`~mpsensor.scenario.TrackGeometry` and :class:`CoverageMethod`.

This module is longer than 600 lines because it is one computation: the
cones, their three k-coverage measures, the discretized and limit integrals,
the gain table and the Monte Carlo check share their private helpers, and
no part is used without the others.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum
from itertools import combinations
from typing import Any, NamedTuple

import numpy as np
from scipy import integrate

from mpsensor._validation import (
    check_choice,
    check_instance,
    check_int,
    check_points,
    check_positive,
    check_radii,
    check_rng,
    fail,
)
from mpsensor.errors import MISSING
from mpsensor.geometry import INWARD_NORMALS, SQUARE_SIDES, ray_exit
from mpsensor.scenario import (
    CoverageModel,
    CoverageSettings,
    Scenario,
    TrackGeometry,
    resolve_boundary_step,
)

__all__ = [
    "METHODS",
    "BoundaryIntercepts",
    "CoverageMethod",
    "CoverageModel",
    "CoverageProfile",
    "CoverageGradient",
    "CoverageReport",
    "CoverageSettings",
    "MonteCarloEstimate",
    "TrackGeometry",
    "boundary_intercepts",
    "coverage_cones",
    "coverage_gain",
    "coverage_profile",
    "coverage_report",
    "track_coverage",
    "track_coverage_gradient",
    "track_coverage_montecarlo",
]


class CoverageMethod(StrEnum):
    """How the k-coverage measure at an entry point is computed."""

    SWEEP = "sweep"
    """Klee's sweep over the 2N cone endpoints, O(N log N) (fast)."""
    CONE_UNION = "cone_union"
    """The union of the C(N, k) k-subset cones of App. D (slow reference)."""
    INCLUSION_EXCLUSION = "inclusion_exclusion"
    """The literal inclusion-exclusion of (3.10) (tiny N only)."""

    def __str__(self) -> str:
        return self.value


#: Values of :class:`CoverageMethod`.
METHODS: tuple[str, ...] = tuple(m.value for m in CoverageMethod)

#: Relative tolerance of the "entry point inside the closed disk" test, so
#: that points on a circle computed in floating point count as on it.
INSIDE_RTOL = 1e-12

#: Largest number of k-subsets for ``method="inclusion_exclusion"`` (the
#: literal formula has 2**m - 1 terms, erratum A6).
MAX_INCLUSION_EXCLUSION_SUBSETS = 20

# The line of each side of geometry.SQUARE_SIDES: the coordinate fixed on it
# (0: x, 1: y) and whether it is fixed at L (else at 0).
_SIDE_LINES = {"left": (0, False), "bottom": (1, False), "right": (0, True), "top": (1, True)}


def _side_line(s_index: int, side: float) -> tuple[int, float]:
    """``(axis, value)`` of side ``SQUARE_SIDES[s_index]``: the line ``x[axis] = value``."""
    axis, far = _SIDE_LINES[SQUARE_SIDES[s_index]]
    return axis, side if far else 0.0


# --------------------------------------------------------------------------
# Boundary discretization
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class BoundaryIntercepts:
    """Entry points of the discretized perimeter (corner rule of docs/DESIGN.md).

    Attributes
    ----------
    points : ndarray, shape (n_b, 2)
        Entry points :math:`b` on the perimeter, metres.  ``n_b = 4 L / db``.
    normals : ndarray, shape (n_b, 2)
        Inward unit normal of the side each point belongs to.
    side_index : ndarray of int, shape (n_b,)
        Index into :data:`mpsensor.geometry.SQUARE_SIDES`: 0 left
        (:math:`x = 0`), 1 bottom, 2 right, 3 top.
    weight : float
        Probability weight of one intercept, ``db / (4 L) = 1 / n_b``; the
        coverage is ``sum(fraction) / n_b``.
    """

    points: np.ndarray
    normals: np.ndarray
    side_index: np.ndarray
    weight: float


#: Largest number of boundary steps per side (memory: 4 intercepts a step).
MAX_STEPS_PER_SIDE = 2_500_000


def _steps_per_side(side: float, boundary_step: float) -> int:
    ratio = side / boundary_step
    if not ratio <= MAX_STEPS_PER_SIDE:
        fail(
            "boundary_step",
            f"must be >= side / {MAX_STEPS_PER_SIDE:,} (side = {side!r}: at most "
            f"{MAX_STEPS_PER_SIDE:,} steps per side)",
            boundary_step,
        )
    n = round(ratio)
    if n < 1 or abs(side / boundary_step - n) > 1e-9 * max(1.0, side / boundary_step):
        fail(
            "boundary_step",
            f"must divide side={side!r} into an integer number of steps",
            boundary_step,
        )
    return n


def boundary_intercepts(side: float, boundary_step: float) -> BoundaryIntercepts:
    """Discretize the perimeter of ``[0, side]^2`` with step ``boundary_step``.

    Parameters
    ----------
    side : float
        Side length :math:`L` of the square, metres.
    boundary_step : float
        Step :math:`\\delta b`, metres; must divide ``side``.

    Returns
    -------
    BoundaryIntercepts
        ``4 * side / boundary_step`` intercepts, each corner exactly once.
    """
    side = check_positive("side", side)
    boundary_step = check_positive("boundary_step", boundary_step)
    n = _steps_per_side(side, boundary_step)
    db = side / n
    up = np.arange(1, n + 1) * db  # l = 1..n
    across = np.arange(0, n) * db  # l = 0..n-1
    zeros = np.zeros(n)
    full = np.full(n, side)
    points = np.concatenate(  # the sides in the order of geometry.SQUARE_SIDES
        [
            np.column_stack([zeros, up]),  # left:   (0, l db)
            np.column_stack([across, zeros]),  # bottom: (l db, 0)
            np.column_stack([full, side - up]),  # right:  (L, L - l db)
            np.column_stack([side - across, full]),  # top:    (L - l db, L)
        ]
    )
    side_index = np.repeat(np.arange(4), n)
    return BoundaryIntercepts(points, INWARD_NORMALS[side_index], side_index, db / (4.0 * side))


# --------------------------------------------------------------------------
# Coverage cones
# --------------------------------------------------------------------------


def _half_range(model: str) -> float:
    """Half-length of the heading coordinate: pi/2 (angle) or 1 (sine)."""
    return math.pi / 2 if model == "paper" else 1.0


def _to_frame(points: np.ndarray, normals: np.ndarray, centres: np.ndarray):
    """Components of ``centres - points`` along the inward normal and its left
    perpendicular.  ``points``/``normals`` (n_b, 2), ``centres`` (n_b|1, N, 2)."""
    vx = centres[..., 0] - points[:, None, 0]
    vy = centres[..., 1] - points[:, None, 1]
    nx = normals[:, None, 0]
    ny = normals[:, None, 1]
    return vx * nx + vy * ny, vy * nx - vx * ny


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
    d = np.sqrt(vn * vn + vt * vt)  # (hypot is ~15x slower here)
    inside = d <= radii * (1.0 + INSIDE_RTOL)
    if geometry == "ray":
        phi = np.arctan2(vt, vn)
        with np.errstate(divide="ignore"):
            alpha = np.divide(radii, d)
        np.minimum(alpha, 1.0, out=alpha)
        np.arcsin(alpha, out=alpha)
        lo = np.subtract(phi, alpha)
        np.maximum(lo, -half, out=lo)
        hi = np.add(phi, alpha, out=phi)
        np.minimum(hi, half, out=hi)
    else:
        lo, hi = _chord_cone_angles(points, normals, centres, radii, side, d)
    np.minimum(lo, hi, out=lo)  # an empty cone becomes lo == hi
    lo[inside] = -half
    hi[inside] = half
    return lo, hi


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
    cands, side_jac = [], []
    # Tangent points from b: b + sqrt(d^2 - r^2) * direction(phi +- alpha).
    bx = points[:, None, 0]
    by = points[:, None, 1]
    vx, vy = px - bx, py - by
    with np.errstate(divide="ignore", invalid="ignore"):  # d = 0: b is inside anyway
        sin_a = np.minimum(r / d, 1.0)
        cos_a = np.sqrt(1.0 - sin_a**2)
        ux, uy = vx / d, vy / d
        t = d * cos_a
        for sgn in (1.0, -1.0):
            dx = ux * cos_a - sgn * uy * sin_a
            dy = uy * cos_a + sgn * ux * sin_a
            cands.append(np.stack([bx + t * dx, by + t * dy], axis=-1))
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
    valid = (
        np.isfinite(pts).all(axis=-1)
        & (pts[..., 0] >= -tol)
        & (pts[..., 0] <= side + tol)
        & (pts[..., 1] >= -tol)
        & (pts[..., 1] <= side + tol)
    )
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
    ang = _angles_in_frame(points, normals, np.where(valid[..., None], pts, 0.0))
    ang = np.clip(ang, -math.pi / 2, math.pi / 2)
    lo = np.where(valid, ang, np.inf).min(axis=2)
    hi = np.where(valid, ang, -np.inf).max(axis=2)
    none = ~valid.any(axis=2)
    lo = np.where(none, 0.0, lo)
    hi = np.where(none, 0.0, hi)
    return lo, hi


def _cones(points, normals, centres, radii, ev: _Evaluation):
    """Cones in the model's heading coordinate: angle (paper) or sine (isotropic),
    with the side, geometry and model of ``ev``."""
    lo, hi = _cone_angles(points, normals, centres, radii, ev.side, ev.geometry)
    if ev.model == "isotropic":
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


# --------------------------------------------------------------------------
# k-coverage measure at each intercept
# --------------------------------------------------------------------------


def _sweep_measure(lo: np.ndarray, hi: np.ndarray, k: int) -> np.ndarray:
    """Measure of the points covered by >= k intervals, per row (Klee's sweep)."""
    n = lo.shape[1]
    if k > n:
        return np.zeros(lo.shape[0])
    ends = np.concatenate([lo, hi], axis=1)
    order = np.argsort(ends, axis=1)
    ends = np.take_along_axis(ends, order, axis=1)
    count = np.cumsum(np.where(order < n, 1, -1), axis=1)[:, :-1]
    return np.sum(np.diff(ends, axis=1) * (count >= k), axis=1)


def _union_length(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Length of the union of intervals per row (Klee 1977: sort and merge)."""
    order = np.argsort(lo, axis=1)
    lo = np.take_along_axis(lo, order, axis=1)
    hi = np.take_along_axis(hi, order, axis=1)
    reach = np.maximum.accumulate(hi, axis=1)
    prev = np.concatenate([np.full((lo.shape[0], 1), -np.inf), reach[:, :-1]], axis=1)
    return np.sum(np.maximum(hi - np.maximum(lo, prev), 0.0), axis=1)


def _cone_union_measure(lo: np.ndarray, hi: np.ndarray, k: int) -> np.ndarray:
    """App. D: union of the C(N, k) k-subset cones (D.1), each the intersection
    of k cones (Prop. 3.5), measured by Klee's algorithm.  Slow reference."""
    n = lo.shape[1]
    if k > n:
        return np.zeros(lo.shape[0])
    subsets = np.array(list(combinations(range(n), k)), dtype=np.intp)
    out = np.empty(lo.shape[0])
    rows = max(1, 2_000_000 // (len(subsets) * k))
    for s in range(0, lo.shape[0], rows):
        lo_k = lo[s : s + rows][:, subsets].max(axis=2)
        hi_k = hi[s : s + rows][:, subsets].min(axis=2)
        hi_k = np.maximum(hi_k, lo_k)  # empty k-coverage cone
        out[s : s + rows] = _union_length(lo_k, hi_k)
    return out


def _inclusion_exclusion_measure(lo: np.ndarray, hi: np.ndarray, k: int) -> np.ndarray:
    """Eq. (3.10)/(B.3) literally: sum over all non-empty collections J of
    k-subsets of (-1)^(|J|+1) psi(union of J), psi the opening angle of the
    p-coverage cone of the union (Prop. 3.5).  Terms with the same union are
    grouped (same value); 2**C(N,k) - 1 terms, tiny N only."""
    n = lo.shape[1]
    if k > n:
        return np.zeros(lo.shape[0])
    subsets = list(combinations(range(n), k))
    m = len(subsets)
    if m > MAX_INCLUSION_EXCLUSION_SUBSETS:
        fail(
            "method",
            f"'inclusion_exclusion' needs C(N, k) <= {MAX_INCLUSION_EXCLUSION_SUBSETS} "
            f"(it has 2**C(N, k) - 1 terms, here C({n}, {k}) = {m}; use method='sweep')",
            "inclusion_exclusion",
        )
    masks = np.array([sum(1 << i for i in s) for s in subsets], dtype=np.int64)
    union = np.zeros(1, dtype=np.int64)
    sign = np.full(1, -1, dtype=np.int64)  # (-1)^(|J|+1) for J empty: -1
    for j in range(m):  # collections as bit patterns, built by doubling
        union = np.concatenate([union, union | masks[j]])
        sign = np.concatenate([sign, -sign])
    union, sign = union[1:], sign[1:]
    distinct, inverse = np.unique(union, return_inverse=True)
    coef = np.zeros(len(distinct), dtype=np.int64)
    np.add.at(coef, inverse, sign)
    keep = coef != 0
    distinct, coef = distinct[keep], coef[keep]
    member = ((distinct[:, None] >> np.arange(n)[None, :]) & 1).astype(bool)  # (u, n)
    lo_u = np.where(member[None], lo[:, None, :], -np.inf).max(axis=2)
    hi_u = np.where(member[None], hi[:, None, :], np.inf).min(axis=2)
    psi = np.maximum(hi_u - lo_u, 0.0)
    return psi @ coef.astype(float)


_MEASURES: dict[CoverageMethod, Callable[[np.ndarray, np.ndarray, int], np.ndarray]] = {
    CoverageMethod.SWEEP: _sweep_measure,
    CoverageMethod.CONE_UNION: _cone_union_measure,
    CoverageMethod.INCLUSION_EXCLUSION: _inclusion_exclusion_measure,
}


# --------------------------------------------------------------------------
# Public evaluators
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class _Evaluation:
    """The checked arguments of one coverage evaluation (private)."""

    positions: np.ndarray  # (N, 2), metres
    radii: np.ndarray  # (N,), metres
    side: float
    k: int
    boundary_step: float | None  # None: the db -> 0 limit
    model: CoverageModel
    geometry: TrackGeometry
    method: CoverageMethod = CoverageMethod.SWEEP


def _evaluation(
    positions: Any,
    radii: Any,
    side: Any,
    k: Any,
    *,
    boundary_step: Any,
    model: Any,
    geometry: Any,
    coverage: Any,
    method: Any = CoverageMethod.SWEEP,
    step_default: Any = MISSING,
) -> _Evaluation:
    """Check the common arguments and resolve the coverage settings.

    Either ``coverage`` (a CoverageSettings; its ``boundary_step=None`` is
    ``side / 100``) or the keywords; ``boundary_step`` left unset takes
    ``step_default`` (MISSING: it must be given).
    """
    positions = check_points("positions", positions)
    radii = check_radii("radii", radii, positions.shape[0])
    side = check_positive("side", side)
    k = check_int("k", k, minimum=1)
    if coverage is not None:
        check_instance("coverage", coverage, CoverageSettings)
        keywords = (("boundary_step", boundary_step, MISSING), ("model", model, None))
        keywords += (("geometry", geometry, None),)
        given = [name for name, value, unset in keywords if value is not unset]
        if given:
            fail(
                "coverage",
                f"must not be combined with {', '.join(given)} (the record holds the settings)",
                coverage,
            )
        step: float | None = resolve_boundary_step(side, coverage.boundary_step)
        model, geometry = coverage.model, coverage.geometry
    else:
        step = step_default if boundary_step is MISSING else boundary_step
        if step is MISSING:
            fail(
                "boundary_step",
                "must be given (a step in metres, or None for the db -> 0 limit), "
                "or pass coverage=",
            )
        model = check_choice(
            "model", CoverageModel.PAPER if model is None else model, CoverageModel
        )
        geometry = check_choice(
            "geometry", TrackGeometry.RAY if geometry is None else geometry, TrackGeometry
        )
    method = check_choice("method", method, CoverageMethod)
    return _Evaluation(positions, radii, side, k, step, model, geometry, method)


@dataclass(frozen=True)
class CoverageProfile:
    """k-coverage per intercept.

    Attributes
    ----------
    intercepts : BoundaryIntercepts
    fraction : ndarray, shape (n_b,)
        Probability that a track entering at each intercept (heading drawn
        from the model) is detected by at least ``k`` sensors.
    value : float
        :math:`P_S^k` = ``fraction.sum() / n_b``.
    model : CoverageModel
    geometry : TrackGeometry
    """

    intercepts: BoundaryIntercepts
    fraction: np.ndarray
    value: float
    model: CoverageModel
    geometry: TrackGeometry


def _fractions(points: np.ndarray, normals: np.ndarray, ev: _Evaluation) -> np.ndarray:
    """Detected fraction of the headings at each entry point, shape (n_b,)."""
    lo, hi = _cones(points, normals, ev.positions[None], ev.radii, ev)
    return _MEASURES[ev.method](lo, hi, ev.k) / (2.0 * _half_range(ev.model))


def coverage_profile(
    positions: np.ndarray,
    radii: float | np.ndarray,
    side: float,
    k: int,
    *,
    boundary_step: float = MISSING,
    model: CoverageModel | str | None = None,
    geometry: TrackGeometry | str | None = None,
    method: CoverageMethod | str = CoverageMethod.SWEEP,
    coverage: CoverageSettings | None = None,
) -> CoverageProfile:
    """k-coverage of every intercept of the discretized perimeter.

    Parameters are those of :func:`track_coverage` (``boundary_step`` must be
    a number here); nine parameters, since the coverage keywords are kept
    beside the ``coverage`` record.

    Returns
    -------
    CoverageProfile
    """
    ev = _evaluation(
        positions,
        radii,
        side,
        k,
        boundary_step=boundary_step,
        model=model,
        geometry=geometry,
        coverage=coverage,
        method=method,
    )
    ib = boundary_intercepts(ev.side, ev.boundary_step)
    frac = _fractions(ib.points, ib.normals, ev)
    return CoverageProfile(ib, frac, float(frac.sum() / len(frac)), ev.model, ev.geometry)


def track_coverage(
    positions: np.ndarray,
    radii: float | np.ndarray,
    side: float,
    k: int,
    *,
    boundary_step: float | None = MISSING,
    model: CoverageModel | str | None = None,
    geometry: TrackGeometry | str | None = None,
    method: CoverageMethod | str = CoverageMethod.SWEEP,
    coverage: CoverageSettings | None = None,
) -> float:
    r"""Probability :math:`P_S^k` that a track is detected by at least ``k`` sensors.

    Nine parameters: the settings come as the keywords ``boundary_step``,
    ``model``, ``geometry`` or as one record ``coverage`` (module docstring).

    Parameters
    ----------
    positions : array_like, shape (N, 2)
        Sensor positions (disk centres), metres.
    radii : float or array_like, shape (N,)
        Sensing radii, metres (heterogeneous radii allowed).
    side : float
        Side :math:`L` of the square workspace :math:`[0, L]^2`, metres.
    k : int
        Required number of detections, ``k >= 1``; ``k > N`` gives 0.
    boundary_step : float or None
        Discretization step :math:`\delta b` of the perimeter (metres, must
        divide ``side``): the value is exact for that discretization of
        (3.10).  ``None`` gives the :math:`\delta b \to 0` limit by adaptive
        quadrature (``scipy.integrate.quad``, absolute error ~1e-10).
        Required unless ``coverage`` is given.
    model : CoverageModel or {"paper", "isotropic"}, optional
        Track model (see the module docstring); default ``"paper"``.
    geometry : TrackGeometry or {"ray", "chord"}, optional
        Track geometry (see the module docstring); default ``"ray"``.
    method : CoverageMethod or {"sweep", "cone_union", "inclusion_exclusion"}
        ``"sweep"`` (fast, O(N log N) per intercept); the paper's union of
        k-subset cones (App. D); the literal inclusion-exclusion of (3.10)
        (needs ``C(N, k) <= 20``).  All give the same value up to rounding.
    coverage : CoverageSettings, optional
        The settings as one record, instead of ``boundary_step``, ``model``
        and ``geometry`` (its ``boundary_step=None`` means ``side / 100``).

    Returns
    -------
    float
        :math:`P_S^k \in [0, 1]`.

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        Naming the bad argument.

    Examples
    --------
    >>> import numpy as np
    >>> from mpsensor.coverage import track_coverage
    >>> p = track_coverage([[5.0, 5.0]], 1.0, 10.0, 1, boundary_step=None,
    ...                    model="isotropic")
    >>> round(p, 6), round(2 * np.pi * 1.0 / 40.0, 6)   # Crofton
    (0.15708, 0.15708)

    The same settings as a record (a scenario's ``coverage``), at a step:

    >>> from mpsensor.scenario import CoverageSettings
    >>> settings = CoverageSettings(boundary_step=0.5, model="isotropic")
    >>> track_coverage([[5.0, 5.0]], 1.0, 10.0, 1, coverage=settings) == track_coverage(
    ...     [[5.0, 5.0]], 1.0, 10.0, 1, boundary_step=0.5, model="isotropic")
    True
    """
    ev = _evaluation(
        positions,
        radii,
        side,
        k,
        boundary_step=boundary_step,
        model=model,
        geometry=geometry,
        coverage=coverage,
        method=method,
    )
    if ev.boundary_step is None:
        return _coverage_limit(ev)[0]
    ib = boundary_intercepts(ev.side, ev.boundary_step)
    frac = _fractions(ib.points, ib.normals, ev)
    return float(frac.sum() / len(frac))  # weight db / (4L) = 1 / n_b


# --------------------------------------------------------------------------
# Gradient of the discretized P_S^k
# --------------------------------------------------------------------------


def _frame_derivatives(points, normals, centres, radii):
    """Angle of ``p - b`` from the inward normal, half-opening, and their
    gradients with respect to ``p``: phi, alpha (n_b, N), dphi, dalpha
    (n_b, N, 2); ``alpha = pi/2`` and ``dalpha = 0`` inside the closed disk."""
    vn, vt = _to_frame(points, normals, centres)
    d2 = vn * vn + vt * vt
    d = np.sqrt(d2)
    nx, ny = normals[:, None, 0], normals[:, None, 1]
    phi = np.arctan2(vt, vn)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # d phi / d p = (vn t - vt n) / d^2 with t = (-ny, nx)
        dphi = np.stack([-vn * ny - vt * nx, vn * nx - vt * ny], axis=-1) / d2[..., None]
        ratio = np.minimum(radii / d, 1.0)
        alpha = np.arcsin(ratio)
        # d alpha / d p = -r v / (d^2 sqrt(d^2 - r^2)), v = vn n + vt t
        scale = -radii / (d2 * np.sqrt(np.maximum(d2 - radii * radii, 0.0)))
        dalpha = np.stack([vn * nx - vt * ny, vn * ny + vt * nx], axis=-1) * scale[..., None]
    outside = d > radii * (1.0 + INSIDE_RTOL)
    dphi = np.where(np.isfinite(dphi) & (d2 > 0)[..., None], dphi, 0.0)
    dalpha = np.where(outside[..., None] & np.isfinite(dalpha), dalpha, 0.0)
    return phi, alpha, dphi, dalpha, ~outside


def _angle_jacobian(points, normals, pts):
    """Gradient (..., 2) of the frame angle of ``pts - points`` w.r.t. ``pts``;
    ``pts`` (n_b, N, C, 2)."""
    vx = pts[..., 0] - points[:, None, None, 0]
    vy = pts[..., 1] - points[:, None, None, 1]
    d2 = vx * vx + vy * vy
    with np.errstate(divide="ignore", invalid="ignore"):
        # the angle of v (its frame rotation is a constant): (-vy, vx) / |v|^2
        out = np.stack([-vy, vx], axis=-1) / d2[..., None]
    return np.where(np.isfinite(out), out, 0.0)


def _cone_jacobian(
    points: np.ndarray,
    normals: np.ndarray,
    centres: np.ndarray,
    radii: np.ndarray,
    side: float,
    geometry: str,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The clipped cones of :func:`_cone_angles` and their derivatives.

    Returns ``lo, hi`` (n_b, N), equal to those of :func:`_cone_angles`, and
    ``dlo, dhi`` (n_b, N, 2): their gradients with respect to the disk
    centre, wherever the endpoints are smooth in it (zero where clipped to
    the half-circle, for an entry point inside the disk and for an endpoint
    at a corner of S).  At ties (two candidate extreme points at once) the
    gradient of one of them is returned: a one-sided derivative.
    """
    half = math.pi / 2
    centres = np.broadcast_to(centres, (points.shape[0], centres.shape[1], 2))
    phi, alpha, dphi, dalpha, inside = _frame_derivatives(points, normals, centres, radii)
    if geometry == "ray":
        lo, hi = phi - alpha, phi + alpha
        dlo, dhi = dphi - dalpha, dphi + dalpha
    else:
        lo, hi, dlo, dhi = _chord_cone_jacobian(points, normals, centres, radii, side, d=None)
    clip_lo, clip_hi = lo < -half, hi > half
    lo = np.maximum(lo, -half)
    hi = np.minimum(hi, half)
    dlo = np.where(clip_lo[..., None], 0.0, dlo)
    dhi = np.where(clip_hi[..., None], 0.0, dhi)
    empty = lo > hi  # an empty cone becomes lo == hi (both ends move together)
    lo = np.where(empty, hi, lo)
    dlo = np.where(empty[..., None], dhi, dlo)
    lo[inside], hi[inside] = -half, half
    dlo[inside], dhi[inside] = 0.0, 0.0
    return lo, hi, dlo, dhi


def _chord_cone_jacobian(points, normals, centres, radii, side, d):
    """:func:`_chord_cone_angles` with the gradient of the extreme candidate."""
    _, _, dphi, dalpha, _ = _frame_derivatives(points, normals, centres, radii)
    vx = centres[..., 0] - points[:, None, 0]
    vy = centres[..., 1] - points[:, None, 1]
    dist = np.sqrt(vx * vx + vy * vy)
    pts, valid, side_jac = _chord_candidates(points, centres, radii, side, dist, jacobian=True)
    # the tangent points' angles are phi +- alpha: d angle / d p (n_b, N, 2)
    jac = [dphi + dalpha, dphi - dalpha]
    safe = np.where(valid[..., None], pts, 0.0)
    ang = _angles_in_frame(points, normals, safe)
    dang_dpt = _angle_jacobian(points, normals, safe)  # (n_b, N, 14, 2)
    grads = np.zeros(pts.shape)
    grads[:, :, 0], grads[:, :, 1] = jac[0], jac[1]
    for c, dpt in enumerate(side_jac):
        g = np.einsum("...j,...jm->...m", dang_dpt[:, :, 2 + c], dpt)
        grads[:, :, 2 + c] = np.where(np.isfinite(g), g, 0.0)
    clipped = np.abs(ang) > math.pi / 2  # clipped candidates do not move the end
    ang = np.clip(ang, -math.pi / 2, math.pi / 2)
    grads = np.where(clipped[..., None], 0.0, grads)
    i_lo = np.where(valid, ang, np.inf).argmin(axis=2)[..., None]
    i_hi = np.where(valid, ang, -np.inf).argmax(axis=2)[..., None]
    lo = np.take_along_axis(ang, i_lo, axis=2)[..., 0]
    hi = np.take_along_axis(ang, i_hi, axis=2)[..., 0]
    dlo = np.take_along_axis(grads, i_lo[..., None], axis=2)[:, :, 0]
    dhi = np.take_along_axis(grads, i_hi[..., None], axis=2)[:, :, 0]
    none = ~valid.any(axis=2)
    lo, hi = np.where(none, 0.0, lo), np.where(none, 0.0, hi)
    dlo = np.where(none[..., None], 0.0, dlo)
    dhi = np.where(none[..., None], 0.0, dhi)
    del d
    return lo, hi, dlo, dhi


def _sweep_measure_gradient(lo: np.ndarray, hi: np.ndarray, k: int):
    """Klee's sweep measure of >= k coverage and its derivatives with respect
    to every endpoint: ``measure`` (n_b,), ``dlo``, ``dhi`` (n_b, N).

    With the 2N endpoints sorted and ``c_j`` the count just after the j-th,
    the measure is ``sum_j (e_{j+1} - e_j) [c_j >= k]``, so its derivative
    in ``e_j`` is ``[c_{j-1} >= k] - [c_j >= k]``: -1 at a left end where
    the count rises to exactly k, +1 at a right end where it falls below k.
    """
    n = lo.shape[1]
    if k > n:
        z = np.zeros(lo.shape)
        return np.zeros(lo.shape[0]), z, z.copy()
    ends = np.concatenate([lo, hi], axis=1)
    order = np.argsort(ends, axis=1)
    ends = np.take_along_axis(ends, order, axis=1)
    count = np.cumsum(np.where(order < n, 1, -1), axis=1)
    measure = np.sum(np.diff(ends, axis=1) * (count[:, :-1] >= k), axis=1)
    before = np.concatenate([np.zeros((lo.shape[0], 1), dtype=count.dtype), count[:, :-1]], 1)
    d_sorted = (before >= k).astype(float) - (count >= k)
    d = np.empty_like(d_sorted)
    np.put_along_axis(d, order, d_sorted, axis=1)
    return measure, d[:, :n], d[:, n:]


class CoverageGradient(NamedTuple):
    """:math:`P_S^k` at a step and its gradient in the sensor positions.

    Attributes
    ----------
    value : float
        :math:`P_S^k`, as :func:`track_coverage` (``method="sweep"``).
    gradient : ndarray, shape (N, 2)
        :math:`\\partial P_S^k / \\partial p_i`, per metre.
    """

    value: float
    gradient: np.ndarray


#: Largest (intercepts x sensors) of one block of the gradient (memory).
_GRADIENT_BLOCK = 400_000


def track_coverage_gradient(
    positions: np.ndarray,
    radii: float | np.ndarray,
    side: float,
    k: int,
    *,
    boundary_step: float = MISSING,
    model: CoverageModel | str | None = None,
    geometry: TrackGeometry | str | None = None,
    coverage: CoverageSettings | None = None,
) -> CoverageGradient:
    r"""Analytic gradient of the discretized :math:`P_S^k` in the sensor positions.

    The discretized (3.10) is a sum over the entry points :math:`b` of the
    measure of the headings covered at least ``k`` times; that measure is a
    sum of differences of sorted cone endpoints (Klee's sweep), and each
    endpoint, ``atan2`` direction :math:`\pm \arcsin(r_i / d_i)` (``"ray"``)
    or the direction of a tangent point or of a circle/side intersection
    (``"chord"``), is a smooth function of the one centre :math:`p_i` it
    belongs to.  So :math:`P_S^k` is differentiable wherever no two
    endpoints tie, no endpoint crosses a clip at :math:`\pm\pi/2` and no
    entry point lies on a circle (where it jumps: the cone becomes the whole
    half-circle), i.e. almost everywhere; there the gradient is exact.  At
    ties it is a one-sided derivative.

    Parameters
    ----------
    positions, radii, side, k, boundary_step, model, geometry, coverage
        As in :func:`track_coverage`; the step must be a number (the
        :math:`\delta b \to 0` limit has no gradient here).

    Returns
    -------
    CoverageGradient
        ``(value, gradient)``, gradient of shape (N, 2) in 1/m.

    Examples
    --------
    >>> import numpy as np
    >>> from mpsensor.coverage import track_coverage, track_coverage_gradient
    >>> pos = np.array([[3.0, 4.0], [6.0, 5.5]])
    >>> value, grad = track_coverage_gradient(pos, 1.0, 10.0, 1, boundary_step=0.5)
    >>> h = 1e-6
    >>> moved = pos + [[h, 0.0], [0.0, 0.0]]
    >>> fd = (track_coverage(moved, 1.0, 10.0, 1, boundary_step=0.5) - value) / h
    >>> bool(abs(fd - grad[0, 0]) < 1e-5)
    True
    """
    ev = _evaluation(
        positions,
        radii,
        side,
        k,
        boundary_step=boundary_step,
        model=model,
        geometry=geometry,
        coverage=coverage,
    )
    if ev.boundary_step is None:
        fail("boundary_step", "track_coverage_gradient needs a number (the step)", None)
    ib = boundary_intercepts(ev.side, ev.boundary_step)
    n = ev.positions.shape[0]
    total = 0.0
    grad = np.zeros((n, 2))
    rows = max(1, _GRADIENT_BLOCK // (n * (14 if ev.geometry == "chord" else 1)))
    for s in range(0, len(ib.points), rows):
        pts, nrm = ib.points[s : s + rows], ib.normals[s : s + rows]
        lo, hi, dlo, dhi = _cone_jacobian(
            pts, nrm, ev.positions[None], ev.radii, ev.side, ev.geometry
        )
        if ev.model == "isotropic":
            dlo = dlo * np.cos(lo)[..., None]
            dhi = dhi * np.cos(hi)[..., None]
            lo, hi = np.sin(lo), np.sin(hi)
        measure, c_lo, c_hi = _sweep_measure_gradient(lo, hi, ev.k)
        total += float(measure.sum())
        grad += np.einsum("bn,bnj->nj", c_lo, dlo) + np.einsum("bn,bnj->nj", c_hi, dhi)
    scale = 1.0 / (len(ib.points) * 2.0 * _half_range(ev.model))
    return CoverageGradient(total * scale, grad * scale)


def _side_breakpoints(positions, radii, side, s_index):
    """Arc-length positions on side ``s_index`` where a circle crosses the side
    line (the k-coverage measure jumps there)."""
    axis, value = _side_line(s_index, side)
    off = positions[:, axis] - value
    along = positions[:, 1 - axis]
    h2 = radii**2 - off**2
    ok = h2 >= 0
    h = np.sqrt(np.where(ok, h2, 0.0))
    pts = np.concatenate([(along - h)[ok], (along + h)[ok]])
    pts = pts[(pts > 0) & (pts < side)]
    return np.unique(pts)


def _coverage_limit(ev: _Evaluation) -> tuple[float, float]:
    """The db -> 0 limit: (1 / 4L) * sum over sides of the integral of the
    detected fraction along the side.  Returns (value, abs error estimate)."""
    side = ev.side
    total = 0.0
    err = 0.0
    for s_index in range(len(SQUARE_SIDES)):
        normal = INWARD_NORMALS[s_index : s_index + 1]
        axis, value = _side_line(s_index, side)

        def f(s, normal=normal, axis=axis, value=value):
            b = np.empty((1, 2))
            b[0, axis], b[0, 1 - axis] = value, s
            return float(_fractions(b, normal, ev)[0])

        bps = _side_breakpoints(ev.positions, ev.radii, side, s_index)
        with warnings.catch_warnings():
            # QUADPACK warns when rounding stops it short of the (tight)
            # tolerance; the error estimate is returned either way.
            warnings.simplefilter("ignore", integrate.IntegrationWarning)
            value_s, e = integrate.quad(
                f,
                0.0,
                side,
                points=bps if len(bps) else None,
                epsabs=1e-10 * side,
                epsrel=1e-10,
                limit=max(200, 4 * len(bps) + 50),
            )
        total += value_s
        err += e
    return total / (4.0 * side), err / (4.0 * side)


def coverage_gain(
    positions: np.ndarray,
    radii: float | np.ndarray,
    side: float,
    k: int,
    sensor: int,
    candidates: np.ndarray,
    *,
    boundary_step: float = MISSING,
    model: CoverageModel | str | None = None,
    geometry: TrackGeometry | str | None = None,
    coverage: CoverageSettings | None = None,
) -> np.ndarray:
    r"""Change of :math:`P_S^k` if sensor ``sensor`` moved to each candidate.

    With the other :math:`N-1` sensors fixed, the headings covered by at
    least ``k`` sensors are those covered by ``>= k`` others plus those
    covered by exactly ``k-1`` others *and* by sensor ``i``.  So per
    intercept the set :math:`E_{k-1}` where exactly ``k-1`` others cover is
    precomputed once (as a cumulative measure), and the gain of a candidate
    disk is its cone's overlap with :math:`E_{k-1}` minus that of the
    sensor's current cone: the gain (3.11) of moving the sensor.

    Ten parameters: the settings come as the keywords ``boundary_step``,
    ``model``, ``geometry`` or as one record ``coverage`` (module docstring).

    Parameters
    ----------
    positions : array_like, shape (N, 2)
        Current sensor positions, metres.
    radii : float or array_like, shape (N,)
        Sensing radii; the moved sensor keeps its radius.
    side : float
        Side of the square, metres.
    k : int
        Required detections, ``k >= 1``.
    sensor : int
        Index of the sensor that moves, ``0 <= sensor < N``.
    candidates : array_like, shape (M, 2)
        Candidate positions, metres.
    boundary_step : float
        Discretization step (must divide ``side``); the gain is exact for it.
        Required unless ``coverage`` is given.
    model, geometry : str, optional
        As in :func:`track_coverage`.
    coverage : CoverageSettings, optional
        The settings as one record, as in :func:`track_coverage`.

    Returns
    -------
    ndarray, shape (M,)
        ``track_coverage(moved) - track_coverage(positions)`` for each
        candidate (same ``boundary_step``, model and geometry), to rounding.

    Examples
    --------
    >>> from mpsensor.coverage import coverage_gain, track_coverage
    >>> pos = [[2.0, 2.0], [8.0, 8.0]]
    >>> gain = coverage_gain(pos, 1.0, 10.0, 1, 1, [[8.0, 8.0], [2.0, 2.0], [5.0, 5.0]],
    ...                      boundary_step=0.5)
    >>> round(float(gain[0]), 12), bool(gain[1] < 0)   # staying gains nothing, stacking loses
    (0.0, True)
    >>> moved = track_coverage([[2.0, 2.0], [5.0, 5.0]], 1.0, 10.0, 1, boundary_step=0.5)
    >>> bool(abs(gain[2] - (moved - track_coverage(pos, 1.0, 10.0, 1, boundary_step=0.5))) < 1e-12)
    True
    """
    ev = _evaluation(
        positions,
        radii,
        side,
        k,
        boundary_step=boundary_step,
        model=model,
        geometry=geometry,
        coverage=coverage,
    )
    positions, radii, side, k = ev.positions, ev.radii, ev.side, ev.k
    n = positions.shape[0]
    sensor = check_int("sensor", sensor, minimum=0)
    if sensor >= n:
        fail("sensor", f"must be < the number of sensors ({n})", sensor)
    candidates = check_points("candidates", candidates)
    if ev.boundary_step is None:
        fail("boundary_step", "coverage_gain needs a number (the step)", None)
    ib = boundary_intercepts(side, ev.boundary_step)
    a = _half_range(ev.model)
    others = np.delete(np.arange(n), sensor)
    r_i = radii[sensor]
    m = candidates.shape[0]
    # Rows (intercepts) outer, so each block's lookup tables stay in cache;
    # candidates inner in chunks bounding the temporaries.
    rows = 8 if m >= 1024 else len(ib.points)  # small blocks keep the grid tables in cache
    cols = max(256, 2_000_000 // rows // max(1, 14 if ev.geometry == "chord" else 1))
    total = np.zeros(m)
    old = 0.0
    for s in range(0, len(ib.points), rows):
        pts, nrm = ib.points[s : s + rows], ib.normals[s : s + rows]
        lo, hi = _cones(pts, nrm, positions[None, others], radii[others], ev)
        table = _ExactlyCovered(lo, hi, k - 1, a, cells=4096 if m >= 1024 else 0)
        o_lo, o_hi = _cones(pts, nrm, positions[None, [sensor]], radii[[sensor]], ev)
        old += float((table(o_hi) - table(o_lo)).sum())
        for c in range(0, m, cols):
            cand = candidates[c : c + cols]
            c_lo, c_hi = _cones(pts, nrm, cand[None], np.full(len(cand), r_i), ev)
            total[c : c + cols] += (table(c_hi) - table(c_lo)).sum(axis=0)
    return (total - old) * (ib.weight / (2.0 * a))


class _ExactlyCovered:
    """Cumulative measure F_b(x) = |E_b ∩ [-a, x]| of the set E_b where exactly
    ``j`` of the given intervals overlap, for a block of rows b.

    F_b is piecewise linear with slope 0 or 1 and breakpoints at the interval
    endpoints.  It is evaluated exactly but fast: a uniform grid of G cells
    stores F and the slope at each node; a query in a cell without a
    breakpoint is one multiply-add, and the few queries that fall in a cell
    containing a breakpoint go through an exact binary search.  (numpy's
    searchsorted alone costs ~50 ns per query here: the grid makes the
    10,000-candidate gain several times faster.)
    """

    def __init__(self, lo: np.ndarray, hi: np.ndarray, j: int, a: float, cells: int = 4096):
        r, n = lo.shape
        ends = np.concatenate([np.full((r, 1), -a), lo, hi, np.full((r, 1), a)], axis=1)
        delta = np.zeros(ends.shape)
        delta[:, 1 : n + 1] = 1.0
        delta[:, n + 1 : 2 * n + 1] = -1.0
        order = np.argsort(ends, axis=1, kind="stable")
        xs = np.take_along_axis(ends, order, axis=1)
        count = np.cumsum(np.take_along_axis(delta, order, axis=1), axis=1)
        slope = (count[:, :-1] == j).astype(float)
        cum = np.concatenate(
            [np.zeros((r, 1)), np.cumsum(np.diff(xs, axis=1) * slope, axis=1)], axis=1
        )
        self.a, self.rows, self.width = a, r, xs.shape[1]
        self.xs, self.cum, self.slope = xs, cum, slope
        self.cells = cells
        if not cells:  # few queries: binary search only
            return
        self.h = 2.0 * a / cells
        nodes = -a + self.h * np.arange(cells)  # left end of each cell
        # Histogram of breakpoints per cell; j = index of the last breakpoint
        # at or before the cell gives the slope and F at the cell's left node
        # wherever no breakpoint lies inside the cell.
        u = (xs + a) * (1.0 / self.h)
        flat = np.arange(r)[:, None] * cells
        c = np.clip(u.astype(np.intp), 0, cells - 1)
        hist = np.bincount((c + flat).ravel(), minlength=r * cells).reshape(r, cells)
        jc = np.clip(np.cumsum(hist, axis=1) - 1, 0, self.width - 2)
        s_cell = np.take_along_axis(slope, jc, axis=1)
        f_node = np.take_along_axis(cum, jc, axis=1) + s_cell * (
            nodes[None, :] - np.take_along_axis(xs, jc, axis=1)
        )
        # S = NaN marks a cell with a breakpoint strictly inside (both
        # neighbours when a breakpoint is within rounding of a node); its
        # queries take the exact search.  The outer ends -a, a are nodes.
        mark = np.zeros(r * cells, dtype=bool)
        for eps in (-1e-9, 1e-9):
            g = np.clip((u[:, 1:-1] + eps).astype(np.intp), 0, cells - 1)
            mark[(g + flat).ravel()] = True
        s = np.where(mark.reshape(r, cells), np.nan, s_cell)
        self.a_cell = (f_node - s * nodes[None, :]).ravel()
        self.s_flat = s.ravel()
        self.row_base = flat

    def exact(self, ri: np.ndarray, xq: np.ndarray) -> np.ndarray:
        """F at points ``xq`` of rows ``ri`` (1-d arrays) by binary search."""
        span = 4.0 * self.a
        if not hasattr(self, "_flat"):  # the rows side by side, built on first use
            xp = (self.xs + np.arange(self.rows)[:, None] * span).ravel()
            self._flat = (xp, self.cum.ravel(), self.slope.ravel(), self.xs.ravel())
        xp, cum, slope, xs = self._flat
        jj = np.searchsorted(xp, xq + ri * span, side="right") - 1 - ri * self.width
        np.clip(jj, 0, self.width - 2, out=jj)
        flat = jj + ri * self.width  # slope has width - 1 columns
        return cum[flat] + slope[flat - ri] * (xq - xs[flat])

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """F_b(x) for queries ``x`` of shape (rows, M) in [-a, a]."""
        if not self.cells:
            ri = np.repeat(np.arange(x.shape[0]), x.shape[1])
            return self.exact(ri, x.ravel()).reshape(x.shape)
        g = ((x + self.a) * (1.0 / self.h)).astype(np.intp)  # x >= -a: trunc = floor
        np.clip(g, 0, self.cells - 1, out=g)
        g += self.row_base[: x.shape[0]]
        f = np.take(self.s_flat, g)
        f *= x
        f += np.take(self.a_cell, g)
        slow = np.isnan(f)
        if slow.any():
            ri, ci = np.nonzero(slow)
            f[ri, ci] = self.exact(ri, x[ri, ci])
        return f


# --------------------------------------------------------------------------
# Monte Carlo
# --------------------------------------------------------------------------


class MonteCarloEstimate(NamedTuple):
    """Monte Carlo estimate of :math:`P_S^k`.

    Attributes
    ----------
    estimate : float
        Fraction of sampled tracks detected by at least ``k`` sensors.
    stderr : float
        Its standard error, ``sqrt(p (1 - p) / n_tracks)``.
    """

    estimate: float
    stderr: float


def track_coverage_montecarlo(
    positions: np.ndarray,
    radii: float | np.ndarray,
    side: float,
    k: int,
    *,
    n_tracks: int,
    rng: np.random.Generator | int | None = None,
    model: CoverageModel | str | None = None,
    geometry: TrackGeometry | str | None = None,
    boundary_step: float | None = MISSING,
    chunk: int = 200_000,
    coverage: CoverageSettings | None = None,
) -> MonteCarloEstimate:
    """Estimate :math:`P_S^k` by sampling tracks and testing them against the disks.

    Independent of the cone construction: each sampled track (entry point and
    heading drawn from ``model``) is tested directly, a disk counting when
    its distance to the ray (``geometry="ray"``) or to the chord inside S
    (``"chord"``) is at most its radius.

    Eleven parameters: the settings come as the keywords ``boundary_step``,
    ``model``, ``geometry`` or as one record ``coverage`` (module docstring).

    Parameters
    ----------
    positions, radii, side, k, model, geometry
        As in :func:`track_coverage`.
    n_tracks : int
        Number of sampled tracks.
    rng : numpy.random.Generator, int or None
        Random source (seed); ``None`` draws a fresh seed.
    boundary_step : float or None
        ``None`` (default) samples entry points uniformly on the continuous
        perimeter (compare with ``track_coverage(..., boundary_step=None)``);
        a step samples uniformly among the discretized intercepts, so the
        estimate converges to the discretized value.
    chunk : int
        Tracks per vectorized block.
    coverage : CoverageSettings, optional
        The settings as one record, instead of ``boundary_step``, ``model``
        and ``geometry``: entry points are then sampled among the intercepts
        of its (resolved) step, as ``track_coverage(..., coverage=...)``
        evaluates.

    Returns
    -------
    MonteCarloEstimate
        ``(estimate, stderr)``.
    """
    ev = _evaluation(
        positions,
        radii,
        side,
        k,
        boundary_step=boundary_step,
        model=model,
        geometry=geometry,
        coverage=coverage,
        step_default=None,
    )
    positions, radii, side, k = ev.positions, ev.radii, ev.side, ev.k
    n_tracks = check_int("n_tracks", n_tracks, minimum=1)
    chunk = check_int("chunk", chunk, minimum=1)
    rng = check_rng("rng", rng)
    if ev.boundary_step is not None:
        ib = boundary_intercepts(side, ev.boundary_step)
    hits_k = 0
    done = 0
    while done < n_tracks:
        m = min(chunk, n_tracks - done)
        if ev.boundary_step is None:
            s_index = rng.integers(0, len(SQUARE_SIDES), size=m)
            u = rng.uniform(0.0, side, size=m)
            b = np.empty((m, 2))
            for j in range(len(SQUARE_SIDES)):
                on = s_index == j
                axis, value = _side_line(j, side)
                b[on, axis] = value
                b[on, 1 - axis] = u[on]
            normal = INWARD_NORMALS[s_index]
        else:
            idx = rng.integers(0, len(ib.points), size=m)
            b = ib.points[idx]
            normal = ib.normals[idx]
        if ev.model == "paper":
            rel = rng.uniform(-math.pi / 2, math.pi / 2, size=m)
        else:
            rel = np.arcsin(rng.uniform(-1.0, 1.0, size=m))
        base = np.arctan2(normal[:, 1], normal[:, 0])
        dx, dy = np.cos(base + rel), np.sin(base + rel)
        if ev.geometry == "ray":
            t_max = np.full(m, np.inf)
        else:
            t_max = ray_exit(b, np.column_stack([dx, dy]), side)
        vx = positions[None, :, 0] - b[:, None, 0]
        vy = positions[None, :, 1] - b[:, None, 1]
        t = np.clip(vx * dx[:, None] + vy * dy[:, None], 0.0, t_max[:, None])
        dist = np.hypot(vx - t * dx[:, None], vy - t * dy[:, None])
        hits = (dist <= radii[None, :] * (1.0 + INSIDE_RTOL)).sum(axis=1)
        hits_k += int((hits >= k).sum())
        done += m
    p = hits_k / n_tracks
    return MonteCarloEstimate(p, math.sqrt(p * (1.0 - p) / n_tracks))


# --------------------------------------------------------------------------
# A scenario's coverage, as a record (``mpsensor coverage``)
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class CoverageReport:
    """:math:`P_S^k` of a scenario's sensors and the settings it was computed with.

    Attributes
    ----------
    scenario : str or None
        The scenario's name.
    value : float
        :math:`P_S^k`.
    k : int
    model : CoverageModel
    geometry : TrackGeometry
    boundary_step : float or None
        Metres; ``None`` for the :math:`\\delta b \\to 0` limit.
    method : CoverageMethod
    wall_time : float
        Seconds spent in :func:`track_coverage`.
    n_sensors : int
    side : float
        Metres.
    """

    scenario: str | None
    value: float
    k: int
    model: CoverageModel
    geometry: TrackGeometry
    boundary_step: float | None
    method: CoverageMethod
    wall_time: float
    n_sensors: int
    side: float

    @property
    def n_intercepts(self) -> int | None:
        """Number of boundary intercepts (``None`` for the limit)."""
        if self.boundary_step is None:
            return None
        return len(boundary_intercepts(self.side, self.boundary_step).points)


def coverage_report(
    scenario: Scenario,
    k: int | None = None,
    *,
    boundary_step: float | None = MISSING,
    model: CoverageModel | str | None = None,
    geometry: TrackGeometry | str | None = None,
    method: CoverageMethod | str = CoverageMethod.SWEEP,
) -> CoverageReport:
    """:math:`P_S^k` of a scenario's sensors, with the scenario's coverage
    settings unless overridden.

    Parameters
    ----------
    scenario : Scenario
    k : int, optional
        Required detections; default the scenario's ``k``.
    boundary_step : float or None, optional
        Default the scenario's step; ``None`` gives the
        :math:`\\delta b \\to 0` limit (as in :func:`track_coverage`).
    model, geometry : str, optional
        Default the scenario's.
    method : CoverageMethod or str

    Returns
    -------
    CoverageReport

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        Naming the bad argument (:class:`~mpsensor.errors.ScenarioError`
        with path ``"k"`` when ``k`` exceeds the number of sensors).
    """
    check_instance("scenario", scenario, Scenario)
    k = scenario.k if k is None else check_int("k", k, minimum=1)
    if k > scenario.n_sensors:
        scenario.replace(k=k).require_k_sensors()
    settings = scenario.coverage
    step = settings.boundary_step if boundary_step is MISSING else boundary_step
    model = settings.model if model is None else model
    geometry = settings.geometry if geometry is None else geometry
    t0 = time.perf_counter()
    value = track_coverage(
        scenario.positions,
        scenario.radii,
        scenario.side,
        k,
        boundary_step=step,
        model=model,
        geometry=geometry,
        method=method,
    )
    elapsed = time.perf_counter() - t0
    return CoverageReport(
        scenario=scenario.name,
        value=value,
        k=k,
        model=CoverageModel(model),
        geometry=TrackGeometry(geometry),
        boundary_step=None if step is None else float(step),
        method=CoverageMethod(method),
        wall_time=elapsed,
        n_sensors=scenario.n_sensors,
        side=scenario.side,
    )
