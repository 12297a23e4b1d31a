"""The journal of a game (:class:`Journal`): its event log and the paths its sensors followed.

The state writes into it as it acts (:meth:`GameState.log
<mpsensor.sim.state.GameState.log>`, :meth:`~mpsensor.sim.state.GameState.follow`,
:meth:`~mpsensor.sim.state.GameState.stop`); the recorder
(:mod:`mpsensor.sim.recorder`) reads it for the result.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mpsensor.sim.records import Event, PathKind, PlannedPath

__all__ = ["Journal"]


class Journal:
    """What a game logged: its events and its planned paths.

    Attributes
    ----------
    events : list of Event
        In the order they were logged.
    """

    def __init__(self) -> None:
        self.events: list[Event] = []
        # planned paths: [time, sensor, kind, waypoints, end], and each sensor's open one
        self._paths: list[list[Any]] = []
        self._open: dict[int, int] = {}

    def open_path(
        self, t: float, sensor: int, kind: PathKind, waypoints: np.ndarray, end: float
    ) -> None:
        """A sensor starts along ``waypoints`` (shape (P, 2), m) at ``t`` until ``end``, s."""
        self._open[sensor] = len(self._paths)
        self._paths.append([t, sensor, kind, waypoints, end])

    def close_path(self, sensor: int, t: float) -> None:
        """A sensor's open path ends at ``t`` (s) at the latest."""
        idx = self._open.pop(sensor, None)
        if idx is not None:
            self._paths[idx][4] = min(self._paths[idx][4], t)

    def planned_paths(self, end_time: float) -> tuple[PlannedPath, ...]:
        """Every path followed, in the order they started, for a game that
        ended at ``end_time`` (s)."""
        return tuple(
            PlannedPath(t, i, kind, wps, min(end, end_time)) for t, i, kind, wps, end in self._paths
        )
