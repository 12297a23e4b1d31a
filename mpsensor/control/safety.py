"""Collision-safe references: the reference a vehicle follows along a planned path.

:func:`collides` checks a :class:`~mpsensor.control.unicycle.Reference`
against the workspace (its square and obstacles) at every sample, with the
vehicle's footprint; :func:`collision_safe_reference` is the filleted
:func:`~mpsensor.control.unicycle.trajectory_from_waypoints` from the
vehicle's pose, or the polyline segment by segment when a fillet clips an
obstacle.  The obstacles' union and bounding boxes are computed once per
workspace; only the samples whose bounding box meets an obstacle's are cut
(the answer is the same as cutting all of them).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import reduce

import numpy as np
import shapely
from numpy.typing import ArrayLike

from mpsensor._validation import check_instance, check_points, fail
from mpsensor.control.unicycle import Reference, trajectory_from_waypoints
from mpsensor.scenario import Platform, Workspace

__all__ = ["collides", "collision_safe_reference"]


def collides(reference: Reference, workspace: Workspace, platform: Platform | None = None) -> bool:
    """Whether a reference leaves S or overlaps an obstacle at one of its samples.

    Parameters
    ----------
    reference : Reference
    workspace : Workspace
        The square S and its obstacles.
    platform : Platform, optional
        The vehicle's footprint, placed at every sample's pose; ``None``: a
        point robot (its reference point is checked).

    Returns
    -------
    bool
        True when a sample's footprint sticks out of S by more than
        ``1e-9 L`` or overlaps an obstacle by more than ``1e-12 L^2`` (a
        point robot: lies inside an obstacle).

    Examples
    --------
    >>> from mpsensor.scenario import Obstacle
    >>> ws = Workspace(10.0, [Obstacle([[4, 4], [6, 4], [6, 6], [4, 6]])])
    >>> ref = trajectory_from_waypoints([[1, 5], [9, 5]], 1.0, 1.0, dt=0.5)
    >>> collides(ref, ws), collides(ref, Workspace(10.0))
    (True, False)
    """
    check_instance("reference", reference, Reference)
    check_instance("workspace", workspace, Workspace)
    if platform is not None:
        check_instance("platform", platform, Platform, "Platform or None")
    side = workspace.side
    tol = 1e-9 * side
    if platform is None:
        pts = reference.states[:, :2]
        if np.any(pts < -tol) or np.any(pts > side + tol):
            return True
        if not workspace.obstacles:
            return False
        union, boxes = _obstacle_index(workspace)
        near = _in_boxes(pts, pts, boxes).any(axis=1)
        if not near.any():
            return False
        return bool(np.any(shapely.contains_xy(union, pts[near, 0], pts[near, 1])))
    return _footprint_collides(reference.states, workspace, platform)


def _footprint_collides(states: np.ndarray, workspace: Workspace, platform: Platform) -> bool:
    """:func:`collides` for a footprint at poses ``states`` (n, 3).

    Only the poses whose disk of the platform's circumradius (padded for
    round-off) comes near the border of S or meets an obstacle's box are
    placed; of those, only the footprint-obstacle pairs with overlapping boxes
    are cut: every other pose and pair is clear, so the answer is that of
    checking them all.
    """
    side = workspace.side
    tol = 1e-9 * side
    pts = states[:, :2]
    reach = platform.circumradius * (1.0 + 1e-9) + 1e-12 * side
    near = ((pts - reach < -tol) | (pts + reach > side + tol)).any(axis=1)
    boxes = None
    if workspace.obstacles:
        _, boxes = _obstacle_index(workspace)
        near |= _in_boxes(pts - reach, pts + reach, boxes).any(axis=1)
    if not near.any():
        return False
    verts = platform.placed(pts[near], states[near, 2])
    corners = list(verts.transpose(1, 0, 2))  # k arrays (m, 2): faster than a reduce over axis 1
    lo, hi = reduce(np.minimum, corners), reduce(np.maximum, corners)  # footprint boxes (m, 2)
    if lo.min() < -tol or hi.max() > side + tol:
        return True
    if boxes is None:
        return False
    # an overlap of positive area needs overlapping bounding boxes: only those pairs are cut
    rows, cols = np.nonzero(_in_boxes(lo, hi, boxes))
    if len(rows) == 0:
        return False
    obstacles = np.array([o.polygon for o in workspace.obstacles])
    polys = shapely.polygons(verts[rows])
    area = shapely.area(shapely.intersection(polys, obstacles[cols]))
    return bool(np.any(area > 1e-12 * side**2))


#: Workspace id -> (the workspace, union of its obstacles, their bounding boxes (k, 4)).
_OBSTACLE_INDEX: dict[int, tuple[Workspace, object, np.ndarray]] = {}


def _obstacle_index(workspace: Workspace) -> tuple[object, np.ndarray]:
    """The union of a workspace's obstacles and their boxes ``[xmin, ymin, xmax, ymax]``,
    computed once per workspace (the last few are kept)."""
    hit = _OBSTACLE_INDEX.get(id(workspace))
    if hit is None or hit[0] is not workspace:
        polygons = [o.polygon for o in workspace.obstacles]
        hit = (workspace, shapely.union_all(polygons), shapely.bounds(np.array(polygons)))
        if len(_OBSTACLE_INDEX) >= 8:
            _OBSTACLE_INDEX.pop(next(iter(_OBSTACLE_INDEX)))
        _OBSTACLE_INDEX[id(workspace)] = hit
    return hit[1], hit[2]


def _in_boxes(lo: np.ndarray, hi: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Whether the boxes ``[lo, hi]`` (rows (n, 2)) meet the boxes (k, 4), closed; shape (n, k)."""
    return (
        (lo[:, None, 0] <= boxes[None, :, 2])
        & (hi[:, None, 0] >= boxes[None, :, 0])
        & (lo[:, None, 1] <= boxes[None, :, 3])
        & (hi[:, None, 1] >= boxes[None, :, 1])
    )


