"""Obstacle and target avoidance: the paper's own exception (layer 1).

Sec. 2: targets move in straight lines; "exceptions to this rule are
maneuvers used to avoid an obstacle or another target".  :class:`Avoid`
(``motion = "avoid"``, parameters :class:`AvoidParams`) is that exception.
Its path is fixed at the start of each game
(:meth:`Avoid.in_game`, from the scenario's obstacles and the other
targets' paths); it is straight legs at one constant speed, deterministic:

- **Obstacles** (:func:`mpsensor.scenario.detour.detour`): a target whose
  line would enter an obstacle buffered by ``margin`` goes around it the
  shorter way along the buffered boundary (straight legs between its
  vertices; a way that leaves S is not taken), then back onto its original
  line with its original heading.  Back onto the line, not on from where it
  leaves the boundary: the target keeps its intended track and exit point
  (the paper's ray, which a tracker fits again after the detour), each
  obstacle is passed at most once, and the path is bounded (at most one
  detour per buffered obstacle).  Obstacles whose buffers overlap or touch
  are passed as one.
- **Other targets**: a target with right of way keeps its path; an
  ``"avoid"`` target yields to every target that does not avoid (their
  paths are fixed) and to every ``"avoid"`` target of lower index.  It
  keeps its path and chooses its speed: its own ``speed`` if that keeps at
  least ``separation`` from every target with right of way (the exact
  closest approach, :func:`~mpsensor.scenario.separation.closest_approach`,
  over the time both are in the game), else the first that does of
  ``speed_steps`` speeds from ``speed`` down to ``speed_min``, then of as
  many up to ``speed_max`` (slowing first: the paper's targets keep their
  heading).  Without a speed range only ``speed`` is tried.
- **When it cannot**: ``on_conflict = "error"`` raises a
  :class:`~mpsensor.errors.ScenarioError` at the game's start naming the
  pair, the distance and the time; ``"closest"`` (the default) flies the
  tried speed with the largest closest approach and warns
  (:class:`UserWarning`) with the same facts.  A start inside a buffered
  obstacle, and an obstacle that with the walls closes both ways around (a
  margin that closes a passage, an obstacle touching the boundary across
  the line), are a :class:`~mpsensor.errors.ScenarioError` at the game's
  start.  A line whose exit point lies inside a buffered obstacle (one by
  the wall) cannot be rejoined: the target follows the buffered boundary
  the shorter way to the wall and leaves S there.
- **Not foreseen**: targets steered at run time (reactive evaders,
  :mod:`mpsensor.sim.steering`) are avoided only along the path their
  scenario gives them; a target that is captured still counts.

Outside a game (no scenario) an :class:`Avoid` is its straight line, as
``"cross"``; a target with nothing in its way at its own speed follows
exactly the ``"cross"`` motion (:meth:`Avoid.in_game` returns a
:class:`~mpsensor.scenario.motion.Straight`).

Cost per game: the clearance (:mod:`~mpsensor.scenario.detour`, cached per
workspace and margin), one detour per target, and for ``M`` targets up to
``M (M - 1) / 2`` closest approaches per tried speed, each linear in the
legs of the pair.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mpsensor._validation import Checker
from mpsensor.errors import Problem, ScenarioError
from mpsensor.scenario.detour import DetourError, clearance, detour
from mpsensor.scenario.motion import Motion, Straight, TargetMotion, register_motion
from mpsensor.scenario.separation import Approach, closest_approach

__all__ = ["Avoid", "AvoidParams", "ConflictRule", "PathMotion"]

_MAX_SPEED_STEPS = 1000


class ConflictRule(StrEnum):
    """What an ``"avoid"`` target does when no tried speed keeps the separation."""

    ERROR = "error"
    """A :class:`~mpsensor.errors.ScenarioError` at the game's start."""
    CLOSEST = "closest"
    """Fly the tried speed with the largest closest approach; a :class:`UserWarning`."""


