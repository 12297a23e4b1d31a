r"""Cell decomposition of the configuration space and the connectivity graph (sec. 3.2).

For one sensor (convex platform :math:`\mathcal A` at a fixed heading,
sensing radius :math:`r`):

- the configuration space :math:`\mathcal C` is S shrunk by the platform
  (positions at which the platform lies inside S);
- C-obstacles (App. D): each convex obstacle Minkowski-summed with the
  reflected platform (:func:`mpsensor.geometry.c_obstacle`), exact;
- C-targets (Def. 3.7): the estimated track (its chord in S) grown by the
  sensing footprint (:meth:`mpsensor.footprint.Footprint.grow`; for the
  paper's disk isotropically by :math:`r`, the pill of Fig. 3.2), clipped to
  :math:`\mathcal C`.  The pill is approximated by an **inscribed** convex
  polygon (``quad_segs`` segments per quarter circle, vertices on the exact
  arcs), so every configuration of an observation cell truly sees the track
  (Def. 3.2); the polygon misses at most a sliver of depth
  :math:`r\,(1 - \cos(\pi / (4\,\mathrm{quad\_segs})))` (0.48 % of r for the
  default 8);
- decomposition: (I) :math:`\mathcal C_{void}` = C minus C-obstacles and
  C-targets and (II) each C-target minus the C-obstacles, split so that each
  cell lies in one fixed set of C-targets, into convex cells with disjoint
  interiors; (III) the connectivity graph (Def. 3.3).

Method: a vertical slab decomposition (the walls of the vertical
decomposition of Fig. 3.3, drawn through every vertex and edge crossing of
the arrangement), computed with shapely set operations slab by slab; inside
a slab no vertex lies strictly between the walls, so every piece is a convex
trapezoid.  Horizontally adjacent trapezoids with the same track set are
then merged greedily while their union stays convex, which removes most of
the walls that the full vertical decomposition would not have.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import networkx as nx
import numpy as np
import shapely
import shapely.ops
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import Polygon, box

from mpsensor._validation import (
    as_float_array,
    check_instance,
    check_int,
    check_points,
    check_positive,
    fail,
)
from mpsensor.footprint import DiskFootprint, Footprint
from mpsensor.geometry import c_obstacle
from mpsensor.scenario import Platform, Workspace
from mpsensor.trapezoidal import trapezoids

__all__ = ["CellDecomposition", "c_target", "configuration_space", "decompose", "map_cell_centre"]

#: Relative area / length tolerance of the decomposition (times L^2 or L).
REL_TOL = 1e-9


def configuration_space(workspace: Workspace, platform: Platform | None) -> Polygon:
    """:math:`\\mathcal C`: reference-point positions with the platform (heading 0) in S."""
    side = workspace.side
    if platform is None:
        return box(0.0, 0.0, side, side)
    v = platform.placed((0.0, 0.0), 0.0)
    lo, hi = v.min(axis=0), v.max(axis=0)
    if np.any(hi - lo >= side):
        fail("platform", f"must fit in the workspace (side {side})", f"extent {(hi - lo).tolist()}")
    return box(-lo[0], -lo[1], side - hi[0], side - hi[1])


def map_cell_centre(points: ArrayLike, cell: float, side: float) -> NDArray[np.float64]:
    """Centre of the square map cell (sec. 5.2) holding each point.

    The map divides ``S = [0, side]^2`` into cells ``[a, a + cell) x [b, b +
    cell)``, half-open, so a point on a grid line belongs to the cell above
    or to the right of it; a point within ``1e-9`` cell sizes below a grid
    line counts as on it (a value that is mathematically on the line but
    rounded just below, e.g. the midpoint of a chord from the top to the
    bottom wall, lands in the same cell either way).  The last row and
    column also hold the far walls ``x = side``, ``y = side``; when ``cell``
    does not divide ``side`` they are narrower, and their centre is the
    centre of the part inside S.

    Parameters
    ----------
    points : array_like, shape (..., 2)
        Points of S, m.
    cell : float
        Side of a map cell, m (> 0).
    side : float
        L, m.

    Returns
    -------
    ndarray, shape (..., 2)

    Examples
    --------
    >>> map_cell_centre([[2.612, 5.0], [1.75, 8.25], [10.0, 0.0]], 0.5, 10.0).tolist()
    [[2.75, 5.25], [1.75, 8.25], [9.75, 0.25]]
    """
    p = as_float_array("points", points)
    cell = check_positive("cell", cell)
    side = check_positive("side", side)
    if p.shape[-1:] != (2,):
        fail("points", "must be points of shape (..., 2)", f"array of shape {p.shape}")
    n = max(1, math.ceil(side / cell - 1e-9))
    k = np.clip(np.floor(p / cell + 1e-9), 0, n - 1)
    lo = k * cell
    hi = np.minimum(lo + cell, side)
    return 0.5 * (lo + hi)


def _segment_of(track: Any, side: float) -> np.ndarray | None:
    """A track's chord in S: an object with ``chord(side)`` or a (2, 2) array."""
    if hasattr(track, "chord"):
        seg = track.chord(side)
        return None if seg is None else np.asarray(seg, dtype=float)
    seg = check_points("track", track)
    if seg.shape != (2, 2):
        fail("track", "must be a (2, 2) segment or have chord()", f"array of shape {seg.shape}")
    return seg


