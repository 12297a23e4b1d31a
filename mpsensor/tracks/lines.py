"""The least-squares line fit of timed positions and its gating (layer 2)."""

from __future__ import annotations

import math

import numpy as np

from mpsensor.tracks.states import distinct_times

__all__ = ["GATE_FACTOR", "GATE_FLOOR", "MAD_SCALE", "MAX_GATING_ROUNDS"]

#: Consistency constant of the MAD for a Gaussian (1 / Phi^-1(3/4)).
MAD_SCALE = 1.4826

#: Default gate, in robust scale units: ``gate = GATE_FACTOR * MAD_SCALE * MAD``.
GATE_FACTOR = 3.0

#: Floor of the default gate, relative to the data scale.
GATE_FLOOR = 1e-5

#: Most least-squares refits of the gating loop.
MAX_GATING_ROUNDS = 10


def lstsq(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """LS coefficients ``theta`` (2, 2) of ``y ~ x @ theta``; x (n, 2), y (n, 2)."""
    return np.linalg.lstsq(x, y, rcond=None)[0]


def line_summary(
    t: np.ndarray, p: np.ndarray, p0: np.ndarray, v: np.ndarray, t0: float
) -> tuple[float, np.ndarray, np.ndarray, float, int]:
    """Re-reference the line ``p0 + v (t - t0)`` at the mean of ``t`` and
    summarise its fit to ``p``: (t_ref, p(t_ref), covariance, residual_rms, dof)."""
    n = t.size
    t_ref = float(np.mean(t))
    p_ref = p0 + (t_ref - t0) * v
    dt = t - t_ref
    ssr = float(np.sum((p - (p_ref + dt[:, None] * v)) ** 2))
    dof = 2 * n - 4
    if dof > 0:
        a = np.column_stack([np.ones(n), dt])
        cov = np.kron(np.linalg.inv(a.T @ a), np.eye(2)) * (ssr / dof)
    else:
        cov = np.zeros((4, 4))
    return t_ref, p_ref, cov, math.sqrt(ssr / n), dof


def final_fit(
    times: np.ndarray, positions: np.ndarray, mask: np.ndarray
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, float, int]:
    """LS fit on ``mask``: (t_ref, p0, v, covariance, residual_rms, dof)."""
    t = times[mask]
    p = positions[mask]
    tc = float(np.mean(t))
    dt = t - tc
    c = np.mean(p, axis=0)
    st = float(np.sqrt(np.mean(dt**2)))
    theta = lstsq(np.column_stack([np.ones(t.size), dt / st]), p - c)
    v = theta[1] / st
    t_ref, p0, cov, rms, dof = line_summary(t, p, c + theta[0], v, tc)
    return t_ref, p0, v, cov, rms, dof


def gate_inliers(
    x: np.ndarray,
    y: np.ndarray,
    t: np.ndarray,
    norms: np.ndarray,
    gate: float | None,
    floor: float = GATE_FLOOR,
) -> tuple[np.ndarray | None, float, int]:
    """Gating with least-squares refits, in scaled coordinates.

    Start from the residual norms ``norms`` (n,) of a fit; keep the detections
    within the gate, refit by least squares on them, recompute every residual
    and repeat until the inlier set is stable (at most ``MAX_GATING_ROUNDS``
    refits).  The default gate (``gate=None``) is recomputed each round from
    the inliers' residual norms.  Returns (mask or None if fewer than 2
    distinct inlier times, gate used, refits).
    """

    def gate_of(nrm: np.ndarray) -> float:
        if gate is not None:
            return gate
        return max(GATE_FACTOR * MAD_SCALE * float(np.median(nrm)), floor)

    g = gate_of(norms)
    mask = norms <= g
    rounds = 0
    while rounds < MAX_GATING_ROUNDS:
        if distinct_times(t[mask]).size < 2:
            return None, g, rounds
        rounds += 1
        theta = lstsq(x[mask], y[mask])
        nrm = np.linalg.norm(y - x @ theta, axis=1)
        g = gate_of(nrm[mask])
        new = nrm <= g
        if np.array_equal(new, mask):
            break
        mask = new
    if distinct_times(t[mask]).size < 2:
        return None, g, rounds
    return mask, g, rounds
