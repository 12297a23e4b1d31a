"""The sweep-line decomposition's cells and graph (``decompose(..., method="sweep")``).

The trapezoids of :mod:`mpsensor.decomposition.trapezoidal` (a vertical
decomposition of the arrangement of C, the C-obstacles and the C-targets),
labelled by their centroids: those inside a C-obstacle dropped, the others
void or observation cells of the C-targets that contain them.  Arcs are the
sweep's adjacencies (shared walls and shared segments).
"""

from __future__ import annotations

import gc
from contextlib import contextmanager

import networkx as nx
import numpy as np
import shapely
from shapely.geometry import Polygon

from mpsensor.decomposition.trapezoidal import trapezoids

__all__: list[str] = []


@contextmanager
def _gc_paused():
    """The cyclic garbage collector off while ~10^4 cells and arcs are built.

    None of them is garbage, yet their allocation triggers full collections
    (a third of the sweep's time on the planning benchmark's field).
    """
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def _disjoint_inside(cspace: Polygon, cobs: list[Polygon]) -> bool:
    """Whether the C-obstacles lie strictly inside C and pairwise apart."""
    if not cobs:
        return True
    arr = np.asarray(cobs, dtype=object)
    if not shapely.contains_properly(cspace, arr).all():
        return False
    a, b = shapely.STRtree(arr).query(arr, predicate="intersects")
    return bool(np.all(a == b))


def _sweep_graph(cspace, cobs, live, l_tol: float, disjoint: bool) -> nx.Graph:
    """The connectivity graph of the sweep-line trapezoids (free ones, labelled)."""
    if disjoint:
        clipped = cobs
    else:
        clipped = shapely.intersection(np.asarray(cobs, dtype=object), cspace).tolist()
        clipped = [p for p in clipped if p.area > 0]
    pills = [p for _, p in live]
    tz = trapezoids([cspace, *clipped, *pills], l_tol, noded=disjoint and not pills)
    polys = tz.polygons
    cen = shapely.centroid(polys)
    keep = shapely.area(polys) > 0
    if cobs:
        hit = shapely.STRtree(cobs).query(cen, predicate="within")[0]
        keep[hit] = False
    labels: list[set[int]] = [set() for _ in polys]
    if live:
        pt, pj = shapely.STRtree([p for _, p in live]).query(cen, predicate="within")
        for t, j in zip(pt.tolist(), pj.tolist(), strict=True):
            labels[t].add(live[j][0])
    ids = np.full(len(polys), -1, dtype=np.intp)
    ids[keep] = np.arange(int(keep.sum()))
    xy = shapely.get_coordinates(cen)
    areas = shapely.area(polys)
    g = nx.Graph()
    g.add_nodes_from(
        (
            int(ids[t]),
            {
                "polygon": polys[t],
                "kind": "observation" if labels[t] else "void",
                "centroid": xy[t].copy(),
                "track": frozenset(labels[t]),
                "area": float(areas[t]),
            },
        )
        for t in np.flatnonzero(keep).tolist()
    )
    a, b = ids[tz.arcs[:, 0]], ids[tz.arcs[:, 1]]
    ok = (a >= 0) & (b >= 0)
    dist = np.linalg.norm(xy[tz.arcs[:, 0]] - xy[tz.arcs[:, 1]], axis=1)
    g.add_edges_from(
        (i, j, {"portal": portal, "distance": d})
        for i, j, portal, d in zip(
            a[ok].tolist(), b[ok].tolist(), tz.portals[ok], dist[ok].tolist(), strict=True
        )
    )
    return g