def c_target(segment: np.ndarray, radius: float | Footprint, *, quad_segs: int = 8) -> Polygon:
    """The C-target of Def. 3.7 / Fig. 3.2: the segment grown by the footprint.

    For a disk of radius ``radius`` the pill, an inscribed convex polygon
    (shapely's round buffer: vertices on the exact arcs); see the module
    docstring for the error bound.  The growth is the footprint's
    (:meth:`mpsensor.footprint.Footprint.grow`).

    Parameters
    ----------
    segment : array_like, shape (2, 2)
        The track's chord, metres.
    radius : float or Footprint
        Sensing radius (a :class:`~mpsensor.footprint.DiskFootprint`), metres,
        or the sensor's footprint.
    quad_segs : int
        Segments per quarter circle.

    Returns
    -------
    shapely.Polygon
    """
    return _footprint(radius).grow(segment, quad_segs=quad_segs)


def _footprint(radius: float | Footprint) -> Footprint:
    """The footprint itself, or the disk of that radius."""
    return radius if isinstance(radius, Footprint) else DiskFootprint(radius)


@dataclass(frozen=True)
class CellDecomposition:
    """Cells of :math:`\\mathcal C_{free}` and their connectivity graph.

    Attributes
    ----------
    graph : networkx.Graph
        Nodes ``0..n-1`` with attributes ``polygon`` (shapely Polygon),
        ``kind`` (``"void"`` or ``"observation"``), ``centroid`` (ndarray
        (2,)), ``track`` (frozenset of track indices whose C-target contains
        the cell), ``area``; arcs between cells sharing a boundary segment of
        positive length, with ``portal`` ((2, 2) ndarray, the shared segment)
        and ``distance`` (between the centroids, eq. 3.17, metres).
    free_space : shapely geometry
        :math:`\\mathcal C_{free}`.
    c_obstacles : list of shapely Polygon
    c_targets : list of shapely Polygon or None
        One per input track (``None`` for a track that misses S).
    configuration_space : shapely Polygon
    """

    graph: nx.Graph
    free_space: Any
    c_obstacles: list[Polygon]
    c_targets: list[Polygon | None]
    configuration_space: Polygon

    @property
    def polygons(self) -> list[Polygon]:
        """Cell polygons in node order."""
        return [self.graph.nodes[i]["polygon"] for i in range(self.graph.number_of_nodes())]

    @property
    def centroids(self) -> np.ndarray:
        """Cell centroids, shape (n_cells, 2)."""
        return np.array([self.graph.nodes[i]["centroid"] for i in range(len(self.graph))])

    def observation_cells(self, track: int | None = None) -> list[int]:
        """Ids of the observation cells (of one track, if given)."""
        return [
            i
            for i, d in self.graph.nodes(data=True)
            if d["kind"] == "observation" and (track is None or track in d["track"])
        ]

    def locate(self, points: np.ndarray) -> np.ndarray:
        """Cell id of each point, shape (M,); -1 outside :math:`\\mathcal C_{free}`.

        A point on a shared boundary gets the smallest id of the cells that
        contain it.
        """
        pts = check_points("points", points)
        tree = self._tree()
        geoms = shapely.points(pts)
        idx = tree.query(geoms, predicate="intersects")
        out = np.full(len(pts), -1, dtype=np.intp)
        if idx.size:
            order = np.lexsort((idx[1], idx[0]))
            p_i, c_i = idx[0][order], idx[1][order]
            first = np.ones(len(p_i), dtype=bool)
            first[1:] = p_i[1:] != p_i[:-1]
            out[p_i[first]] = c_i[first]
        return out

    def free_start(self, point: ArrayLike, *, reach: float) -> NDArray[np.float64] | None:
        """Where a sensor's plans start: its position, or the nearest point of a
        cell within ``reach``.

        A sensor whose position lies outside :math:`\\mathcal C_{free}` (e.g.
        placed on the boundary of S, its platform sticking out) plans from
        the nearest point of :attr:`free_space`, moved a hair towards the
        inside of a cell so that :meth:`locate` finds it.

        Parameters
        ----------
        point : array_like, shape (2,)
            The sensor's position, metres.
        reach : float
            Farthest accepted distance to :math:`\\mathcal C_{free}`, metres
            (>= 0), e.g. the platform's circumradius.

        Returns
        -------
        ndarray, shape (2,) or None
            ``point`` itself when it lies in a cell; ``None`` when no cell is
            within ``reach``.

        Examples
        --------
        >>> from mpsensor.scenario import Workspace
        >>> dec = decompose(Workspace(10.0), Platform.square(0.5), 1.0)
        >>> dec.free_start([5.0, 5.0], reach=0.5).tolist()
        [5.0, 5.0]
        >>> dec.free_start([5.0, 0.0], reach=0.5).tolist()
        [5.0, 0.25]
        >>> dec.free_start([5.0, -1.0], reach=0.5) is None
        True
        """
        p = check_points("point", point, n=1)[0]
        reach = check_positive("reach", reach, allow_zero=True)
        if self.locate(p[None])[0] >= 0:
            return p
        free = self.free_space
        near = shapely.ops.nearest_points(free, shapely.Point(p))[0]
        q = np.array([near.x, near.y])
        if np.hypot(*(q - p)) > reach:
            return None
        # step a hair inside, so that the point lies in a cell
        c = np.asarray(free.representative_point().coords[0])
        for f in (0.0, 1e-9, 1e-7, 1e-5):
            cand = q + f * (c - q)
            if self.locate(cand[None])[0] >= 0:
                return cand
        return None

    def to_dict(self) -> dict[str, Any]:
        """The cells and arcs as plain data (for :func:`mpsensor.io.write_json`).

        Returns
        -------
        dict
            ``{"cells": [{"id", "kind", "track", "centroid", "polygon"}, ...],
            "arcs": [{"cells", "portal", "distance"}, ...]}``: ``track`` the
            sorted track ids, ``polygon`` the exterior vertices (n, 2)
            without the closing one, metres.
        """
        g = self.graph
        return {
            "cells": [
                {
                    "id": i,
                    "kind": d["kind"],
                    "track": sorted(d["track"]),
                    "centroid": d["centroid"],
                    "polygon": np.asarray(d["polygon"].exterior.coords)[:-1],
                }
                for i, d in g.nodes(data=True)
            ],
            "arcs": [
                {"cells": [u, v], "portal": e["portal"], "distance": e["distance"]}
                for u, v, e in g.edges(data=True)
            ],
        }

    def _tree(self) -> shapely.STRtree:
        tree = self.__dict__.get("_strtree")
        if tree is None:
            tree = shapely.STRtree(self.polygons)
            object.__setattr__(self, "_strtree", tree)
        return tree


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


