r"""The detection-mode channel (3.3): A* over the cells with non-negative
arc costs built from the rewards (3.1); see :mod:`mpsensor.channel`."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np

from mpsensor._validation import check_instance, check_int, check_points, check_positive, fail
from mpsensor.channel.records import _ASTAR, ChannelResult, _no_solution
from mpsensor.channel.reward import RewardFn, cell_rewards
from mpsensor.channel.waypoints import _length, waypoints_through
from mpsensor.coverage import CoverageProblem
from mpsensor.decomposition import CellDecomposition
from mpsensor.status import Status

__all__ = ["plan_detection"]


#: Scores (probabilities, ``P_R + P_S^k``) and gains closer than this are a
#: tie: e.g. every cell of a fully covered square scores 2 up to rounding,
#: and moving the sensors by 1e-12 relative changes the rounding (issue 25).
SCORE_TOL = 1e-9


def _first_best(cells: list[int], value: np.ndarray) -> int:
    """The lowest index of ``cells`` whose value is within ``SCORE_TOL`` of the best."""
    best = max(value[i] for i in cells)
    return min(i for i in cells if value[i] >= best - SCORE_TOL)


def _goal_cell(dec: CellDecomposition, c0: int, score: np.ndarray, gain: np.ndarray) -> int:
    """The goal of :func:`plan_detection` (ties, to ``SCORE_TOL``, to the lowest index)."""
    comp = nx.node_connected_component(dec.graph, c0)
    obs = [i for i in dec.observation_cells() if i in comp]
    if obs:
        return _first_best(obs, score)
    goal = _first_best(sorted(comp), gain)
    return c0 if gain[goal] <= SCORE_TOL else goal


def plan_detection(
    dec: CellDecomposition,
    problem: CoverageProblem,
    positions: np.ndarray,
    sensor: int,
    *,
    p_reward: RewardFn | None = None,
    w_distance: float = 1.0,
    w_reward: float | None = None,
) -> ChannelResult:
    """The detection-mode channel (3.3) of sensor ``sensor``.

    The goal is the reachable observation cell of highest :math:`P_R +
    P_S^k`; without one, the cell whose centroid most increases
    :math:`P_S^k` (the current cell when no move helps by more than
    ``SCORE_TOL``).  Values within ``SCORE_TOL = 1e-9`` of the best are a
    tie, won by the lowest cell index.

    Parameters
    ----------
    dec : CellDecomposition
        Cells of the sensor's configuration space (with the C-targets of the
        partially observed tracks).
    problem : CoverageProblem
        The network's coverage problem (square ``L``, radii, ``k``, settings).
    positions : array_like, shape (N, 2)
        The sensors' positions now, metres.
    sensor : int
        The sensor to deploy.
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
    >>> from mpsensor.scenario import CoverageSettings, Obstacle, Platform, Workspace
    >>> ws = Workspace(10.0, [Obstacle([[4, 4], [6, 4], [6, 6], [4, 6]])])
    >>> dec = decompose(ws, Platform.square(0.3), 1.5, [[[0.0, 3.0], [10.0, 3.0]]])
    >>> positions = [[2.0, 8.0], [8.0, 8.0], [5.0, 1.5]]
    >>> problem = CoverageProblem(10.0, 1.5, 2, CoverageSettings(boundary_step=0.5))
    >>> res = plan_detection(dec, problem, positions, 0)
    >>> str(res.status), dec.graph.nodes[res.goal_cell]["kind"], res.waypoints[0].tolist()
    ('optimal', 'observation', [2.0, 8.0])
    """
    positions = check_points("positions", positions)
    sensor = check_int("sensor", sensor, minimum=0)
    if sensor >= len(positions):
        fail("sensor", f"must be < the number of sensors ({len(positions)})", sensor)
    check_instance("dec", dec, CellDecomposition)
    check_instance("problem", problem, CoverageProblem)
    side = problem.side
    w_d = check_positive("w_distance", w_distance, allow_zero=True)
    w_r = side if w_reward is None else check_positive("w_reward", w_reward, allow_zero=True)
    start = positions[sensor]
    c0 = int(dec.locate(start[None])[0])
    if c0 < 0:
        return _no_solution(f"sensor {sensor} at {start.tolist()} is outside C_free", start)
    p_r, gain = cell_rewards(dec, problem, positions, sensor, p_reward=p_reward)
    base = problem.value(positions)
    goal = _goal_cell(dec, c0, p_r + base + gain, gain)
    g = dec.graph

    def arc_reward(u: int, v: int) -> float:  # (3.1): R(u -> v) = P_R(v) + gain(v) - gain(u)
        return p_r[v] + gain[v] - gain[u]

    r_max = 0.0
    for a, b in g.edges():
        r_max = max(r_max, arc_reward(a, b), arc_reward(b, a))

    def cost(u: int, v: int, d: dict) -> float:
        return w_d * d["distance"] + w_r * (r_max - arc_reward(u, v))

    cent = dec.centroids
    xs, ys = cent.T.tolist()

    def heuristic(u: int, v: int) -> float:
        return w_d * math.hypot(xs[u] - xs[v], ys[u] - ys[v])

    cells = nx.astar_path(g, c0, goal, heuristic=heuristic, weight=cost)
    total = float(sum(cost(u, v, g.edges[u, v]) for u, v in zip(cells, cells[1:], strict=False)))
    reward = float(sum(arc_reward(u, v) for u, v in zip(cells, cells[1:], strict=False)))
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
