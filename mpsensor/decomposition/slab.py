"""The slab decomposition (the default of :func:`mpsensor.decomposition.decompose`).

A vertical slab decomposition: walls through every vertex and edge crossing
of the arrangement, across all of the configuration space, computed with
shapely set operations slab by slab; inside a slab no vertex lies strictly
between the walls, so every piece is a convex trapezoid.  Horizontally
adjacent trapezoids with the same track set are then merged greedily while
their union stays convex to an area tolerance (its convex hull may exceed it
by ``max(REL_TOL L^2, 1e-9 area)``, L the side of S), so a merged cell can be
slightly non-convex: the channel's funnel cuts such cells at their reflex
vertices (``mpsensor.channel.funnel.reflex_chords``).  Arcs join cells
whose boundaries share a segment of positive length (to a tolerance band).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import networkx as nx
import numpy as np
import shapely
from shapely.geometry import Polygon, box

__all__ = ["slab_cells"]

#: Relative area / length tolerance of the decomposition (times L^2 or L).
REL_TOL = 1e-9


def _xs_of(geoms: Sequence[Any]) -> np.ndarray:
    """x-coordinates of every vertex of the geometries."""
    return np.concatenate([shapely.get_coordinates(g)[:, 0] for g in geoms if g is not None])


def _crossing_xs(polys: Sequence[Polygon]) -> list[float]:
    """x-coordinates of the crossings between the boundaries of the polygons."""
    xs: list[float] = []
    bounds = [p.boundary for p in polys]
    tree = shapely.STRtree(bounds)
    pairs = tree.query(bounds, predicate="intersects")
    for a, b in zip(*pairs, strict=True):
        if a < b:
            inter = shapely.intersection(bounds[a], bounds[b])
            xs.extend(shapely.get_coordinates(inter)[:, 0].tolist())
    return xs


def _parts(geom: Any, tol: float) -> list[Polygon]:
    """Polygonal parts of a geometry with area > tol."""
    if geom.is_empty:
        return []
    if geom.geom_type == "Polygon":
        return [geom] if geom.area > tol else []
    return [g for g in getattr(geom, "geoms", []) if g.geom_type == "Polygon" and g.area > tol]


def _clean(poly: Polygon, tol: float) -> Polygon:
    """Drop repeated and collinear vertices (keeps the polygon exact)."""
    return shapely.simplify(poly, tol * 1e-3).normalize()


def _is_convex(poly: Polygon, tol: float) -> bool:
    return poly.convex_hull.area - poly.area <= max(tol, 1e-9 * poly.area)


def slab_cells(
    cspace: Polygon,
    cobs: list[Polygon],
    live: list[tuple[int, Polygon]],
    side: float,
    *,
    merge: bool = True,
) -> list[tuple[Polygon, frozenset[int]]]:
    """Cells (polygon, track set) of the slab decomposition of C minus the C-obstacles.

    Parameters
    ----------
    cspace : shapely Polygon
        The configuration space (a box).
    cobs : list of shapely Polygon
        C-obstacles.
    live : list of (int, shapely Polygon)
        Track ids and their C-targets (clipped to ``cspace``).
    side : float
        L, metres: the tolerances are ``REL_TOL`` times L (lengths) and L^2
        (areas).
    merge : bool
        Merge horizontally adjacent trapezoids while the union stays convex.

    Returns
    -------
    list of (shapely Polygon, frozenset of int)
    """
    l_tol = REL_TOL * side
    a_tol = REL_TOL * side * side
    dust = 1e-4 * a_tol  # pieces below this area are rounding dust (dropped)
    walls = _slab_walls(cspace, cobs, [p for _, p in live], l_tol)
    _, y0, _, y1 = cspace.bounds

    cells: list[tuple[Polygon, frozenset[int]]] = []
    slab_of: list[int] = []
    grid = 1e-12 * side
    # Work slab by slab with only the local C-obstacles and C-targets (STR
    # trees), so the cost grows with the local complexity, not with all of it.
    ob_tree = shapely.STRtree(cobs) if cobs else None
    pill_tree = shapely.STRtree([p for _, p in live]) if live else None
    for s, (xa, xb) in enumerate(zip(walls[:-1], walls[1:], strict=True)):
        slab = box(xa, y0 - 1.0, xb, y1 + 1.0)
        region = cspace.intersection(slab)
        if ob_tree is not None:
            near = ob_tree.query(slab, predicate="intersects")
            if len(near):
                region = region.difference(shapely.union_all([cobs[i] for i in near]))
        pieces = [(p, frozenset()) for p in _parts(region, dust)]
        near_pills = (
            [] if pill_tree is None else sorted(pill_tree.query(slab, predicate="intersects"))
        )
        for j, pill in (live[i] for i in near_pills):
            nxt = []
            for p, lab in pieces:
                inside, outside = _split(p, pill, dust, grid)
                nxt += [(q, lab | {j}) for q in inside]
                nxt += [(q, lab) for q in outside]
            pieces = nxt
        for p, lab in pieces:
            cells.append((_clean(p, l_tol), lab))
            slab_of.append(s)

    if merge:
        cells = _merge(cells, slab_of, walls, a_tol, l_tol)
    return cells


def _slab_walls(cspace: Polygon, cobs: list[Polygon], pills: list[Polygon], l_tol: float):
    """The slab walls (x, increasing): every vertex and every boundary crossing
    of the arrangement, walls closer than ``l_tol`` merged, the last at the
    right edge of the configuration space."""
    polys = [cspace, *[c.intersection(cspace) for c in cobs], *pills]
    polys = [p for p in polys if not p.is_empty and p.area > 0]
    xs = np.concatenate([_xs_of(polys), np.asarray(_crossing_xs(polys))])
    x0, _, x1, _ = cspace.bounds
    xs = np.unique(np.clip(xs, x0, x1))
    walls = [xs[0]]
    for x in xs[1:]:  # drop walls closer than the tolerance
        if x - walls[-1] > l_tol:
            walls.append(x)
    walls[-1] = x1
    return walls


def _cell_graph(cells: list[tuple[Polygon, frozenset[int]]], l_tol: float) -> nx.Graph:
    """The connectivity graph: a node per cell (its attributes), an arc per portal."""
    g = nx.Graph()
    for i, (p, lab) in enumerate(cells):
        c = p.centroid
        g.add_node(
            i,
            polygon=p,
            kind="observation" if lab else "void",
            centroid=np.array([c.x, c.y]),
            track=lab,
            area=p.area,
        )
    _connect(g, [p for p, _ in cells], l_tol)
    return g


def _split(p: Polygon, pill: Polygon, a_tol: float, grid: float):
    """Parts of ``p`` inside and outside ``pill``; the floating overlay first,
    GEOS's snap-rounding overlay (grid ``grid``) when the floating one does
    not conserve the area (it can fail on near-coincident edges)."""
    inside = _parts(p.intersection(pill), a_tol)
    outside = _parts(p.difference(pill), a_tol)
    if abs(sum(q.area for q in inside) + sum(q.area for q in outside) - p.area) > a_tol:
        inside = _parts(shapely.intersection(p, pill, grid_size=grid), a_tol)
        outside = _parts(shapely.difference(p, pill, grid_size=grid), a_tol)
    return inside, outside


def _merge(cells, slab_of, walls, a_tol, l_tol):
    """Greedy left-to-right merge of trapezoids across slab walls: merge a cell
    with a cell of the next slab when they share one full wall segment (the
    left cell's right side equals the right cell's left side), have the same
    track set, and their union is convex."""
    polys = [p for p, _ in cells]
    labs = [lab for _, lab in cells]
    alive = [True] * len(cells)
    by_slab: dict[int, list[int]] = {}
    for i, s in enumerate(slab_of):
        by_slab.setdefault(s, []).append(i)
    # cells of slab s (merged ones included) end at wall s + 1
    for s in range(len(walls) - 2):
        x = walls[s + 1]
        right = by_slab.get(s + 1, [])
        left = [i for i in by_slab.get(s, []) if alive[i]]
        for i in left:
            ei = _wall_side(polys[i], x, l_tol)
            if ei is None:
                continue
            for j in right:
                if not alive[j] or labs[j] != labs[i]:
                    continue
                ej = _wall_side(polys[j], x, l_tol)
                if ej is None or abs(ej[0] - ei[0]) > l_tol or abs(ej[1] - ei[1]) > l_tol:
                    continue
                u = shapely.union(polys[i], polys[j])
                if u.geom_type != "Polygon":
                    # the shared wall's ends differ in the last bits (the
                    # overlay then keeps two parts): snap the right cell's
                    # vertices within l_tol onto the left cell's, so that
                    # whether two cells merge does not hang on rounding
                    u = shapely.union(polys[i], shapely.snap(polys[j], polys[i], l_tol))
                # GEOS's floating overlay can fail on near-coincident edges:
                # accept the union only if it conserves the area
                conserved = abs(u.area - polys[i].area - polys[j].area) <= a_tol
                if conserved and u.geom_type == "Polygon" and _is_convex(u, a_tol):
                    polys[j] = _clean(u, l_tol)
                    alive[i] = False
                    break
    return [(polys[i], labs[i]) for i in range(len(polys)) if alive[i]]


def _wall_side(poly: Polygon, x: float, tol: float) -> tuple[float, float] | None:
    """(y_min, y_max) of the polygon's side on the vertical line at x."""
    c = np.asarray(poly.exterior.coords)
    on = np.abs(c[:, 0] - x) <= tol
    if on.sum() < 2:
        return None
    ys = c[on, 1]
    return float(ys.min()), float(ys.max())


