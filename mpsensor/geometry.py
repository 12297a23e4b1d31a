"""Small planar-geometry helpers built on numpy and shapely (layer 1).

Used by :mod:`mpsensor.scenario` to validate obstacles and platforms, and by
the numerical modules to turn vertex arrays into shapely geometry.  Polygons
are given as ``(n, 2)`` vertex arrays without the closing vertex repeated;
counter-clockwise (CCW) orientation has positive signed area.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import LinearRing, MultiPoint, Polygon

from mpsensor.errors import Problem, ScenarioError

__all__ = [
    "as_points",
    "c_obstacle",
    "convex_polygon_problems",
    "halfplanes",
    "minkowski_sum_convex",
    "orient_ccw",
    "polygon",
    "polygon_signed_area",
]


def as_points(a: ArrayLike, name: str = "points") -> NDArray[np.float64]:
    """Return ``a`` as a float array of points of shape ``(n, 2)``.

    Parameters
    ----------
    a : array_like, shape (n, 2)
        Points (or polygon vertices); an empty sequence gives shape ``(0, 2)``.
    name : str
        Name of the argument, used as the path of the error.

    Returns
    -------
    numpy.ndarray, shape (n, 2), float
        A new array (the input is never aliased).

    Raises
    ------
    mpsensor.errors.ScenarioError
        If ``a`` is not numeric (booleans and strings are rejected) or not of
        shape ``(n, 2)``.  Non-finite values are *not* rejected here.
    """
    rule = "must be an array of [x, y] points of shape (n, 2)"
    try:
        arr = np.asarray(a)
    except (TypeError, ValueError):  # ragged nested sequences
        raise ScenarioError(Problem(name, a, rule)) from None
    if arr.size == 0:
        return np.empty((0, 2), dtype=float)
    if arr.dtype.kind not in "iuf" or arr.ndim != 2 or arr.shape[1] != 2:
        raise ScenarioError(Problem(name, a, rule))
    return np.array(arr, dtype=float)


def polygon_signed_area(vertices: ArrayLike) -> float:
    """Signed area of a polygon by the shoelace formula.

    Parameters
    ----------
    vertices : array_like, shape (n, 2)
        Vertices in order, the first not repeated at the end.

    Returns
    -------
    float
        Positive for counter-clockwise order, negative for clockwise, 0 for
        fewer than 3 vertices.  For a self-intersecting polygon this is the
        winding-number-weighted area.
    """
    v = as_points(vertices, "vertices")
    if len(v) < 3:
        return 0.0
    v = v - v.mean(axis=0)  # centring improves the cancellation
    w = np.roll(v, -1, axis=0)
    return 0.5 * float(np.sum(v[:, 0] * w[:, 1] - w[:, 0] * v[:, 1]))


def orient_ccw(vertices: ArrayLike) -> NDArray[np.float64]:
    """Return the vertices in counter-clockwise order.

    Parameters
    ----------
    vertices : array_like, shape (n, 2)
        Vertices of a simple polygon, in either order.

    Returns
    -------
    numpy.ndarray, shape (n, 2)
        A copy, reversed if the signed area is negative.
    """
    v = as_points(vertices, "vertices")
    if polygon_signed_area(v) < 0:
        v = v[::-1].copy()
    return v


def convex_polygon_problems(vertices: ArrayLike, *, tol: float) -> list[str]:
    """Check that vertices describe a proper convex polygon.

    The checks are made in this order and the first failing one ends the
    check (later ones are meaningless for such input):

    1. at least 3 vertices;
    2. no repeated vertex (two vertices closer than ``sqrt(tol)``);
    3. not degenerate: the convex hull has area > ``tol`` (this catches
       collinear vertices before the self-intersection test, which would
       report them as a ring that doubles back on itself);
    4. not self-intersecting (shapely ``LinearRing.is_simple``);
    5. ``|signed area| > tol``;
    6. convex: the cross products of consecutive edges do not take both
       signs.  Cross products with ``|c| <= tol`` count as zero, so
       collinear (straight-angle) vertices are allowed.

    Parameters
    ----------
    vertices : array_like, shape (n, 2)
        Vertices in either orientation, the first not repeated at the end.
    tol : float
        Area tolerance in squared length units (callers use
        ``1e-12 * max(1, bbox size)**2``).

    Returns
    -------
    list of str
        Rules broken, phrased for :class:`mpsensor.errors.Problem` (e.g.
        ``"must be convex (reflex vertex 2)"``); empty if the polygon is fine.
    """
    v = as_points(vertices, "vertices")
    n = len(v)
    if n < 3:
        return [f"must have at least 3 vertices (found {n})"]

    dist = np.linalg.norm(v[:, None, :] - v[None, :, :], axis=-1)
    iu, ju = np.triu_indices(n, 1)
    close = dist[iu, ju] <= math.sqrt(tol)
    if close.any():
        i, j = int(iu[close][0]), int(ju[close][0])
        return [f"must not repeat a vertex (vertices {i} and {j} coincide)"]

    if MultiPoint(v).convex_hull.area <= tol:
        return [f"must not be degenerate (area <= {tol:.3g}: are the vertices collinear?)"]

    ring = LinearRing(v)
    if not ring.is_simple:
        reason = shapely.is_valid_reason(Polygon(v))
        return [f"must not self-intersect ({reason})"]

    area = polygon_signed_area(v)
    if abs(area) <= tol:
        return [f"must not be degenerate (area {abs(area):.3g} <= {tol:.3g})"]

    e = np.roll(v, -1, axis=0) - v  # e[i] = v[i+1] - v[i]
    f = np.roll(e, -1, axis=0)  # f[i] = e[i+1]; the turn at vertex i+1
    cross = e[:, 0] * f[:, 1] - e[:, 1] * f[:, 0]
    reflex = np.flatnonzero(cross * math.copysign(1.0, area) < -tol)
    if reflex.size:
        where = ", ".join(str((int(i) + 1) % n) for i in reflex)
        noun = "vertices" if reflex.size > 1 else "vertex"
        return [f"must be convex (reflex {noun} {where})"]
    return []


def polygon(vertices: ArrayLike) -> Polygon:
    """Shapely polygon of a vertex array.

    Parameters
    ----------
    vertices : array_like, shape (n, 2)
        Vertices, the first not repeated at the end.

    Returns
    -------
    shapely.Polygon
    """
    return Polygon(as_points(vertices, "vertices"))


def minkowski_sum_convex(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Minkowski sum of two convex polygons, as a CCW convex polygon.

    The sum of convex polygons is the convex hull of the pairwise vertex sums
    (exact; O(n m) with shapely's hull, fine for the small polygons here).

    Parameters
    ----------
    a, b : array_like, shape (n, 2) and (m, 2)
        Vertices of convex polygons (any orientation).

    Returns
    -------
    ndarray, shape (p, 2)
        Vertices of ``a + b``, counter-clockwise, without the closing vertex.
    """
    a = as_points(a, "a")
    b = as_points(b, "b")
    sums = (a[:, None, :] + b[None, :, :]).reshape(-1, 2)
    hull = shapely.MultiPoint(sums).convex_hull
    if hull.geom_type != "Polygon":
        raise ValueError(f"a + b: must have positive area, got a {hull.geom_type}")
    return orient_ccw(np.asarray(hull.exterior.coords)[:-1])


