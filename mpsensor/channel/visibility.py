r"""The shortest obstacle-free path: A* on the visibility graph, built as it is searched.

A shortest path in :math:`\mathcal C_{free}` (a polygon with holes) is a
polyline that bends only at reflex vertices of its boundary (C-obstacle
corners seen from the free side), along segments tangent to the boundary at
both ends, turning towards the obstacle at each bend (taut).  Given the
length ``bound`` of any obstacle-free path from ``a`` to ``b`` (e.g. the
channel's), only the vertices ``v`` with ``|a - v| + |v - b| <= bound`` (an
ellipse) can lie on a path no longer.  A* with the straight-line heuristic
searches the visibility graph of those vertices without building it: from
the corner it settles it tests only the segments that are tangent at both
ends, taut, would shorten the tentative length of their far end, and could
still end below the best length known (:math:`g + |v - b| \le` upper bound).
The answer is the shortest path in :math:`\mathcal C_{free}`, whatever the
cells: it depends on the free-space polygon alone.

A segment is seen when :math:`\mathcal C_{free}` grown by the package's
``1e-9 max(1, perimeter)`` covers it (nothing shrunk: C-obstacles that touch
or overlap each other or the boundary of C leave no gap).  Most tested
segments are blocked, and ``covers`` must scan the whole segment; a blocked
one is found first by ``intersects`` against the C-obstacles shrunk by twice
that padding (it stops at the first crossing): what enters them leaves the
grown free space, so the pre-test only rejects, and ``covers`` decides the
rest.  The vertices are those of the free-space polygon itself, so the points
where C-obstacle boundaries cross are ring vertices too (never bends: the
free space is convex there).
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from shapely.geometry.polygon import orient

from mpsensor.channel.waypoints import _padded_free_space
from mpsensor.decomposition import CellDecomposition

__all__: list[str] = []


@dataclass(frozen=True)
class _Corners:
    """The candidate bends of one decomposition's :math:`\\mathcal C_{free}`.

    Attributes
    ----------
    points, prev, next : ndarray, shape (n, 2)
        The reflex vertices and their ring neighbours, metres.
    free : shapely geometry
        :math:`\\mathcal C_{free}` grown by ``1e-9 max(1, perimeter)``, prepared.
    blocked : shapely geometry
        The C-obstacles (C minus :math:`\\mathcal C_{free}`) shrunk by twice
        that padding, prepared.
    """

    points: np.ndarray
    prev: np.ndarray
    next: np.ndarray
    free: Any
    blocked: Any

    def sees(self, p: np.ndarray, qs: np.ndarray) -> np.ndarray:
        """Whether each segment ``p -> qs[i]`` lies in the grown free space (shape (m,))."""
        lines = shapely.linestrings(np.stack([np.broadcast_to(p, qs.shape), qs], axis=1))
        out = ~shapely.intersects(self.blocked, lines)
        idx = np.flatnonzero(out)
        if len(idx):
            out[idx] = shapely.covers(self.free, lines[idx])
        return out


def _corners(dec: CellDecomposition) -> _Corners:
    """The reflex vertices of :math:`\\mathcal C_{free}` (seen from the free
    side), their ring neighbours and the two test geometries; built once per
    decomposition (kept on it)."""
    cached = dec.__dict__.get("_visibility_corners")
    if cached is None:
        v, prv, nxt = [], [], []
        for poly in shapely.get_parts(dec.free_space):
            # exterior counter-clockwise, holes clockwise: the free side is left
            poly = orient(poly, 1.0)
            for ring in (poly.exterior, *poly.interiors):
                r = np.asarray(ring.coords)[:-1]
                p, q = np.roll(r, 1, axis=0), np.roll(r, -1, axis=0)
                e1, e2 = r - p, q - r
                reflex = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] < 0  # a right turn
                v.append(r[reflex])
                prv.append(p[reflex])
                nxt.append(q[reflex])
        v, prv, nxt = (np.vstack(x) if x else np.zeros((0, 2)) for x in (v, prv, nxt))
        pad = 1e-9 * max(1.0, dec.configuration_space.length)
        blocked = dec.configuration_space.difference(dec.free_space).buffer(-2 * pad)
        shapely.prepare(blocked)
        cached = _Corners(v, prv, nxt, _padded_free_space(dec), blocked)
        object.__setattr__(dec, "_visibility_corners", cached)
    return cached


def _tangent(v, prv, nxt, d):
    """Whether the line through each vertex along ``d`` keeps both ring
    neighbours on one side (shapes (n, 2), or (2,) broadcast)."""
    c1 = d[..., 0] * (prv - v)[..., 1] - d[..., 1] * (prv - v)[..., 0]
    c2 = d[..., 0] * (nxt - v)[..., 1] - d[..., 1] * (nxt - v)[..., 0]
    return c1 * c2 >= 0


def _cross(u: np.ndarray, w: np.ndarray) -> np.ndarray:
    return u[..., 0] * w[..., 1] - u[..., 1] * w[..., 0]


#: Thin ellipses searched first by :func:`shortest_path` (bound as a multiple
#: of ``|a - b|``): the channel's path (the bound tried after them) can be
#: several times longer than the shortest.
SLACKS = (1.01, 1.05, 1.25)


def shortest_path(
    dec: CellDecomposition, a: np.ndarray, b: np.ndarray, bound: float | None = None
) -> np.ndarray | None:
    """The shortest obstacle-free path from ``a`` to ``b``, if no longer than a bound.

    Parameters
    ----------
    dec : CellDecomposition
    a, b : ndarray, shape (2,)
        Points of :math:`\\mathcal C_{free}`, metres.
    bound : float, optional
        Length of a known obstacle-free path from ``a`` to ``b``, metres;
        default: the thin ellipses ``s |a - b|`` for ``s`` in
        :data:`SLACKS`, one after the other.

    Returns
    -------
    ndarray, shape (m, 2) or None
        ``a``, the bends, ``b``: the shortest path (a path found within an
        ellipse is the shortest, since any shorter one lies in it too);
        ``None`` when none of length at most the bound times ``1 + 1e-9`` is
        found.
    """
    corners = _corners(dec)
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if corners.free.covers(shapely.LineString([a, b])):
        return np.array([a, b])
    straight = float(np.hypot(*(b - a)))
    pts = corners.points
    reach = np.linalg.norm(pts - a, axis=1) + np.linalg.norm(pts - b, axis=1)
    for upper in [s * straight for s in SLACKS] if bound is None else [bound]:
        upper *= 1 + 1e-9
        path = _astar(corners, np.flatnonzero(reach <= upper), a, b, upper)
        if path is not None:
            return path
    return None


@dataclass(frozen=True)
class _Graph:
    """The nodes of one search: the corners in the ellipse (0 .. n-1), ``a`` (n), ``b`` (n + 1).

    Attributes
    ----------
    pts : ndarray, shape (n + 2, 2)
        Node positions, metres.
    prev, next : ndarray, shape (n, 2)
        Ring neighbours of the corners, metres.
    inward : ndarray, shape (n, 2)
        ``prev + next - 2 corner``: into the C-obstacle's wedge.
    h : ndarray, shape (n + 2,)
        Straight-line distance to ``b``, metres.
    """

    pts: np.ndarray
    prev: np.ndarray
    next: np.ndarray
    inward: np.ndarray
    h: np.ndarray


def _candidates(gr: _Graph, done: np.ndarray, u: int, gu: float, w: int, upper: float):
    """Segments from the settled node ``u`` (reached from ``w`` at length ``gu``)
    that a shortest path can take: to an unsettled node, tangent at both ends,
    taut at ``u``, ending below ``upper`` with the straight line to ``b``.

    Returns
    -------
    f, g : list of float
        Key (length through the segment + distance to ``b``) and length, sorted by key.
    nodes : list of int
    """
    n = len(gr.prev)
    d = gr.pts - gr.pts[u]
    gn = gu + np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2)
    fn = gn + gr.h
    # unsettled, in the ellipse of foci u and b
    cand = np.flatnonzero((fn <= upper) & ~done)
    d, gn, fn = d[cand], gn[cand], fn[cand]
    ok = np.ones(len(cand), dtype=bool)
    corner = cand < n
    c = cand[corner]
    ok[corner] = _tangent(gr.pts[c], gr.prev[c], gr.next[c], d[corner])
    if u < n:
        ok &= _tangent(gr.pts[u], gr.prev[u], gr.next[u], d)
        # taut: the path turns towards the C-obstacle at u (or goes straight on)
        d_in = gr.pts[u] - gr.pts[w]
        ok &= _cross(d_in, d) * _cross(d_in, gr.inward[u]) >= 0
    order = np.flatnonzero(ok)[np.argsort(fn[ok], kind="stable")]
    return fn[order].tolist(), gn[order].tolist(), cand[order].tolist()


def _astar(corners: _Corners, sel: np.ndarray, a, b, upper: float) -> np.ndarray | None:
    """Lazy A* from ``a`` (node n) to ``b`` (node n + 1) over the corners ``sel`` (nodes 0 .. n-1).

    A settled node keeps its candidate segments untested, sorted by key (the
    length of the path through the segment plus the straight line to ``b``);
    the heap holds each node's next one.  A popped segment is tested only if
    its far end is not settled yet, and settles it when seen: the first seen
    is the shortest (the heuristic is consistent; a blocked segment only
    drops out).
    """
    n = len(sel)
    v = corners.points[sel]
    p, q = corners.prev[sel], corners.next[sel]
    pts = np.vstack([v, a, b])
    gr = _Graph(pts, p, q, p + q - 2 * v, np.linalg.norm(pts - b, axis=1))
    pred = np.full(n + 2, -1)
    done = np.zeros(n + 2, dtype=bool)
    done[n] = True
    lists = [(*_candidates(gr, done, n, 0.0, -1, upper), n)]
    heap = [(lists[0][0][0], 0, 0)] if lists[0][0] else []
    while heap:
        f, k, i = heapq.heappop(heap)
        if f > upper:
            break
        fs, gs, nodes, w = lists[k]
        if i + 1 < len(fs):
            heapq.heappush(heap, (fs[i + 1], k, i + 1))
        u = nodes[i]
        if done[u] or not corners.sees(pts[w], pts[u][None])[0]:
            continue
        done[u], pred[u] = True, w
        if u == n + 1:
            break
        nxt = _candidates(gr, done, u, gs[i], w, upper)
        if nxt[0]:
            lists.append((*nxt, u))
            heapq.heappush(heap, (nxt[0][0], len(lists) - 1, 0))
    if not done[n + 1]:
        return None
    path = [n + 1]
    while path[-1] != n:
        path.append(int(pred[path[-1]]))
    return pts[path[::-1]]
