r"""Rewards (3.1), the A* channel (3.3) and pursuit paths (3.17) (layer 4).

Reward of moving a sensor from cell :math:`\kappa_l` to an adjacent cell
:math:`\kappa_r` (3.1): :math:`R = P_R(\kappa_r) + \Delta P_S^k(\kappa_l,
\kappa_r)`, with :math:`P_R` the probability of detecting a partially
observed target from the cell (3.15; uniform over each C-target by default,
pluggable) and :math:`\Delta P_S^k` the change of track coverage (3.11) when
the sensor's disk moves between the cells' centroids, all cells at once with
:func:`mpsensor.coverage.coverage_gain`.

Channel search (docs/DESIGN.md sec. 3): A* cannot take negative costs, and a
reward sum is a longest-path problem; along a channel the
:math:`\Delta P_S^k` terms telescope.  So arcs get the non-negative cost

.. math::  c(\kappa_l, \kappa_r) = w_d\, d(\kappa_l, \kappa_r)
           + w_r\, (R_{\max} - R(\kappa_l, \kappa_r)),

with :math:`d` the distance between centroids (3.17) and :math:`R_{\max}`
the largest arc reward of the graph (an upper bound of every :math:`R`), and
A* uses the heuristic :math:`w_d \lVert \bar q - \bar q_f\rVert`, admissible
because the reward term is never negative.  The final cell (sec. 3) is the
observation cell maximizing :math:`P_R + P_S^k`; without observation cells,
the cell whose centroid most increases :math:`P_S^k` (or the current cell
when no move helps).

Waypoints: the start point, the midpoints of the portals (shared edges)
along the channel, and the goal point; consecutive waypoints lie in one
closed convex cell, so the polyline stays in :math:`\mathcal C_{free}`.  A
shortcut pass then drops waypoints whose neighbours see each other inside
:math:`\mathcal C_{free}` (checked with shapely).

The module is a little over ~600 lines: the two planners share the result
records, the waypoint construction and the A* conventions, and their
docstrings carry runnable examples.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import networkx as nx
import numpy as np
import shapely

from mpsensor._validation import (
    as_float_array,
    check_instance,
    check_int,
    check_points,
    check_positive,
    fail,
)
from mpsensor.coverage import coverage_gain, track_coverage
from mpsensor.decomposition import CellDecomposition
from mpsensor.intercept import intercept
from mpsensor.scenario import (
    CoverageModel,
    CoverageSettings,
    TrackGeometry,
    Workspace,
    resolve_boundary_step,
)
from mpsensor.status import SolverResult, SolverStats, Status

__all__ = [
    "ChannelResult",
    "PursuitPlan",
    "cell_rewards",
    "plan_detection",
    "plan_interception",
    "plan_pursuit_path",
    "uniform_track_reward",
    "waypoints_through",
]

RewardFn = Callable[[CellDecomposition, int], float]


def uniform_track_reward(p_detect: float = 1.0) -> RewardFn:
    """:math:`P_R` uniform over each C-target (3.15), the paper's choice.

    A cell inside the C-targets of the tracks ``J`` gets
    :math:`1 - (1 - p)^{|J|}`: the probability of at least one new detection
    when each target is detected with probability ``p_detect`` once within
    range; void cells get 0.
    """
    p = check_positive("p_detect", p_detect)
    if p > 1:
        fail("p_detect", "must be <= 1", p_detect)

    def reward(dec: CellDecomposition, cell: int) -> float:
        m = len(dec.graph.nodes[cell]["track"])
        return 1.0 - (1.0 - p) ** m

    return reward


@dataclass(frozen=True)
class ChannelResult(SolverResult):
    """A channel of cells and its waypoints (on the :class:`~mpsensor.status.SolverResult` core).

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
        :math:`\\mathcal C_{free}`, or not connected); keyword-only, like
        ``message`` and ``stats``.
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


def _coverage_settings(
    side: float,
    coverage: CoverageSettings | None,
    boundary_step: float | None,
    model: CoverageModel | str | None,
    geometry: TrackGeometry | str | None,
) -> tuple[float | None, CoverageModel | str, TrackGeometry | str]:
    """``(boundary_step, model, geometry)`` from a record or the keyword form."""
    if coverage is None:
        if boundary_step is None:
            fail("boundary_step", "must be given (or coverage=CoverageSettings(...))")
        return boundary_step, model or CoverageModel.PAPER, geometry or TrackGeometry.RAY
    check_instance("coverage", coverage, CoverageSettings, "CoverageSettings or None")
    given = [
        n
        for n, v in (("boundary_step", boundary_step), ("model", model), ("geometry", geometry))
        if v is not None
    ]
    if given:
        fail("coverage", f"must not be given together with {', '.join(given)}", coverage)
    step = resolve_boundary_step(side, coverage.boundary_step)
    return step, coverage.model, coverage.geometry


