r"""The event sources of a game (:class:`EventSources`): its queue and the handlers.

The exact event times of :mod:`mpsensor.sim` ("Events") come from the
sensors' footprints (:meth:`mpsensor.footprint.Footprint.entry_fraction`;
the capture disk is a :class:`~mpsensor.footprint.DiskFootprint`), a
target's step split at its course changes
(:meth:`EventSources.course_changes`).  Every event of a step goes into one
``heapq`` queue ordered by ``(time, QueueKind, sensor, target)``; when a
decision changes a sensor's motion inside the step, its entries and
captures for the rest of the step are recomputed.

Detections go to the network's tracker (:meth:`GameState.observe
<mpsensor.sim.state.GameState.observe>`) without their target; the
decisions that follow (:class:`~mpsensor.sim.decisions.Decisions`) are
about tracks.  The tracker's deletions by time (a track whose estimate has
left S) are queued at their exact times
(:meth:`mpsensor.association.Associator.next_expiry`), so that a pursuer
stops when its track says its target has left, not a step later.  A
capture drops the track the capture point names
(:meth:`EventSources.captured_track`), not always the pursued one.
"""

from __future__ import annotations

import dataclasses
import heapq
import math
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from mpsensor.association import MAX_BATCH
from mpsensor.footprint import DiskFootprint, containment, entry_fractions
from mpsensor.scenario import AssociationMode, DetectionDraws, DetectionModel
from mpsensor.sim.agents import CloseWindow
from mpsensor.sim.decisions import Decisions
from mpsensor.sim.guidance import follow_plan
from mpsensor.sim.outcomes import TargetStage
from mpsensor.sim.records import EventKind, PathKind, SensorMode, TargetMode
from mpsensor.sim.state import GameState
from mpsensor.tracks import Detection, DiskEntry

__all__ = ["EventSources", "QueueKind"]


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

#: Relative growth of a footprint in the entry model's inside tests: on the
#: boundary, within rounding, is inside.
_ON = 1e-9


