r"""The shortest path inside a channel: the funnel (string-pulling) algorithm.

A channel is a chain of convex cells, consecutive ones sharing a portal (a
segment of their common boundary).  The shortest path from ``start`` (in the
first cell) to ``goal`` (in the last) inside the union of the cells is a
polyline that bends only at portal endpoints; the funnel algorithm (Lee and
Preparata 1984; in the form of Mononen's "simple stupid funnel") finds it in
one pass over the portals, keeping the apex of a funnel and its left and
right boundary rays, and emitting a bend when one side crosses the other.

Every segment of the result crosses the portals between its ends in order,
inside each portal, so it lies in the closed cells of the channel: the path
stays in :math:`\mathcal C_{free}` without a geometric test.
"""

from __future__ import annotations

import numpy as np

__all__: list[str] = []


def _cross(a: tuple[float, float], b: tuple[float, float], c: tuple[float, float]) -> float:
    """z of ``(b - a) x (c - a)``: > 0 when ``c`` lies left of the ray ``a -> b``."""
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def oriented_portals(
    portals: list[np.ndarray], sides: list[np.ndarray]
) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """Each portal as ``(left, right)`` seen when walking from its cell's side.

    Parameters
    ----------
    portals : list of ndarray, shape (2, 2)
        The shared segments along the channel, metres.
    sides : list of ndarray, shape (2,)
        For each portal, a point strictly inside the cell it is entered from
        (e.g. that cell's centroid), metres.

    Returns
    -------
    list of ((float, float), (float, float))
    """
    out = []
    for seg, c in zip(portals, sides, strict=True):
        p = (float(seg[0, 0]), float(seg[0, 1]))
        q = (float(seg[1, 0]), float(seg[1, 1]))
        # the entry cell right of p -> q: walking across, p is on the left
        out.append((p, q) if _cross(p, q, (float(c[0]), float(c[1]))) < 0 else (q, p))
    return out


def reflex_chords(
    cell, x_in: float, x_out: float
) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """Vertical chords of a cell through its reflex vertices, as oriented portals.

    A slab cell is x-monotone (a floor and a ceiling chain between vertical
    walls); when it is not convex, the vertical chords through its reflex
    vertices cut it into convex pieces, and a path crossing them in order
    stays in the cell.

    Parameters
    ----------
    cell : shapely.Polygon
        An x-monotone cell, metres.
    x_in, x_out : float
        Abscissae where the path enters and leaves the cell, metres.

    Returns
    -------
    list of ((float, float), (float, float))
        ``(left, right)`` chords strictly between ``x_in`` and ``x_out``, in
        walking order; empty for a convex cell.
    """
    ring = np.asarray(cell.exterior.coords)[:-1]
    if cell.exterior.is_ccw is False:
        ring = ring[::-1]
    e1 = ring - np.roll(ring, 1, axis=0)
    e2 = np.roll(ring, -1, axis=0) - ring
    reflex = ring[e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] < 0]
    lo, hi = min(x_in, x_out), max(x_in, x_out)
    xs = np.unique(reflex[(reflex[:, 0] > lo) & (reflex[:, 0] < hi), 0])
    if not len(xs):
        return []
    a, b = ring, np.roll(ring, -1, axis=0)
    east = x_out > x_in
    out = []
    for x in xs if east else xs[::-1]:
        span = (np.minimum(a[:, 0], b[:, 0]) <= x) & (np.maximum(a[:, 0], b[:, 0]) >= x)
        span &= a[:, 0] != b[:, 0]
        t = (x - a[span, 0]) / (b[span, 0] - a[span, 0])
        y = a[span, 1] + t * (b[span, 1] - a[span, 1])
        top, bottom = (float(x), float(y.max())), (float(x), float(y.min()))
        # walking east the upper end is on the left
        out.append((top, bottom) if east else (bottom, top))
    return out


def funnel(
    start: np.ndarray,
    goal: np.ndarray,
    portals: list[tuple[tuple[float, float], tuple[float, float]]],
    tol: float,
) -> np.ndarray:
    """Shortest path from ``start`` to ``goal`` through oriented portals.

    Parameters
    ----------
    start, goal : ndarray, shape (2,)
        Points in the first and the last cell of the channel, metres.
    portals : list of ((float, float), (float, float))
        ``(left, right)`` endpoints of each portal in walking order
        (:func:`oriented_portals`).
    tol : float
        Two points closer than this are one (squared distance below
        ``tol**2``), metres.

    Returns
    -------
    ndarray, shape (m, 2)
        ``start``, the bends (portal endpoints), ``goal``.
    """
    s = (float(start[0]), float(start[1]))
    g = (float(goal[0]), float(goal[1]))
    gates = [(s, s), *portals, (g, g)]
    tol2 = tol * tol

    def same(a, b):
        return (a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 <= tol2

    path = [s]
    apex = left = right = s
    i_apex = i_left = i_right = 0
    i = 1
    while i < len(gates):
        lft, rgt = gates[i]
        if _cross(apex, right, rgt) >= 0:  # the right side does not widen
            if same(apex, right) or _cross(apex, left, rgt) < 0:
                right, i_right = rgt, i
            else:  # crosses the left side: its end is a bend
                if not same(path[-1], left):
                    path.append(left)
                apex, i_apex = left, i_left
                left = right = apex
                i_left = i_right = i_apex
                i = i_apex + 1
                continue
        if _cross(apex, left, lft) <= 0:  # the left side does not widen
            if same(apex, left) or _cross(apex, right, lft) > 0:
                left, i_left = lft, i
            else:  # crosses the right side: its end is a bend
                if not same(path[-1], right):
                    path.append(right)
                apex, i_apex = right, i_right
                left = right = apex
                i_left = i_right = i_apex
                i = i_apex + 1
                continue
        i += 1
    if len(path) > 1 and same(path[-1], g):
        path[-1] = g  # the last bend is the goal
    else:
        path.append(g)
    return np.array(path, dtype=float)
