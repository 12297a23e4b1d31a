r"""The event engine of the game and :func:`simulate`.

Time advances in fixed steps ``dt``.  Within a step both a target and a
sensor move on straight lines (the sensor on the chord of its step; a
reflecting target's step is split at its bounces), so the relative motion
is linear piece by piece and the time at which the distance crosses a
radius from above is the smaller root of a quadratic.  Every event of a
step (an entry into a disk, a capture, a false alarm, a bounce, a target
leaving S) goes into one ``heapq`` queue ordered by ``(time, QueueKind,
sensor, target)``; when a decision changes a sensor's motion inside the
step, its entries and captures for the rest of the step are dropped from
the queue and recomputed from its new motion.  With the MPC controller the
MPC is solved at the start of every ``control_steps`` steps, before the
step's events are computed.
"""

from __future__ import annotations

import heapq
import math
import time as _time
from collections.abc import Callable
from enum import IntEnum
from typing import Any, NamedTuple

import numpy as np

from mpsensor._validation import check_instance, fail
from mpsensor.placement import place_scenario
from mpsensor.scenario import GameConfig, Scenario
from mpsensor.sim.outcomes import (
    ControlSummary,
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
from mpsensor.tracks import Detection

__all__ = ["QueueKind", "simulate"]


class QueueKind(IntEnum):
    """Kinds of the engine's queued events; simultaneous events run in this order."""

    CAPTURE = 0
    DETECT = 1
    FALSE_ALARM = 2
    BOUNCE = 3
    EXIT = 4


class _Entry(NamedTuple):
    """One queued event (ordered as a tuple)."""

    time: float
    kind: QueueKind
    sensor: int  # -1 for an exit or a bounce
    target: int  # -1 for a false alarm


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
    ) -> None:
        self.sc = scenario
        self.cfg = config
        self.policy = policy
        self.progress = progress
        self.g = GameState(scenario, config)
        self.g.module_time["placement"] = placement_time
        self.eps = config.resolved_capture_radius(scenario.side)
        self.inside = np.zeros((scenario.n_sensors, scenario.n_targets), dtype=bool)
        self.radii = scenario.radii
        self.pending: set[int] = set()
        self.pending_tick = -math.inf
        self.next_update = config.coverage_update_interval or math.inf
        self.capturer: dict[int, int] = {}
        self.over = False  # every target captured (the game may play on to rearrange)
        self.rearranged = False

    # -- per-target bookkeeping ----------------------------------------------

    def _add_detection(self, j: int, det: Detection) -> None:
        """A detection of target ``j``; the decisions it triggers."""
        g = self.g
        new_time = g.add_detection(j, det)
        tg = g.targets[j]
        if tg.mode is TargetMode.FULLY_OBSERVED:
            if tg.pursuer is None and new_time and not self.policy.on_fully_observed(g, j):
                self.pending.add(j)
        elif tg.mode is TargetMode.PARTIALLY_OBSERVED and new_time:
            self.policy.on_partially_observed(g, j)

    def _release(self, j: int) -> None:
        self.g.release(j)
        self.pending.discard(j)

    # -- main loop --------------------------------------------------------------

    def run(self, wall0: float, placement: PlacementSummary | None) -> SimulationResult:
        """Play the game; ``wall0``: ``time.perf_counter()`` when :func:`simulate` began."""
        g, sc, cfg = self.g, self.sc, self.cfg
        n, m = sc.n_sensors, sc.n_targets
        n_steps = max(1, math.ceil(cfg.t_max / cfg.dt - 1e-9))
        control_steps = cfg.control_steps()
        times = [0.0]
        states = [np.array([s.state for s in g.sensors])]
        modes = [[s.mode for s in g.sensors]]
        tpos = [self._target_positions(0.0)]
        tstates = [[str(t.mode) for t in g.targets]]
        terminated = m == 0  # no target: the game is over before it starts
        end_time = 0.0 if terminated else cfg.t_max
        self._initial_detections()
        for step in range(0 if terminated else n_steps):
            t_a = step * cfg.dt
            t_b = min(cfg.t_max, (step + 1) * cfg.dt)
            if g.mpc is not None and step % control_steps == 0:
                g.time = t_a
                g.control_tick()
                g.changed = set()
            self._step(t_a, t_b)
            times.append(t_b)
            states.append(np.array([s.state for s in g.sensors]))
            modes.append([s.mode for s in g.sensors])
            tpos.append(self._target_positions(t_b))
            tstates.append([str(t.mode) for t in g.targets])
            if self.progress is not None:
                self.progress(t_b, cfg.t_max)
            if not self.over and all(t.mode is TargetMode.CAPTURED for t in g.targets):
                terminated = self.over = True
                end_time = max(e.time for e in g.events if e.kind is EventKind.CAPTURE)
                if not cfg.final_rearrangement:
                    break
            if self.over and self.rearranged and not any(g.is_moving(i) for i in range(n)):
                break
        last = times[-1]
        events = tuple(sorted(g.events, key=lambda e: e.time))
        wall = _time.perf_counter() - wall0
        summary = GameSummary(
            end_time=end_time,
            terminated=terminated,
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
        )
        return SimulationResult(
            scenario=sc,
            config=cfg,
            events=events,
            times=np.array(times),
            sensor_states=np.array(states).reshape(len(times), n, 3),
            sensor_modes=np.array(modes, dtype=str).reshape(len(times), n),
            target_positions=np.array(tpos).reshape(len(times), m, 2),
            target_states=np.array(tstates, dtype=str).reshape(len(times), m),
            tracks=g.tracks,
            paths=g.planned_paths(last),
            terminated=terminated,
            end_time=end_time,
            summary=summary,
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
                fate, stage, end = TargetFate.NOT_ENTERED, TargetStage.NEVER_DETECTED, None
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
        """Targets with t0 = 0 that start inside a disk are detected at t = 0."""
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
                    self._detect(i, j, p)

    def _detect(self, i: int, j: int, true_pos: np.ndarray) -> None:
        g = self.g
        if self.cfg.p_detect < 1 and not g.rng.random() < self.cfg.p_detect:
            return
        z = g.measure(true_pos)
        det = Detection(g.time, (float(z[0]), float(z[1])), i, j)
        g.log(EventKind.DETECT, det.position, i, j)
        self._add_detection(j, det)

    def _motion_events(self, sensors: list[int], t_from: float, t_b: float, *, fresh: bool):
        """Entries into disks and captures of ``sensors`` in ``[t_from, t_b]``.

        Sensors move on the chord of their motion in the interval; targets
        on their tracks, split at their bounces (a reflecting target moves
        on a straight line between bounces), so that in every piece the
        relative motion is linear and the entry times are exact roots.
        ``fresh``: the sensors' motion changed at ``t_from`` (their inside
        flags are recomputed there, without events).
        """
        g, sc, cfg = self.g, self.sc, self.cfg
        side = sc.side
        idx = np.asarray(sensors, dtype=int)
        p_a = np.array([g.pose(i, t_from)[:2] for i in sensors]).reshape(-1, 2)
        p_b = np.array([g.pose(i, t_b)[:2] for i in sensors]).reshape(-1, 2)
        span = t_b - t_from

        def sensors_at(t: float) -> np.ndarray:
            w = (t - t_from) / span if span > 0 else 0.0
            return p_a + w * (p_b - p_a)

        radii = self.radii[idx]
        grow = radii * (1 + 1e-9)  # on the circle, within rounding, is inside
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
                    out.append(_Entry(ta, QueueKind.DETECT, int(idx[a]), j))
                self.inside[idx, j] = start_in
            elif fresh:
                self.inside[idx, j] = np.hypot(d_start[:, 0], d_start[:, 1]) <= grow
            i = tg.pursuer
            a_p = sensors.index(i) if (i is not None and i in sensors) else None
            since: float | None = None
            if a_p is not None:
                win = tg.close_window
                if win is not None and win.pursuer == i and win.entry <= ta <= win.exit + 1e-12:
                    since = win.since
                tg.close_window = None
            capture_queued = False
            for s0, s1 in zip(cuts[:-1], cuts[1:], strict=True):
                d0 = tgt.position(s0, side)[None, :] - sensors_at(s0)
                d1 = tgt.position(s1, side)[None, :] - sensors_at(s1)
                end_in = np.hypot(d1[:, 0], d1[:, 1]) <= grow
                frac = _entry_fraction(d0, d1, radii)  # outside at s0, on the circle later
                entered = ~self.inside[idx, j] & (np.isfinite(frac) | end_in)
                frac = np.where(np.isfinite(frac), frac, 1.0)
                for a in np.flatnonzero(entered):
                    t_det = s0 + float(frac[a]) * (s1 - s0)
                    out.append(_Entry(t_det, QueueKind.DETECT, int(idx[a]), j))
                self.inside[idx, j] = end_in
                if a_p is None or i is None:
                    continue
                iv = _inside_interval(d0[a_p], d1[a_p], self.eps)
                if iv is None:
                    since = None
                    continue
                t_in, t_out = s0 + iv[0] * (s1 - s0), s0 + iv[1] * (s1 - s0)
                since = since if (since is not None and iv[0] == 0.0) else t_in
                tg.close_window = CloseWindow(i, since, t_in, t_out)
                due = since + cfg.capture_timeframe
                if not capture_queued and due <= t_out + 1e-12:
                    out.append(_Entry(max(due, s0), QueueKind.CAPTURE, i, j))
                    capture_queued = True
                if iv[1] < 1.0:
                    since = None
        return out

    def _step(self, t_a: float, t_b: float) -> None:
        g, sc, cfg = self.g, self.sc, self.cfg
        n = sc.n_sensors
        h = t_b - t_a
        g.time = t_a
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
        if cfg.false_alarm_rate > 0:
            for i in range(n):
                for _ in range(int(g.rng.poisson(cfg.false_alarm_rate * h))):
                    u = float(g.rng.random())
                    queue.append(_Entry(t_a + u * h, QueueKind.FALSE_ALARM, i, -1))
        heapq.heapify(queue)
        while queue:
            t_e, kind, i, j = heapq.heappop(queue)
            g.time = t_e
            g.changed = set()
            if kind is QueueKind.CAPTURE:
                self._capture(i, j, t_e)
            elif kind is QueueKind.DETECT:
                if g.in_game(j, t_e):
                    self._detect(i, j, g.target_position(j, t_e))
            elif kind is QueueKind.FALSE_ALARM:
                self._false_alarm(i, t_e)
            elif kind is QueueKind.BOUNCE:
                self._bounce(j, t_e)
            else:
                self._exit(j, t_e)
            if g.changed:  # new motion from t_e: redo its entries and captures
                moved = sorted(g.changed)
                queue = [
                    e
                    for e in queue
                    if not (
                        e.kind in (QueueKind.CAPTURE, QueueKind.DETECT) and e.sensor in g.changed
                    )
                ]
                queue += self._motion_events(moved, t_e, t_b, fresh=True)
                heapq.heapify(queue)
                g.changed = set()
        # end of step: every sensor to t_b
        g.time = t_b
        for i in range(n):
            g.advance(i, t_b)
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
        g = self.g
        tg = g.targets[j]
        if tg.pursuer != i or tg.mode in _OUT:
            return
        p = g.target_position(j, t_e)
        g.log(EventKind.CAPTURE, (float(p[0]), float(p[1])), i, j)
        tg.left_at, tg.stage_at_exit = t_e, g.stage(j)
        self.capturer[j] = i
        self._release(j)
        tg.mode = TargetMode.CAPTURED
        # a sensor is free again: replay the observation round of the
        # partially observed targets that nobody is deployed for
        for jj, other in enumerate(g.targets):
            if other.mode is TargetMode.PARTIALLY_OBSERVED and jj not in g.deployed_for:
                g.interrupted.add(jj)

    def _exit(self, j: int, t_e: float) -> None:
        g = self.g
        tg = g.targets[j]
        if tg.mode is not TargetMode.CAPTURED:
            p = g.target_position(j, t_e)
            g.log(EventKind.ESCAPE, (float(p[0]), float(p[1])), None, j)
            tg.left_at, tg.stage_at_exit = t_e, g.stage(j)
            self._release(j)
            tg.mode = TargetMode.ESCAPED

    def _bounce(self, j: int, t_e: float) -> None:
        """A reflecting target hit a wall: log it and restart its track."""
        g = self.g
        if not g.in_game(j, t_e):
            return
        p = g.target_position(j, t_e)
        g.log(EventKind.BOUNCE, (float(p[0]), float(p[1])), None, j, "track restarted")
        g.restart_track(j)
        self.pending.discard(j)

    def _false_alarm(self, i: int, t_e: float) -> None:
        g = self.g
        c = g.pose(i, t_e)[:2]
        rho = self.radii[i] * math.sqrt(float(g.rng.random()))
        phi = 2 * math.pi * float(g.rng.random())
        z = c + rho * np.array([math.cos(phi), math.sin(phi)])
        z = np.clip(z, 0.0, self.sc.side)
        live = [j for j in range(self.sc.n_targets) if g.in_game(j, t_e)]
        j = int(live[int(g.rng.integers(len(live)))]) if live else None
        detail = "truth: no target" + ("" if j is None else f"; associated with target {j + 1}")
        g.log(EventKind.FALSE_ALARM, (float(z[0]), float(z[1])), i, j, detail)
        if j is not None:
            self._add_detection(j, Detection(t_e, (float(z[0]), float(z[1])), i, None))

    def _replans(self, t: float) -> None:
        g, cfg = self.g, self.cfg
        for i, s in enumerate(g.sensors):
            if s.mode != SensorMode.PURSUIT or s.pursuing is None:
                continue
            if t - s.last_plan + 1e-9 < cfg.replan_interval:
                continue
            s.last_plan = t
            plan = g.plan_interception(i, s.pursuing)
            if plan is not None and plan.status.ok and math.isfinite(plan.time):
                g.follow(i, plan.waypoints, PathKind.REPLAN)
        if not (self.pending or g.interrupted):
            return
        if t - self.pending_tick + 1e-9 < cfg.replan_interval:
            return
        self.pending_tick = t
        for j in sorted(g.interrupted):
            g.interrupted.discard(j)
            if g.targets[j].mode is TargetMode.PARTIALLY_OBSERVED and j not in g.deployed_for:
                self.policy.on_partially_observed(g, j)
        for j in sorted(self.pending):
            tg = g.targets[j]
            if tg.pursuer is not None or tg.mode is not TargetMode.FULLY_OBSERVED:
                self.pending.discard(j)
            elif self.policy.on_fully_observed(g, j):
                self.pending.discard(j)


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
    policy = policy_from_name(config.policy) if policy is None else policy
    if not isinstance(policy, Policy):
        fail("policy", "must implement the Policy protocol", policy)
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
    engine = _Engine(scenario, config, policy, progress, place_time)
    return engine.run(wall0, placement)
