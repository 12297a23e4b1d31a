r"""Re-detection of a track seen once (``[game] redetect``): a sweep over its reachable set.

A track with detections at one time only (``SEEN``) has no predicted path,
but the network knows where its target can be.  Its detection (time
:math:`t_1`, position :math:`q`, by sensor :math:`i` whose disk, centre
:math:`c`, moved with velocity :math:`w`) is an *entry*: the target's
velocity :math:`v` relative to the disk pointed into it,
:math:`(v - w)\cdot(c - q) > 0`, and its speed is in the association's
``[speed_min, speed_max]``.  So at time :math:`t` the target is at one of
the points :math:`q + v (t - t_1)` of a fan of straight-line hypotheses
(:func:`hypotheses`: :data:`N_HEADINGS` headings times :data:`N_SPEEDS`
speeds, the inward ones; with the association's ``t_start`` set, only
those whose line was outside S, or on its boundary, at ``t_start``),
those still inside S.  With ``[game] search = true`` and no ``t_start``,
the search's prior (:mod:`mpsensor.sim.search`): only the lines that were
outside S, or within ``speed_max * replan_interval`` of its boundary, at
:math:`t = 0` (targets enter S through its boundary, those there at the
start within one re-plan tick's travel of it).

The rule, at every re-plan tick, for every live ``SEEN`` track with a
disk-entry detection and no sweep under way (the sensor last sent for it is
still moving, or the time it was sent for has not come):

1. **Candidates.**  The mobile detection-mode sensors not on their way to
   another deployment (the detecting sensor included).
2. **Where and when.**  For each candidate :math:`j` and each time
   :math:`\tau` on the ``replan_interval`` grid until the fan has left S:
   the hypotheses *outside* :math:`j`'s disk now (a target inside it
   cannot enter it again until it leaves: the detecting sensor waits for
   the fan to cross its disk) whose point at :math:`\tau` lies within
   :math:`r_j (1 - ` :data:`MARGIN` :math:`)` of a goal, the goal being the
   fan point (of :data:`MAX_CENTRES` evenly spaced ones) that covers the most.
   A disk that moves onto a target counts as an entry (the entry model is
   relative motion: :mod:`mpsensor.sim.events` finds the entries from the
   target's position relative to the moving disk), and one that is on the
   goal before :math:`\tau` lets the target enter it: either way a covered
   hypothesis, outside the disk now and inside it at :math:`\tau`, entered.
   Its score: the covered share of the whole fan.

   2b. **Step-backs** (:func:`_bounce_options`, :data:`BOUNCE`): a sensor
   whose disk holds fan lines now (the detecting sensor, whose target
   cannot enter its disk again until it leaves) may turn to one of
   :data:`BOUNCE_HEADINGS` headings, move straight by a few tenths of its
   reach and stop: the lines it leaves behind and that enter its disk
   again by :math:`\tau` are covered (a new entry, a new draw).
3. **The sweep.**  The best (highest share, then earliest :math:`\tau`,
   then lower index) whose sensor reaches the goal in time
   (``travel_time`` of its obstacle-free path :math:`\le \tau - t`; at most
   :data:`MAX_PLANS` paths planned) is deployed, logged ``"deploy"`` with
   the detail ``"re-detection (seen once): ..."``.  A sweep that gets no
   detection (chance ``1 - p_detect`` per entry, or the target outside the
   covered share) is followed by another at the next tick after its time.
   With several seen-once tracks (:data:`BEST_FIRST`), the track whose best
   sweep covers the largest share is deployed first, and the others are
   planned again without its sensor (in id order, a track seen early could
   take the sensor that holds a track seen just now).
4. **Concurrent sweeps** (``[game] seen_sweeps = n``, default 1,
   :func:`concurrency`): up to ``n`` sweeps of one track under way at once.
   A track with fewer than ``n`` under way is planned again at the tick
   with the others' sensors taken and the lines they cover (their disk at
   their goal and time) given no weight; the second and later sweeps go only
   to a sensor farther than half a map cell from its post
   (:func:`mpsensor.sim.search.post`: one on a sweep, a search move, or back
   from one), so that no post is emptied for them.  The reason (session 32,
   dev seeds 1300-1399): in the games lost to a target seen once, the first
   sweep covers the true line and draws a miss, and the sweeps that follow,
   one at a time and 2-4 s each, reach the true line again too late for the
   ``k``-th detection and a capture; a second sweep by any sensor
   (``MAX_SWEEPS = 2``) empties posts and costs other targets' first
   detections.  Measured on fresh seeds 2000-2199 (``seen_sweeps = 2``
   against 1, paired): 174 against 177 of 200 terminate, McNemar p = 0.74
   (``benchmarks/redetection_s32.py``): no gain shown, so the default is 1.

Nothing is random and nothing is fitted to games; the fan's resolution and
the margin are stated constants.  With ``p_detect = 1`` it never acts
(:func:`mpsensor.sim.redetect.active`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mpsensor.association import silence_likelihood
from mpsensor.association.gates import Line
from mpsensor.channel import ChannelResult
from mpsensor.geometry import ray_exit
from mpsensor.sim.records import PathKind, SensorMode, TargetMode
from mpsensor.sim.search import post
from mpsensor.sim.state import GameState

__all__ = [
    "SeenSweep",
    "concurrency",
    "hypotheses",
    "plan_seen_sweep",
    "redetect_seen",
    "seen_tracks",
]

#: Headings of the fan (evenly spaced over the circle).
N_HEADINGS = 72
#: Speeds of the fan (evenly spaced over ``[speed_min, speed_max]``).
N_SPEEDS = 3
#: A covered fan point lies within ``(1 - MARGIN) r`` of the goal.
MARGIN = 0.05
#: Fan points tried as goals per sensor and time.
MAX_CENTRES = 48
#: Sweeps of one track under way at once (the second covers what the first does not).
MAX_SWEEPS = 1
#: A second concurrent sweep (``MAX_SWEEPS > 1``) only by a sensor away from its post
#: (farther than half a map cell: one already on a sweep or a search move).
CONCURRENT_OFF_POST = False
#: ... and only by one at rest, not on a search move (an experiment's switch;
#: on dev seeds 1300-1325 22/26 both ways, stopped there).
IDLE_ONLY = False
#: Rank a track's sweep options by their covered share per second until their time (an
#: experiment's switch; else by share, then the earlier time).
RATE = False
#: Weigh each covered line by the share of its time left in S that remains after the
#: sweep's time, ``(exit - tau) / (exit - now)`` (an experiment's switch; else 1).
#: Session 37, dev seeds 2000-2299 and 2500-2599 (used before as hold-outs): 353/400
#: against 351/400 (13 gained, 11 lost; ``results/redetection_s37_remaining.json``).
#: It reaches the true line sooner after a missed entry (7 of the 9 games lost to a
#: target seen once at 1.7 s whose sweep's entry at 3.52 s drew a miss were gained),
#: and loses as many to other draw patterns: not adopted.
REMAINING = False
#: Path plans tried per track and tick.
MAX_PLANS = 12
#: Ticks ahead a sweep may be planned for (199: until the fan leaves S, in every game seen;
#: 4, 6 and 8 were tried on the dev seeds: 50/60 each vs 49/60, the same seeds lost).
HORIZON_TICKS = 199
#: Weigh the fan by the silence of the disk entries each line implies (an experiment's switch).
SILENCE = True
#: Sweep the seen-once track whose best sweep covers the largest share first (else by id).
BEST_FIRST = True
#: Step-back distances of rule 2b, in footprint radii (empty: no step-backs).
BOUNCE = (0.25, 0.5, 1.0, 1.5, 2.0)
#: Step-back headings of rule 2b.
BOUNCE_HEADINGS = 8
#: Ticks ahead a step-back may be planned for.
BOUNCE_TICKS = 16


def hypotheses(game: GameState, track: int) -> tuple[float, np.ndarray, np.ndarray] | None:
    """The fan of a track seen once: its detection time, point and admissible velocities.

    Returns
    -------
    (t1, q, v) or None
        ``t1`` (s), ``q`` shape (2,) (m), ``v`` shape (H, 2) (m/s): the
        inward headings times the speeds; None if the track has no single
        disk-entry detection.
    """
    rec = game.live_tracks.get(track)
    if rec is None or not rec.track.detections:
        return None
    dets = rec.track.detections
    if len({float(d.time) for d in dets}) != 1 or dets[0].entry is None:
        return None
    d = dets[0]
    s = game.book.settings
    q = np.asarray(d.position, dtype=float)
    c = np.asarray(d.entry.centre, dtype=float)
    w = np.asarray(d.entry.velocity, dtype=float)
    ang = 2.0 * math.pi * np.arange(N_HEADINGS) / N_HEADINGS
    speeds = np.unique(np.linspace(s.speed_min, s.speed_max, N_SPEEDS))
    speeds = speeds[speeds > 0]
    u = np.column_stack([np.cos(ang), np.sin(ang)])
    v = (speeds[:, None, None] * u[None, :, :]).reshape(-1, 2)
    keep = (v - w) @ (c - q) > 0
    t0, tol = s.t_start, 1e-6 * s.side
    if t0 is None and getattr(game.config, "search", False):  # the search's prior (sim.search)
        t0, tol = 0.0, s.speed_max * game.config.replan_interval
    if t0 is not None:
        p_start = q + (t0 - float(d.time)) * v
        depth = np.minimum(p_start, s.side - p_start).min(axis=1)
        keep &= depth <= tol
    v = v[keep]
    if not len(v):
        return None
    weight = np.ones(len(v))
    trail = game.book.trail
    if (
        trail is not None and SILENCE
    ):  # silence: the disk entries each line implies that reported nothing
        p = game.config.p_detect
        for h in range(len(v)):
            line = Line(float(d.time), q, v[h], 1, math.inf, 0.0)
            weight[h] = silence_likelihood(trail(line, 0.0, game.time), p)
    return float(d.time), q, v, weight


def _exit_times(game: GameState, fan) -> np.ndarray:
    """The time (s) at which each line of the fan leaves S (H,)."""
    t1, q, v, _ = fan
    return t1 + ray_exit(q, v, game.side)  # (with a velocity, ray_exit's parameter is a time)


def _left(game: GameState, fan, tau: float) -> np.ndarray:
    """:data:`REMAINING`'s factor of each line at ``tau`` (H,), in [0, 1]."""
    if not REMAINING:
        return np.ones(len(fan[2]))
    e = _exit_times(game, fan)
    return np.clip((e - tau) / np.maximum(e - game.time, 1e-9), 0.0, 1.0)


