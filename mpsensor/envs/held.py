"""The game's state with sensors held by the agents of the environment (:class:`HeldGameState`).

A sensor whose agent commands a waypoint is *held*: its motion is the
agent's, and the game may not change it.  The game's policy assigns it
nothing (it is a pursuer at large, ``SensorMode.PURSUIT``, so no policy
picks it as a detection-mode candidate), its re-planned interceptions and the
stops of a pursuit that ends are refused, and it captures any target it
keeps within the capture radius for the capture timeframe (the engine's
rule for every pursuer).  When its agent hands it back (the action "follow
the policy") it stops where it is and, unless it pursues a track the game
gave it, returns to detection mode: the policy is in charge again.
"""

from __future__ import annotations

import numpy as np

from mpsensor.scenario import GameConfig, Scenario
from mpsensor.sim.records import EventKind, PathKind, SensorMode
from mpsensor.sim.state import GameState

__all__ = ["HeldGameState"]


class HeldGameState(GameState):
    """A :class:`~mpsensor.sim.state.GameState` some of whose sensors agents drive.

    Parameters
    ----------
    scenario : Scenario
    config : GameConfig

    Attributes
    ----------
    held : set of int
        The sensors the agents drive now.
    goals : dict
        Held sensor -> the waypoint it was last sent to, shape (2,), m.
    reached : dict
        Held sensor -> whether a path to its waypoint was found.
    """

    def __init__(self, scenario: Scenario, config: GameConfig) -> None:
        super().__init__(scenario, config)
        self.held: set[int] = set()
        self.goals: dict[int, np.ndarray] = {}
        self.reached: dict[int, bool] = {}
        self._own: set[int] = set()  # held sensors whose agent acts now

    # -- the game's motions of a held sensor are refused ---------------------

    def follow(self, sensor: int, waypoints: np.ndarray, kind: PathKind | str) -> bool:
        """:meth:`GameState.follow`; False (nothing changes) for a held sensor
        unless its agent commands it."""
        if sensor in self.held and sensor not in self._own:
            return False
        return super().follow(sensor, waypoints, kind)

    def stop(self, sensor: int) -> None:
        """:meth:`GameState.stop`; a held sensor goes on unless its agent stops it."""
        if sensor in self.held and sensor not in self._own:
            return
        super().stop(sensor)

    def _mpc_solve(self, sensor: int) -> None:
        # the MPC tracks the agent's path and stops the sensor at its end
        self._own.add(sensor)
        try:
            super()._mpc_solve(sensor)
        finally:
            self._own.discard(sensor)

    # -- the agents' commands ---------------------------------------------------

    def command(self, sensor: int, goal: np.ndarray) -> bool:
        """Hold a sensor and send it to ``goal`` (m, shape (2,)) now.

        The path is the obstacle-free shortest path
        (:meth:`~GameState.plan_path`) to the point of
        :math:`\\mathcal C_{free}` nearest ``goal``; the sensor follows it at
        ``v_max`` (the game's collision-safe reference, logged as a
        :class:`PlannedPath` of kind ``"agent"``).  The same goal as last time
        (within ``1e-9 L``) keeps the path it follows.  Returns whether it has
        a path (False: none was found, or it cannot move; it stops).
        """
        goal = np.asarray(goal, dtype=float)
        if sensor not in self.held:
            self.held.add(sensor)
            s = self.sensors[sensor]
            if s.mode is not SensorMode.PURSUIT:
                s.mode, s.pursuing = SensorMode.PURSUIT, None
                self.targets_close_reset(sensor)
        last = self.goals.get(sensor)
        if last is not None and float(np.hypot(*(last - goal))) <= 1e-9 * self.side:
            return self.reached[sensor]
        self.goals[sensor] = goal
        self._own.add(sensor)
        try:
            ok, free = False, None
            spec = self.scenario.sensors[sensor]
            if spec.v_max > 0 and spec.omega_max is not None:
                free = self.decomposition(sensor, ()).free_start(goal, reach=2 * self.side)
                path = None if free is None else self.plan_path(sensor, free)
                if path is not None and len(path.waypoints) >= 2:
                    ok = self.follow(sensor, path.waypoints, PathKind.AGENT)
            if not ok:
                self.stop(sensor)
                # at the goal already counts as a path (nothing to do)
                pos = self.pose(sensor)[:2]
                ok = free is not None and float(np.hypot(*(pos - free))) <= 1e-6 * self.side
        finally:
            self._own.discard(sensor)
        self.reached[sensor] = ok
        return ok

    def release(self, sensor: int) -> None:
        """Hand a held sensor back to the game's policy: it stops where it is and,
        unless it pursues a track the game gave it, returns to detection mode."""
        if sensor not in self.held:
            return
        self.held.discard(sensor)
        self.goals.pop(sensor, None)
        self.reached.pop(sensor, None)
        self.stop(sensor)
        s = self.sensors[sensor]
        if s.pursuing is None:
            s.mode = SensorMode.DETECTION
            self.targets_close_reset(sensor)

    def drop_captured_tracks(self, first_event: int) -> None:
        """The tracks of the targets agents captured without a track (events from
        index ``first_event`` on): the network saw its agent capture something
        where the agent is, so the live track whose prediction then is nearest
        it, within the tracker's gate plus the capture radius, is deleted as
        captured.  A track of one detection time predicts its detection's
        position, with a gate of ``speed_max`` times the time since plus three
        noise deviations."""
        eps = self.config.resolved_capture_radius(self.side)
        settings = self.book.settings
        for e in self.events[first_event:]:
            if e.kind is not EventKind.CAPTURE or e.track is not None or e.sensor_position is None:
                continue
            here = np.asarray(e.sensor_position, dtype=float)
            best: tuple[float, int] | None = None
            for tid, rec in sorted(self.live_tracks.items()):
                est = rec.track.estimate
                if est is not None:
                    p = est.position_at(e.time)
                    gate = self.book.gate_radius(tid, e.time)
                else:
                    last = rec.track.detections[-1]
                    p = np.asarray(last.position, dtype=float)
                    gate = settings.speed_max * (e.time - last.time) + 3 * settings.noise
                d = float(np.hypot(*(p - here)))
                if d <= gate + eps and (best is None or d < best[0]):
                    best = (d, tid)
            if best is not None:
                self.drop_track(best[1], "captured")
