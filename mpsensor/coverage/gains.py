r"""The gain (3.11) of moving one sensor, for many candidate positions at once.

With the other :math:`N-1` sensors fixed, the headings covered by at least
``k`` sensors are those covered by ``>= k`` others plus those covered by
exactly ``k-1`` others *and* by the moved sensor.  So per intercept the set
:math:`E_{k-1}` where exactly ``k-1`` others cover is precomputed once (as a
cumulative measure, :class:`_ExactlyCovered`), and the gain of a candidate
disk is its cone's overlap with :math:`E_{k-1}` minus that of the sensor's
current cone.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mpsensor.coverage.cones import _cones_split
from mpsensor.coverage.discrete import _half_range

__all__: list[str] = []


def _gain(
    problem: Any, positions: np.ndarray, radii: np.ndarray, sensor: int, candidates: np.ndarray
) -> np.ndarray:
    """The gain (M,) of moving ``sensor`` to each of ``candidates`` (M, 2),
    everything checked, at the problem's step (a number)."""
    ib = problem.intercepts
    k = problem.k
    n = positions.shape[0]
    a = _half_range(problem.model)
    others = np.delete(np.arange(n), sensor)
    r_i = radii[sensor]
    m = candidates.shape[0]
    # Rows (intercepts) outer, so each block's lookup tables stay in cache;
    # candidates inner in chunks bounding the temporaries.
    rows = 8 if m >= 1024 else len(ib.points)  # small blocks keep the grid tables in cache
    cols = max(256, 2_000_000 // rows // max(1, 14 if problem.geometry == "chord" else 1))
    total = np.zeros(m)
    old = 0.0
    for s in range(0, len(ib.points), rows):
        pts, nrm = ib.points[s : s + rows], ib.normals[s : s + rows]
        lo, hi = _cones_split(pts, nrm, positions[None, others], radii[others], problem)
        table = _ExactlyCovered(lo, hi, k - 1, a, cells=4096 if m >= 1024 else 0)
        # few candidates: the overlap with E_{k-1}'s intervals (no search);
        # many: F(hi) - F(lo) through the grid
        cover = table.overlap if m < 1024 else table.between
        o_lo, o_hi = _cones_split(pts, nrm, positions[None, [sensor]], radii[[sensor]], problem)
        old += float(cover(o_lo, o_hi).sum())
        for c in range(0, m, cols):
            cand = candidates[c : c + cols]
            c_lo, c_hi = _cones_split(pts, nrm, cand[None], np.full(len(cand), r_i), problem)
            total[c : c + cols] += cover(c_lo, c_hi).sum(axis=0)
    return (total - old) * (ib.weight / (2.0 * a))


class _ExactlyCovered:
    """Cumulative measure F_b(x) = |E_b ∩ [-a, x]| of the set E_b where exactly
    ``j`` of the given intervals overlap, for a block of rows b.

    F_b is piecewise linear with slope 0 or 1 and breakpoints at the interval
    endpoints.  It is evaluated exactly but fast: a uniform grid of G cells
    stores F and the slope at each node; a query in a cell without a
    breakpoint is one multiply-add, and the few queries that fall in a cell
    containing a breakpoint go through an exact binary search.  (numpy's
    searchsorted alone costs ~50 ns per query here: the grid makes the
    10,000-candidate gain several times faster.)
    """

    def __init__(self, lo: np.ndarray, hi: np.ndarray, j: int, a: float, cells: int = 4096):
        r, n = lo.shape
        ends = np.concatenate([np.full((r, 1), -a), lo, hi, np.full((r, 1), a)], axis=1)
        delta = np.zeros(ends.shape)
        delta[:, 1 : n + 1] = 1.0
        delta[:, n + 1 : 2 * n + 1] = -1.0
        order = np.argsort(ends, axis=1, kind="stable")
        xs = np.take_along_axis(ends, order, axis=1)
        count = np.cumsum(np.take_along_axis(delta, order, axis=1), axis=1)
        slope = (count[:, :-1] == j).astype(float)
        cum = np.concatenate(
            [np.zeros((r, 1)), np.cumsum(np.diff(xs, axis=1) * slope, axis=1)], axis=1
        )
        self.a, self.rows, self.width = a, r, xs.shape[1]
        self.xs, self.cum, self.slope = xs, cum, slope
        self.cells = cells
        if not cells:  # few queries: binary search only
            return
        self.h = 2.0 * a / cells
        nodes = -a + self.h * np.arange(cells)  # left end of each cell
        # Histogram of breakpoints per cell; j = index of the last breakpoint
        # at or before the cell gives the slope and F at the cell's left node
        # wherever no breakpoint lies inside the cell.
        u = (xs + a) * (1.0 / self.h)
        flat = np.arange(r)[:, None] * cells
        c = np.clip(u.astype(np.intp), 0, cells - 1)
        hist = np.bincount((c + flat).ravel(), minlength=r * cells).reshape(r, cells)
        jc = np.clip(np.cumsum(hist, axis=1) - 1, 0, self.width - 2)
        s_cell = np.take_along_axis(slope, jc, axis=1)
        f_node = np.take_along_axis(cum, jc, axis=1) + s_cell * (
            nodes[None, :] - np.take_along_axis(xs, jc, axis=1)
        )
        # S = NaN marks a cell with a breakpoint strictly inside (both
        # neighbours when a breakpoint is within rounding of a node); its
        # queries take the exact search.  The outer ends -a, a are nodes.
        mark = np.zeros(r * cells, dtype=bool)
        for eps in (-1e-9, 1e-9):
            g = np.clip((u[:, 1:-1] + eps).astype(np.intp), 0, cells - 1)
            mark[(g + flat).ravel()] = True
        s = np.where(mark.reshape(r, cells), np.nan, s_cell)
        self.a_cell = (f_node - s * nodes[None, :]).ravel()
        self.s_flat = s.ravel()
        self.row_base = flat

    def between(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """|E_b ∩ [lo, hi]| = F_b(hi) - F_b(lo) for intervals ``lo <= hi`` of
        shape (rows, M)."""
        return self(hi) - self(lo)

    def overlap(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """|E_b ∩ [lo, hi]| (rows, M) as the sum of the overlaps with the
        intervals of E_b, at most ``J`` per row (J <= 8 on the suite's
        placements): 2-4x faster than :meth:`between`'s binary searches
        when few queries share a table (measured, M = 56-232 candidates
        on 400-800 rows), the same value to rounding.  Each element is
        computed from its own ``lo``, ``hi`` only."""
        starts, ends = self._intervals()
        out = np.zeros(lo.shape)
        width, start = np.empty(lo.shape), np.empty(lo.shape)
        for j in range(starts.shape[1]):
            np.minimum(hi, ends[:, j : j + 1], out=width)
            width -= np.maximum(lo, starts[:, j : j + 1], out=start)
            np.maximum(width, 0.0, out=width)
            out += width
        return out

    def _intervals(self) -> tuple[np.ndarray, np.ndarray]:
        """E_b as intervals ``[starts, ends]`` (rows, J), maximal runs of
        slope 1, padded with empty intervals at -a (built on first use)."""
        if not hasattr(self, "_runs"):
            one = self.slope == 1.0
            pad = np.zeros((self.rows, 1), dtype=bool)
            first = one & ~np.concatenate([pad, one[:, :-1]], axis=1)
            last = one & ~np.concatenate([one[:, 1:], pad], axis=1)
            rank = np.cumsum(first, axis=1) - 1
            n_runs = max(1, int(rank[:, -1].max(initial=-1)) + 1)
            starts = np.full((self.rows, n_runs), -self.a)
            ends = np.full((self.rows, n_runs), -self.a)
            ri, ci = np.nonzero(first)
            starts[ri, rank[ri, ci]] = self.xs[ri, ci]
            ri, ci = np.nonzero(last)
            ends[ri, rank[ri, ci]] = self.xs[ri, ci + 1]
            self._runs = (starts, ends)
        return self._runs

    def exact(self, ri: np.ndarray, xq: np.ndarray) -> np.ndarray:
        """F at points ``xq`` of rows ``ri`` (1-d arrays) by binary search."""
        span = 4.0 * self.a
        if not hasattr(self, "_flat"):  # the rows side by side, built on first use
            xp = (self.xs + np.arange(self.rows)[:, None] * span).ravel()
            self._flat = (xp, self.cum.ravel(), self.slope.ravel(), self.xs.ravel())
        xp, cum, slope, xs = self._flat
        jj = np.searchsorted(xp, xq + ri * span, side="right") - 1 - ri * self.width
        np.clip(jj, 0, self.width - 2, out=jj)
        flat = jj + ri * self.width  # slope has width - 1 columns
        return cum[flat] + slope[flat - ri] * (xq - xs[flat])

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """F_b(x) for queries ``x`` of shape (rows, M) in [-a, a]."""
        if not self.cells:
            ri = np.repeat(np.arange(x.shape[0]), x.shape[1])
            return self.exact(ri, x.ravel()).reshape(x.shape)
        g = ((x + self.a) * (1.0 / self.h)).astype(np.intp)  # x >= -a: trunc = floor
        np.clip(g, 0, self.cells - 1, out=g)
        g += self.row_base[: x.shape[0]]
        f = np.take(self.s_flat, g)
        f *= x
        f += np.take(self.a_cell, g)
        slow = np.isnan(f)
        if slow.any():
            ri, ci = np.nonzero(slow)
            f[ri, ci] = self.exact(ri, x[ri, ci])
        return f
