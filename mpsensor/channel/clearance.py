r"""Clearance for a pursuit path: bends moved off the corners they touch.

A shortest path in :math:`\mathcal C_{free}` bends at C-obstacle corners
(distance 0), which a tracking controller cannot always follow.  Each bend
``b`` between the path's neighbours ``p`` and ``q`` is moved by ``clearance``
along the bisector of the turn's outer angle, ``u1 - u2`` with
``u1 = (b - p) / |b - p|`` and ``u2 = (q - b) / |q - b|``: the obstacle lies
in the turn's inner wedge, so the moved bend is ``clearance`` from the
corner.  A segment that then leaves :math:`\mathcal C_{free}` (grown by the
package's ``1e-9 max(1, perimeter)``) halves the offsets of its two ends,
up to :data:`HALVINGS` times, then puts them back on the corner: the path
stays obstacle-free, and is a little longer than the shortest.
"""

from __future__ import annotations

import numpy as np
import shapely

from mpsensor.channel.waypoints import _padded_free_space
from mpsensor.decomposition import CellDecomposition

__all__: list[str] = []

#: Halvings of a bend's offset before it goes back onto its corner.
HALVINGS = 6


def with_clearance(dec: CellDecomposition, wps: np.ndarray, clearance: float) -> np.ndarray:
    """The path ``wps`` with its bends moved ``clearance`` off their corners.

    Parameters
    ----------
    dec : CellDecomposition
    wps : ndarray, shape (m, 2)
        An obstacle-free polyline, metres; its ends stay.
    clearance : float
        Offset of each bend, metres (>= 0).

    Returns
    -------
    ndarray, shape (m, 2)
        The same number of points; a bend whose segments would leave
        :math:`\\mathcal C_{free}` at every tried offset stays where it was.
    """
    if clearance <= 0 or len(wps) <= 2:
        return wps
    u = np.diff(wps, axis=0)
    u /= np.maximum(np.linalg.norm(u, axis=1), 1e-300)[:, None]
    out = u[:-1] - u[1:]  # at the bends 1 .. m-2
    norm = np.linalg.norm(out, axis=1)
    # a straight "bend" (no turn) has no side: it stays
    out = np.where(norm[:, None] > 1e-12, out / np.maximum(norm, 1e-300)[:, None], 0.0)
    scale = np.full(len(wps), clearance)
    scale[[0, -1]] = 0.0
    offsets = np.vstack([np.zeros(2), out, np.zeros(2)])
    free = _padded_free_space(dec)
    for attempt in range(HALVINGS + 2):
        path = wps + scale[:, None] * offsets
        segs = shapely.linestrings(np.stack([path[:-1], path[1:]], axis=1))
        bad = np.flatnonzero(~shapely.covers(free, segs))
        if not len(bad):
            return path
        ends = np.unique(np.r_[bad, bad + 1])
        scale[ends] = 0.0 if attempt >= HALVINGS else scale[ends] / 2
        scale[[0, -1]] = 0.0
    return wps
