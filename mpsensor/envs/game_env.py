r"""The detection-pursuit game as a PettingZoo ``ParallelEnv`` (:class:`SensorNetworkEnv`).

Agents are the sensors, named ``"sensor_1"``, ``"sensor_2"``, ... (numbered
from 1 like every table and figure of mpsensor; agent ``"sensor_{i+1}"`` is
``scenario.sensors[i]``, index ``i`` of the 0-based Python API).  One call
of :meth:`~SensorNetworkEnv.step` plays ``steps_per_action`` steps of the
game's ``dt`` (:class:`mpsensor.sim.stepping.GameRun`), with every event at
its exact time inside them.  Observations, actions and the global state:
:mod:`mpsensor.envs.spaces`; rewards: :class:`~mpsensor.envs.spaces.RewardWeights`.

Actions
    ``{"mode": 0, ...}`` leaves the sensor to the game's own policy
    (``[game] policy``): with every agent doing so, the environment plays
    exactly the game of :func:`mpsensor.simulate` and ``mpsensor run``,
    event for event (:class:`~mpsensor.envs.agents.PaperPolicyAgent`).
    ``{"mode": 1, "waypoint": [x, y]}`` holds the sensor: it goes to the
    waypoint (the nearest point of the free space if it is in an obstacle)
    along the obstacle-free shortest path at ``v_max``
    (:class:`~mpsensor.envs.held.HeldSensors`, the game's hook, says what a
    held sensor may do).  A missing agent's action is mode 0.
    **Out-of-range waypoints are clipped, never refused**: a finite waypoint
    outside the action space's ``[0, L]^2`` goes to its nearest point of
    ``[0, L]^2`` (each coordinate clipped), and ``infos[agent]["clipped"]``
    is True at that step (False otherwise, and for mode 0); a non-finite or
    misshapen waypoint is an error.  ``flatten=True``
    (:mod:`mpsensor.envs.flat`) makes every observation and action a
    ``Box``, with the same values and rules.

End
    ``terminated``: the game's own end (every target captured or gone, after
    the final rearrangement if the scenario asks for it, once the sensors
    the game moves have arrived; at once for a scenario without targets).
    ``truncated``: ``t_max`` reached first.  Every sensor agent ends at the same
    step (an evader ends earlier when its target is captured or gone).

Seeding
    ``reset(seed=s)`` plays the game with ``GameConfig.seed = s`` (the seed of
    every random draw: false alarms, missed detections, noise) and seeds the
    environment's own generator with ``s``; a later ``reset()`` without a
    seed draws the next game's seed from that generator.  The first
    ``reset()`` without a seed plays the scenario's own ``seed`` (so that
    the environment reproduces ``mpsensor run``), not an entropy seed as
    Gymnasium's default would.  ``random_targets=True`` (or
    ``reset(options={"random_targets": True})``) draws the targets anew from
    the game's seed (:mod:`mpsensor.envs.drawn`).

Evaders
    ``evaders="agents"`` (:class:`~mpsensor.envs.evaders.EvaderControl`) adds
    a second team, ``"evader_1"``, ... (one per target, after the sensors in
    ``possible_agents``) that steers the targets: its observations, actions,
    zero-sum rewards and ends are in :mod:`mpsensor.envs.evaders`.  The
    default ``"motion"`` is the environment of the sensors alone.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from typing import Any

import numpy as np
from pettingzoo import ParallelEnv

from mpsensor._validation import (
    check_choice,
    check_instance,
    check_int,
    check_positive,
    check_rng,
    fail,
)
from mpsensor.envs.drawn import draw_targets, pinned_config, targets_rng
from mpsensor.envs.evaders import (
    KEEP_TOL,
    EvaderControl,
    EvaderSettings,
    evader_action,
    evader_action_space,
    evader_name,
    evader_observation,
    evader_observation_space,
    evader_rewards,
    target_gone,
)
from mpsensor.envs.flat import EVADER_KEYS, SENSOR_KEYS, FlatLayout, flat_action, flat_action_space
from mpsensor.envs.held import HeldSensors
from mpsensor.envs.render import render_game
from mpsensor.envs.spaces import (
    ActionMode,
    RewardWeights,
    action_space,
    observation,
    observation_space,
    state,
    state_space,
)
from mpsensor.io import load_scenario
from mpsensor.scenario import MAX_GAME_STEPS, GameConfig, Scenario
from mpsensor.sim.network import association_settings
from mpsensor.sim.outcomes import GameEnd
from mpsensor.sim.records import EventKind, SimulationResult
from mpsensor.sim.state import GameState
from mpsensor.sim.steering import steer_target
from mpsensor.sim.stepping import GameRun

__all__ = ["MAX_SLOTS", "RENDER_MODES", "SensorNetworkEnv", "agent_name", "parallel_env"]

#: Most rows of ``"tracks"`` or ``"detections"`` in an observation.
MAX_SLOTS = 1024

#: The render modes (``None``: no rendering).
RENDER_MODES = ("rgb_array",)


def agent_name(sensor: int) -> str:
    """The agent of the 0-based sensor index ``sensor``: ``"sensor_{sensor + 1}"``."""
    return f"sensor_{sensor + 1}"


class SensorNetworkEnv(ParallelEnv):
    """The game of a scenario as a PettingZoo ``ParallelEnv`` (module docstring).

    Build it with :func:`parallel_env`, whose parameters it takes.
    """

    metadata = {
        "name": "mpsensor_pursuit_v0",
        "render_modes": list(RENDER_MODES),
        "is_parallelizable": True,
        "render_fps": 10,
    }

    def __init__(
        self,
        scenario: Scenario,
        *,
        config: GameConfig | None = None,
        steps_per_action: int = 1,
        max_tracks: int = 8,
        max_detections: int = 8,
        rewards: RewardWeights | Mapping[str, Any] | None = None,
        render_mode: str | None = None,
        render_pixels: int = 400,
        evaders: EvaderControl | str = EvaderControl.MOTION,
        evader_radius: float | None = None,
        flatten: bool = False,
        random_targets: bool = False,
    ) -> None:
        check_instance("scenario", scenario, Scenario)
        config = GameConfig.from_scenario(scenario) if config is None else config
        check_instance("config", config, GameConfig, "GameConfig or None")
        self.steps_per_action = check_int(
            "steps_per_action", steps_per_action, minimum=1, maximum=MAX_GAME_STEPS
        )
        self.max_tracks = check_int("max_tracks", max_tracks, minimum=1, maximum=MAX_SLOTS)
        self.max_detections = check_int(
            "max_detections", max_detections, minimum=1, maximum=MAX_SLOTS
        )
        if rewards is None:
            rewards = RewardWeights()
        elif isinstance(rewards, Mapping):
            names = {f.name for f in dataclasses.fields(RewardWeights)}
            for key in rewards:
                if key not in names:
                    fail("rewards", f"has an unknown key {key!r}; keys: {sorted(names)}", rewards)
            rewards = RewardWeights(**rewards)
        self.rewards = check_instance(
            "rewards", rewards, RewardWeights, "RewardWeights, dict or None"
        )
        if render_mode is not None:
            check_choice("render_mode", render_mode, RENDER_MODES)
        self.render_mode = render_mode
        self.render_pixels = check_int("render_pixels", render_pixels, minimum=32, maximum=4096)
        if scenario.n_sensors == 0:
            fail("scenario", "must have at least one sensor (the agents)", scenario.name)
        self.scenario = scenario
        self.config = config
        self.possible_agents = [agent_name(i) for i in range(scenario.n_sensors)]
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        side, t_max, n = scenario.side, config.t_max, scenario.n_sensors
        obs = observation_space(n, side, t_max, self.max_tracks, self.max_detections)
        self.observation_spaces = {
            a: obs if i == 0 else _copy(obs) for i, a in enumerate(self.possible_agents)
        }
        self.action_spaces = {a: action_space(side) for a in self.possible_agents}
        self._evader: dict[str, int] = {}
        self.evaders = check_choice("evaders", evaders, EvaderControl)
        self.evader_settings = self._evader_team(evader_radius)
        self.state_space = state_space(n, scenario.n_targets, side, t_max)
        self.random_targets = _flag("random_targets", random_targets)
        self.flatten = _flag("flatten", flatten)
        self._flat: dict[str, FlatLayout] = {}
        if self.flatten:  # module mpsensor.envs.flat
            for a in self.possible_agents:
                keys = EVADER_KEYS if a in self._evader else SENSOR_KEYS
                self._flat[a] = FlatLayout.of(self.observation_spaces[a], keys)
                self.observation_spaces[a] = self._flat[a].space
                if a in self._index:
                    self.action_spaces[a] = flat_action_space(side)
        self._rng: np.random.Generator | None = None
        self._run: GameRun | None = None
        self._held = HeldSensors()
        self._trail: list[np.ndarray] = []

    def _evader_team(self, radius: float | None) -> EvaderSettings | None:
        """The evader agents and their spaces (with ``evaders="agents"``)."""
        if self.evaders is not EvaderControl.AGENTS:
            if radius is not None:
                fail("evader_radius", 'needs evaders="agents"', radius)
            return None
        sc = self.scenario
        if radius is None:  # an evader sees as far as the farthest-seeing sensor
            radius = max(spec.radius for spec in sc.sensors)
        radius = check_positive("evader_radius", radius)
        speeds = association_settings(sc, self.config)
        hi = speeds.speed_max
        settings = EvaderSettings(float(radius), max(speeds.speed_min, 1e-3 * hi), hi)
        obs = evader_observation_space(sc.n_sensors, sc.side, self.config.t_max)
        act = evader_action_space(settings)
        for j in range(sc.n_targets):
            a = evader_name(j)
            self._evader[a] = j
            self.possible_agents.append(a)
            self.observation_spaces[a] = obs if j == 0 else _copy(obs)
            self.action_spaces[a] = act if j == 0 else _copy(act)
        return settings

    # -- the spaces --------------------------------------------------------------

    def observation_space(self, agent: str):
        """The observation space of ``agent`` (the same object at every call)."""
        return self.observation_spaces[agent]

    def action_space(self, agent: str):
        """The action space of ``agent`` (the same object at every call)."""
        return self.action_spaces[agent]

    def flat_layout(self, agent: str) -> FlatLayout:
        """Which slice of ``agent``'s flat observation is what (``flatten=True`` only;
        :class:`~mpsensor.envs.flat.FlatLayout`)."""
        if not self._flat:
            fail("flat_layout", "needs flatten=True", agent)
        if agent not in self._flat:
            fail("agent", f"must be one of {self.possible_agents}", agent)
        return self._flat[agent]

    # -- the game ------------------------------------------------------------------

    @property
    def game(self) -> GameRun:
        """The game being played (after :meth:`reset`)."""
        if self._run is None:
            fail("env", "must be reset before it is stepped", "not reset")
        return self._run

    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start a new game; ``(observations, infos)``.

        Parameters
        ----------
        seed : int, optional
            The game's seed (module docstring, Seeding).
        options : dict, optional
            ``{"random_targets": bool}`` draws this game's targets anew, or
            not, whatever :func:`parallel_env`'s ``random_targets`` says
            (:mod:`mpsensor.envs.drawn`); no other key is read.
        """
        if seed is not None:
            self._rng = check_rng("seed", seed)
            game_seed = int(seed)
        elif self._rng is None:
            self._rng = np.random.default_rng(self.config.seed)
            game_seed = self.config.seed
        else:
            game_seed = int(self._rng.integers(0, 2**31 - 1))
        config = dataclasses.replace(self.config, seed=game_seed)
        scenario = self.scenario
        draw = (options or {}).get("random_targets", self.random_targets)
        if _flag("options['random_targets']", draw) and scenario.n_targets:
            config = pinned_config(scenario, config)
            scenario = draw_targets(scenario, config, targets_rng(game_seed))
        self._held = HeldSensors()
        self._run = GameRun(scenario, config, hooks=self._held)
        self.agents = list(self.possible_agents)
        self._trail = [self._positions()]
        g = self._run.state
        obs = self._observe(g)
        infos = {a: {"time": 0.0, "seed": game_seed} for a in self.agents}
        return obs, infos

    def step(self, actions: Mapping[str, Any]):
        """Apply the agents' actions and play ``steps_per_action`` steps of ``dt``.

        Returns
        -------
        observations, rewards, terminations, truncations, infos : dict
            Keyed by the agents live at the step's start (every sensor until the
            game ends; an evader until its target is captured or gone).
        """
        run = self.game
        if not self.agents:
            fail("env", "must be reset: the game is over", "stepped after its end")
        if not isinstance(actions, Mapping):
            fail("actions", "must be a dict agent -> action", actions)
        g = run.state
        commands: dict[str, Any] = {}
        for key in actions:
            if key not in self._index and key not in self._evader:
                fail("actions", f"has an unknown agent {key!r}", key)
        for a, i in self._items():
            commands[a] = self._apply(g, a, i, actions.get(a))
        evaders = self._evaders()
        steers = {a: self._steer(g, a, j, actions.get(a)) for a, j in evaders}
        g.changed = set()
        first, t0 = len(g.events), run.time
        for _ in range(self.steps_per_action):
            if run.step() or self._ended(run, g):
                break
        self._held.drop_captured_tracks(g, first)
        rewards = self._rewards(g, first, run.time - t0)
        if evaders:
            live = [j for _, j in evaders]
            team = evader_rewards(
                g.events[first:], self.rewards, self.scenario.n_sensors, live, run.time - t0
            )
            rewards.update({a: team[j] for a, j in evaders})
        done = run.done or self._ended(run, g)
        obs = self._observe(g)
        # the game's own end (captured, cleared, no targets), or t_max
        ended = done and run.end_reason is not GameEnd.T_MAX
        term = {a: ended for a in self.agents}
        trunc = {a: done and not ended for a in self.agents}
        infos: dict[str, dict] = {a: {"time": run.time} for a in self.agents}
        for a, info in infos.items():
            info.update(steers[a] if a in steers else commands[a])
        for a, j in evaders:
            term[a] = term[a] or target_gone(g, j)
            trunc[a] = trunc[a] and not term[a]
        if done:
            for a in self.agents:
                infos[a]["end_reason"] = str(run.end_reason)
            self.agents = []
        else:
            self.agents = [a for a in self.agents if not term[a]]
        self._trail.append(self._positions())
        return obs, rewards, term, trunc, infos

    def _ended(self, run: GameRun, g: GameState) -> bool:
        """The game's end with agents (module docstring, End): the game over and,
        with a final rearrangement, the sensors the game moves arrived (held ones
        move on as long as their agents want)."""
        if not run.over:
            return False
        if not self.config.final_rearrangement:
            return True
        free = [i for i in range(self.scenario.n_sensors) if i not in self._held.held]
        return run.rearranged and not any(g.is_moving(i) for i in free)

    def _items(self):
        """``(agent, sensor)`` of the live sensor agents."""
        return [(a, self._index[a]) for a in self.agents if a in self._index]

    def _evaders(self) -> list[tuple[str, int]]:
        """``(agent, target)`` of the live evader agents."""
        return [(a, self._evader[a]) for a in self.agents if a in self._evader]

    def _observe(self, g: GameState) -> dict[str, Any]:
        """Every live agent's observation now."""
        obs: dict[str, Any] = {
            a: observation(g, i, self.max_tracks, self.max_detections) for a, i in self._items()
        }
        if self.evader_settings is not None:
            radius = self.evader_settings.radius
            obs.update({a: evader_observation(g, j, radius) for a, j in self._evaders()})
        if self._flat:
            return {a: self._flat[a].flatten(o) for a, o in obs.items()}
        return obs

    def _steer(self, g: GameState, agent: str, target: int, action: Any) -> dict[str, Any]:
        """One evader's action now (:mod:`mpsensor.envs.evaders`); its infos."""
        if action is None:
            return {"steered": False, "clipped": False}
        settings = self.evader_settings
        heading, speed, clipped = evader_action(agent, action, settings)
        steered = False
        if g.in_game(target, g.time):
            now = g.targets[target].motion.velocity(g.time, g.side)
            new = speed * np.array([math.cos(heading), math.sin(heading)])
            if float(np.hypot(*(new - now))) > KEEP_TOL * settings.speed_max:
                steered = steer_target(g, target, heading, speed)
        return {"steered": steered, "clipped": clipped, "heading": heading, "speed": speed}

    def _apply(self, g: GameState, agent: str, i: int, action: Any) -> dict[str, Any]:
        """One agent's action now; its infos: what was done (``"command"``:
        ``"policy"``, ``"waypoint"``, ``"no path"``) and whether the waypoint
        was outside S (``"clipped"``; module docstring, Actions)."""
        mode, goal = ActionMode.POLICY, None
        if action is not None and self._flat and not isinstance(action, Mapping):
            action = flat_action(agent, action)
        if action is not None:
            if not isinstance(action, Mapping) or "mode" not in action:
                fail(f"actions[{agent!r}]", 'must be a dict with "mode" (and "waypoint")', action)
            raw = action["mode"]
            if isinstance(raw, np.ndarray) and raw.shape == ():
                raw = raw.item()
            mode = ActionMode(check_int(f"actions[{agent!r}]['mode']", raw, minimum=0, maximum=1))
            if mode is ActionMode.WAYPOINT:
                if "waypoint" not in action:
                    fail(f"actions[{agent!r}]", 'must have a "waypoint" with mode 1', action)
                try:
                    goal = np.asarray(action["waypoint"], dtype=float)
                except (TypeError, ValueError):
                    goal = None
                if goal is None or goal.shape != (2,) or not np.all(np.isfinite(goal)):
                    fail(
                        f"actions[{agent!r}]['waypoint']",
                        "must be 2 finite numbers (x, y in metres)",
                        action["waypoint"],
                    )
        if mode is ActionMode.POLICY:
            self._held.release(g, i)
            return {"command": "policy", "clipped": False}
        inside = np.clip(goal, 0.0, self.scenario.side)
        done = "waypoint" if self._held.command(g, i, inside) else "no path"
        return {"command": done, "clipped": bool(np.any(inside != goal))}

    def _rewards(self, g: GameState, first: int, elapsed: float) -> dict[str, float]:
        w = self.rewards
        own = np.zeros(self.scenario.n_sensors)
        common = w.time * elapsed
        for e in g.events[first:]:
            if e.kind is EventKind.ESCAPE:
                common += w.escape
            elif e.sensor is None:
                continue
            elif e.kind is EventKind.CAPTURE:
                own[e.sensor] += w.capture
            elif e.kind is EventKind.DETECT:
                own[e.sensor] += w.detection
            elif e.kind is EventKind.FALSE_ALARM:
                own[e.sensor] += w.false_alarm
        if w.team:
            own[:] = own.sum()
        return {a: float(own[i] + common) for a, i in self._items()}

    def state(self) -> np.ndarray:
        """The global state now (:func:`mpsensor.envs.spaces.state`: the truth)."""
        return state(self.game.state)

    def result(self) -> SimulationResult:
        """The :class:`~mpsensor.sim.records.SimulationResult` of the game so far."""
        return self.game.result()

    # -- rendering -------------------------------------------------------------------

    def _positions(self) -> np.ndarray:
        return np.array([s.state[:2] for s in self.game.state.sensors])

    def render(self) -> np.ndarray | None:
        """An ``(H, W, 3)`` ``uint8`` image of the game now (``render_mode="rgb_array"``:
        :func:`mpsensor.envs.render.render_game`); None without a render mode."""
        if self.render_mode is None:
            return None
        trail = np.array(self._trail)
        return render_game(self.scenario, self.game.state, trail, self.render_pixels)

    def close(self) -> None:
        """Nothing to release (no window is opened); the game is dropped."""
        self._run = None
        self.agents = []


