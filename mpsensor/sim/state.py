r"""The state of a running game and the actions of a policy (:class:`GameState`).

A :class:`GameState` holds the mutable state of every sensor
(:class:`~mpsensor.sim.agents.SensorState`) and target
(:class:`~mpsensor.sim.agents.TargetState`, the truth), what the network
knows (:class:`~mpsensor.sim.network.TrackBook`: the tracker and a
:class:`~mpsensor.sim.agents.TrackRecord` per live track), and the actions
that change them together: deploy, pursue, follow, stop, observe, drop a
track.  Decisions are about tracks (their ids), never targets.  The event
sources (:mod:`mpsensor.sim.events`), the decisions
(:mod:`mpsensor.sim.decisions`) and the policies
(:mod:`mpsensor.sim.policies`) act on it through its public methods only.

Its collaborators: the planner (``planner``, :mod:`mpsensor.sim.planner`),
the journal (``journal``, :mod:`mpsensor.sim.journal`) and an optional hook
(``hooks``, a :class:`SensorDriver`) that drives some sensors instead of
the game.  The reference a sensor follows is
:func:`mpsensor.control.collision_safe_reference`, whose piecewise constant
controls it integrates exactly (:func:`mpsensor.control.unicycle_step`).
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable, Sequence
from typing import Any, Protocol, TypeVar, runtime_checkable

import numpy as np

from mpsensor._validation import check_choice
from mpsensor.channel import ChannelResult, PursuitPlan
from mpsensor.control import Reference, collision_safe_reference, unicycle_step
from mpsensor.scenario import Controller, GameConfig, Scenario
from mpsensor.sim.agents import SensorState, TargetState, TrackRecord, integrate_reference
from mpsensor.sim.guidance import follow_plan
from mpsensor.sim.journal import Journal
from mpsensor.sim.network import TrackBook
from mpsensor.sim.outcomes import TargetStage
from mpsensor.sim.planner import Planner
from mpsensor.sim.records import (
    MODULES,
    Event,
    EventKind,
    PathKind,
    SensorMode,
    TargetMode,
)
from mpsensor.sim.redetect_book import RedetectBook
from mpsensor.sim.tracking import MPCDriver
from mpsensor.tracks import Detection, TrackEstimate

__all__ = ["GameState", "SensorDriver"]

#: The order of the observation states (a target's recorded mode is its most advanced track's).
_RANK = {
    TargetMode.UNOBSERVED: 0,
    TargetMode.SEEN: 1,
    TargetMode.PARTIALLY_OBSERVED: 2,
    TargetMode.FULLY_OBSERVED: 3,
}

T = TypeVar("T")


@runtime_checkable
class SensorDriver(Protocol):
    """A hook of the game: something else drives some sensors (the agents of
    :mod:`mpsensor.envs`).  The state asks it wherever the game would move or
    stop a sensor (:meth:`GameState.may_move`)."""

    def allows(self, sensor: int) -> bool:
        """Whether the game may change the motion of ``sensor`` now."""
        ...


class GameState:
    """The mutable state of a running game, and the actions of a policy.

    Policies read ``scenario``, ``config``, ``time``, ``deployed_for`` (per sensor: the track
    of its detection deployment, ``"coverage"`` for a coverage update, ``None``),
    ``live_tracks``, and call :meth:`partial_tracks`, :meth:`estimate`, :meth:`sensor_indices`,
    :meth:`has_detected`, :meth:`is_moving`, :meth:`deploy`, :meth:`pursue` and the planner's
    methods (``planner``, :class:`~mpsensor.sim.planner.Planner`).  A track is named by its
    id (an int, the tracker's); the truth (``targets``, :meth:`target_position`) is the
    simulator's, for the engine and the records, and no policy reads it.

    Attributes
    ----------
    scenario : Scenario
    config : GameConfig
    time : float
        Now, s.
    sensors : list of SensorState
    targets : list of TargetState
        The truth.
    book : TrackBook
        What the network knows: the tracker and the live tracks.
    events : list of Event
        In the order they were logged (the journal's).
    tracks : dict
        Track id -> list of ``(time, TrackEstimate or None)``: every
        estimate of the track (``None``: deleted then).
    module_time : dict
        Wall time per module of :data:`~mpsensor.sim.records.MODULES`, s.
    deployed_for : list
    interrupted : set of int
        Partially observed tracks whose observation round is played again.
    counts : dict
        Deployments, pursuits and their outcomes for
        :class:`~mpsensor.sim.outcomes.AssociationSummary`.
    changed : set of int
        Sensors whose motion changed now (the engine recomputes their events).
    rng : numpy.random.Generator
        Every random draw of the game.
    planner : Planner
        The planners for its sensors now.
    journal : Journal
        The event log and the planned paths.
    hooks : SensorDriver or None
        Drives some sensors instead of the game (:meth:`may_move`).
    redetect_book : RedetectBook
    """

    def __init__(
        self,
        scenario: Scenario,
        config: GameConfig,
        *,
        hooks: SensorDriver | None = None,
    ) -> None:
        self.scenario = scenario
        self.config = config
        self.side = scenario.side
        self.time = 0.0
        self.book = TrackBook(scenario, config)
        self.tracks: dict[int, list[tuple[float, TrackEstimate | None]]] = self.book.history
        self.module_time = dict.fromkeys(MODULES, 0.0)
        self.sensors = [
            SensorState(np.array([*s.position, s.heading], dtype=float)) for s in scenario.sensors
        ]
        self.targets = [TargetState.start(scenario, j) for j in range(len(scenario.targets))]
        self.deployed_for: list[int | str | None] = [None] * scenario.n_sensors
        self.interrupted: set[int] = set()
        self.changed: set[int] = set()
        self.rng = np.random.default_rng(config.seed)
        self.k = scenario.k
        self.k_partial = max(2, scenario.k_partial)
        self.counts = dict.fromkeys(
            ("deployments", "false_deployments", "pursuits", "false_pursuits", "lost", "cancelled"),
            0,
        )
        self.hooks = hooks
        self.journal = Journal()
        self.planner = Planner(self)
        self.redetect_book = RedetectBook()
        #: The tracking MPCs (``controller = "mpc"``), else None.
        self.mpc: MPCDriver | None = (
            MPCDriver(scenario.sensors, config, scenario.side)
            if config.controller is Controller.MPC
            else None
        )

    @property
    def events(self) -> list[Event]:
        """The event log, in the order the events were logged (the journal's)."""
        return self.journal.events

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

    @property
    def live_tracks(self) -> dict[int, TrackRecord]:
        """Track id -> :class:`TrackRecord` of every live track (read it, do not change it)."""
        return self.book.live

    def has_detected(self, sensor: int, track: int) -> bool:
        """Whether the live track ``track`` holds a detection by ``sensor``."""
        return self.book.has_detected(sensor, track)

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
        return self.targets[target].motion.position(t, self.side)

    def stage(self, target: int) -> TargetStage:
        """How far the network has got with a target now (:class:`TargetStage`): from
        the live tracks whose majority target it is (the truth, for the records)."""
        recs = self.book.tracks_of(target)
        if any(rec.pursuer is not None for rec in recs):
            return TargetStage.PURSUED
        mode = max((rec.mode for rec in recs), key=_RANK.__getitem__, default=None)
        if mode is None:
            return TargetStage.SEEN if self.targets[target].all_times else TargetStage.UNOBSERVED
        return {
            TargetMode.SEEN: TargetStage.SEEN,
            TargetMode.PARTIALLY_OBSERVED: TargetStage.PARTIALLY_OBSERVED,
            TargetMode.FULLY_OBSERVED: TargetStage.FULLY_OBSERVED,
        }[mode]

    def estimate(self, track: int) -> TrackEstimate | None:
        """Latest estimate of a live track (None before 2 detection times)."""
        return self.book.estimate(track)

    def partial_tracks(self) -> list[tuple[int, TrackEstimate]]:
        """``(track, estimate)`` of every partially observed live track, by id."""
        return [
            (tid, rec.track.estimate)
            for tid, rec in sorted(self.book.live.items())
            if rec.mode is TargetMode.PARTIALLY_OBSERVED and rec.track.estimate is not None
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
            if self.book.trail is not None:
                self.book.trail.record(sensor, t, s.state)
            return
        state, dist = integrate_reference(s.state, s.ref, s.t_state - s.ref_start, t - s.ref_start)
        s.state, s.t_state, s.distance = state, t, s.distance + dist
        if self.book.trail is not None:
            self.book.trail.record(sensor, t, s.state)

    def may_move(self, sensor: int) -> bool:
        """Whether the game may change a sensor's motion now (False: the
        :class:`SensorDriver` hook drives it)."""
        return self.hooks is None or self.hooks.allows(sensor)

    def stop(self, sensor: int) -> None:
        """Stop a sensor where it is now: it drops its reference (its planned
        path ends now) and its motion has changed.  Nothing happens to a
        sensor the hook drives (:meth:`may_move`)."""
        if self.may_move(sensor):
            self._halt(sensor)

    def _halt(self, sensor: int) -> None:
        self.advance(sensor, self.time)
        s = self.sensors[sensor]
        s.ref, s.ref_start = None, self.time
        s.u = np.zeros(2)
        self.changed.add(sensor)
        self.journal.close_path(sensor, self.time)

    def follow(self, sensor: int, waypoints: np.ndarray, kind: PathKind | str) -> bool:
        """Send a sensor along a planned path from now on.

        Builds the collision-safe reference
        (:func:`mpsensor.control.collision_safe_reference`, timed as
        ``"trajectory"``) and records the :class:`PlannedPath`.  Returns False
        (nothing changes) if the sensor cannot move or the path does not
        move it, or the hook drives it (:meth:`may_move`).
        """
        if not self.may_move(sensor):
            return False
        ref = self._reference(sensor, waypoints)
        if ref is None or len(ref.times) < 2:
            return False
        self._halt(sensor)
        s = self.sensors[sensor]
        s.ref, s.ref_start = ref, self.time
        wps = np.asarray(waypoints, dtype=float).copy()
        path_kind = check_choice("kind", kind, PathKind)
        end = math.inf if self.mpc is not None else self.time + ref.t_end
        self.journal.open_path(self.time, sensor, path_kind, wps, end)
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
            self._halt(sensor)  # the MPC stops even a sensor the hook drives
            return
        dec = self.planner.decomposition(sensor, ())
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
        track: int | None,
        channel: ChannelResult,
        *,
        kind: PathKind | str = PathKind.DEPLOY,
        detail: str = "",
    ) -> bool:
        """Send a detection-mode sensor along a channel to observe a live track
        (``track=None``: a coverage update); log ``kind`` ("deploy" or
        "update") with the goal point.  Returns False (nothing logged) if no
        motion results."""
        if not self.follow(sensor, channel.waypoints, kind):
            return False
        self.deployed_for[sensor] = track if track is not None else "coverage"
        goal = channel.waypoints[-1]
        text = detail or (
            f"reward {channel.reward:.6g}, cost {channel.cost:.6g}, goal cell {channel.goal_cell}"
        )
        target = None
        if track is not None:
            target = self.book.target_of(track)
            self.counts["deployments"] += 1
            self.counts["false_deployments"] += self.book.is_false(track)
        where = (float(goal[0]), float(goal[1]))
        self.log(EventKind(str(kind)), where, sensor, target, text, track=track)
        return True

    def pursue(self, sensor: int, track: int, plan: PursuitPlan) -> bool:
        """Switch a sensor to pursuit of a live track along ``plan``; log "pursue".

        A pursuer already at the interception point stops there and waits."""
        rec, self.planner.following[sensor] = self.book.live[track], plan
        if not self.follow(sensor, plan.waypoints, PathKind.PURSUE):
            self.stop(sensor)
        s = self.sensors[sensor]
        s.mode, s.pursuing, s.last_plan = SensorMode.PURSUIT, track, self.time
        was = self.deployed_for[sensor]
        if isinstance(was, int) and was != track:
            self.interrupted.add(was)  # its observation round is played again
        self.deployed_for[sensor] = None
        rec.pursuer, rec.missed_since = sensor, None
        self.targets_close_reset(sensor)
        target = self.book.target_of(track)
        if target is not None and self.targets[target].pursuit_at is None:
            self.targets[target].pursuit_at = self.time
        self.counts["pursuits"] += 1
        self.counts["false_pursuits"] += self.book.is_false(track)
        d = plan.point
        self.log(
            EventKind.PURSUE,
            None,
            sensor,
            target,
            f"interception at ({d[0]:.4g}, {d[1]:.4g}) in {plan.time:.4g} s ({plan.status}"
            f"{getattr(plan, 'note', '')})",
            track=track,
        )
        return True

    def targets_close_reset(self, sensor: int) -> None:
        """A sensor starts a pursuit: no capture window of it is open."""
        for tg in self.targets:
            tg.close.pop(sensor, None)

    # -- the network's tracks ----------------------------------------------------

    def observe(self, detections: Sequence[Detection]) -> tuple[Any, list[int]]:
        """Detections made now (with their truth) go to the tracker.

        The associator gets them without their target
        (:meth:`TrackBook.update`); the consequences of the update follow
        (:meth:`settle`).

        Returns
        -------
        update : AssociationUpdate
            Its ``assigned`` gives each detection's track.
        decide : list of int
            Live tracks with a new distinct detection time: the engine calls
            the policy for them.
        """
        for d in detections:
            if d.target is not None:
                self.targets[int(d.target)].all_times.append(float(d.time))
        update, items = self.timed("association", lambda: self.book.update(detections, self.time))
        return update, self.settle(items)

    def expire(self) -> list[int]:
        """Move the tracker's clock to now: the tracks that have left S by their
        estimate (or went stale) are deleted (:meth:`settle`); the tracks to decide."""
        _, items = self.timed("association", lambda: self.book.advance(self.time))
        return self.settle(items)

    def drop_track(self, track: int, reason: str) -> list[int]:
        """Delete a live track now (``reason`` ``"captured"``, or a pursuit given
        up) with its consequences (:meth:`settle`); the tracks to decide."""
        _, items = self.book.delete(track, reason, self.time)
        return self.settle(items)

    def restart_track(self, target: int) -> list[int]:
        """A target bounced: the oracle deletes its track (:meth:`settle`)."""
        _, items = self.book.restart(target, "its target bounced (ground truth)", self.time)
        return self.settle(items)

    def settle(self, items: list[tuple[str, int, str]]) -> list[int]:
        """The consequences of a tracker update (:meth:`TrackBook.refresh`'s items).

        A deleted track (captured too): its pursuer stops and returns to
        detection mode, the sensors deployed for it stop and are free, its
        observation round is not played again; each cancelled pursuit or
        deployment is logged ``"cancel"`` (the capturing pursuer's is not).
        A pursued track that is no longer fully observed loses its pursuer
        (logged ``"cancel"``); a new leg: :meth:`replan_on_leg`.  The records of the targets follow.

        Returns
        -------
        list of int
            The live tracks with a new distinct detection time, by id.
        """
        decide = []
        for what, tid, why in items:
            if what == "deleted":
                self._gone(tid, why)
            elif what == "demoted":
                rec = self.book.live[tid]
                i, rec.pursuer = rec.pursuer, None
                if i is not None:
                    self.end_pursuit(i, tid, "its track is no longer fully observed")
            elif what == "manoeuvred":  # a "decide" item follows (new times)
                self.replan_on_leg(tid, why)
            else:
                decide.append(tid)
        self._refresh_targets()
        return sorted(set(decide))

    def replan_on_leg(self, track: int, why: str) -> None:
        """A track's new leg (``why``): logged; its pursuer re-plans on it now."""
        rec = self.book.live[track]
        i, j = rec.pursuer, self.book.target_of(track)
        self.log(EventKind.MANOEUVRE, None, i, j, why, track=track)
        if i is not None and self.sensors[i].pursuing == track:
            rec.missed_since, self.sensors[i].last_plan = None, self.time
            follow_plan(self, i, self.planner.plan_interception(i, track), PathKind.REPLAN)

    def end_pursuit(self, sensor: int, track: int, why: str) -> None:
        """``sensor`` gives up its pursuit of ``track``: it stops; a ``"cancel"`` says ``why``."""
        self.stop(sensor)
        s = self.sensors[sensor]
        s.mode, s.pursuing = SensorMode.DETECTION, None
        self.targets_close_reset(sensor)
        self.counts["cancelled"] += 1
        target = self.book.target_of(track)
        self.log(EventKind.CANCEL, None, sensor, target, f"pursuit: {why}", track=track)

    def _gone(self, track: int, why: str) -> None:
        captured = why == "captured"
        for i, s in enumerate(self.sensors):
            if s.pursuing == track:
                if captured:
                    self.stop(i)
                    s.mode, s.pursuing = SensorMode.DETECTION, None
                    self.targets_close_reset(i)
                else:
                    self.end_pursuit(i, track, f"track {track} deleted: {why}")
        for i, d in enumerate(self.deployed_for):
            if d != track:
                continue
            self.deployed_for[i] = None
            if self.is_moving(i):
                self.stop(i)
                self.counts["cancelled"] += 1
                target = self.book.target_of(track)
                text = f"deployment: track {track} deleted: {why}"
                self.log(EventKind.CANCEL, None, i, target, text, track=track)
        self.interrupted.discard(track)

    def _refresh_targets(self) -> None:
        """Each target's recorded mode: its most advanced live track's (truth view)."""
        best: dict[int, TargetMode] = {}
        for tid, rec in self.book.live.items():
            j = self.book.target_of(tid)
            if j is None:
                continue
            if j not in best or _RANK[rec.mode] > _RANK[best[j]]:
                best[j] = rec.mode
            if rec.mode is TargetMode.FULLY_OBSERVED and self.targets[j].fully_observed_at is None:
                self.targets[j].fully_observed_at = self.time
        for j, tg in enumerate(self.targets):
            if tg.mode not in (TargetMode.CAPTURED, TargetMode.ESCAPED):
                tg.mode = best.get(j, TargetMode.UNOBSERVED)

    def log(
        self,
        kind: EventKind | str,
        position: tuple[float, float] | None,
        sensor: int | None,
        target: int | None,
        detail: str = "",
        *,
        track: int | None = None,
    ) -> None:
        """Append an event at the current time (with the sensor's position now);
        ``target`` is the truth, ``track`` the network's name of it."""
        where = None
        if sensor is not None:
            p = self.pose(sensor)
            where = (float(p[0]), float(p[1]))
        event = Event(kind, float(self.time), position, sensor, target, detail, where, track)
        self.journal.events.append(event)
