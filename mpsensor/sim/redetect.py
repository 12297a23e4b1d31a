r"""Re-detection of what the network missed (``[game] redetect``): a policy's sweep rule.

Under the entry model with ``p_detect < 1`` a planned disk entry can come
without a detection, and Alg. 1 plans each observation round once: a
partially observed track whose expected detection did not come is never
observed again unless its target happens to enter another disk.  With
``config.redetect`` the faithful and the reward policy
(:mod:`mpsensor.sim.policies`) apply this rule at every re-plan tick (the
step ends at which a multiple of ``replan_interval`` is passed):

1. **Which tracks.**  Every live partially observed track (by id) with an
   estimate, still inside S by its estimate
   (:meth:`~mpsensor.sim.planner.Planner.remaining_track`), and **no
   planned entry ahead**: the remaining predicted path (from the prediction
   now to the exit from S) enters the footprint, shrunk by the tracker's
   gate (:meth:`~mpsensor.footprint.Footprint.inset`), of none of its
   planned observers (the detection-mode sensors deployed for it since its
   last detection, :func:`planned_sensors`), each moving along the path it
   follows (on the game's ``dt`` grid), then at rest.  So the track's round
   failed or will: its planned entry came (the prediction is deeper than
   the gate inside the disk) without a detection, its round's goal lies
   where the predicted path does not pass, or no sensor was deployed.
   Entries into other sensors' footprints do not count (a sweep is no
   reason to wait for them).
2. **The sweep.**  Candidates: the mobile detection-mode sensors not on
   their way to another deployment (a sensor already deployed for the track
   may be re-routed; any sensor may detect a target again at a new entry:
   none is excluded for having detected it).  For each, the earliest time
   :math:`\tau` on the game's ``dt`` grid at which the prediction
   :math:`\hat p(\tau)` is in S, in the sensor's :math:`\mathcal C_{free}`
   (within half a map cell's diagonal) and reached in time:
   ``travel_time(path to p(tau)) + lead <= tau - now``, with ``lead = 0``
   when the prediction now is farther than :math:`r_i` + gate from the
   sensor (its footprint meets the target on the way or when it gets
   there), else ``lead = (r_i + gate) / speed + replan_interval`` (a
   sensor that may hold the target in its footprint gets ahead of it by its
   reach and the gate, waits there at least one tick with the target
   outside, and lets it enter again).  The least :math:`\tau` is deployed
   (ties: the lower index), logged ``"deploy"`` with the detail ``"re-detection: ..."``.
3. **Repeated** at every tick while the track is partially observed and
   inside S: a sweep that misses again leaves no entry ahead, and the next
   tick plans another.

   3b. **Early sweeps** (:func:`early_tracks`): a partially observed track
   whose round is planned (not waiting, rule 4) but whose first planned
   entry (:func:`first_entry`: the predicted target entering a planned
   observer's footprint shrunk by the gate, on the ``dt`` grid) comes later
   than the sweep of rule 2 by at least :data:`EARLY_TICKS` ticks gets that
   sweep at once (the round's sensor may be the one re-routed).  A round
   sent to a cell the target passes seconds before the sensor arrives
   otherwise keeps its track waiting until its late entry draws a miss.
4. **Rounds leave late** (:func:`defer`, called by the faithful policy's
   partially observed round): the sensor chosen for a round stays where it
   is until the last tick from which it is at the goal ``2 *
   replan_interval`` before the estimate comes within its reach, so that it
   covers what the network has not seen until then (a round sent at once
   takes a sensor off its post seconds before it is needed).  A waiting
   round is no missed round (rule 1 skips it).
5. **Back to the post** (``return_to_posts``): a mobile detection-mode
   sensor that is idle (at rest, deployed for nothing, not waiting at a
   sweep's goal, not a planned observer of a partially observed track)
   and farther than half a map cell from its post (``post``: the goal
   of its last coverage update, else its initial position) goes back,
   logged ``"update"``.

Before these, unless ``[game] late_pursuit = false``, a partially observed
track whose next detection would come too late for a capture is pursued
(:mod:`mpsensor.sim.redetect_pursue`); then the tracks seen once get their sweeps
(:mod:`mpsensor.sim.redetect_seen`); with ``[game] search = true``, between
rules 3 and 5, the idle sensors search for targets not yet seen
(:mod:`mpsensor.sim.search`).

Nothing is drawn at random, and no value is fitted to games: the time grid
is the game's ``dt``, the holder's margin one ``replan_interval``, and at
most :data:`MAX_PLANS` path plans per sensor and tick bound the cost (after
a plan too slow for its goal the search skips to the goals its travel time
could reach).  With ``p_detect = 1`` the rule never acts (a planned entry always
detects; a refuted hypothesis is the associator's business), nor with the
scan model (a sensor holding a target sees it at its next scan).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mpsensor.channel import ChannelResult
from mpsensor.scenario import DetectionModel
from mpsensor.sim.records import EventKind, PathKind, SensorMode, TargetMode
from mpsensor.sim.redetect_pursue import late_pursuits
from mpsensor.sim.redetect_seen import redetect_seen
from mpsensor.sim.search import post, record_step, search
from mpsensor.sim.state import GameState

__all__ = [
    "SweepPlan",
    "active",
    "defer",
    "deferred",
    "early_tracks",
    "entry_ahead",
    "first_entry",
    "missed_tracks",
    "plan_sweep",
    "planned_sensors",
    "redetect",
]

#: Path plans tried per sensor when searching a sweep's goal.
MAX_PLANS = 20
#: Rule 3b (early sweeps): a sweep goes out while a round is planned when it
#: reaches the track at least this many ``replan_interval`` s before the round does.
EARLY_TICKS = 1.0


def _tick(game: GameState) -> bool:
    """Whether the step that ended now passed a multiple of ``replan_interval``."""
    cfg = game.config
    t, ri = game.time, cfg.replan_interval
    return math.floor((t + 1e-9) / ri) > math.floor((t - cfg.dt + 1e-9) / ri)


def active(game: GameState) -> bool:
    """Whether the rule applies to this game (``redetect``, entry model, ``p_detect < 1``)."""
    cfg = game.config
    return (
        bool(getattr(cfg, "redetect", False))
        and cfg.p_detect < 1
        and cfg.detection_model is DetectionModel.ENTRY
    )


def _enters(game: GameState, sensor: int, core, est, remaining: np.ndarray) -> bool:
    """Whether the predicted target enters ``core`` (a sensor's footprint shrunk
    by the gate) from now on, the sensor moving along its path (its reference's
    samples, linearly interpolated on the ``dt`` grid) and then at rest."""
    s = game.sensors[sensor]
    now, dt = game.time, game.config.dt
    if s.mode is SensorMode.DETECTION and s.ref is not None and game.is_moving(sensor):
        t_rest = s.ref_start + float(s.ref.times[-1])
        times = now + dt * np.arange(0, max(1, math.ceil((t_rest - now) / dt)) + 1)
        times = np.minimum(times, t_rest)
        rt = s.ref_start + np.asarray(s.ref.times, dtype=float)
        xy = np.asarray(s.ref.states, dtype=float)[:, :2]
        centres = np.column_stack([np.interp(times, rt, xy[:, 0]), np.interp(times, rt, xy[:, 1])])
        inside = np.asarray(core.contains(centres, est.position_at(times)), dtype=bool)
        if np.any(inside[1:] & ~inside[:-1]):
            return True  # it enters on the way
        if inside[-1]:
            return False  # inside at rest: its entry has come
        c, start = centres[-1], est.position_at(t_rest)
        if float((remaining[1] - start) @ est.velocity) <= 0:
            return False  # the target is gone by then
    else:
        c, start = game.pose(sensor)[:2], remaining[0]
    return bool(np.isfinite(core.entry_fraction(start - c, remaining[1] - c)))


def planned_sensors(game: GameState, track: int) -> list[int]:
    """The detection-mode sensors deployed for a live track (logged ``"deploy"``)
    since its last detection, increasing: its planned observers."""
    rec = game.live_tracks.get(track)
    if rec is None or not rec.track.detections:
        return []
    t_last = max(float(d.time) for d in rec.track.detections)
    out = {
        e.sensor
        for e in game.events
        if e.kind is EventKind.DEPLOY and e.track == track and e.time >= t_last - 1e-9
    }
    return sorted(i for i in out if i is not None and game.sensors[i].mode is SensorMode.DETECTION)


def entry_ahead(game: GameState, track: int, remaining: np.ndarray) -> bool:
    """Whether the remaining predicted path of a track enters the footprint, shrunk
    by the gate, of one of its planned observers (:func:`planned_sensors`),
    each along the path it follows, then at rest.

    Parameters
    ----------
    game : GameState
    track : int
    remaining : ndarray, shape (2, 2)
        :meth:`~mpsensor.sim.planner.Planner.remaining_track`, m.
    """
    est = game.estimate(track)
    if est is None:
        return False
    gate = game.book.gate_radius(track, game.time)
    for i in planned_sensors(game, track):
        core = game.planner.footprints[i].inset(gate)
        if core is not None and _enters(game, i, core, est, remaining):
            return True
    return False


def defer(game: GameState, track: int, sensor: int, goal: np.ndarray, travel: float) -> bool:
    """Whether a partially observed track's round waits (rule 4 of the module).

    With the rule active, the sensor chosen for the round (``travel`` s from
    ``goal``) leaves at the last tick at which it is at the goal
    ``2 * replan_interval`` before the estimate comes within its reach
    :math:`r_i` of it; until then it stays where it is (covering what the
    network has not seen) and the round is replayed at every tick
    (``game.interrupted``).  Returns True if the round waits.
    """
    book = game.redetect_book.defer
    book.pop(track, None)
    est = game.estimate(track)
    if not active(game) or est is None or not est.speed > 0:
        return False
    now, ri = game.time, game.config.replan_interval
    u = est.velocity / est.speed
    t_goal = now + float((np.asarray(goal) - est.position_at(now)) @ u) / est.speed
    r = game.planner.footprints[sensor].max_reach
    leave = t_goal - r / est.speed - travel - 2.0 * ri
    if leave < now + ri - 1e-9:
        return False
    book[track] = (leave, sensor)
    game.interrupted.add(track)
    return True


def deferred(game: GameState, track: int) -> bool:
    """Whether a track's round waits now (:func:`defer`)."""
    leave = game.redetect_book.defer.get(track)
    return leave is not None and game.time < leave[0] - 1e-9


