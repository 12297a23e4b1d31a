"""The limits of a game and what is done before its first step (:func:`prepare_game`).

Limits (checked before the game starts, each an
:class:`~mpsensor.errors.InvalidArgumentError` naming the field):
:data:`~mpsensor.scenario.MAX_GAME_STEPS` steps (and scans),
expected false alarms (:func:`false_alarm_limit`: the game's other work,
between :data:`MAX_FALSE_ALARMS` and :data:`MAX_FALSE_ALARMS_HARD`), :data:`MAX_RECORDED`
recorded agent states, and a half turn or a crossing of S of a mobile
sensor within :data:`MAX_MANOEUVRE_TIME`; and the work budget
(:mod:`mpsensor.budget`) of the work the values imply
(:func:`estimate_work`: map cells, steps, scans, crossings of S, the
re-planning of partially observed tracks).
"""

from __future__ import annotations

import inspect
import logging
import math
import warnings
from dataclasses import dataclass
from pathlib import Path

from mpsensor import budget
from mpsensor._validation import check_choice, check_instance, fail
from mpsensor.scenario import DetectionDraws, DetectionModel, GameConfig, PolicyName, Scenario
from mpsensor.sim.policies import Policy, policy_from_name
from mpsensor.sim.records import PlacementSummary

__all__ = [
    "MAX_FALSE_ALARMS",
    "MAX_FALSE_ALARMS_HARD",
    "MAX_MANOEUVRE_TIME",
    "MAX_RECORDED",
    "STATES_PER_FALSE_ALARM",
    "GameWork",
    "PreparedGame",
    "check_limits",
    "estimate_work",
    "false_alarm_limit",
    "prepare_game",
]

log = logging.getLogger("mpsensor.sim")

#: False alarms a game may always expect (``false_alarm_rate`` x sensors x
#: ``t_max``), however small its other work (:func:`false_alarm_limit`).
MAX_FALSE_ALARMS = 10_000

#: Recorded agent states per false alarm a game may expect (:func:`false_alarm_limit`).
STATES_PER_FALSE_ALARM = 10

#: Most false alarms any game may expect: each is an update of the tracker
#: (the hard ceiling of :func:`false_alarm_limit`, whatever the scenario).
MAX_FALSE_ALARMS_HARD = 100_000

#: Most agent states a game records: (steps + 1) x (sensors + targets).
MAX_RECORDED = 5_000_000

#: Longest a mobile sensor may take for a half turn (pi / omega_max) or to cross S
#: (side / v_max), s: beyond it the times of a planned path lose their resolution.
MAX_MANOEUVRE_TIME = 1e9


@dataclass(frozen=True)
class PreparedGame:
    """A game ready for its first step (:func:`prepare_game`).

    Attributes
    ----------
    scenario : Scenario
        The one played (the placed one when the placement was used).
    config : GameConfig
    policy : Policy
    placement : PlacementSummary or None
    placement_time : float
        Wall time of the placement, s.
    """

    scenario: Scenario
    config: GameConfig
    policy: Policy
    placement: PlacementSummary | None
    placement_time: float


@dataclass(frozen=True)
class GameWork:
    """The work a game's values imply (:func:`estimate_work`), each bounded by
    :mod:`mpsensor.budget`.

    Attributes
    ----------
    map_cells : int or float
        Cells of the area map, ``ceil(side / map_cell)^2``; ``inf`` when
        ``side / map_cell`` overflows (a subnormal ``map_cell``), which the
        budget refuses.
    step_work : int
        Steps x :func:`mpsensor.budget.step_work` (sensors, targets).
    disk_crossings : float
        Expected crossings of the sensing disks' rims by the targets
        (:func:`mpsensor.budget.disk_crossings`, each a detection event).
    scan_pairs : int
        Scans x sensors x targets (0 with the entry model).
    crossings : float
        Crossings of S by the targets, sum of ``speed x t_max / side``.
    partial_work : float
        Units of the re-planning of partially observed events,
        :data:`mpsensor.budget.PARTIAL_EVENT_WORK` x sensors x
        :func:`mpsensor.budget.partial_events`.
    """

    map_cells: float
    step_work: int
    scan_pairs: int
    crossings: float
    disk_crossings: float = 0.0
    partial_work: float = 0.0

    @property
    def game_work(self) -> float:
        """Steps and detection events, units of :data:`mpsensor.budget.MAX_STEP_WORK`."""
        return self.step_work + budget.DISK_CROSSING_WORK * self.disk_crossings + self.partial_work


