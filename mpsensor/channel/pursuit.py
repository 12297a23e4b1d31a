r"""Pursuit paths (3.17) and interception around obstacles (3.16 with sec. 3.3)."""

from __future__ import annotations

import math
from typing import Any

import networkx as nx
import numpy as np
import shapely

from mpsensor._validation import as_float_array, check_bool, check_instance, check_positive, fail
from mpsensor.channel.clearance import with_clearance
from mpsensor.channel.records import _ASTAR, ChannelResult, PlanIteration, PursuitPlan, _no_solution
from mpsensor.channel.visibility import shortest_path
from mpsensor.channel.waypoints import (
    _length,
    _padded_free_space,
    funnel_waypoints,
    greedy_shortcut,
    waypoints_through,
)
from mpsensor.decomposition import CellDecomposition
from mpsensor.interception import intercept
from mpsensor.scenario import Workspace
from mpsensor.status import SolverStats, Status

__all__ = ["plan_interception", "plan_pursuit_path"]


def _point(name: str, value: Any) -> np.ndarray:
    """A finite point of shape (2,)."""
    p = as_float_array(name, value)
    if p.shape != (2,):
        fail(name, "must be a point of shape (2,)", f"array of shape {p.shape}")
    return p


def _centroid_lists(dec: CellDecomposition) -> tuple[list[float], list[float]]:
    """The cells' centroid x and y as lists of floats, once per decomposition (kept on it)."""
    xy = dec.__dict__.get("_centroid_xy")
    if xy is None:
        xy = tuple(dec.centroids.T.tolist())
        object.__setattr__(dec, "_centroid_xy", xy)
    return xy


def plan_pursuit_path(
    dec: CellDecomposition,
    start: np.ndarray,
    goal: np.ndarray,
    *,
    exact: bool = False,
    clearance: float = 0.0,
) -> ChannelResult:
    """Obstacle-free shortest channel from ``start`` to ``goal`` (sec. 3.3, 3.17).

    A* on the centroid distances (3.17) with the straight-line heuristic,
    from the cell of ``start`` to the cell of ``goal``; waypoints through the
    portals, shortcut inside :math:`\\mathcal C_{free}`.

    Parameters
    ----------
    dec : CellDecomposition
    start, goal : array_like, shape (2,)
        Points of :math:`\\mathcal C_{free}`, metres.
    exact : bool
        Instead of the portal midpoints: the shortest path inside the
        channel (funnel), shortcut, or the default path if shorter (so
        never longer than the default), then, bounded by its length, the
        shortest path in :math:`\\mathcal C_{free}` (A* on a visibility
        graph built as it is searched, :mod:`mpsensor.channel.visibility`):
        the same for any cell decomposition of the same
        :math:`\\mathcal C_{free}`.  Off by default: it touches
        obstacle corners (see ``clearance``), which the cell-corridor MPC
        cannot always follow.  ``cells`` stays the A* channel.
    clearance : float
        Move each bend this far off the corner it turns around, along the
        turn's outer bisector, where the path stays in
        :math:`\\mathcal C_{free}` (:mod:`mpsensor.channel.clearance`),
        metres (>= 0; default 0: the bends touch the corners).

    Returns
    -------
    ChannelResult
        ``NO_SOLUTION`` when a point is outside :math:`\\mathcal C_{free}` or
        the two cells are not connected.
    """
    check_instance("dec", dec, CellDecomposition)
    exact = check_bool("exact", exact)
    clearance = check_positive("clearance", clearance, allow_zero=True)
    start = _point("start", start)
    goal = _point("goal", goal)
    pts = np.vstack([start, goal])
    c0, cf = (int(c) for c in dec.locate(pts))
    if c0 < 0:
        return _no_solution(f"start {start.tolist()} is outside C_free", start)
    if cf < 0:
        return _no_solution(f"goal {goal.tolist()} is outside C_free", start)
    xs, ys = _centroid_lists(dec)  # plain floats: the heuristic runs per node

    def heuristic(u: int, v: int) -> float:
        return math.hypot(xs[u] - xs[v], ys[u] - ys[v])

    try:
        cells = nx.astar_path(dec.graph, c0, cf, heuristic=heuristic, weight="distance")
    except nx.NetworkXNoPath:
        return _no_solution(f"cells {c0} and {cf} are not connected", start)
    cost = float(
        sum(dec.graph.edges[u, v]["distance"] for u, v in zip(cells, cells[1:], strict=False))
    )
    if exact:
        # the shortest in C_free: within thin ellipses, else bounded by the funnel path
        wps = shortest_path(dec, start, goal)
        if wps is None:
            channel = funnel_waypoints(dec, cells, start, goal)
            wps = shortest_path(dec, start, goal, _length(channel))
        if wps is None:  # not met on the benchmark fields: the shorter channel path
            wps = greedy_shortcut(dec, channel)
            alt = waypoints_through(dec, cells, start, goal)
            if _length(alt) < _length(wps) and _padded_free_space(dec).covers(
                shapely.LineString(alt)
            ):
                wps = alt
    else:
        wps = waypoints_through(dec, cells, start, goal)
    if clearance > 0:
        wps = with_clearance(dec, wps, clearance)
    return ChannelResult(
        cells,
        wps,
        cost,
        math.nan,
        _length(wps),
        cf,
        status=Status.OPTIMAL,
        message=f"channel of {len(cells)} cells",
        stats=_ASTAR,
    )


def _plan(
    t: float,
    point: np.ndarray,
    waypoints: np.ndarray,
    cells: list[int],
    iterations: int,
    status: Status,
    message: str,
) -> PursuitPlan:
    return PursuitPlan(
        t,
        point,
        waypoints,
        cells,
        iterations,
        status=status,
        message=message,
        stats=SolverStats("plan_interception", iterations),
    )


