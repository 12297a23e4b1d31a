r"""The event engine of the game and :func:`simulate`.

Time advances in fixed steps ``dt``.  Within a step both a target and a
sensor move on straight lines (the sensor on the chord of its step; a
reflecting target's step is split at its bounces), so the relative motion
is linear piece by piece and the time at which the distance crosses a
radius from above is the smaller root of a quadratic.  Every event of a
step (an entry into a disk, a capture, a false alarm, a scan, a bounce, a
target leaving S, a track the tracker will delete) goes into one ``heapq``
queue ordered by ``(time, QueueKind, sensor, target)``; when a decision
changes a sensor's motion inside the step, its entries and captures for the
rest of the step are dropped from the queue and recomputed from its new
motion.  With the MPC controller the MPC is solved at the start of every
``control_steps`` steps, before the step's events are computed.

Detections go to the network's tracker (:meth:`GameState.observe
<mpsensor.sim.state.GameState.observe>`) without their target; every
decision that follows is about a track.  The tracker's deletions by time
(a track whose estimate has left S) are queued at their exact times
(:meth:`mpsensor.association.Associator.next_expiry`), so that a pursuer
stops when its track says its target has left, not a step later.

Limits (checked by :func:`simulate` before the game starts, each an
:class:`~mpsensor.errors.InvalidArgumentError` naming the field):
:data:`~mpsensor.scenario.MAX_GAME_STEPS` steps (and scans),
:data:`MAX_FALSE_ALARMS` expected false alarms, :data:`MAX_RECORDED`
recorded agent states, and a half turn or a crossing of S of a mobile
sensor within :data:`MAX_MANOEUVRE_TIME`.

Beyond 600 lines: the event queue, the handlers of its events and the loop
share one state (the queue is rebuilt for a sensor whose motion a handler
changed); the loop is about to be split into start / step / finish methods
(a step-wise environment on top of it), which is when its handlers can
move to a module of their own.
"""

from __future__ import annotations

import dataclasses
import heapq
import logging
import math
import time as _time
import warnings
from collections.abc import Callable
from enum import IntEnum
from typing import Any, NamedTuple

import numpy as np

from mpsensor._validation import check_instance, fail
from mpsensor.association import MAX_BATCH
from mpsensor.placement import place_scenario
from mpsensor.scenario import AssociationMode, DetectionModel, GameConfig, Scenario
from mpsensor.sim.outcomes import (
    AssociationSummary,
    ControlSummary,
    GameEnd,
    TargetFate,
    TargetOutcome,
    TargetStage,
    outcome_from_times,
)
from mpsensor.sim.policies import Policy, policy_from_name, rearrange_for_area
from mpsensor.sim.records import (
    EventKind,
    GameSummary,
    PathKind,
    PlacementSummary,
    SensorMode,
    SimulationResult,
    TargetMode,
)
from mpsensor.sim.state import CloseWindow, GameState
from mpsensor.tracks import Detection, DiskEntry

__all__ = [
    "MAX_FALSE_ALARMS",
    "MAX_MANOEUVRE_TIME",
    "MAX_RECORDED",
    "QueueKind",
    "simulate",
]

log = logging.getLogger("mpsensor.sim")

#: Most false alarms a game may expect (``false_alarm_rate`` x sensors x ``t_max``):
#: each is a detection for the tracker, whose work grows with them.
MAX_FALSE_ALARMS = 10_000

#: Most agent states a game records: (steps + 1) x (sensors + targets).
MAX_RECORDED = 5_000_000

#: Longest a mobile sensor may take for a half turn (pi / omega_max) or to cross S
#: (side / v_max), s: beyond it the times of a planned path lose their resolution.
MAX_MANOEUVRE_TIME = 1e9


class QueueKind(IntEnum):
    """Kinds of the engine's queued events; simultaneous events run in this order."""

    CAPTURE = 0
    DETECT = 1
    FALSE_ALARM = 2
    BOUNCE = 3
    EXIT = 4
    SCAN = 5
    EXPIRE = 6


class _Entry(NamedTuple):
    """One queued event (ordered as a tuple)."""

    time: float
    kind: QueueKind
    sensor: int  # -1 for an exit, a bounce, a scan or an expiry
    target: int  # -1 for a false alarm, a scan or an expiry


_OUT = (TargetMode.CAPTURED, TargetMode.ESCAPED)


