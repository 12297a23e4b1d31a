r"""Waypoints through the portals of a channel, shortcut in :math:`\mathcal C_{free}`.

The start point, the midpoints of the portals (shared edges) along the
channel, and the goal point; consecutive waypoints lie in one closed convex
cell, so the polyline stays in :math:`\mathcal C_{free}`.  A shortcut pass
then drops waypoints whose neighbours see each other inside
:math:`\mathcal C_{free}` (checked with shapely).
"""

from __future__ import annotations

import numpy as np
import shapely

from mpsensor.channel.funnel import funnel, oriented_portals, reflex_chords
from mpsensor.decomposition import CellDecomposition

__all__ = ["funnel_waypoints", "waypoints_through"]


def waypoints_through(
    dec: CellDecomposition,
    cells: list[int],
    start: np.ndarray,
    goal: np.ndarray,
    *,
    shortcut: bool = True,
) -> np.ndarray:
    """Waypoints from ``start`` to ``goal`` through the portals of a channel.

    Portal midpoints (each on the shared edge of two consecutive convex
    cells), then, if ``shortcut``, greedy removal of waypoints whose
    neighbours see each other within :math:`\\mathcal C_{free}`.

    Returns
    -------
    ndarray, shape (m, 2)
    """
    pts = [np.asarray(start, float)]
    for u, v in zip(cells, cells[1:], strict=False):
        portal = dec.graph.edges[u, v]["portal"]
        pts.append(portal.mean(axis=0))
    pts.append(np.asarray(goal, float))
    wps = np.array(pts)
    if shortcut and len(wps) > 2:
        wps = greedy_shortcut(dec, wps)
    return wps


def greedy_shortcut(dec: CellDecomposition, wps: np.ndarray) -> np.ndarray:
    """Drop waypoints greedily: from each kept one, jump to the farthest later
    waypoint it sees within :math:`\\mathcal C_{free}` (padded by
    ``1e-9 max(1, perimeter)``).

    Parameters
    ----------
    dec : CellDecomposition
    wps : ndarray, shape (m, 2)
        A polyline in :math:`\\mathcal C_{free}`, metres.

    Returns
    -------
    ndarray, shape (k, 2)
        A sub-sequence of ``wps`` with the same ends (k <= m).
    """
    if len(wps) <= 2:
        return wps
    free = _padded_free_space(dec)
    out = [wps[0]]
    i = 0
    while i < len(wps) - 1:
        j = len(wps) - 1
        while j > i + 1 and not free.covers(shapely.LineString([wps[i], wps[j]])):
            j -= 1
        out.append(wps[j])
        i = j
    return np.array(out)


def _padded_free_space(dec: CellDecomposition):
    """:math:`\\mathcal C_{free}` of ``dec`` grown by ``1e-9 max(1, perimeter)``, prepared;
    built once per decomposition (kept on it: a decomposition does not change)."""
    free = dec.__dict__.get("_padded_free")
    if free is None:
        free = dec.free_space.buffer(1e-9 * max(1.0, dec.configuration_space.length))
        shapely.prepare(free)
        object.__setattr__(dec, "_padded_free", free)
    return free


def _length(wps: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(wps, axis=0), axis=1))) if len(wps) > 1 else 0.0


def funnel_waypoints(
    dec: CellDecomposition, cells: list[int], start: np.ndarray, goal: np.ndarray
) -> np.ndarray:
    """The shortest path from ``start`` to ``goal`` inside the channel ``cells``.

    The funnel algorithm (:mod:`mpsensor.channel.funnel`) over the portals of
    the channel: the polyline bends only at portal endpoints and lies in the
    closed cells, so in :math:`\\mathcal C_{free}`; no free-space test.  A
    cell that is not convex (the slab method merges trapezoids whose union's
    hull exceeds it by up to ``1e-9 L^2``, so a C-obstacle corner may poke
    into the cell by centimetres) is cut at its reflex vertices by vertical
    chords (``mpsensor.channel.funnel.reflex_chords``), extra portals
    that keep the path out of the corner.

    Parameters
    ----------
    dec : CellDecomposition
    cells : list of int
        The channel, consecutive cells adjacent in ``dec.graph``.
    start, goal : ndarray, shape (2,)
        Points of the first and the last cell, metres.

    Returns
    -------
    ndarray, shape (m, 2)
        ``start``, the bends, ``goal`` (m >= 2).
    """
    g = dec.graph
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    portals = [g.edges[u, v]["portal"] for u, v in zip(cells, cells[1:], strict=False)]
    sides = [g.nodes[u]["centroid"] for u in cells[:-1]]
    gates = oriented_portals(portals, sides)
    xs = [start[0], *(0.5 * (p[0, 0] + p[1, 0]) for p in portals), goal[0]]
    out = []
    for k, c in enumerate(cells):
        out += reflex_chords(g.nodes[c]["polygon"], xs[k], xs[k + 1])
        if k < len(gates):
            out.append(gates[k])
    tol = 1e-12 * max(1.0, dec.configuration_space.length)
    return funnel(start, goal, out, tol)
