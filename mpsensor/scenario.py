"""Validated, immutable description of a game scenario (layer 1).

A :class:`Scenario` is the square workspace :math:`S = [0, L]^2` with convex
obstacles (:class:`Workspace`), the sensors (:class:`Sensor`, each a disk of
radius ``radius`` carried by a unicycle with an optional convex
:class:`Platform`), the targets (:class:`Target`, straight tracks entering
through the boundary), the detection counts ``k``/``k_partial`` and the
:class:`CoverageSettings` of the track-coverage model.

Every class is a frozen dataclass.  Inputs are normalised in
``__post_init__`` (lists, numpy arrays and ints become tuples of floats, so
that equality and hashing work) and validated there: a
:class:`~mpsensor.errors.ScenarioError` lists *every* problem of the object,
with key paths relative to it (``"radius"``, ``"obstacles[1].vertices"``).
The checks that involve several objects (a sensor inside an obstacle, a
target entry point on the boundary, ...) live in :func:`scenario_problems`,
which tolerates ``None`` in place of parts that failed to validate, so that
:mod:`mpsensor.io` can report per-object and cross-object problems in one
error.

Tolerances (relative to the workspace side ``L``): lengths ``1e-9 * L``,
areas ``1e-12 * L**2``; polygon checks use ``1e-12 * max(1, bbox size)**2``.
SI units, angles in radians, counter-clockwise.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any, TypeVar

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import Polygon

from mpsensor import geometry
from mpsensor.errors import _MISSING, Problem, ScenarioError

__all__ = [
    "GEOMETRIES",
    "PLACEMENT_METHODS",
    "MODELS",
    "CoverageSettings",
    "GAME_KEYS",
    "GameSettings",
    "Obstacle",
    "Platform",
    "Scenario",
    "Sensor",
    "Target",
    "Workspace",
    "resolve_boundary_step",
    "scenario_problems",
    "workspace_problems",
]

Point = tuple[float, float]
Vertices = tuple[Point, ...]

#: Track models of the coverage computation (docs/DESIGN.md sec. 2).
MODELS: tuple[str, ...] = ("paper", "isotropic")
#: Track geometries of the coverage computation (docs/DESIGN.md sec. 2).
GEOMETRIES: tuple[str, ...] = ("ray", "chord")

_LENGTH_RTOL = 1e-9  # lengths, relative to the workspace side
_AREA_RTOL = 1e-12  # areas, relative to the squared workspace side
_HEADING_TOL = 1e-12  # cos of the angle to the wall for "strictly inward"
_DEFAULT_STEPS = 100  # boundary_step defaults to side / 100


# --------------------------------------------------------------------------
# problem collection


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _is_sequence(value: Any) -> bool:
    return isinstance(value, (Sequence, np.ndarray)) and not isinstance(value, (str, bytes))


def _bound(x: float) -> str:
    return f"{x:g}"


class _Checker:
    """Collects :class:`Problem` s; each check returns the normalised value or None."""

    def __init__(self) -> None:
        self.problems: list[Problem] = []

    def add(self, path: str, value: Any, rule: str) -> None:
        self.problems.append(Problem(path, value, rule))

    def extend(self, problems: Iterable[Problem], prefix: str = "") -> None:
        self.problems.extend(p.prefixed(prefix) for p in problems)

    def raise_if_any(self) -> None:
        if self.problems:
            raise ScenarioError(self.problems)

    def number(
        self,
        path: str,
        value: Any,
        *,
        gt: float | None = None,
        ge: float | None = None,
    ) -> float | None:
        if not _is_number(value):
            self.add(path, value, "must be a number")
            return None
        try:
            x = float(value)
        except OverflowError:
            x = math.inf
        if not math.isfinite(x):
            self.add(path, value, "must be finite")
            return None
        if gt is not None and not x > gt:
            self.add(path, x, f"must be > {_bound(gt)}")
            return None
        if ge is not None and not x >= ge:
            self.add(path, x, f"must be >= {_bound(ge)}")
            return None
        return x

    def integer(self, path: str, value: Any, *, ge: int | None = None) -> int | None:
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
            self.add(path, value, "must be an integer")
            return None
        n = int(value)
        if ge is not None and n < ge:
            self.add(path, n, f"must be >= {ge}")
            return None
        return n

    def string(self, path: str, value: Any) -> str | None:
        if not isinstance(value, str):
            self.add(path, value, "must be a string")
            return None
        return value

    def choice(self, path: str, value: Any, choices: Sequence[str]) -> str | None:
        if value not in choices or not isinstance(value, str):
            self.add(path, value, "must be one of " + ", ".join(f'"{c}"' for c in choices))
            return None
        return value

    def _pair(self, value: Any) -> bool:
        if not _is_sequence(value):
            return False
        try:
            items = list(value)
        except TypeError:  # 0-d array
            return False
        return len(items) == 2 and all(_is_number(x) for x in items)

    def point(self, path: str, value: Any) -> Point | None:
        if not self._pair(value):
            self.add(path, value, "must be a list of 2 numbers")
            return None
        x, y = (float(c) for c in value)
        if not (math.isfinite(x) and math.isfinite(y)):
            self.add(path, value, "must be finite")
            return None
        return (x, y)

    def vertices(self, path: str, value: Any) -> Vertices | None:
        ok = _is_sequence(value)
        if ok:
            try:
                items = list(value)
            except TypeError:
                ok = False
        if not ok or not all(self._pair(p) for p in items):
            self.add(path, value, "must be a list of [x, y] pairs")
            return None
        out = tuple((float(p[0]), float(p[1])) for p in items)
        if not all(math.isfinite(c) for p in out for c in p):
            self.add(path, value, "must be finite")
            return None
        return out


def _polygon_tol(arr: NDArray[np.float64]) -> float:
    size = float(np.max(np.ptp(arr, axis=0))) if len(arr) else 0.0
    return _AREA_RTOL * max(1.0, size) ** 2


def _convex(chk: _Checker, path: str, verts: Vertices) -> Vertices | None:
    """Check a convex polygon; return its vertices CCW, or None."""
    arr = np.array(verts, dtype=float).reshape(-1, 2)
    rules = geometry.convex_polygon_problems(arr, tol=_polygon_tol(arr))
    for rule in rules:
        chk.add(path, verts, rule)
    if rules:
        return None
    return tuple((float(x), float(y)) for x, y in geometry.orient_ccw(arr))


def _vertex_array(verts: Vertices) -> NDArray[np.float64]:
    return np.array(verts, dtype=float).reshape(-1, 2)


# --------------------------------------------------------------------------
# objects


@dataclass(frozen=True)
class Obstacle:
    """A convex polygonal obstacle of the workspace.

    Parameters
    ----------
    vertices : sequence of [x, y], shape (n, 2)
        At least 3 vertices of a convex polygon, in either orientation (stored
        counter-clockwise), metres.  Collinear vertices are allowed; repeated
        vertices, self-intersections and zero area are not.
    name : str, optional
        Label used in messages and plots.

    Raises
    ------
    mpsensor.errors.ScenarioError
        Listing every problem, with paths ``"vertices"`` and ``"name"``.
    """

    vertices: Vertices
    name: str = ""

    def __post_init__(self) -> None:
        chk = _Checker()
        verts = chk.vertices("vertices", self.vertices)
        if verts is not None:
            verts = _convex(chk, "vertices", verts)
        chk.string("name", self.name)
        chk.raise_if_any()
        object.__setattr__(self, "vertices", verts)

    @property
    def array(self) -> NDArray[np.float64]:
        """Vertices as a new float array of shape ``(n, 2)``, counter-clockwise."""
        return _vertex_array(self.vertices)

    @cached_property
    def polygon(self) -> Polygon:
        """The obstacle as a shapely polygon."""
        return Polygon(self.vertices)


def _coerce_obstacles(chk: _Checker, value: Any) -> list[Obstacle | None] | None:
    if isinstance(value, Obstacle) or not _is_sequence(value):
        chk.add("obstacles", value, "must be a sequence of Obstacle or vertex lists")
        return None
    out: list[Obstacle | None] = []
    for i, item in enumerate(value):
        path = f"obstacles[{i}]"
        if isinstance(item, Obstacle):
            out.append(item)
        elif _is_sequence(item):
            try:
                out.append(Obstacle(item))
            except ScenarioError as exc:
                chk.extend(exc.problems, path)
                out.append(None)
        else:
            chk.add(path, item, "must be an Obstacle or a list of [x, y] vertices")
            out.append(None)
    return out


def workspace_problems(side: float | None, obstacles: Sequence[Obstacle | None]) -> list[Problem]:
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
    tol = _LENGTH_RTOL * side
    valid = [(i, o) for i, o in enumerate(obstacles) if o is not None]
    for i, o in valid:
        a = o.array
        if np.any(a < -tol) or np.any(a > side + tol):
            rule = f"must lie inside the workspace [0, {_bound(side)}]^2"
            problems.append(Problem(f"obstacles[{i}].vertices", o.vertices, rule))
    if len(valid) > 1:
        polys = np.array([o.polygon for _, o in valid], dtype=object)
        areas = shapely.area(shapely.intersection(polys[:, None], polys[None, :]))
        for a, (i, _) in enumerate(valid):
            for b in range(a + 1, len(valid)):
                if areas[a, b] > _AREA_RTOL * side**2:
                    j, oj = valid[b]
                    rule = f"must not overlap obstacles[{i}] (intersection area {areas[a, b]:.3g})"
                    problems.append(Problem(f"obstacles[{j}].vertices", oj.vertices, rule))
    return problems


@dataclass(frozen=True)
class Workspace:
    """The square workspace :math:`S = [0, L]^2` and its obstacles.

    Parameters
    ----------
    side : float
        Side length ``L`` > 0, metres.
    obstacles : sequence of Obstacle or of vertex lists, optional
        Convex obstacles inside ``S`` that do not overlap (they may touch).
        Raw vertex lists are turned into unnamed :class:`Obstacle` s.

    Raises
    ------
    mpsensor.errors.ScenarioError
        Listing every problem, with paths such as ``"side"`` and
        ``"obstacles[1].vertices"``.
    """

    side: float
    obstacles: tuple[Obstacle, ...] = ()

    def __post_init__(self) -> None:
        chk = _Checker()
        side = chk.number("side", self.side, gt=0)
        obstacles = _coerce_obstacles(chk, self.obstacles)
        if obstacles is not None:
            chk.extend(workspace_problems(side, obstacles))
        chk.raise_if_any()
        object.__setattr__(self, "side", side)
        object.__setattr__(self, "obstacles", tuple(obstacles or ()))

    @cached_property
    def polygon(self) -> Polygon:
        """The square ``S`` as a shapely polygon (obstacles not removed)."""
        return shapely.box(0.0, 0.0, self.side, self.side)

    @property
    def obstacle_polygons(self) -> list[Polygon]:
        """The obstacles as shapely polygons, in order."""
        return [o.polygon for o in self.obstacles]

    def contains(self, points: ArrayLike) -> NDArray[np.bool_]:
        """Whether points lie in the closed square ``S``.

        Obstacles are not subtracted.  Points within ``1e-9 * L`` of ``S``
        count as inside.

        Parameters
        ----------
        points : array_like, shape (..., 2)
            Points, metres.

        Returns
        -------
        numpy.ndarray of bool, shape (...)
        """
        p = np.asarray(points, dtype=float)
        if p.shape[-1:] != (2,):
            raise ScenarioError(Problem("points", points, "must have shape (..., 2)"))
        tol = _LENGTH_RTOL * self.side
        return np.all((p >= -tol) & (p <= self.side + tol), axis=-1)


@dataclass(frozen=True)
class Platform:
    """Convex footprint of a sensor's vehicle, in the body frame.

    The body frame has its origin at the sensor's reference point (the
    disk centre, the unicycle's position) and its x axis along the heading.

    Parameters
    ----------
    vertices : sequence of [x, y], shape (n, 2)
        Vertices of a convex polygon (stored counter-clockwise), metres.  The
        closed polygon must contain the origin.

    Raises
    ------
    mpsensor.errors.ScenarioError
        Listing every problem, with path ``"vertices"``.
    """

    vertices: Vertices

    def __post_init__(self) -> None:
        chk = _Checker()
        verts = chk.vertices("vertices", self.vertices)
        if verts is not None:
            verts = _convex(chk, "vertices", verts)
        if verts is not None:
            arr = _vertex_array(verts)
            tol = _LENGTH_RTOL * max(1.0, float(np.max(np.ptp(arr, axis=0))))
            if Polygon(verts).distance(shapely.Point(0.0, 0.0)) > tol:
                rule = "must contain the body-frame origin (0, 0), the sensor's reference point"
                chk.add("vertices", verts, rule)
        chk.raise_if_any()
        object.__setattr__(self, "vertices", verts)

    @classmethod
    def square(cls, side: float) -> Platform:
        """A square platform of side ``side`` centred on the origin.

        Parameters
        ----------
        side : float
            Side length > 0, metres.

        Returns
        -------
        Platform

        Raises
        ------
        mpsensor.errors.ScenarioError
            With path ``"square"`` (the key of the scenario file) if ``side``
            is not a finite number > 0.
        """
        chk = _Checker()
        s = chk.number("square", side, gt=0)
        chk.raise_if_any()
        assert s is not None
        h = 0.5 * s
        return cls(((-h, -h), (h, -h), (h, h), (-h, h)))

    @property
    def array(self) -> NDArray[np.float64]:
        """Body-frame vertices as a new float array of shape ``(n, 2)``."""
        return _vertex_array(self.vertices)

    @cached_property
    def polygon(self) -> Polygon:
        """The platform in the body frame as a shapely polygon."""
        return Polygon(self.vertices)

    @property
    def circumradius(self) -> float:
        """Largest distance from the body-frame origin to a vertex, metres."""
        return float(np.max(np.hypot(*self.array.T)))

    def placed(self, position: ArrayLike, heading: ArrayLike) -> NDArray[np.float64]:
        """World-frame vertices of the platform at a pose.

        The body-frame vertices are rotated by ``heading`` (counter-clockwise)
        and translated by ``position``.  Poses broadcast.

        Parameters
        ----------
        position : array_like, shape (..., 2)
            Position(s) of the reference point, metres.
        heading : array_like, shape (...)
            Heading(s), radians.

        Returns
        -------
        numpy.ndarray, shape (..., n, 2)
            ``(n, 2)`` for a single pose.
        """
        p = np.asarray(position, dtype=float)
        h = np.asarray(heading, dtype=float)
        c, s = np.cos(h)[..., None], np.sin(h)[..., None]
        vx, vy = self.array.T
        x = c * vx - s * vy + p[..., 0, None]
        y = s * vx + c * vy + p[..., 1, None]
        return np.stack([x, y], axis=-1)


@dataclass(frozen=True)
class Sensor:
    """A sensor: a detection disk carried by a unicycle.

    Parameters
    ----------
    position : [x, y]
        Centre of the detection disk and reference point of the vehicle,
        metres.
    radius : float
        Detection radius > 0, metres.
    heading : float, optional
        Initial heading, radians (default 0).
    platform : Platform or sequence of [x, y] or None, optional
        Footprint of the vehicle in the body frame; ``None`` (default) is a
        point robot.  A vertex list is turned into a :class:`Platform`.
    v_max : float, optional
        Maximum speed >= 0, m/s; 0 (default) is a static sensor.
    omega_max : float or None, optional
        Maximum turn rate > 0, rad/s; required when ``v_max > 0``.
    name : str, optional
        Unique name; :class:`Scenario` fills in ``"sensor1"``, ... when empty.

    Raises
    ------
    mpsensor.errors.ScenarioError
        Listing every problem, with paths such as ``"radius"`` or
        ``"platform.vertices"``.
    """

    position: Point
    radius: float
    heading: float = 0.0
    platform: Platform | None = None
    v_max: float = 0.0
    omega_max: float | None = None
    name: str = ""

    def __post_init__(self) -> None:
        chk = _Checker()
        position = chk.point("position", self.position)
        radius = chk.number("radius", self.radius, gt=0)
        heading = chk.number("heading", self.heading)
        platform = self.platform
        if platform is not None and not isinstance(platform, Platform):
            if _is_sequence(platform):
                try:
                    platform = Platform(platform)
                except ScenarioError as exc:
                    chk.extend(exc.problems, "platform")
            else:
                rule = "must be a Platform, a list of [x, y] vertices or None"
                chk.add("platform", platform, rule)
        v_max = chk.number("v_max", self.v_max, ge=0)
        omega_max = None
        if self.omega_max is not None:
            omega_max = chk.number("omega_max", self.omega_max, gt=0)
        elif v_max is not None and v_max > 0:
            chk.add("omega_max", _MISSING, f"is required when v_max > 0 (v_max = {v_max!r})")
        chk.string("name", self.name)
        chk.raise_if_any()
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "radius", radius)
        object.__setattr__(self, "heading", heading)
        object.__setattr__(self, "platform", platform)
        object.__setattr__(self, "v_max", v_max)
        object.__setattr__(self, "omega_max", omega_max)

    @property
    def position_array(self) -> NDArray[np.float64]:
        """Position as a new float array of shape ``(2,)``."""
        return np.array(self.position, dtype=float)

    @property
    def turn_radius(self) -> float:
        """Minimum turn radius ``v_max / omega_max``, metres (0 for a static sensor)."""
        if self.v_max == 0 or self.omega_max is None:
            return 0.0
        return self.v_max / self.omega_max


@dataclass(frozen=True)
class Target:
    """A target moving on a straight track at constant speed.

    Parameters
    ----------
    entry_point : [x, y]
        Where the target enters the workspace (on its boundary, checked by
        :class:`Scenario`), metres.
    heading : float
        Direction of motion, radians (pointing into the workspace).
    speed : float
        Speed > 0, m/s.
    t0 : float, optional
        Time >= 0 at which the target is at ``entry_point``, s (default 0).
    name : str, optional
        Unique name; :class:`Scenario` fills in ``"target1"``, ... when empty.

    Raises
    ------
    mpsensor.errors.ScenarioError
        Listing every problem, with paths such as ``"speed"``.
    """

    entry_point: Point
    heading: float
    speed: float
    t0: float = 0.0
    name: str = ""

    def __post_init__(self) -> None:
        chk = _Checker()
        entry_point = chk.point("entry_point", self.entry_point)
        heading = chk.number("heading", self.heading)
        speed = chk.number("speed", self.speed, gt=0)
        t0 = chk.number("t0", self.t0, ge=0)
        chk.string("name", self.name)
        chk.raise_if_any()
        object.__setattr__(self, "entry_point", entry_point)
        object.__setattr__(self, "heading", heading)
        object.__setattr__(self, "speed", speed)
        object.__setattr__(self, "t0", t0)

    @property
    def direction(self) -> NDArray[np.float64]:
        """Unit vector of the heading, shape ``(2,)``."""
        return np.array([math.cos(self.heading), math.sin(self.heading)])

    @property
    def velocity(self) -> NDArray[np.float64]:
        """Velocity vector, m/s, shape ``(2,)``."""
        return self.speed * self.direction

    def position(self, t: ArrayLike) -> NDArray[np.float64]:
        """Position on the track at time(s) ``t``.

        ``entry_point + (t - t0) * velocity``; times before ``t0`` are
        extrapolated backwards along the line (not masked).

        Parameters
        ----------
        t : array_like, shape (...)
            Times, s.

        Returns
        -------
        numpy.ndarray, shape (..., 2)
        """
        dt = np.asarray(t, dtype=float) - self.t0
        return np.asarray(self.entry_point) + dt[..., None] * self.velocity


@dataclass(frozen=True)
class CoverageSettings:
    """Settings of the track-coverage computation.

    Parameters
    ----------
    boundary_step : float or None, optional
        Step ``db`` > 0 of the discretised boundary integral (3.10), metres.
        ``None`` (default) means ``side / 100``; :class:`Scenario` stores the
        resolved value, which must divide the side into an integer number of
        steps.
    model : {"paper", "isotropic"}, optional
        Track model (docs/DESIGN.md sec. 2).
    geometry : {"ray", "chord"}, optional
        Track geometry (docs/DESIGN.md sec. 2).

    Raises
    ------
    mpsensor.errors.ScenarioError
        Listing every problem, with paths ``"boundary_step"``, ``"model"``,
        ``"geometry"``.
    """

    boundary_step: float | None = None
    model: str = "paper"
    geometry: str = "ray"

    def __post_init__(self) -> None:
        chk = _Checker()
        step = None
        if self.boundary_step is not None:
            step = chk.number("boundary_step", self.boundary_step, gt=0)
        chk.choice("model", self.model, MODELS)
        chk.choice("geometry", self.geometry, GEOMETRIES)
        chk.raise_if_any()
        object.__setattr__(self, "boundary_step", step)


#: Keys of the optional ``[game]`` table, in schema order.
GAME_KEYS: tuple[str, ...] = (
    "dt",
    "t_max",
    "capture_radius",
    "capture_timeframe",
    "coverage_update_interval",
    "p_detect",
    "false_alarm_rate",
    "measurement_noise",
    "placement",
    "replan_interval",
    "seed",
)

#: Initial-placement methods of the game (the names of
#: ``mpsensor.placement.METHODS``, repeated here because this layer cannot
#: import the placement module; a test checks that the two agree).
PLACEMENT_METHODS: tuple[str, ...] = (
    "ipopt",
    "sqp",
    "boundary",
    "lattice",
    "lloyd",
    "greedy",
    "differential_evolution",
)


def game_problems(values: dict[str, Any]) -> tuple[list[Problem], dict[str, Any]]:
    """Check the settings of a game (the ``[game]`` table, :class:`GameSettings`).

    ``None`` means "not given" and is accepted for every key.  Rules: ``dt``,
    ``t_max``, ``capture_radius``, ``replan_interval``,
    ``coverage_update_interval`` > 0; ``capture_timeframe``,
    ``false_alarm_rate``, ``measurement_noise`` >= 0; ``0 < p_detect <= 1``;
    ``placement`` one of :data:`PLACEMENT_METHODS`; ``seed`` an integer >= 0;
    ``dt <= t_max`` when both are given.

    Parameters
    ----------
    values : dict
        Key -> value for (some of) :data:`GAME_KEYS`.

    Returns
    -------
    problems : list of Problem
        Paths are the keys (``"dt"``).
    normalised : dict
        The values that passed, as floats / int / str (``None`` kept).
    """
    chk = _Checker()
    out: dict[str, Any] = {}
    positive = ("dt", "t_max", "capture_radius", "replan_interval", "coverage_update_interval")
    non_negative = ("capture_timeframe", "false_alarm_rate", "measurement_noise")
    for key, value in values.items():
        if value is None:
            out[key] = None
        elif key in positive:
            out[key] = chk.number(key, value, gt=0)
        elif key in non_negative:
            out[key] = chk.number(key, value, ge=0)
        elif key == "p_detect":
            x = chk.number(key, value, gt=0)
            if x is not None and x > 1:
                chk.add(key, x, "must be <= 1")
                x = None
            out[key] = x
        elif key == "placement":
            out[key] = chk.choice(key, value, PLACEMENT_METHODS)
        elif key == "seed":
            out[key] = chk.integer(key, value, ge=0)
        else:
            chk.add(key, value, f"unknown key (allowed: {', '.join(GAME_KEYS)})")
    dt, t_max = out.get("dt"), out.get("t_max")
    if dt is not None and t_max is not None and dt > t_max:
        chk.add("dt", dt, f"must be <= t_max ({t_max!r})")
    return chk.problems, out


@dataclass(frozen=True)
class GameSettings:
    """Settings of the detection-pursuit game stored with a scenario (``[game]``).

    Every field is optional; ``None`` (the default) means "use the default
    of :class:`mpsensor.sim.GameConfig`".  Units: seconds, metres,
    detections per sensor per second.  The meaning of each key is documented
    in ``problems/README.md`` and in :class:`mpsensor.sim.GameConfig`; the
    rules are those of :func:`game_problems`.

    Raises
    ------
    mpsensor.errors.ScenarioError
        Listing every problem, with paths such as ``"dt"``.
    """

    dt: float | None = None
    t_max: float | None = None
    capture_radius: float | None = None
    capture_timeframe: float | None = None
    coverage_update_interval: float | None = None
    p_detect: float | None = None
    false_alarm_rate: float | None = None
    measurement_noise: float | None = None
    placement: str | None = None
    replan_interval: float | None = None
    seed: int | None = None

    def __post_init__(self) -> None:
        values = {key: getattr(self, key) for key in GAME_KEYS}
        problems, out = game_problems(values)
        if problems:
            raise ScenarioError(problems)
        for key, value in out.items():
            object.__setattr__(self, key, value)

    def given(self) -> dict[str, Any]:
        """The keys that were set (not ``None``), in schema order."""
        return {key: getattr(self, key) for key in GAME_KEYS if getattr(self, key) is not None}


# --------------------------------------------------------------------------
# scenario


_T = TypeVar("_T", Sensor, Target)


def _coerce_items(chk: _Checker, path: str, value: Any, cls: type[_T]) -> list[_T | None] | None:
    if not _is_sequence(value):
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


def _with_default_names(items: list[_T | None] | None, stem: str) -> list[_T | None] | None:
    """Fill in ``f"{stem}{i + 1}"`` for empty names (``None`` entries kept)."""
    if items is None:
        return None
    return [
        dataclasses.replace(x, name=f"{stem}{i + 1}") if x is not None and not x.name else x
        for i, x in enumerate(items)
    ]


def _check_counts(chk: _Checker, k: Any, k_partial: Any) -> tuple[int | None, int | None]:
    """Validate ``k`` (``_MISSING``: already reported) and ``k_partial`` (None: default)."""
    kk = None if k is _MISSING else chk.integer("k", k, ge=1)
    if k_partial is None:
        return kk, (None if kk is None else min(2, kk))
    kp = chk.integer("k_partial", k_partial, ge=1)
    if kp is not None and kk is not None and kp > kk:
        chk.add("k_partial", kp, f"must be <= k ({kk})")
        kp = None
    return kk, kp


def resolve_boundary_step(side: float, boundary_step: float | None) -> float:
    """The boundary step in use: ``boundary_step``, or ``side / 100`` when None.

    Parameters
    ----------
    side : float
        Workspace side, metres.
    boundary_step : float or None
        Requested step, metres.

    Returns
    -------
    float
    """
    return side / _DEFAULT_STEPS if boundary_step is None else float(boundary_step)


def _unique_names(path: str, items: Sequence[Sensor | Target | None]) -> list[Problem]:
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
    side: float, obstacles: Sequence[Obstacle | None], sensors: Sequence[Sensor | None]
) -> list[Problem]:
    problems: list[Problem] = []
    valid = [(i, s) for i, s in enumerate(sensors) if s is not None]
    if not valid:
        return problems
    tol = _LENGTH_RTOL * side
    pos = np.array([s.position for _, s in valid], dtype=float)
    inside = np.all((pos >= -tol) & (pos <= side + tol), axis=1)
    obs = [(j, o) for j, o in enumerate(obstacles) if o is not None]
    polys = np.array([o.polygon for _, o in obs], dtype=object)
    dist = shapely.distance(shapely.points(pos)[:, None], polys[None, :]) if obs else None
    for a, (i, s) in enumerate(valid):
        path = f"sensors[{i}]"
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
                if areas[b] > _AREA_RTOL * side**2:
                    rule = (
                        f"must not overlap workspace.obstacles[{j}] when placed at the "
                        f"sensor's position and heading (intersection area {areas[b]:.3g})"
                    )
                    problems.append(Problem(f"{path}.platform", s.platform, rule))
    return problems


_SIDES = ("left", "right", "bottom", "top")
_INWARD = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])


def _target_problems(
    side: float, sensors: Sequence[Sensor | None] | None, targets: Sequence[Target | None]
) -> list[Problem]:
    problems: list[Problem] = []
    valid = [(i, t) for i, t in enumerate(targets) if t is not None]
    if not valid:
        return problems
    tol = _LENGTH_RTOL * side
    e = np.array([t.entry_point for _, t in valid], dtype=float)
    h = np.array([t.heading for _, t in valid], dtype=float)
    inside = np.all((e >= -tol) & (e <= side + tol), axis=1)
    wall_dist = np.stack([e[:, 0], side - e[:, 0], e[:, 1], side - e[:, 1]], axis=1)
    on = (np.abs(wall_dist) <= tol) & inside[:, None]  # (t, 4): on which sides
    d = np.stack([np.cos(h), np.sin(h)], axis=1)
    inward = d @ _INWARD.T > _HEADING_TOL  # (t, 4)
    fastest = None
    if sensors and all(s is not None for s in sensors):
        fastest = max(s.v_max for s in sensors if s is not None)
    for a, (i, t) in enumerate(valid):
        path = f"targets[{i}]"
        if not on[a].any():
            rule = f"must lie on the boundary of the workspace [0, {_bound(side)}]^2"
            problems.append(Problem(f"{path}.entry_point", t.entry_point, rule))
        elif not np.all(inward[a][on[a]]):
            walls = [w for w, flag in zip(_SIDES, on[a], strict=True) if flag]
            where = " and ".join(walls) + (" sides" if len(walls) > 1 else " side")
            rule = f"must point strictly into the workspace (entry point on the {where})"
            problems.append(Problem(f"{path}.heading", t.heading, rule))
        if fastest is not None and not t.speed < fastest:
            rule = (
                f"must be < the fastest sensor's v_max ({fastest!r}): "
                "the paper assumes V_p,max > V_tau,max"
            )
            problems.append(Problem(f"{path}.speed", t.speed, rule))
    return problems


def scenario_problems(
    side: float | None,
    obstacles: Sequence[Obstacle | None],
    sensors: Sequence[Sensor | None] | None,
    targets: Sequence[Target | None] | None,
    coverage: CoverageSettings | None,
) -> list[Problem]:
    """Cross-object problems of a scenario.

    Checks: at least one sensor; unique sensor and target names; every
    sensor centre in the closed square ``S`` and not inside or on an
    obstacle; a sensor's placed platform does not overlap an obstacle; every
    target entry point on the boundary of ``S`` with its heading pointing
    strictly into ``S`` (at a corner, into the open quarter-plane); every
    target slower than the fastest sensor; the resolved ``boundary_step``
    divides the side into an integer number of steps.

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
    if sensors is not None:
        if len(sensors) == 0:
            problems.append(Problem("sensors", _MISSING, "at least one sensor is required"))
        problems += _unique_names("sensors", sensors)
        if side is not None:
            problems += _sensor_problems(side, obstacles, sensors)
    if targets is not None:
        problems += _unique_names("targets", targets)
        if side is not None:
            problems += _target_problems(side, sensors, targets)
    if coverage is not None and side is not None:
        step = resolve_boundary_step(side, coverage.boundary_step)
        ratio = side / step
        n = round(ratio)
        if n < 1 or abs(ratio - n) > _LENGTH_RTOL * ratio:
            rule = (
                f"must divide the workspace side ({side!r}) into an integer number of steps "
                f"(side/boundary_step = {ratio:.6g})"
            )
            problems.append(Problem("coverage.boundary_step", step, rule))
    return problems


