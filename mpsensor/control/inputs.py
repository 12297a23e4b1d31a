"""The inputs of one MPC step, checked: state, reference window, feed-forward, corridor.

``corridor_arrays`` pads the three corridor forms of
:meth:`~mpsensor.control.mpc.UnicycleMPC.step` to the NLP's fixed number of
half-planes.  Metres, seconds, radians.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from mpsensor._validation import fail

__all__: list[str] = []

CorridorSpec = Any  # (A, b), stacked (A (N, m, 2), b (N, m)), or N pairs; see UnicycleMPC.step


def unwrap(theta: np.ndarray) -> np.ndarray:
    """``numpy.unwrap`` of a 1-d array (jumps > pi folded), without its overhead
    (the same floats: ``diff`` as a subtraction, ``round`` as ``rint``)."""
    d = theta[1:] - theta[:-1]
    d -= (2.0 * np.pi) * np.rint(d / (2.0 * np.pi))
    out = np.empty_like(theta)
    out[0] = theta[0]
    np.add.accumulate(d, out=out[1:])
    out[1:] += theta[0]
    return out


def controls_from_states(states: np.ndarray, dt: float) -> np.ndarray:
    """Controls (n-1, 2) that move the unicycle exactly between consecutive
    states (n, 3) in ``dt``, if it can: omega from the heading change, v from
    the chord (inverse of :func:`~mpsensor.control.unicycle.unicycle_step`;
    v >= 0 by construction).

    Written out with plain ufuncs (the MPC's hot path): the same floats as
    ``numpy.diff``, ``numpy.linalg.norm`` and ``numpy.sinc``.
    """
    out = np.empty((states.shape[0] - 1, 2))
    theta = unwrap(states[:, 2])
    omega = theta[1:] - theta[:-1]
    omega /= dt
    d = states[1:, :2] - states[:-1, :2]
    d *= d
    chord = np.sqrt(d[:, 0] + d[:, 1])
    x = 0.5 * omega  # numpy.sinc(0.5 * omega * dt / pi), as numpy computes it
    x *= dt
    x /= np.pi
    x += (x == 0.0) * 1.0e-20  # numpy.sinc's where(x == 0, 1e-20, x)
    x *= np.pi
    chord /= dt * (np.sin(x) / x)
    out[:, 0] = chord
    out[:, 1] = omega
    return out


def step_inputs(state, reference_window, reference_controls, horizon: int, dt: float, limits):
    """The checked state (3,), window (N + 1, 3) and feed-forward (N, 2) of a step.

    The window's headings are unwrapped; the feed-forward (default
    :func:`controls_from_states` of the window) is clipped to
    ``limits = (u_lo, u_hi)``, each of shape (2,).
    """
    n = horizon
    x0 = np.asarray(state, dtype=float)
    if x0.shape != (3,) or not np.isfinite(x0).all():
        fail("state", "must be 3 finite numbers", state)
    ref = np.array(reference_window, dtype=float)  # a copy
    if ref.shape != (n + 1, 3) or not np.isfinite(ref).all():
        fail(
            "reference_window",
            f"must be a finite array of shape ({n + 1}, 3)",
            f"array of shape {ref.shape}",
        )
    ref[:, 2] = unwrap(ref[:, 2])
    if reference_controls is None:
        uref = controls_from_states(ref, dt)
    else:
        uref = np.array(reference_controls, dtype=float)
        if uref.shape != (n, 2) or not np.isfinite(uref).all():
            fail(
                "reference_controls",
                f"must be a finite array of shape ({n}, 2)",
                f"array of shape {uref.shape}",
            )
    lo, hi = limits
    np.maximum(uref, lo, out=uref)  # numpy.clip, without its overhead
    np.minimum(uref, hi, out=uref)
    return x0, ref, uref


def _as_pair(corridor: CorridorSpec) -> tuple[np.ndarray, np.ndarray] | None:
    """``(A, b)`` as arrays when ``corridor`` is one polygon or a stacked pair, else None."""
    if isinstance(corridor, tuple | list) and len(corridor) == 2:
        try:
            a0 = np.asarray(corridor[0], dtype=float)
            b0 = np.asarray(corridor[1], dtype=float)
        except (TypeError, ValueError):
            a0 = b0 = None
        if a0 is not None and a0.ndim in (2, 3) and a0.shape[-1] == 2:
            return a0, b0
    return None


def corridor_arrays(
    corridor: CorridorSpec, horizon: int, halfplanes: int
) -> tuple[np.ndarray, np.ndarray]:
    """Normals (N, M, 2) and offsets (N, M) with padded rows (A = 0, b = inf).

    ``halfplanes`` is the NLP's number ``M`` of corridor rows per step (0:
    the MPC has no corridor rows, and a corridor is an error).
    """
    n, m = horizon, halfplanes
    normals = np.zeros((n, m, 2))
    offsets = np.full((n, m), np.inf)
    if corridor is None:
        return normals, offsets  # every row inactive
    if m == 0:
        fail(
            "corridor",
            "needs an MPC built with corridor rows (pass corridor_halfplanes=... "
            "to the constructor)",
            "a corridor",
        )
    single = _as_pair(corridor)
    if single is not None and single[0].ndim == 2:  # one polygon for every step
        a, b = _polygon("corridor", *single, m)
        normals[:, : len(a)] = a
        offsets[:, : len(a)] = b
    elif single is not None:  # stacked
        a0, b0 = single
        if a0.shape[0] != n or b0.shape != a0.shape[:2]:
            fail(
                "corridor",
                f"stacked half-planes must have shapes ({n}, m, 2) and ({n}, m)",
                f"shapes {a0.shape} and {b0.shape}",
            )
        _polygon("corridor", a0.reshape(-1, 2), b0.ravel(), m, rows=a0.shape[1])
        normals[:, : a0.shape[1]] = a0
        offsets[:, : a0.shape[1]] = b0
    else:  # one pair per step; each distinct pair object is checked once
        pairs = list(corridor)
        if len(pairs) != n:
            fail(
                "corridor",
                f"must be (A, b), stacked (A, b) or {n} pairs (one per predicted step)",
                f"{len(pairs)} entries",
            )
        seen: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
        start, last = 0, None  # runs of the same pair are written as one slice
        for k, pair in enumerate(pairs):
            key = (id(pair[0]), id(pair[1]))
            if key not in seen:
                seen[key] = _polygon(f"corridor[{k}]", pair[0], pair[1], m)
            if key != last:
                if last is not None:
                    _write_rows(normals, offsets, start, k, seen[last])
                start, last = k, key
        _write_rows(normals, offsets, start, n, seen[last])
    return normals, offsets


def _write_rows(normals, offsets, start: int, stop: int, pair) -> None:
    """Steps ``start..stop-1`` get the half-planes ``pair = (A, b)``."""
    a, b = pair
    normals[start:stop, : len(a)] = a
    offsets[start:stop, : len(a)] = b


def _polygon(name: str, a: ArrayLike, b: ArrayLike, halfplanes: int, rows: int | None = None):
    """Checked half-planes ``A`` (m, 2) and ``b`` (m,) of one polygon, ``m <= halfplanes``."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.ndim != 2 or a.shape[1] != 2 or b.shape != (a.shape[0],):
        fail(name, "A must have shape (m, 2) and b shape (m,)", f"shapes {a.shape} and {b.shape}")
    m = a.shape[0] if rows is None else rows
    if m > halfplanes:
        fail(name, f"at most corridor_halfplanes = {halfplanes} half-planes", m)
    if not np.isfinite(a).all() or np.isnan(b).any():
        fail(name, "A must be finite and b not NaN", "non-finite values")
    return a, b
