r"""Decision rules of the game: the :class:`Policy` protocol and the named policies.

=================  =====================================================
``"reward"``       :class:`RewardPolicy` (default): the text of sec. 3,
                   the goal cell maximising :math:`P_R + P_S^k` and the
                   channel maximising the reward (3.1)
``"faithful"``     :class:`FaithfulPolicy`: the rules the paper's Table
                   5.1 shows its simulation followed (Scenario 2's file
                   selects it)
``"static"``       :class:`StaticPolicy`: pursuits only (no detection
                   deployments, no coverage updates)
=================  =====================================================

:func:`policy_from_name` builds one from its name (``[game] policy``,
``mpsensor run --policy``).  The engine calls a policy at the time of the
detection that triggers a decision; the policy acts on the
:class:`~mpsensor.sim.state.GameState` through its public methods
(``deploy``, ``pursue``, ...) and its planner (``game.planner``:
``plan_detection``, ``plan_path``, ``plan_interception``, ...).
:func:`rearrange_for_area` is the rearrangement of the whole network after
the last capture (sec. 5.2, Fig. 5.7).

Coverage updates (Alg. 1 l. 29-34), every ``coverage_update_interval``,
are the same for the faithful and the reward policy: the idle (not
deployed, not moving) mobile detection-mode sensor whose best move gains the
most of ``coverage_objective`` moves there: ``"track"``, the best cell of
:func:`mpsensor.channel.plan_detection` without tracks (its :math:`P_S^k`
gain); ``"area"``, the map-cell centre that adds the most covered area
(:func:`area_gains`).  Nothing moves when no gain is positive.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np
import shapely

from mpsensor._validation import check_choice
from mpsensor.channel import ChannelResult, PursuitPlan
from mpsensor.decomposition import map_cell_centre
from mpsensor.footprint import DiskFootprint, Footprint
from mpsensor.scenario import CoverageObjective, DetectionModel, PolicyName
from mpsensor.sim.records import PathKind, SensorMode
from mpsensor.sim.redetect import defer, redetect
from mpsensor.sim.state import GameState

__all__ = [
    "POLICIES",
    "FaithfulPolicy",
    "Policy",
    "RewardPolicy",
    "StaticPolicy",
    "area_gains",
    "deployment_goal",
    "policy_from_name",
    "rearrange_for_area",
]


@runtime_checkable
class Policy(Protocol):
    """Decision rules of a game; the simulator calls them, they act on the
    :class:`GameState` (``deploy``, ``pursue`` and the planning helpers).

    Decisions are about *tracks*: ``track`` is the id of a live track of
    the network's tracker (:attr:`GameState.live_tracks`); a policy never
    sees which target made a track's detections.

    Methods
    -------
    on_partially_observed(game, track)
        A new detection at a new time made ``track`` partially observed
        (``k_partial <= l < k``, ``l >= 2``); its estimate is up to date.
    on_fully_observed(game, track) -> bool
        ``track`` is fully observed and has no pursuer (called at its k-th
        detection time and again at every re-plan tick until it gets one).
        Return True if a pursuer was assigned.
    on_coverage_update(game)
        A coverage update tick (only when ``coverage_update_interval`` is set).
    on_replan(game)
        Optional: called at every step end after the pursuers' re-plans
        (the faithful and the reward policy's re-detection sweeps,
        :mod:`mpsensor.sim.redetect`).
    """

    def on_partially_observed(self, game: GameState, track: int) -> None: ...

    def on_fully_observed(self, game: GameState, track: int) -> bool: ...

    def on_coverage_update(self, game: GameState) -> None: ...


def _seen_by(game: GameState, sensor: int, track: int) -> bool:
    """Whether a sensor is no candidate to observe a track because it has
    detected it: with the entry model it would detect its target again only
    after the target left and re-entered its disk; with the scan model it sees
    it again at its next scan, so it stays a candidate.  With
    ``config.sensor_reuse`` (App. C's repeated deployment) every sensor stays
    a candidate."""
    if game.config.detection_model is DetectionModel.SCAN or game.config.sensor_reuse:
        return False
    return game.has_detected(sensor, track)


def _assign_pursuer(game: GameState, track: int, candidates: Sequence[int]) -> bool:
    """Plan an interception for every candidate; the least capture time wins
    (ties: the lower index)."""
    est = game.estimate(track)
    if est is None:
        return False
    best: tuple[float, int, PursuitPlan] | None = None
    for i in candidates:
        s = game.scenario.sensors[i]
        if not s.v_max > est.speed:
            continue
        plan = game.planner.plan_interception(i, track)
        if plan is None or not plan.status.ok or not math.isfinite(plan.time):
            continue
        if best is None or plan.time < best[0]:
            best = (plan.time, i, plan)
    if best is None:
        return False
    return game.pursue(best[1], track, best[2])


# --------------------------------------------------------------------------
# coverage: P_S^k gains of the channel planner, or the covered area on a grid

#: Points per side of the grid on which :func:`area_gains` measures covered area.
AREA_GRID = 50


def _area_points(game: GameState) -> np.ndarray:
    """Grid points of S outside the obstacles, shape (P, 2) (cell centres)."""
    side = game.side
    g = (np.arange(AREA_GRID) + 0.5) / AREA_GRID * side
    pts = np.array(np.meshgrid(g, g)).reshape(2, -1).T
    ws = game.scenario.workspace
    if ws.obstacles:
        inside = shapely.contains_xy(shapely.union_all(ws.obstacle_polygons), pts[:, 0], pts[:, 1])
        pts = pts[~inside]
    return pts


def _free_points(game: GameState, sensor: int, points: np.ndarray) -> np.ndarray:
    """The points at which the sensor's reference point lies in its C_free."""
    dec = game.planner.decomposition(sensor, ())
    return points[dec.locate(points) >= 0]


def _covers(centres: np.ndarray, points: np.ndarray, footprint: Footprint) -> np.ndarray:
    """Boolean (C, P): whether the footprint at each centre covers each point.

    The paper's disk (exactly :class:`~mpsensor.footprint.DiskFootprint`) takes
    the fast path: scipy's k-d tree finds the points within its radius of each
    centre.  It is kept rather than :meth:`Footprint.contains` because the
    tree compares squared distances with ``r^2`` (as :func:`_covered` does),
    which differs from the footprint's ``hypot <= r`` in the last bit for
    points on the circle, and the games must stay as they were.  Any other
    footprint: :meth:`Footprint.contains` of every pair.
    """
    out = np.zeros((len(centres), len(points)), dtype=bool)
    if not len(centres) or not len(points):
        return out
    if type(footprint) is not DiskFootprint:
        return footprint.contains(centres[:, None, :], points[None, :, :])
    from scipy.spatial import cKDTree  # here: scipy.spatial costs start-up time

    near = cKDTree(points).query_ball_point(centres, footprint.radius)
    rows = np.repeat(np.arange(len(centres)), [len(n) for n in near])
    out[rows, np.concatenate(near).astype(int)] = True
    return out


def _covered(footprint: Footprint, centre: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Boolean (P,): whether the footprint at ``centre`` covers each point.

    For the paper's disk the squared distance against ``r^2`` (the test the
    area gains were computed with: it can differ from ``hypot <= r`` in the
    last bit on the circle); any other footprint: :meth:`Footprint.contains`.
    """
    if type(footprint) is DiskFootprint:
        return np.sum((points - centre) ** 2, axis=1) <= footprint.radius**2
    return footprint.contains(centre, points)


def area_gains(
    game: GameState, sensor: int, positions: np.ndarray, candidates: np.ndarray
) -> np.ndarray:
    """Covered area gained by moving ``sensor`` from ``positions[sensor]`` to each candidate.

    The area of S outside the obstacles covered by the union of the footprints,
    measured on a grid of ``AREA_GRID`` x ``AREA_GRID`` (50 x 50) points (each
    worth ``(L / AREA_GRID)^2``), m^2.

    Parameters
    ----------
    game : GameState
    sensor : int
    positions : ndarray, shape (N, 2)
        The network, m.
    candidates : ndarray, shape (C, 2)
        New positions of ``sensor``, m.

    Returns
    -------
    ndarray, shape (C,)
    """
    pts = _area_points(game)
    fps = game.planner.footprints
    cand = np.asarray(candidates, dtype=float).reshape(-1, 2)
    return _gains(pts, _covers(cand, pts, fps[sensor]), sensor, positions, fps, game.side)


def _gains(
    pts: np.ndarray,
    covers: np.ndarray,
    sensor: int,
    positions: np.ndarray,
    footprints: Sequence[Footprint],
    side: float,
) -> np.ndarray:
    """:func:`area_gains` from the candidates' coverage matrix (C, P)."""
    covered = np.zeros(len(pts), dtype=bool)
    for i in range(len(positions)):
        if i != sensor:
            covered |= _covered(footprints[i], positions[i], pts)
    free = ~covered
    now = np.count_nonzero(free & _covered(footprints[sensor], positions[sensor], pts))
    new = covers @ free.astype(np.int64)
    return (new - now) * (side / AREA_GRID) ** 2


def _best(gains: np.ndarray, candidates: np.ndarray, here: np.ndarray) -> int:
    """The candidate with the largest gain; among equal gains (the grid counts
    whole points, so ties are exact) the nearest to ``here``."""
    top = gains >= gains.max() - 1e-12
    dist = np.where(top, np.hypot(*(candidates - here).T), np.inf)
    return int(np.argmin(dist))


def _map_centres(game: GameState) -> np.ndarray:
    """Centres of every map cell, shape (n^2, 2)."""
    h = game.config.resolved_map_cell(game.side)
    n = max(1, math.ceil(game.side / h - 1e-9))
    g = map_cell_centre(np.column_stack([(np.arange(n) + 0.5) * h, np.zeros(n)]), h, game.side)
    xs = g[:, 0]
    return np.array(np.meshgrid(xs, xs)).reshape(2, -1).T


def _coverage_update(game: GameState) -> None:
    """Alg. 1 l. 29-34: the idle sensor with the best coverage gain moves (module docstring)."""
    objective = game.config.coverage_objective
    best: tuple[float, int, ChannelResult] | None = None
    positions = game.positions()
    for i in game.sensor_indices(mode=SensorMode.DETECTION, mobile=True):
        if game.deployed_for[i] is not None or game.is_moving(i):
            continue
        if objective is CoverageObjective.AREA:
            cand = _free_points(game, i, _map_centres(game))
            if not len(cand):
                continue
            gains = area_gains(game, i, positions, cand)
            a = _best(gains, cand, positions[i])
            gain = float(gains[a])
            ch = game.planner.plan_path(i, cand[a]) if gain > 1e-12 else None
        else:
            ch = game.planner.plan_detection(i, ())
            if ch is None or not ch.status.ok or len(ch.cells) < 2:
                continue
            gain = float(ch.gain[ch.goal_cell]) if ch.gain is not None else math.nan
        if ch is None or not gain > 1e-12:
            continue
        if best is None or (-gain, i) < (-best[0], best[1]):
            best = (gain, i, ch)
    if best is not None:
        unit = "m^2" if objective is CoverageObjective.AREA else "P_S^k"
        game.deploy(
            best[1],
            None,
            best[2],
            kind=PathKind.UPDATE,
            detail=f"{objective} gain {best[0]:.6g} {unit}",
        )


def rearrange_for_area(game: GameState, *, sweeps: int = 3) -> list[int]:
    """Send every idle mobile sensor to an arrangement that maximises the covered area.

    Sec. 5.2 / Fig. 5.7: "the network is rearranged to maximize area
    coverage at the next recalculation interval".  Coordinate ascent from
    the present positions: ``sweeps`` times, each mobile detection-mode
    sensor in turn moves (on paper) to the map-cell centre in its
    :math:`\\mathcal C_{free}` that adds the most covered area
    (:func:`area_gains`) given the others; then each sensor whose position
    changed is deployed there along its obstacle-free path (event
    ``"update"``).  Among equally good cells a sensor takes the nearest, so
    the network moves no more than it must.

    Returns
    -------
    list of int
        The sensors sent.
    """
    movers = [
        i
        for i in game.sensor_indices(mode=SensorMode.DETECTION, mobile=True)
        if not game.is_moving(i)
    ]
    positions = game.positions()
    start = positions.copy()
    fps = game.planner.footprints
    pts = _area_points(game)
    cands = {i: _free_points(game, i, _map_centres(game)) for i in movers}
    covers = {i: _covers(cands[i], pts, fps[i]) for i in movers}
    for _ in range(sweeps):
        moved = False
        for i in movers:
            if not len(cands[i]):
                continue
            gains = _gains(pts, covers[i], i, positions, fps, game.side)
            a = _best(gains, cands[i], positions[i])
            if gains[a] > 1e-12:
                positions[i] = cands[i][a]
                moved = True
        if not moved:
            break
    sent = []
    for i in movers:
        if np.allclose(positions[i], start[i]):
            continue
        ch = game.planner.plan_path(i, positions[i])
        if ch is not None and game.deploy(
            i, None, ch, kind=PathKind.UPDATE, detail="final rearrangement: area coverage"
        ):
            sent.append(i)
    return sent


# --------------------------------------------------------------------------
# the policies


def deployment_goal(game: GameState, track: int, sensor: int) -> np.ndarray | None:
    """Where the faithful policy sends ``sensor`` to observe a live track.

    The centre of the map cell (:func:`mpsensor.decomposition.map_cell_centre`,
    cells of ``config.map_cell``) holding the midpoint of the track's
    estimated chord in S; if that point is not in the sensor's
    :math:`\\mathcal C_{free}`, the nearest point of it within half a map
    cell's diagonal.  ``None`` without an estimate or a free point.
    """
    est = game.estimate(track)
    chord = None if est is None else est.chord(game.side)
    if chord is None:
        return None
    h = game.config.resolved_map_cell(game.side)
    goal = map_cell_centre(chord.mean(axis=0), h, game.side)
    dec = game.planner.decomposition(sensor, ())
    return dec.free_start(goal, reach=h / math.sqrt(2.0))


class FaithfulPolicy:
    """The rules the paper's simulation followed, as its Table 5.1 shows them.

    Read off Table 5.1 (Scenario 2) and Algorithm 1 (see
    ``problems/scenario2.md``):

    - **Partially observed track** (Alg. 1 l. 15-21), the round of the track
      that triggered it (not of every partially observed track): the goal
      is the centre of the map cell holding the midpoint of the estimated
      chord in S (:func:`deployment_goal`; Table 5.1's goals (1.75, 8.25) and
      (2.75, 5.25) are exactly that for 0.5 m cells); the candidates are
      the mobile detection-mode sensors that have not detected the track
      (with the entry model; a sensor inside its C-target is not excluded),
      except those still on their way to another deployment; each plans its
      obstacle-free shortest path (:meth:`~mpsensor.sim.planner.Planner.plan_path`)
      and the one that gets there first
      (:meth:`~mpsensor.sim.planner.Planner.travel_time`: initial turn, fillets,
      straight pieces at ``v_max``; ties: the lower index) is deployed.
    - **Fully observed track** (Alg. 1 l. 22-26): every mobile sensor not in
      pursuit that is faster than the estimated target plans an interception
      (:func:`mpsensor.channel.plan_interception`); the least capture time
      wins ("the reward (distance)" of sec. 5.2).
    - **Coverage update** (Alg. 1 l. 29-34): see the module docstring.
    - **Re-detection** (``config.redetect``, not in the paper): a partially
      observed track whose round failed gets a sweep
      (:mod:`mpsensor.sim.redetect`).
    """

    name = "faithful"

    def on_partially_observed(self, game: GameState, track: int) -> None:
        best: tuple[float, int, ChannelResult] | None = None
        for i in game.sensor_indices(mode=SensorMode.DETECTION, mobile=True):
            if _seen_by(game, i, track):
                continue
            if game.deployed_for[i] is not None and game.is_moving(i):
                continue
            goal = deployment_goal(game, track, i)
            if goal is None:
                continue
            path = game.planner.plan_path(i, goal)
            if path is None or len(path.waypoints) < 2:
                continue
            t = game.planner.travel_time(i, path.waypoints)
            if not math.isfinite(t):
                continue
            if best is None or (t, i) < best[:2]:
                best = (t, i, path)
        if best is not None:
            t, i, path = best
            goal = path.waypoints[-1]
            if defer(game, track, i, goal, t):
                return
            detail = f"goal ({goal[0]:.4g}, {goal[1]:.4g}) in {t:.4g} s ({len(path.cells)} cells)"
            game.deploy(i, track, path, kind=PathKind.DEPLOY, detail=detail)

    def on_fully_observed(self, game: GameState, track: int) -> bool:
        return _assign_pursuer(
            game, track, game.sensor_indices(mode=SensorMode.DETECTION, mobile=True)
        )

    def on_coverage_update(self, game: GameState) -> None:
        _coverage_update(game)

    def on_replan(self, game: GameState) -> None:
        """Every step end: the re-detection sweeps (``config.redetect``,
        :func:`mpsensor.sim.redetect.redetect`; nothing otherwise)."""
        redetect(game)


class RewardPolicy:
    """The text of sec. 3 (Algorithm 1 with the reward (3.1)); the default.

    - Partially observed track: every detection-mode mobile sensor that has
      not detected the track (with the entry model) and is not already
      deployed plans its detection channel (:func:`mpsensor.channel.plan_detection`, with the
      C-targets of every partially observed track, each grown around the
      part of its estimated chord still ahead of the target): the goal is
      the observation cell maximising :math:`P_R + P_S^k` (sec. 3, with
      :math:`P_R` uniform over each C-target, so a cell in two C-targets
      beats a cell in one), the channel the one maximising the reward (3.1)
      by A* on non-negative costs; the greatest ``reward`` is deployed
      (ties: lower cost, then lower index).  Channels that do not move the
      sensor, and failed plans, are not candidates.
    - Fully observed track: as :class:`FaithfulPolicy`.
    - Coverage update: see the module docstring.
    - Re-detection: as :class:`FaithfulPolicy`.
    """

    name = "reward"

    def on_partially_observed(self, game: GameState, track: int) -> None:
        tracks = game.partial_tracks()
        best: tuple[float, float, int, ChannelResult] | None = None
        for i in game.sensor_indices(mode=SensorMode.DETECTION, mobile=True):
            if _seen_by(game, i, track) or game.deployed_for[i] is not None:
                continue
            ch = game.planner.plan_detection(i, tracks)
            if ch is None or not ch.status.ok or len(ch.cells) < 2:
                continue
            if not math.isfinite(ch.reward):
                continue
            key = (-ch.reward, ch.cost, i)
            if best is None or key < best[:3]:
                best = (*key, ch)
        if best is not None:
            game.deploy(best[2], track, best[3], kind=PathKind.DEPLOY)

    def on_fully_observed(self, game: GameState, track: int) -> bool:
        return _assign_pursuer(
            game, track, game.sensor_indices(mode=SensorMode.DETECTION, mobile=True)
        )

    def on_coverage_update(self, game: GameState) -> None:
        _coverage_update(game)

    def on_replan(self, game: GameState) -> None:
        """Every step end: the re-detection sweeps (``config.redetect``,
        :func:`mpsensor.sim.redetect.redetect`; nothing otherwise)."""
        redetect(game)


class StaticPolicy:
    """Pursuits only: sensors with ``v_max = 0`` never move; only mobile
    sensors pursue (least interception time); no detection deployments and
    no coverage updates."""

    name = "static"

    def on_partially_observed(self, game: GameState, track: int) -> None:
        return None

    def on_fully_observed(self, game: GameState, track: int) -> bool:
        return _assign_pursuer(
            game, track, game.sensor_indices(mode=SensorMode.DETECTION, mobile=True)
        )

    def on_coverage_update(self, game: GameState) -> None:
        return None


#: Policy name -> class.
POLICIES: dict[PolicyName, type] = {
    PolicyName.FAITHFUL: FaithfulPolicy,
    PolicyName.REWARD: RewardPolicy,
    PolicyName.STATIC: StaticPolicy,
}


def policy_from_name(name: PolicyName | str) -> Policy:
    """A new policy of the given name (:class:`~mpsensor.scenario.PolicyName`).

    Examples
    --------
    >>> policy_from_name("reward").name
    'reward'
    """
    return POLICIES[check_choice("name", name, PolicyName)]()
