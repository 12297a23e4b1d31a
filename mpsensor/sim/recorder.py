"""The recorder of a game (:class:`Recorder`): its log, its trajectories, its outcomes.

It keeps the states of the agents at every step end (the game's journal,
:mod:`mpsensor.sim.journal`, keeps its events and planned paths); at the
end it writes the :class:`~mpsensor.sim.records.SimulationResult` with its
:class:`~mpsensor.sim.records.GameSummary` and one
:class:`~mpsensor.sim.outcomes.TargetOutcome` per target.  It decides
nothing: the driver samples the agents into it.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpsensor.sim.outcomes import (
    AssociationSummary,
    ControlSummary,
    GameEnd,
    TargetFate,
    TargetOutcome,
    TargetStage,
    outcome_from_times,
)
from mpsensor.sim.records import (
    EventKind,
    GameSummary,
    PlacementSummary,
    SimulationResult,
    TargetMode,
)
from mpsensor.sim.state import GameState

__all__ = ["GameEnding", "Recorder"]


@dataclass(frozen=True)
class GameEnding:
    """How a game ended, for its result.

    Attributes
    ----------
    end_time : float
        s (the last capture or exit, or ``t_max``).
    terminated : bool
        Every target captured.
    reason : GameEnd
    policy : str
        The policy's name.
    placement : PlacementSummary or None
    wall0 : float
        ``time.perf_counter()`` when the game began (placement included).
    """

    end_time: float
    terminated: bool
    reason: GameEnd
    policy: str
    placement: PlacementSummary | None
    wall0: float


class Recorder:
    """What happened in a game: its trajectories, and at the end its result.

    Parameters
    ----------
    game : GameState
        The game it records (its journal holds the events and the paths).

    Attributes
    ----------
    times : list of float
        The recorded times (0 and every step end), s.
    """

    def __init__(self, game: GameState) -> None:
        self.game = game
        self.times: list[float] = []
        self._states: list[np.ndarray] = []
        self._modes: list[list[Any]] = []
        self._tpos: list[np.ndarray] = []
        self._tstates: list[list[str]] = []

    # -- trajectories ----------------------------------------------------------

    def sample(self, t: float) -> None:
        """The states of every sensor and target at ``t`` (s), one recorded row."""
        game = self.game
        self.times.append(t)
        self._states.append(np.array([s.state for s in game.sensors]))
        self._modes.append([s.mode for s in game.sensors])
        pos = np.full((len(game.targets), 2), np.nan)
        for j in range(len(game.targets)):
            if game.in_game(j, t):
                pos[j] = game.target_position(j, t)
        self._tpos.append(pos)
        self._tstates.append([str(tg.mode) for tg in game.targets])

    # -- the result ------------------------------------------------------------

    def outcomes(self, last: float) -> tuple[TargetOutcome, ...]:
        """One :class:`TargetOutcome` per target, at the end of the recording ``last`` (s)."""
        game = self.game
        out = []
        for j, tg in enumerate(game.targets):
            marks = {
                "fully_observed_time": tg.fully_observed_at,
                "pursuit_time": tg.pursuit_at,
                "track_restarts": tg.restarts,
            }
            if tg.mode is TargetMode.CAPTURED:
                fate, stage, end = TargetFate.CAPTURED, TargetStage.PURSUED, tg.left_at
                marks.update(capture_time=tg.left_at, capturing_sensor=tg.captured_by)
            elif tg.mode is TargetMode.ESCAPED:
                fate, stage, end = TargetFate.ESCAPED, tg.stage_at_exit, tg.left_at
            elif tg.t0 > last:
                fate, stage, end = TargetFate.NOT_ENTERED, TargetStage.UNOBSERVED, None
            else:
                fate, stage, end = TargetFate.INSIDE, game.stage(j), last
            assert stage is not None
            out.append(
                outcome_from_times(j, fate, stage, tg.t0, end, tg.all_times, game.k, **marks)
            )
        return tuple(out)

    def summary(self, ending: GameEnding) -> GameSummary:
        """The :class:`GameSummary` of the rows recorded so far."""
        game = self.game
        events = game.events
        wall = _time.perf_counter() - ending.wall0
        last = self.times[-1]
        return GameSummary(
            end_time=ending.end_time,
            terminated=ending.terminated,
            captures=sum(e.kind is EventKind.CAPTURE for e in events),
            detections=sum(e.kind is EventKind.DETECT for e in events),
            false_alarms=sum(e.kind is EventKind.FALSE_ALARM for e in events),
            escapes=sum(e.kind is EventKind.ESCAPE for e in events),
            distance_travelled=tuple(s.distance for s in game.sensors),
            wall_time=wall,
            module_time=dict(game.module_time),
            module_share={k: (v / wall if wall > 0 else 0.0) for k, v in game.module_time.items()},
            steps=len(self.times) - 1,
            policy=ending.policy,
            placement=ending.placement,
            outcomes=self.outcomes(last),
            control=ControlSummary() if game.mpc is None else game.mpc.summary(),
            simulated_time=last,
            end_reason=ending.reason,
            association=AssociationSummary(
                mode=str(game.config.association),
                metrics=game.book.metrics(),
                tracks=len(game.book.tracker.all_tracks),
                **game.counts,
                mot=game.book.mot(self.times, self._tpos),
            ),
        )

    def result(self, ending: GameEnding) -> SimulationResult:
        """The :class:`SimulationResult` of the rows recorded so far."""
        game = self.game
        sc = game.scenario
        n, m, k = sc.n_sensors, sc.n_targets, len(self.times)
        last = self.times[-1]
        summary = self.summary(ending)
        book = game.book
        return SimulationResult(
            scenario=sc,
            config=game.config,
            events=tuple(sorted(game.events, key=lambda e: e.time)),
            times=np.array(self.times),
            sensor_states=np.array(self._states).reshape(k, n, 3),
            sensor_modes=np.array(self._modes, dtype=str).reshape(k, n),
            target_positions=np.array(self._tpos).reshape(k, m, 2),
            target_states=np.array(self._tstates, dtype=str).reshape(k, m),
            tracks=game.tracks,
            paths=game.journal.planned_paths(last),
            terminated=ending.terminated,
            end_time=ending.end_time,
            summary=summary,
            track_targets={tr.id: book.majority(tr)[0] for tr in book.tracker.all_tracks},
        )
