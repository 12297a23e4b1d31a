r"""The sensing footprint: the region a sensor sees around its position (layer 1).

The paper's sensor sees the closed disk :math:`D(p, r)` of radius :math:`r`
around its position :math:`p` (sec. 2).  Everything that depends on the
shape of that region goes through a :class:`Footprint`; the paper's is
:class:`DiskFootprint`, a new one is a subclass registered with
:func:`register_footprint` (``docs/DESIGN.md``, the seams).

Positions are metres, angles radians.  Arrays broadcast over leading axes;
a point is the last axis of length 2.  :func:`containment`,
:func:`entry_fractions` and :func:`cone_intervals` evaluate one footprint
per sensor at once.
"""

from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Any, ClassVar

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from mpsensor._validation import (
    as_float_array,
    check_instance,
    check_int,
    check_positive,
    check_rng,
    fail,
    is_number,
)

__all__ = [
    "FOOTPRINTS",
    "DiskFootprint",
    "Footprint",
    "FootprintKind",
    "cone_intervals",
    "containment",
    "entry_fractions",
    "footprint_from",
    "register_footprint",
]


class FootprintKind(StrEnum):
    """The footprints of :data:`FOOTPRINTS` (a scenario names one by this value)."""

    DISK = "disk"


def _points(name: str, value: ArrayLike) -> NDArray[np.float64]:
    """Finite points of shape (..., 2)."""
    p = as_float_array(name, value)
    if p.shape[-1:] != (2,):
        fail(name, "must be points of shape (..., 2)", f"array of shape {p.shape}")
    return p


def _distance(name: str, value: Any) -> float:
    """A real number >= 0, ``inf`` allowed."""
    x = float(value) if is_number(value) else math.nan
    if not x >= 0:  # (NaN fails)
        fail(name, "must be a real number >= 0", value)
    return x