def collision_safe_reference(
    pose: ArrayLike,
    waypoints: ArrayLike,
    v_max: float,
    omega_max: float,
    *,
    dt: float,
    workspace: Workspace,
    platform: Platform | None = None,
) -> Reference:
    """The reference a vehicle at ``pose`` follows along a planned path.

    The path starts at the vehicle: the first waypoint is replaced by the
    pose's position when they coincide (within ``1e-9 L``), else the position
    is put in front of it (a path planned from the nearest point of
    :math:`\\mathcal C_{free}`, :meth:`mpsensor.decomposition.CellDecomposition.free_start`,
    is reached first in a straight line).  The reference is
    :func:`trajectory_from_waypoints` from the pose's heading; if that
    :func:`collides` (a fillet clips an obstacle), it is rebuilt segment by
    segment instead (turn in place, then straight), which stays on the
    polyline.

    Parameters
    ----------
    pose : array_like, shape (3,)
        ``[x, y, theta]`` now, metres and radians.
    waypoints : array_like, shape (m, 2)
        The planned path, metres (m >= 1).
    v_max, omega_max : float
        Limits, m/s and rad/s (> 0).
    dt : float
        Largest sampling step, s.
    workspace : Workspace
    platform : Platform, optional
        The vehicle's true footprint (``None``: a point robot).

    Returns
    -------
    Reference
        Starting at time 0; a one-sample stationary reference when the path
        has no point besides the pose.

    Examples
    --------
    >>> ref = collision_safe_reference(
    ...     [1.0, 1.0, 0.0], [[1.0, 1.0], [5.0, 1.0]], 1.0, 2.0, dt=0.5, workspace=Workspace(10.0)
    ... )
    >>> ref.t_end, ref.states[-1].tolist()
    (4.0, [5.0, 1.0, 0.0])
    """
    p = np.asarray(pose, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        fail("pose", "must be 3 finite numbers", pose)
    wps = check_points("waypoints", waypoints)
    if len(wps) == 0:
        fail("waypoints", "must have at least one point", "an empty array")
    check_instance("workspace", workspace, Workspace)
    side = workspace.side
    if np.hypot(*(wps[0] - p[:2])) > 1e-9 * side:  # planned from outside C_free
        wps = np.vstack([p[:2], wps])
    else:
        wps = np.vstack([p[:2], wps[1:]])
    if len(wps) < 2:
        return Reference([0.0], [p], [[0.0, 0.0]])
    ref = trajectory_from_waypoints(wps, v_max, omega_max, dt=dt, start_heading=float(p[2]))
    if not collides(ref, workspace, platform):
        return ref
    return _segment_by_segment(p, wps, v_max, omega_max, dt)


def _segment_by_segment(
    pose: np.ndarray, wps: Sequence[np.ndarray], v_max: float, omega_max: float, dt: float
) -> Reference:
    """Turn in place, then straight, for every segment of the polyline."""
    times, states, controls = [0.0], [pose.copy()], []
    for a, b in zip(wps[:-1], wps[1:], strict=True):
        piece = trajectory_from_waypoints(
            np.vstack([a, b]), v_max, omega_max, dt=dt, start_heading=float(states[-1][2])
        )
        if len(piece.times) < 2:
            continue
        times += (times[-1] + piece.times[1:]).tolist()
        states += list(piece.states[1:])
        controls += list(piece.controls[:-1])
    controls.append(np.zeros(2))
    return Reference(np.array(times), np.array(states), np.array(controls))