def first_entry(game: GameState, track: int) -> float:
    """When the predicted target of a track first enters the footprint, shrunk by
    the gate, of one of its planned observers (:func:`planned_sensors`), each
    along its path (its reference's samples on the ``dt`` grid) and then at rest,
    s (game time); ``inf`` if it enters none before it leaves S."""
    est = game.estimate(track)
    remaining = game.planner.remaining_track(track)
    if est is None or remaining is None or not est.speed > 0:
        return math.inf
    now, dt = game.time, game.config.dt
    u = est.velocity / est.speed
    t_exit = now + float((remaining[1] - est.position_at(now)) @ u) / est.speed
    times = np.minimum(now + dt * np.arange(0, max(1, math.ceil((t_exit - now) / dt)) + 1), t_exit)
    points = est.position_at(times)
    gate = game.book.gate_radius(track, now)
    best = math.inf
    for i in planned_sensors(game, track):
        core = game.planner.footprints[i].inset(gate)
        if core is None:
            continue
        s = game.sensors[i]
        if s.ref is not None and game.is_moving(i):
            rt = s.ref_start + np.asarray(s.ref.times, dtype=float)
            xy = np.asarray(s.ref.states, dtype=float)[:, :2]
            c = np.column_stack([np.interp(times, rt, xy[:, 0]), np.interp(times, rt, xy[:, 1])])
        else:
            c = np.broadcast_to(game.pose(i)[:2], points.shape)
        inside = np.asarray(core.contains(c, points), dtype=bool)
        k = np.nonzero(inside[1:] & ~inside[:-1])[0]
        if len(k):
            best = min(best, float(times[k[0] + 1]))
    return best


