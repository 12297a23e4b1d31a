r"""The first root of the time equation of eq. (3.16): window, pieces, safeguarded Newton.

Why the root is well bracketed
------------------------------
The gradient of :math:`\ell` with respect to :math:`\delta` is the unit vector
:math:`u` of the final straight leg (away from the circles), hence
:math:`F'(t) = u\cdot v_\tau - V \le \lVert v_\tau\rVert - V`: when the target
is slower than the pursuer, :math:`F` is strictly decreasing between its
jumps.  The jumps are where :math:`\delta(t)` enters or leaves one of the two
(open) disks, the roots of two quadratics in :math:`t`, so :math:`[t_{lb},
t_{hi}]` splits into at most five pieces on which :math:`F` is continuous and
monotone.  (Each circle's arc also jumps by :math:`2\pi` where
:math:`\delta` crosses the forward heading ray, but there the other circle's
path is the shorter one, so the chosen length does not jump; the exception
is :math:`\delta(t) = p_0` exactly, where both circles touch: a bracket that
collapses to a few ulps without a root is taken as a jump at its right end.)
The holonomic interception time :math:`t_{lb}` (positive root of
:math:`\lVert\tau_0 + t v_\tau - p_0\rVert = V t`) is a lower bound, since
:math:`\ell(\delta) \ge \lVert\delta - p_0\rVert`, and with
:math:`\lVert v_\tau\rVert < V`,
:math:`t_{hi} = (\lVert\tau_0 - p_0\rVert + (2\pi + 2) r_t) / (V - \lVert
v_\tau\rVert)` is an upper bound (:math:`F(t_{hi}) \le 0`).  The first piece
whose end value is :math:`\le 0` contains the answer.

When the target is at least as fast as the pursuer, :math:`F \le 0` needs
the holonomic :math:`F_h \le 0`, i.e. :math:`t` between the two holonomic
roots (none: ``NO_SOLUTION``); :math:`F` need not be monotone there, so each
piece is sampled at 65 points to find the first sign change (a pair of roots
closer than the sampling step can be missed).  For the borderline
:math:`\lVert v_\tau\rVert = V` exactly the window is capped at
:math:`t_{lb} + 4(\lVert\tau_0 - p_0\rVert + (2\pi+2) r_t)/V`.

The root itself is found by a safeguarded Newton method on the piece
(erratum C3), bisection when a step leaves the bracket.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from mpsensor.interception.holonomic import holonomic_roots
from mpsensor.interception.turn_straight import TWO_PI, Batch

__all__: list[str] = []

MAX_ITER = 100


def search_window(batch: Batch) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Search window ``[t_lo, t_hi]``, existence and the tolerance scale per problem."""
    v_max = batch.v_max
    a = v_max**2 - batch.speed**2
    t1, t2, exists = holonomic_roots(batch.dist**2, batch.ef0 * batch.vf + batch.es0 * batch.vs, a)
    reach = batch.dist + (TWO_PI + 2.0) * batch.r
    with np.errstate(divide="ignore", invalid="ignore"):
        t_hi_slow = reach / (v_max - batch.speed)
    t_hi = np.where(a > 0.0, t_hi_slow, np.where(a == 0.0, t1 + 4.0 * reach / v_max, t2))
    t_hi = np.where(exists, np.maximum(t_hi, t1), np.nan)
    scale = batch.dist + batch.r + v_max * np.where(exists, t1, 0.0)
    return t1, t_hi, exists, scale


# --------------------------------------------------------------------------
# root finding


class Found(NamedTuple):
    kind: NDArray  # 0: no feasible time, 1: at a piece start, 2: root in [lo, hi]
    t: NDArray  # kind 1: the time; kind 2: lo
    lo: NDArray
    hi: NDArray
    F_lo: NDArray
    avail_left: NDArray
    avail_right: NDArray
    end: NDArray  # right end of the piece


def first_feasible(batch: Batch, t_lo, t_hi, atol, samples: int) -> Found:
    """Locate the first t in [t_lo, t_hi] with F <= atol on continuous pieces."""
    n = batch.n
    cuts = [t_lo]
    for sign in (1.0, -1.0):
        for tc in batch.crossings(sign):
            inside = np.isfinite(tc) & (tc > t_lo) & (tc < t_hi)
            cuts.append(np.where(inside, tc, t_hi))
    cuts.append(t_hi)
    bounds = np.sort(np.column_stack(cuts), axis=1)  # (n, 6)
    left_t, right_t = bounds[:, :-1], bounds[:, 1:]
    valid = right_t > left_t
    valid[:, 0] = True
    mid = 0.5 * (left_t + right_t)
    tiny = -1e-12 * (batch.dist + batch.r)[:, None] ** 2
    av_l = batch.lam2(mid, 1.0) >= tiny
    av_r = batch.lam2(mid, -1.0) >= tiny
    frac = np.linspace(0.0, 1.0, samples)
    ts = left_t[..., None] + (right_t - left_t)[..., None] * frac  # (n, 5, samples)
    ev = batch.evaluate(ts, av_l[..., None], av_r[..., None])
    feasible = (ev.F <= atol[:, None, None]) & valid[..., None]
    flat = feasible.reshape(n, -1)
    has = flat.any(axis=1)
    first = np.argmax(flat, axis=1)
    k, j = np.divmod(first, samples)
    rows = np.arange(n)
    jm = np.maximum(j - 1, 0)
    kind = np.where(has, np.where(j == 0, 1, 2), 0)
    t_at = ts[rows, k, j]
    lo = ts[rows, k, jm]
    return Found(
        kind=kind,
        t=np.where(kind == 1, t_at, lo),
        lo=lo,
        hi=t_at,
        F_lo=ev.F[rows, k, jm],
        avail_left=av_l[rows, k],
        avail_right=av_r[rows, k],
        end=right_t[rows, k],
    )