def plan_interception(
    dec: CellDecomposition,
    pursuer_pose: np.ndarray,
    v_max: float,
    omega_max: float,
    target_position: np.ndarray,
    target_velocity: np.ndarray,
    *,
    workspace: Workspace | None = None,
    iteration: PlanIteration | None = None,
) -> PursuitPlan:
    """Interception (3.16) combined with the obstacle-free channel (sec. 3.3).

    First the interception point :math:`\\delta` of the turn-then-straight
    pursuit ignoring obstacles (:func:`mpsensor.interception.intercept`); if the
    straight path to it is free the plan is that.  Otherwise the channel path
    (:func:`plan_pursuit_path`) is longer, so the pursuer arrives later and
    the target has moved on: iterate ``t <- length(path to delta(t)) / v_max``,
    ``delta(t) = tau0 + t v``.  The path length is 1-Lipschitz in its end
    point and the target is slower than the pursuer, so the iteration
    contracts with rate at most ``|v| / v_max``; it stops when the time
    changes by less than ``iteration.tol`` (relative).

    Parameters
    ----------
    dec : CellDecomposition
        Cells of the pursuer's configuration space.
    pursuer_pose : array_like, shape (3,)
        ``[x, y, theta]``.
    v_max, omega_max : float
        Pursuer limits.
    target_position, target_velocity : array_like, shape (2,)
        The target's position now and its constant velocity.
    workspace : Workspace, optional
        Report a target that leaves S before the interception.
    iteration : PlanIteration, optional
        Limits of the path/time iteration (default ``PlanIteration()``: 30
        re-solves, relative tolerance 1e-6, ``exact=False``; with
        ``exact=True`` the shortest paths in :math:`\\mathcal C_{free}` and
        the iteration from the obstacle-free time).

    Returns
    -------
    PursuitPlan

    Examples
    --------
    A square obstacle between the pursuer and a target moving east along
    ``y = 3``; the straight line to the interception point is blocked, so
    the path goes around and the point is re-solved:

    >>> from mpsensor.decomposition import decompose
    >>> from mpsensor.scenario import Obstacle, Platform
    >>> ws = Workspace(10.0, [Obstacle([[4, 4], [6, 4], [6, 6], [4, 6]])])
    >>> dec = decompose(ws, Platform.square(0.3), 1.5)
    >>> plan = plan_interception(dec, [5.0, 8.0, 0.0], 1.0, 2.0, [1.0, 3.0], [0.3, 0.0])
    >>> str(plan.status), len(plan.waypoints) > 2, plan.iterations > 0
    ('optimal', True, True)
    """
    check_instance("dec", dec, CellDecomposition)
    pose = as_float_array("pursuer_pose", pursuer_pose)
    tau0 = as_float_array("target_position", target_position)
    vel = as_float_array("target_velocity", target_velocity)
    for name, v, shape in (
        ("pursuer_pose", pose, (3,)),
        ("target_position", tau0, (2,)),
        ("target_velocity", vel, (2,)),
    ):
        if v.shape != shape:
            fail(name, f"must have shape {shape} (one pursuer)", f"array of shape {v.shape}")
    if workspace is not None:
        check_instance("workspace", workspace, Workspace, "Workspace or None")
    if iteration is None:
        iteration = PlanIteration()
    check_instance("iteration", iteration, PlanIteration, "PlanIteration or None")
    max_iter, tol = iteration.max_iter, iteration.tol
    exact, clearance = iteration.exact, iteration.clearance
    sol = intercept(pose, v_max, omega_max, tau0, vel, workspace=workspace)
    start = pose[:2]
    if not sol.status.ok or not np.all(np.isfinite(sol.point)):
        status = Status.SOLVER_ERROR if sol.status.ok else sol.status  # ok but not finite
        return _plan(math.inf, tau0, start[None], [], 0, status, f"no interception: {sol.message}")
    t = t_free = float(sol.time)
    delta = np.asarray(sol.point, dtype=float)
    path = plan_pursuit_path(dec, start, delta, exact=exact, clearance=clearance)
    if path.status is not Status.OPTIMAL:
        return _plan(t, delta, start[None], [], 0, Status.NO_SOLUTION, path.message)
    if len(path.waypoints) == 2:  # line of sight: the (3.16) solution stands
        return _plan(t, delta, path.waypoints, path.cells, 0, sol.status, sol.message)
    status, message = Status.LIMIT_REACHED, f"path/time iteration did not settle in {max_iter}"
    it = 0
    for it in range(1, max_iter + 1):
        # exact: from the lower bound t_free, so the time may also go down
        t_new = max(t_free if exact else t, path.length / v_max)
        delta = tau0 + t_new * vel
        path = plan_pursuit_path(dec, start, delta, exact=exact, clearance=clearance)
        if path.status is not Status.OPTIMAL:
            return _plan(
                t_new,
                delta,
                start[None],
                [],
                it,
                Status.NO_SOLUTION,
                f"interception point unreachable: {path.message}",
            )
        settled = abs(t_new - t) <= tol * max(t_new, 1e-12)
        t = t_new
        if settled:
            status = Status.OPTIMAL
            message = f"path around obstacles: {it} re-solves"
            break
    if workspace is not None:
        side = workspace.side
        if np.any(delta < 0) or np.any(delta > side):
            status, message = Status.INFEASIBLE, f"target leaves S before interception at t = {t:g}"
    return _plan(t, delta, path.waypoints, path.cells, it, status, message)
