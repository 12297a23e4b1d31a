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

__all__ = ["RedetectBook"]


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
    patrol : dict
        Sensor -> ``(centre, leg)``: the post its search patrol is about
        (shape (2,), m) and the index of the patrol's next leg
        (:mod:`mpsensor.sim.search`).
    """

    defer: dict[int, tuple[float, int]] = field(default_factory=dict)
    hold: dict[int, float] = field(default_factory=dict)
    sent: dict[int, list[tuple[int, float, np.ndarray]]] = field(default_factory=dict)
    patrol: dict[int, tuple[np.ndarray, int]] = field(default_factory=dict)