@dataclass(frozen=True)
class AvoidParams:
    """The parameters of :class:`Avoid` (module docstring), validated.

    Parameters
    ----------
    margin : float
        Clearance kept from every obstacle, m, >= 0 (default 0.25).
    separation : float
        Smallest distance to a target with right of way, m, >= 0 (default 0.5).
    speed_min, speed_max : float or None
        Both or neither; ``0 < speed_min <= speed_max``, m/s: the speeds the
        target may fly (its ``speed`` must lie in the range).  None (default):
        its ``speed`` only.
    speed_steps : int
        Speeds tried each way from ``speed``, 1..1000 (default 8).
    on_conflict : ConflictRule or str
        ``"closest"`` (default) or ``"error"``.

    Raises
    ------
    mpsensor.errors.ScenarioError
        Listing every bad field (``"margin: must be >= 0, got -1.0"``).

    Examples
    --------
    >>> AvoidParams(margin=0.5).separation
    0.5
    """

    margin: float = 0.25
    separation: float = 0.5
    speed_min: float | None = None
    speed_max: float | None = None
    speed_steps: int = 8
    on_conflict: ConflictRule | str = ConflictRule.CLOSEST

    def __post_init__(self) -> None:
        chk = Checker()
        values: dict[str, Any] = {
            "margin": chk.number("margin", self.margin, ge=0),
            "separation": chk.number("separation", self.separation, ge=0),
            "speed_steps": chk.integer("speed_steps", self.speed_steps, ge=1, le=_MAX_SPEED_STEPS),
            "on_conflict": chk.choice("on_conflict", self.on_conflict, ConflictRule),
        }
        lo, hi = (
            None if v is None else chk.number(name, v, gt=0)
            for name, v in (("speed_min", self.speed_min), ("speed_max", self.speed_max))
        )
        if (self.speed_min is None) != (self.speed_max is None):
            given = "speed_min" if self.speed_min is not None else "speed_max"
            chk.add(given, getattr(self, given), "must be given with speed_min and speed_max both")
        elif lo is not None and hi is not None and lo > hi:
            chk.add("speed_max", hi, f"must be >= speed_min ({lo!r})")
        chk.raise_if_any()
        values.update(speed_min=lo, speed_max=hi)
        for name, value in values.items():
            object.__setattr__(self, name, value)

    def given(self) -> dict[str, Any]:
        """The fields that differ from their defaults (the scenario file's table)."""
        out = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if value is not None and value != f.default:
                out[f.name] = value
        return out

    def speeds(self, speed: float) -> list[float]:
        """The speeds tried, in order (module docstring), m/s."""
        out = [float(speed)]
        if self.speed_min is None or self.speed_max is None:
            return out
        n = self.speed_steps
        for bound in (self.speed_min, self.speed_max):
            if bound != speed:
                out += np.linspace(speed, bound, n + 1)[1:].tolist()
        return out


class PathMotion(Motion):
    """Straight legs at one speed through given points (the game's path of an
    :class:`Avoid` target); times after the last point continue the last leg,
    times before ``t0`` extrapolate the first.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        The vertices, n >= 2, consecutive ones distinct, m; the last is where
        the target leaves S.
    speed : float
        m/s, > 0.
    t0 : float
        Time at ``points[0]``, s.

    Attributes
    ----------
    times : ndarray, shape (n,)
        When the target is at each vertex, s (``times[-1]`` the exit time).
    points : ndarray, shape (n, 2)
    velocities : ndarray, shape (n - 1, 2)
        On each leg, m/s (norm ``speed``).

    Examples
    --------
    >>> m = PathMotion([[0.0, 0.0], [3.0, 4.0], [3.0, 10.0]], 1.0, 2.0)
    >>> m.times.tolist(), m.position(9.0).tolist(), m.course_changes(0.0, 20.0).tolist()
    ([2.0, 7.0, 13.0], [3.0, 6.0], [7.0])
    """

    def __init__(self, points: ArrayLike, speed: float, t0: float) -> None:
        pts = np.asarray(points, dtype=float)
        seg = np.diff(pts, axis=0)
        lengths = np.linalg.norm(seg, axis=1)
        heading = math.atan2(seg[0, 1], seg[0, 0])
        super().__init__(pts[0], heading, speed, t0)
        self.points = pts
        self.velocities = self.speed * seg / lengths[:, None]
        self.times = self.t0 + np.concatenate([[0.0], np.cumsum(lengths / self.speed)])

    def __repr__(self) -> str:
        return f"PathMotion(legs={len(self.velocities)}, speed={self.speed}, t0={self.t0})"

    def _leg(self, t: NDArray[np.float64]) -> NDArray[np.intp]:
        k = np.searchsorted(self.times, t, side="right") - 1
        return np.clip(k, 0, len(self.velocities) - 1)

    def position(self, t: ArrayLike, side: float | None = None) -> NDArray[np.float64]:
        """Position at time(s) ``t`` (s), m, shape ``(..., 2)``."""
        tt = np.asarray(t, dtype=float)
        k = self._leg(tt)
        return self.points[k] + (tt - self.times[k])[..., None] * self.velocities[k]

    def velocity(self, t: float, side: float | None = None) -> NDArray[np.float64]:
        """Velocity on the leg at ``t`` (after a course change at ``t``), m/s."""
        return self.velocities[int(self._leg(np.asarray(float(t))))].copy()

    def course_changes(
        self, t_a: float, t_b: float, side: float | None = None
    ) -> NDArray[np.float64]:
        """The inner vertices' times in ``(max(t_a, t0), t_b]``, s."""
        inner = self.times[1:-1]
        lo = max(float(t_a), self.t0)
        return inner[(inner > lo) & (inner <= t_b)].copy()

    def exit_time(self, side: float) -> float:
        """When the target reaches the last vertex (its exit from S), s."""
        return float(self.times[-1])