def estimate_work(scenario: Scenario, config: GameConfig) -> GameWork:
    """The work the values of a game imply, before anything is allocated.

    Parameters
    ----------
    scenario : Scenario
    config : GameConfig

    Returns
    -------
    GameWork
    """
    n, m = scenario.n_sensors, scenario.n_targets
    side = scenario.side
    per_side = side / config.resolved_map_cell(side)  # inf for a subnormal map_cell (5e-324)
    cells = max(1, math.ceil(per_side - 1e-9)) ** 2 if math.isfinite(per_side) else math.inf
    n_steps = max(1, math.ceil(config.t_max / config.dt - 1e-9))
    scans = 0
    if config.detection_model is DetectionModel.SCAN:
        scans = max(1, math.ceil(config.t_max / config.scan_interval - 1e-9)) * n * m
    speeds = [t.speed for t in scenario.targets]
    crossings = sum(speeds) * config.t_max / side
    rims = budget.disk_crossings(speeds, scenario.radii, config.t_max, side)
    partial = budget.partial_events(rims, m, scenario.k, scenario.k_partial)
    partial_work = budget.PARTIAL_EVENT_WORK * n * partial
    return GameWork(
        cells, n_steps * budget.step_work(n, m), scans, float(crossings), rims, partial_work
    )


def check_work(scenario: Scenario, config: GameConfig) -> None:
    """:func:`estimate_work` against the budget (:func:`mpsensor.budget.check_work`)."""
    work = estimate_work(scenario, config)
    n, m = scenario.n_sensors, scenario.n_targets
    fastest = max(range(m), key=lambda j: scenario.targets[j].speed, default=0)
    speed = (f"targets[{fastest}].speed", scenario.targets[fastest].speed if m else None)
    # the value responsible for the game's work: dt, the speeds when events dominate, or
    # k when the re-planning of partially observed tracks does
    events = budget.DISK_CROSSING_WORK * work.disk_crossings > work.step_work
    culprit = speed if events else ("game.dt", config.dt)
    if work.partial_work > max(work.step_work, budget.DISK_CROSSING_WORK * work.disk_crossings):
        culprit = ("k", scenario.k)
    for name, value, estimate, limit, what in (
        ("game.map_cell", config.map_cell, work.map_cells, budget.MAX_MAP_CELLS, "map cells"),
        (
            *speed,
            work.crossings,
            budget.MAX_CROSSINGS,
            f"crossings of S by the {m} targets (sum of speed x t_max / side, t_max = "
            f"{config.t_max:g} s; the fastest named)",
        ),
        (
            *culprit,
            work.game_work,
            budget.MAX_STEP_WORK,
            f"units of game work, ~1 us each (t_max / dt x {budget.step_work(n, m):,} for {n} "
            f"sensors and {m} targets + {work.disk_crossings:.3g} expected detection events "
            f"x {budget.DISK_CROSSING_WORK:,} + {work.partial_work:.3g} for re-planning "
            f"partially observed tracks (k = {scenario.k}), t_max = {config.t_max:g} s; fewer "
            "agents, a smaller k, a shorter t_max or a longer dt)",
        ),
        (
            "game.scan_interval",
            config.scan_interval,
            work.scan_pairs,
            budget.MAX_SCAN_PAIRS,
            f"looks (t_max / scan_interval x {n} sensors x {m} targets)",
        ),
    ):
        budget.check_work(name, value, estimate, limit, what)


def _caller_stacklevel() -> int:
    """The stack level of the first frame outside :mod:`mpsensor.sim` (for a warning)."""
    here = str(Path(__file__).resolve().parent)
    frame, level = inspect.currentframe(), 0
    while frame is not None and str(Path(frame.f_code.co_filename).resolve().parent) == here:
        frame, level = frame.f_back, level + 1
    return level