def _entry_fraction(d0: np.ndarray, d1: np.ndarray, r: np.ndarray) -> np.ndarray:
    """First s in [0, 1] at which |d0 + s (d1 - d0)| = r from outside; NaN if none.

    Arrays broadcast over leading axes (d: (..., 2), r: (...)).  Points
    inside (or on) the circle at s = 0 give NaN (no entry).
    """
    e = d1 - d0
    a = np.sum(e * e, axis=-1)
    b = np.sum(d0 * e, axis=-1)
    c = np.sum(d0 * d0, axis=-1) - r * r
    disc = b * b - a * c
    with np.errstate(invalid="ignore", divide="ignore"):
        s = (-b - np.sqrt(np.maximum(disc, 0.0))) / a
    ok = (c > 0) & (a > 0) & (disc >= 0) & (s >= 0) & (s <= 1)
    return np.where(ok, s, np.nan)


def _inside_interval(d0: np.ndarray, d1: np.ndarray, r: float) -> tuple[float, float] | None:
    """The sub-interval of s in [0, 1] where |d0 + s (d1 - d0)| < r, or None."""
    e = d1 - d0
    a = float(e @ e)
    b = float(d0 @ e)
    c = float(d0 @ d0) - r * r
    if a <= 0:
        return (0.0, 1.0) if c < 0 else None
    disc = b * b - a * c
    if disc <= 0:
        return None
    sq = math.sqrt(disc)
    lo, hi = (-b - sq) / a, (-b + sq) / a
    lo, hi = max(lo, 0.0), min(hi, 1.0)
    return (lo, hi) if lo < hi else None


