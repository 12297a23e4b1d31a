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

__all__ = ["holders", "matching", "overlap_counts", "overlaps", "to_matrix"]


def holders(groups: Sequence[Iterable[int]]) -> dict[int, list[int]]:
    """Detection index -> the positions in ``groups`` of the groups holding it
    (each group counted once per detection, ascending)."""
    out: dict[int, list[int]] = {}
    for b, group in enumerate(groups):
        for i in set(group):
            out.setdefault(i, []).append(b)
    return out


def overlap_counts(
    keys: Sequence[frozenset[int]], members: Sequence[Sequence[int]]
) -> dict[tuple[int, int], int]:
    """The nonzero ``len(keys[a] & set(members[b]))``, as ``{(a, b): count}``
    (:func:`overlaps`)."""
    index = holders(members)
    out: dict[tuple[int, int], int] = {}
    for a, key in enumerate(keys):
        for i in key:
            for b in index.get(i, ()):
                out[a, b] = out.get((a, b), 0) + 1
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
    return to_matrix(overlap_counts(keys, members), (len(keys), len(members)))


def to_matrix(counts: dict[tuple[int, int], int], shape: tuple[int, int]) -> np.ndarray:
    """The dense float matrix of ``shape`` holding ``counts`` (zeros elsewhere)."""
    out = np.zeros(shape)
    for (a, b), n in counts.items():
        out[a, b] = n
    return out


def matching(counts: dict[tuple[int, int], int]) -> dict[int, int] | None:
    """``{a: b}`` when the nonzero counts pair each row with at most one column
    and each column with at most one row, else None.

    Then the assignment of the associator's ids needs no solver: with tie
    terms below 1 in total (``1e-6`` per column, fewer than ``10**6``
    columns), every minimum of ``-overlap + ties`` holds each of these pairs
    (a row assigned elsewhere, or a column given to a row it does not
    overlap, can be exchanged for the pair at a gain of at least ``1 -
    1e-6 T``), and the pairs with no overlap are not heirs.
    """
    rows: dict[int, int] = {}
    cols: set[int] = set()
    for a, b in counts:
        if a in rows or b in cols:
            return None
        rows[a] = b
        cols.add(b)
    return rows
