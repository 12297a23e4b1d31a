"""Decision rules of the game: the :class:`Policy` protocol, :class:`PaperPolicy`
(Algorithm 1, the default) and :class:`StaticPolicy` (Scenario 1).

The engine calls a policy at the time of the detection that triggers a
decision; the policy acts on the :class:`~mpsensor.sim.state.GameState`
through its public methods (``plan_detection``, ``plan_interception``,
``deploy``, ``pursue``, ...).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol, runtime_checkable

from mpsensor.channel import ChannelResult, PursuitPlan
from mpsensor.sim.records import PathKind, SensorMode
from mpsensor.sim.state import GameState

__all__ = ["PaperPolicy", "Policy", "StaticPolicy"]


@runtime_checkable
class Policy(Protocol):
    """Decision rules of a game; the simulator calls them, they act on the
    :class:`GameState` (``deploy``, ``pursue`` and the planning helpers).

    Methods
    -------
    on_partially_observed(game, target)
        A new detection at a new time made ``target`` partially observed
        (``k_partial <= l < k``, ``l >= 2``); its track has just been fitted.
    on_fully_observed(game, target) -> bool
        ``target`` is fully observed and has no pursuer (called at its k-th
        detection and again at every re-plan tick until it gets one).
        Return True if a pursuer was assigned.
    on_coverage_update(game)
        A coverage update tick (only when ``coverage_update_interval`` is set).
    """

    def on_partially_observed(self, game: GameState, target: int) -> None: ...

    def on_fully_observed(self, game: GameState, target: int) -> bool: ...

    def on_coverage_update(self, game: GameState) -> None: ...


def _assign_pursuer(game: GameState, target: int, candidates: Sequence[int]) -> bool:
    """Plan an interception for every candidate; the least capture time wins."""
    est = game.estimate(target)
    if est is None:
        return False
    best: tuple[float, int, PursuitPlan] | None = None
    for i in candidates:
        s = game.scenario.sensors[i]
        if not s.v_max > est.speed:
            continue
        plan = game.plan_interception(i, target)
        if plan is None or not plan.status.ok or not math.isfinite(plan.time):
            continue
        if best is None or plan.time < best[0]:
            best = (plan.time, i, plan)
    if best is None:
        return False
    return game.pursue(best[1], target, best[2])


class PaperPolicy:
    """Algorithm 1 of the paper (the default policy).

    - Partially observed track: every detection-mode mobile sensor that has
      not detected the target and is not already deployed plans its
      detection channel (:func:`mpsensor.channel.plan_detection`, with the
      C-targets of every partially observed track, each grown around the
      part of its estimated chord still ahead of the target); the greatest ``reward``
      is deployed (ties: lower cost, then lower index).  Channels that do not
      move the sensor, and failed plans, are not candidates.
    - Fully observed track: every mobile sensor not in pursuit that is
      faster than the estimated target plans an interception
      (:func:`mpsensor.channel.plan_interception`); the least time wins.
    - Coverage update: the idle (not deployed) mobile detection-mode sensor
      whose best cell (plan_detection without tracks) gives the largest
      :math:`P_S^k` gain moves there (nothing if no gain is positive).
    """

    name = "paper"

    def on_partially_observed(self, game: GameState, target: int) -> None:
        tracks = game.partial_tracks()
        best: tuple[float, float, int, ChannelResult] | None = None
        for i in game.sensor_indices(mode=SensorMode.DETECTION, mobile=True):
            if game.has_detected(i, target) or game.deployed_for[i] is not None:
                continue
            ch = game.plan_detection(i, tracks)
            if ch is None or not ch.status.ok or len(ch.cells) < 2:
                continue
            if not math.isfinite(ch.reward):
                continue
            key = (-ch.reward, ch.cost, i)
            if best is None or key < best[:3]:
                best = (*key, ch)
        if best is not None:
            game.deploy(best[2], target, best[3], kind=PathKind.DEPLOY)

    def on_fully_observed(self, game: GameState, target: int) -> bool:
        return _assign_pursuer(
            game, target, game.sensor_indices(mode=SensorMode.DETECTION, mobile=True)
        )

    def on_coverage_update(self, game: GameState) -> None:
        best: tuple[float, int, ChannelResult] | None = None
        for i in game.sensor_indices(mode=SensorMode.DETECTION, mobile=True):
            if game.deployed_for[i] is not None or game.is_moving(i):
                continue
            ch = game.plan_detection(i, ())
            if ch is None or not ch.status.ok or len(ch.cells) < 2:
                continue
            gain = float(ch.gain[ch.goal_cell]) if ch.gain is not None else math.nan
            if not gain > 1e-12:
                continue
            if best is None or (-gain, i) < (-best[0], best[1]):
                best = (gain, i, ch)
        if best is not None:
            game.deploy(best[1], None, best[2], kind=PathKind.UPDATE, detail=f"gain {best[0]:.6g}")


class StaticPolicy:
    """Scenario 1: sensors with ``v_max = 0`` never move; only mobile sensors
    pursue (least interception time); no detection deployments and no
    coverage updates."""

    name = "static"

    def on_partially_observed(self, game: GameState, target: int) -> None:
        return None

    def on_fully_observed(self, game: GameState, target: int) -> bool:
        return _assign_pursuer(
            game, target, game.sensor_indices(mode=SensorMode.DETECTION, mobile=True)
        )

    def on_coverage_update(self, game: GameState) -> None:
        return None
