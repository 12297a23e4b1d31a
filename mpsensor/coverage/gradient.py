r"""The gradient of the discretised :math:`P_S^k` in the sensor positions.

The discretised (3.10) is a sum over the entry points :math:`b` of the
measure of the headings covered at least ``k`` times; that measure is a sum
of differences of sorted cone endpoints (Klee's sweep), and each endpoint,
``atan2`` direction :math:`\pm \arcsin(r_i / d_i)` (``"ray"``) or the
direction of a tangent point or of a circle/side intersection (``"chord"``),
is a smooth function of the one centre :math:`p_i` it belongs to.  So
:math:`P_S^k` is differentiable wherever no two endpoints tie, no endpoint
crosses a clip at :math:`\pm\pi/2` and no entry point lies on a circle
(where it jumps: the cone becomes the whole half-circle), i.e. almost
everywhere; there the gradient is exact.  At ties it is a one-sided
derivative.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from mpsensor.coverage.cones import INSIDE_RTOL, _angles_in_frame, _chord_candidates, _to_frame
from mpsensor.coverage.discrete import _half_range

__all__ = ["CoverageGradient"]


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


def _gradient(problem: Any, positions: np.ndarray, radii: np.ndarray) -> CoverageGradient:
    """:math:`P_S^k` and its gradient (N, 2) of one checked configuration,
    at the problem's step (a number), blockwise over the intercepts."""
    ib = problem.intercepts
    n = positions.shape[0]
    total = 0.0
    grad = np.zeros((n, 2))
    rows = max(1, _GRADIENT_BLOCK // (max(n, 1) * (14 if problem.geometry == "chord" else 1)))
    for s in range(0, len(ib.points), rows):
        pts, nrm = ib.points[s : s + rows], ib.normals[s : s + rows]
        lo, hi, dlo, dhi = _cone_jacobian(
            pts, nrm, positions[None], radii, problem.side, problem.geometry
        )
        if problem.model == "isotropic":
            dlo = dlo * np.cos(lo)[..., None]
            dhi = dhi * np.cos(hi)[..., None]
            lo, hi = np.sin(lo), np.sin(hi)
        measure, c_lo, c_hi = _sweep_measure_gradient(lo, hi, problem.k)
        total += float(measure.sum())
        grad += np.einsum("bn,bnj->nj", c_lo, dlo) + np.einsum("bn,bnj->nj", c_hi, dhi)
    scale = 1.0 / (len(ib.points) * 2.0 * _half_range(problem.model))
    return CoverageGradient(total * scale, grad * scale)