def prepare_game(
    scenario: Scenario, config: GameConfig | None, policy: Policy | str | None
) -> PreparedGame:
    """The checks and the placement of a game, before its first step.

    ``config`` None: :meth:`GameConfig.from_scenario`; ``policy`` None: the
    one ``config.policy`` names.  A scenario without targets is warned about
    (the game is over at t = 0)."""
    check_instance("scenario", scenario, Scenario)
    config = GameConfig.from_scenario(scenario) if config is None else config
    check_instance("config", config, GameConfig, "GameConfig or None")
    if config.controller == "mpc":
        period = config.control_steps() * config.dt
        for i, s in enumerate(scenario.sensors):
            if s.v_max > 0 and s.omega_max is not None and s.omega_max * period > math.pi:
                fail(
                    "config.mpc_period",
                    f"times omega_max of sensors[{i}] ({s.omega_max!r} rad/s) must be <= pi "
                    f"(the MPC's step is {period:g} s: at most half a turn per step)",
                    config.mpc_period,
                )
    check_limits(scenario, config)
    if isinstance(policy, str):  # a name, as GameConfig.policy takes
        policy = policy_from_name(check_choice("policy", policy, PolicyName))
    elif policy is None:
        policy = policy_from_name(config.policy)
    if not isinstance(policy, Policy):
        fail("policy", "must implement the Policy protocol or be a policy's name", policy)
    if scenario.n_targets == 0:
        text = f"scenario {scenario.name or '(unnamed)'} has no targets: the game is over at t = 0"
        log.warning("%s", text)
        warnings.warn(text, UserWarning, stacklevel=_caller_stacklevel())
    redetecting = (
        config.redetect and config.p_detect < 1 and config.detection_model is DetectionModel.ENTRY
    )
    idle = [
        name
        for name, on in (
            ("late_pursuit", config.late_pursuit is True),  # (None: on where it can act)
            ("seen_sweeps", getattr(config, "seen_sweeps", 1) > 1),
        )
        if on and not redetecting
    ]
    for name in idle:
        text = (
            f"game.{name} has no effect: it acts only with game.redetect = true, "
            "the entry model and p_detect < 1"
        )
        log.warning("%s", text)
        warnings.warn(text, UserWarning, stacklevel=_caller_stacklevel())
    if config.detection_draws is DetectionDraws.PAIR and config.p_detect >= 1:
        text = "game.detection_draws has no effect: with p_detect = 1 nothing is drawn"
        log.warning("%s", text)
        warnings.warn(text, UserWarning, stacklevel=_caller_stacklevel())
    placement = None
    place_time = 0.0
    if config.placement is not None:
        from mpsensor.placement import place_scenario  # here: scipy.optimize costs start-up time

        placed = place_scenario(
            scenario,
            config.placement,
            rng=config.seed,
            min_separation=config.placement_min_separation,
        )
        scenario, place_time = placed.scenario, placed.wall_time
        res = placed.result
        placement = PlacementSummary(
            method=config.placement,
            status=str(res.status),
            objective=float(res.objective),
            used=placed.used,
            message=placed.message if (placed.message and res.feasible) else None,
        )
    return PreparedGame(scenario, config, policy, placement, place_time)


def false_alarm_limit(n_agents: int, n_steps: int) -> int:
    """The most false alarms a game may expect: one per ten recorded agent states.

    The game's other work is a move of every agent at every step, ``(n_steps
    + 1) x n_agents`` recorded states.  A false alarm is one update of the
    tracker; at the paper's scale (``problems/large.toml``) one costs about
    ten agent-steps (1.3 ms against 0.13 ms, ``benchmarks/false_alarms.py``;
    a detection off its disk's rim starts no hypothesis).  So the game may
    expect one false alarm per :data:`STATES_PER_FALSE_ALARM` recorded
    states (their work about that of the rest of the game), at least
    :data:`MAX_FALSE_ALARMS` and at most :data:`MAX_FALSE_ALARMS_HARD`.

    Parameters
    ----------
    n_agents : int
        Sensors + targets.
    n_steps : int
        Steps of the game (``ceil(t_max / dt)``).

    Returns
    -------
    int

    Examples
    --------
    >>> false_alarm_limit(7, 1200), false_alarm_limit(60, 6000), false_alarm_limit(60, 10**6)
    (10000, 36006, 100000)
    """
    most = -(-(n_steps + 1) * n_agents // STATES_PER_FALSE_ALARM)
    return int(min(MAX_FALSE_ALARMS_HARD, max(MAX_FALSE_ALARMS, most)))


def check_limits(scenario: Scenario, config: GameConfig) -> None:
    """The limits of a game (module docstring), before anything is allocated."""
    n, m = scenario.n_sensors, scenario.n_targets
    n_steps = max(1, math.ceil(config.t_max / config.dt - 1e-9))
    if (n_steps + 1) * (n + m) > MAX_RECORDED:
        fail(
            "config.dt",
            f"gives {n_steps + 1:,} recorded states of {n + m} agents: (t_max / dt + 1) x "
            f"(sensors + targets) must be <= {MAX_RECORDED:,} (limit of mpsensor)",
            config.dt,
        )
    expected = config.false_alarm_rate * n * config.t_max
    most = false_alarm_limit(n + m, n_steps)
    if expected > most:
        fail(
            "config.false_alarm_rate",
            f"times {n} sensors and t_max = {config.t_max:g} s gives {expected:,.0f} expected "
            f"false alarms; must be <= {most:,} per game (one per {STATES_PER_FALSE_ALARM} "
            f"recorded agent states, {n_steps + 1:,} x {n + m}, within "
            f"{MAX_FALSE_ALARMS:,}..{MAX_FALSE_ALARMS_HARD:,}: limit of mpsensor)",
            config.false_alarm_rate,
        )
    for i, s in enumerate(scenario.sensors):
        if s.v_max <= 0 or s.omega_max is None:
            continue
        for field, value, what in (
            ("omega_max", math.pi / s.omega_max, "a half turn (pi / omega_max)"),
            ("v_max", scenario.side / s.v_max, "a crossing of S (side / v_max)"),
        ):
            if value > MAX_MANOEUVRE_TIME:
                fail(
                    f"scenario.sensors[{i}].{field}",
                    f"makes {what} last {value:.3g} s; must be <= {MAX_MANOEUVRE_TIME:g} s "
                    "(limit of mpsensor: plans that long lose the resolution of their times)",
                    getattr(s, field),
                )
    check_work(scenario, config)