def _flag(name: str, value: Any) -> bool:
    """``value``, a bool (``name: must be True or False, got ...`` otherwise)."""
    if not isinstance(value, (bool, np.bool_)):
        fail(name, "must be True or False", value)
    return bool(value)


def _copy(space):
    """An equal, separate space (each agent's space seeds on its own)."""
    import copy

    return copy.deepcopy(space)


def parallel_env(scenario: Scenario | str | os.PathLike[str], **options: Any) -> SensorNetworkEnv:
    """The detection-pursuit game of a scenario as a PettingZoo ``ParallelEnv``.

    Parameters
    ----------
    scenario : Scenario or str or path-like
        The scenario, or its TOML file (:func:`mpsensor.io.load_scenario`).
    **options
        ``config`` (:class:`~mpsensor.scenario.GameConfig`; default: the
        scenario's ``[game]`` table), ``steps_per_action`` (steps of ``dt``
        per environment step, default 1), ``max_tracks`` (rows of the
        observation's ``"tracks"``, default 8), ``max_detections`` (rows of
        ``"detections"``, default 8), ``rewards``
        (:class:`~mpsensor.envs.spaces.RewardWeights` or a dict of its
        fields), ``render_mode`` (``"rgb_array"`` or None), ``render_pixels``
        (side of the rendered image, default 400), ``evaders``
        (:class:`~mpsensor.envs.evaders.EvaderControl`: ``"motion"``, the
        default, or ``"agents"``: a second team ``"evader_1"``, ...),
        ``evader_radius`` (the evaders' sensing radius, m; default the
        largest sensing radius of the sensors; only with ``evaders="agents"``),
        ``flatten`` (True: ``Box`` observations and actions,
        :mod:`mpsensor.envs.flat`; default False, the ``Dict`` spaces),
        ``random_targets`` (True: every reset draws the targets from the
        game's seed, :mod:`mpsensor.envs.drawn`; default False, the
        scenario's own targets).

    Returns
    -------
    SensorNetworkEnv
        Agents ``"sensor_1"``, ... (module :mod:`mpsensor.envs.game_env`).

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        For an unknown or bad option (``"max_tracks: must be >= 1, got 0"``).
    mpsensor.errors.ScenarioError
        For a bad scenario file.

    Examples
    --------
    >>> env = parallel_env("problems/scenario2.toml")
    >>> obs, infos = env.reset(seed=0)
    >>> env.agents
    ['sensor_1', 'sensor_2', 'sensor_3', 'sensor_4', 'sensor_5']
    >>> [round(float(v), 2) for v in obs["sensor_1"]["pose"]]  # x, y, heading
    [3.58, 8.79, -2.85]

    Sensor 1 follows the game's policy, sensor 2 goes to (5, 5):

    >>> actions = {"sensor_1": {"mode": 0}, "sensor_2": {"mode": 1, "waypoint": [5.0, 5.0]}}
    >>> obs, rewards, term, trunc, infos = env.step(actions)
    >>> infos["sensor_2"]["command"], int(obs["sensor_2"]["mode"])
    ('waypoint', 1)

    ``flatten=True``: one ``float32`` vector per agent; an action ``[mode, x, y]``
    (mode >= 0.5: go to the waypoint, clipped into S):

    >>> flat = parallel_env("problems/scenario2.toml", flatten=True)
    >>> obs, infos = flat.reset(seed=0)
    >>> obs["sensor_1"].shape, flat.action_space("sensor_1").shape
    ((125,), (3,))
    >>> out = flat.step({"sensor_2": [1.0, 5.0, 12.0]})
    >>> out[4]["sensor_2"]["command"], out[4]["sensor_2"]["clipped"]
    ('waypoint', True)
    """
    if not isinstance(scenario, Scenario):
        if not isinstance(scenario, (str, os.PathLike)) or isinstance(scenario, bytes):
            fail("scenario", "must be a Scenario or a scenario file path", scenario)
        if not os.path.isfile(scenario):
            fail("scenario", "must be a Scenario or an existing scenario file", scenario)
        scenario = load_scenario(scenario)
    allowed = (
        "config",
        "steps_per_action",
        "max_tracks",
        "max_detections",
        "rewards",
        "render_mode",
        "render_pixels",
        "evaders",
        "evader_radius",
        "flatten",
        "random_targets",
    )
    for key in options:
        if key not in allowed:
            fail("options", f"has an unknown option {key!r}; options: {', '.join(allowed)}", key)
    return SensorNetworkEnv(scenario, **options)
