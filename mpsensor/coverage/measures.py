"""The k-coverage measure at each entry point: three algorithms, one value.

Klee's sweep over the 2N cone endpoints (fast), the union of the
:math:`\\binom Nk` k-subset cones of App. D and the literal
inclusion-exclusion of (3.10) (errata A1-A3 fixed; slow references).
"""

from __future__ import annotations

from collections.abc import Callable
from enum import StrEnum
from itertools import combinations

import numpy as np

from mpsensor._validation import fail

__all__ = ["MAX_INCLUSION_EXCLUSION_SUBSETS", "METHODS", "CoverageMethod"]


class CoverageMethod(StrEnum):
    """How the k-coverage measure at an entry point is computed."""

    SWEEP = "sweep"
    """Klee's sweep over the 2N cone endpoints, O(N log N) (fast)."""
    CONE_UNION = "cone_union"
    """The union of the C(N, k) k-subset cones of App. D (slow reference)."""
    INCLUSION_EXCLUSION = "inclusion_exclusion"
    """The literal inclusion-exclusion of (3.10) (tiny N only)."""


#: Values of :class:`CoverageMethod`.
METHODS: tuple[str, ...] = tuple(m.value for m in CoverageMethod)

#: Largest number of k-subsets for ``method="inclusion_exclusion"`` (the
#: literal formula has 2**m - 1 terms, erratum A6).
MAX_INCLUSION_EXCLUSION_SUBSETS = 20


def _sweep_measure(lo: np.ndarray, hi: np.ndarray, k: int) -> np.ndarray:
    """Measure of the points covered by >= k intervals, per row (Klee's sweep)."""
    n = lo.shape[1]
    if k > n:
        return np.zeros(lo.shape[0])
    ends = np.concatenate([lo, hi], axis=1)
    order = np.argsort(ends, axis=1)
    ends = np.take_along_axis(ends, order, axis=1)
    count = np.cumsum(np.where(order < n, 1, -1), axis=1)[:, :-1]
    return np.sum(np.diff(ends, axis=1) * (count >= k), axis=1)


def _union_length(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Length of the union of intervals per row (Klee 1977: sort and merge)."""
    order = np.argsort(lo, axis=1)
    lo = np.take_along_axis(lo, order, axis=1)
    hi = np.take_along_axis(hi, order, axis=1)
    reach = np.maximum.accumulate(hi, axis=1)
    prev = np.concatenate([np.full((lo.shape[0], 1), -np.inf), reach[:, :-1]], axis=1)
    return np.sum(np.maximum(hi - np.maximum(lo, prev), 0.0), axis=1)


def _cone_union_measure(lo: np.ndarray, hi: np.ndarray, k: int) -> np.ndarray:
    """App. D: union of the C(N, k) k-subset cones (D.1), each the intersection
    of k cones (Prop. 3.5), measured by Klee's algorithm.  Slow reference."""
    n = lo.shape[1]
    if k > n:
        return np.zeros(lo.shape[0])
    subsets = np.array(list(combinations(range(n), k)), dtype=np.intp)
    out = np.empty(lo.shape[0])
    rows = max(1, 2_000_000 // (len(subsets) * k))
    for s in range(0, lo.shape[0], rows):
        lo_k = lo[s : s + rows][:, subsets].max(axis=2)
        hi_k = hi[s : s + rows][:, subsets].min(axis=2)
        hi_k = np.maximum(hi_k, lo_k)  # empty k-coverage cone
        out[s : s + rows] = _union_length(lo_k, hi_k)
    return out


def _inclusion_exclusion_measure(lo: np.ndarray, hi: np.ndarray, k: int) -> np.ndarray:
    """Eq. (3.10)/(B.3) literally: sum over all non-empty collections J of
    k-subsets of (-1)^(|J|+1) psi(union of J), psi the opening angle of the
    p-coverage cone of the union (Prop. 3.5).  Terms with the same union are
    grouped (same value); 2**C(N,k) - 1 terms, tiny N only."""
    n = lo.shape[1]
    if k > n:
        return np.zeros(lo.shape[0])
    subsets = list(combinations(range(n), k))
    m = len(subsets)
    if m > MAX_INCLUSION_EXCLUSION_SUBSETS:
        fail(
            "method",
            f"'inclusion_exclusion' needs C(N, k) <= {MAX_INCLUSION_EXCLUSION_SUBSETS} "
            f"(it has 2**C(N, k) - 1 terms, here C({n}, {k}) = {m}; use the method 'sweep')",
            "inclusion_exclusion",
        )
    masks = np.array([sum(1 << i for i in s) for s in subsets], dtype=np.int64)
    union = np.zeros(1, dtype=np.int64)
    sign = np.full(1, -1, dtype=np.int64)  # (-1)^(|J|+1) for J empty: -1
    for j in range(m):  # collections as bit patterns, built by doubling
        union = np.concatenate([union, union | masks[j]])
        sign = np.concatenate([sign, -sign])
    union, sign = union[1:], sign[1:]
    distinct, inverse = np.unique(union, return_inverse=True)
    coef = np.zeros(len(distinct), dtype=np.int64)
    np.add.at(coef, inverse, sign)
    keep = coef != 0
    distinct, coef = distinct[keep], coef[keep]
    member = ((distinct[:, None] >> np.arange(n)[None, :]) & 1).astype(bool)  # (u, n)
    lo_u = np.where(member[None], lo[:, None, :], -np.inf).max(axis=2)
    hi_u = np.where(member[None], hi[:, None, :], np.inf).min(axis=2)
    psi = np.maximum(hi_u - lo_u, 0.0)
    return psi @ coef.astype(float)


_MEASURES: dict[CoverageMethod, Callable[[np.ndarray, np.ndarray, int], np.ndarray]] = {
    CoverageMethod.SWEEP: _sweep_measure,
    CoverageMethod.CONE_UNION: _cone_union_measure,
    CoverageMethod.INCLUSION_EXCLUSION: _inclusion_exclusion_measure,
}
