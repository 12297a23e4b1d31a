r"""Sweep-line trapezoidal (vertical) decomposition of a planar arrangement.

The input is a set of closed polygon boundaries (the configuration space,
the C-obstacles, the C-targets); their union is noded (GEOS), so that the
segments meet only at their end points.  A vertical line sweeps from left to
right over the segment end points (the events, sorted once: O(n log n)).
The status is the list of the non-vertical segments that the sweep line
crosses, in y order; at an event the segments ending there are removed and
those starting there are inserted (positions found by bisection,
O(log n) comparisons each), and the trapezoids between consecutive status
segments that touch the event are closed and reopened.  A wall is thus
drawn only from each vertex up and down to the nearest segment (the
vertical decomposition of Fig. 3.3), not through the whole workspace.

Each trapezoid is labelled afterwards by its centroid (inside the
configuration space, in which C-obstacles, in which C-targets).  Arcs come
out of the sweep: two trapezoids are adjacent across a wall (closed and
reopened at one event, overlapping y intervals) or across a segment (below
and above it over overlapping x intervals).
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon

__all__ = ["Trapezoids", "trapezoids"]


@dataclass(frozen=True)
class Trapezoids:
    """Trapezoids of an arrangement and their adjacency.

    Attributes
    ----------
    polygons : ndarray of shapely Polygon, shape (n,)
        Convex trapezoids (or triangles), disjoint interiors.
    arcs : ndarray of int, shape (m, 2)
        Pairs of adjacent trapezoids (indices into ``polygons``, i < j).
    portals : ndarray, shape (m, 2, 2)
        The shared boundary segment of each arc, metres.
    """

    polygons: np.ndarray
    arcs: np.ndarray
    portals: np.ndarray


def _segments(boundaries: Sequence[Polygon], noded: bool = False) -> np.ndarray:
    """Noded segments of the polygons' boundaries, shape (k, 4): x0, y0, x1, y1
    with (x0, y0) < (x1, y1) lexicographically (``noded``: the boundaries
    are known not to cross or touch, taken as they are)."""
    rings = shapely.boundary(np.asarray(boundaries, dtype=object))
    lines = shapely.get_parts(rings if noded else shapely.union_all(rings))
    coords, index = shapely.get_coordinates(lines, return_index=True)
    same = index[1:] == index[:-1]
    seg = np.hstack([coords[:-1][same], coords[1:][same]])
    flip = (seg[:, 2] < seg[:, 0]) | ((seg[:, 2] == seg[:, 0]) & (seg[:, 3] < seg[:, 1]))
    seg[flip] = seg[flip][:, [2, 3, 0, 1]]
    keep = (seg[:, 0] != seg[:, 2]) | (seg[:, 1] != seg[:, 3])
    return seg[keep]


class _Sweep:
    """State of the sweep: the status segments, the open trapezoid of each gap."""

    def __init__(self, seg: np.ndarray, l_tol: float) -> None:
        self.x0, self.y0, self.x1, self.y1 = (seg[:, i].tolist() for i in range(4))
        dx = seg[:, 2] - seg[:, 0]
        self.slope = np.divide(
            seg[:, 3] - seg[:, 1], dx, out=np.zeros(len(seg)), where=dx > 0
        ).tolist()
        self.l_tol = l_tol
        self.status: list[int] = []
        self.gap_id: list[int] = [-1]  # open trapezoid of each gap (-1: outside)
        self.gap_x: list[float] = [0.0]
        self.traps: list[tuple[float, float, int, int]] = []  # x_left, x_right, bottom, top
        self.arcs: list[tuple[int, int, float, float, float, float]] = []
        self.x = 0.0

    def y_at(self, e: int) -> float:
        x = self.x
        if x == self.x1[e]:
            return self.y1[e]
        if x == self.x0[e]:
            return self.y0[e]
        return self.y0[e] + self.slope[e] * (x - self.x0[e])

    def _bounds(self, first: int, last: int) -> list[float]:
        """y at the sweep line of status[first..last] (-inf / inf beyond the ends)."""
        n = len(self.status)
        return [
            -np.inf if i < 0 else np.inf if i >= n else self.y_at(self.status[i])
            for i in range(first, last + 1)
        ]

    def event(self, x: float, ys: list[float], starts: list[int]) -> None:
        """Process the vertices at ``x`` (their ys) and the segments starting there."""
        self.x = x
        status, key = self.status, self.y_at
        lo = bisect_left(status, min(ys), key=key)
        hi = bisect_right(status, max(ys), key=key)
        old_b = self._bounds(lo - 1, hi)
        mid = [e for e in status[lo:hi] if self.x1[e] != x]
        mid += starts
        mid.sort(key=lambda e: (key(e), self.slope[e]))
        closed = [self._close(g, x) for g in range(lo, hi + 1)]
        status[lo:hi] = mid
        opened = []
        for g in range(lo, lo + len(mid) + 1):
            if 0 < g < len(status):
                opened.append(len(self.traps))
                self.traps.append((x, x, -1, -1))  # filled when closed
            else:
                opened.append(-1)
        self.gap_id[lo : hi + 1] = opened
        self.gap_x[lo : hi + 1] = [x] * len(opened)
        self._wall_arcs(x, closed, old_b, opened, self._bounds(lo - 1, lo + len(mid)))

    def _close(self, g: int, x: float) -> int:
        tid = self.gap_id[g]
        if tid >= 0:
            self.traps[tid] = (self.gap_x[g], x, self.status[g - 1], self.status[g])
        return tid

    def _wall_arcs(self, x, closed, old_b, opened, new_b) -> None:
        """Arcs between the trapezoids closed and opened at the wall x."""
        i = j = 0
        while i < len(closed) and j < len(opened):
            lo = max(old_b[i], new_b[j])
            hi = min(old_b[i + 1], new_b[j + 1])
            if hi - lo > self.l_tol and closed[i] >= 0 and opened[j] >= 0:
                self.arcs.append((closed[i], opened[j], x, lo, x, hi))
            if old_b[i + 1] < new_b[j + 1]:
                i += 1
            else:
                j += 1


def _edge_arcs(seg: np.ndarray, traps: np.ndarray, l_tol: float) -> np.ndarray:
    """Arcs across the segments: a trapezoid below and one above, x overlap > 0.

    Returns shape (m, 6): the two trapezoids, then the portal (x0, y0, x1, y1).
    """
    xl, xr = traps[:, 0].tolist(), traps[:, 1].tolist()
    below: dict[int, list[int]] = {}
    above: dict[int, list[int]] = {}
    order = np.argsort(traps[:, 0], kind="stable").tolist()
    bottoms, tops = traps[:, 2].astype(np.intp).tolist(), traps[:, 3].astype(np.intp).tolist()
    for t in order:
        below.setdefault(tops[t], []).append(t)
        above.setdefault(bottoms[t], []).append(t)
    out: list[tuple[int, int, int, float, float]] = []
    for e, lows in below.items():
        highs = above.get(e)
        if not highs:
            continue
        i = j = 0
        while i < len(lows) and j < len(highs):
            a, b = lows[i], highs[j]
            xa, xb = max(xl[a], xl[b]), min(xr[a], xr[b])
            if xb - xa > l_tol:
                out.append((a, b, e, xa, xb))
            if xr[a] < xr[b]:
                i += 1
            else:
                j += 1
    if not out:
        return np.zeros((0, 6))
    arr = np.array(out)
    e = arr[:, 2].astype(np.intp)
    ya, yb = _y_at(seg, e, arr[:, 3]), _y_at(seg, e, arr[:, 4])
    return np.column_stack([arr[:, :2], arr[:, 3], ya, arr[:, 4], yb])


def trapezoids(boundaries: Sequence[Polygon], l_tol: float, *, noded: bool = False) -> Trapezoids:
    """The vertical decomposition of the arrangement of the polygons' boundaries.

    Parameters
    ----------
    boundaries : sequence of shapely Polygon
        The first is the outer region (everything outside it is dropped);
        all boundaries are noded together.
    l_tol : float
        Shortest portal kept, metres.
    noded : bool
        The boundaries neither cross nor touch (and are simple rings): skip
        the noding overlay.

    Returns
    -------
    Trapezoids
        Every trapezoid inside the first polygon (labels are the caller's).
    """
    seg = _segments(boundaries, noded)
    sw = _Sweep(seg, l_tol)
    pts = np.vstack([seg[:, :2], seg[:, 2:]])
    xs, inv = np.unique(pts[:, 0], return_inverse=True)
    nonvert = seg[:, 0] < seg[:, 2]
    ev_start: list[list[int]] = [[] for _ in xs]
    for e in np.flatnonzero(nonvert).tolist():
        ev_start[inv[e]].append(e)
    ys_of: list[list[float]] = [[] for _ in xs]
    for p, y in zip(inv.tolist(), pts[:, 1].tolist(), strict=True):
        ys_of[p].append(y)
    for i, x in enumerate(xs.tolist()):
        sw.event(x, ys_of[i], ev_start[i])
    traps = np.array(sw.traps, dtype=float).reshape(-1, 4)
    arcs = np.vstack([np.array(sw.arcs).reshape(-1, 6), _edge_arcs(seg, traps, l_tol)])
    pairs = np.sort(arcs[:, :2].astype(np.intp), axis=1)
    return Trapezoids(_polygons(seg, traps), pairs, arcs[:, 2:].reshape(-1, 2, 2))


def _y_at(seg: np.ndarray, e: np.ndarray, x: np.ndarray) -> np.ndarray:
    """y of segments ``e`` at ``x`` (the end points' own y at their x), vectorised."""
    x0, y0, x1, y1 = seg[e].T
    dx = x1 - x0
    t = np.divide(x - x0, dx, out=np.zeros(len(e)), where=dx > 0)
    y = y0 + t * (y1 - y0)
    y = np.where(x == x0, y0, y)
    return np.where(x == x1, y1, y)


def _polygons(seg: np.ndarray, traps: np.ndarray) -> np.ndarray:
    """The trapezoids as shapely polygons (repeated corners of triangles dropped)."""
    xa, xb = traps[:, 0], traps[:, 1]
    b, top = traps[:, 2].astype(np.intp), traps[:, 3].astype(np.intp)
    coords = np.empty((len(traps), 4, 2))
    coords[:, 0] = np.c_[xa, _y_at(seg, b, xa)]
    coords[:, 1] = np.c_[xb, _y_at(seg, b, xb)]
    coords[:, 2] = np.c_[xb, _y_at(seg, top, xb)]
    coords[:, 3] = np.c_[xa, _y_at(seg, top, xa)]
    polys = shapely.polygons(coords)
    return shapely.remove_repeated_points(polys)  # counter-clockwise, as built
