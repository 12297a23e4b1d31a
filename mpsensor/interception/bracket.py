"""The first root of the time equation of eq. (3.16) by a grid scan and Brent's method.

The reference method of :func:`~mpsensor.interception.intercept`
(``method="bracket"``): no piece logic, the closed-disk test of erratum C2
at every point, one problem at a time.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from mpsensor.interception.turn_straight import Batch

__all__: list[str] = []

_BRACKET_GRID = 2048  # grid intervals of method="bracket"


def bracket_times(batch: Batch, t_lo, t_hi, atol) -> tuple[NDArray, NDArray]:
    """Grid scan of the full F (closed-disk test at each point), then brentq.

    The grid is uniform (2049 points) plus the times where delta(t) crosses a
    turn circle and their neighbours at +-1e-12 relative, so that a window of
    feasibility between two crossings (a target passing close to the
    pursuer, between its two circles) is not stepped over.  Returns
    ``(t, found)``; ``t`` is NaN where no t with F <= atol was found.
    """
    from scipy.optimize import brentq

    n = batch.n
    t_out = np.full(n, np.nan)
    found = np.zeros(n, dtype=bool)
    frac = np.linspace(0.0, 1.0, _BRACKET_GRID + 1)
    chunk = max(1, 2_000_000 // len(frac))
    for start in range(0, n, chunk):
        idx = np.arange(start, min(n, start + chunk))
        sub = batch.take(idx)
        ts = t_lo[idx, None] + (t_hi - t_lo)[idx, None] * frac
        cross = np.column_stack([*sub.crossings(1.0), *sub.crossings(-1.0)])
        cross = np.concatenate([cross * (1.0 - 1e-12), cross, cross * (1.0 + 1e-12)], axis=1)
        keep = np.isfinite(cross) & (cross > t_lo[idx, None]) & (cross < t_hi[idx, None])
        ts = np.sort(np.concatenate([ts, np.where(keep, cross, t_hi[idx, None])], axis=1))
        F = sub.evaluate(ts).F
        feas = F <= atol[idx, None]
        has = feas.any(axis=1)
        first = np.argmax(feas, axis=1)
        for m in np.flatnonzero(has):
            i, j = idx[m], first[m]
            if j == 0:
                t_out[i], found[i] = ts[m, 0], True
                continue
            one = sub.take(np.array([m]))

            def f(x, one=one):
                return float(one.evaluate(np.array([x])).F[0])

            a, b = ts[m, j - 1], ts[m, j]
            if f(b) >= 0.0:  # 0 <= F(b) <= atol: b is accepted
                t_out[i], found[i] = b, True
                continue
            xtol = 1e-15 * max(abs(b), 1e-300)
            x = brentq(f, a, b, xtol=xtol, rtol=4 * np.finfo(float).eps, maxiter=200)
            if f(x) > atol[i]:  # left of a jump down: step onto the feasible side
                for _ in range(8):
                    x = min(b, x + 2 * xtol)
                    if f(x) <= atol[i]:
                        break
            t_out[i], found[i] = x, True
    return t_out, found
