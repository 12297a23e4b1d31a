"""Small planar-geometry helpers built on numpy and shapely (layer 1).

Polygons are given as ``(n, 2)`` vertex arrays without the closing vertex repeated;
counter-clockwise (CCW) orientation has positive signed area.

The square workspace :math:`S = [0, L]^2` is written once, here: its sides in
one order (:data:`SQUARE_SIDES`: left, bottom, right, top, the order of the
coverage integral's frames :math:`F_S` and :math:`F'_S`), their inward
normals and headings, the distance along a ray to the boundary
(:func:`ray_exit`) and the clipping of a line to the square
(:func:`clip_line`).
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import LinearRing, MultiPoint, Polygon

from mpsensor.errors import Problem, ScenarioError

__all__ = [
    "INWARD_HEADINGS",
    "INWARD_NORMALS",
    "SQUARE_SIDES",
    "as_points",
    "clip_line",
    "ray_exit",
    "side_distances",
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


# --------------------------------------------------------------------------
# the square workspace S = [0, L]^2

#: The sides of the square, in the one order used everywhere.
SQUARE_SIDES: tuple[str, ...] = ("left", "bottom", "right", "top")
#: Inward unit normals of :data:`SQUARE_SIDES`, shape (4, 2).
INWARD_NORMALS: NDArray[np.float64] = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
INWARD_NORMALS.setflags(write=False)
#: Headings (rad) of the inward normals of :data:`SQUARE_SIDES`.
INWARD_HEADINGS: tuple[float, ...] = (0.0, 0.5 * math.pi, math.pi, -0.5 * math.pi)


def side_distances(points: ArrayLike, side: float) -> NDArray[np.float64]:
    """Signed distances of points to the four side lines of ``[0, side]^2``.

    Parameters
    ----------
    points : array_like, shape (..., 2)
    side : float
        ``L``, metres.

    Returns
    -------
    ndarray, shape (..., 4)
        ``(x, y, L - x, L - y)``, in the order of :data:`SQUARE_SIDES`;
        all >= 0 for a point of S.
    """
    p = np.asarray(points, dtype=float)
    return np.stack([p[..., 0], p[..., 1], side - p[..., 0], side - p[..., 1]], axis=-1)


def ray_exit(points: ArrayLike, directions: ArrayLike, side: float) -> NDArray[np.float64]:
    """Parameter ``s >= 0`` at which ``point + s * direction`` leaves ``[0, side]^2``.

    Vectorised.  With a unit direction ``s`` is a distance (m); with a
    velocity it is a time (s).  A zero direction never leaves (``inf``); a
    point already outside on the way out gives 0.

    Parameters
    ----------
    points : array_like, shape (..., 2)
    directions : array_like, shape (..., 2)
        Broadcast against ``points``.
    side : float

    Returns
    -------
    ndarray, shape (...)

    Examples
    --------
    >>> float(ray_exit([2.0, 5.0], [1.0, 0.0], 10.0))
    8.0
    """
    p = np.asarray(points, dtype=float)
    d = np.asarray(directions, dtype=float)
    # a component so small that the quotient overflows (1e-310) never reaches
    # that wall: inf, as the zero component's, and the minimum is the other's
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        s = np.where(
            d > 0,
            (side - p) / np.where(d > 0, d, 1.0),
            np.where(d < 0, -p / np.where(d < 0, d, 1.0), np.inf),
        )
    return np.maximum(np.min(s, axis=-1), 0.0)


def clip_line(
    point: ArrayLike, direction: ArrayLike, side: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], float, float] | None:
    """Liang-Barsky clipping of the line ``point + s * direction`` to ``[0, side]^2``.

    Parameters
    ----------
    point, direction : array_like, shape (2,)
    side : float

    Returns
    -------
    (entry, exit, s_in, s_out) or None
        The entry and exit points (``s`` increasing), each snapped exactly
        onto the side that bounds it, and their parameters; ``None`` if the
        line misses the square.

    Examples
    --------
    >>> entry, exit, s_in, s_out = clip_line([-1.0, 5.0], [1.0, 0.0], 10.0)
    >>> entry.tolist(), exit.tolist(), s_in, s_out
    ([0.0, 5.0], [10.0, 5.0], 1.0, 11.0)
    """
    p0 = np.asarray(point, dtype=float)
    d = np.asarray(direction, dtype=float)
    p = np.array([-d[0], d[0], -d[1], d[1]])
    q = np.array([p0[0], side - p0[0], p0[1], side - p0[1]])
    if np.any((p == 0) & (q < 0)):
        return None
    with np.errstate(divide="ignore", invalid="ignore"):
        r = q / p
    lower = np.where(p < 0, r, -np.inf)
    upper = np.where(p > 0, r, np.inf)
    i_lo, i_hi = int(np.argmax(lower)), int(np.argmin(upper))
    s_lo, s_hi = float(lower[i_lo]), float(upper[i_hi])
    if s_lo > s_hi or not (math.isfinite(s_lo) and math.isfinite(s_hi)):
        return None
    # constraint j bounds x (j = 0, 1) or y (j = 2, 3) at 0 or side
    wall = np.array([0.0, side, 0.0, side])
    ends = []
    for s, j in ((s_lo, i_lo), (s_hi, i_hi)):
        e = np.clip(p0 + s * d, 0.0, side)
        e[j // 2] = wall[j]
        ends.append(e)
    return ends[0], ends[1], s_lo, s_hi
