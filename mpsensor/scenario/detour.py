"""Detours around obstacles: the geometry of ``motion = "avoid"`` (layer 1).

The obstacles of a workspace, each buffered by a margin, make a
:class:`Clearance`: the buffered polygons merged where they overlap or
touch (a *component*; holes filled), indexed by an STRtree.  :func:`detour`
bends a straight line around the components it would enter:

- The target flies its line until the line would enter the interior of a
  component; there it follows the component's boundary (straight legs
  between its vertices) the shorter way to the point where the line leaves
  the component for the last time, and flies on along its line from there
  (back onto its original line, with its original heading): each component
  is passed at most once, so the path has at most ``C`` detours (``C``
  components) and its exit point is the line's.
- A way around that leaves the square ``S = [0, L]^2`` is not taken (the
  walls are not passable); with both ways out of S (the margin and the
  walls close the passage) the line is blocked: :class:`DetourError`.
- A line whose exit point from S lies inside a component (an obstacle by
  the wall where the line leaves) cannot be rejoined: the target follows the
  component's boundary the shorter way to where it meets the wall and
  leaves S there (the only case in which it leaves S off its line).
- A start inside a component is a :class:`DetourError` (the target would
  start within the margin of an obstacle).

Buffers use limited mitre joins (``mitre_limit = 2``): a buffered convex
polygon keeps its vertex count (at most twice it where a sharp corner is
bevelled) and contains the round buffer, so every point of its boundary is
at least ``margin`` from the obstacle.

Cost: building a clearance is one vectorised ``shapely.buffer`` and one
``union_all`` over the ``n`` obstacles of ``V`` vertices in all
(``O(V log V)`` typically); a detour queries the tree once for its line
(``O(log C + k)`` for ``k`` components hit), intersects the line once with
each of them (linear in their vertices), then passes them in order along
the line (``O(k^2)`` comparisons of floats; ``benchmarks/avoid.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely import LineString, Point, Polygon, STRtree
from shapely.geometry.polygon import orient

from mpsensor import geometry

__all__ = ["Clearance", "DetourError", "clearance", "detour"]

MITRE_LIMIT = 2.0  # buffers: mitre joins bevelled beyond 2 margins from the corner
_LENGTH_TOL = 1e-9  # relative to the side L: shorter pieces of line are ignored


class DetourError(ValueError):
    """A line that cannot be bent around the obstacles (start or exit inside a
    buffered obstacle, or both ways around leave S): ``reason`` says which
    (a rule for a :class:`~mpsensor.errors.Problem`), ``where`` names the
    obstacle indices involved."""

    def __init__(self, reason: str, where: tuple[int, ...]) -> None:
        super().__init__(reason)
        self.reason = reason
        self.where = where


@dataclass(frozen=True, eq=False)
class Clearance:
    """The obstacles of a workspace buffered by ``margin`` and merged.

    Attributes
    ----------
    side : float
        The workspace side L, m.
    margin : float
        The buffer distance, m (>= 0).
    components : tuple of shapely.Polygon
        The merged buffered obstacles, holes filled, exteriors counter-clockwise.
    members : tuple of tuple of int
        The obstacle indices in each component.
    tree : shapely.STRtree
        Over ``components``.
    """

    side: float
    margin: float
    components: tuple[Polygon, ...]
    members: tuple[tuple[int, ...], ...]
    tree: STRtree


def clearance(side: float, obstacles: tuple[Polygon, ...], margin: float) -> Clearance:
    """The :class:`Clearance` of ``obstacles`` (shapely polygons) at ``margin`` (m).

    Cached for the last 32 arguments (a game calls it once per target).
    """
    return _clearance(float(side), tuple(obstacles), float(margin))


@lru_cache(maxsize=32)
def _clearance(side: float, obstacles: tuple[Polygon, ...], margin: float) -> Clearance:
    if not obstacles:
        return Clearance(side, margin, (), (), STRtree([]))
    polys = np.asarray(obstacles, dtype=object)
    grown = shapely.buffer(polys, margin, join_style="mitre", mitre_limit=MITRE_LIMIT)
    merged = shapely.union_all(grown)
    parts = list(getattr(merged, "geoms", [merged]))
    comps = [orient(Polygon(p.exterior), 1.0) for p in parts if not p.is_empty]
    tree = STRtree(grown)
    members = tuple(
        tuple(sorted(int(i) for i in tree.query(c, predicate="intersects"))) for c in comps
    )
    return Clearance(side, margin, tuple(comps), members, STRtree(comps))


def _pieces(line: LineString, comp: Polygon, tol: float) -> list[tuple[float, float]]:
    """The ``(s_in, s_out)`` arc-length intervals of ``line`` inside ``comp``'s
    interior (pieces shorter than ``tol`` and mere contacts ignored)."""
    inter = line.intersection(comp)
    out = []
    for g in getattr(inter, "geoms", [inter]):
        if not isinstance(g, LineString) or g.length <= tol:
            continue
        if not comp.contains(g.interpolate(0.5, normalized=True)):
            continue  # along the boundary: not inside
        a, b = line.project(Point(g.coords[0])), line.project(Point(g.coords[-1]))
        out.append((min(a, b), max(a, b)))
    return out


def _ways(ring: shapely.LinearRing, a: float, b: float) -> tuple[NDArray[np.float64], ...]:
    """The two walks along ``ring`` from arc position ``a`` to ``b``: forward
    (counter-clockwise) and backward, each as its points, shape (n, 2)."""
    coords = np.asarray(ring.coords)[:-1]
    seg = np.linalg.norm(np.diff(np.vstack([coords, coords[:1]]), axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)[:-1]])
    total = float(ring.length)
    p_a = np.asarray(ring.interpolate(a).coords[0])
    p_b = np.asarray(ring.interpolate(b).coords[0])
    fwd_rel = np.mod(arc - a, total)  # distance ahead of a, going forward
    span = (b - a) % total
    ahead = np.flatnonzero((fwd_rel > 0.0) & (fwd_rel < span))
    fwd = coords[ahead[np.argsort(fwd_rel[ahead])]]
    back_rel = np.mod(a - arc, total)
    back_span = total - span
    behind = np.flatnonzero((back_rel > 0.0) & (back_rel < back_span))
    bwd = coords[behind[np.argsort(back_rel[behind])]]
    return np.vstack([p_a, fwd, p_b]), np.vstack([p_a, bwd, p_b])


def _length(points: NDArray[np.float64]) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def _inside_square(points: NDArray[np.float64], side: float) -> bool:
    tol = 1e-12 * side
    return bool(np.all((points >= -tol) & (points <= side + tol)))


def _crossings(
    cl: Clearance, start: NDArray[np.float64], end: NDArray[np.float64]
) -> dict[int, list[tuple[float, float]]]:
    """The components whose interior the segment ``start -> end`` enters, each
    with its pieces inside (arc lengths from ``start``): one tree query and
    one intersection per component hit."""
    seg = LineString([start, end])
    tol = _LENGTH_TOL * cl.side
    out = {}
    for c in cl.tree.query(seg, predicate="intersects"):
        pieces = _pieces(seg, cl.components[int(c)], tol)
        if pieces:
            out[int(c)] = pieces
    return out


def _next_block(
    crossings: dict[int, list[tuple[float, float]]], s_cur: float, tol: float
) -> tuple[int, float, float] | None:
    """The first component entered after ``s_cur``: its index and where the line
    enters it and leaves it for the last time; ``None`` if none is."""
    best = None
    for c, pieces in crossings.items():
        ahead = [p for p in pieces if p[1] > s_cur + tol]
        if ahead:
            s_in, s_out = min(p[0] for p in ahead), max(p[1] for p in ahead)
            if best is None or s_in < best[1]:
                best = (c, max(s_in, s_cur), s_out)
    return best


def detour(
    cl: Clearance, origin: ArrayLike, heading: float
) -> tuple[NDArray[np.float64], tuple[int, ...]]:
    """The path of a target that starts at ``origin`` (m) with ``heading`` (rad)
    and bends its line around the components of ``cl`` (module docstring).

    Returns
    -------
    points : ndarray, shape (n, 2)
        The path's vertices, from ``origin`` to the line's exit point from S
        (``n = 2``: no obstacle in the way; or to where a component that
        holds that exit point meets the wall), m; consecutive points distinct.
    passed : tuple of int
        The components it went around, in order.

    Raises
    ------
    DetourError
        A start inside a component, or a component with both ways around
        out of S.
    """
    o = np.asarray(origin, dtype=float)
    d = np.array([math.cos(heading), math.sin(heading)])
    L = cl.side
    s_exit = float(geometry.ray_exit(o, d, L))
    end = o + s_exit * d
    here = Point(o)
    for c in cl.tree.query(here, predicate="intersects"):
        if cl.components[int(c)].contains(here):
            raise DetourError("lies inside a buffered obstacle", cl.members[int(c)])
    crossings = _crossings(cl, o, end)
    path, passed, s_cur = [o], [], 0.0
    for _ in range(len(crossings) + 1):  # each component is passed at most once
        block = _next_block(crossings, s_cur, _LENGTH_TOL * L)
        if block is None:
            break
        c, s_in, s_out = block
        ring = cl.components[c].exterior
        a = ring.project(Point(o + s_in * d))
        if s_out >= s_exit - _LENGTH_TOL * L:  # the line's exit is inside: leave at the wall
            way = _to_wall(ring, a, L)
            way[0] = o + s_in * d
            path.extend(way)
            passed.append(c)
            return _clean(path, o, L), tuple(passed)
        b = ring.project(Point(o + s_out * d))
        ways = [w for w in _ways(ring, a, b) if _inside_square(w, L)]
        if not ways:
            raise DetourError("is blocked: both ways around leave S", cl.members[c])
        way = min(ways, key=_length)  # a tie: the first, counter-clockwise
        way[0], way[-1] = o + s_in * d, o + s_out * d
        path.extend(way)
        passed.append(c)
        s_cur = s_out
    else:
        raise DetourError("passes a buffered obstacle twice (round-off)", cl.members[c])
    path.append(end)
    pts = _clean(path, o, L)
    if len(pts) < 2:  # a start on the exit wall: the degenerate line itself
        pts = np.vstack([o, end])
    return pts, tuple(passed)


def _clean(path: list[NDArray[np.float64]], o: NDArray[np.float64], side: float) -> NDArray:
    """The path's points without repeats (closer than ``1e-12 side``)."""
    pts = np.asarray(path)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-12 * side])
    return pts[keep]


def _to_wall(ring: shapely.LinearRing, a: float, side: float) -> NDArray[np.float64]:
    """The shorter walk along ``ring`` from arc position ``a`` to a point where the
    ring meets the boundary of ``[0, side]^2``, shape (n, 2).

    Raises
    ------
    DetourError
        If the ring does not meet the boundary (never for a component that
        holds a point of it).
    """
    meet = ring.intersection(shapely.box(0.0, 0.0, side, side).exterior)
    arcs = [ring.project(Point(q)) for q in shapely.get_coordinates(meet)]
    if not arcs:
        raise DetourError("has its exit point inside a buffered obstacle", ())
    total = float(ring.length)
    fwd = min(arcs, key=lambda b: (b - a) % total or total)
    bwd = min(arcs, key=lambda b: (a - b) % total or total)
    ahead, behind = _ways(ring, a, fwd)[0], _ways(ring, a, bwd)[1]
    return ahead if _length(ahead) <= _length(behind) else behind
