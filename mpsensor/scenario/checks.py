"""Cross-object checks of a scenario (layer 1).

The records of :mod:`mpsensor.scenario.records` validate themselves; the
checks that involve several objects (a sensor inside an obstacle, a target
entry point on the boundary, ...) live here.  They tolerate ``None`` in
place of parts that failed to validate, so that :mod:`mpsensor.io` can
report per-object and cross-object problems in one error.

Tolerances (relative to the workspace side ``L``): lengths ``1e-9 * L``,
areas ``1e-12 * L**2``; polygon checks use ``1e-12 * max(1, bbox size)**2``.

Limits (bounded time and memory): the ``MAX_*`` and ``MIN_*`` constants
below, each checked before anything is built from the value it limits; a
platform's circumradius is at most ``sqrt(2) L`` (a vehicle that fits in S).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any, TypeVar

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import Polygon

from mpsensor import geometry
from mpsensor._validation import Checker, Vertices, is_sequence
from mpsensor.errors import MISSING, Problem
from mpsensor.scenario.protocols import ObstacleLike, SensorLike, TargetLike
from mpsensor.scenario.settings import LIMIT, CoverageSettings, resolve_boundary_step

__all__ = [
    "LENGTH_RTOL",
    "MAX_BOUNDARY_STEPS",
    "MAX_MAGNITUDE",
    "MAX_OBSTACLES",
    "MAX_OVERLAP_PROBLEMS",
    "MAX_POLYGON_VERTICES",
    "MAX_RADIUS_OVER_SIDE",
    "MAX_SENSORS",
    "MAX_TARGETS",
    "MAX_TOTAL_VERTICES",
    "MIN_MAGNITUDE",
    "check_counts",
    "count_at_most",
    "magnitude",
    "obstacle_counts",
    "polygon_vertices",
    "coerce_items",
    "convex_vertices",
    "scenario_problems",
    "vertex_array",
    "with_default_names",
    "workspace_problems",
]

#: Lengths below ``LENGTH_RTOL * side`` are zero (relative to the workspace side).
LENGTH_RTOL = 1e-9
AREA_RTOL = 1e-12  # areas, relative to the squared workspace side
_HEADING_TOL = 1e-12  # cos of the angle to the wall for "strictly inward"

#: Largest magnitude of any number of a scenario (coordinate, length, speed,
#: turn rate, heading, time): products of three stay finite in float64.
MAX_MAGNITUDE = 1e100
#: Smallest positive length, speed or turn rate.
MIN_MAGNITUDE = 1e-100
#: Most vertices of one polygon (obstacle or platform); its checks cost O(n^2).
MAX_POLYGON_VERTICES = 1_000
#: Most obstacles of a workspace (the planning benchmark decomposes 1,400).
MAX_OBSTACLES = 2_000
#: Most vertices of all the obstacles of a workspace together.
MAX_TOTAL_VERTICES = 10_000
#: Most sensors of a scenario.
MAX_SENSORS = 1_000
#: Most targets of a scenario.
MAX_TARGETS = 1_000
#: Most boundary steps per side, ``side / boundary_step`` (the limit of
#: :data:`mpsensor.coverage.MAX_STEPS_PER_SIDE`, which layer 1 cannot import).
MAX_BOUNDARY_STEPS = 2_500_000
#: Largest detection radius relative to the side.
MAX_RADIUS_OVER_SIDE = 100.0

_LIMIT_TEXT = f"{MAX_MAGNITUDE:g}"


def magnitude(chk: Checker, path: str, x: float | None, *, positive: bool = False) -> float | None:
    """``x`` if ``|x| <= MAX_MAGNITUDE`` (and, ``positive``, ``x >= MIN_MAGNITUDE``);
    else None, the problem recorded.  ``None`` (already reported) passes through."""
    if x is None:
        return None
    if abs(x) > MAX_MAGNITUDE:
        chk.add(path, x, f"must have a magnitude <= {_LIMIT_TEXT} (limit of mpsensor)")
        return None
    if positive and 0 < x < MIN_MAGNITUDE:
        chk.add(path, x, f"must be 0 or >= {MIN_MAGNITUDE:g} (limit of mpsensor)")
        return None
    return x


def count_at_most(chk: Checker, path: str, value: Any, limit: int, what: str) -> bool:
    """Whether a sequence has at most ``limit`` items (the problem recorded if not).

    Not a sequence: True (the caller reports the type)."""
    if is_sequence(value) and len(value) > limit:
        chk.add(path, len(value), f"must have at most {limit:,} {what} (limit of mpsensor)")
        return False
    return True


def polygon_vertices(chk: Checker, path: str, value: Any) -> Vertices | None:
    """Checked vertices of a polygon: at most :data:`MAX_POLYGON_VERTICES`
    finite ``[x, y]`` pairs of magnitude <= :data:`MAX_MAGNITUDE`, convex
    (:func:`convex_vertices`); stored counter-clockwise.  None on a problem."""
    if not count_at_most(chk, path, value, MAX_POLYGON_VERTICES, "vertices"):
        return None
    verts = chk.vertices(path, value)
    if verts is None:
        return None
    if any(abs(c) > MAX_MAGNITUDE for p in verts for c in p):
        rule = f"must have coordinates of magnitude <= {_LIMIT_TEXT} (limit of mpsensor)"
        chk.add(path, verts, rule)
        return None
    return convex_vertices(chk, path, verts)


def _bound(x: float) -> str:
    return f"{x:g}"


def _polygon_tol(arr: NDArray[np.float64]) -> float:
    size = float(np.max(np.ptp(arr, axis=0))) if len(arr) else 0.0
    return AREA_RTOL * max(1.0, size) ** 2


def convex_vertices(chk: Checker, path: str, verts: Vertices) -> Vertices | None:
    """Check a convex polygon; return its vertices CCW, or None (problem recorded)."""
    arr = np.array(verts, dtype=float).reshape(-1, 2)
    rules = geometry.convex_polygon_problems(arr, tol=_polygon_tol(arr))
    for rule in rules:
        chk.add(path, verts, rule)
    if rules:
        return None
    return tuple((float(x), float(y)) for x, y in geometry.orient_ccw(arr))


def vertex_array(verts: Vertices) -> NDArray[np.float64]:
    """Vertices as a new float array of shape ``(n, 2)``."""
    return np.array(verts, dtype=float).reshape(-1, 2)


def workspace_problems(
    side: float | None, obstacles: Sequence[ObstacleLike | None]
) -> list[Problem]:
    """Problems of obstacles relative to the workspace and to each other.

    Each obstacle must lie in :math:`S = [0, L]^2` (vertices within
    ``1e-9 * L`` of it) and no two may overlap (intersection area
    ``> 1e-12 * L**2``; touching is fine).

    Parameters
    ----------
    side : float or None
        Validated workspace side ``L`` (metres); ``None`` (it failed to
        validate) skips every check.
    obstacles : sequence of Obstacle or None
        Validated obstacles; ``None`` entries (failed to validate) are
        skipped but keep their index in the paths.

    Returns
    -------
    list of Problem
        Paths relative to the workspace, e.g. ``"obstacles[1].vertices"``.
    """
    if side is None:
        return []
    problems: list[Problem] = []
    tol = LENGTH_RTOL * side
    valid = [(i, o) for i, o in enumerate(obstacles) if o is not None]
    for i, o in valid:
        a = o.array
        if np.any(a < -tol) or np.any(a > side + tol):
            rule = f"must lie inside the workspace [0, {_bound(side)}]^2"
            problems.append(Problem(f"obstacles[{i}].vertices", o.vertices, rule))
    if len(valid) > 1:
        # candidate pairs from an R-tree (not all n^2 pairs), in index order
        polys = np.array([o.polygon for _, o in valid], dtype=object)
        first, second = shapely.STRtree(polys).query(polys, predicate="intersects")
        pairs = sorted((int(a), int(b)) for a, b in zip(first, second, strict=True) if a < b)
        problems += _overlaps(valid, polys, pairs, AREA_RTOL * side**2)
    return problems


#: Overlapping obstacle pairs listed one by one; beyond them one line counts the rest
#: (a file of 1,500 copies of one obstacle implies a million pairs: issue 25's fuzzing).
MAX_OVERLAP_PROBLEMS = 20


def _overlaps(valid: list, polys: np.ndarray, pairs: list, min_area: float) -> list[Problem]:
    """The first :data:`MAX_OVERLAP_PROBLEMS` overlapping pairs (in index order),
    then one problem counting the pairs not examined or not listed."""
    out: list[Problem] = []
    for start in range(0, len(pairs), 4 * MAX_OVERLAP_PROBLEMS):
        chunk = pairs[start : start + 4 * MAX_OVERLAP_PROBLEMS]
        ia, ib = np.array(chunk).T
        areas = shapely.area(shapely.intersection(polys[ia], polys[ib]))
        for k, ((a, b), area) in enumerate(zip(chunk, areas, strict=True)):
            if area <= min_area:
                continue
            if len(out) == MAX_OVERLAP_PROBLEMS:
                rest = f"{len(pairs) - start - k} more pairs that meet (touching ones included)"
                rule = f"must not overlap one another ({MAX_OVERLAP_PROBLEMS} pairs listed)"
                out.append(Problem("obstacles", rest, rule))
                return out
            (i, _), (j, oj) = valid[a], valid[b]
            rule = f"must not overlap obstacles[{i}] (intersection area {area:.3g})"
            out.append(Problem(f"obstacles[{j}].vertices", oj.vertices, rule))
    return out


def obstacle_counts(chk: Checker, path: str, items: Any) -> bool:
    """Whether a sequence of obstacles (records or vertex lists) is within
    :data:`MAX_OBSTACLES` and :data:`MAX_TOTAL_VERTICES` (problems recorded)."""
    if not is_sequence(items):
        return True
    if not count_at_most(chk, path, items, MAX_OBSTACLES, "obstacles"):
        return False
    total = 0
    for item in items:
        verts = getattr(item, "vertices", item)
        if hasattr(verts, "get"):  # a TOML table
            verts = verts.get("vertices", ())
        n = len(verts) if is_sequence(verts) else 0
        if n > MAX_POLYGON_VERTICES:
            return True  # that obstacle's own check reports it, and builds nothing
        total += n
    if total > MAX_TOTAL_VERTICES:
        rule = f"must have at most {MAX_TOTAL_VERTICES:,} vertices in all (limit of mpsensor)"
        chk.add(path, total, rule)
        return False
    return True


_T = TypeVar("_T")


def coerce_items(chk: Checker, path: str, value: Any, cls: type[_T]) -> list[_T | None] | None:
    """The items of a sequence of ``cls`` (``None`` for each wrong item, recorded)."""
    if not is_sequence(value):
        chk.add(path, value, f"must be a sequence of {cls.__name__}")
        return None
    out: list[_T | None] = []
    for i, item in enumerate(value):
        if isinstance(item, cls):
            out.append(item)
        else:
            chk.add(f"{path}[{i}]", item, f"must be a {cls.__name__}")
            out.append(None)
    return out


def with_default_names(items: list[_T | None] | None, stem: str) -> list[_T | None] | None:
    """Fill in ``f"{stem}{i + 1}"`` for empty names (``None`` entries kept)."""
    if items is None:
        return None
    return [
        dataclasses.replace(x, name=f"{stem}{i + 1}") if x is not None and not x.name else x
        for i, x in enumerate(items)
    ]


def check_counts(chk: Checker, k: Any, k_partial: Any) -> tuple[int | None, int | None]:
    """Validate ``k`` (``MISSING``: already reported) and ``k_partial`` (None: default)."""
    kk = None if k is MISSING else chk.integer("k", k, ge=1)
    if k_partial is None:
        return kk, (None if kk is None else min(2, kk))
    kp = chk.integer("k_partial", k_partial, ge=1)
    if kp is not None and kk is not None and kp > kk:
        chk.add("k_partial", kp, f"must be <= k ({kk})")
        kp = None
    return kk, kp


def _unique_names(path: str, items: Sequence[SensorLike | TargetLike | None]) -> list[Problem]:
    problems: list[Problem] = []
    first: dict[str, int] = {}
    for i, x in enumerate(items):
        if x is None:
            continue
        if x.name in first:
            rule = f"must be unique (also the name of {path}[{first[x.name]}])"
            problems.append(Problem(f"{path}[{i}].name", x.name, rule))
        else:
            first[x.name] = i
    return problems


def _sensor_problems(
    side: float, obstacles: Sequence[ObstacleLike | None], sensors: Sequence[SensorLike | None]
) -> list[Problem]:
    problems: list[Problem] = []
    valid = [(i, s) for i, s in enumerate(sensors) if s is not None]
    if not valid:
        return problems
    tol = LENGTH_RTOL * side
    pos = np.array([s.position for _, s in valid], dtype=float)
    inside = np.all((pos >= -tol) & (pos <= side + tol), axis=1)
    obs = [(j, o) for j, o in enumerate(obstacles) if o is not None]
    polys = np.array([o.polygon for _, o in obs], dtype=object)
    dist = shapely.distance(shapely.points(pos)[:, None], polys[None, :]) if obs else None
    for a, (i, s) in enumerate(valid):
        path = f"sensors[{i}]"
        if not s.radius <= MAX_RADIUS_OVER_SIDE * side:
            rule = (
                f"must be <= {MAX_RADIUS_OVER_SIDE:g} * side ({MAX_RADIUS_OVER_SIDE * side:g}; "
                "a disk of radius sqrt(2) side centred in S covers S)"
            )
            problems.append(Problem(f"{path}.radius", s.radius, rule))
        if s.platform is not None and not s.platform.circumradius <= math.sqrt(2) * side:
            rule = (
                f"must fit in the workspace (circumradius {s.platform.circumradius:.6g} "
                f"> sqrt(2) * side = {math.sqrt(2) * side:.6g})"
            )
            problems.append(Problem(f"{path}.platform", s.platform, rule))
            continue  # the overlap test below would work on a meaningless polygon
        if not inside[a]:
            rule = f"must lie in the workspace [0, {_bound(side)}]^2"
            problems.append(Problem(f"{path}.position", s.position, rule))
        if dist is not None:
            for b, (j, _) in enumerate(obs):
                if dist[a, b] <= tol:
                    rule = f"must not lie inside or on workspace.obstacles[{j}]"
                    problems.append(Problem(f"{path}.position", s.position, rule))
        if s.platform is not None and obs:
            placed = Polygon(s.platform.placed(s.position, s.heading))
            areas = shapely.area(shapely.intersection(placed, polys))
            for b, (j, _) in enumerate(obs):
                if areas[b] > AREA_RTOL * side**2:
                    rule = (
                        f"must not overlap workspace.obstacles[{j}] when placed at the "
                        f"sensor's position and heading (intersection area {areas[b]:.3g})"
                    )
                    problems.append(Problem(f"{path}.platform", s.platform, rule))
    return problems


def _target_problems(
    side: float, sensors: Sequence[SensorLike | None] | None, targets: Sequence[TargetLike | None]
) -> list[Problem]:
    problems: list[Problem] = []
    valid = [(i, t) for i, t in enumerate(targets) if t is not None]
    if not valid:
        return problems
    tol = LENGTH_RTOL * side
    e = np.array([t.origin for _, t in valid], dtype=float)
    h = np.array([t.heading for _, t in valid], dtype=float)
    inside = np.all((e >= -tol) & (e <= side + tol), axis=1)
    wall_dist = geometry.side_distances(e, side)
    on = (np.abs(wall_dist) <= tol) & inside[:, None]  # (t, 4): on which sides
    d = np.stack([np.cos(h), np.sin(h)], axis=1)
    inward = d @ geometry.INWARD_NORMALS.T > _HEADING_TOL  # (t, 4)
    fastest = None
    if sensors and all(s is not None for s in sensors):
        fastest = max(s.v_max for s in sensors if s is not None)
    for a, (i, t) in enumerate(valid):
        path = f"targets[{i}]"
        for key in ("t0", "speed", "heading"):
            value = getattr(t, key)
            if abs(value) > MAX_MAGNITUDE:
                rule = f"must have a magnitude <= {_LIMIT_TEXT} (limit of mpsensor)"
                problems.append(Problem(f"{path}.{key}", value, rule))
            elif key == "speed" and value < MIN_MAGNITUDE:
                rule = f"must be >= {MIN_MAGNITUDE:g} (limit of mpsensor)"
                problems.append(Problem(f"{path}.{key}", value, rule))
        key = "entry_point" if t.entry_point is not None else "start"
        given = t.entry_point if t.entry_point is not None else t.start
        if key == "entry_point" and not on[a].any():
            rule = f"must lie on the boundary of the workspace [0, {_bound(side)}]^2"
            problems.append(Problem(f"{path}.entry_point", given, rule))
        elif key == "start" and not inside[a]:
            rule = f"must lie in the workspace [0, {_bound(side)}]^2"
            problems.append(Problem(f"{path}.start", given, rule))
        elif not np.all(inward[a][on[a]]):
            walls = [w for w, flag in zip(geometry.SQUARE_SIDES, on[a], strict=True) if flag]
            where = " and ".join(walls) + (" sides" if len(walls) > 1 else " side")
            point = "entry point" if key == "entry_point" else "start"
            rule = f"must point strictly into the workspace ({point} on the {where})"
            problems.append(Problem(f"{path}.heading", t.heading, rule))
        if fastest is not None and not t.speed < fastest:
            rule = (
                f"must be < the fastest sensor's v_max ({fastest!r}): "
                "the paper assumes V_p,max > V_tau,max"
            )
            problems.append(Problem(f"{path}.speed", t.speed, rule))
        for field in ("speed_max", "flee_speed"):  # manoeuvre's range, an evader's flight
            top = getattr(getattr(t, "motion_params", None), field, None)
            if fastest is not None and top is not None and not top < fastest:
                rule = f"must be < the fastest sensor's v_max ({fastest!r}): V_p,max > V_tau,max"
                problems.append(Problem(f"{path}.{t.motion}.{field}", top, rule))
    return problems


def scenario_problems(
    side: float | None,
    obstacles: Sequence[ObstacleLike | None],
    sensors: Sequence[SensorLike | None] | None,
    targets: Sequence[TargetLike | None] | None,
    coverage: CoverageSettings | None,
) -> list[Problem]:
    """Cross-object problems of a scenario.

    Checks: the counts (:data:`MAX_SENSORS`, :data:`MAX_TARGETS`; nothing
    else is checked beyond) and at least one sensor; unique names; every
    sensor in the closed square ``S``, not on an obstacle, with a radius and
    a platform that fit (the module's limits) and a placed platform that
    overlaps no obstacle; every target entry point on the boundary of ``S``
    heading strictly into it (at a corner, into the open quarter-plane),
    its numbers within the limits and slower than the fastest sensor; a
    ``boundary_step`` that divides the side into at most
    :data:`MAX_BOUNDARY_STEPS` whole steps.

    Parameters
    ----------
    side : float or None
        Validated workspace side ``L``; ``None`` skips the geometric checks.
    obstacles : sequence of Obstacle or None
        Validated obstacles (``None``: failed, skipped).
    sensors : sequence of Sensor or None, or None
        Validated sensors, names already defaulted (``None`` entries: failed,
        skipped; the speed check then is skipped too).  ``None``: skip.
    targets : sequence of Target or None, or None
        Validated targets, names already defaulted.  ``None``: skip.
    coverage : CoverageSettings or None
        Validated settings (``None``: skip the step check).

    Returns
    -------
    list of Problem
        Paths relative to the scenario, e.g. ``"sensors[2].position"``.
    """
    problems: list[Problem] = []
    counted = (("sensors", sensors, MAX_SENSORS), ("targets", targets, MAX_TARGETS))
    for path, items, limit in counted:
        if items is not None and len(items) > limit:
            rule = f"must have at most {limit:,} {path} (limit of mpsensor)"
            problems.append(Problem(path, len(items), rule))
            return problems  # nothing else is checked on so many
    if sensors is not None:
        if len(sensors) == 0:
            problems.append(Problem("sensors", MISSING, "at least one sensor is required"))
        problems += _unique_names("sensors", sensors)
        if side is not None:
            problems += _sensor_problems(side, obstacles, sensors)
    if targets is not None:
        problems += _unique_names("targets", targets)
        if side is not None:
            problems += _target_problems(side, sensors, targets)
    if coverage is not None and side is not None:
        step = resolve_boundary_step(side, coverage.boundary_step)
        if step is LIMIT:
            rule = "must be a step in metres (the db -> 0 limit is an option of the evaluation)"
            problems.append(Problem("coverage.boundary_step", str(step), rule))
            return problems
        ratio = side / step
        if not ratio <= MAX_BOUNDARY_STEPS:
            rule = (
                f"must be >= side / {MAX_BOUNDARY_STEPS:,} ({side / MAX_BOUNDARY_STEPS:.6g}: at "
                f"most {MAX_BOUNDARY_STEPS:,} steps per side, the limit of the coverage integral)"
            )
            problems.append(Problem("coverage.boundary_step", step, rule))
            return problems
        n = round(ratio)
        if n < 1 or abs(ratio - n) > LENGTH_RTOL * ratio:
            rule = (
                f"must divide the workspace side ({side!r}) into an integer number of steps "
                f"(side/boundary_step = {ratio:.6g})"
            )
            problems.append(Problem("coverage.boundary_step", step, rule))
    return problems