class EventSources:
    """The events of a game's steps: computed, queued and handled.

    Parameters
    ----------
    game : GameState
    decisions : Decisions
        The policy's decisions, called for the tracks that changed.
    """

    def __init__(self, game: GameState, decisions: Decisions) -> None:
        sc, config = game.scenario, game.config
        self.g = game
        self.sc = sc
        self.cfg = config
        self.decisions = decisions
        self.eps = config.resolved_capture_radius(sc.side)
        self.capture = DiskFootprint(self.eps)  # "close": within eps of a target
        self.inside = np.zeros((sc.n_sensors, sc.n_targets), dtype=bool)
        self.footprints = [s.footprint for s in sc.sensors]
        self.entry_model = config.detection_model is DetectionModel.ENTRY
        self.truth = config.association is AssociationMode.TRUTH
        self.queue: list[_Entry] = []
        self.t_end_step = 0.0
        # per sensor: the chord it moves on now (start time, start point, velocity)
        self.chord: dict[int, tuple[float, np.ndarray, np.ndarray]] = {}
        self.appears: set[tuple[int, int]] = set()  # (sensor, target): appears inside
        # detection_draws = "pair": a stream per (sensor, target), made at its first draw
        self.pair_draws = config.detection_draws is DetectionDraws.PAIR
        self._pair_rngs: dict[tuple[int, int], np.random.Generator] = {}

    def detection_draw(self, i: int, j: int) -> float:
        """The uniform draw in [0, 1) of sensor ``i``'s next detection decision on
        target ``j`` (a hit when below ``p_detect``): from the game's stream, or
        with ``detection_draws = "pair"`` the next one of the pair's own stream
        (``SeedSequence(seed, spawn_key=(i, j))``)."""
        if not self.pair_draws:
            return float(self.g.rng.random())
        rng = self._pair_rngs.get((i, j))
        if rng is None:
            seq = np.random.SeedSequence(self.cfg.seed, spawn_key=(i, j))
            rng = self._pair_rngs[(i, j)] = np.random.default_rng(seq)
        return float(rng.random())

    def course_changes(self, j: int, t_from: float, t_to: float) -> list[float]:
        """The times target ``j`` changes course in ``[t_from, t_to]`` (s), from
        its motion (:mod:`mpsensor.scenario.motion`: the bounces of ``Reflect``,
        none for ``Straight``).  Every piece of motion between them is a
        straight line."""
        motion = self.g.targets[j].motion
        return [float(b) for b in motion.course_changes(t_from, t_to, self.sc.side)]

    def observe(self, detections: list[Detection]) -> None:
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
            self.decisions.decide(decide)
        self._queue_expiry()

    def _queue_expiry(self) -> None:
        """Queue the tracker's next deletion by time in this step, if any."""
        te = self.g.book.next_expiry(self.t_end_step)
        if te is not None:
            heapq.heappush(self.queue, _Entry(te, QueueKind.EXPIRE, -1, -1))

    def initial_detections(self) -> None:
        """Targets with t0 = 0 that start inside a footprint are detected at t = 0
        (entry model; with the scan model the scan at 0 sees them)."""
        g = self.g
        g.time = 0.0
        for j, tgt in enumerate(self.sc.targets):
            if tgt.t0 > 0:
                continue
            g.targets[j].appeared = True
            p = tgt.origin
            for i in range(self.sc.n_sensors):
                if self.footprints[i].contains(g.sensors[i].state[:2], p, rtol=_ON):
                    self.inside[i, j] = True
                    if self.entry_model:
                        self._detect(i, j, p, entry=False)

    def _detect(self, i: int, j: int, true_pos: np.ndarray, *, entry: bool = True) -> None:
        """Sensor ``i`` detects target ``j`` now (entry model), with ``p_detect``.

        ``entry``: the target entered the disk (the detection carries how the
        disk moved, :class:`~mpsensor.tracks.DiskEntry`); False: it appeared
        inside it."""
        g = self.g
        if self.cfg.p_detect < 1 and not self.detection_draw(i, j) < self.cfg.p_detect:
            return
        z = g.measure(true_pos)
        disk = self._disk_entry(i) if entry else None
        self.observe([Detection(g.time, (float(z[0]), float(z[1])), i, j, disk)])

    def _disk_entry(self, i: int) -> DiskEntry:
        """Where sensor ``i``'s disk is now and how it moves: on the chord its
        entries were computed on (so the relative velocity points into it)."""
        t_from, p_from, vel = self.chord.get(i, (self.g.time, self.g.pose(i)[:2], np.zeros(2)))
        c = p_from + (self.g.time - t_from) * vel
        fp = self.footprints[i]
        r = float(fp.radius) if type(fp) is DiskFootprint else None
        return DiskEntry((float(c[0]), float(c[1])), (float(vel[0]), float(vel[1])), r)

    def _motion_events(self, sensors: list[int], t_from: float, t_b: float, *, fresh: bool):
        """Entries into footprints and captures of ``sensors`` in ``[t_from, t_b]``.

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

        fps = [self.footprints[i] for i in sensors]
        pursuers = [a for a, i in enumerate(sensors) if g.sensors[i].mode is SensorMode.PURSUIT]
        out: list[_Entry] = []
        for j, tg in enumerate(g.targets):
            if tg.mode in _OUT:
                continue
            if tg.t0 > t_b or tg.t_exit <= t_from:
                continue
            tgt = tg.motion
            ta = max(t_from, tg.t0)
            cuts = [ta, *(b for b in self.course_changes(j, ta, t_b) if b < t_b), t_b]
            if fresh or not tg.appeared:
                q = tgt.position(ta, side)[None, :]
                start_in = containment(fps, sensors_at(ta), q, rtol=_ON)
                if not tg.appeared:  # appears at t0: inside at once counts as an entry
                    for a in np.flatnonzero(start_in):
                        if self.entry_model:
                            out.append(_Entry(ta, QueueKind.DETECT, int(idx[a]), j))
                            self.appears.add((int(idx[a]), j))
                self.inside[idx, j] = start_in
            since: dict[int, float | None] = {}
            for a in pursuers:
                win = tg.close.pop(sensors[a], None)
                ok = win is not None and win.entry <= ta <= win.exit + 1e-12
                since[a] = win.since if (ok and win is not None) else None
            queued: set[int] = set()
            for s0, s1 in zip(cuts[:-1], cuts[1:], strict=True):
                d0 = tgt.position(s0, side)[None, :] - sensors_at(s0)
                c1, q1 = sensors_at(s1), tgt.position(s1, side)[None, :]
                d1 = q1 - c1
                end_in = containment(fps, c1, q1, rtol=_ON)
                frac = entry_fractions(fps, d0, d1)  # outside at s0, on the boundary later
                entered = ~self.inside[idx, j] & (np.isfinite(frac) | end_in)
                frac = np.where(np.isfinite(frac), frac, 1.0)
                if self.entry_model:
                    for a in np.flatnonzero(entered):
                        t_det = s0 + float(frac[a]) * (s1 - s0)
                        out.append(_Entry(t_det, QueueKind.DETECT, int(idx[a]), j))
                self.inside[idx, j] = end_in
                for a in pursuers:
                    i = sensors[a]
                    iv = self.capture.inside_interval(d0[a], d1[a])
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

    def play(self, t_a: float, t_b: float) -> None:
        """The events of the step ``[t_a, t_b]`` (s), in time order."""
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
            if t_a <= tg.t_exit <= t_b:  # <=: a target steered out at t_a
                queue.append(_Entry(tg.t_exit, QueueKind.EXIT, -1, j))
            for b in self.course_changes(j, t_a, t_b):
                queue.append(_Entry(b, QueueKind.BOUNCE, -1, j))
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
                self.decisions.decide(g.expire())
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

    def _capture(self, i: int, j: int, t_e: float) -> None:
        """Pursuer ``i`` stayed close to target ``j`` for the capture timeframe.

        The network drops the track :meth:`captured_track` names (the live
        track nearest the capture point, else the pursued one).  When that is
        not the pursued track (the pursuer caught another target on its way),
        the pursuit of its own track goes on: it re-plans from now, and the
        capture's detail says so; a sensor that pursued the dropped track
        stops with a ``"cancel"`` event naming the capturing sensor (from 1)."""
        g = self.g
        tg = g.targets[j]
        s = g.sensors[i]
        if s.mode is not SensorMode.PURSUIT or tg.mode in _OUT:
            return
        tid = s.pursuing
        drop, detail = self.captured_track(i, t_e)
        p = g.target_position(j, t_e)
        g.log(EventKind.CAPTURE, (float(p[0]), float(p[1])), i, j, detail, track=drop)
        tg.left_at, tg.stage_at_exit = t_e, TargetStage.PURSUED
        tg.mode = TargetMode.CAPTURED
        tg.captured_by = i
        decide: list[int] = []
        if drop is not None and drop in g.live_tracks:
            for k, other in enumerate(g.sensors):  # another pursuer of the caught target
                if k != i and other.pursuing == drop:
                    why = f"track {drop} dropped: sensor {i + 1}'s capture was nearest it"
                    g.end_pursuit(k, drop, why)
            decide = g.drop_track(drop, "captured")
        if drop is not None:
            self.decisions.pending.discard(drop)
        if drop != tid and tid is not None and s.pursuing == tid and tid in g.live_tracks:
            s.last_plan = t_e  # its own pursuit goes on: a re-plan from now
            follow_plan(g, i, g.planner.plan_interception(i, tid), PathKind.REPLAN)
        # a sensor is free again: replay the observation round of the
        # partially observed tracks that nobody is deployed for
        for other, rec in sorted(g.live_tracks.items()):
            if rec.mode is TargetMode.PARTIALLY_OBSERVED and other not in g.deployed_for:
                g.interrupted.add(other)
        self.decisions.decide(decide)
        self._queue_expiry()

    def captured_track(self, i: int, t_e: float) -> tuple[int | None, str]:
        r"""The track the network drops when pursuer ``i`` captures at ``t_e``, and
        the capture's log detail.

        The network does not know which target it caught, but it knows where:
        the pursuer's position :math:`p`.  The caught target is within the
        capture radius :math:`\varepsilon` of :math:`p`, and a track of it
        holds it within its gate radius :math:`g(t_e)` about its estimate
        (:meth:`~mpsensor.sim.network.TrackBook.gate_radius`, the tracker's
        gate probability; noise-free: rounding only).  So a track of the
        caught target has its estimate at ``t_e`` within the gate
        :math:`\varepsilon + g(t_e)` of :math:`p`.  The pursued track is
        dropped when it lies within its gate (it is consistent with the
        capture and the pursuer was sent for it; geometry cannot tell two
        tracks near one capture apart); else the live track with an estimate
        nearest :math:`p` within its gate (ties: the lowest id); else, with
        none, the pursued track (the rule before this test).

        The rule is the same under ground-truth association: it reads only
        what the network knows (the pursuer's position, the live tracks'
        estimates and gates), never the caught target, so that a game whose
        tracker groups the detections as ground truth does plays the same
        events as the oracle's (issue 21's "identical to ground truth"
        compares the event logs).  Before, the oracle always dropped the
        pursued track, which alone made random game 12 depart (its pursuer
        caught another target on its way).

        Returns
        -------
        track : int or None
            The track to drop (None: the pursuer pursued none).
        detail : str
            Empty when the pursued track is dropped; else which track was
            dropped, its distance and gate (m), and that the pursuit goes on.
        """
        g = self.g
        tid = g.sensors[i].pursuing
        p = g.pose(i, t_e)[:2]
        best: tuple[float, int, float] | None = None  # (distance, id, gate), m
        for other, rec in sorted(g.live_tracks.items()):
            est = rec.track.estimate
            if est is None:
                continue
            d = float(np.hypot(*(est.position_at(t_e) - p)))
            gate = self.eps + g.book.gate_radius(other, t_e)
            if d > gate:
                continue
            if other == tid:
                return tid, ""  # the pursued track is consistent with the capture
            if best is None or d < best[0]:
                best = (d, other, gate)
        if best is None:
            return tid, ""
        d, drop, gate = best
        return drop, (
            f"pursuing track {tid}; track {drop} dropped: nearest the capture point "
            f"({d:.4g} m, gate {gate:.4g} m); the pursuit of track {tid} goes on"
        )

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
            self.decisions.decide(g.restart_track(j))
            self._queue_expiry()

    def _footprint_point(self, i: int, t_e: float) -> tuple[float, float]:
        """A uniform point of sensor ``i``'s footprint at ``t_e`` (clipped to S)."""
        g = self.g
        (q,) = self.footprints[i].sample(g.pose(i, t_e)[:2], 1, g.rng)
        z = np.clip(q, 0.0, self.sc.side)
        return float(z[0]), float(z[1])

    def _false_alarm(self, i: int, t_e: float) -> None:
        """A false alarm of sensor ``i`` (entry model): a detection for the
        tracker, reported like an entry into the footprint."""
        z = self._footprint_point(i, t_e)
        self.observe([Detection(t_e, z, i, None, self._disk_entry(i))])

    def _scan(self, t_s: float) -> None:
        """Every sensor looks now (scan model): each target inside its footprint is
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
                if not self.footprints[i].contains(c, q):
                    continue
                if cfg.p_detect < 1 and not self.detection_draw(i, j) < cfg.p_detect:
                    continue
                z = g.measure(q)
                dets.append(Detection(t_s, (float(z[0]), float(z[1])), i, j))
            if mean_fa > 0:
                for _ in range(int(g.rng.poisson(mean_fa))):
                    dets.append(Detection(t_s, self._footprint_point(i, t_s), i, None))
        if dets:
            self.observe(dets)