class Avoid(Straight):
    """A target that goes around obstacles and yields to other targets (module
    docstring); outside a game, its straight line.

    Examples
    --------
    >>> from mpsensor.scenario import Scenario, Sensor, Target, Workspace
    >>> ws = Workspace(10.0, [[(4.0, 4.0), (6.0, 4.0), (6.0, 6.0), (4.0, 6.0)]])
    >>> t = Target((0.0, 5.0), 0.0, 1.0, motion="avoid")
    >>> sc = Scenario(ws, [Sensor((1.0, 1.0), 1.0, v_max=2.0, omega_max=2.0)], [t])
    >>> m = t.trajectory.in_game(sc, 0)
    >>> m.points.round(2).tolist()
    [[0.0, 5.0], [3.75, 5.0], [3.75, 3.75], [6.25, 3.75], [6.25, 5.0], [10.0, 5.0]]
    """

    Params = AvoidParams

    def __init__(
        self,
        origin: ArrayLike,
        heading: float,
        speed: float,
        t0: float,
        params: AvoidParams | None = None,
    ) -> None:
        super().__init__(origin, heading, speed, t0, params)
        self._game: tuple[Any, Motion] | None = None

    def __repr__(self) -> str:
        return f"{super().__repr__()[:-1]}, params={self.params!r})"

    def __getstate__(self) -> dict[str, Any]:
        """Pickled without the cached game path (it holds a scenario)."""
        return {**self.__dict__, "_game": None}

    def in_game(self, scenario: Any, index: int) -> Motion:
        """The path of this target in a game of ``scenario`` (module docstring):
        a :class:`~mpsensor.scenario.motion.Straight` when nothing is in its
        way, else a :class:`PathMotion`.  Computed once per scenario (the
        path is a function of the scenario).

        Raises
        ------
        mpsensor.errors.ScenarioError
            With path ``targets[index]``: the target cannot get around an
            obstacle, or (``on_conflict = "error"``) cannot keep the separation.
        """
        if self._game is not None and self._game[0] is scenario:
            return self._game[1]
        for i in range(index):  # lower avoiders first, so that no call recurses deeply
            lower = scenario.targets[i].trajectory
            if isinstance(lower, Avoid):
                lower.in_game(scenario, i)
        motion = self._plan(scenario, index)
        self._game = (scenario, motion)
        return motion

    def _path(self, points: NDArray[np.float64], speed: float) -> Motion:
        if len(points) == 2 and speed == self.speed:
            return Straight(self.origin, self.heading, self.speed, self.t0)
        return PathMotion(points, speed, self.t0)

    def _plan(self, scenario: Any, index: int) -> Motion:
        p: AvoidParams = self.params
        L = float(scenario.side)
        where = f"targets[{index}]"
        obstacles = tuple(scenario.workspace.obstacle_polygons)
        if obstacles and not p.margin < 2.0 * L:  # (and GEOS's buffer overflows near 1e308)
            rule = (
                f"lies inside a buffered obstacle (a margin of {p.margin:g} m >= 2 side grows "
                "every obstacle over all of S)"
            )
            raise ScenarioError(Problem(where, self.origin.tolist(), rule))
        cl = clearance(L, obstacles, p.margin)
        try:
            points, _ = detour(cl, self.origin, self.heading)
        except DetourError as exc:
            rule = f"{exc.reason} (workspace.obstacles {list(exc.where)} with margin {p.margin} m)"
            raise ScenarioError(Problem(where, self.origin.tolist(), rule)) from None
        others = _right_of_way(scenario, index, L)
        best: tuple[Approach, int, Motion] | None = None
        for speed in p.speeds(self.speed):
            motion = self._path(points, speed)
            worst = _worst(motion, others, L)
            if worst is None or worst[0].distance >= p.separation:
                return motion
            if best is None or worst[0].distance > best[0].distance:
                best = (worst[0], worst[1], motion)
        assert best is not None
        approach, other, motion = best
        text = (
            f"comes within {approach.distance:.6g} m of targets[{other}] at t = "
            f"{approach.time:.6g} s at every speed tried (separation {p.separation} m)"
        )
        if p.on_conflict == ConflictRule.ERROR:
            raise ScenarioError(Problem(where, self.speed, text))
        warnings.warn(f"{where}: {text}; flies at {motion.speed} m/s", UserWarning, stacklevel=3)
        return motion


def _right_of_way(scenario: Any, index: int, side: float) -> list[tuple[int, Motion, float]]:
    """The targets ``index`` yields to: each with its game motion and exit time."""
    out = []
    for i, target in enumerate(scenario.targets):
        if i == index or (i > index and isinstance(target.trajectory, Avoid)):
            continue
        motion = target.trajectory.in_game(scenario, i)
        out.append((i, motion, float(motion.exit_time(side))))
    return out


def _worst(
    motion: Motion, others: list[tuple[int, Motion, float]], side: float
) -> tuple[Approach, int] | None:
    """The closest approach of ``motion`` to any of ``others`` while both are in
    the game, and whose it is (None: no common time)."""
    t_exit = motion.exit_time(side)
    worst = None
    for i, other, other_exit in others:
        lo, hi = max(motion.t0, other.t0), min(t_exit, other_exit)
        if not hi >= lo:
            continue
        a = closest_approach(motion, other, lo, hi, side)
        if worst is None or a.distance < worst[0].distance:
            worst = (a, i)
    return worst


register_motion(TargetMotion.AVOID, Avoid)
