"""What the cross-object checks read of a scenario's records, as Protocols.

:mod:`mpsensor.scenario.checks` sits below :mod:`mpsensor.scenario.records`
(the records call the checks), so it annotates its arguments with these
structural types (read-only properties, which the frozen records satisfy)
instead of importing the records.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import Polygon

from mpsensor._validation import Point

__all__ = ["ObstacleLike", "PlatformLike", "SensorLike", "TargetLike"]


@runtime_checkable
class ObstacleLike(Protocol):
    """A convex obstacle: its vertices, shape (n, 2), m, and its polygon."""

    @property
    def name(self) -> str: ...

    @property
    def array(self) -> NDArray[np.float64]: ...

    @property
    def polygon(self) -> Polygon: ...


@runtime_checkable
class PlatformLike(Protocol):
    """A sensor's platform: its circumradius, m, and its outline placed at a pose."""

    @property
    def circumradius(self) -> float: ...

    def placed(self, position: ArrayLike, heading: ArrayLike) -> NDArray[np.float64]: ...


@runtime_checkable
class SensorLike(Protocol):
    """A sensor: name, position (m), heading (rad), radius (m), platform, v_max (m/s)."""

    @property
    def name(self) -> str: ...

    @property
    def position(self) -> Point: ...

    @property
    def heading(self) -> float: ...

    @property
    def radius(self) -> float: ...

    @property
    def platform(self) -> PlatformLike | None: ...

    @property
    def v_max(self) -> float: ...


@runtime_checkable
class TargetLike(Protocol):
    """A target: name, entry point or start (m), origin, heading (rad), speed (m/s), t0 (s)."""

    @property
    def name(self) -> str: ...

    @property
    def entry_point(self) -> Point | None: ...

    @property
    def start(self) -> Point | None: ...

    @property
    def origin(self) -> NDArray[np.float64]: ...

    @property
    def heading(self) -> float: ...

    @property
    def speed(self) -> float: ...

    @property
    def t0(self) -> float: ...