class _Engine:
    """Plays one game on a :class:`GameState` (the rules of sec. 5 / Algorithm 1)."""

    def __init__(
        self,
        scenario: Scenario,
        config: GameConfig,
        policy: Policy,
        progress: Callable[[float, float], Any] | None,
        placement_time: float,
        state_type: type[GameState] = GameState,
    ) -> None:
        self.sc = scenario
        self.cfg = config
        self.policy = policy
        self.progress = progress
        self.g = state_type(scenario, config)
        self.g.module_time["placement"] = placement_time
        self.eps = config.resolved_capture_radius(scenario.side)
        self.inside = np.zeros((scenario.n_sensors, scenario.n_targets), dtype=bool)
        self.radii = scenario.radii
        self.entry_model = config.detection_model is DetectionModel.ENTRY
        self.truth = config.association is AssociationMode.TRUTH
        self.pending: set[int] = set()  # fully observed tracks waiting for a pursuer
        self.pending_tick = -math.inf
        self.next_update = config.coverage_update_interval or math.inf
        self.capturer: dict[int, int] = {}
        self.over = False  # nothing left to do (the game may play on to rearrange)
        self.rearranged = False
        self.queue: list[_Entry] = []
        self.t_end_step = 0.0
        # per sensor: the chord it moves on now (start time, start point, velocity)
        self.chord: dict[int, tuple[float, np.ndarray, np.ndarray]] = {}
        self.appears: set[tuple[int, int]] = set()  # (sensor, target): appears inside

    # -- the network's decisions -------------------------------------------------

    def _decide(self, tracks: list[int]) -> None:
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

    def _observe(self, detections: list[Detection]) -> None:
        """Detections made now: logged, given to the tracker, decided on."""
        g = self.g
        for a in range(0, len(detections), MAX_BATCH):
            batch = detections[a : a + MAX_BATCH]
            first = len(g.events)
            for d in batch:
                kind = EventKind.DETECT if d.target is not None else EventKind.FALSE_ALARM
                detail = "" if d.target is not None else "truth: no target"
                g.log(kind, d.position, int(d.sensor), d.target, detail)
            update, decide = g.observe(batch)
            for k, tid in enumerate(update.assigned):
                e = g.events[first + k]
                detail = e.detail
                if e.kind is EventKind.FALSE_ALARM and tid is not None:
                    detail += f"; in track {tid}"
                g.events[first + k] = dataclasses.replace(e, track=tid, detail=detail)
            self._decide(decide)
        self._queue_expiry()

    def _queue_expiry(self) -> None:
        """Queue the tracker's next deletion by time in this step, if any."""
        te = self.g.book.next_expiry(self.t_end_step)
        if te is not None:
            heapq.heappush(self.queue, _Entry(te, QueueKind.EXPIRE, -1, -1))

    # -- main loop: start(), step() until it says the game is over, finish() --------

    def run(self, wall0: float, placement: PlacementSummary | None) -> SimulationResult:
        """Play the game; ``wall0``: ``time.perf_counter()`` when :func:`simulate` began."""
        self.start()
        while not self.step():
            pass
        return self.finish(wall0, placement)

    def start(self) -> None:
        """Set the game up at t = 0: the recording's first row, the detections at t = 0."""
        g, sc, cfg = self.g, self.sc, self.cfg
        self.n_steps = max(1, math.ceil(cfg.t_max / cfg.dt - 1e-9))
        self.control_steps = cfg.control_steps()
        self.step_index = 0
        self.times = [0.0]
        self.states = [np.array([s.state for s in g.sensors])]
        self.modes = [[s.mode for s in g.sensors]]
        self.tpos = [self._target_positions(0.0)]
        self.tstates = [[str(t.mode) for t in g.targets]]
        self.terminated = sc.n_targets == 0  # no target: the game is over before it starts
        self.end_time = 0.0 if self.terminated else cfg.t_max
        self.reason = GameEnd.NO_TARGETS if self.terminated else GameEnd.T_MAX
        self.done = self.terminated
        self._initial_detections()

    def step(self) -> bool:
        """Play the next step of ``dt`` (none once the game is done); whether it is done.

        Done: every step to ``t_max`` played, or nothing left to do (every
        target captured or gone, :attr:`over`) and, with
        ``final_rearrangement``, the rearranged sensors arrived.
        """
        if self.done:
            return True
        g, cfg = self.g, self.cfg
        step = self.step_index
        t_a = step * cfg.dt
        t_b = min(cfg.t_max, (step + 1) * cfg.dt)
        if g.mpc is not None and step % self.control_steps == 0:
            g.time = t_a
            g.control_tick()
            g.changed = set()
        self._step(t_a, t_b)
        self.step_index += 1
        self.times.append(t_b)
        self.states.append(np.array([s.state for s in g.sensors]))
        self.modes.append([s.mode for s in g.sensors])
        self.tpos.append(self._target_positions(t_b))
        self.tstates.append([str(t.mode) for t in g.targets])
        if self.progress is not None:
            self.progress(t_b, cfg.t_max)
        if not self.over and all(t.mode in _OUT for t in g.targets):
            # nothing left to do: every target captured or gone
            self.over = True
            self.terminated = all(t.mode is TargetMode.CAPTURED for t in g.targets)
            self.reason = GameEnd.CAPTURED if self.terminated else GameEnd.CLEARED
            self.end_time = max(float(t.left_at) for t in g.targets if t.left_at is not None)
            if not cfg.final_rearrangement:
                self.done = True
        if (
            self.over
            and self.rearranged
            and not any(g.is_moving(i) for i in range(self.sc.n_sensors))
        ):
            self.done = True
        if self.step_index >= self.n_steps:
            self.done = True
        return self.done

    def finish(self, wall0: float, placement: PlacementSummary | None) -> SimulationResult:
        """The :class:`SimulationResult` of the steps played so far."""
        g, sc, cfg = self.g, self.sc, self.cfg
        n, m = sc.n_sensors, sc.n_targets
        times = self.times
        last = times[-1]
        events = tuple(sorted(g.events, key=lambda e: e.time))
        wall = _time.perf_counter() - wall0
        summary = GameSummary(
            end_time=self.end_time,
            terminated=self.terminated,
            captures=sum(e.kind is EventKind.CAPTURE for e in events),
            detections=sum(e.kind is EventKind.DETECT for e in events),
            false_alarms=sum(e.kind is EventKind.FALSE_ALARM for e in events),
            escapes=sum(e.kind is EventKind.ESCAPE for e in events),
            distance_travelled=tuple(s.distance for s in g.sensors),
            wall_time=wall,
            module_time=dict(g.module_time),
            module_share={k: (v / wall if wall > 0 else 0.0) for k, v in g.module_time.items()},
            steps=len(times) - 1,
            policy=getattr(self.policy, "name", type(self.policy).__name__),
            placement=placement,
            outcomes=self._outcomes(last),
            control=ControlSummary() if g.mpc is None else g.mpc.summary(),
            simulated_time=last,
            end_reason=self.reason,
            association=AssociationSummary(
                mode=str(cfg.association),
                metrics=g.book.metrics(),
                tracks=len(g.book.tracker.all_tracks),
                **g.counts,
            ),
        )
        return SimulationResult(
            scenario=sc,
            config=cfg,
            events=events,
            times=np.array(times),
            sensor_states=np.array(self.states).reshape(len(times), n, 3),
            sensor_modes=np.array(self.modes, dtype=str).reshape(len(times), n),
            target_positions=np.array(self.tpos).reshape(len(times), m, 2),
            target_states=np.array(self.tstates, dtype=str).reshape(len(times), m),
            tracks=g.tracks,
            paths=g.planned_paths(last),
            terminated=self.terminated,
            end_time=self.end_time,
            summary=summary,
            track_targets={tr.id: g.book.majority(tr)[0] for tr in g.book.tracker.all_tracks},
        )

    def _outcomes(self, last: float) -> tuple[TargetOutcome, ...]:
        """One :class:`TargetOutcome` per target, at the end of the recording ``last``."""
        g = self.g
        out = []
        for j, tg in enumerate(g.targets):
            marks = {
                "fully_observed_time": tg.fully_observed_at,
                "pursuit_time": tg.pursuit_at,
                "track_restarts": tg.restarts,
            }
            if tg.mode is TargetMode.CAPTURED:
                fate, stage, end = TargetFate.CAPTURED, TargetStage.PURSUED, tg.left_at
                marks.update(capture_time=tg.left_at, capturing_sensor=self.capturer.get(j))
            elif tg.mode is TargetMode.ESCAPED:
                fate, stage, end = TargetFate.ESCAPED, tg.stage_at_exit, tg.left_at
            elif tg.t0 > last:
                fate, stage, end = TargetFate.NOT_ENTERED, TargetStage.UNOBSERVED, None
            else:
                fate, stage, end = TargetFate.INSIDE, g.stage(j), last
            assert stage is not None
            out.append(outcome_from_times(j, fate, stage, tg.t0, end, tg.all_times, g.k, **marks))
        return tuple(out)

    def _target_positions(self, t: float) -> np.ndarray:
        out = np.full((self.sc.n_targets, 2), np.nan)
        for j in range(self.sc.n_targets):
            if self.g.in_game(j, t):
                out[j] = self.g.target_position(j, t)
        return out

    def _initial_detections(self) -> None:
        """Targets with t0 = 0 that start inside a disk are detected at t = 0
        (entry model; with the scan model the scan at 0 sees them)."""
        g = self.g
        g.time = 0.0
        for j, tgt in enumerate(self.sc.targets):
            if tgt.t0 > 0:
                continue
            g.targets[j].appeared = True
            p = tgt.origin
            for i in range(self.sc.n_sensors):
                if np.hypot(*(p - g.sensors[i].state[:2])) <= self.radii[i] * (1 + 1e-9):
                    self.inside[i, j] = True
                    if self.entry_model:
                        self._detect(i, j, p, entry=False)

    def _detect(self, i: int, j: int, true_pos: np.ndarray, *, entry: bool = True) -> None:
        """Sensor ``i`` detects target ``j`` now (entry model), with ``p_detect``.

        ``entry``: the target entered the disk (the detection carries how the
        disk moved, :class:`~mpsensor.tracks.DiskEntry`); False: it appeared
        inside it."""
        g = self.g
        if self.cfg.p_detect < 1 and not g.rng.random() < self.cfg.p_detect:
            return
        z = g.measure(true_pos)
        disk = self._disk_entry(i) if entry else None
        self._observe([Detection(g.time, (float(z[0]), float(z[1])), i, j, disk)])

    def _disk_entry(self, i: int) -> DiskEntry:
        """Where sensor ``i``'s disk is now and how it moves: on the chord its
        entries were computed on (so the relative velocity points into it)."""
        t_from, p_from, vel = self.chord.get(i, (self.g.time, self.g.pose(i)[:2], np.zeros(2)))
        c = p_from + (self.g.time - t_from) * vel
        return DiskEntry((float(c[0]), float(c[1])), (float(vel[0]), float(vel[1])))

    def _motion_events(self, sensors: list[int], t_from: float, t_b: float, *, fresh: bool):
        """Entries into disks and captures of ``sensors`` in ``[t_from, t_b]``.

        Sensors move on the chord of their motion in the interval; targets
        on their tracks, split at their bounces (a reflecting target moves
        on a straight line between bounces), so that in every piece the
        relative motion is linear and the entry times are exact roots.
        ``fresh``: the sensors' motion changed at ``t_from`` (their inside
        flags are recomputed there, without events).  Entries are detections
        only with the entry model; a capture is a pursuer (any sensor in
        pursuit mode) within the capture radius of any target for the
        capture timeframe.
        """
        g, sc, cfg = self.g, self.sc, self.cfg
        side = sc.side
        idx = np.asarray(sensors, dtype=int)
        p_a = np.array([g.pose(i, t_from)[:2] for i in sensors]).reshape(-1, 2)
        p_b = np.array([g.pose(i, t_b)[:2] for i in sensors]).reshape(-1, 2)
        span = t_b - t_from
        for a, i in enumerate(sensors):
            vel = (p_b[a] - p_a[a]) / span if span > 0 else np.zeros(2)
            self.chord[i] = (t_from, p_a[a].copy(), vel)

        def sensors_at(t: float) -> np.ndarray:
            w = (t - t_from) / span if span > 0 else 0.0
            return p_a + w * (p_b - p_a)

        radii = self.radii[idx]
        grow = radii * (1 + 1e-9)  # on the circle, within rounding, is inside
        pursuers = [a for a, i in enumerate(sensors) if g.sensors[i].mode is SensorMode.PURSUIT]
        out: list[_Entry] = []
        for j, tg in enumerate(g.targets):
            if tg.mode in _OUT:
                continue
            if tg.t0 > t_b or tg.t_exit <= t_from:
                continue
            tgt = sc.targets[j]
            ta = max(t_from, tg.t0)
            cuts = [ta, *(float(b) for b in tgt.bounce_times(ta, t_b, side) if b < t_b), t_b]
            d_start = tgt.position(ta, side)[None, :] - sensors_at(ta)
            if not tg.appeared:  # appears at t0: inside at once counts as an entry
                start_in = np.hypot(d_start[:, 0], d_start[:, 1]) <= grow
                for a in np.flatnonzero(start_in):
                    if self.entry_model:
                        out.append(_Entry(ta, QueueKind.DETECT, int(idx[a]), j))
                        self.appears.add((int(idx[a]), j))
                self.inside[idx, j] = start_in
            elif fresh:
                self.inside[idx, j] = np.hypot(d_start[:, 0], d_start[:, 1]) <= grow
            since: dict[int, float | None] = {}
            for a in pursuers:
                win = tg.close.pop(sensors[a], None)
                ok = win is not None and win.entry <= ta <= win.exit + 1e-12
                since[a] = win.since if (ok and win is not None) else None
            queued: set[int] = set()
            for s0, s1 in zip(cuts[:-1], cuts[1:], strict=True):
                d0 = tgt.position(s0, side)[None, :] - sensors_at(s0)
                d1 = tgt.position(s1, side)[None, :] - sensors_at(s1)
                end_in = np.hypot(d1[:, 0], d1[:, 1]) <= grow
                frac = _entry_fraction(d0, d1, radii)  # outside at s0, on the circle later
                entered = ~self.inside[idx, j] & (np.isfinite(frac) | end_in)
                frac = np.where(np.isfinite(frac), frac, 1.0)
                if self.entry_model:
                    for a in np.flatnonzero(entered):
                        t_det = s0 + float(frac[a]) * (s1 - s0)
                        out.append(_Entry(t_det, QueueKind.DETECT, int(idx[a]), j))
                self.inside[idx, j] = end_in
                for a in pursuers:
                    i = sensors[a]
                    iv = _inside_interval(d0[a], d1[a], self.eps)
                    if iv is None:
                        since[a] = None
                        continue
                    t_in, t_out = s0 + iv[0] * (s1 - s0), s0 + iv[1] * (s1 - s0)
                    was = since[a]
                    start = was if (was is not None and iv[0] == 0.0) else t_in
                    tg.close[i] = CloseWindow(i, start, t_in, t_out)
                    due = start + cfg.capture_timeframe
                    if a not in queued and due <= t_out + 1e-12:
                        out.append(_Entry(max(due, s0), QueueKind.CAPTURE, i, j))
                        queued.add(a)
                    since[a] = None if iv[1] < 1.0 else start
        return out

    def _step(self, t_a: float, t_b: float) -> None:
        g, sc, cfg = self.g, self.sc, self.cfg
        n = sc.n_sensors
        h = t_b - t_a
        g.time = t_a
        self.t_end_step = t_b
        queue = self._motion_events(list(range(n)), t_a, t_b, fresh=False)
        for j, tg in enumerate(g.targets):
            if tg.t0 <= t_b:
                tg.appeared = True
            if tg.mode in _OUT:
                continue
            if t_a < tg.t_exit <= t_b:
                queue.append(_Entry(tg.t_exit, QueueKind.EXIT, -1, j))
            for b in sc.targets[j].bounce_times(t_a, t_b, sc.side):
                queue.append(_Entry(float(b), QueueKind.BOUNCE, -1, j))
        if self.entry_model:
            if cfg.false_alarm_rate > 0:
                for i in range(n):
                    for _ in range(int(g.rng.poisson(cfg.false_alarm_rate * h))):
                        u = float(g.rng.random())
                        queue.append(_Entry(t_a + u * h, QueueKind.FALSE_ALARM, i, -1))
        else:
            # scans at 0, scan_interval, ...: those in [t_a, t_b) (within 1e-9 of a scan)
            dt_scan = cfg.scan_interval
            k = math.ceil(t_a / dt_scan - 1e-9)
            while k * dt_scan < t_b - 1e-9 * dt_scan:
                queue.append(_Entry(max(t_a, k * dt_scan), QueueKind.SCAN, -1, -1))
                k += 1
        te = g.book.next_expiry(t_b)
        if te is not None:
            queue.append(_Entry(te, QueueKind.EXPIRE, -1, -1))
        heapq.heapify(queue)
        self.queue = queue
        while self.queue:
            t_e, kind, i, j = heapq.heappop(self.queue)
            g.time = t_e
            g.changed = set()
            if kind is QueueKind.CAPTURE:
                self._capture(i, j, t_e)
            elif kind is QueueKind.DETECT:
                appeared = (i, j) in self.appears
                self.appears.discard((i, j))
                if g.in_game(j, t_e):
                    self._detect(i, j, g.target_position(j, t_e), entry=not appeared)
            elif kind is QueueKind.FALSE_ALARM:
                self._false_alarm(i, t_e)
            elif kind is QueueKind.SCAN:
                self._scan(t_e)
            elif kind is QueueKind.BOUNCE:
                self._bounce(j, t_e)
            elif kind is QueueKind.EXPIRE:
                self._decide(g.expire())
                self._queue_expiry()
            else:
                self._exit(j, t_e)
            if g.changed:  # new motion from t_e: redo its entries and captures
                moved = sorted(g.changed)
                self.queue = [
                    e
                    for e in self.queue
                    if not (
                        e.kind in (QueueKind.CAPTURE, QueueKind.DETECT) and e.sensor in g.changed
                    )
                ]
                self.queue += self._motion_events(moved, t_e, t_b, fresh=True)
                heapq.heapify(self.queue)
                g.changed = set()
        # end of step: every sensor to t_b
        g.time = t_b
        for i in range(n):
            g.advance(i, t_b)
        self._decide(g.expire())
        for i in range(n):
            if g.deployed_for[i] is not None and not g.is_moving(i):
                g.deployed_for[i] = None
        self._replans(t_b)
        if t_b + 1e-9 >= self.next_update:
            self.next_update += cfg.coverage_update_interval or math.inf
            if not self.over:
                self.policy.on_coverage_update(g)
            elif cfg.final_rearrangement and not self.rearranged:
                rearrange_for_area(g)
                self.rearranged = True

    def _capture(self, i: int, j: int, t_e: float) -> None:
        """Pursuer ``i`` stayed close to target ``j`` for the capture timeframe."""
        g = self.g
        tg = g.targets[j]
        s = g.sensors[i]
        if s.mode is not SensorMode.PURSUIT or tg.mode in _OUT:
            return
        tid = s.pursuing
        p = g.target_position(j, t_e)
        g.log(EventKind.CAPTURE, (float(p[0]), float(p[1])), i, j, track=tid)
        tg.left_at, tg.stage_at_exit = t_e, TargetStage.PURSUED
        tg.mode = TargetMode.CAPTURED
        self.capturer[j] = i
        decide: list[int] = []
        if tid is not None and tid in g.live_tracks:
            decide = g.drop_track(tid, "captured")
        if tid is not None:
            self.pending.discard(tid)
        # a sensor is free again: replay the observation round of the
        # partially observed tracks that nobody is deployed for
        for other, rec in sorted(g.live_tracks.items()):
            if rec.mode is TargetMode.PARTIALLY_OBSERVED and other not in g.deployed_for:
                g.interrupted.add(other)
        self._decide(decide)
        self._queue_expiry()

    def _exit(self, j: int, t_e: float) -> None:
        """Target ``j`` leaves S (the network is not told: its track leaves S by
        its estimate)."""
        g = self.g
        tg = g.targets[j]
        if tg.mode is not TargetMode.CAPTURED:
            p = g.target_position(j, t_e)
            g.log(EventKind.ESCAPE, (float(p[0]), float(p[1])), None, j)
            tg.left_at, tg.stage_at_exit = t_e, g.stage(j)
            tg.mode = TargetMode.ESCAPED

    def _bounce(self, j: int, t_e: float) -> None:
        """A reflecting target hit a wall: a new straight line.  With ground-truth
        association the oracle restarts its track; the associator is not told."""
        g = self.g
        if not g.in_game(j, t_e):
            return
        p = g.target_position(j, t_e)
        detail = "track restarted (ground truth)" if self.truth else ""
        g.log(EventKind.BOUNCE, (float(p[0]), float(p[1])), None, j, detail)
        g.targets[j].restarts += 1
        if self.truth:
            self._decide(g.restart_track(j))
            self._queue_expiry()

    def _disk_point(self, i: int, t_e: float) -> tuple[float, float]:
        """A uniform point of sensor ``i``'s disk at ``t_e`` (clipped to S)."""
        g = self.g
        c = g.pose(i, t_e)[:2]
        rho = self.radii[i] * math.sqrt(float(g.rng.random()))
        phi = 2 * math.pi * float(g.rng.random())
        z = np.clip(c + rho * np.array([math.cos(phi), math.sin(phi)]), 0.0, self.sc.side)
        return float(z[0]), float(z[1])

    def _false_alarm(self, i: int, t_e: float) -> None:
        """A false alarm of sensor ``i`` (entry model): a detection for the
        tracker, reported like an entry into the disk."""
        z = self._disk_point(i, t_e)
        self._observe([Detection(t_e, z, i, None, self._disk_entry(i))])

    def _scan(self, t_s: float) -> None:
        """Every sensor looks now (scan model): each target inside its disk is
        detected with ``p_detect``, plus a Poisson number of false alarms of
        mean ``false_alarm_rate * scan_interval``; one update of the tracker."""
        g, cfg = self.g, self.cfg
        dets: list[Detection] = []
        live = [j for j in range(self.sc.n_targets) if g.in_game(j, t_s)]
        mean_fa = cfg.false_alarm_rate * cfg.scan_interval
        for i in range(self.sc.n_sensors):
            c = g.pose(i, t_s)[:2]
            for j in live:
                q = g.target_position(j, t_s)
                if np.hypot(*(q - c)) > self.radii[i]:
                    continue
                if cfg.p_detect < 1 and not g.rng.random() < cfg.p_detect:
                    continue
                z = g.measure(q)
                dets.append(Detection(t_s, (float(z[0]), float(z[1])), i, j))
            if mean_fa > 0:
                for _ in range(int(g.rng.poisson(mean_fa))):
                    dets.append(Detection(t_s, self._disk_point(i, t_s), i, None))
        if dets:
            self._observe(dets)

    def _replans(self, t: float) -> None:
        """Pursuers watch their track and re-plan every ``replan_interval``; a
        pursuit whose target is not where its track says for ``pursuit_timeout``
        is given up (the track is dropped); pending decisions are retried."""
        g, cfg = self.g, self.cfg
        for i, s in enumerate(g.sensors):
            if s.mode != SensorMode.PURSUIT or s.pursuing is None:
                continue
            if t - s.last_plan + 1e-9 < cfg.replan_interval:
                continue
            s.last_plan = t
            tid = s.pursuing
            rec = g.live_tracks.get(tid)
            if rec is None:
                continue
            known = g.watch(i, tid)
            if rec.missed_since is not None and t - rec.missed_since + 1e-9 >= cfg.pursuit_timeout:
                g.counts["lost"] += 1
                why = f"its pursuer saw nothing where it said for {t - rec.missed_since:.3g} s"
                self._decide(g.drop_track(tid, why))
                continue
            plan = g.plan_interception(i, tid, known)
            if plan is not None and plan.status.ok and math.isfinite(plan.time):
                g.follow(i, plan.waypoints, PathKind.REPLAN)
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


