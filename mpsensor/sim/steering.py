"""Steering a target during a game: the run-time seam of reactive targets (layer 3).

:func:`steer_target` gives a target a new straight leg from now on (a
reactive evader's rule, a learning agent's action).  The target's game
motion (:attr:`TargetState.motion <mpsensor.sim.agents.TargetState>`)
becomes a :class:`~mpsensor.scenario.steered.Steered` on the first steer,
its exit time is recomputed, and the engine, which asks only the game's
motion for positions and course changes, plays the new leg with exact
entry times.  Steer between steps (:meth:`GameRun.step
<mpsensor.sim.stepping.GameRun.step>`), at the game's time ``game.time``:
the step that follows plays the new leg.
"""

from __future__ import annotations

import math

from mpsensor._validation import fail
from mpsensor.scenario.steered import Steered
from mpsensor.sim.records import TargetMode
from mpsensor.sim.state import GameState

__all__ = ["steer_target"]


def steer_target(game: GameState, target: int, heading: float, speed: float) -> bool:
    """Send ``target`` of ``game`` straight at ``heading`` and ``speed`` from now on.

    Parameters
    ----------
    game : GameState
        The running game (between steps).
    target : int
        0-based index of the target.
    heading : float
        rad.
    speed : float
        m/s, > 0.

    Returns
    -------
    bool
        False (and nothing changes) when the target is not in the game now
        (not yet entered, captured or gone); True when it was steered.
    """
    n = len(game.targets)
    if isinstance(target, bool) or not isinstance(target, int) or not 0 <= target < n:
        fail("target", f"must be an int in [0, {n - 1}]", target)
    for name, value in (("heading", heading), ("speed", speed)):
        if not isinstance(value, int | float) or not math.isfinite(value):
            fail(name, "must be a finite number", value)
    if speed <= 0:
        fail("speed", "must be > 0", speed)
    tg = game.targets[target]
    if tg.mode in (TargetMode.CAPTURED, TargetMode.ESCAPED) or not game.in_game(target, game.time):
        return False
    if not isinstance(tg.motion, Steered):
        tg.motion = Steered(tg.motion)
    tg.motion.steer(game.time, float(heading), float(speed), game.side)
    tg.t_exit = max(tg.motion.exit_time(game.side), game.time)
    return True