def early_tracks(game: GameState) -> list[int]:
    """The partially observed live tracks with a round planned whose entry comes
    late (rule 3b of the module), by id."""
    out = []
    for tid, rec in sorted(game.live_tracks.items()):
        if rec.mode is not TargetMode.PARTIALLY_OBSERVED or rec.track.estimate is None:
            continue
        if not deferred(game, tid) and math.isfinite(first_entry(game, tid)):
            out.append(tid)
    return out


def missed_tracks(game: GameState) -> list[int]:
    """The partially observed live tracks whose round failed (rule 1 of the module), by id."""
    out = []
    for tid, rec in sorted(game.live_tracks.items()):
        if rec.mode is not TargetMode.PARTIALLY_OBSERVED or rec.track.estimate is None:
            continue
        if deferred(game, tid):
            continue
        remaining = game.planner.remaining_track(tid)
        if remaining is None or entry_ahead(game, tid, remaining):
            continue
        out.append(tid)
    return out


@dataclass(frozen=True)
class SweepPlan:
    """One sensor's sweep across a track's predicted path (rule 2 of the module).

    Attributes
    ----------
    sensor : int
    channel : ChannelResult
        The obstacle-free path to the goal.
    travel : float
        Travel time along it, s.
    at : float
        When the prediction reaches the goal, s (game time).
    """

    sensor: int
    channel: ChannelResult
    travel: float
    at: float


