"""The one driver of a game (:class:`GameRun`): played step by step, or to the end.

Each step of ``dt`` lets the reactive evaders steer
(:class:`~mpsensor.sim.evasion.Evasion`, in a game that has some), solves
the MPC (``controller = "mpc"``, every ``control_steps`` steps), plays the step's events
(:class:`~mpsensor.sim.events.EventSources`), moves every sensor to the
step's end, re-plans (:class:`~mpsensor.sim.decisions.Decisions`), runs
the coverage updates and records the agents
(:class:`~mpsensor.sim.recorder.Recorder`).  A learning loop
(:mod:`mpsensor.envs`) or a debugger acts on :attr:`GameRun.state` between
steps; a :class:`~mpsensor.sim.state.SensorDriver` hook drives some sensors
instead of the game.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from typing import Any

from mpsensor._validation import fail
from mpsensor.scenario import GameConfig, Scenario
from mpsensor.sim.decisions import Decisions
from mpsensor.sim.evasion import Evasion
from mpsensor.sim.events import EventSources
from mpsensor.sim.limits import prepare_game
from mpsensor.sim.outcomes import GameEnd
from mpsensor.sim.policies import Policy, rearrange_for_area
from mpsensor.sim.recorder import GameEnding, Recorder
from mpsensor.sim.records import SimulationResult, TargetMode
from mpsensor.sim.state import GameState, SensorDriver

__all__ = ["GameRun"]

_OUT = (TargetMode.CAPTURED, TargetMode.ESCAPED)


class GameRun:
    """A game played step by step; stepped to the end it is :func:`~mpsensor.sim.engine.simulate`.

    ``GameRun(scenario, config, policy=policy)`` does what ``simulate`` does
    before the first step (the checks, the placement, the detections at
    t = 0); each :meth:`step` plays one step of ``dt``; :meth:`result` is the
    :class:`~mpsensor.sim.records.SimulationResult` of the steps played so
    far.  Between steps a caller may act on :attr:`state` through its public
    methods (the multi-agent environment :mod:`mpsensor.envs` does).

    Parameters
    ----------
    scenario, config, policy
        As for :func:`~mpsensor.sim.engine.simulate`.
    hooks : SensorDriver, optional
        Consulted wherever the game would move a sensor
        (:meth:`GameState.may_move <mpsensor.sim.state.GameState.may_move>`):
        the sensors it holds are driven by its owner, not by the game.
    progress : callable, optional
        ``progress(t, t_max)`` after every step.

    Attributes
    ----------
    scenario : Scenario
        The scenario played (the placed one when the placement was used).
    config : GameConfig
    policy : Policy
    state : GameState
        The running game (the truth and what the network knows).
    recorder : Recorder
        The agents' states at every step end; the result.
    decisions : Decisions
        The policy's decisions (pending pursuits, re-plans).
    sources : EventSources
        The event queue of a step and its handlers.
    evasion : Evasion or None
        The reactive evaders (motion ``"evade"``), steered at the start of
        every step; None in a game without any.
    steps : int
        Steps played.
    done : bool
        Whether the game is over (:meth:`step` plays nothing more).
    over : bool
        Whether nothing is left to do: every target captured or gone (the
        game may play on after it for ``final_rearrangement``).
    rearranged : bool
        Whether the final rearrangement has been sent.
    end_reason : GameEnd
        Why the game ended, or will end if no more happens (``T_MAX``).

    Examples
    --------
    >>> from mpsensor.io import load_scenario
    >>> sc = load_scenario("problems/scenario2.toml")
    >>> run = GameRun(sc)
    >>> while not run.step():
    ...     pass
    >>> from mpsensor import simulate
    >>> run.result().events == simulate(sc).events
    True
    """

    def __init__(
        self,
        scenario: Scenario,
        config: GameConfig | None = None,
        *,
        policy: Policy | str | None = None,
        hooks: SensorDriver | None = None,
        progress: Callable[[float, float], Any] | None = None,
    ) -> None:
        self._wall0 = _time.perf_counter()
        if hooks is not None and not isinstance(hooks, SensorDriver):
            fail("hooks", "must implement the SensorDriver protocol (allows(sensor))", hooks)
        prep = prepare_game(scenario, config, policy)
        self.scenario = prep.scenario
        self.config = cfg = prep.config
        self.policy = prep.policy
        self.hooks = hooks
        self._placement = prep.placement
        self._progress = progress
        self.state = g = GameState(self.scenario, cfg, hooks=hooks)
        self.recorder = Recorder(g)
        g.module_time["placement"] = prep.placement_time
        self.decisions = Decisions(g, self.policy)
        self.sources = EventSources(g, self.decisions)
        self.evasion = Evasion.of(g)
        self._next_update = cfg.coverage_update_interval or math.inf
        self.over = False  # nothing left to do (the game may play on to rearrange)
        self.rearranged = False
        self._n_steps = max(1, math.ceil(cfg.t_max / cfg.dt - 1e-9))
        self._control_steps = cfg.control_steps()
        self.steps = 0
        self.recorder.sample(0.0)
        self._terminated = self.scenario.n_targets == 0  # no target: over before it starts
        self._end_time = 0.0 if self._terminated else cfg.t_max
        self.end_reason = GameEnd.NO_TARGETS if self._terminated else GameEnd.T_MAX
        self.done = self._terminated
        self.sources.initial_detections()

    @property
    def time(self) -> float:
        """The end of the last step played, s."""
        return self.recorder.times[-1]

    def step(self) -> bool:
        """Play the next step of ``dt`` (none once the game is done); whether it is done.

        Done: every step to ``t_max`` played, or nothing left to do (every
        target captured or gone, :attr:`over`) and, with
        ``final_rearrangement``, the rearranged sensors arrived.
        """
        if self.done:
            return True
        g, cfg = self.state, self.config
        step = self.steps
        t_a = step * cfg.dt
        t_b = min(cfg.t_max, (step + 1) * cfg.dt)
        if self.evasion is not None:  # the evaders see the sensors at t_a and steer
            g.time = t_a
            self.evasion.react(g, self.decisions)
        if g.mpc is not None and step % self._control_steps == 0:
            g.time = t_a
            g.control_tick()
            g.changed = set()
        self.sources.play(t_a, t_b)
        self._end_of_step(t_b)
        self.steps += 1
        self.recorder.sample(t_b)
        if self._progress is not None:
            self._progress(t_b, cfg.t_max)
        if not self.over and all(t.mode in _OUT for t in g.targets):
            # nothing left to do: every target captured or gone
            self.over = True
            self._terminated = all(t.mode is TargetMode.CAPTURED for t in g.targets)
            self.end_reason = GameEnd.CAPTURED if self._terminated else GameEnd.CLEARED
            self._end_time = max(float(t.left_at) for t in g.targets if t.left_at is not None)
            if not cfg.final_rearrangement:
                self.done = True
        if (
            self.over
            and self.rearranged
            and not any(g.is_moving(i) for i in range(self.scenario.n_sensors))
        ):
            self.done = True
        if self.steps >= self._n_steps:
            self.done = True
        return self.done

    def _end_of_step(self, t_b: float) -> None:
        """Every sensor to ``t_b``; deletions by time, re-plans, coverage updates."""
        g, cfg = self.state, self.config
        n = self.scenario.n_sensors
        g.time = t_b
        for i in range(n):
            g.advance(i, t_b)
        self.decisions.decide(g.expire())
        for i in range(n):
            if g.deployed_for[i] is not None and not g.is_moving(i):
                g.deployed_for[i] = None
        self.decisions.replan(t_b)
        if t_b + 1e-9 >= self._next_update:
            self._next_update += cfg.coverage_update_interval or math.inf
            if not self.over:
                self.policy.on_coverage_update(g)
            elif cfg.final_rearrangement and not self.rearranged:
                rearrange_for_area(g)
                self.rearranged = True

    def run(self) -> SimulationResult:
        """Play every step left; the result (:func:`~mpsensor.sim.engine.simulate`)."""
        while not self.step():
            pass
        return self.result()

    def result(self) -> SimulationResult:
        """The :class:`SimulationResult` of the steps played so far."""
        name = getattr(self.policy, "name", type(self.policy).__name__)
        ending = GameEnding(
            self._end_time, self._terminated, self.end_reason, name, self._placement, self._wall0
        )
        return self.recorder.result(ending)
