"""Reactive evaders in a running game: what each sees, and its steering (layer 3).

:class:`Evasion` is called by :meth:`GameRun.step
<mpsensor.sim.stepping.GameRun.step>` at the start of every step (at the
step's first time, before its events): for every target whose motion model
is :class:`~mpsensor.scenario.evade.Evade` and that is in the game, it
builds the :class:`~mpsensor.scenario.evade.EvaderView` of the truth (its
position, heading and speed on the game's motion; the true positions of the
mobile sensors within its sensing radius, never the network's estimates),
asks the rule (:meth:`Evade.decide <mpsensor.scenario.evade.Evade.decide>`)
and steers it (:func:`~mpsensor.sim.steering.steer_target`): the step that
follows plays the new straight leg, with exact entry times.  Each turn is
logged as a ``bounce`` (detail ``"evasive turn"``), as every course change
of a target is; with ``association = "truth"`` the oracle restarts the
target's track there, as at a bounce (the associator is not told).  A game without
evaders makes no :class:`Evasion` (:meth:`Evasion.of` is None) and plays
exactly as before.
"""

from __future__ import annotations

import math

import numpy as np

from mpsensor.scenario import AssociationMode
from mpsensor.scenario.evade import Evade, EvaderView
from mpsensor.scenario.steered import Steered
from mpsensor.sim.decisions import Decisions
from mpsensor.sim.records import EventKind
from mpsensor.sim.state import GameState
from mpsensor.sim.steering import steer_target

__all__ = ["Evasion"]


class Evasion:
    """The reactive targets of one game and the mobile sensors they flee.

    Parameters
    ----------
    game : GameState

    Attributes
    ----------
    evaders : tuple of int
        Indices of the targets with motion ``"evade"``.
    mobile : ndarray of int, shape (k,)
        Indices of the sensors with ``v_max > 0`` (the pursuers an evader sees).
    changes : int
        Course changes made so far.
    """

    def __init__(self, game: GameState) -> None:
        sc = game.scenario
        self.evaders = tuple(j for j, t in enumerate(sc.targets) if isinstance(t.trajectory, Evade))
        self.mobile = np.array([i for i, s in enumerate(sc.sensors) if s.v_max > 0], dtype=int)
        self.changes = 0

    @classmethod
    def of(cls, game: GameState) -> Evasion | None:
        """The :class:`Evasion` of ``game``, or None when it has no evader."""
        out = cls(game)
        return out if out.evaders else None

    def view(self, game: GameState, target: int) -> EvaderView:
        """What ``target`` sees now (``game.time``): :class:`EvaderView`."""
        t, side = game.time, game.side
        motion = game.targets[target].motion
        position = np.asarray(motion.position(t, side), dtype=float)
        v = np.asarray(motion.velocity(t, side), dtype=float)
        rule: Evade = game.scenario.targets[target].trajectory
        last = rule.t0
        if isinstance(motion, Steered) and motion.times:
            last = motion.times[-1]
        if len(self.mobile):
            sensors = np.array([game.pose(int(i))[:2] for i in self.mobile])
            seen = sensors[rule.sees(position, sensors)]
        else:
            seen = np.zeros((0, 2))
        heading = math.atan2(v[1], v[0])
        return EvaderView(t, position, heading, float(math.hypot(*v)), last, seen)

    def react(self, game: GameState, decisions: Decisions | None = None) -> int:
        """Let every evader in the game decide now and steer it; the number steered.

        ``decisions`` (the game's) takes the re-plans of a track restarted by
        the ground-truth oracle (``association = "truth"``).
        """
        n = 0
        for j in self.evaders:
            if not game.in_game(j, game.time):
                continue
            rule: Evade = game.scenario.targets[j].trajectory
            course = rule.decide(self.view(game, j), game.side)
            if course is not None and steer_target(game, j, course.heading, course.speed):
                self._turned(game, j, decisions)
                n += 1
        self.changes += n
        return n

    @staticmethod
    def _turned(game: GameState, j: int, decisions: Decisions | None) -> None:
        """Log target ``j``'s turn now (a ``bounce``); the oracle restarts its track."""
        p = game.target_position(j)
        truth = game.config.association is AssociationMode.TRUTH
        detail = "evasive turn" + ("; track restarted (ground truth)" if truth else "")
        game.log(EventKind.BOUNCE, (float(p[0]), float(p[1])), None, j, detail)
        game.targets[j].restarts += 1
        if truth and decisions is not None:
            decisions.decide(game.restart_track(j))
