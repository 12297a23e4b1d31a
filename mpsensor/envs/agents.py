"""Baseline agents of the environment and one episode played with them (:func:`rollout`).

An agent is a callable ``agent(observation) -> action`` (the observation and
action of :mod:`mpsensor.envs.spaces` for a sensor, of
:mod:`mpsensor.envs.evaders` for an evader).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from mpsensor._validation import check_int, check_positive, check_rng, fail
from mpsensor.envs.game_env import SensorNetworkEnv
from mpsensor.envs.spaces import ActionMode
from mpsensor.sim.records import SimulationResult

__all__ = ["FleeingEvader", "PaperPolicyAgent", "RandomWaypointAgent", "Rollout", "rollout"]

Agent = Callable[[dict], dict]


class PaperPolicyAgent:
    """The paper's policy: every action is "follow the game's own policy".

    The game's policy is the scenario's ``[game] policy`` (``"faithful"`` for
    Scenario 2, the rules its Table 5.1 shows; ``"reward"``, sec. 3's
    reward (3.1), by default).  With every agent a :class:`PaperPolicyAgent`
    the environment plays the game of :func:`mpsensor.simulate` (and
    ``mpsensor run``) event for event.
    """

    def __call__(self, observation: dict) -> dict:
        """The action for ``observation``: mode 0 (:attr:`ActionMode.POLICY`)."""
        return {"mode": int(ActionMode.POLICY), "waypoint": np.zeros(2, dtype=np.float32)}


class RandomWaypointAgent:
    """The random-waypoint mobility model: go to a uniform point of S, then another.

    A new waypoint is drawn when the sensor is within ``tolerance`` of its
    waypoint or ``timeout`` seconds after it was drawn (a waypoint in an
    obstacle is never reached: the sensor goes to the nearest free point).

    Parameters
    ----------
    side : float
        L, m.
    rng : numpy.random.Generator or int or None
    tolerance : float, optional
        m; default ``0.02 * side``.
    timeout : float
        s (> 0).
    """

    def __init__(
        self,
        side: float,
        *,
        rng: np.random.Generator | int | None = None,
        tolerance: float | None = None,
        timeout: float = 30.0,
    ) -> None:
        self.side = check_positive("side", side)
        self.rng = check_rng("rng", rng)
        self.tolerance = (
            0.02 * self.side if tolerance is None else check_positive("tolerance", tolerance)
        )
        self.timeout = check_positive("timeout", timeout)
        self._goal: np.ndarray | None = None
        self._since = 0.0

    def __call__(self, observation: dict) -> dict:
        """The action for ``observation``: mode 1 (:attr:`ActionMode.WAYPOINT`)."""
        pos = np.asarray(observation["pose"][:2], dtype=float)
        now = float(observation["time"][0])
        if (
            self._goal is None
            or np.hypot(*(pos - self._goal)) <= self.tolerance
            or now - self._since >= self.timeout
            or now < self._since  # a new episode
        ):
            self._goal = self.rng.uniform(0.0, self.side, 2)
            self._since = now
        return {"mode": int(ActionMode.WAYPOINT), "waypoint": self._goal.astype(np.float32)}


class FleeingEvader:
    """A scripted evader: away from the nearest sensor it sees, towards the nearest exit of S.

    The rule, from the evader's observation (:mod:`mpsensor.envs.evaders`):

    - no sensor within its sensing radius: keep the leg it is on (the action
      is its own velocity, which the environment reads as "keep");
    - else head along ``u_away + exit_weight * u_exit`` at ``speed_max``:
      ``u_away`` the unit vector from the nearest sensor it sees (the first
      row of ``"sensors"``: nearest, ties by index) to itself, ``u_exit`` the
      outward normal of the nearest exit ahead: the nearest side of S among
      those its velocity points to (every side when it stands still; ties:
      left, right, bottom, top), so that a target that has just entered is
      not sent back out where it came in; if that sum vanishes, ``u_exit``
      alone.

    Parameters
    ----------
    side : float
        L, m.
    speed_max : float
        Its fleeing speed, m/s (the top of its action space: ``env.action_space(agent).high[1]``).
    exit_weight : float
        How strongly the nearest exit pulls (>= 0; 0: straight away from the sensor).
    """

    def __init__(self, side: float, speed_max: float, *, exit_weight: float = 1.0) -> None:
        self.side = check_positive("side", side)
        self.speed_max = check_positive("speed_max", speed_max)
        self.exit_weight = check_positive("exit_weight", exit_weight, allow_zero=True)

    def exit_direction(self, position: np.ndarray, velocity: np.ndarray) -> np.ndarray:
        """The outward normal of the nearest exit ahead (class docstring), shape (2,).

        Parameters
        ----------
        position : ndarray, shape (2,)
            m.
        velocity : ndarray, shape (2,)
            m/s.
        """
        x, y = float(position[0]), float(position[1])
        gaps = (x, self.side - x, y, self.side - y)
        normals = ((-1.0, 0.0), (1.0, 0.0), (0.0, -1.0), (0.0, 1.0))
        ahead = [k for k, n in enumerate(normals) if n[0] * velocity[0] + n[1] * velocity[1] > 0]
        best = min(ahead or range(4), key=lambda k: (gaps[k], k))
        return np.array(normals[best])

    def __call__(self, observation: dict) -> np.ndarray:
        """The action for ``observation``: ``[heading (rad), speed (m/s)]``, float32."""
        own = np.asarray(observation["own"], dtype=float)
        mask = np.asarray(observation["sensors_mask"])
        if not mask.any():
            speed = float(np.hypot(own[2], own[3]))
            heading = math.atan2(own[3], own[2]) if speed > 0 else 0.0
            return np.array([heading, speed if speed > 0 else self.speed_max], dtype=np.float32)
        nearest = np.asarray(observation["sensors"][0, :2], dtype=float)
        away = own[:2] - nearest
        norm = float(np.hypot(*away))
        u_exit = self.exit_direction(own[:2], own[2:])
        d = (away / norm if norm > 0 else np.zeros(2)) + self.exit_weight * u_exit
        if float(np.hypot(*d)) < 1e-9:
            d = u_exit
        return np.array([math.atan2(d[1], d[0]), self.speed_max], dtype=np.float32)


@dataclass(frozen=True)
class Rollout:
    """One episode of the environment (:func:`rollout`).

    Attributes
    ----------
    times : ndarray, shape (S + 1,)
        The game's clock at the reset and after each of the S steps, s.
    positions : ndarray, shape (S + 1, N, 2)
        Every sensor's position then, m.
    rewards : dict
        Agent -> ndarray, shape (S,): its reward at each step.
    returns : dict
        Agent -> the sum of its rewards.
    terminated, truncated : bool
        How the episode ended (both False: ``max_steps`` reached first).
    result : SimulationResult
        The game played (its events, summary, ...).
    """

    times: np.ndarray
    positions: np.ndarray
    rewards: dict[str, np.ndarray]
    returns: dict[str, float]
    terminated: bool
    truncated: bool
    result: SimulationResult


def rollout(
    env: SensorNetworkEnv,
    agents: Agent | Mapping[str, Agent],
    *,
    seed: int | None = None,
    max_steps: int | None = None,
) -> Rollout:
    """Play one episode: reset ``env`` with ``seed`` and step it with the agents' actions.

    Parameters
    ----------
    env : SensorNetworkEnv
    agents : callable or dict
        One agent for every agent (sensors and evaders), or agent name -> agent.
    seed : int, optional
        Of :meth:`SensorNetworkEnv.reset`.
    max_steps : int, optional
        Stop after this many steps (default: the game's end).

    Returns
    -------
    Rollout
    """
    if not isinstance(env, SensorNetworkEnv):
        fail("env", "must be a SensorNetworkEnv (mpsensor.envs.parallel_env)", env)
    if isinstance(agents, Mapping):
        missing = [a for a in env.possible_agents if a not in agents]
        if missing:
            fail("agents", f"has no agent for {', '.join(missing)}", sorted(agents))
        policy = dict(agents)
    elif callable(agents):
        policy = dict.fromkeys(env.possible_agents, agents)
    else:
        fail("agents", "must be a callable or a dict agent name -> callable", agents)
    limit = None if max_steps is None else check_int("max_steps", max_steps, minimum=0)
    obs, _ = env.reset(seed=seed)
    g = env.game.state
    times = [env.game.time]
    positions = [np.array([s.state[:2] for s in g.sensors])]
    rewards: dict[str, list[float]] = {a: [] for a in env.possible_agents}
    term = trunc = False
    steps = 0
    while env.agents and (limit is None or steps < limit):
        actions = {a: policy[a](obs[a]) for a in env.agents}
        obs, rew, terms, truncs, _ = env.step(actions)
        for a in env.possible_agents:
            rewards[a].append(rew.get(a, 0.0))
        term, trunc = any(terms.values()), any(truncs.values())
        times.append(env.game.time)
        positions.append(np.array([s.state[:2] for s in g.sensors]))
        steps += 1
    arrays = {a: np.array(r, dtype=float) for a, r in rewards.items()}
    return Rollout(
        times=np.array(times),
        positions=np.array(positions),
        rewards=arrays,
        returns={a: float(r.sum()) for a, r in arrays.items()},
        terminated=term,
        truncated=trunc,
        result=env.result(),
    )
