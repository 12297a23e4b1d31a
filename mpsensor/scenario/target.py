"""The target record of a scenario: its track and motion model (layer 1).

A :class:`Target` delegates its kinematics to its :attr:`Target.trajectory`, a
:class:`~mpsensor.scenario.motion.Motion`; the cross-object checks (the entry
point on the boundary, the heading inward) are in :mod:`mpsensor.scenario.checks`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

import mpsensor.scenario.avoid  # noqa: F401  (registers "avoid")
import mpsensor.scenario.evade  # noqa: F401  (registers "evade")
import mpsensor.scenario.manoeuvre  # noqa: F401  (registers "manoeuvre")
from mpsensor._validation import Checker, Point
from mpsensor.scenario.motion import (
    MOTIONS,
    Motion,
    TargetMotion,
    motion_class,
    motion_key,
    motion_names,
)

__all__ = ["Target"]


@dataclass(frozen=True)
class Target:
    """A target and its motion model (a registered
    :class:`~mpsensor.scenario.motion.Motion`).

    Parameters
    ----------
    entry_point : [x, y] or None
        Where the target enters the workspace at ``t0`` (on its boundary,
        checked by :class:`Scenario`), metres.  ``None`` when ``start`` is
        given; exactly one of the two.
    heading : float
        Direction of motion at ``t0``, radians (pointing into the workspace
        from a point on its boundary).
    speed : float
        Speed > 0, m/s.
    t0 : float, optional
        Time >= 0 at which the target is at its :attr:`origin` and enters the
        game, s (default 0).
    name : str, optional
        Unique name; :class:`Scenario` fills in ``"target1"``, ... when empty.
    start : [x, y] or None, keyword-only
        Where the target is at ``t0`` when it is already inside S then
        (anywhere in the closed square; on its boundary the heading must
        point inward), metres: the targets of Table 5.1 are inside S at the
        table's t = 0.
    motion : TargetMotion or str, keyword-only
        A name of :data:`mpsensor.scenario.motion.MOTIONS` (stored as its
        :class:`TargetMotion` member when it has one): ``"cross"`` (default,
        :class:`~mpsensor.scenario.motion.Straight`), ``"reflect"``
        (:class:`~mpsensor.scenario.motion.Reflect`) or ``"manoeuvre"``
        (:class:`~mpsensor.scenario.manoeuvre.Manoeuvre`).
    motion_params : record or None, keyword-only
        The parameters of a motion model that has some (an instance of its
        :attr:`Motion.Params <mpsensor.scenario.motion.Motion.Params>`, e.g.
        :class:`~mpsensor.scenario.manoeuvre.ManoeuvreParams`); ``None``: its
        defaults (stored as the default record).  Must be ``None`` for a
        model without parameters.  With a speed range (``speed_min``,
        ``speed_max``) ``speed`` must lie in it.

    Raises
    ------
    mpsensor.errors.ScenarioError
        Listing every problem, with paths such as ``"speed"``.

    Examples
    --------
    >>> t = Target(None, 0.0, 1.0, start=(8.0, 5.0), motion="reflect")
    >>> t.position(3.0, side=10.0).tolist(), t.course_changes(0.0, 5.0, 10.0).tolist()
    ([9.0, 5.0], [2.0])
    >>> from mpsensor.scenario.manoeuvre import ManoeuvreParams
    >>> m = Target((0.0, 5.0), 0.0, 1.0, motion="manoeuvre",
    ...            motion_params=ManoeuvreParams(rate=0.0, min_changes=1, seed=4))
    >>> m.course_changes(0.0, 60.0, 10.0).size
    1
    """

    entry_point: Point | None
    heading: float
    speed: float
    t0: float = 0.0
    name: str = ""
    start: Point | None = dataclasses.field(default=None, kw_only=True)
    motion: TargetMotion | str = dataclasses.field(default=TargetMotion.CROSS, kw_only=True)
    motion_params: Any = dataclasses.field(default=None, kw_only=True)

    def __post_init__(self) -> None:
        chk = Checker()
        entry_point = start = None
        if self.entry_point is not None:
            entry_point = chk.point("entry_point", self.entry_point)
        if self.start is not None:
            start = chk.point("start", self.start)
        if (self.entry_point is None) == (self.start is None):
            chk.add(
                "entry_point",
                self.entry_point,
                "exactly one of entry_point (on the boundary) and start (anywhere in S) "
                f"must be given (start = {self.start!r})",
            )
        heading = chk.number("heading", self.heading)
        speed = chk.number("speed", self.speed, gt=0)
        t0 = chk.number("t0", self.t0, ge=0)
        motion = chk.choice("motion", self.motion, motion_names())
        chk.string("name", self.name)
        params = self._params(chk, motion, speed)
        chk.raise_if_any()
        object.__setattr__(self, "entry_point", entry_point)
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "heading", heading)
        object.__setattr__(self, "speed", speed)
        object.__setattr__(self, "t0", t0)
        object.__setattr__(self, "motion", motion_key(motion))
        object.__setattr__(self, "motion_params", params)

    def _params(self, chk: Checker, motion: str | None, speed: float | None) -> Any:
        """The checked ``motion_params`` (the defaults of the model for None)."""
        cls = MOTIONS.get(motion) if motion is not None else None
        value = self.motion_params
        if cls is None:
            return value
        if cls.Params is None:
            if value is not None:
                rule = f'must be None (motion "{motion}" takes no parameters)'
                chk.add("motion_params", value, rule)
            return None
        if value is None:
            return cls.Params()
        if not isinstance(value, cls.Params):
            chk.add("motion_params", value, f"must be a {cls.Params.__name__} or None")
            return None
        lo, hi = getattr(value, "speed_min", None), getattr(value, "speed_max", None)
        if speed is not None and lo is not None and hi is not None and not lo <= speed <= hi:
            chk.add("speed", speed, f"must be in [speed_min, speed_max] = [{lo!r}, {hi!r}]")
        return value

    @property
    def origin(self) -> NDArray[np.float64]:
        """Where the target is at ``t0``: ``entry_point`` or ``start``, m, shape ``(2,)``."""
        point = self.entry_point if self.entry_point is not None else self.start
        return np.asarray(point, dtype=float)

    @property
    def direction(self) -> NDArray[np.float64]:
        """Unit vector of the heading at ``t0``, shape ``(2,)``."""
        return np.array([math.cos(self.heading), math.sin(self.heading)])

    @property
    def velocity(self) -> NDArray[np.float64]:
        """Velocity vector at ``t0`` (of the whole track for ``"cross"``), m/s, shape ``(2,)``."""
        return self.speed * self.direction

    @cached_property
    def trajectory(self) -> Motion:
        """The :class:`~mpsensor.scenario.motion.Motion` of this target (its
        registered class, from its origin, heading, speed and ``t0``)."""
        cls = motion_class(self.motion)
        if cls.Params is None:
            return cls(self.origin, self.heading, self.speed, self.t0)
        return cls(self.origin, self.heading, self.speed, self.t0, self.motion_params)

    def position(self, t: ArrayLike, side: float | None = None) -> NDArray[np.float64]:
        """Position at time(s) ``t``
        (:meth:`Motion.position <mpsensor.scenario.motion.Motion.position>`).

        Parameters
        ----------
        t : array_like, shape (...)
            Times, s.
        side : float, optional
            The workspace side ``L`` (required for ``"reflect"``), m.

        Returns
        -------
        numpy.ndarray, shape (..., 2)
        """
        return self.trajectory.position(t, side)

    def velocity_at(self, t: float, side: float | None = None) -> NDArray[np.float64]:
        """Velocity on the leg the target is on at ``t`` (after a course change at
        ``t``), m/s, shape ``(2,)``."""
        return self.trajectory.velocity(t, side)

    def course_changes(self, t_a: float, t_b: float, side: float) -> NDArray[np.float64]:
        """Times in ``(max(t_a, t0), t_b]`` at which the target changes course
        (:meth:`Motion.course_changes <mpsensor.scenario.motion.Motion.course_changes>`).

        Parameters
        ----------
        t_a, t_b : float
            s.
        side : float
            m.

        Returns
        -------
        ndarray, shape (n,)
        """
        return self.trajectory.course_changes(t_a, t_b, side)

    def exit_time(self, side: float) -> float:
        """Time at which the target leaves ``[0, side]^2``: where its straight
        track does (``"cross"``; ``inf`` if never), ``inf`` for ``"reflect"``, s.

        Examples
        --------
        >>> Target((0.0, 5.0), 0.0, 2.0, t0=1.0).exit_time(10.0)
        6.0
        """
        return self.trajectory.exit_time(side)

    def chord(self, side: float) -> NDArray[np.float64] | None:
        """The part of the track's line inside ``[0, side]^2`` ahead of the
        origin (for ``"reflect"``: the first leg;
        :meth:`Motion.first_chord <mpsensor.scenario.motion.Motion.first_chord>`).

        Returns
        -------
        ndarray, shape (2, 2) or None
            From the origin (or where the line enters S, if later) to the
            exit point, metres; ``None`` if the track never crosses S.

        Examples
        --------
        >>> Target((0.0, 5.0), 0.0, 2.0).chord(10.0).tolist()
        [[0.0, 5.0], [10.0, 5.0]]
        """
        return self.trajectory.first_chord(side)