def c_obstacle(obstacle: ArrayLike, platform: ArrayLike | None) -> NDArray[np.float64]:
    """C-obstacle of a convex obstacle for a convex platform at a fixed heading.

    The set of reference-point positions at which the platform overlaps the
    obstacle: ``obstacle ⊕ (-platform)`` (App. D; exact for convex polygons).

    Parameters
    ----------
    obstacle : array_like, shape (n, 2)
        Obstacle vertices in the world frame.
    platform : array_like, shape (m, 2) or None
        Platform vertices relative to the reference point, already rotated to
        the heading (``Platform.placed((0, 0), heading)``); ``None`` for a
        point robot (the C-obstacle is the obstacle).

    Returns
    -------
    ndarray, shape (p, 2)
        CCW vertices.
    """
    if platform is None:
        return orient_ccw(obstacle)
    return minkowski_sum_convex(obstacle, -as_points(platform, "platform"))


def halfplanes(vertices: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Outward unit normals and offsets of a convex polygon's edges.

    A point ``p`` lies outside the polygon iff ``max_j(normals[j] @ p -
    offsets[j]) > 0``; that maximum is the distance to the nearest edge line
    for points just outside an edge, and minus the distance to the boundary
    for points inside.

    Returns
    -------
    normals : ndarray, shape (n, 2)
    offsets : ndarray, shape (n,)
    """
    v = orient_ccw(vertices)
    e = np.roll(v, -1, axis=0) - v
    n = np.column_stack([e[:, 1], -e[:, 0]])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return n, np.einsum("ij,ij->i", n, v)
