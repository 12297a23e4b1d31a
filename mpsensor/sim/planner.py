r"""The planner of a game (:class:`Planner`): where a sensor can go and how long it takes.

The decomposition cache (the cells of a sensor's configuration space with
the C-targets of the live tracks, :mod:`mpsensor.decomposition`), the
detection, interception and path planners of :mod:`mpsensor.channel` for a
sensor now, travel times along a path, and what a sensor sees of a track
(:meth:`Planner.watch`, the pursuers' measurements).  It reads the game's
state (poses, time, the network's tracks) and changes nothing in it but a
pursuer's misses; each planner call is timed in the game's ``module_time``.  Policies reach it as
``game.planner``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, Protocol, TypeVar

import networkx as nx
import numpy as np

from mpsensor.channel import (
    ChannelResult,
    PursuitPlan,
    plan_detection,
    plan_interception,
    plan_pursuit_path,
)
from mpsensor.coverage import CoverageProblem
from mpsensor.decomposition import CellDecomposition, decompose
from mpsensor.scenario import AssociationMode, GameConfig, Platform, PursuitFallback, Scenario
from mpsensor.sim.agents import TargetState, path_duration
from mpsensor.sim.guidance import fallback_applies, pure_pursuit_plan
from mpsensor.sim.network import TrackBook
from mpsensor.tracks import TrackEstimate

__all__ = ["GameView", "Planner"]

T = TypeVar("T")


class GameView(Protocol):
    """What a :class:`Planner` reads of its game (a
    :class:`~mpsensor.sim.state.GameState`)."""

    scenario: Scenario
    config: GameConfig
    time: float
    book: TrackBook
    targets: list[TargetState]
    tracks: dict[int, list[tuple[float, TrackEstimate | None]]]

    def pose(self, i: int, t: float | None = None) -> np.ndarray: ...

    def positions(self) -> np.ndarray: ...

    def in_game(self, target: int, t: float) -> bool: ...

    def target_position(self, target: int, t: float | None = None) -> np.ndarray: ...

    def measure(self, point: np.ndarray) -> np.ndarray: ...

    def timed(self, module: str, fn: Callable[[], T]) -> T: ...


class Planner:
    """The planners of a game for its sensors now (one per :class:`GameState`).

    Parameters
    ----------
    game : GameView
        The game whose sensors it plans for (a :class:`~mpsensor.sim.state.GameState`).
    """

    def __init__(self, game: GameView) -> None:
        self.game = game
        self.scenario = game.scenario
        self.side = game.scenario.side
        self._dec_cache: dict[Any, CellDecomposition] = {}
        self._safe: list[Platform | None] = [
            None if s.platform is None else s.platform.rotation_safe()
            for s in game.scenario.sensors
        ]
        self.footprints = [s.footprint for s in game.scenario.sensors]
        #: sensor -> how far from its position its plans may start, m (see free_start)
        self._start_reach = [
            (0.0 if plat is None else plat.circumradius) + 1e-6 * self.side for plat in self._safe
        ]
        sc = game.scenario
        #: the network's P_S^k problem of the detection mode (k_partial detections)
        self.coverage_problem = CoverageProblem(
            sc.side, sc.radii, max(1, sc.k_partial), sc.coverage
        )
        #: sensor -> the pursuit plan it follows now (set when it is followed)
        self.following: dict[int, PursuitPlan] = {}

    def remaining_track(self, track: int) -> np.ndarray | None:
        """The part of a track's estimated chord in S still ahead of its target now,
        shape (2, 2) (from its estimated position, or the entry point if it is
        not in S yet, to the exit point); None if it has no estimate or is
        estimated to have left S."""
        est = self.game.book.estimate(track)
        chord = None if est is None else est.chord(self.side)
        if chord is None or est is None:
            return None
        u = est.velocity / est.speed
        q = est.position_at(self.game.time)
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
        Cached by (platform, footprint, tracks and their fits, time); the
        C-targets are grown by the sensor's footprint
        (:meth:`mpsensor.footprint.Footprint.grow`).
        """
        spec = self.scenario.sensors[sensor]
        segments = [self.remaining_track(j) for j, _ in tracks]
        segments = [seg for seg in segments if seg is not None]
        footprint = self.footprints[sensor]
        key = (
            spec.platform,
            footprint,
            tuple((j, len(self.game.tracks[j])) for j, _ in tracks),
            self.game.time if segments else None,
        )
        dec = self._dec_cache.get(key)
        if dec is None:
            dec = self.game.timed(
                "decomposition",
                lambda: decompose(self.scenario.workspace, self._safe[sensor], footprint, segments),
            )
            # keep the obstacle-only cells and those of the current round
            self._dec_cache = {
                k: v for k, v in self._dec_cache.items() if k[3] is None or k[3] == self.game.time
            }
            self._dec_cache[key] = dec
        return dec

    def free_start(self, sensor: int, dec: CellDecomposition, point: np.ndarray):
        """Where the sensor's plans start (within one rotation-safe
        circumradius plus ``1e-6 L`` of its position)."""
        return dec.free_start(point, reach=self._start_reach[sensor])

    def plan_detection(
        self, sensor: int, tracks: Sequence[tuple[int, TrackEstimate]]
    ) -> ChannelResult | None:
        """:func:`mpsensor.channel.plan_detection` for a sensor now (None if it failed).

        A sensor outside :math:`\\mathcal C_{free}` plans from the nearest
        point of a cell (:meth:`~mpsensor.decomposition.CellDecomposition.free_start`).
        """
        dec = self.decomposition(sensor, tracks)
        positions = self.game.positions()
        start = self.free_start(sensor, dec, positions[sensor])
        if start is None:
            return None
        positions[sensor] = start
        try:
            return self.game.timed(
                "plan_detection",
                lambda: plan_detection(dec, self.coverage_problem, positions, sensor),
            )
        except nx.NetworkXException:
            return None

    def sightings(self, sensor: int) -> list[tuple[int, np.ndarray]]:
        """The targets inside a sensor's footprint now, measured (:meth:`measure`):
        ``(target, position)`` by target index (the truth of the simulator;
        the network only uses the positions)."""
        c = self.game.pose(sensor)[:2]
        fp = self.footprints[sensor]
        out = []
        for j in range(len(self.game.targets)):
            if self.game.in_game(j, self.game.time):
                q = self.game.target_position(j)
                if fp.contains(c, q):
                    out.append((j, self.game.measure(q)))
        return out

    def watch(self, sensor: int, track: int) -> tuple[np.ndarray, np.ndarray, bool] | None:
        """What a sensor sees of a live track now: ``(position, velocity, seen)``.

        The prediction of the track's estimate, or, when the sensor sees a
        target inside its own footprint within the tracker's gate of the
        prediction (:meth:`~mpsensor.sim.network.TrackBook.gate_radius`; with ground-truth
        association: the track's own target), that measured position with
        the estimated velocity (``seen``).  None without an estimate.  For a
        pursuer (``TrackRecord.missed_since``): a prediction inside its
        footprint by more than the gate
        (:meth:`~mpsensor.footprint.Footprint.inset`) with no such sighting is
        a miss; a sighting ends the misses.
        """
        book = self.game.book
        rec = book.live.get(track)
        est = None if rec is None else rec.track.estimate
        if rec is None or est is None:
            return None
        pred = est.position_at(self.game.time)
        gate = book.gate_radius(track, self.game.time)
        seen = self.sightings(sensor)
        if book.mode is AssociationMode.TRUTH:
            own = book.target_of(track)
            match = [z for j, z in seen if j == own]
        else:
            near = [(float(np.hypot(*(z - pred))), z) for _, z in seen]
            match = [z for d, z in sorted(near, key=lambda dz: dz[0]) if d <= gate]
        if rec.pursuer == sensor:
            core = self.footprints[sensor].inset(gate)
            expected = core is not None and bool(core.contains(self.game.pose(sensor)[:2], pred))
            if match:
                rec.missed_since = None
            elif expected and rec.missed_since is None:
                rec.missed_since = self.game.time
        if match:
            return match[0], est.velocity, True
        return pred, est.velocity, False

    def plan_interception(
        self,
        sensor: int,
        track: int,
        known: tuple[np.ndarray, np.ndarray, bool] | None = None,
    ) -> PursuitPlan | None:
        """:func:`mpsensor.channel.plan_interception` for a sensor and a live track now
        (from :meth:`watch`, or ``known``: what it returned).

        With ``[game] fallback = "pure_pursuit"``, when that plan is not
        reachable and the fallback applies
        (:func:`~mpsensor.sim.guidance.fallback_applies`) the pure-pursuit
        plan to the same estimate
        (:func:`~mpsensor.sim.guidance.pure_pursuit_plan`, a
        :class:`~mpsensor.sim.guidance.GuidancePlan`) if there is one."""
        spec = self.scenario.sensors[sensor]
        if known is None:
            known = self.watch(sensor, track)
        if known is None or spec.omega_max is None or spec.v_max <= 0:
            return None
        dec = self.decomposition(sensor, ())
        pose = self.game.pose(sensor)
        start = self.free_start(sensor, dec, pose[:2])
        if start is None:
            return None
        pose[:2] = start
        omega_max, q, v = spec.omega_max, known[0], known[1]
        plan: PursuitPlan | None
        try:
            plan = self.game.timed(
                "plan_interception",
                lambda: plan_interception(
                    dec, pose, spec.v_max, omega_max, q, v, workspace=self.scenario.workspace
                ),
            )
        except nx.NetworkXException:
            plan = None
        if self.game.config.fallback is PursuitFallback.NONE or not fallback_applies(
            plan, dec, self.side
        ):
            return plan
        guided = self.game.timed(
            "plan_interception", lambda: pure_pursuit_plan(dec, start, spec.v_max, q, v, self.side)
        )
        return plan if guided is None else guided

    def plan_path(self, sensor: int, goal: np.ndarray) -> ChannelResult | None:
        """The obstacle-free shortest path of a sensor to ``goal`` now
        (:func:`mpsensor.channel.plan_pursuit_path` on its obstacle-only cells,
        from :meth:`~mpsensor.decomposition.CellDecomposition.free_start`);
        None if the sensor cannot move or no path exists."""
        spec = self.scenario.sensors[sensor]
        if spec.v_max <= 0 or spec.omega_max is None:
            return None
        dec = self.decomposition(sensor, ())
        start = self.free_start(sensor, dec, self.game.pose(sensor)[:2])
        if start is None:
            return None
        path = self.game.timed("plan_detection", lambda: plan_pursuit_path(dec, start, goal))
        return path if path.status.ok else None

    def travel_time(self, sensor: int, waypoints: np.ndarray) -> float:
        """How long the sensor takes from its pose now along ``waypoints``, s
        (:func:`~mpsensor.sim.agents.path_duration`; timed as ``"trajectory"``);
        inf if it cannot move."""
        spec = self.scenario.sensors[sensor]
        if spec.v_max <= 0 or spec.omega_max is None:
            return math.inf
        pose, v, w = self.game.pose(sensor), spec.v_max, spec.omega_max
        side = self.side
        return self.game.timed("trajectory", lambda: path_duration(pose, waypoints, v, w, side))
