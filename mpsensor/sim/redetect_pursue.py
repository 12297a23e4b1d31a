r"""Late pursuit of a partially observed track (``[game] late_pursuit``): before the k-th detection.

Under the entry model with ``p_detect < 1`` a track often gets its second
detection late: in Scenario 2 target 1 is in S for 12.26 s, and a missed
round or sweep leaves its second detection seconds before it leaves S.  The
paper pursues at the ``k``-th detection only (Alg. 1), so such a track waits
for a third that cannot come in time, and its target escapes although two
detections (without noise) fix its line.  Unless ``[game] late_pursuit =
false`` (on by default since session 37; the re-detection rule active,
:func:`mpsensor.sim.redetect.active`)
at every re-plan tick, before the sweeps, for every live partially observed
track without a pursuer (by id):

1. ``t_exit``: when its prediction leaves S
   (:meth:`~mpsensor.sim.planner.Planner.remaining_track`).
2. ``T``: the least interception time of the mobile detection-mode sensors
   not on their way to another deployment whose ``v_max`` exceeds the
   track's speed (:meth:`~mpsensor.sim.planner.Planner.plan_interception`,
   as for a fully observed track), s.
3. ``tau``: the earliest entry that could give the next detection: the first
   planned entry of its round (:func:`mpsensor.sim.redetect.first_entry`)
   or, if earlier, the sweep :func:`mpsensor.sim.redetect.plan_sweep` would
   send (its ``at``); ``inf`` if there is neither.
4. If ``now + T <= t_exit < tau + T`` (a capture is possible now, and one that
   starts at the next detection, even if it comes at the earliest entry and
   draws a hit, and takes as long, comes after the exit), the best sensor
   pursues the track now (logged ``"pursue"``, the detail ending
   ``"(late pursuit: ...)"``).

No value is fitted: the comparison uses the game's own plans.  A pursuit of a
mixed track (two detections of different targets) is given up by the
pursuit timeout (``pursuit_timeout``) as any other.  With ``p_detect = 1``,
with the scan model, or with ``redetect = false`` it never acts.
"""

from __future__ import annotations

import dataclasses
import math

from mpsensor.sim.records import SensorMode, TargetMode
from mpsensor.sim.state import GameState

__all__ = ["LATE_DETAIL", "late_pursuits"]

#: The detail of a late pursuit's ``"pursue"`` event ends with this (before the numbers).
LATE_DETAIL = "late pursuit"


def _exit_time(game: GameState, track: int) -> float:
    """When a track's prediction leaves S, s (game time); ``-inf`` if it has no estimate."""
    est = game.estimate(track)
    remaining = game.planner.remaining_track(track)
    if est is None or remaining is None or not est.speed > 0:
        return -math.inf
    u = est.velocity / est.speed
    return game.time + float((remaining[1] - est.position_at(game.time)) @ u) / est.speed


def _best_pursuit(game: GameState, track: int):
    """(duration s, sensor, plan) of the fastest interception of a track, or None."""
    est = game.estimate(track)
    if est is None:
        return None
    best = None
    for i in game.sensor_indices(mode=SensorMode.DETECTION, mobile=True):
        if game.deployed_for[i] not in (None, track) and game.is_moving(i):
            continue
        if not game.scenario.sensors[i].v_max > est.speed:
            continue
        plan = game.planner.plan_interception(i, track)
        if plan is None or not plan.status.ok or not math.isfinite(plan.time):
            continue
        if best is None or plan.time < best[0]:
            best = (float(plan.time), i, plan)
    return best


def late_pursuits(game: GameState) -> list[int]:
    """Apply the rule now (module docstring) on a re-plan tick.

    Returns
    -------
    list of int
        The sensors sent to pursue.
    """
    from mpsensor.sim.redetect import first_entry, plan_sweep  # redetect calls this module

    sent = []
    for tid, rec in sorted(game.live_tracks.items()):
        if rec.mode is not TargetMode.PARTIALLY_OBSERVED or rec.pursuer is not None:
            continue
        t_exit = _exit_time(game, tid)
        if not math.isfinite(t_exit):
            continue
        best = _best_pursuit(game, tid)
        if best is None or not game.time + best[0] <= t_exit + 1e-9:
            continue
        tau = first_entry(game, tid)
        if tau + best[0] >= t_exit:  # the round is too late: is a sweep earlier?
            sweep = plan_sweep(game, tid)
            if sweep is not None:
                tau = min(tau, sweep.at)
        if not tau + best[0] > t_exit:
            continue
        sensor, plan = best[1], best[2]
        if game.pursue(sensor, tid, plan):
            e = game.events[-1]  # the "pursue" event just logged: say why
            note = (
                f" ({LATE_DETAIL}: exit at {t_exit:.4g} s, next entry at {tau:.4g} s"
                f" + pursuit {best[0]:.4g} s = {tau + best[0]:.4g} s)"
            )
            game.events[-1] = dataclasses.replace(e, detail=e.detail + note)
            sent.append(sensor)
    return sent
