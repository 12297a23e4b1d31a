"""The validated, immutable records of a scenario (layer 1).

A :class:`Scenario` is the workspace (:class:`Workspace`), the sensors
(:class:`Sensor`, on an optional :class:`Platform`), the targets
(:class:`Target`), the detection counts ``k``/``k_partial``, the coverage
settings and the :class:`~mpsensor.scenario.settings.GameConfig` of the game.

Every class is a frozen dataclass.  Inputs are normalised in
``__post_init__`` (lists, numpy arrays and ints become tuples of floats, so
that equality and hashing work) and validated there: a
:class:`~mpsensor.errors.ScenarioError` lists *every* problem of the object,
with key paths relative to it (``"radius"``, ``"obstacles[1].vertices"``).
The checks that involve several objects live in
:mod:`mpsensor.scenario.checks`.  SI units, angles in radians,
counter-clockwise.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import Polygon

from mpsensor._validation import Checker, Point, Vertices, is_sequence
from mpsensor.errors import MISSING, Problem, ScenarioError
from mpsensor.footprint import DiskFootprint, Footprint
from mpsensor.scenario.checks import (
    LENGTH_RTOL,
    MAX_MAGNITUDE,
    check_counts,
    coerce_items,
    magnitude,
    obstacle_counts,
    polygon_vertices,
    scenario_problems,
    vertex_array,
    with_default_names,
    workspace_problems,
)
from mpsensor.scenario.settings import CoverageSettings, GameConfig, resolve_boundary_step
from mpsensor.scenario.target import Target

__all__ = ["Obstacle", "Platform", "Scenario", "Sensor", "Target", "Workspace"]


@dataclass(frozen=True)
class Obstacle:
    """A convex polygonal obstacle of the workspace.

    Parameters
    ----------
    vertices : sequence of [x, y], shape (n, 2)
        At least 3 and at most 1,000 vertices of a convex polygon, in either
        orientation (stored counter-clockwise), metres, of magnitude
        ``<= 1e100``.  Collinear vertices are allowed; repeated vertices,
        self-intersections and zero area are not.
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
        chk = Checker()
        verts = polygon_vertices(chk, "vertices", self.vertices)
        chk.string("name", self.name)
        chk.raise_if_any()
        object.__setattr__(self, "vertices", verts)

    @property
    def array(self) -> NDArray[np.float64]:
        """Vertices as a new float array of shape ``(n, 2)``, counter-clockwise."""
        return vertex_array(self.vertices)

    @cached_property
    def polygon(self) -> Polygon:
        """The obstacle as a shapely polygon."""
        return Polygon(self.vertices)


def _coerce_obstacles(chk: Checker, value: Any) -> list[Obstacle | None] | None:
    if isinstance(value, Obstacle) or not is_sequence(value):
        chk.add("obstacles", value, "must be a sequence of Obstacle or vertex lists")
        return None
    if not obstacle_counts(chk, "obstacles", value):
        return None
    out: list[Obstacle | None] = []
    for i, item in enumerate(value):
        path = f"obstacles[{i}]"
        if isinstance(item, Obstacle):
            out.append(item)
        elif is_sequence(item):
            try:
                out.append(Obstacle(item))
            except ScenarioError as exc:
                chk.extend(exc.problems, path)
                out.append(None)
        else:
            chk.add(path, item, "must be an Obstacle or a list of [x, y] vertices")
            out.append(None)
    return out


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
        chk = Checker()
        side = magnitude(chk, "side", chk.number("side", self.side, gt=0), positive=True)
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
        tol = LENGTH_RTOL * self.side
        return np.all((p >= -tol) & (p <= self.side + tol), axis=-1)


