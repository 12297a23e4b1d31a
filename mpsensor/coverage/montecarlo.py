"""Monte Carlo estimate of :math:`P_S^k`: sampled tracks tested against the disks.

Independent of the cone construction: each sampled track (entry point and
heading drawn from the model) is tested directly, a disk counting when its
distance to the ray (``geometry="ray"``) or to the chord inside S
(``"chord"``) is at most its radius.  Entry points are uniform on the
continuous perimeter for the :data:`~mpsensor.coverage.LIMIT` step, else
uniform among the intercepts of the step.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from mpsensor.coverage.cones import INSIDE_RTOL
from mpsensor.coverage.intercepts import _side_line
from mpsensor.geometry import INWARD_NORMALS, SQUARE_SIDES, ray_exit

__all__ = ["MonteCarloEstimate"]


class MonteCarloEstimate(NamedTuple):
    """Monte Carlo estimate of :math:`P_S^k`.

    Attributes
    ----------
    estimate : float
        Fraction of sampled tracks detected by at least ``k`` sensors.
    stderr : float
        Its standard error, ``sqrt(p (1 - p) / n_tracks)``.
    """

    estimate: float
    stderr: float


def _montecarlo(
    problem: Any,
    positions: np.ndarray,
    radii: np.ndarray,
    n_tracks: int,
    rng: np.random.Generator,
    chunk: int,
) -> MonteCarloEstimate:
    """The estimate from ``n_tracks`` tracks in blocks of ``chunk``, all checked."""
    side, k = problem.side, problem.k
    limit = problem.is_limit
    if not limit:
        ib = problem.intercepts
    hits_k = 0
    done = 0
    while done < n_tracks:
        m = min(chunk, n_tracks - done)
        if limit:
            s_index = rng.integers(0, len(SQUARE_SIDES), size=m)
            u = rng.uniform(0.0, side, size=m)
            b = np.empty((m, 2))
            for j in range(len(SQUARE_SIDES)):
                on = s_index == j
                axis, value = _side_line(j, side)
                b[on, axis] = value
                b[on, 1 - axis] = u[on]
            normal = INWARD_NORMALS[s_index]
        else:
            idx = rng.integers(0, len(ib.points), size=m)
            b = ib.points[idx]
            normal = ib.normals[idx]
        if problem.model == "paper":
            rel = rng.uniform(-math.pi / 2, math.pi / 2, size=m)
        else:
            rel = np.arcsin(rng.uniform(-1.0, 1.0, size=m))
        base = np.arctan2(normal[:, 1], normal[:, 0])
        dx, dy = np.cos(base + rel), np.sin(base + rel)
        if problem.geometry == "ray":
            t_max = np.full(m, np.inf)
        else:
            t_max = ray_exit(b, np.column_stack([dx, dy]), side)
        vx = positions[None, :, 0] - b[:, None, 0]
        vy = positions[None, :, 1] - b[:, None, 1]
        t = np.clip(vx * dx[:, None] + vy * dy[:, None], 0.0, t_max[:, None])
        dist = np.hypot(vx - t * dx[:, None], vy - t * dy[:, None])
        hits = (dist <= radii[None, :] * (1.0 + INSIDE_RTOL)).sum(axis=1)
        hits_k += int((hits >= k).sum())
        done += m
    p = hits_k / n_tracks
    return MonteCarloEstimate(p, math.sqrt(p * (1.0 - p) / n_tracks))
