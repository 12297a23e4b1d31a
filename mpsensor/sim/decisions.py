"""The decisions of a game (:class:`Decisions`): the policy called for its tracks.

A track with a new distinct detection time is decided on (Alg. 1): a fully
observed one gets a pursuer or waits (pending), a partially observed one
an observation round.  At step ends pursuers re-plan their interception,
pursuits whose target is not where its track says are given up, and the
pending decisions are retried (:meth:`Decisions.replan`).
"""

from __future__ import annotations

import math

from mpsensor.sim.guidance import early_replan, follow_plan
from mpsensor.sim.policies import Policy
from mpsensor.sim.records import PathKind, SensorMode, TargetMode
from mpsensor.sim.state import GameState

__all__ = ["Decisions"]


class Decisions:
    """The policy's decisions in a game.

    Parameters
    ----------
    game : GameState
    policy : Policy

    Attributes
    ----------
    pending : set of int
        Fully observed tracks waiting for a pursuer.
    """

    def __init__(self, game: GameState, policy: Policy) -> None:
        self.g = game
        self.cfg = game.config
        self.policy = policy
        self.pending: set[int] = set()
        self.pending_tick = -math.inf

    def decide(self, tracks: list[int]) -> None:
        """The decisions of tracks with a new distinct detection time (Alg. 1)."""
        g = self.g
        for tid in tracks:
            rec = g.live_tracks.get(tid)
            if rec is None:
                continue
            if rec.mode is TargetMode.FULLY_OBSERVED:
                if rec.pursuer is None and not self.policy.on_fully_observed(g, tid):
                    self.pending.add(tid)
            elif rec.mode is TargetMode.PARTIALLY_OBSERVED:
                self.policy.on_partially_observed(g, tid)

    def replan(self, t: float) -> None:
        """Pursuers watch their track and re-plan every ``replan_interval`` (with a
        ``[game] fallback``, also earlier: :func:`~mpsensor.sim.guidance.early_replan`);
        a pursuit whose target is not where its track says for ``pursuit_timeout``
        is given up (the track is dropped); pending decisions are retried."""
        g, cfg = self.g, self.cfg
        for i, s in enumerate(g.sensors):
            if s.mode != SensorMode.PURSUIT or s.pursuing is None:
                continue
            if t - s.last_plan + 1e-9 < cfg.replan_interval and not early_replan(g, i, t):
                continue
            s.last_plan = t
            tid = s.pursuing
            rec = g.live_tracks.get(tid)
            if rec is None:
                continue
            known = g.planner.watch(i, tid)
            if rec.missed_since is not None and t - rec.missed_since + 1e-9 >= cfg.pursuit_timeout:
                g.counts["lost"] += 1
                why = f"its pursuer saw nothing where it said for {t - rec.missed_since:.3g} s"
                self.decide(g.drop_track(tid, why))
                continue
            plan = g.planner.plan_interception(i, tid, known)
            follow_plan(g, i, plan, PathKind.REPLAN, keep=True)
        on_replan = getattr(self.policy, "on_replan", None)
        if on_replan is not None:
            on_replan(g)  # the policy's own re-plans (re-detection sweeps)
        if not (self.pending or g.interrupted):
            return
        if t - self.pending_tick + 1e-9 < cfg.replan_interval:
            return
        self.pending_tick = t
        for tid in sorted(g.interrupted):
            g.interrupted.discard(tid)
            rec = g.live_tracks.get(tid)
            if (
                rec is not None
                and rec.mode is TargetMode.PARTIALLY_OBSERVED
                and tid not in g.deployed_for
            ):
                self.policy.on_partially_observed(g, tid)
        for tid in sorted(self.pending):
            rec = g.live_tracks.get(tid)
            if rec is None or rec.pursuer is not None or rec.mode is not TargetMode.FULLY_OBSERVED:
                self.pending.discard(tid)
            elif self.policy.on_fully_observed(g, tid):
                self.pending.discard(tid)