@dataclass(frozen=True)
class Scenario:
    """A complete, validated scenario: workspace, sensors, targets and settings.

    Parameters
    ----------
    workspace : Workspace
        The square and its obstacles.
    sensors : sequence of Sensor
        At least one sensor; names must be unique (empty names become
        ``"sensor1"``, ``"sensor2"``, ... by position).
    targets : sequence of Target, optional
        Targets; empty names become ``"target1"``, ...
    k : int, optional
        Detections (by different sensors/times) that declare a target
        positively detected, >= 1 (default 3).  Operations that need
        ``k <= N`` call :meth:`require_k_sensors`.
    name : str, optional
        Name of the scenario.
    k_partial : int or None, optional
        Detections of a partially observed track, ``1 <= k_partial <= k``;
        ``None`` (default) gives ``min(2, k)``.
    coverage : CoverageSettings, optional
        Coverage settings; stored with ``boundary_step`` resolved (``side /
        100`` when ``None``).  :meth:`replace` keeps the resolved step; pass
        a new :class:`CoverageSettings` to re-resolve it for a new side.
    description : str, optional
        Free text.
    game : GameSettings, optional
        Settings of the detection-pursuit game (the ``[game]`` table; all
        defaults when absent), read by :meth:`mpsensor.sim.GameConfig.from_scenario`.

    Raises
    ------
    mpsensor.errors.ScenarioError
        Listing every problem (field checks and :func:`scenario_problems`).
    """

    workspace: Workspace
    sensors: tuple[Sensor, ...]
    targets: tuple[Target, ...] = ()
    k: int = 3
    name: str = ""
    k_partial: int | None = None
    coverage: CoverageSettings = CoverageSettings()
    description: str = ""
    game: GameSettings = GameSettings()

    def __post_init__(self) -> None:
        chk = _Checker()
        ws = self.workspace
        if not isinstance(ws, Workspace):
            chk.add("workspace", ws, "must be a Workspace")
            ws = None
        sensors = _coerce_items(chk, "sensors", self.sensors, Sensor)
        targets = _coerce_items(chk, "targets", self.targets, Target)
        k, k_partial = _check_counts(chk, self.k, self.k_partial)
        coverage = self.coverage
        if not isinstance(coverage, CoverageSettings):
            chk.add("coverage", coverage, "must be a CoverageSettings")
            coverage = None
        chk.string("name", self.name)
        chk.string("description", self.description)
        if not isinstance(self.game, GameSettings):
            chk.add("game", self.game, "must be a GameSettings")
        sensors = _with_default_names(sensors, "sensor")
        targets = _with_default_names(targets, "target")
        side = None if ws is None else ws.side
        obstacles = () if ws is None else ws.obstacles
        chk.extend(scenario_problems(side, obstacles, sensors, targets, coverage))
        chk.raise_if_any()
        assert ws is not None and coverage is not None
        step = resolve_boundary_step(ws.side, coverage.boundary_step)
        object.__setattr__(self, "sensors", tuple(sensors or ()))
        object.__setattr__(self, "targets", tuple(targets or ()))
        object.__setattr__(self, "k", k)
        object.__setattr__(self, "k_partial", k_partial)
        object.__setattr__(self, "coverage", dataclasses.replace(coverage, boundary_step=step))

    @property
    def side(self) -> float:
        """Workspace side ``L``, metres."""
        return self.workspace.side

    @property
    def boundary_step(self) -> float:
        """Resolved boundary step ``db`` of the coverage integral, metres."""
        assert self.coverage.boundary_step is not None
        return self.coverage.boundary_step

    @property
    def positions(self) -> NDArray[np.float64]:
        """Sensor positions, shape ``(N, 2)``, metres."""
        return np.array([s.position for s in self.sensors], dtype=float).reshape(-1, 2)

    @property
    def radii(self) -> NDArray[np.float64]:
        """Sensor radii, shape ``(N,)``, metres."""
        return np.array([s.radius for s in self.sensors], dtype=float)

    @property
    def n_sensors(self) -> int:
        """Number of sensors ``N``."""
        return len(self.sensors)

    @property
    def n_targets(self) -> int:
        """Number of targets."""
        return len(self.targets)

    def require_k_sensors(self) -> None:
        """Raise unless ``k <= N``.

        Raises
        ------
        mpsensor.errors.ScenarioError
            With path ``"k"`` when there are fewer sensors than ``k``.
        """
        if self.k > self.n_sensors:
            rule = f"must be <= the number of sensors (N={self.n_sensors})"
            raise ScenarioError(Problem("k", self.k, rule))

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some fields replaced (and validated again).

        Parameters
        ----------
        **changes
            Field values, as for :func:`dataclasses.replace`.

        Returns
        -------
        Scenario
        """
        return dataclasses.replace(self, **changes)
