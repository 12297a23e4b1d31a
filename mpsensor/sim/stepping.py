"""A game played step by step (:class:`GameRun`): :func:`~mpsensor.sim.engine.simulate`
cut into its steps of ``dt``, for a learning loop (:mod:`mpsensor.envs`) or a
debugger."""

from __future__ import annotations

import time as _time

from mpsensor._validation import fail
from mpsensor.scenario import GameConfig, Scenario
from mpsensor.sim.engine import _prepare
from mpsensor.sim.outcomes import GameEnd
from mpsensor.sim.policies import Policy
from mpsensor.sim.records import SimulationResult
from mpsensor.sim.state import GameState

__all__ = ["GameRun"]


class GameRun:
    """A game played step by step: :func:`~mpsensor.sim.engine.simulate` cut into steps.

    ``GameRun(scenario, config, policy=policy)`` does what ``simulate`` does
    before the first step (the checks, the placement, the detections at
    t = 0); each :meth:`step` plays one step of ``dt``; :meth:`result` is the
    :class:`~mpsensor.sim.records.SimulationResult` of the steps played so
    far.  Stepping until :meth:`step` returns True and taking :meth:`result`
    is :func:`~mpsensor.sim.engine.simulate`, event for event.  Between steps
    a caller may act on :attr:`state` through its public methods (the
    multi-agent environment :mod:`mpsensor.envs` does).

    Parameters
    ----------
    scenario, config, policy
        As for :func:`~mpsensor.sim.engine.simulate`.
    state_type : type, optional
        The :class:`~mpsensor.sim.state.GameState` class (a subclass may
        refuse the policy some motions, as the environment's does).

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
        policy: Policy | None = None,
        state_type: type[GameState] = GameState,
    ) -> None:
        self._wall0 = _time.perf_counter()
        if not (isinstance(state_type, type) and issubclass(state_type, GameState)):
            fail("state_type", "must be GameState or a subclass of it", state_type)
        self._engine, self._placement = _prepare(
            scenario, config, policy, None, state_type, stacklevel=3
        )
        self._engine.start()

    @property
    def state(self) -> GameState:
        """The running game (the truth and what the network knows)."""
        return self._engine.g

    @property
    def scenario(self) -> Scenario:
        """The scenario played (the placed one when the placement was used)."""
        return self._engine.sc

    @property
    def config(self) -> GameConfig:
        """The game's settings."""
        return self._engine.cfg

    @property
    def policy(self) -> Policy:
        """The decision rules of the game."""
        return self._engine.policy

    @property
    def time(self) -> float:
        """The end of the last step played, s."""
        return self._engine.times[-1]

    @property
    def steps(self) -> int:
        """Steps played."""
        return self._engine.step_index

    @property
    def done(self) -> bool:
        """Whether the game is over (:meth:`step` plays nothing more)."""
        return self._engine.done

    @property
    def over(self) -> bool:
        """Whether nothing is left to do: every target captured or gone (the
        game may play on after it for ``final_rearrangement``)."""
        return self._engine.over

    @property
    def rearranged(self) -> bool:
        """Whether the final rearrangement (``final_rearrangement``) has been sent."""
        return self._engine.rearranged

    @property
    def end_reason(self) -> GameEnd:
        """Why the game ended, or will end if no more happens (``T_MAX``)."""
        return self._engine.reason

    def step(self) -> bool:
        """Play the next step of ``dt``; whether the game is now over (:attr:`done`)."""
        return self._engine.step()

    def result(self) -> SimulationResult:
        """The :class:`SimulationResult` of the steps played so far."""
        return self._engine.finish(self._wall0, self._placement)