def cell_rewards(
    dec: CellDecomposition,
    positions: np.ndarray,
    radii: float | np.ndarray,
    side: float,
    k: int,
    sensor: int,
    *,
    coverage: CoverageSettings | None = None,
    boundary_step: float | None = None,
    p_reward: RewardFn | None = None,
    model: CoverageModel | str | None = None,
    geometry: TrackGeometry | str | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """:math:`P_R` and the coverage gain of moving ``sensor`` to each cell.

    The coverage settings come as a record (``coverage``) or, as in earlier
    versions, as the keywords ``boundary_step`` (then required), ``model``
    (default ``"paper"``) and ``geometry`` (default ``"ray"``); not both.
    Hence more than 8 parameters: the keyword form is kept.

    Returns
    -------
    p_r : ndarray, shape (n_cells,)
        :math:`P_R(\\kappa)` (3.15).
    gain : ndarray, shape (n_cells,)
        :math:`P_S^k(\\mathcal X_\\kappa) - P_S^k(\\mathcal X)`, the sensor
        moved to the cell's centroid (3.11), one vectorized call.
    """
    check_instance("dec", dec, CellDecomposition)
    step, model, geometry = _coverage_settings(side, coverage, boundary_step, model, geometry)
    reward = p_reward or uniform_track_reward()
    n = dec.graph.number_of_nodes()
    p_r = np.array([reward(dec, i) for i in range(n)])
    gain = coverage_gain(
        positions,
        radii,
        side,
        k,
        sensor,
        dec.centroids,
        coverage=CoverageSettings(step, model, geometry),
    )
    return p_r, gain


def plan_detection(
    dec: CellDecomposition,
    positions: np.ndarray,
    radii: float | np.ndarray,
    side: float,
    k: int,
    sensor: int,
    *,
    coverage: CoverageSettings | None = None,
    boundary_step: float | None = None,
    p_reward: RewardFn | None = None,
    w_distance: float = 1.0,
    w_reward: float | None = None,
    model: CoverageModel | str | None = None,
    geometry: TrackGeometry | str | None = None,
) -> ChannelResult:
    """The detection-mode channel (3.3) of sensor ``sensor``.

    Parameters
    ----------
    dec : CellDecomposition
        Cells of the sensor's configuration space (with the C-targets of the
        partially observed tracks).
    positions, radii, side, k
        The network (as in :func:`mpsensor.coverage.track_coverage`).
    sensor : int
        The sensor to deploy.
    coverage : CoverageSettings, optional
        The coverage settings (e.g. ``scenario.coverage``; a ``None``
        boundary step means ``side / 100``).
    boundary_step, model, geometry : optional
        The keyword form of ``coverage`` (earlier versions): ``boundary_step``
        is then required, ``model`` defaults to ``"paper"``, ``geometry`` to
        ``"ray"``.  Not together with ``coverage``; the keyword form is why
        this function has more than 8 parameters.
    p_reward : callable, optional
        ``p_reward(dec, cell) -> P_R``; default :func:`uniform_track_reward`.
    w_distance, w_reward : float
        Cost weights; ``w_reward`` defaults to ``L`` (a unit of reward is
        worth crossing the square once), so that the two terms are
        commensurate.

    Returns
    -------
    ChannelResult
        With the per-cell ``p_r`` and ``gain`` and ``r_max``.

    Examples
    --------
    Sensor 1 of three is sent to observe a track along ``y = 3``:

    >>> from mpsensor.decomposition import decompose
    >>> from mpsensor.scenario import Obstacle, Platform
    >>> ws = Workspace(10.0, [Obstacle([[4, 4], [6, 4], [6, 6], [4, 6]])])
    >>> dec = decompose(ws, Platform.square(0.3), 1.5, [[[0.0, 3.0], [10.0, 3.0]]])
    >>> positions = [[2.0, 8.0], [8.0, 8.0], [5.0, 1.5]]
    >>> res = plan_detection(
    ...     dec, positions, 1.5, 10.0, 2, 0, coverage=CoverageSettings(boundary_step=0.5)
    ... )
    >>> str(res.status), dec.graph.nodes[res.goal_cell]["kind"], res.waypoints[0].tolist()
    ('optimal', 'observation', [2.0, 8.0])
    """
    positions = check_points("positions", positions)
    sensor = check_int("sensor", sensor, minimum=0)
    if sensor >= len(positions):
        fail("sensor", f"must be < the number of sensors ({len(positions)})", sensor)
    check_instance("dec", dec, CellDecomposition)
    step, model, geometry = _coverage_settings(side, coverage, boundary_step, model, geometry)
    w_d = check_positive("w_distance", w_distance, allow_zero=True)
    w_r = side if w_reward is None else check_positive("w_reward", w_reward, allow_zero=True)
    start = positions[sensor]
    c0 = int(dec.locate(start[None])[0])
    if c0 < 0:
        return _no_solution(f"sensor {sensor} at {start.tolist()} is outside C_free", start)
    p_r, gain = cell_rewards(
        dec,
        positions,
        radii,
        side,
        k,
        sensor,
        boundary_step=step,
        p_reward=p_reward,
        model=model,
        geometry=geometry,
    )
    base = track_coverage(
        positions, radii, side, k, coverage=CoverageSettings(step, model, geometry)
    )
    comp = nx.node_connected_component(dec.graph, c0)
    obs = [i for i in dec.observation_cells() if i in comp]
    score = p_r + base + gain  # P_R + P_S^k with the sensor in the cell
    if obs:
        goal = max(obs, key=lambda i: (score[i], -i))
    else:
        cand = sorted(comp)
        goal = max(cand, key=lambda i: (gain[i], -i))
        if gain[goal] <= 0:
            goal = c0
    g = dec.graph
    # arc reward (3.1) in both directions: R(l -> r) = P_R(r) + gain(r) - gain(l)
    r_max = 0.0
    for a, b in g.edges():
        r_max = max(r_max, p_r[b] + gain[b] - gain[a], p_r[a] + gain[a] - gain[b])

    def cost(u: int, v: int, d: dict) -> float:
        arc_r = p_r[v] + gain[v] - gain[u]
        return w_d * d["distance"] + w_r * (r_max - arc_r)

    cent = dec.centroids
    xs, ys = cent.T.tolist()

    def heuristic(u: int, v: int) -> float:
        return w_d * math.hypot(xs[u] - xs[v], ys[u] - ys[v])

    cells = nx.astar_path(g, c0, goal, heuristic=heuristic, weight=cost)
    total = float(sum(cost(u, v, g.edges[u, v]) for u, v in zip(cells, cells[1:], strict=False)))
    reward = float(sum(p_r[v] + gain[v] - gain[u] for u, v in zip(cells, cells[1:], strict=False)))
    target = cent[goal] if goal != c0 else start
    wps = waypoints_through(dec, cells, start, target)
    return ChannelResult(
        cells,
        wps,
        total,
        reward,
        _length(wps),
        goal,
        p_r,
        gain,
        float(r_max),
        status=Status.OPTIMAL,
        message=f"channel of {len(cells)} cells to cell {goal} ({g.nodes[goal]['kind']})",
        stats=_ASTAR,
    )


def _point(name: str, value: Any) -> np.ndarray:
    """A finite point of shape (2,)."""
    p = as_float_array(name, value)
    if p.shape != (2,):
        fail(name, "must be a point of shape (2,)", f"array of shape {p.shape}")
    return p


def plan_pursuit_path(
    dec: CellDecomposition,
    start: np.ndarray,
    goal: np.ndarray,
) -> ChannelResult:
    """Obstacle-free shortest channel from ``start`` to ``goal`` (sec. 3.3, 3.17).

    A* on the centroid distances (3.17) with the straight-line heuristic,
    from the cell of ``start`` to the cell of ``goal``; waypoints through the
    portals, shortcut inside :math:`\\mathcal C_{free}`.

    Returns
    -------
    ChannelResult
        ``NO_SOLUTION`` when a point is outside :math:`\\mathcal C_{free}` or
        the two cells are not connected.
    """
    check_instance("dec", dec, CellDecomposition)
    start = _point("start", start)
    goal = _point("goal", goal)
    pts = np.vstack([start, goal])
    c0, cf = (int(c) for c in dec.locate(pts))
    if c0 < 0:
        return _no_solution(f"start {start.tolist()} is outside C_free", start)
    if cf < 0:
        return _no_solution(f"goal {goal.tolist()} is outside C_free", start)
    xs, ys = dec.centroids.T.tolist()  # plain floats: the heuristic runs per node

    def heuristic(u: int, v: int) -> float:
        return math.hypot(xs[u] - xs[v], ys[u] - ys[v])

    try:
        cells = nx.astar_path(dec.graph, c0, cf, heuristic=heuristic, weight="distance")
    except nx.NetworkXNoPath:
        return _no_solution(f"cells {c0} and {cf} are not connected", start)
    cost = float(
        sum(dec.graph.edges[u, v]["distance"] for u, v in zip(cells, cells[1:], strict=False))
    )
    wps = waypoints_through(dec, cells, start, goal)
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


def waypoints_through(
    dec: CellDecomposition,
    cells: list[int],
    start: np.ndarray,
    goal: np.ndarray,
    *,
    shortcut: bool = True,
) -> np.ndarray:
    """Waypoints from ``start`` to ``goal`` through the portals of a channel.

    Portal midpoints (each on the shared edge of two consecutive convex
    cells), then, if ``shortcut``, greedy removal of waypoints whose
    neighbours see each other within :math:`\\mathcal C_{free}`.

    Returns
    -------
    ndarray, shape (m, 2)
    """
    pts = [np.asarray(start, float)]
    for u, v in zip(cells, cells[1:], strict=False):
        portal = dec.graph.edges[u, v]["portal"]
        pts.append(portal.mean(axis=0))
    pts.append(np.asarray(goal, float))
    wps = np.array(pts)
    if shortcut and len(wps) > 2:
        free = dec.free_space.buffer(1e-9 * max(1.0, dec.configuration_space.length))
        shapely.prepare(free)
        out = [wps[0]]
        i = 0
        while i < len(wps) - 1:
            j = len(wps) - 1
            while j > i + 1 and not free.covers(shapely.LineString([wps[i], wps[j]])):
                j -= 1
            out.append(wps[j])
            i = j
        wps = np.array(out)
    return wps


def _length(wps: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(wps, axis=0), axis=1))) if len(wps) > 1 else 0.0