def simulate(
    scenario: Scenario,
    config: GameConfig | None = None,
    *,
    policy: Policy | None = None,
    progress: Callable[[float, float], Any] | None = None,
) -> SimulationResult:
    """Play the detection-pursuit game of a scenario.

    If ``config.placement`` is set, the sensors are first placed with
    :func:`mpsensor.placement.place_scenario` (``k = k_partial``); the game
    starts from the placement when it is used
    (:attr:`GameSummary.placement`).

    Parameters
    ----------
    scenario : Scenario
    config : GameConfig, optional
        Default: :meth:`GameConfig.from_scenario` (the file's ``[game]`` table).
    policy : Policy, optional
        Default: the policy named by ``config.policy``
        (:func:`~mpsensor.sim.policies.policy_from_name`; ``"reward"``
        unless the scenario says otherwise).
    progress : callable, optional
        ``progress(t, t_max)`` after every step (a progress bar).

    Returns
    -------
    SimulationResult
        Deterministic for a given ``config.seed``.  Routine solver failures
        (no channel, no interception) only mean that a sensor is not chosen.

    Examples
    --------
    Three sensors along a target's track: each detects it once; the third
    detection makes the track fully observed (``k = 3``) and the fastest
    interceptor pursues and captures it (the default reward policy; the
    capture row shows the pursuer's position, as Table 5.1 does):

    >>> from mpsensor.scenario import Scenario, Sensor, Target, Workspace
    >>> sensors = tuple(Sensor((x, 5.0), 1.0, v_max=1.0, omega_max=2.0) for x in (2.0, 4.0, 6.0))
    >>> sc = Scenario(Workspace(10.0), sensors, (Target((0.0, 5.5), 0.0, 0.5),), k=3)
    >>> res = simulate(sc, GameConfig(dt=0.1, t_max=20.0))
    >>> res.terminated, round(res.end_time, 2)
    (True, 12.58)
    >>> print(res.event_table())
    Event    Time (s)  Position (m)  Sensor  Target
    -------  --------  ------------  ------  ------
    Detect   2.27      (1.13,5.50)   1       1
    Detect   6.27      (3.13,5.50)   2       1
    Detect   10.27     (5.13,5.50)   3       1
    Pursue   10.27     -             2       1
    Detect   10.94     (5.47,5.50)   2       1
    Capture  12.58     (6.15,5.44)   2       1

    With the faithful policy the second detection sends the third sensor to
    the map cell holding the middle of the estimated chord, and the game is
    over sooner:

    >>> fast = simulate(sc, GameConfig(dt=0.1, t_max=20.0, policy="faithful"))
    >>> [(str(e.kind), e.sensor) for e in fast.events_of("deploy")], round(fast.end_time, 2)
    ([('deploy', 2)], 9.91)
    """
    wall0 = _time.perf_counter()
    engine, placement = _prepare(scenario, config, policy, progress, GameState, stacklevel=3)
    return engine.run(wall0, placement)