def _sweep_of(game: GameState, track: int, sensor: int) -> SweepPlan | None:
    """The earliest feasible sweep of one sensor (None if there is none)."""
    est = game.estimate(track)
    remaining = game.planner.remaining_track(track)
    if est is None or remaining is None or not est.speed > 0:
        return None
    spec = game.scenario.sensors[sensor]
    now, dt, v = game.time, game.config.dt, est.speed
    u = est.velocity / v
    t_exit = now + float((remaining[1] - est.position_at(now)) @ u) / v
    if not t_exit > now + dt:
        return None
    taus = now + dt * np.arange(1, math.floor((t_exit - now) / dt) + 1)
    points = est.position_at(taus)
    r = game.planner.footprints[sensor].max_reach
    gate = game.book.gate_radius(track, now)
    here = game.pose(sensor)[:2]
    holds = float(np.hypot(*(est.position_at(now) - here))) <= r + gate
    lead = (r + gate) / v + game.config.replan_interval if holds else 0.0
    bound = np.hypot(*(points - here).T) / spec.v_max + lead
    h = game.config.resolved_map_cell(game.side)
    dec = game.planner.decomposition(sensor, ())
    m, plans = 0, 0
    while plans < MAX_PLANS:
        ok = np.nonzero(bound[m:] <= taus[m:] - now)[0]
        if not len(ok):
            return None
        m += int(ok[0])
        goal = dec.free_start(points[m], reach=h / math.sqrt(2.0))
        path = None if goal is None else game.planner.plan_path(sensor, goal)
        plans += 1
        if path is not None and len(path.waypoints) >= 2:
            travel = game.planner.travel_time(sensor, path.waypoints)
            if math.isfinite(travel) and travel + lead <= taus[m] - now:
                return SweepPlan(sensor, path, travel, float(taus[m]))
            if math.isfinite(travel):
                bound[m:] = np.maximum(bound[m:], travel + lead)  # heuristic jump
        m += 1
        if m >= len(taus):
            return None
    return None


def plan_sweep(game: GameState, track: int) -> SweepPlan | None:
    """The sweep of a track (rule 2): the candidate with the least ``at``
    (ties: the lower index); None if no sensor can sweep."""
    best: SweepPlan | None = None
    for i in game.sensor_indices(mode=SensorMode.DETECTION, mobile=True):
        if game.deployed_for[i] not in (None, track) and game.is_moving(i):
            continue
        plan = _sweep_of(game, track, i)
        if plan is not None and (best is None or plan.at < best.at):
            best = plan
    return best


def planned_observers(game: GameState) -> set[int]:
    """The planned observers (:func:`planned_sensors`) of every partially observed live track."""
    return {
        i
        for tid, rec in game.live_tracks.items()
        if rec.mode is TargetMode.PARTIALLY_OBSERVED
        for i in planned_sensors(game, tid)
    }


def return_to_posts(game: GameState) -> list[int]:
    """Rule 5 of the module: every idle mobile detection-mode sensor (deployed
    for nothing, at rest) farther than half a map cell from its post
    (``post``) goes back to it, logged ``"update"``."""
    h = game.config.resolved_map_cell(game.side)
    hold = game.redetect_book.hold
    busy = planned_observers(game)
    sent = []
    for i in game.sensor_indices(mode=SensorMode.DETECTION, mobile=True):
        if game.deployed_for[i] is not None or game.is_moving(i) or i in busy:
            continue
        if game.time < hold.get(i, -math.inf) - 1e-9:
            continue
        goal = post(game, i)
        if float(np.hypot(*(game.pose(i)[:2] - goal))) <= h / 2:
            continue
        dec = game.planner.decomposition(i, ())
        g = dec.free_start(goal, reach=h / math.sqrt(2.0))
        path = None if g is None else game.planner.plan_path(i, g)
        if path is None or len(path.waypoints) < 2:
            continue
        detail = f"re-detection: back to its post ({goal[0]:.4g}, {goal[1]:.4g})"
        if game.deploy(i, None, path, kind=PathKind.UPDATE, detail=detail):
            sent.append(i)
    return sent


def redetect(game: GameState) -> list[int]:
    """Apply the rule now (module docstring): sweep every track whose round failed.

    Returns
    -------
    list of int
        The sensors deployed.
    """
    if not active(game):
        return []
    if getattr(game.config, "search", False):
        record_step(game)
    if not _tick(game):
        return []
    late = getattr(game.config, "late_pursuit", None) is not False  # (None: the default, on)
    sent = late_pursuits(game) if late else []
    sent += redetect_seen(game)
    missed = missed_tracks(game)
    early = [t for t in early_tracks(game) if t not in missed] if EARLY_TICKS > 0 else []
    for tid in missed + early:
        plan = plan_sweep(game, tid)
        if plan is None:
            continue
        lag = EARLY_TICKS * game.config.replan_interval
        if tid in early and not plan.at + lag <= first_entry(game, tid):
            continue
        goal = plan.channel.waypoints[-1]
        detail = (
            f"re-detection: goal ({goal[0]:.4g}, {goal[1]:.4g}) in {plan.travel:.4g} s, "
            f"the track there at {plan.at:.4g} s"
        )
        if game.deploy(plan.sensor, tid, plan.channel, kind=PathKind.DEPLOY, detail=detail):
            game.redetect_book.hold[plan.sensor] = plan.at + game.config.replan_interval
            sent.append(plan.sensor)
    if getattr(game.config, "search", False):
        sent += search(game, planned_observers(game))
    return sent + return_to_posts(game)
