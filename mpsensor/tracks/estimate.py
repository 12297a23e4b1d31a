"""The straight-line track estimate: its record and its ray (layer 2)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from mpsensor._validation import check_positive, fail
from mpsensor.geometry import clip_line
from mpsensor.status import SolverResult, Status

__all__ = ["TrackEstimate", "TrackRay"]


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=a.dtype, copy=True)
    a.setflags(write=False)
    return a


class TrackRay(NamedTuple):
    """An estimated track as the paper's ray (:meth:`TrackEstimate.ray`).

    Attributes
    ----------
    entry : ndarray, shape (2,)
        Where the line enters ``S`` moving forwards in time, metres.
    direction : ndarray, shape (2,)
        Unit vector of the velocity.
    """

    entry: np.ndarray
    direction: np.ndarray


@dataclass(frozen=True, eq=False)
class TrackEstimate(SolverResult):
    r"""Straight-line, constant-velocity estimate of a target track.

    The estimated position at time ``t`` is
    :math:`p(t) = p_0 + v\,(t - t_\mathrm{ref})`.  Estimates compare by
    identity (their fields are arrays).

    Attributes
    ----------
    t_ref : float
        Reference time, seconds: the mean of the times of the detections used
        in the final fit.
    position : ndarray, shape (2,)
        :math:`p_0`, the estimated position at ``t_ref``, metres.
    velocity : ndarray, shape (2,)
        :math:`v`, metres per second.
    covariance : ndarray, shape (4, 4)
        Covariance of ``(x0, y0, vx, vy)`` (m^2, m^2/s, m^2/s^2) of the final
        least-squares fit: :math:`\hat\sigma^2 (A^\top A)^{-1} \otimes I_2`
        with :math:`A = [1, t_i - t_\mathrm{ref}]` over the inliers and
        :math:`\hat\sigma^2 = \sum_i \lVert r_i\rVert^2 / \mathrm{dof}` (isotropic
        noise, the same in x and y).  All zeros when ``dof == 0`` (exact fit).
        After gating it ignores the selection of the inliers.
    residual_rms : float
        :math:`\sqrt{\mathrm{mean}\,\lVert r_i\rVert^2}` over the inliers, metres.
    inliers : ndarray of bool, shape (n,)
        Detections used in the final fit (all ``True`` without gating).
    dof : int
        Degrees of freedom of the residual variance, ``2 n_inliers - 4``.
    method : {"lstsq", "huber", "l1"}
        Estimator requested.
    status : Status
        See :func:`~mpsensor.tracks.fit_track`.
    message : str
        What was done, in words.
    stats : SolverStats
        Solver statistics; ``extra`` holds, where they apply, ``cvxpy_status``,
        ``objective`` (of the scaled problem), ``huber_delta`` and ``gate``
        (metres) and ``n_outliers``.
    heading : float
        ``atan2(vy, vx)``, radians (0 for a stationary estimate).
    speed : float
        ``|v|``, metres per second.
    n_detections : int
        Number ``n`` of detections given to the fit.
    """

    t_ref: float
    position: np.ndarray
    velocity: np.ndarray
    covariance: np.ndarray
    residual_rms: float
    inliers: np.ndarray
    dof: int
    method: str
    heading: float = field(init=False)
    speed: float = field(init=False)
    n_detections: int = field(init=False)

    # identity semantics, not the core's field-wise comparison (arrays)
    __eq__ = object.__eq__
    __hash__ = object.__hash__

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "position", _readonly(np.asarray(self.position, dtype=float).reshape(2)))
        set_(self, "velocity", _readonly(np.asarray(self.velocity, dtype=float).reshape(2)))
        set_(self, "covariance", _readonly(np.asarray(self.covariance, dtype=float).reshape(4, 4)))
        set_(self, "inliers", _readonly(np.asarray(self.inliers, dtype=bool).reshape(-1)))
        set_(self, "status", Status(self.status))
        vx, vy = (float(c) for c in self.velocity)
        set_(self, "heading", math.atan2(vy, vx))
        set_(self, "speed", math.hypot(vx, vy))
        set_(self, "n_detections", int(self.inliers.size))

    def position_at(self, t: float | np.ndarray) -> np.ndarray:
        """Estimated position at time(s) ``t``.

        Parameters
        ----------
        t : float or array_like, shape (m,)
            Times, seconds.

        Returns
        -------
        ndarray, shape (2,) or (m, 2)
            Positions, metres.
        """
        try:
            tt = np.asarray(t, dtype=float)
        except (TypeError, ValueError, OverflowError):
            fail("t", "must be a number or an array of numbers", t)
        return self.position + (tt - self.t_ref)[..., None] * self.velocity

    def _clip(self, side: float) -> tuple[np.ndarray, np.ndarray] | None:
        side = check_positive("side", side)
        if self.speed == 0.0:
            return None
        clipped = clip_line(self.position, self.velocity / self.speed, side)
        return None if clipped is None else (clipped[0], clipped[1])

    def ray(self, side: float) -> TrackRay | None:
        """The estimated track as the paper's ray: entry point and heading.

        Parameters
        ----------
        side : float
            Side length ``L`` of the workspace ``S = [0, L]^2``, metres.

        Returns
        -------
        TrackRay or None
            ``entry`` exactly on a side (:func:`mpsensor.geometry.clip_line`);
            ``None`` if the line misses S or the estimate is stationary.
        """
        ends = self._clip(side)
        if ends is None:
            return None
        return TrackRay(ends[0], self.velocity / self.speed)

    def chord(self, side: float) -> np.ndarray | None:
        """Segment of the estimated line inside ``S = [0, side]^2``.

        Parameters
        ----------
        side : float
            Side length ``L``, metres.

        Returns
        -------
        ndarray, shape (2, 2) or None
            Rows: entry and exit points (in the direction of motion), metres;
            they coincide if the line only touches a corner.  ``None`` if the
            line misses S or the estimate is stationary.
        """
        ends = self._clip(side)
        if ends is None:
            return None
        return np.vstack(ends)
