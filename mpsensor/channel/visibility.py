r"""The shortest obstacle-free path: a visibility graph inside an ellipse.

A shortest path in :math:`\mathcal C_{free}` (a polygon with holes) is a
polyline that bends only at reflex vertices of its boundary (C-obstacle
corners seen from the free side), along segments tangent to the boundary at
both ends.  Given the length ``bound`` of any obstacle-free path from ``a``
to ``b`` (e.g. the channel's), only the vertices ``v`` with
``|a - v| + |v - b| <= bound`` (an ellipse) can lie on a shorter one.  Those
vertices, their tangent segments that :math:`\mathcal C_{free}` covers
(grown by the package's ``1e-9 max(1, perimeter)``, nothing shrunk), and
Dijkstra give the shortest path: the same for any cell decomposition of the
same :math:`\mathcal C_{free}`.  The vertices are those of the free-space
polygon itself, so C-obstacles that touch or overlap each other or the
boundary of C leave no gap between them, and the points where their
boundaries cross are ring vertices too (they are never bends: the free
space is convex there).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import shapely
from scipy.sparse.csgraph import dijkstra
from shapely.geometry.polygon import orient

from mpsensor.channel.waypoints import _padded_free_space
from mpsensor.decomposition import CellDecomposition

__all__: list[str] = []

#: Most C-obstacle vertices inside the ellipse for which the visibility graph
#: is built (about ``n^2 / 8`` segment tests); beyond it the channel's path
#: is kept.
MAX_VERTICES = 400


def _vertices(dec: CellDecomposition):
    """Candidate bends (the reflex vertices of :math:`\\mathcal C_{free}`, seen
    from the free side), their ring neighbours, and the padded free space;
    built once per decomposition (kept on it)."""
    cached = dec.__dict__.get("_visibility")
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
        cached = (v, prv, nxt, _padded_free_space(dec))
        object.__setattr__(dec, "_visibility", cached)
    return cached


def _tangent(v, prv, nxt, d):
    """Whether the line through each vertex along ``d`` keeps both ring
    neighbours on one side (shapes (n, 2))."""
    c1 = d[:, 0] * (prv - v)[:, 1] - d[:, 1] * (prv - v)[:, 0]
    c2 = d[:, 0] * (nxt - v)[:, 1] - d[:, 1] * (nxt - v)[:, 0]
    return c1 * c2 >= 0


#: Growing ellipses tried first (bound as a multiple of ``|a - b|``): a path
#: found within one is the shortest, and most are found in a thin one.
SLACKS = (1.02, 1.1, 1.4)


def shortest_path(
    dec: CellDecomposition, a: np.ndarray, b: np.ndarray, bound: float
) -> np.ndarray | None:
    """The shortest obstacle-free path from ``a`` to ``b``, if shorter than ``bound``.

    Parameters
    ----------
    dec : CellDecomposition
    a, b : ndarray, shape (2,)
        Points of :math:`\\mathcal C_{free}`, metres.
    bound : float
        Length of a known obstacle-free path from ``a`` to ``b``, metres.

    Returns
    -------
    ndarray, shape (m, 2) or None
        ``a``, the bends, ``b``; ``None`` when more than
        :data:`MAX_VERTICES` vertices lie in the ellipse or no path shorter
        than ``bound`` is found.

    Notes
    -----
    Ellipses of bound ``s |a - b|`` for ``s`` in :data:`SLACKS` are tried
    before ``bound``: a path found in an ellipse is the shortest, since any
    shorter one lies in it too.
    """
    verts, prv, nxt, free = _vertices(dec)
    if free.covers(shapely.LineString([a, b])):
        return np.array([a, b], dtype=float)
    straight = float(np.hypot(*(b - a)))
    for slack in SLACKS:
        if slack * straight < bound:
            path = _within(verts, prv, nxt, free, a, b, slack * straight)
            if path is not None:
                return path
    return _within(verts, prv, nxt, free, a, b, bound)


def _within(verts, prv, nxt, free, a, b, bound):
    """The shortest path shorter than ``bound`` on the ellipse's visibility graph, or None."""
    reach = np.linalg.norm(verts - a, axis=1) + np.linalg.norm(verts - b, axis=1)
    sel = np.flatnonzero(reach <= bound * (1 + 1e-9))
    n = len(sel)
    if n > MAX_VERTICES or n == 0:
        return None
    pts = np.vstack([verts[sel], a, b])
    v, p, q = verts[sel], prv[sel], nxt[sel]
    r, c = np.triu_indices(n, 1)
    d = pts[c] - pts[r]
    da, db = np.linalg.norm(v - a, axis=1), np.linalg.norm(v - b, axis=1)
    span = np.linalg.norm(d, axis=1)
    # a segment on a shorter path: a ... u -> w ... b, in either direction
    short = np.minimum(da[r] + db[c], da[c] + db[r]) + span <= bound * (1 + 1e-9)
    ok = short & _tangent(v[r], p[r], q[r], d) & _tangent(v[c], p[c], q[c], d)
    r, c = [r[ok]], [c[ok]]
    idx = np.arange(n)
    for end in (n, n + 1):
        keep = _tangent(v, p, q, pts[idx] - pts[end])
        r.append(np.full(int(keep.sum()), end))
        c.append(idx[keep])
    r, c = np.concatenate(r), np.concatenate(c)
    lines = shapely.linestrings(np.stack([pts[r], pts[c]], axis=1))
    seen = shapely.covers(free, lines)
    r, c = r[seen], c[seen]
    w = np.maximum(np.linalg.norm(pts[r] - pts[c], axis=1), 1e-300)  # 0 is "no arc"
    graph = sp.csr_matrix((w, (r, c)), shape=(n + 2, n + 2))
    dist, pred = dijkstra(graph, directed=False, indices=n, return_predecessors=True)
    if not dist[n + 1] < bound:
        return None
    path = [n + 1]
    while path[-1] != n:
        path.append(int(pred[path[-1]]))
    return pts[path[::-1]]