def _connect(g: nx.Graph, polys: list[Polygon], l_tol: float) -> None:
    """Arcs between cells whose boundaries share a segment of positive length."""
    if len(polys) < 2:
        return
    tree = shapely.STRtree(polys)
    # candidates within l_tol, not only those that intersect: two cells whose
    # shared edge is offset by the last bits must not lose their arc
    a, b = tree.query(polys, predicate="dwithin", distance=l_tol)
    keep = a < b
    a, b = a[keep], b[keep]
    if not len(a):
        return
    arr = np.asarray(polys, dtype=object)
    # The part of a's boundary within eps of b's boundary: robust to the
    # last-digit offsets that shapely's overlay leaves between two cells that
    # share an edge (an exact line intersection would then be only points).
    shared = shapely.intersection(
        shapely.boundary(arr[a]), shapely.buffer(shapely.boundary(arr[b]), l_tol)
    )
    lengths = shapely.length(shared)
    for i, j, geom, length in zip(a, b, shared, lengths, strict=True):
        if length <= 2 * l_tol:
            continue
        coords = shapely.get_coordinates(geom)
        # the shared boundary of two convex cells is one segment: its two
        # farthest points
        diff = coords[:, None, :] - coords[None, :, :]
        far = np.unravel_index(np.argmax(np.einsum("ijk,ijk->ij", diff, diff)), diff.shape[:2])
        portal = coords[list(far)]
        ci, cj = g.nodes[int(i)]["centroid"], g.nodes[int(j)]["centroid"]
        g.add_edge(int(i), int(j), portal=portal, distance=float(np.linalg.norm(ci - cj)))