def under_way(game: GameState, track: int) -> list[tuple[int, float, np.ndarray]]:
    """The sweeps of a track under way: (sensor, time, goal) of those whose sensor
    is still on its way or whose time has not come."""
    out = []
    for i, at, goal in game.redetect_book.sent.get(track, []):
        if game.time < at - 1e-9 or (game.deployed_for[i] == track and game.is_moving(i)):
            out.append((i, at, goal))
    return out


def seen_tracks(game: GameState) -> list[int]:
    """The live ``SEEN`` tracks, by id, with fewer sweeps under way than :func:`concurrency`
    allows."""
    limit = concurrency(game)[0]
    return [
        tid
        for tid, rec in sorted(game.live_tracks.items())
        if rec.mode is TargetMode.SEEN and len(under_way(game, tid)) < limit
    ]


def concurrency(game: GameState) -> tuple[int, bool]:
    """(sweeps of one track under way at once, whether the second and later need
    a sensor away from its post): ``[game] seen_sweeps`` when above 1, else
    :data:`MAX_SWEEPS` and :data:`CONCURRENT_OFF_POST` (the experiments' constants)."""
    n = int(getattr(game.config, "seen_sweeps", 1))
    return (n, True) if n > 1 else (MAX_SWEEPS, CONCURRENT_OFF_POST)


