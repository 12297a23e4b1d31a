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

Methods (``decompose(..., method=)``):

- ``"slab"`` (the default; :mod:`mpsensor.decomposition.slab`): a vertical
  slab decomposition (the walls of the vertical decomposition of Fig. 3.3,
  drawn through every vertex and edge crossing of the arrangement across
  all of C), computed with shapely set operations slab by slab; inside a
  slab no vertex lies strictly between the walls, so every piece is a
  convex trapezoid.  Horizontally adjacent trapezoids with the same track
  set are then merged greedily while their union stays convex to an area
  tolerance (``REL_TOL L^2``: a merged cell can be slightly non-convex; the
  channel's funnel cuts it at its reflex vertices), which removes most of
  the walls that the full vertical decomposition would not have.
- ``"sweep"`` (:mod:`mpsensor.decomposition.sweep`,
  :mod:`mpsensor.decomposition.trapezoidal`): the vertical decomposition
  itself, by a sweep line over the sorted vertices (O(n log n) events, a
  wall from each vertex only up and down to the nearest segment), the arcs
  from the sweep.  The same free area and connectivity as ``"slab"``, other
  cells (C-targets are cut differently), 20-40x faster on a thousand
  obstacles.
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

from mpsensor import budget
from mpsensor._validation import (
    as_float_array,
    check_instance,
    check_int,
    check_points,
    check_positive,
    fail,
)
from mpsensor.decomposition.slab import (  # _connect, _merge: their old import path
    _cell_graph,
    _connect,  # noqa: F401
    _merge,  # noqa: F401
    slab_cells,
)
from mpsensor.decomposition.sweep import _disjoint_inside, _gc_paused, _sweep_graph
from mpsensor.footprint import DiskFootprint, Footprint
from mpsensor.geometry import c_obstacle
from mpsensor.scenario import Platform, Workspace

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
        sweep-line vertical decomposition of :mod:`mpsensor.decomposition.trapezoidal`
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
    n = len(tracks)
    budget.check_work("tracks", f"{n} tracks", n * n, budget.MAX_CTARGET_PAIRS, "C-target pairs")
    side = workspace.side
    a_tol = REL_TOL * side * side
    cspace = configuration_space(workspace, platform)
    shape = None if platform is None else platform.placed((0.0, 0.0), 0.0)
    cobs = [Polygon(c_obstacle(o.array, shape)) for o in workspace.obstacles]
    disjoint = method == "sweep" and _disjoint_inside(cspace, cobs)
    if disjoint:  # holes that neither touch each other nor S: no overlay needed
        free = Polygon(cspace.exterior.coords, [c.exterior.coords for c in cobs])
    else:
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
        with _gc_paused():
            graph = _sweep_graph(cspace, cobs, live, REL_TOL * side, disjoint)
        return CellDecomposition(graph, free, cobs, ctargets, cspace)
    cells = slab_cells(cspace, cobs, live, side, merge=merge)
    return CellDecomposition(_cell_graph(cells, REL_TOL * side), free, cobs, ctargets, cspace)
