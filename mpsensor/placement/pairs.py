r"""The placement NLP's surrogate in numpy, skipping far sensor-track pairs (layer 3).

The surrogate of :mod:`mpsensor.placement.nlp` is a mean over :math:`T`
sample tracks of a soft "detected at least k times" of the soft hits
:math:`h_{ti}` of the :math:`N` disks.  A hit is a product of sigmoids
:math:`\sigma(z) = (1 + \tanh(z/2))/2`, and :math:`\sigma(z) < e^{z}`: a pair
whose first factor has :math:`z_1 = (r_i^2 - d_{ti}^2)/(2 r_i \varepsilon)
< -`\ :data:`CUTOFF` (the track's line far from the disk) or whose second
has :math:`z_2 = (s_{ti} + r_i)/\varepsilon < -`\ :data:`CUTOFF` (the disk
behind the entry point) has :math:`h_{ti} < e^{-30} \approx 10^{-13}` and
a gradient below :math:`10^{-13}/\varepsilon` per metre.  Those pairs are
skipped; the others go through the same formulas as the CasADi function
(value and the analytic gradient in one pass).  On sparse problems (L = 100
m, r = 5 m) most pairs are far; every pair's distance is still computed
(cheap multiplications), only the sigmoids are restricted.

:class:`PairSurrogate` evaluates value and gradient together and keeps the
last point's answer, since IPOPT asks for the gradient at the point whose
value it has just computed.  The NLP wraps it in a CasADi callback
(:func:`surrogate_callback`; through CasADi's copy-free ``eval_buffer``, which
skips building a ``DM`` for every argument and result: measured at a kept
point, a value call 55 -> 33 us and a Jacobian call 107 -> 38 us).  The
multistart scores every point exactly, so the skipped pairs never decide a
returned value.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["CUTOFF", "PairSurrogate", "surrogate_callback"]

#: Pairs with a sigmoid argument below ``-CUTOFF`` are skipped (``exp(-30)``
#: is about ``1e-13``).
CUTOFF = 30.0


def _sig(z: np.ndarray) -> np.ndarray:
    """The sigmoid ``(1 + tanh(z/2)) / 2``."""
    out = np.tanh(0.5 * z)
    out += 1.0
    out *= 0.5
    return out


class PairSurrogate:
    """Value and gradient of the smoothed surrogate, far pairs skipped.

    Parameters
    ----------
    tracks : ndarray, shape (T, 5)
        ``bx, by, ux, uy, chord length`` (metres; ``u`` a unit vector).
    radii : ndarray, shape (N,)
        Metres.
    k : int
        Detections required.
    chord : bool
        Include the chord-end factor.
    """

    def __init__(self, tracks: np.ndarray, radii: np.ndarray, k: int, chord: bool):
        self.tracks = np.asarray(tracks, float)
        self.radii = np.asarray(radii, float)
        self.k = int(k)
        self.chord = bool(chord)
        self._key: tuple[bytes, bytes] | None = None
        self._last: tuple[float, dict] = (0.0, {})
        self.evaluations = 0
        self.pairs = 0  # pairs evaluated in all (not skipped)

    def value(self, x: np.ndarray, eps: float, tau: float) -> float:
        """The surrogate at ``x`` (2N,) with smoothing ``eps`` (m) and ``tau``."""
        return self._pass(x, eps, tau)[0]

    def gradient(self, x: np.ndarray, eps: float, tau: float) -> np.ndarray:
        """Its gradient (2N,), 1/m (reusing the value's pass at the same point)."""
        value, state = self._pass(x, eps, tau)
        if state.get("grad") is None:
            state["grad"] = self._gradient(state, eps, tau)
        return state["grad"]

    def evaluate(self, x: np.ndarray, eps: float, tau: float) -> tuple[float, np.ndarray]:
        """``(value, gradient (2N,))`` at ``x`` (2N,) with smoothing ``eps`` (m), ``tau``."""
        return self.value(x, eps, tau), self.gradient(x, eps, tau)

    def _pass(self, x: np.ndarray, eps: float, tau: float) -> tuple[float, dict]:
        """The value at ``x`` and what its gradient needs (the last point kept)."""
        x = np.asarray(x, float).ravel()
        key = (x.tobytes(), np.array([eps, tau]).tobytes())
        if key == self._key:
            return self._last
        tr, r = self.tracks, self.radii
        n_t, n = len(tr), len(r)
        vx = x[0::2][None, :] - tr[:, 0:1]  # (T, N)
        vy = x[1::2][None, :] - tr[:, 1:2]
        ux, uy = tr[:, 2:3], tr[:, 3:4]
        along = vx * ux + vy * uy
        perp = vx * uy - vy * ux
        z1 = (r * r - perp * perp) / (2.0 * r * eps)
        z2 = (along + r) / eps
        keep = (z1 > -CUTOFF) & (z2 > -CUTOFF)
        if self.chord:
            z3 = (tr[:, 4:5] - along + r) / eps
            keep &= z3 > -CUTOFF
        flat = np.flatnonzero(keep)
        ti, si = np.divmod(flat, n)
        s1, s2 = _sig(np.take(z1, flat)), _sig(np.take(z2, flat))
        hit = s1 * s2
        s3 = None
        if self.chord:
            s3 = _sig(np.take(z3, flat))
            hit *= s3
        total = np.bincount(ti, weights=hit, minlength=n_t)
        out = _sig((total - self.k + 0.5) / tau)
        value = float(out.sum() / n_t)
        state = {
            "ti": ti, "si": si, "s1": s1, "s2": s2, "s3": s3, "hit": hit, "out": out,
            "perp": np.take(perp, flat), "grad": None,
        }  # fmt: skip
        self.evaluations += 1
        self.pairs += len(flat)
        self._key, self._last = key, (value, state)
        return value, state

    def _gradient(self, st: dict, eps: float, tau: float) -> np.ndarray:
        """d value / d hit_ti, then d hit / d p_i through each factor."""
        tr, r = self.tracks, self.radii
        n_t, n = len(tr), len(r)
        ti, si, out, s1, s2, s3 = st["ti"], st["si"], st["out"], st["s1"], st["s2"], st["s3"]
        w = np.take(out * (1.0 - out) / (tau * n_t), ti) * st["hit"]
        rs, uxs, uys = np.take(r, si), np.take(tr[:, 2], ti), np.take(tr[:, 3], ti)
        d1 = (1.0 - s1) / (rs * eps) * st["perp"]  # dz1/dperp = -perp / (r eps)
        d2 = (1.0 - s2) / eps
        if s3 is not None:
            d2 -= (1.0 - s3) / eps
        grad = np.empty(2 * n)
        grad[0::2] = np.bincount(si, weights=w * (d2 * uxs - d1 * uys), minlength=n)
        grad[1::2] = np.bincount(si, weights=w * (d1 * uxs + d2 * uys), minlength=n)
        return grad


def _read(buffer: Any) -> np.ndarray:
    """A copy of a CasADi callback's input buffer (a memoryview of doubles)."""
    return np.frombuffer(buffer, dtype=np.float64).copy()


def surrogate_callback(evaluator: PairSurrogate, scale: float) -> Any:
    """A CasADi function ``f(x (2N,), p (2,)) = -scale * surrogate`` whose
    Jacobian in ``x`` is the evaluator's gradient (``p = (eps, tau)``)."""
    import casadi as ca

    n2 = 2 * len(evaluator.radii)

    class _Grad(ca.Callback):
        def __init__(self) -> None:
            ca.Callback.__init__(self)
            self.construct("surrogate_grad", {})

        def get_n_in(self) -> int:
            return 3

        def get_n_out(self) -> int:
            return 2

        def get_sparsity_in(self, i: int) -> Any:
            return ca.Sparsity.dense((n2, 2, 1)[i], 1)

        def get_sparsity_out(self, i: int) -> Any:
            return ca.Sparsity.dense(1, (n2, 2)[i])

        def eval(self, arg: list) -> list:
            p = np.asarray(arg[1]).ravel()
            g = evaluator.gradient(np.asarray(arg[0]).ravel(), float(p[0]), float(p[1]))
            return [ca.DM(-scale * g).T, ca.DM.zeros(1, 2)]

        def has_eval_buffer(self) -> bool:
            return True

        def eval_buffer(self, arg: tuple, res: tuple) -> int:
            # the raw buffers (no DM built per call); values as eval's
            x, p = _read(arg[0]), _read(arg[1])
            g = evaluator.gradient(x, float(p[0]), float(p[1]))
            if res[0] is not None:  # (an output CasADi does not need is None)
                np.frombuffer(res[0], dtype=np.float64)[:] = -scale * g
            if res[1] is not None:
                np.frombuffer(res[1], dtype=np.float64)[:] = 0.0
            return 0

    class _Value(ca.Callback):
        def __init__(self) -> None:
            ca.Callback.__init__(self)
            self._grads: list = []
            self.construct("surrogate_value", {"enable_fd": False})

        def get_n_in(self) -> int:
            return 2

        def get_n_out(self) -> int:
            return 1

        def get_sparsity_in(self, i: int) -> Any:
            return ca.Sparsity.dense((n2, 2)[i], 1)

        def get_sparsity_out(self, i: int) -> Any:
            return ca.Sparsity.dense(1, 1)

        def eval(self, arg: list) -> list:
            p = np.asarray(arg[1]).ravel()
            v = evaluator.value(np.asarray(arg[0]).ravel(), float(p[0]), float(p[1]))
            return [ca.DM(-scale * v)]

        def has_eval_buffer(self) -> bool:
            return True

        def eval_buffer(self, arg: tuple, res: tuple) -> int:
            x, p = _read(arg[0]), _read(arg[1])
            v = evaluator.value(x, float(p[0]), float(p[1]))
            if res[0] is not None:
                np.frombuffer(res[0], dtype=np.float64)[0] = -scale * v
            return 0

        def has_jacobian(self) -> bool:
            return True

        def get_jacobian(self, name: str, inames: list, onames: list, opts: dict) -> Any:
            grad = _Grad()
            self._grads.append(grad)  # CasADi holds no Python reference: keep each alive
            return grad

    return _Value()