@dataclass(frozen=True)
class PursuitPlan(SolverResult):
    """Interception point, time and obstacle-free path of one pursuer (on the
    :class:`~mpsensor.status.SolverResult` core).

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
        when the target leaves S first).  Keyword-only, like ``message`` and
        ``stats``.
    message : str
    stats : SolverStats
        ``solver`` ``"plan_interception"`` and ``iterations``.
    """

    time: float
    point: np.ndarray
    waypoints: np.ndarray
    cells: list[int]
    iterations: int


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
    max_iter: int = 30,
    tol: float = 1e-6,
) -> PursuitPlan:
    """Interception (3.16) combined with the obstacle-free channel (sec. 3.3).

    First the interception point :math:`\\delta` of the turn-then-straight
    pursuit ignoring obstacles (:func:`mpsensor.intercept.intercept`); if the
    straight path to it is free the plan is that.  Otherwise the channel path
    (:func:`plan_pursuit_path`) is longer, so the pursuer arrives later and
    the target has moved on: iterate ``t <- length(path to delta(t)) / v_max``,
    ``delta(t) = tau0 + t v``.  The path length is 1-Lipschitz in its end
    point and the target is slower than the pursuer, so the iteration
    contracts with rate at most ``|v| / v_max``; it stops when the time
    changes by less than ``tol`` (relative).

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
    max_iter : int
    tol : float

    Returns
    -------
    PursuitPlan

    Notes
    -----
    Nine parameters: the pursuer's pose and limits and the target's state
    are the data of (3.16), as in :func:`mpsensor.intercept.intercept`; the
    rest are keywords.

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
    sol = intercept(pose, v_max, omega_max, tau0, vel, workspace=workspace)
    start = pose[:2]
    if not sol.status.ok or not np.all(np.isfinite(sol.point)):
        status = Status.SOLVER_ERROR if sol.status.ok else sol.status  # ok but not finite
        return _plan(math.inf, tau0, start[None], [], 0, status, f"no interception: {sol.message}")
    t = float(sol.time)
    delta = np.asarray(sol.point, dtype=float)
    path = plan_pursuit_path(dec, start, delta)
    if path.status is not Status.OPTIMAL:
        return _plan(t, delta, start[None], [], 0, Status.NO_SOLUTION, path.message)
    if len(path.waypoints) == 2:  # line of sight: the (3.16) solution stands
        return _plan(t, delta, path.waypoints, path.cells, 0, sol.status, sol.message)
    status, message = Status.LIMIT_REACHED, f"path/time iteration did not settle in {max_iter}"
    it = 0
    for it in range(1, max_iter + 1):
        t_new = max(t, path.length / v_max)
        delta = tau0 + t_new * vel
        path = plan_pursuit_path(dec, start, delta)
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