def _prepare(
    scenario: Scenario,
    config: GameConfig | None,
    policy: Policy | None,
    progress: Callable[[float, float], Any] | None,
    state_type: type[GameState],
    *,
    stacklevel: int,
) -> tuple[_Engine, PlacementSummary | None]:
    """The checks, the placement and the engine of a game (:func:`simulate`,
    :class:`mpsensor.sim.stepping.GameRun`)."""
    check_instance("scenario", scenario, Scenario)
    config = GameConfig.from_scenario(scenario) if config is None else config
    check_instance("config", config, GameConfig, "GameConfig or None")
    if config.controller == "mpc":
        period = config.control_steps() * config.dt
        for i, s in enumerate(scenario.sensors):
            if s.v_max > 0 and s.omega_max is not None and s.omega_max * period > math.pi:
                fail(
                    "config.mpc_period",
                    f"times omega_max of sensors[{i}] ({s.omega_max!r} rad/s) must be <= pi "
                    f"(the MPC's step is {period:g} s: at most half a turn per step)",
                    config.mpc_period,
                )
    _check_limits(scenario, config)
    policy = policy_from_name(config.policy) if policy is None else policy
    if not isinstance(policy, Policy):
        fail("policy", "must implement the Policy protocol", policy)
    if scenario.n_targets == 0:
        text = f"scenario {scenario.name or '(unnamed)'} has no targets: the game is over at t = 0"
        log.warning("%s", text)
        warnings.warn(text, UserWarning, stacklevel=stacklevel)
    placement = None
    place_time = 0.0
    if config.placement is not None:
        placed = place_scenario(
            scenario,
            config.placement,
            rng=config.seed,
            min_separation=config.placement_min_separation,
        )
        scenario, place_time = placed.scenario, placed.wall_time
        res = placed.result
        placement = PlacementSummary(
            method=config.placement,
            status=str(res.status),
            objective=float(res.objective),
            used=placed.used,
            message=placed.message if (placed.message and res.feasible) else None,
        )
    engine = _Engine(scenario, config, policy, progress, place_time, state_type)
    return engine, placement