def decompose(
    workspace: Workspace,
    platform: Platform | None,
    radius: float | Footprint,
    tracks: Sequence[Any] = (),
    *,
    quad_segs: int = 8,
    merge: bool = True,
    method: str = "slab",
) -> CellDecomposition:
    """Decompose :math:`\\mathcal C_{free}` into void and observation cells (sec. 3.2).

    Parameters
    ----------
    workspace : Workspace
        The square S and its convex obstacles.
    platform : Platform or None
        The sensor's footprint at heading 0 (``None``: a point robot).
    radius : float or Footprint
        Sensing radius :math:`r`, metres, or the sensor's footprint (a
        :class:`~mpsensor.footprint.DiskFootprint` of that radius): its
        :meth:`~mpsensor.footprint.Footprint.grow` makes the C-targets.
    tracks : sequence
        Estimated tracks of partially observed targets: objects with a
        ``chord(side)`` method (e.g. :class:`mpsensor.tracks.TrackEstimate`)
        or (2, 2) segments, metres.  Their index is the ``track`` id.
    quad_segs : int
        Segments per quarter circle of the inscribed pill polygons.
    merge : bool
        Merge horizontally adjacent trapezoids while the union stays convex
        (``method="slab"``).
    method : {"slab", "sweep"}
        ``"slab"`` (the default): walls through every vertex across all of
        S, shapely overlays slab by slab, then merged.  ``"sweep"``: the
        sweep-line vertical decomposition of :mod:`mpsensor.trapezoidal`
        (walls only up to the nearest segment, O(n log n) events), the same
        free area and connectivity, other cells.

    Returns
    -------
    CellDecomposition

    Examples
    --------
    A square obstacle in the middle and one track along ``y = 2``:

    >>> from mpsensor.scenario import Obstacle
    >>> ws = Workspace(10.0, [Obstacle([[4, 4], [6, 4], [6, 6], [4, 6]])])
    >>> dec = decompose(ws, Platform.square(0.5), 1.0, [[[0.0, 2.0], [10.0, 2.0]]])
    >>> dec.graph.number_of_nodes(), dec.observation_cells()
    (6, [3])
    >>> dec.locate([[1.0, 2.0], [5.0, 5.0]]).tolist()  # on the track; inside the obstacle
    [3, -1]
    """
    check_instance("workspace", workspace, Workspace)
    if platform is not None:
        check_instance("platform", platform, Platform, "Platform or None")
    footprint = _footprint(radius)
    if method not in ("slab", "sweep"):
        fail("method", 'must be "slab" or "sweep"', repr(method))
    quad_segs = check_int("quad_segs", quad_segs, minimum=1)
    side = workspace.side
    a_tol = REL_TOL * side * side
    dust = 1e-4 * a_tol  # pieces below this area are rounding dust (dropped)
    cspace = configuration_space(workspace, platform)
    shape = None if platform is None else platform.placed((0.0, 0.0), 0.0)
    cobs = [Polygon(c_obstacle(o.array, shape)) for o in workspace.obstacles]
    free = cspace.difference(shapely.union_all(cobs)) if cobs else cspace
    ctargets: list[Polygon | None] = []
    for t in tracks:
        seg = _segment_of(t, side)
        if seg is None:
            ctargets.append(None)
            continue
        pill = footprint.grow(seg, quad_segs=quad_segs).intersection(cspace)
        ctargets.append(pill if pill.area > a_tol else None)
    live = [(j, p) for j, p in enumerate(ctargets) if p is not None]
    if method == "sweep":
        graph = _sweep_graph(cspace, cobs, live, REL_TOL * side)
        return CellDecomposition(graph, free, cobs, ctargets, cspace)

    walls = _slab_walls(cspace, cobs, [p for _, p in live], REL_TOL * side)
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
            cells.append((_clean(p, REL_TOL * side), lab))
            slab_of.append(s)

    if merge:
        cells = _merge(cells, slab_of, walls, a_tol, REL_TOL * side)

    return CellDecomposition(_cell_graph(cells, REL_TOL * side), free, cobs, ctargets, cspace)


def _sweep_graph(cspace, cobs, live, l_tol: float) -> nx.Graph:
    """The connectivity graph of the sweep-line trapezoids (free ones, labelled)."""
    clipped = [p for p in (c.intersection(cspace) for c in cobs) if p.area > 0]
    tz = trapezoids([cspace, *clipped, *(p for _, p in live)], l_tol)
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
    for t in np.flatnonzero(keep).tolist():
        lab = frozenset(labels[t])
        g.add_node(
            int(ids[t]),
            polygon=polys[t],
            kind="observation" if lab else "void",
            centroid=xy[t].copy(),
            track=lab,
            area=float(areas[t]),
        )
    a, b = ids[tz.arcs[:, 0]], ids[tz.arcs[:, 1]]
    ok = (a >= 0) & (b >= 0)
    dist = np.linalg.norm(xy[tz.arcs[:, 0]] - xy[tz.arcs[:, 1]], axis=1)
    for i, j, portal, d in zip(a[ok], b[ok], tz.portals[ok], dist[ok], strict=True):
        g.add_edge(int(i), int(j), portal=portal, distance=float(d))
    return g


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