def newton_polish(batch: Batch, t, avail_left, avail_right, lo, hi, steps: int = 2) -> NDArray:
    """Up to ``steps`` plain Newton steps from ``t``, each kept only if it stays in
    ``[lo, hi]`` and reduces ``|F|`` (for iterates already within tolerance)."""
    ev = batch.evaluate(t, avail_left, avail_right)
    F, dF = ev.F, ev.dF
    for _ in range(steps):
        with np.errstate(divide="ignore", invalid="ignore"):
            tp = t - F / dF
        ok = np.isfinite(tp) & (tp >= lo) & (tp <= hi) & (F != 0.0)
        if not ok.any():
            break
        ev = batch.evaluate(np.where(ok, tp, t), avail_left, avail_right)
        better = ok & (np.abs(ev.F) < np.abs(F))
        t = np.where(better, tp, t)
        F, dF = np.where(better, ev.F, F), np.where(better, ev.dF, dF)
    return t


def newton_roots(batch: Batch, found: Found, atol, tol: float) -> tuple[NDArray, NDArray]:
    """Safeguarded Newton on [lo, hi] (F(lo) > atol >= F(hi)); returns (t, iterations).

    A Newton step that leaves the bracket (or a non-decreasing F) is replaced
    by bisection.  Stops when ``|F| <= atol`` and the next Newton step is at
    most ``tol * hi``; that next step is then taken too (a polishing step,
    kept if it stays in the piece and reduces ``|F|``), so the
    time is accurate to rounding, not only to ``tol``.  A bracket collapsed to
    a few ulps without a root is a jump over 0: ``hi`` is returned.
    """
    eps = np.finfo(float).eps
    lo, hi = found.lo.copy(), found.hi.copy()
    tol_t = tol * np.maximum(hi, np.finfo(float).tiny)
    av_l, av_r = found.avail_left, found.avail_right
    t = lo.copy()
    ev = batch.evaluate(t, av_l, av_r)
    F, dF = ev.F, ev.dF
    out_t = t.copy()
    iters = np.full(batch.n, MAX_ITER, dtype=int)
    polish: list[tuple[NDArray, ...]] = []
    active = np.arange(batch.n)
    sub = batch
    for it in range(1, MAX_ITER + 1):
        with np.errstate(divide="ignore", invalid="ignore"):
            tn = t - F / dF
        bad = ~(dF < 0.0) | ~(tn > lo) | ~(tn < hi)  # step leaves the bracket
        tn = np.where(bad, 0.5 * (lo + hi), tn)
        ev = sub.evaluate(tn, av_l, av_r)
        pos = ev.F > 0.0
        lo = np.where(pos, tn, lo)
        hi = np.where(pos, hi, tn)
        t, F, dF = tn, ev.F, ev.dF
        with np.errstate(divide="ignore", invalid="ignore"):
            small_step = np.abs(F) <= tol_t[active] * -dF  # next Newton step <= tol * hi
        converged = (np.abs(F) <= atol[active]) & small_step
        collapsed = ~converged & (hi - lo <= 4.0 * eps * np.abs(hi))
        done = converged | collapsed
        if done.any():
            out_t[active[done]] = np.where(collapsed, hi, t)[done]
            iters[active[done]] = it
            c = np.abs(F) <= atol[active]  # within tolerance (a jump is far outside)
            polish.append((active[c], t[c]))
            keep = ~done
            if not keep.any():
                break
            active = active[keep]
            sub = batch.take(active)
            lo, hi, t, F, dF = lo[keep], hi[keep], t[keep], F[keep], dF[keep]
            av_l, av_r = found.avail_left[active], found.avail_right[active]
    else:
        out_t[active] = t  # iteration limit: best iterate, status decided by the residual
    if polish:
        idx, t = (np.concatenate(x) for x in zip(*polish, strict=True))
        out_t[idx] = newton_polish(
            batch.take(idx),
            t,
            found.avail_left[idx],
            found.avail_right[idx],
            found.lo[idx],
            found.end[idx],
            steps=1,
        )
    return out_t, iters
