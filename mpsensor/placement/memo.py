"""Exact compass gains kept for the placement they were computed on (layer 3).

A compass sweep of :mod:`mpsensor.placement.refine` that moves no sensor is
followed by the certifying sweep on the *same* placement, whose candidates
(every step of ``PATTERN_STEPS``) include the coarse sweep's (every step of
``COARSE_STEPS``).  ``GainMemo`` keeps each sensor's gains on the
current placement, keyed by the candidate's bytes, and computes only the
candidates it has not seen.

Exactness.  :func:`mpsensor.coverage.gains._gain` computes each candidate's
gain from its own cone column: elementwise operations, a query of the same
table, a column sum over the intercepts in the same order and the same
``old`` term, as long as the candidates form one chunk (``M <= 256``, under
the smallest chunk ``_gain`` uses, and ``M < 1024``, where it switches
tables) and a sum over at least 2 columns (one column is summed pairwise).
So a gain computed with a subset of candidates is bit-identical to the one
computed with all of them (tested in ``tests/placement/test_gain_memo.py``),
and the sweep takes the same decisions.  Otherwise every candidate is
computed.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__: list[str] = []

#: Candidates per gain call the memo handles (the smallest chunk of ``_gain``).
MAX_CANDIDATES = 256


class GainMemo:
    """Gains of one-sensor moves on the current placement (module docstring)."""

    def __init__(self, cover: Any) -> None:
        self.cover = cover
        self.placement = b""
        self.known: dict[int, dict[bytes, float]] = {}
        self.hits = self.misses = 0

    def plan(self, x: np.ndarray, i: int, cand: np.ndarray) -> np.ndarray:
        """Indices of ``cand`` (M, 2) whose gains must be computed (all of
        them unless at least 2 are unknown and some are known)."""
        key = x.tobytes()
        if key != self.placement:  # another placement: forget the old one
            self.placement, self.known = key, {}
        known = self.known.get(i)
        every = np.arange(len(cand))
        if not known or len(cand) > MAX_CANDIDATES:
            return every
        todo = np.array([j for j in every if cand[j].tobytes() not in known], dtype=np.intp)
        return todo if len(todo) != 1 else every

    def merge(self, i: int, cand: np.ndarray, todo: np.ndarray, computed: np.ndarray) -> np.ndarray:
        """The gains (M,) of ``cand``: ``computed`` at ``todo``, the kept ones
        elsewhere; the computed ones are kept (for the placement of the last
        :meth:`plan`)."""
        known = self.known.setdefault(i, {})
        out = np.empty(len(cand))
        out[todo] = computed
        rest = np.ones(len(cand), dtype=bool)
        rest[todo] = False
        for j in np.flatnonzero(rest):
            out[j] = known[cand[j].tobytes()]
        for j in todo:
            known[cand[j].tobytes()] = float(out[j])
        self.hits += int(rest.sum())
        self.misses += len(todo)
        return out

    def gain(self, x: np.ndarray, i: int, cand: np.ndarray) -> np.ndarray:
        """``cover.gain(x, i, cand)`` (M,), bit-identical, computing only the
        unknown candidates."""
        todo = self.plan(x, i, cand)
        computed = self.cover.gain(x, i, cand[todo]) if len(todo) else np.empty(0)
        return self.merge(i, cand, todo, computed)
