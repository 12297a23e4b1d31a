r"""The state of a running game and the actions of a policy (:class:`GameState`).

A :class:`GameState` holds the mutable state of every sensor
(:class:`SensorState`) and target (:class:`TargetState`), the event log, the
planned paths and the track fits.  The event engine
(:mod:`mpsensor.sim.engine`) and the policies (:mod:`mpsensor.sim.policies`)
act on it through its public methods only.  It plans nothing itself: the
planners are :mod:`mpsensor.channel`'s, where a plan starts is
:meth:`mpsensor.decomposition.CellDecomposition.free_start`, and the
reference a sensor follows is :func:`mpsensor.control.collision_safe_reference`,
whose piecewise constant controls it integrates exactly
(:func:`mpsensor.control.unicycle_step`).
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable, Sequence
from typing import Any, TypeVar

import networkx as nx
import numpy as np

from mpsensor._validation import check_choice
from mpsensor.channel import (
    ChannelResult,
    PursuitPlan,
    plan_detection,
    plan_interception,
    plan_pursuit_path,
)
from mpsensor.control import Reference, collision_safe_reference, unicycle_step
from mpsensor.decomposition import CellDecomposition, decompose
from mpsensor.scenario import Controller, GameConfig, Platform, Scenario
from mpsensor.sim.agents import (
    CloseWindow,
    SensorState,
    TargetState,
    integrate_reference,
    path_duration,
)
from mpsensor.sim.outcomes import SAME_TIME_TOL, TargetStage
from mpsensor.sim.records import (
    MODULES,
    Event,
    EventKind,
    PathKind,
    PlannedPath,
    SensorMode,
    TargetMode,
    observation_mode,
)
from mpsensor.sim.tracking import MPCDriver
from mpsensor.tracks import Detection, TrackEstimate, distinct_times, fit_track

__all__ = [
    "CloseWindow",
    "GameState",
    "SensorState",
    "TargetState",
]

_TIME_TOL = SAME_TIME_TOL  # detections closer than this (s) are at the same moment (Def. 2.3)

T = TypeVar("T")


class GameState:
    """The mutable state of a running game, and the actions of a policy.

    Policies read ``scenario``, ``config``, ``time``, ``deployed_for`` (per
    sensor: the target of its detection deployment, ``"coverage"`` for a
    coverage update, ``None``), and call :meth:`partial_tracks`,
    :meth:`estimate`, :meth:`sensor_indices`, :meth:`has_detected`,
    :meth:`is_moving`, :meth:`plan_detection`, :meth:`plan_interception`,
    :meth:`deploy` and :meth:`pursue`.

    Attributes
    ----------
    scenario : Scenario
    config : GameConfig
    time : float
        Now, s.
    sensors : list of SensorState
    targets : list of TargetState
    events : list of Event
        In the order they were logged.
    tracks : dict
        target -> list of ``(time, TrackEstimate)``.
    module_time : dict
        Wall time per module of :data:`~mpsensor.sim.records.MODULES`, s.
    deployed_for : list
    interrupted : set of int
        Partially observed targets whose observation round is played again.
    changed : set of int
        Sensors whose motion changed now (the engine recomputes their events).
    rng : numpy.random.Generator
        Every random draw of the game.
    """

    def __init__(self, scenario: Scenario, config: GameConfig) -> None:
        self.scenario = scenario
        self.config = config
        self.side = scenario.side
        self.time = 0.0
        self.events: list[Event] = []
        self.tracks: dict[int, list[tuple[float, TrackEstimate]]] = {
            j: [] for j in range(scenario.n_targets)
        }
        self.module_time = dict.fromkeys(MODULES, 0.0)
        self.sensors = [
            SensorState(np.array([*s.position, s.heading], dtype=float)) for s in scenario.sensors
        ]
        self.targets = [TargetState(t.t0, t.exit_time(self.side)) for t in scenario.targets]
        self.deployed_for: list[int | str | None] = [None] * scenario.n_sensors
        self.interrupted: set[int] = set()
        self.changed: set[int] = set()
        self.rng = np.random.default_rng(config.seed)
        self.k = scenario.k
        self.k_partial = max(2, scenario.k_partial)
        self._robust = config.false_alarm_rate > 0
        self._dec_cache: dict[Any, CellDecomposition] = {}
        self._safe: list[Platform | None] = [
            None if s.platform is None else s.platform.rotation_safe() for s in scenario.sensors
        ]
        # planned paths: [time, sensor, kind, waypoints, end], and each sensor's open one
        self._paths: list[list[Any]] = []
        self._open: dict[int, int] = {}
        #: The tracking MPCs (``controller = "mpc"``), else None.
        self.mpc: MPCDriver | None = (
            MPCDriver(scenario.sensors, config, scenario.side)
            if config.controller is Controller.MPC
            else None
        )

    # -- queries ------------------------------------------------------------

    def pose(self, i: int, t: float | None = None) -> np.ndarray:
        """Pose ``[x, y, theta]`` of sensor ``i`` at time ``t`` (default now), a new array.

        With the exact controller, the reference's controls integrated
        exactly; with the MPC, the control held since the last solve."""
        t = self.time if t is None else t
        s = self.sensors[i]
        if self.mpc is not None:
            if t <= s.t_state or not s.u.any():
                return s.state.copy()
            return unicycle_step(s.state, s.u, t - s.t_state)
        state, _ = integrate_reference(s.state, s.ref, s.t_state - s.ref_start, t - s.ref_start)
        return np.array(state, dtype=float)

    def positions(self) -> np.ndarray:
        """Sensor positions now, shape (N, 2)."""
        return np.array([self.pose(i)[:2] for i in range(len(self.sensors))])

    def sensor_indices(
        self, *, mode: SensorMode | str | None = None, mobile: bool | None = None
    ) -> list[int]:
        """Sensors in a mode and/or (not) mobile (``v_max > 0``), increasing."""
        out = []
        for i, (s, spec) in enumerate(zip(self.sensors, self.scenario.sensors, strict=True)):
            if mode is not None and s.mode != mode:
                continue
            if mobile is not None and (spec.v_max > 0) != mobile:
                continue
            out.append(i)
        return out

    def has_detected(self, sensor: int, target: int) -> bool:
        """Whether ``sensor`` has a detection of ``target`` (false alarms included)."""
        return any(d.sensor == sensor for d in self.targets[target].detections)

    def is_moving(self, sensor: int) -> bool:
        """Whether the sensor still has a reference to follow now (with the MPC:
        until it has arrived at the reference's end and stopped)."""
        s = self.sensors[sensor]
        if self.mpc is not None:
            return s.ref is not None
        return s.ref is not None and self.time - s.ref_start < s.ref.t_end

    def target_position(self, target: int, t: float | None = None) -> np.ndarray:
        """True position of a target at time ``t`` (default now), m."""
        t = self.time if t is None else t
        return self.scenario.targets[target].position(t, self.side)

    def stage(self, target: int) -> TargetStage:
        """How far the network has got with a target now (:class:`TargetStage`)."""
        tg = self.targets[target]
        if tg.pursuer is not None:
            return TargetStage.PURSUED
        return {
            TargetMode.UNOBSERVED: TargetStage.NEVER_DETECTED,
            TargetMode.SEEN: TargetStage.SEEN,
            TargetMode.PARTIALLY_OBSERVED: TargetStage.PARTIALLY_OBSERVED,
            TargetMode.FULLY_OBSERVED: TargetStage.FULLY_OBSERVED,
        }.get(tg.mode, TargetStage.PURSUED)

    def estimate(self, target: int) -> TrackEstimate | None:
        """Latest track estimate of a target (None before 2 detection times)."""
        return self.targets[target].estimate

    def partial_tracks(self) -> list[tuple[int, TrackEstimate]]:
        """``(target, estimate)`` of every partially observed target."""
        return [
            (j, t.estimate)
            for j, t in enumerate(self.targets)
            if t.mode is TargetMode.PARTIALLY_OBSERVED and t.estimate is not None
        ]

    def in_game(self, target: int, t: float) -> bool:
        """Whether a target is in the game at time ``t``: entered, not left S,
        not captured."""
        tg = self.targets[target]
        return (
            tg.t0 <= t + 1e-12
            and t < tg.t_exit
            and tg.mode not in (TargetMode.CAPTURED, TargetMode.ESCAPED)
        )

    # -- planning -----------------------------------------------------------

    def timed(self, module: str, fn: Callable[[], T]) -> T:
        """``fn()``, its wall time added to ``module_time[module]``."""
        t0 = _time.perf_counter()
        try:
            return fn()
        finally:
            self.module_time[module] += _time.perf_counter() - t0

    def remaining_track(self, target: int) -> np.ndarray | None:
        """The part of a target's estimated chord in S still ahead of it now,
        shape (2, 2) (from its estimated position, or the entry point if it is
        not in S yet, to the exit point); None if it has no estimate or is
        estimated to have left S."""
        est = self.targets[target].estimate
        chord = None if est is None else est.chord(self.side)
        if chord is None or est is None:
            return None
        u = est.velocity / est.speed
        q = est.position_at(self.time)
        s_in, s_out = float((chord[0] - q) @ u), float((chord[1] - q) @ u)
        if s_out <= 1e-9 * self.side:
            return None
        return np.vstack([chord[0] if s_in > 0 else q, chord[1]])

    def decomposition(
        self, sensor: int, tracks: Sequence[tuple[int, TrackEstimate]]
    ) -> CellDecomposition:
        """Cells of a sensor's configuration space with the C-targets of the
        remaining parts (:meth:`remaining_track`) of ``tracks`` now.

        The configuration space is that of the sensor's rotation-safe
        footprint (:meth:`mpsensor.scenario.Platform.rotation_safe`), so that
        a reference point in :math:`\\mathcal C_{free}` is collision-free at
        every heading.  The C-target of a track is the pill around the part
        of its estimated chord still ahead of the target (the paper grows the
        whole ray; the part behind the target cannot give a new detection).
        Cached by (platform, radius, tracks and their fits, time).
        """
        spec = self.scenario.sensors[sensor]
        segments = [self.remaining_track(j) for j, _ in tracks]
        segments = [seg for seg in segments if seg is not None]
        key = (
            spec.platform,
            spec.radius,
            tuple((j, len(self.tracks[j])) for j, _ in tracks),
            self.time if segments else None,
        )
        dec = self._dec_cache.get(key)
        if dec is None:
            dec = self.timed(
                "decomposition",
                lambda: decompose(
                    self.scenario.workspace, self._safe[sensor], spec.radius, segments
                ),
            )
            # keep the obstacle-only cells and those of the current round
            self._dec_cache = {
                k: v for k, v in self._dec_cache.items() if k[3] is None or k[3] == self.time
            }
            self._dec_cache[key] = dec
        return dec

    def _free_start(self, sensor: int, dec: CellDecomposition, point: np.ndarray):
        """Where the sensor's plans start (within one rotation-safe
        circumradius plus ``1e-6 L`` of its position)."""
        plat = self._safe[sensor]
        reach = (0.0 if plat is None else plat.circumradius) + 1e-6 * self.side
        return dec.free_start(point, reach=reach)

    def plan_detection(
        self, sensor: int, tracks: Sequence[tuple[int, TrackEstimate]]
    ) -> ChannelResult | None:
        """:func:`mpsensor.channel.plan_detection` for a sensor now (None if it failed).

        A sensor outside :math:`\\mathcal C_{free}` plans from the nearest
        point of a cell (:meth:`~mpsensor.decomposition.CellDecomposition.free_start`).
        """
        dec = self.decomposition(sensor, tracks)
        sc = self.scenario
        positions = self.positions()
        start = self._free_start(sensor, dec, positions[sensor])
        if start is None:
            return None
        positions[sensor] = start
        try:
            return self.timed(
                "plan_detection",
                lambda: plan_detection(
                    dec,
                    positions,
                    sc.radii,
                    sc.side,
                    max(1, sc.k_partial),
                    sensor,
                    coverage=sc.coverage,
                ),
            )
        except nx.NetworkXException:
            return None

    def _measured_state(self, sensor: int, target: int) -> tuple[np.ndarray, np.ndarray] | None:
        """Position now and velocity of a target as the pursuer knows them:
        the track estimate, or, while the target is inside the pursuer's own
        disk, its measured position (true + noise) with the estimated velocity."""
        est = self.targets[target].estimate
        if est is None:
            return None
        pos = est.position_at(self.time)
        true = self.target_position(target)
        if np.hypot(*(true - self.pose(sensor)[:2])) <= self.scenario.sensors[sensor].radius:
            pos = self.measure(true)
        return pos, est.velocity

    def plan_interception(self, sensor: int, target: int) -> PursuitPlan | None:
        """:func:`mpsensor.channel.plan_interception` for a sensor and target now."""
        spec = self.scenario.sensors[sensor]
        known = self._measured_state(sensor, target)
        if known is None or spec.omega_max is None or spec.v_max <= 0:
            return None
        dec = self.decomposition(sensor, ())
        pose = self.pose(sensor)
        start = self._free_start(sensor, dec, pose[:2])
        if start is None:
            return None
        pose[:2] = start
        try:
            return self.timed(
                "plan_interception",
                lambda: plan_interception(
                    dec,
                    pose,
                    spec.v_max,
                    spec.omega_max,
                    known[0],
                    known[1],
                    workspace=self.scenario.workspace,
                ),
            )
        except nx.NetworkXException:
            return None

    def plan_path(self, sensor: int, goal: np.ndarray) -> ChannelResult | None:
        """The obstacle-free shortest path of a sensor to ``goal`` now
        (:func:`mpsensor.channel.plan_pursuit_path` on its obstacle-only cells,
        from :meth:`~mpsensor.decomposition.CellDecomposition.free_start`);
        None if the sensor cannot move or no path exists."""
        spec = self.scenario.sensors[sensor]
        if spec.v_max <= 0 or spec.omega_max is None:
            return None
        dec = self.decomposition(sensor, ())
        start = self._free_start(sensor, dec, self.pose(sensor)[:2])
        if start is None:
            return None
        path = self.timed("plan_detection", lambda: plan_pursuit_path(dec, start, goal))
        return path if path.status.ok else None

    def travel_time(self, sensor: int, waypoints: np.ndarray) -> float:
        """How long the sensor takes from its pose now along ``waypoints``, s
        (:func:`~mpsensor.sim.agents.path_duration`; timed as ``"trajectory"``);
        inf if it cannot move."""
        spec = self.scenario.sensors[sensor]
        if spec.v_max <= 0 or spec.omega_max is None:
            return math.inf
        pose, v, w = self.pose(sensor), spec.v_max, spec.omega_max
        return self.timed("trajectory", lambda: path_duration(pose, waypoints, v, w, self.side))

    def measure(self, point: np.ndarray) -> np.ndarray:
        """A measurement of a true position: ``point`` plus Gaussian noise of
        standard deviation ``config.measurement_noise`` on each coordinate."""
        sigma = self.config.measurement_noise
        return point + (self.rng.normal(0.0, sigma, 2) if sigma > 0 else np.zeros(2))

    # -- actions ------------------------------------------------------------

    def advance(self, sensor: int, t: float) -> None:
        """Integrate a sensor along its reference (or its held MPC control) up to time ``t``."""
        s = self.sensors[sensor]
        if self.mpc is not None:
            if t > s.t_state:
                state = self.pose(sensor, t)
                s.distance += abs(float(s.u[0])) * (t - s.t_state)
                s.state, s.t_state = state, t
            return
        state, dist = integrate_reference(s.state, s.ref, s.t_state - s.ref_start, t - s.ref_start)
        s.state, s.t_state, s.distance = state, t, s.distance + dist

    def stop(self, sensor: int) -> None:
        """Stop a sensor where it is now: it drops its reference (its planned
        path ends now) and its motion has changed."""
        self.advance(sensor, self.time)
        s = self.sensors[sensor]
        s.ref, s.ref_start = None, self.time
        s.u = np.zeros(2)
        self.changed.add(sensor)
        idx = self._open.pop(sensor, None)
        if idx is not None:
            self._paths[idx][4] = min(self._paths[idx][4], self.time)

    def follow(self, sensor: int, waypoints: np.ndarray, kind: PathKind | str) -> bool:
        """Send a sensor along a planned path from now on.

        Builds the collision-safe reference
        (:func:`mpsensor.control.collision_safe_reference`, timed as
        ``"trajectory"``) and records the :class:`PlannedPath`.  Returns False
        (nothing changes) if the sensor cannot move or the path does not
        move it.
        """
        ref = self._reference(sensor, waypoints)
        if ref is None or len(ref.times) < 2:
            return False
        self.stop(sensor)
        s = self.sensors[sensor]
        s.ref, s.ref_start = ref, self.time
        self._open[sensor] = len(self._paths)
        wps = np.asarray(waypoints, dtype=float).copy()
        path_kind = check_choice("kind", kind, PathKind)
        end = math.inf if self.mpc is not None else self.time + ref.t_end
        self._paths.append([self.time, sensor, path_kind, wps, end])
        if self.mpc is not None:
            self.mpc.reset(sensor)
            self._mpc_solve(sensor)
        return True

    def _mpc_solve(self, sensor: int) -> None:
        """Solve the sensor's MPC now and hold its control (or stop it once
        it has arrived); timed as ``"mpc"``."""
        assert self.mpc is not None
        mpc = self.mpc
        s = self.sensors[sensor]
        if s.ref is None:
            return
        self.advance(sensor, self.time)
        t_local = self.time - s.ref_start
        if mpc.arrived(s.state, s.ref, t_local):
            self.stop(sensor)
            return
        dec = self.decomposition(sensor, ())
        ref = s.ref
        s.u = self.timed("mpc", lambda: mpc.control(sensor, s.state, ref, t_local, dec))
        self.changed.add(sensor)

    def control_tick(self) -> None:
        """An MPC step now for every sensor that follows a reference."""
        if self.mpc is None:
            return
        for i, s in enumerate(self.sensors):
            if s.ref is not None:
                self._mpc_solve(i)

    def _reference(self, sensor: int, waypoints: np.ndarray) -> Reference | None:
        spec = self.scenario.sensors[sensor]
        if spec.v_max <= 0 or spec.omega_max is None:
            return None
        pose = self.pose(sensor)
        omega_max = spec.omega_max
        return self.timed(
            "trajectory",
            lambda: collision_safe_reference(
                pose,
                waypoints,
                spec.v_max,
                omega_max,
                dt=self.config.dt,
                workspace=self.scenario.workspace,
                platform=spec.platform,
            ),
        )

    def deploy(
        self,
        sensor: int,
        target: int | None,
        channel: ChannelResult,
        *,
        kind: PathKind | str = PathKind.DEPLOY,
        detail: str = "",
    ) -> bool:
        """Send a detection-mode sensor along a channel; log ``kind`` ("deploy"
        or "update") with the goal point.  Returns False (nothing logged) if no
        motion results."""
        if not self.follow(sensor, channel.waypoints, kind):
            return False
        self.deployed_for[sensor] = target if target is not None else "coverage"
        goal = channel.waypoints[-1]
        text = detail or (
            f"reward {channel.reward:.6g}, cost {channel.cost:.6g}, goal cell {channel.goal_cell}"
        )
        self.log(EventKind(str(kind)), (float(goal[0]), float(goal[1])), sensor, target, text)
        return True

    def pursue(self, sensor: int, target: int, plan: PursuitPlan) -> bool:
        """Switch a sensor to pursuit of ``target`` along ``plan``; log "pursue".

        A pursuer already at the interception point stops there and waits."""
        if not self.follow(sensor, plan.waypoints, PathKind.PURSUE):
            self.stop(sensor)
        s = self.sensors[sensor]
        s.mode, s.pursuing, s.last_plan = SensorMode.PURSUIT, target, self.time
        was = self.deployed_for[sensor]
        if isinstance(was, int) and was != target:
            self.interrupted.add(was)  # its observation round is played again
        self.deployed_for[sensor] = None
        tg = self.targets[target]
        tg.pursuer, tg.close_window = sensor, None
        if tg.pursuit_at is None:
            tg.pursuit_at = self.time
        d = plan.point
        self.log(
            EventKind.PURSUE,
            None,
            sensor,
            target,
            f"interception at ({d[0]:.4g}, {d[1]:.4g}) in {plan.time:.4g} s ({plan.status})",
        )
        return True

    def release(self, target: int) -> None:
        """A target leaves the game: its pursuer stops and returns to detection
        mode, and the sensors deployed for it that have arrived are free."""
        i = self.targets[target].pursuer
        if i is not None:
            self.stop(i)
            s = self.sensors[i]
            s.mode, s.pursuing = SensorMode.DETECTION, None
        self.targets[target].pursuer = None
        for i, d in enumerate(self.deployed_for):
            if d == target and not self.is_moving(i):
                self.deployed_for[i] = None

    def add_detection(self, target: int, detection: Detection) -> bool:
        """Add a detection (or an associated false alarm) to a target's track.

        The track is refitted (:func:`mpsensor.tracks.fit_track`, robust when
        false alarms are on; timed as ``"track_fit"``) from 2 distinct
        detection times on, and the target's mode follows
        (:func:`observation_mode`).

        Returns
        -------
        bool
            Whether the track now has more distinct detection times than at
            its last fit that added one (so every detection before the
            second distinct time counts as new); False for a target out of
            the game.
        """
        tg = self.targets[target]
        if tg.mode in (TargetMode.CAPTURED, TargetMode.ESCAPED):
            return False
        tg.detections.append(detection)
        tg.all_times.append(float(detection.time))
        times = np.array([d.time for d in tg.detections])
        n_times = len(distinct_times(times, _TIME_TOL))
        before = tg.n_fitted
        if n_times >= 2 and (n_times > before or tg.estimate is not None):
            # a new time, or the same time as an earlier one: refit with it
            pos = np.array([d.position for d in tg.detections])
            tg.estimate = self.timed(
                "track_fit", lambda: fit_track(times, pos, robust=self._robust)
            )
            if n_times > before:
                tg.n_fitted = n_times
            self.tracks[target].append((self.time, tg.estimate))
        tg.mode = observation_mode(n_times, self.k, self.k_partial)
        if tg.mode is TargetMode.FULLY_OBSERVED and tg.fully_observed_at is None:
            tg.fully_observed_at = self.time
        return n_times > before

    def restart_track(self, target: int) -> None:
        """A reflecting target bounced: its earlier detections lie on another
        line, so its track starts again from no detection.

        Its detections are dropped from the track (they stay in the outcome's
        detection times), its estimate is gone (``tracks`` gets ``(now,
        None)``), it is unobserved again; its pursuer stops and returns to
        detection mode, and the sensors deployed for it stop.  (Ground-truth
        association: the tracker is told of the bounce.)
        """
        tg = self.targets[target]
        if tg.mode in (TargetMode.CAPTURED, TargetMode.ESCAPED):
            return
        tg.detections = []
        tg.estimate, tg.n_fitted, tg.mode = None, 0, TargetMode.UNOBSERVED
        tg.restarts += 1
        self.tracks[target].append((self.time, None))  # type: ignore[arg-type]
        i = tg.pursuer
        if i is not None:
            self.stop(i)
            self.sensors[i].mode, self.sensors[i].pursuing = SensorMode.DETECTION, None
        tg.pursuer, tg.close_window = None, None
        for i, d in enumerate(self.deployed_for):
            if d == target:
                self.stop(i)
                self.deployed_for[i] = None
        self.interrupted.discard(target)

    def log(
        self,
        kind: EventKind | str,
        position: tuple[float, float] | None,
        sensor: int | None,
        target: int | None,
        detail: str = "",
    ) -> None:
        """Append an event at the current time (with the sensor's position now)."""
        where = None
        if sensor is not None:
            p = self.pose(sensor)
            where = (float(p[0]), float(p[1]))
        self.events.append(Event(kind, float(self.time), position, sensor, target, detail, where))

    def planned_paths(self, end_time: float) -> tuple[PlannedPath, ...]:
        """Every path followed, in the order they started, for a game that
        ended at ``end_time`` (s)."""
        return tuple(
            PlannedPath(t, i, kind, wps, min(end, end_time)) for t, i, kind, wps, end in self._paths
        )