@dataclass(frozen=True)
class SeenSweep:
    """One sensor's sweep over a seen-once track's fan (rule 3 of the module).

    Attributes
    ----------
    sensor : int
    channel : ChannelResult
        The obstacle-free path to the goal.
    travel : float
        Travel time along it, s.
    at : float
        The time the goal was chosen for, s (game time).
    share : float
        The covered share of the fan in S then, in [0, 1].
    """

    sensor: int
    channel: ChannelResult
    travel: float
    at: float
    share: float


def _options(game: GameState, fan, sensor: int) -> list[tuple[float, float, int, np.ndarray]]:
    """(-share, tau, sensor, goal) of one sensor for every tau it may reach (bound)."""
    t1, q, v, weight = fan
    now, ri = game.time, game.config.replan_interval
    side = game.side
    r = game.planner.footprints[sensor].max_reach
    here = game.pose(sensor)[:2]
    vmax = game.scenario.sensors[sensor].v_max
    total = float(weight.sum())
    outside = np.hypot(*(q + (now - t1) * v - here).T) > r
    out = []
    for k in range(1, HORIZON_TICKS + 1):
        tau = now + k * ri
        pts = q + (tau - t1) * v
        ins = np.all((pts >= 0) & (pts <= side), axis=1)
        if not ins.any():
            break
        ok = ins & outside & (weight > 0)
        if not ok.any():
            continue
        x, wx = pts[ok], (weight * _left(game, fan, tau))[ok]
        step = max(1, math.ceil(len(x) / MAX_CENTRES))
        cand = x[::step]
        dist = np.hypot(*(cand[:, None, :] - x[None, :, :]).transpose(2, 0, 1))
        cover = (dist <= (1.0 - MARGIN) * r) @ wx
        b = int(np.argmax(cover))
        goal = cand[b]
        if float(np.hypot(*(goal - here))) / vmax > tau - now:
            continue
        out.append((-float(cover[b]) / total, tau, sensor, goal))
    return out


