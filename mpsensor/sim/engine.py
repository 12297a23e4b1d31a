"""Play a game to its end (:func:`simulate`).

The game is :class:`~mpsensor.sim.stepping.GameRun`'s, stepped until it is
done: the same driver as the step-wise game, so that the two cannot part.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from mpsensor.scenario import GameConfig, Scenario
from mpsensor.sim.policies import Policy
from mpsensor.sim.records import SimulationResult
from mpsensor.sim.stepping import GameRun

__all__ = ["simulate"]


def simulate(
    scenario: Scenario,
    config: GameConfig | None = None,
    *,
    policy: Policy | str | None = None,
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
    policy : Policy or str, optional
        A policy, or a policy's name as ``config.policy`` takes.  Default:
        the policy named by ``config.policy``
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
    return GameRun(scenario, config, policy=policy, progress=progress).run()
