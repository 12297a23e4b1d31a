"""The result records of the channel planners (on the SolverResult core)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mpsensor._validation import check_bool, check_int, check_positive
from mpsensor.status import SolverResult, SolverStats, Status

__all__ = ["ChannelResult", "PlanIteration", "PursuitPlan"]


@dataclass(frozen=True)
class ChannelResult(SolverResult):
    """A channel of cells and its waypoints, a :class:`~mpsensor.status.SolverResult`.

    Attributes
    ----------
    cells : list of int
        Cell ids from the start cell to the goal cell (empty if none).
    waypoints : ndarray, shape (m, 2)
        Polyline in :math:`\\mathcal C_{free}`, metres.
    cost : float
        A* cost of the channel (planning cost units for detection, metres
        for pursuit); inf if none.
    reward : float
        Sum of the arc rewards (3.1) along the channel (detection), or
        ``P_R + P_S^k`` gain of the goal; NaN for pursuit.
    length : float
        Length of the waypoint polyline, metres.
    goal_cell : int
        -1 if none.
    p_r : ndarray, shape (n_cells,) or None
        :math:`P_R` of every cell (3.15) (detection channels; ``None`` for
        pursuit and failed plans).
    gain : ndarray, shape (n_cells,) or None
        Coverage gain :math:`P_S^k(\\mathcal X_\\kappa) - P_S^k(\\mathcal X)` of
        moving the sensor to each cell's centroid (detection channels).
    r_max : float
        :math:`R_{\\max}`, the largest arc reward of the graph (detection;
        NaN otherwise).
    status : Status
        ``OPTIMAL``, or ``NO_SOLUTION`` (start or goal outside
        :math:`\\mathcal C_{free}`, or not connected).
    message : str
    stats : SolverStats
        ``solver`` ``"astar"``.
    """

    cells: list[int]
    waypoints: np.ndarray
    cost: float
    reward: float
    length: float
    goal_cell: int = -1
    p_r: np.ndarray | None = None
    gain: np.ndarray | None = None
    r_max: float = math.nan


_ASTAR = SolverStats("astar")


def _no_solution(message: str, start: np.ndarray) -> ChannelResult:
    return ChannelResult(
        [],
        start[None, :],
        math.inf,
        math.nan,
        0.0,
        status=Status.NO_SOLUTION,
        message=message,
        stats=_ASTAR,
    )


@dataclass(frozen=True)
class PursuitPlan(SolverResult):
    """Interception point, time and obstacle-free path of one pursuer, a ``SolverResult``.

    Attributes
    ----------
    time : float
        Interception time from now, seconds (the pursuer at ``v_max`` along
        ``waypoints``; along a free line of sight, the turn-then-straight time
        of (3.16)).
    point : ndarray, shape (2,)
        Interception point :math:`\\delta`, metres.
    waypoints : ndarray, shape (m, 2)
        Obstacle-free polyline from the pursuer to :math:`\\delta`.
    cells : list of int
        The A* channel.
    iterations : int
        Re-solves of the interception along the path (0 when the straight
        path to :math:`\\delta` is free).
    status : Status
        ``OPTIMAL``; ``LIMIT_REACHED`` when the path/time iteration did not
        settle; ``NO_SOLUTION`` when no interception exists or its point is
        unreachable; the interception's status otherwise (e.g. ``INFEASIBLE``
        when the target leaves S first).
    message : str
    stats : SolverStats
        ``solver`` ``"plan_interception"`` and ``iterations``.
    """

    time: float
    point: np.ndarray
    waypoints: np.ndarray
    cells: list[int]
    iterations: int


@dataclass(frozen=True)
class PlanIteration:
    """Limits of the path/time iteration of :func:`~mpsensor.channel.plan_interception`.

    Attributes
    ----------
    max_iter : int
        Most re-solves of the interception point along the channel path (>= 0).
    tol : float
        Relative change of the interception time below which the iteration
        has settled (> 0, dimensionless).
    exact : bool
        Plan with the shortest path in :math:`\\mathcal C_{free}`
        (``plan_pursuit_path(..., exact=True)``) and iterate
        ``t <- max(t_free, L(t) / v_max)`` from the obstacle-free time
        ``t_free`` (a lower bound), so the time can also go down when the
        path shortens as the target moves; default False: the portal
        waypoints and ``t <- max(t, L(t) / v_max)`` (non-decreasing).
    clearance : float
        ``clearance`` of :func:`~mpsensor.channel.plan_pursuit_path`: bends
        moved this far off the corners, metres (>= 0, default 0).
    """

    max_iter: int = 30
    tol: float = 1e-6
    exact: bool = False
    clearance: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "max_iter", check_int("max_iter", self.max_iter, minimum=0))
        object.__setattr__(self, "tol", check_positive("tol", self.tol))
        object.__setattr__(self, "exact", check_bool("exact", self.exact))
        c = check_positive("clearance", self.clearance, allow_zero=True)
        object.__setattr__(self, "clearance", c)
