"""How a target moves: the motion models of :class:`~mpsensor.scenario.Target` (layer 1).

A motion model is a :class:`Motion` (:class:`Straight`, the paper's ``"cross"``;
:class:`Reflect`, ``"reflect"``): straight legs at constant velocity between
course changes; the game engine splits its steps at the course changes (so
that the entry times into the sensing disks are exact roots) and restarts the
target's track at each.  A new motion model is one :class:`Motion` subclass,
one :class:`TargetMotion` member and one :func:`register_motion` line (a
motion registered without a member is usable by its registered name).

A model with parameters declares them as :attr:`Motion.Params`, a frozen
dataclass whose defaults are the model's defaults and whose ``__post_init__``
validates them (:class:`~mpsensor.scenario.manoeuvre.ManoeuvreParams`); it
is constructed with ``params=`` an instance (``Target.motion_params``, the
inline table named after the model in a scenario file).  A model without
parameters (``Params = None``) is constructed without ``params``.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from enum import StrEnum
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mpsensor import geometry
from mpsensor._validation import fail

__all__ = [
    "MOTIONS",
    "Motion",
    "Reflect",
    "Straight",
    "TargetMotion",
    "motion_class",
    "motion_key",
    "motion_names",
    "register_motion",
]

_MAX_BOUNCES = 1_000_000  # course changes asked for at once (bounded memory)


class TargetMotion(StrEnum):
    """Motion model of a target (:class:`mpsensor.scenario.Target`); each member is
    registered in :data:`MOTIONS` with its :class:`Motion` class."""

    CROSS = "cross"
    """A straight track at constant velocity (2.2); the target leaves S where the line does."""
    REFLECT = "reflect"
    """Straight legs with specular reflection at the boundary of S: the target stays in S
    for ever, each reflection restarting its track.  A stand-in for App. C's setting, not
    the premise of Theorem 4.1 (App. C assumes a straight track that is maintained)."""
    MANOEUVRE = "manoeuvre"
    """Random course changes (:class:`~mpsensor.scenario.manoeuvre.Manoeuvre`): turns at
    Poisson times, normal turn angles, an optional bounded turn rate and speed range; the
    target leaves S where its path does (as ``"cross"``)."""
    AVOID = "avoid"
    """Around obstacles and clear of other targets (:class:`~mpsensor.scenario.avoid.Avoid`):
    the shorter way along the margin-buffered boundary, back onto its line; speed chosen
    to keep a separation from targets with right of way."""
    EVADE = "evade"
    """A reactive evader (:class:`~mpsensor.scenario.evade.Evade`): straight as ``"cross"``
    until it sees a mobile sensor within its sensing radius, then steered by the game
    away from the nearest one, with a preference for the nearest exit of S."""


class Motion(ABC):
    """The motion of one target from its state at ``t0`` (the protocol of a motion model).

    Parameters
    ----------
    origin : array_like, shape (2,)
        Where the target is at ``t0``, m.
    heading : float
        Direction of motion at ``t0``, radians.
    speed : float
        Speed > 0 at ``t0``, m/s.
    t0 : float
        Time at which the target is at ``origin``, s.
    params : Params or None, optional
        The model's parameters (an instance of :attr:`Params`; ``None``: its
        defaults); a model without parameters takes none.

    Notes
    -----
    Subclasses implement :meth:`position`, :meth:`velocity`,
    :meth:`course_changes` and :meth:`exit_time`, and set
    :attr:`stays_inside`; between consecutive course changes the motion must
    be a straight line at constant velocity.  ``side`` (the workspace side
    L, m) is passed to every method; a motion that needs it fails without it.
    """

    #: Whether the target stays in S for ever (then :meth:`exit_time` is ``inf``).
    stays_inside: ClassVar[bool] = False
    #: The frozen dataclass of the model's parameters, or ``None`` (no parameters).
    Params: ClassVar[type | None] = None

    def __init__(
        self, origin: ArrayLike, heading: float, speed: float, t0: float, params: Any = None
    ) -> None:
        if self.Params is None and params is not None:
            fail("params", f"must be None ({type(self).__name__} takes no parameters)", params)
        if self.Params is not None:
            params = self.Params() if params is None else params
            if not isinstance(params, self.Params):
                fail("params", f"must be a {self.Params.__name__} or None", params)
        #: The model's parameters (an instance of :attr:`Params`), or ``None``.
        self.params = params
        self.origin = np.asarray(origin, dtype=float)
        self.heading = float(heading)
        self.speed = float(speed)
        self.t0 = float(t0)
        #: Unit vector of the heading at ``t0``, shape ``(2,)``.
        self.direction = np.array([math.cos(self.heading), math.sin(self.heading)])
        #: Velocity at ``t0``, m/s, shape ``(2,)``.
        self.v0 = self.speed * self.direction

    def __repr__(self) -> str:
        o, name = self.origin.tolist(), type(self).__name__
        return f"{name}(origin={o}, heading={self.heading}, speed={self.speed}, t0={self.t0})"

    def in_game(self, scenario: Any, index: int) -> Motion:
        """The motion this target follows in one game of ``scenario`` (the game's
        copy, :attr:`TargetState.motion <mpsensor.sim.agents.TargetState>`).

        The default is ``self``: the motion is a function of the target's own
        state and parameters.  A model whose path depends on the rest of the
        scenario (its obstacles, the other targets) or on the game (a target
        that reacts to the pursuers) overrides it to return a new instance per
        game; the engine asks only this copy for positions, course changes and
        the exit time.

        Parameters
        ----------
        scenario : Scenario
            The scenario played.
        index : int
            This target's index in ``scenario.targets``.

        Returns
        -------
        Motion
        """
        return self

    def line(self, t: ArrayLike) -> NDArray[np.float64]:
        """The straight line of the state at ``t0``: ``origin + (t - t0) v0``, m,
        shape ``(..., 2)``."""
        dt = np.asarray(t, dtype=float) - self.t0
        return self.origin + dt[..., None] * self.v0

    @abstractmethod
    def position(self, t: ArrayLike, side: float | None = None) -> NDArray[np.float64]:
        """Position at time(s) ``t`` (s), m, shape ``(..., 2)``."""

    @abstractmethod
    def velocity(self, t: float, side: float | None = None) -> NDArray[np.float64]:
        """Velocity at ``t`` (on the leg after a course change at ``t``), m/s, shape ``(2,)``."""

    @abstractmethod
    def course_changes(
        self, t_a: float, t_b: float, side: float | None = None
    ) -> NDArray[np.float64]:
        """Times in ``(max(t_a, t0), t_b]`` at which the target changes course, s.

        Sorted, each change once; each half-open interval owns the changes at
        its end, so consecutive steps see every change once.  Shape ``(n,)``.
        """

    @abstractmethod
    def exit_time(self, side: float) -> float:
        """Time at which the target leaves ``[0, side]^2`` (``inf`` if never), s."""

    def first_chord(self, side: float) -> NDArray[np.float64] | None:
        """The part inside ``[0, side]^2``, ahead of the origin, of the line of
        the heading at ``t0`` (the first leg of a motion with straight legs).

        Returns
        -------
        ndarray, shape (2, 2) or None
            From the origin (or where the line enters S, if later) to the
            exit point, metres; ``None`` if the line never crosses S ahead.
        """
        clipped = geometry.clip_line(self.origin, self.direction, side)
        if clipped is None:
            return None
        entry, exit_, s_in, s_out = clipped
        if s_out <= 0.0 or s_out - max(s_in, 0.0) <= 0.0:
            return None
        start = entry if s_in > 0.0 else self.origin
        return np.vstack([start, exit_])


class Straight(Motion):
    """The straight track at constant velocity of the paper (2.2): ``origin + (t - t0) v0``.

    Times before ``t0`` are extrapolated backwards along the line (not
    masked); ``side`` is not needed but for :meth:`exit_time`.

    Examples
    --------
    >>> m = Straight((0.0, 5.0), 0.0, 2.0, 1.0)
    >>> m.position(3.0).tolist(), m.exit_time(10.0), m.course_changes(0.0, 9.0).size
    ([4.0, 5.0], 6.0, 0)
    """

    def position(self, t: ArrayLike, side: float | None = None) -> NDArray[np.float64]:
        """Position at time(s) ``t`` (s), m, shape ``(..., 2)``."""
        return self.line(t)

    def velocity(self, t: float, side: float | None = None) -> NDArray[np.float64]:
        """The constant velocity, m/s, shape ``(2,)``."""
        return self.v0.copy()

    def course_changes(
        self, t_a: float, t_b: float, side: float | None = None
    ) -> NDArray[np.float64]:
        """None: an empty array."""
        return np.zeros(0)

    def exit_time(self, side: float) -> float:
        """Where the straight track leaves ``[0, side]^2`` (``inf`` if never), s."""
        return self.t0 + float(geometry.ray_exit(self.origin, self.v0, side))


def _fold(u: NDArray[np.float64], side: float) -> NDArray[np.float64]:
    """The triangle wave of period 2L: the unfolded coordinate of a straight
    line reflected specularly at 0 and L."""
    m = np.mod(u, 2.0 * side)
    return np.where(m <= side, m, 2.0 * side - m)


def _side(side: float | None) -> float:
    if side is None:
        fail("side", "is required for a reflecting target (motion = 'reflect')")
    return float(side)


class Reflect(Motion):
    """Straight legs reflected specularly at the walls of S (at a corner both
    components reverse): the straight line unfolded into ``[0, side]^2``, each
    coordinate a triangle wave of period ``2 side``, exact at every time; the
    target stays in S for ever.  ``side`` is required.

    Examples
    --------
    >>> m = Reflect((8.0, 5.0), 0.0, 1.0, 0.0)
    >>> m.position(3.0, 10.0).tolist(), m.course_changes(0.0, 5.0, 10.0).tolist()
    ([9.0, 5.0], [2.0])
    """

    stays_inside = True

    def position(self, t: ArrayLike, side: float | None = None) -> NDArray[np.float64]:
        """Position at time(s) ``t`` (s), m, shape ``(..., 2)``."""
        return _fold(self.line(t), _side(side))

    def velocity(self, t: float, side: float | None = None) -> NDArray[np.float64]:
        """Velocity on the leg the target is on at ``t`` (after a bounce at ``t``), m/s."""
        v = self.v0
        L = _side(side)
        u = self.origin + (float(t) - self.t0) * v
        k = np.where(v >= 0, np.floor(u / L), np.ceil(u / L) - 1.0)
        return np.where(np.mod(k, 2.0) == 0.0, v, -v)

    def course_changes(
        self, t_a: float, t_b: float, side: float | None = None
    ) -> NDArray[np.float64]:
        """The bounce times in ``(max(t_a, t0), t_b]``, s, shape ``(n,)``: a corner
        (both coordinates at once, within ``1e-12`` s) counted once."""
        L = _side(side)
        if not t_b > max(t_a, self.t0):
            return np.zeros(0)
        lo = max(float(t_a), self.t0)
        out = []
        for o, v in zip(self.origin, self.v0, strict=True):
            if v == 0.0:
                continue
            u_lo, u_hi = sorted((o + v * (lo - self.t0), o + v * (t_b - self.t0)))
            k_lo, k_hi = math.ceil(u_lo / L), math.floor(u_hi / L)
            if k_hi - k_lo + 1 > _MAX_BOUNCES:
                fail("t_b", f"asks for more than {_MAX_BOUNCES} bounces at once", t_b)
            ks = np.arange(k_lo, k_hi + 1, dtype=float)
            out.append(self.t0 + (ks * L - o) / v)
        if not out:
            return np.zeros(0)
        times = np.sort(np.concatenate(out))
        times = times[(times > lo) & (times <= t_b)]
        if len(times) > 1:
            times = times[np.concatenate([[True], np.diff(times) > 1e-12])]
        return times

    def exit_time(self, side: float) -> float:
        """Never: ``inf``."""
        return math.inf


#: The registry of motion models: name -> :class:`Motion` class (add with
#: :func:`register_motion`).
MOTIONS: dict[str, type[Motion]] = {}


def register_motion(name: str, cls: type[Motion]) -> None:
    """Register a motion model under ``name`` (a :class:`TargetMotion` value, or a
    new name), so that ``Target(..., motion=name)`` moves by ``cls``.

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        If ``name`` is not a non-empty string or is taken, or ``cls`` is not a
        :class:`Motion` subclass.
    """
    if not isinstance(name, str) or not name:
        fail("name", "must be a non-empty string", name)
    if name in MOTIONS:
        fail("name", f"is registered already (to {MOTIONS[name].__name__})", name)
    if not (isinstance(cls, type) and issubclass(cls, Motion)):
        fail("cls", "must be a subclass of Motion", cls)
    MOTIONS[str(name)] = cls


register_motion(TargetMotion.CROSS, Straight)
register_motion(TargetMotion.REFLECT, Reflect)


def motion_names() -> tuple[str, ...]:
    """The registered motion names, in registration order."""
    return tuple(str(name) for name in MOTIONS)


def motion_key(name: str) -> TargetMotion | str:
    """A registered name as its :class:`TargetMotion` member, or as itself (a motion
    registered without a member)."""
    try:
        return TargetMotion(name)
    except ValueError:
        return name


def motion_class(name: str, path: str = "motion") -> type[Motion]:
    """The :class:`Motion` class registered under ``name``.

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        ``path: must be one of "cross", "reflect", got ...`` for an unknown name.
    """
    cls = MOTIONS.get(name) if isinstance(name, str) else None
    if cls is None:
        fail(path, "must be one of " + ", ".join(f'"{n}"' for n in MOTIONS), name)
    return cls