def _bounce_options(
    game: GameState, fan, sensor: int
) -> list[tuple[float, float, int, np.ndarray]]:
    """(-share, tau, sensor, goal) of one sensor's step-backs (rule 2b of the module).

    A sensor whose disk holds fan lines now turns at ``omega_max`` to one of
    :data:`BOUNCE_HEADINGS` headings (evenly spaced from their weighted mean
    velocity), moves straight at ``v_max`` by ``d`` (:data:`BOUNCE` times its
    reach) and stops.  A line that is outside the moving disk at a ``dt``
    sample and within ``(1 - MARGIN) r`` of its centre at a later one, in S,
    no later than ``tau`` (at most :data:`BOUNCE_TICKS` ticks ahead), left
    the disk and entered it again: a new disk entry, a new draw."""
    t1, q, v, weight = fan
    now, ri, dt, side = game.time, game.config.replan_interval, game.config.dt, game.side
    r = game.planner.footprints[sensor].max_reach
    spec = game.scenario.sensors[sensor]
    pose = game.pose(sensor)
    here = pose[:2]
    inside = np.hypot(*(q + (now - t1) * v - here).T) <= r
    w_in = np.where(inside, weight, 0.0)
    mean = v.T @ w_in
    if not w_in.sum() > 0 or not float(np.hypot(*mean)) > 0:
        return []
    ts = now + dt * np.arange(0, round(BOUNCE_TICKS * ri / dt) + 1)
    pts = q + (ts[:, None, None] - t1) * v[None, :, :]  # (T, H, 2)
    in_s = np.all((pts >= 0) & (pts <= side), axis=2)
    total = float(weight.sum())
    ticks = np.arange(1, BOUNCE_TICKS + 1) * round(ri / dt)  # sample index of each tau
    out = []
    base = math.atan2(mean[1], mean[0])
    for a in base + 2.0 * math.pi * np.arange(BOUNCE_HEADINGS) / BOUNCE_HEADINGS:
        u = np.array([math.cos(a), math.sin(a)])
        t_move = now + abs(math.remainder(a - float(pose[2]), 2.0 * math.pi)) / spec.omega_max
        for d in BOUNCE:
            goal = here + d * r * u
            if not np.all((goal >= 0) & (goal <= side)):
                continue
            c = here + np.clip((ts - t_move) * spec.v_max, 0.0, d * r)[:, None] * u
            dist = np.hypot(*(pts - c[:, None, :]).transpose(2, 0, 1))  # (T, H)
            was_out = np.maximum.accumulate(dist > r, axis=0)
            entry = (dist[1:] <= (1.0 - MARGIN) * r) & was_out[:-1] & in_s[1:]
            first = np.where(entry.any(axis=0), entry.argmax(axis=0) + 1, len(ts))
            t_arr = t_move + d * r / spec.v_max
            for k in ticks:
                if ts[k] < t_arr - 1e-9:
                    continue
                cover = float((weight * _left(game, fan, float(ts[k])))[first <= k].sum())
                if cover > 0:
                    out.append((-cover / total, float(ts[k]), sensor, goal))
    return out


