"""Overlaps of hypotheses with tracks, counted by detection (layer 2).

The associator gives a chosen hypothesis the id of the old tentative track
it overlaps most (:func:`overlaps` feeds ``linear_sum_assignment``).  A dense
count, one set intersection per (hypothesis, track) pair, costs the product
of their numbers; the index below (detection -> the tracks holding it) costs
the detections they hold, and gives the same counts.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

__all__ = ["holders", "overlaps"]


def holders(groups: Sequence[Iterable[int]]) -> dict[int, list[int]]:
    """Detection index -> the positions in ``groups`` of the groups holding it
    (each group counted once per detection, ascending)."""
    out: dict[int, list[int]] = {}
    for b, group in enumerate(groups):
        for i in set(group):
            out.setdefault(i, []).append(b)
    return out


def overlaps(keys: Sequence[frozenset[int]], members: Sequence[Sequence[int]]) -> np.ndarray:
    """Shared detections of each hypothesis and each track.

    Parameters
    ----------
    keys : sequence of frozenset of int, length C
        The hypotheses' detections.
    members : sequence of sequence of int, length T
        The tracks' detections.

    Returns
    -------
    ndarray of float, shape (C, T)
        ``len(keys[a] & set(members[b]))`` (exact integers).
    """
    index = holders(members)
    rows: list[int] = []
    cols: list[int] = []
    for a, key in enumerate(keys):
        for i in key:
            for b in index.get(i, ()):
                rows.append(a)
                cols.append(b)
    out = np.zeros((len(keys), len(members)))
    np.add.at(out, (np.array(rows, dtype=np.intp), np.array(cols, dtype=np.intp)), 1.0)
    return out
