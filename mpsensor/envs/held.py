"""The sensors the agents of the environment drive (:class:`HeldSensors`, a hook of the game).

A sensor whose agent commands a waypoint is *held*: its motion is the
agent's, and the game may not change it.  :class:`HeldSensors` is the
game's :class:`~mpsensor.sim.state.SensorDriver` hook
(``GameRun(..., hooks=HeldSensors())``): the state asks it wherever the
game would move or stop a sensor.  The game's policy assigns a held sensor
nothing (it is a pursuer at large, ``SensorMode.PURSUIT``, so no policy
picks it as a detection-mode candidate), its re-planned interceptions and the
stops of a pursuit that ends are refused, and it captures any target it
keeps within the capture radius for the capture timeframe (the game's
rule for every pursuer).  When its agent hands it back (the action "follow
the policy") it stops where it is and, unless it pursues a track the game
gave it, returns to detection mode: the policy is in charge again.
"""

from __future__ import annotations

import numpy as np

from mpsensor.sim.records import EventKind, PathKind, SensorMode
from mpsensor.sim.state import GameState

__all__ = ["HeldSensors"]


class HeldSensors:
    """The game's hook for the sensors agents drive (a :class:`~mpsensor.sim.state.SensorDriver`).

    Attributes
    ----------
    held : set of int
        The sensors the agents drive now.
    goals : dict
        Held sensor -> the waypoint it was last sent to, shape (2,), m.
    reached : dict
        Held sensor -> whether a path to its waypoint was found.
    """

    def __init__(self) -> None:
        self.held: set[int] = set()
        self.goals: dict[int, np.ndarray] = {}
        self.reached: dict[int, bool] = {}
        self._own: set[int] = set()  # held sensors whose agent acts now

    def allows(self, sensor: int) -> bool:
        """Whether the game may change a sensor's motion now: not a held one,
        unless its agent commands it."""
        return sensor not in self.held or sensor in self._own

    # -- the agents' commands ---------------------------------------------------

    def command(self, game: GameState, sensor: int, goal: np.ndarray) -> bool:
        """Hold a sensor of ``game`` and send it to ``goal`` (m, shape (2,)) now.

        The path is the obstacle-free shortest path
        (:meth:`~mpsensor.sim.planner.Planner.plan_path`) to the point of
        :math:`\\mathcal C_{free}` nearest ``goal``; the sensor follows it at
        ``v_max`` (the game's collision-safe reference, logged as a
        :class:`~mpsensor.sim.records.PlannedPath` of kind ``"agent"``).  The same goal as last time
        (within ``1e-9 L``) keeps the path it follows.  Returns whether it has
        a path (False: none was found, or it cannot move; it stops).
        """
        goal = np.asarray(goal, dtype=float)
        if sensor not in self.held:
            self.held.add(sensor)
            s = game.sensors[sensor]
            if s.mode is not SensorMode.PURSUIT:
                s.mode, s.pursuing = SensorMode.PURSUIT, None
                game.targets_close_reset(sensor)
        last = self.goals.get(sensor)
        if last is not None and float(np.hypot(*(last - goal))) <= 1e-9 * game.side:
            return self.reached[sensor]
        self.goals[sensor] = goal
        self._own.add(sensor)
        try:
            ok, free = False, None
            spec = game.scenario.sensors[sensor]
            if spec.v_max > 0 and spec.omega_max is not None:
                free = game.planner.decomposition(sensor, ()).free_start(goal, reach=2 * game.side)
                path = None if free is None else game.planner.plan_path(sensor, free)
                if path is not None and len(path.waypoints) >= 2:
                    ok = game.follow(sensor, path.waypoints, PathKind.AGENT)
            if not ok:
                game.stop(sensor)
                # at the goal already counts as a path (nothing to do)
                pos = game.pose(sensor)[:2]
                ok = free is not None and float(np.hypot(*(pos - free))) <= 1e-6 * game.side
        finally:
            self._own.discard(sensor)
        self.reached[sensor] = ok
        return ok

    def release(self, game: GameState, sensor: int) -> None:
        """Hand a held sensor of ``game`` back to the game's policy: it stops where it is and,
        unless it pursues a track the game gave it, returns to detection mode."""
        if sensor not in self.held:
            return
        self.held.discard(sensor)
        self.goals.pop(sensor, None)
        self.reached.pop(sensor, None)
        game.stop(sensor)
        s = game.sensors[sensor]
        if s.pursuing is None:
            s.mode = SensorMode.DETECTION
            game.targets_close_reset(sensor)

    def drop_captured_tracks(self, game: GameState, first_event: int) -> None:
        """The tracks of the targets agents captured without a track (events from
        index ``first_event`` on): the network saw its agent capture something
        where the agent is, so the live track whose prediction then is nearest
        it, within the tracker's gate plus the capture radius, is deleted as
        captured.  A track of one detection time predicts its detection's
        position, with a gate of ``speed_max`` times the time since plus three
        noise deviations.  A policy pursuer of a deleted track stops: a
        ``"cancel"`` event says so (sensor, truth target, track)."""
        eps = game.config.resolved_capture_radius(game.side)
        settings = game.book.settings
        for e in game.events[first_event:]:
            if e.kind is not EventKind.CAPTURE or e.track is not None or e.sensor_position is None:
                continue
            here = np.asarray(e.sensor_position, dtype=float)
            best: tuple[float, int] | None = None
            for tid, rec in sorted(game.live_tracks.items()):
                est = rec.track.estimate
                if est is not None:
                    p = est.position_at(e.time)
                    gate = game.book.gate_radius(tid, e.time)
                else:
                    last = rec.track.detections[-1]
                    p = np.asarray(last.position, dtype=float)
                    gate = settings.speed_max * (e.time - last.time) + 3 * settings.noise
                d = float(np.hypot(*(p - here)))
                if d <= gate + eps and (best is None or d < best[0]):
                    best = (d, tid)
            if best is not None:
                self._drop_captured(game, best[1], e.sensor)

    @staticmethod
    def _drop_captured(game: GameState, track: int, captor: int | None) -> None:
        """Delete ``track`` as captured by ``captor`` (an agent's sensor); the
        policy's pursuers of it stop, each logged ``"cancel"`` as the game logs
        a pursuit it ends (:meth:`~mpsensor.sim.state.GameState.end_pursuit`)."""
        others = [i for i, s in enumerate(game.sensors) if s.pursuing == track and i != captor]
        target = game.book.target_of(track)
        game.drop_track(track, "captured")
        who = "an agent's sensor" if captor is None else f"sensor {captor + 1}, an agent's"
        for i in others:
            game.counts["cancelled"] += 1
            why = f"pursuit: track {track} deleted: captured by {who}"
            game.log(EventKind.CANCEL, None, i, target, why, track=track)