@dataclass(frozen=True)
class Platform:
    """Convex footprint of a sensor's vehicle, in the body frame.

    The body frame has its origin at the sensor's reference point (the
    disk centre, the unicycle's position) and its x axis along the heading.

    Parameters
    ----------
    vertices : sequence of [x, y], shape (n, 2)
        Vertices of a convex polygon (stored counter-clockwise), metres: as
        for :class:`Obstacle` (at most 1,000, magnitude ``<= 1e100``).  The
        closed polygon must contain the origin.

    Raises
    ------
    mpsensor.errors.ScenarioError
        Listing every problem, with path ``"vertices"``.
    """

    vertices: Vertices

    def __post_init__(self) -> None:
        chk = Checker()
        verts = polygon_vertices(chk, "vertices", self.vertices)
        if verts is not None:
            arr = vertex_array(verts)
            tol = LENGTH_RTOL * max(1.0, float(np.max(np.ptp(arr, axis=0))))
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
            is not a finite number > 0 within the magnitude limits
            (``1e-100 <= side <= 1e100``).
        """
        chk = Checker()
        s = magnitude(chk, "square", chk.number("square", side, gt=0), positive=True)
        chk.raise_if_any()
        assert s is not None
        h = 0.5 * s
        return cls(((-h, -h), (h, -h), (h, h), (-h, h)))

    @property
    def array(self) -> NDArray[np.float64]:
        """Body-frame vertices as a new float array of shape ``(n, 2)``."""
        return vertex_array(self.vertices)

    @cached_property
    def polygon(self) -> Polygon:
        """The platform in the body frame as a shapely polygon."""
        return Polygon(self.vertices)

    @property
    def circumradius(self) -> float:
        """Largest distance from the body-frame origin to a vertex, metres."""
        return float(np.max(np.hypot(*self.array.T)))

    def rotation_safe(self) -> Platform:
        """The regular octagon circumscribing the disk of :attr:`circumradius`.

        It contains the platform at every heading, so a reference point that
        keeps this octagon clear of the obstacles is collision-free however
        the vehicle turns (planners work at a fixed heading, the unicycle
        turns).

        Returns
        -------
        Platform
        """
        r = self.circumradius / math.cos(math.pi / 8)
        a = np.pi / 8 + np.arange(8) * np.pi / 4
        return Platform(np.column_stack([r * np.cos(a), r * np.sin(a)]))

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
    sensing : Footprint or None, optional
        The region the sensor sees (:mod:`mpsensor.footprint`); ``None``
        (default) is the paper's disk of ``radius`` (a
        :class:`~mpsensor.footprint.DiskFootprint` given here must have that
        radius).  :attr:`footprint` is the one in use.  Scenario files do not
        name one yet.

    Raises
    ------
    mpsensor.errors.ScenarioError
        Listing every problem, with paths such as ``"radius"`` or
        ``"platform.vertices"``.

    Notes
    -----
    Every number has a magnitude ``<= 1e100``, and every positive one is
    ``>= 1e-100`` (:mod:`mpsensor.scenario.checks`: the limits); the radius
    relative to the workspace and the platform's size are checked by
    :class:`Scenario`.
    """

    position: Point
    radius: float
    heading: float = 0.0
    platform: Platform | None = None
    v_max: float = 0.0
    omega_max: float | None = None
    name: str = ""
    sensing: Footprint | None = None

    def __post_init__(self) -> None:
        chk = Checker()
        position = chk.point("position", self.position)
        if position is not None and max(abs(position[0]), abs(position[1])) > MAX_MAGNITUDE:
            rule = f"must have coordinates of magnitude <= {MAX_MAGNITUDE:g} (limit of mpsensor)"
            chk.add("position", position, rule)
            position = None
        radius = magnitude(chk, "radius", chk.number("radius", self.radius, gt=0), positive=True)
        heading = magnitude(chk, "heading", chk.number("heading", self.heading))
        platform = self.platform
        if platform is not None and not isinstance(platform, Platform):
            if is_sequence(platform):
                try:
                    platform = Platform(platform)
                except ScenarioError as exc:
                    chk.extend(exc.problems, "platform")
            else:
                rule = "must be a Platform, a list of [x, y] vertices or None"
                chk.add("platform", platform, rule)
        v_max = magnitude(chk, "v_max", chk.number("v_max", self.v_max, ge=0), positive=True)
        omega_max = None
        if self.omega_max is not None:
            omega_max = chk.number("omega_max", self.omega_max, gt=0)
            omega_max = magnitude(chk, "omega_max", omega_max, positive=True)
        elif v_max is not None and v_max > 0:
            chk.add("omega_max", MISSING, f"is required when v_max > 0 (v_max = {v_max!r})")
        chk.string("name", self.name)
        sensing = self.sensing
        if sensing is not None and not isinstance(sensing, Footprint):
            chk.add("sensing", sensing, "must be a Footprint or None")
        elif isinstance(sensing, DiskFootprint) and radius is not None:
            if sensing.radius != radius:
                chk.add("sensing", sensing, f"must be a disk of the sensor's radius {radius!r}")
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
    def footprint(self) -> Footprint:
        """The sensing footprint: :attr:`sensing`, or the closed disk of
        :attr:`radius` (sec. 2)."""
        return DiskFootprint(self.radius) if self.sensing is None else self.sensing

    @property
    def turn_radius(self) -> float:
        """Minimum turn radius ``v_max / omega_max``, metres (0 for a static sensor)."""
        if self.v_max == 0 or self.omega_max is None:
            return 0.0
        return self.v_max / self.omega_max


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
    game : GameConfig, optional
        Settings of the detection-pursuit game (the ``[game]`` table; all
        defaults when absent).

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
    game: GameConfig = GameConfig()

    def __post_init__(self) -> None:
        chk = Checker()
        ws = self.workspace
        if not isinstance(ws, Workspace):
            chk.add("workspace", ws, "must be a Workspace")
            ws = None
        sensors = coerce_items(chk, "sensors", self.sensors, Sensor)
        targets = coerce_items(chk, "targets", self.targets, Target)
        k, k_partial = check_counts(chk, self.k, self.k_partial)
        coverage = self.coverage
        if not isinstance(coverage, CoverageSettings):
            chk.add("coverage", coverage, "must be a CoverageSettings")
            coverage = None
        chk.string("name", self.name)
        chk.string("description", self.description)
        if not isinstance(self.game, GameConfig):
            chk.add("game", self.game, "must be a GameConfig")
        sensors = with_default_names(sensors, "sensor")
        targets = with_default_names(targets, "target")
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