def _check_limits(scenario: Scenario, config: GameConfig) -> None:
    """The limits of a game (module docstring), before anything is allocated."""
    n, m = scenario.n_sensors, scenario.n_targets
    n_steps = max(1, math.ceil(config.t_max / config.dt - 1e-9))
    if (n_steps + 1) * (n + m) > MAX_RECORDED:
        fail(
            "config.dt",
            f"gives {n_steps + 1:,} recorded states of {n + m} agents: (t_max / dt + 1) x "
            f"(sensors + targets) must be <= {MAX_RECORDED:,} (limit of mpsensor)",
            config.dt,
        )
    expected = config.false_alarm_rate * n * config.t_max
    if expected > MAX_FALSE_ALARMS:
        fail(
            "config.false_alarm_rate",
            f"times {n} sensors and t_max = {config.t_max:g} s gives {expected:,.0f} expected "
            f"false alarms; must be <= {MAX_FALSE_ALARMS:,} per game (limit of mpsensor)",
            config.false_alarm_rate,
        )
    for i, s in enumerate(scenario.sensors):
        if s.v_max <= 0 or s.omega_max is None:
            continue
        for field, value, what in (
            ("omega_max", math.pi / s.omega_max, "a half turn (pi / omega_max)"),
            ("v_max", scenario.side / s.v_max, "a crossing of S (side / v_max)"),
        ):
            if value > MAX_MANOEUVRE_TIME:
                fail(
                    f"scenario.sensors[{i}].{field}",
                    f"makes {what} last {value:.3g} s; must be <= {MAX_MANOEUVRE_TIME:g} s "
                    "(limit of mpsensor: plans that long lose the resolution of their times)",
                    getattr(s, field),
                )