class Footprint(ABC):
    """What a sensor sees around its position: the protocol of a footprint.

    A subclass is a frozen, validated record (its parameters are fields)
    that answers: is a point seen (:meth:`contains`); when does a target
    enter, or stay inside, on a straight step (:meth:`entry_fraction`,
    :meth:`inside_interval`); a uniform point of it (:meth:`sample`, false
    alarms); its coverage cone from b (:meth:`cone`, eq. 3.4-3.6); the
    C-target of a track (:meth:`grow`, Def. 3.7, Fig. 3.2); the footprint
    shrunk by d (:meth:`inset`); its drawing (:meth:`patch`) and bounding
    radius (:attr:`max_reach`).  Register it with :func:`register_footprint`;
    its ``kind`` names it in :data:`FOOTPRINTS`.
    """

    kind: ClassVar[str]

    @property
    @abstractmethod
    def max_reach(self) -> float:
        """Largest distance from the sensor's position to a seen point, metres
        (bounding boxes, broad-phase searches)."""

    @abstractmethod
    def contains(self, centre: ArrayLike, points: ArrayLike, *, rtol: float = 0.0) -> np.ndarray:
        """Whether each point is seen by the sensor at ``centre`` (closed region).

        Parameters
        ----------
        centre : array_like, shape (..., 2)
            Sensor position(s), metres.
        points : array_like, shape (..., 2)
            Points, broadcast against ``centre``, metres.
        rtol : float
            Relative growth of the region (>= 0), so that points on the
            boundary computed in floating point count as on it.

        Returns
        -------
        ndarray of bool, shape (...)
        """

    @abstractmethod
    def entry_fraction(self, d0: ArrayLike, d1: ArrayLike) -> np.ndarray:
        """First fraction of a straight step at which the target enters.

        Parameters
        ----------
        d0, d1 : array_like, shape (..., 2)
            Target position relative to the sensor at the start and at the
            end of the step (both moving linearly), metres.

        Returns
        -------
        ndarray, shape (...)
            ``s`` in [0, 1] at which the relative position first reaches the
            boundary from outside; NaN where it starts inside (or on) the
            boundary or never reaches it.
        """

    @abstractmethod
    def inside_interval(self, d0: ArrayLike, d1: ArrayLike) -> tuple[float, float] | None:
        """The sub-interval of ``s`` in [0, 1] where the target is strictly inside.

        Parameters
        ----------
        d0, d1 : array_like, shape (2,)
            Relative position at the start and end of one straight step, m.

        Returns
        -------
        (float, float) or None
            ``(s_in, s_out)``, or ``None`` when the target is never inside.
        """

    @abstractmethod
    def sample(self, centre: ArrayLike, n: int, rng: Any) -> np.ndarray:
        """``n`` independent uniform points, shape (n, 2), of the footprint at
        ``centre`` (shape (2,), metres); ``rng`` a numpy Generator, a seed or
        None."""

    @abstractmethod
    def cone(
        self, points: ArrayLike, centre: ArrayLike, normals: ArrayLike | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The directions from each point ``b`` that hit the footprint (eq. 3.4-3.6).

        Parameters
        ----------
        points : array_like, shape (..., 2)
            Observation points ``b`` (boundary points of S), metres.
        centre : array_like, shape (..., 2)
            Sensor position(s), broadcast against ``points``, metres.
        normals : array_like, shape (..., 2), optional
            Unit x-axis of the frame in which angles are measured (e.g. the
            inward normal at ``b``); default the world x-axis.

        Returns
        -------
        lo, hi : ndarray, shape (...)
            The cone as the angle interval ``[lo, hi]``, radians from the
            frame's x-axis, not wrapped (``lo`` may be < -pi, ``hi`` > pi);
            ``[-pi, pi]`` where ``b`` lies in the footprint.
        """

    @abstractmethod
    def grow(self, segment: ArrayLike, *, quad_segs: int = 8) -> shapely.Polygon:
        """Configurations that see a point of ``segment``: its C-target (Def. 3.7).

        Parameters
        ----------
        segment : array_like, shape (2, 2)
            The track's chord in S, metres (two equal points: a point).
        quad_segs : int
            Segments per quarter circle of curved boundaries (>= 1).

        Returns
        -------
        shapely.Polygon
            Inscribed polygon (vertices on the exact boundary).
        """

    @abstractmethod
    def inset(self, distance: float) -> Footprint | None:
        """The footprint shrunk by ``distance``: the points at least ``distance``
        inside it (its erosion by the disk of that radius).

        Parameters
        ----------
        distance : float
            Metres, >= 0 (``inf`` allowed: nothing is left).

        Returns
        -------
        Footprint or None
            ``None`` when nothing (of positive size) is left.
        """

    @abstractmethod
    def patch(self, centre: ArrayLike, **style: Any) -> Any:
        """A matplotlib patch (``matplotlib.patches.Patch``) of the footprint at
        ``centre`` (shape (2,), metres); ``style`` goes to the patch (``fc``,
        ``ec``, ``lw``, ...)."""

    @classmethod
    def _containment(cls, footprints: Sequence[Footprint], centres, points, rtol) -> np.ndarray:
        """:meth:`contains` of ``footprints[a]`` on row ``a`` (axis -2)."""
        c, p = np.broadcast_arrays(centres, points)
        rows = [f.contains(c[..., a, :], p[..., a, :], rtol=rtol) for a, f in enumerate(footprints)]
        return np.stack(rows, axis=-1)

    @classmethod
    def _entry_fractions(cls, footprints: Sequence[Footprint], d0, d1) -> np.ndarray:
        """:meth:`entry_fraction` of ``footprints[a]`` on row ``a`` (axis -2)."""
        d0, d1 = np.broadcast_arrays(d0, d1)
        rows = [f.entry_fraction(d0[..., a, :], d1[..., a, :]) for a, f in enumerate(footprints)]
        return np.stack(rows, axis=-1)

    @classmethod
    def _cone_intervals(cls, footprints: Sequence[Footprint], points, centres, normals):
        """:meth:`cone` of ``footprints[a]`` on column ``a`` (axis -2 of centres)."""
        shape = np.broadcast_shapes(points.shape, centres.shape)
        b, p = np.broadcast_to(points, shape), np.broadcast_to(centres, shape)
        nrm = None if normals is None else np.broadcast_to(normals, shape)
        cones = [
            f.cone(b[..., a, :], p[..., a, :], None if nrm is None else nrm[..., a, :])
            for a, f in enumerate(footprints)
        ]
        return np.stack([c[0] for c in cones], axis=-1), np.stack([c[1] for c in cones], axis=-1)


def _disk_entry_fraction(d0: np.ndarray, d1: np.ndarray, r: Any) -> np.ndarray:
    """First s in [0, 1] with |d0 + s (d1 - d0)| = r from outside (NaN if none); d (..., 2)."""
    e = d1 - d0
    a = np.sum(e * e, axis=-1)
    b = np.sum(d0 * e, axis=-1)
    c = np.sum(d0 * d0, axis=-1) - r * r
    disc = b * b - a * c
    with np.errstate(invalid="ignore", divide="ignore"):
        s = (-b - np.sqrt(np.maximum(disc, 0.0))) / a
    ok = (c > 0) & (a > 0) & (disc >= 0) & (s >= 0) & (s <= 1)
    return np.where(ok, s, np.nan)


def _disk_cone(vx, vy, nx, ny, r, rtol: float) -> tuple[np.ndarray, np.ndarray]:
    """:meth:`DiskFootprint.cone` of ``r`` at ``(vx, vy)`` in the frame of x-axis ``(nx, ny)``."""
    vn = vx * nx + vy * ny
    vt = vy * nx - vx * ny
    d = np.sqrt(vn * vn + vt * vt)  # (hypot is ~15x slower here)
    inside = d <= r * (1.0 + rtol)
    phi = np.asarray(np.arctan2(vt, vn))  # (asarray: 0-d results stay arrays)
    with np.errstate(divide="ignore"):
        alpha = np.asarray(np.divide(r, d))
    np.minimum(alpha, 1.0, out=alpha)
    np.arcsin(alpha, out=alpha)
    lo = np.asarray(np.subtract(phi, alpha))
    hi = np.add(phi, alpha, out=phi)
    lo[inside] = -math.pi
    hi[inside] = math.pi
    return lo, hi


def _frame_parts(points, centres, normals):
    """``(vx, vy, nx, ny)`` of ``centres - points`` and the frame axis."""
    vx = centres[..., 0] - points[..., 0]
    vy = centres[..., 1] - points[..., 1]
    if normals is None:
        return vx, vy, 1.0, 0.0
    return vx, vy, normals[..., 0], normals[..., 1]


@dataclass(frozen=True)
class DiskFootprint(Footprint):
    """The closed disk :math:`D(p, r)` of the paper (sec. 2).

    Parameters
    ----------
    radius : float
        Sensing radius :math:`r` > 0, metres.

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        ``radius: must be > 0, got -1``.

    Examples
    --------
    >>> fp = DiskFootprint(1.0)
    >>> fp.contains([0.0, 0.0], [[1.0, 0.0], [0.8, 0.8]]).tolist()
    [True, False]
    >>> float(fp.entry_fraction([-2.0, 0.0], [2.0, 0.0]))
    0.25
    >>> fp.inside_interval([-2.0, 0.0], [2.0, 0.0])
    (0.25, 0.75)
    >>> round(fp.grow([[0.0, 0.0], [2.0, 0.0]], quad_segs=64).area, 3)  # 2 r l + pi r^2 = 7.142
    7.141
    """

    radius: float
    kind: ClassVar[str] = FootprintKind.DISK

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", check_positive("radius", self.radius))

    @property
    def max_reach(self) -> float:
        """The radius, metres."""
        return self.radius

    @property
    def area(self) -> float:
        """:math:`\\pi r^2`, square metres."""
        return math.pi * self.radius * self.radius

    def contains(self, centre: ArrayLike, points: ArrayLike, *, rtol: float = 0.0) -> np.ndarray:
        """``|points - centre| <= r (1 + rtol)`` (``numpy.hypot``); see
        :meth:`Footprint.contains`."""
        d = _points("points", points) - _points("centre", centre)
        rtol = check_positive("rtol", rtol, allow_zero=True)
        return np.hypot(d[..., 0], d[..., 1]) <= self.radius * (1 + rtol)

    def entry_fraction(self, d0: ArrayLike, d1: ArrayLike) -> np.ndarray:
        """Root of :math:`|d_0 + s (d_1 - d_0)| = r` from outside; see
        :meth:`Footprint.entry_fraction` (shapes (..., 2) -> (...))."""
        return _disk_entry_fraction(np.asarray(d0, float), np.asarray(d1, float), self.radius)

    def inside_interval(self, d0: ArrayLike, d1: ArrayLike) -> tuple[float, float] | None:
        """Where :math:`|d_0 + s (d_1 - d_0)| < r`; see :meth:`Footprint.inside_interval`."""
        d0 = np.asarray(d0, float)
        e = np.asarray(d1, float) - d0
        r = self.radius
        a = float(e @ e)
        b = float(d0 @ e)
        c = float(d0 @ d0) - r * r
        if a <= 0:
            return (0.0, 1.0) if c < 0 else None
        disc = b * b - a * c
        if disc <= 0:
            return None
        sq = math.sqrt(disc)
        lo, hi = (-b - sq) / a, (-b + sq) / a
        lo, hi = max(lo, 0.0), min(hi, 1.0)
        return (lo, hi) if lo < hi else None

    def sample(self, centre: ArrayLike, n: int, rng: Any) -> np.ndarray:
        """Uniform points: ``rho = r sqrt(u)``, ``phi = 2 pi v`` with the draws
        ``u, v`` of each point in that order; see :meth:`Footprint.sample`."""
        c = _points("centre", centre)
        if c.shape != (2,):
            fail("centre", "must be a point of shape (2,)", f"array of shape {c.shape}")
        n = check_int("n", n, minimum=0)
        gen = check_rng("rng", rng)
        out = np.empty((n, 2))
        for m in range(n):  # math, not numpy: the same bits as a scalar draw
            rho = self.radius * math.sqrt(float(gen.random()))
            phi = 2 * math.pi * float(gen.random())
            out[m] = c + rho * np.array([math.cos(phi), math.sin(phi)])
        return out

    def cone(
        self, points: ArrayLike, centre: ArrayLike, normals: ArrayLike | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """``phi -+ asin(r / |p - b|)`` with ``phi`` the direction of ``p - b``
        (eq. 3.4-3.6); ``[-pi, pi]`` where ``|p - b| <= r (1 + 1e-12)``.  See
        :meth:`Footprint.cone`."""
        b = _points("points", points)
        p = _points("centre", centre)
        nrm = None if normals is None else _points("normals", normals)
        return _disk_cone(*_frame_parts(b, p, nrm), self.radius, self.INSIDE_RTOL)

    #: Relative tolerance of "b inside the closed disk" in :meth:`cone` (as
    #: :data:`mpsensor.coverage.INSIDE_RTOL`).
    INSIDE_RTOL: ClassVar[float] = 1e-12

    def grow(self, segment: ArrayLike, *, quad_segs: int = 8) -> shapely.Polygon:
        """The pill (segment Minkowski-summed with the disk), shapely's round
        buffer; a disk when the two points are close (``numpy.allclose``).
        Area :math:`2 r \\ell + \\pi r^2` in the limit of many segments; the
        inscribed polygon misses at most :math:`r (1 - \\cos(\\pi / (4\\,
        \\mathrm{quad\\_segs})))` in depth.  See :meth:`Footprint.grow`."""
        seg = np.asarray(segment, dtype=float)
        quad_segs = check_int("quad_segs", quad_segs, minimum=1)
        if np.allclose(seg[0], seg[1]):
            return shapely.Point(seg[0]).buffer(self.radius, quad_segs=quad_segs)
        return shapely.LineString(seg).buffer(self.radius, quad_segs=quad_segs)

    def inset(self, distance: float) -> DiskFootprint | None:
        """The disk of radius ``r - distance`` (same class), or ``None`` when
        ``r - distance <= 0``; see :meth:`Footprint.inset`.

        Examples
        --------
        >>> DiskFootprint(2.0).inset(0.5)
        DiskFootprint(radius=1.5)
        >>> DiskFootprint(2.0).inset(2.0) is None
        True
        """
        d = _distance("distance", distance)
        r = self.radius - d
        return dataclasses.replace(self, radius=r) if r > 0 else None

    def patch(self, centre: ArrayLike, **style: Any) -> Any:
        """A :class:`matplotlib.patches.Circle`; see :meth:`Footprint.patch`."""
        from matplotlib.patches import Circle

        return Circle(centre, self.radius, **style)

    @classmethod
    def _containment(cls, footprints, centres, points, rtol):
        r = np.array([f.radius for f in footprints])
        d = points - centres
        return np.hypot(d[..., 0], d[..., 1]) <= r * (1 + rtol)

    @classmethod
    def _entry_fractions(cls, footprints, d0, d1):
        r = np.array([f.radius for f in footprints])
        return _disk_entry_fraction(d0, d1, r)

    @classmethod
    def _cone_intervals(cls, footprints, points, centres, normals):
        r = np.array([f.radius for f in footprints])
        return _disk_cone(*_frame_parts(points, centres, normals), r, cls.INSIDE_RTOL)


def _one_class(footprints: Sequence[Footprint]) -> type[Footprint]:
    for f in footprints:
        check_instance("footprints", f, Footprint, "a sequence of Footprint")
    kinds = {type(f) for f in footprints}
    return kinds.pop() if len(kinds) == 1 else Footprint


def containment(
    footprints: Sequence[Footprint],
    centres: ArrayLike,
    points: ArrayLike,
    *,
    rtol: float = 0.0,
) -> NDArray[np.bool_]:
    """:meth:`Footprint.contains` of one footprint per sensor.

    Parameters
    ----------
    footprints : sequence of Footprint, length N
    centres : array_like, shape (..., N, 2)
        Sensor ``a``'s position on row ``a``, metres.
    points : array_like, shape (..., N, 2)
        The points, broadcast against ``centres``, metres.
    rtol : float
        Relative growth of every footprint (>= 0).

    Returns
    -------
    ndarray of bool, shape (..., N)
        One vectorized call when the footprints are of one class (for disks,
        bit-identical to the per-footprint values).
    """
    c, p = _points("centres", centres), _points("points", points)
    rtol = check_positive("rtol", rtol, allow_zero=True)
    if not footprints:
        return np.empty(np.broadcast_shapes(c.shape, p.shape)[:-1], dtype=bool)
    return _one_class(footprints)._containment(footprints, c, p, rtol)


def entry_fractions(
    footprints: Sequence[Footprint], d0: ArrayLike, d1: ArrayLike
) -> NDArray[np.float64]:
    """:meth:`Footprint.entry_fraction` of one footprint per sensor.

    Parameters
    ----------
    footprints : sequence of Footprint, length N
    d0, d1 : array_like, shape (..., N, 2)
        Target relative to sensor ``a`` on row ``a``, at the start and end of
        a straight step, metres.

    Returns
    -------
    ndarray, shape (..., N)
    """
    d0, d1 = np.asarray(d0, float), np.asarray(d1, float)
    if not footprints:
        return np.empty(d0.shape[:-1])
    return _one_class(footprints)._entry_fractions(footprints, d0, d1)


def cone_intervals(
    footprints: Sequence[Footprint],
    points: ArrayLike,
    centres: ArrayLike,
    normals: ArrayLike | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:meth:`Footprint.cone` of one footprint per sensor.

    Parameters
    ----------
    footprints : sequence of Footprint, length N
    points : array_like, shape (..., 1, 2)
        Observation points, broadcast over the sensor axis, metres.
    centres : array_like, shape (..., N, 2)
        Sensor positions, metres.
    normals : array_like, shape (..., 1, 2), optional
        Frame x-axes (as ``points``).

    Returns
    -------
    lo, hi : ndarray, shape (..., N)
    """
    b = np.asarray(points, float)
    p = np.asarray(centres, float)
    nrm = None if normals is None else np.asarray(normals, float)
    if not footprints:
        shape = np.broadcast_shapes(b.shape, p.shape)[:-1]
        return np.empty(shape), np.empty(shape)
    return _one_class(footprints)._cone_intervals(footprints, b, p, nrm)


#: Footprint classes by kind (:class:`FootprintKind` value or a registered name).
FOOTPRINTS: dict[str, type[Footprint]] = {FootprintKind.DISK: DiskFootprint}


def register_footprint(
    kind: str, cls: type[Footprint] | None = None
) -> Callable[[type[Footprint]], type[Footprint]] | type[Footprint]:
    """Register a footprint class under ``kind`` (also usable as a decorator).

    Parameters
    ----------
    kind : str
        Its name (a :class:`FootprintKind` value, or a new one); the class's
        ``kind`` attribute is set to it.
    cls : type, optional
        A subclass of :class:`Footprint`; omitted: returns a decorator.

    Returns
    -------
    type or callable
        ``cls`` (or the decorator); an :class:`~mpsensor.errors.InvalidArgumentError`
        when ``kind`` is taken by another class or ``cls`` is no footprint.

    Examples
    --------
    >>> @register_footprint("ring-example")
    ... @dataclass(frozen=True)
    ... class Ring(DiskFootprint):
    ...     '''A disk drawn as a ring.'''
    >>> type(footprint_from("ring-example", radius=2.0)).__name__
    'Ring'
    >>> del FOOTPRINTS["ring-example"]
    """
    if not isinstance(kind, str) or not kind:
        fail("kind", "must be a non-empty string", kind)

    def add(c: type[Footprint]) -> type[Footprint]:
        if not (isinstance(c, type) and issubclass(c, Footprint)):
            fail("cls", "must be a subclass of Footprint", c)
        old = FOOTPRINTS.get(kind)
        if old is not None and old is not c:
            fail("kind", f"is already registered ({old.__name__})", kind)
        c.kind = kind
        FOOTPRINTS[kind] = c
        return c

    return add if cls is None else add(cls)


def footprint_from(kind: str, **params: Any) -> Footprint:
    """Build a registered footprint by name.

    Parameters
    ----------
    kind : str
        A key of :data:`FOOTPRINTS` (``"disk"``).
    **params
        The footprint's fields (``radius`` for a disk).

    Returns
    -------
    Footprint

    Examples
    --------
    >>> footprint_from("disk", radius=1.5)
    DiskFootprint(radius=1.5)
    """
    cls = FOOTPRINTS.get(kind) if isinstance(kind, str) else None
    if cls is None:
        fail("kind", f"must be one of {', '.join(repr(str(k)) for k in FOOTPRINTS)}", kind)
    return cls(**params)
