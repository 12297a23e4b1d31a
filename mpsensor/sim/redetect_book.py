"""Per-game state of the re-detection rule (``[game] redetect``): :class:`RedetectBook`.

One :class:`RedetectBook` per game, ``GameState.redetect_book``, created
with the game and written only by :mod:`mpsensor.sim.redetect`,
:mod:`mpsensor.sim.redetect_seen` and :mod:`mpsensor.sim.search`.  It
holds what those rules remember from one re-plan tick to the next; nothing
in it is the truth.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["RedetectBook", "SearchHypotheses"]


@dataclass
class RedetectBook:
    """What the re-detection rules of one game remember between ticks.

    Attributes
    ----------
    defer : dict
        Partially observed track -> ``(leave, sensor)``: when its deferred
        round may start (s, game time) and the sensor chosen for it
        (:func:`mpsensor.sim.redetect.defer`).
    hold : dict
        Sensor -> until when it waits at a sweep's goal, s (game time).
    sent : dict
        Seen-once track -> list of ``(sensor, at, goal)``: its sweeps (the
        time each was sent for, s; the goal, shape (2,), m).
    search : SearchHypotheses or None
        The search's hypotheses of targets not yet seen (:mod:`mpsensor.sim.search`).
    steps : list
        ``(time, positions)`` of the sensors (shape (N, 2), m) at every step end
        since the search's last update.
    """

    defer: dict[int, tuple[float, int]] = field(default_factory=dict)
    hold: dict[int, float] = field(default_factory=dict)
    sent: dict[int, list[tuple[int, float, np.ndarray]]] = field(default_factory=dict)
    search: SearchHypotheses | None = None
    steps: list[tuple[float, np.ndarray]] = field(default_factory=list)


@dataclass
class SearchHypotheses:
    """Straight-line hypotheses of targets not yet seen (:mod:`mpsensor.sim.search`).

    Line ``h`` enters S at time ``t_enter[h]`` (s) at ``start[h]`` (m) with
    velocity ``velocity[h]`` (m/s); ``weight[h]`` its prior (1) times
    :math:`(1 - p)` per silent disk entry (0: it explains a detection);
    ``inside[h, i]`` whether it was inside sensor ``i``'s disk at the last
    update.

    Attributes
    ----------
    t_enter : ndarray, shape (H,)
    start : ndarray, shape (H, 2)
    velocity : ndarray, shape (H, 2)
    weight : ndarray, shape (H,)
    inside : ndarray, shape (H, N), bool
    updated : float
        Time of the last update, s.
    spawned : float
        The latest entry time spawned, s.
    reports : int
        Detections of the network's list already applied.
    """

    t_enter: np.ndarray
    start: np.ndarray
    velocity: np.ndarray
    weight: np.ndarray
    inside: np.ndarray
    updated: float
    spawned: float
    reports: int = 0
