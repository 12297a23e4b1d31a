"""The target record of a scenario: its track and motion model (layer 1).

A :class:`Target` moves at constant speed, on a straight track through S
(``"cross"``, eq. 2.2) or on straight legs reflected specularly at the walls
of S (``"reflect"``, so that it stays in S for ever, the premise of Theorem
4.1).  It enters through the boundary (``entry_point``) or starts inside S
(``start``) at its ``t0``.  The reflected motion is the straight line
unfolded into S (each coordinate a triangle wave of period 2L), so positions
and bounce times are exact closed forms.  Cross-object checks (the entry
point on the boundary, the heading inward) are in
:mod:`mpsensor.scenario.checks`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mpsensor import geometry
from mpsensor._validation import Checker, Point, fail
from mpsensor.scenario.settings import TargetMotion

__all__ = ["Target"]

_MAX_BOUNCES = 1_000_000  # bounce times asked for at once (bounded memory)


def _fold(u: NDArray[np.float64], side: float) -> NDArray[np.float64]:
    """The triangle wave of period 2L: the unfolded coordinate of a straight
    line reflected specularly at 0 and L."""
    m = np.mod(u, 2.0 * side)
    return np.where(m <= side, m, 2.0 * side - m)


@dataclass(frozen=True)
class Target:
    """A target moving at constant speed: on a straight track (``"cross"``) or
    on straight legs reflected at the boundary of S (``"reflect"``).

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
    motion : TargetMotion or {"cross", "reflect"}, keyword-only
        ``"cross"`` (default): the straight track (2.2); the target leaves S
        where the line does (:meth:`exit_time`).  ``"reflect"``: specular
        reflection at the walls (at a corner both components reverse); the
        target stays in S for ever, each leg a straight track.

    Raises
    ------
    mpsensor.errors.ScenarioError
        Listing every problem, with paths such as ``"speed"``.

    Examples
    --------
    >>> t = Target(None, 0.0, 1.0, start=(8.0, 5.0), motion="reflect")
    >>> t.position(3.0, side=10.0).tolist(), t.bounce_times(0.0, 5.0, 10.0).tolist()
    ([9.0, 5.0], [2.0])
    """

    entry_point: Point | None
    heading: float
    speed: float
    t0: float = 0.0
    name: str = ""
    start: Point | None = dataclasses.field(default=None, kw_only=True)
    motion: TargetMotion = dataclasses.field(default=TargetMotion.CROSS, kw_only=True)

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
        motion = chk.choice("motion", self.motion, TargetMotion)
        chk.string("name", self.name)
        chk.raise_if_any()
        object.__setattr__(self, "entry_point", entry_point)
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "heading", heading)
        object.__setattr__(self, "speed", speed)
        object.__setattr__(self, "t0", t0)
        object.__setattr__(self, "motion", motion)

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

    @property
    def reflects(self) -> bool:
        """Whether the motion model is ``"reflect"``."""
        return self.motion is TargetMotion.REFLECT

    def _side(self, side: float | None) -> float:
        if side is None:
            fail("side", "is required for a reflecting target (motion = 'reflect')")
        return float(side)

    def position(self, t: ArrayLike, side: float | None = None) -> NDArray[np.float64]:
        """Position at time(s) ``t``.

        ``"cross"``: ``origin + (t - t0) * velocity``; times before ``t0``
        are extrapolated backwards along the line (not masked).
        ``"reflect"``: the same straight line unfolded into ``[0, side]^2``
        (each coordinate a triangle wave of period ``2 side``), exact at
        every time; ``side`` is then required.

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
        dt = np.asarray(t, dtype=float) - self.t0
        u = self.origin + dt[..., None] * self.velocity
        if not self.reflects:
            return u
        return _fold(u, self._side(side))

    def velocity_at(self, t: float, side: float | None = None) -> NDArray[np.float64]:
        """Velocity on the leg the target is on at ``t`` (after a bounce at ``t``), m/s."""
        v = self.velocity
        if not self.reflects:
            return v
        L = self._side(side)
        u = self.origin + (float(t) - self.t0) * v
        k = np.where(v >= 0, np.floor(u / L), np.ceil(u / L) - 1.0)
        return np.where(np.mod(k, 2.0) == 0.0, v, -v)

    def bounce_times(self, t_a: float, t_b: float, side: float) -> NDArray[np.float64]:
        """Times in ``(max(t_a, t0), t_b]`` at which a reflecting target hits a wall.

        Sorted, a corner (both coordinates at once, within ``1e-12`` s)
        counted once; empty for ``"cross"``.  Each half-open interval owns
        the bounces at its end, so consecutive steps see every bounce once.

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
        if not self.reflects or not t_b > max(t_a, self.t0):
            return np.zeros(0)
        lo = max(float(t_a), self.t0)
        L = float(side)
        out = []
        for o, v in zip(self.origin, self.velocity, strict=True):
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
        """Time at which the target leaves ``[0, side]^2``: where its straight
        track does (``"cross"``; ``inf`` if never), ``inf`` for ``"reflect"``, s.

        Examples
        --------
        >>> Target((0.0, 5.0), 0.0, 2.0, t0=1.0).exit_time(10.0)
        6.0
        """
        if self.reflects:
            return math.inf
        return self.t0 + float(geometry.ray_exit(self.origin, self.velocity, side))

    def chord(self, side: float) -> NDArray[np.float64] | None:
        """The part of the track's line inside ``[0, side]^2`` ahead of the
        origin (for ``"reflect"``: the first leg).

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
        clipped = geometry.clip_line(self.origin, self.direction, side)
        if clipped is None:
            return None
        entry, exit_, s_in, s_out = clipped
        if s_out <= 0.0 or s_out - max(s_in, 0.0) <= 0.0:
            return None
        start = entry if s_in > 0.0 else self.origin
        return np.vstack([start, exit_])