def _at_post(game: GameState, sensor: int) -> bool:
    """Whether a sensor is within half a map cell of its post (:func:`mpsensor.sim.search.post`)."""
    h = game.config.resolved_map_cell(game.side)
    return float(np.hypot(*(game.pose(sensor)[:2] - post(game, sensor)))) <= 0.5 * h


def plan_seen_sweep(game: GameState, track: int, busy=()) -> SeenSweep | None:
    """The sweep of a seen-once track (rules 1-3 of the module); None if none.

    ``busy``: the sweeps under way (``under_way``): their sensors are not
    candidates, and the hypotheses they cover do not count."""
    fan = hypotheses(game, track)
    if fan is None:
        return None
    t1, q, v, weight = fan
    for j, at, goal in busy:
        r = game.planner.footprints[j].max_reach
        weight = np.where(np.hypot(*(q + (at - t1) * v - goal).T) <= r, 0.0, weight)
    if busy and not weight.sum() > 0:
        return None
    fan = (t1, q, v, weight)
    taken = {j for j, _, _ in busy}
    off_post = bool(busy) and concurrency(game)[1]
    opts = []
    for i in game.sensor_indices(mode=SensorMode.DETECTION, mobile=True):
        if i in taken or (game.deployed_for[i] not in (None, track) and game.is_moving(i)):
            continue
        if off_post and (_at_post(game, i) or (IDLE_ONLY and game.is_moving(i))):
            continue
        opts += _options(game, fan, i)
        if BOUNCE:
            opts += _bounce_options(game, fan, i)
    if RATE:
        now = game.time
        opts.sort(key=lambda o: (o[0] / max(o[1] - now, 1e-9), o[1], o[2]))
    else:
        opts.sort(key=lambda o: (o[0], o[1], o[2]))
    h = game.config.resolved_map_cell(game.side)
    plans = 0
    for neg, tau, i, goal in opts:
        if plans >= MAX_PLANS:
            break
        dec = game.planner.decomposition(i, ())
        g = dec.free_start(goal, reach=h / math.sqrt(2.0))
        path = None if g is None else game.planner.plan_path(i, g)
        plans += 1
        if path is None or len(path.waypoints) < 2:
            continue
        travel = game.planner.travel_time(i, path.waypoints)
        if math.isfinite(travel) and travel <= tau - game.time:
            return SeenSweep(i, path, travel, tau, -neg)
    return None


def redetect_seen(game: GameState) -> list[int]:
    """Sweep every seen-once track with no sweep under way (the module's rule).

    Returns
    -------
    list of int
        The sensors deployed.
    """
    sent = []
    tracks = seen_tracks(game)
    while tracks:  # best first: every track planned again after each deployment
        ask = tracks if BEST_FIRST else tracks[:1]
        plans = [(p, t) for t in ask if (p := plan_seen_sweep(game, t, under_way(game, t)))]
        if not plans:
            tracks = tracks[len(ask) :]
            continue
        plan, tid = min(plans, key=lambda pt: (-pt[0].share, pt[1]))
        tracks.remove(tid)
        goal = plan.channel.waypoints[-1]
        detail = (
            f"re-detection (seen once): goal ({goal[0]:.4g}, {goal[1]:.4g}) in "
            f"{plan.travel:.4g} s, {100 * plan.share:.3g} % of the fan there at {plan.at:.4g} s"
        )
        if game.deploy(plan.sensor, tid, plan.channel, kind=PathKind.DEPLOY, detail=detail):
            book = game.redetect_book
            book.sent[tid] = [*under_way(game, tid), (plan.sensor, plan.at, np.asarray(goal))]
            book.hold[plan.sensor] = plan.at + game.config.replan_interval
            sent.append(plan.sensor)
    return sent
