r"""The evader team of the environment: its agents, what they see and do, their rewards.

With ``parallel_env(scenario, evaders="agents")`` (:class:`EvaderControl`)
every target of the scenario is an agent ``"evader_{j+1}"`` (numbered from
1 like the sensors' ``"sensor_{i+1}"``; agent ``"evader_{j+1}"`` is
``scenario.targets[j]``).  Until its first action a target flies its
scenario motion; an action sends it straight at a heading and speed from
the game's time on (:func:`mpsensor.sim.steering.steer_target`, a new
straight leg: the engine's entry times stay exact), for every step of
``dt`` the environment step plays.

Observation (a ``gymnasium.spaces.Dict``, ``float32``)
    =====================  ==========  ==========================================
    key                    shape       content
    =====================  ==========  ==========================================
    ``"own"``              (4,)        own ``x, y`` (m, in [0, L]), ``vx, vy``
                                       (m/s); zeros out of the game
    ``"in_game"``          ()          ``Discrete(2)``: 1 entered, not captured,
                                       not gone
    ``"time"``             (1,)        the game's clock, s, in [0, t_max]
    ``"sensors"``          (N, 4)      the sensors within the evader's sensing
                                       radius, nearest first (ties: sensor
                                       index): ``x, y, heading, distance``
                                       (m, rad, m; centre to centre)
    ``"sensors_mask"``     (N,)        ``MultiBinary``: 1 for a real row
    =====================  ==========  ==========================================

    Every sensor counts, patrolling or pursuing: an evader sees platforms,
    not the network's modes.  Nothing else of the network (tracks,
    detections) is in it.

Action (``Box`` of shape (2,): ``heading`` rad, ``speed`` m/s)
    ``heading`` in [-pi, pi], ``speed`` in [V_tau,min, V_tau,max].
    The speed bounds are the game's (``[game] target_speed_min`` /
    ``target_speed_max``, by default the least and greatest speed of the
    scenario's targets: :func:`mpsensor.sim.network.association_settings`),
    the lower one floored at ``1e-3`` times the upper one (a leg needs a
    positive speed).  An action outside the Box is **clipped** by a stated
    rule, never refused: the heading is wrapped into [-pi, pi] (the same
    direction), the speed clipped into its bounds; ``infos[agent]["clipped"]``
    says whether the speed was outside them (beyond float32 rounding).  A
    non-finite or misshapen action is an error.  An action within ``1e-6
    V_tau,max`` of the target's velocity now keeps its leg (no new course
    change); a missing action keeps it too.  An action of an evader whose
    target has not entered yet does nothing.

Rewards (zero-sum)
    The pursuers' rewards of a step (:class:`~mpsensor.envs.spaces.RewardWeights`),
    negated and attributed: evader ``j`` gets minus the part of the
    pursuers' total that concerns target ``j`` (its captures and detections,
    each counted for every sensor with ``team=True``; ``N`` times its escape
    reward, every sensor gets it), and an equal share of minus the rest
    (false alarms, the time reward of the ``N`` sensors) with the other
    evaders live at the step's start.  So at every step
    ``sum(pursuer rewards) + sum(evader rewards) == 0`` (to rounding) while
    an evader lives; after the last target left (a final rearrangement),
    the sensors' time rewards have no counterpart.

End
    An evader whose target is captured or has left S is terminated and
    leaves ``agents`` at that step; at the game's end every agent ends
    (terminated, or truncated at ``t_max``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from gymnasium import spaces

from mpsensor._validation import fail
from mpsensor.envs.spaces import RewardWeights
from mpsensor.sim.records import Event, EventKind, TargetMode
from mpsensor.sim.state import GameState

__all__ = [
    "EVADER_SENSOR_FIELDS",
    "EvaderControl",
    "EvaderSettings",
    "evader_action",
    "evader_action_space",
    "evader_name",
    "evader_observation",
    "evader_observation_space",
    "evader_rewards",
    "target_gone",
]

#: Columns of a row of an evader's ``"sensors"``.
EVADER_SENSOR_FIELDS = ("x", "y", "heading", "distance")

#: An action this close to the velocity now (times V_tau,max) keeps the leg.
KEEP_TOL = 1e-6

_F32 = np.float32


class EvaderControl(StrEnum):
    """Who moves the targets of the environment (``parallel_env(..., evaders=...)``)."""

    MOTION = "motion"
    """Their scenario motion models (``[[targets]] motion``): no evader agents;
    the environment of the sensors alone (the default)."""
    AGENTS = "agents"
    """One agent per target, ``"evader_1"``, ...: the second team."""


def evader_name(target: int) -> str:
    """The agent of the 0-based target index ``target``: ``"evader_{target + 1}"``."""
    return f"evader_{target + 1}"


@dataclass(frozen=True)
class EvaderSettings:
    """What the evaders of an environment may see and do.

    Attributes
    ----------
    radius : float
        Sensing radius of every evader, m (> 0).
    speed_min, speed_max : float
        Bounds of an evader's speed, m/s (``0 < speed_min <= speed_max``).
    """

    radius: float
    speed_min: float
    speed_max: float


def evader_observation_space(n_sensors: int, side: float, t_max: float) -> spaces.Dict:
    """The observation space of one evader (module docstring)."""
    inf = np.inf
    own_lo = np.array([0.0, 0.0, -inf, -inf], dtype=_F32)
    own_hi = np.array([side, side, inf, inf], dtype=_F32)
    row_lo = np.array([0.0, 0.0, -math.pi, 0.0], dtype=_F32)
    row_hi = np.array([side, side, math.pi, inf], dtype=_F32)
    n = n_sensors
    return spaces.Dict(
        {
            "own": spaces.Box(own_lo, own_hi, dtype=_F32),
            "in_game": spaces.Discrete(2),
            "time": spaces.Box(0.0, t_max, shape=(1,), dtype=_F32),
            "sensors": spaces.Box(np.tile(row_lo, (n, 1)), np.tile(row_hi, (n, 1)), dtype=_F32),
            "sensors_mask": spaces.MultiBinary(n),
        }
    )


def evader_action_space(settings: EvaderSettings) -> spaces.Box:
    """The action space of one evader: ``heading`` (rad), ``speed`` (m/s)."""
    low = np.array([-math.pi, settings.speed_min], dtype=_F32)
    high = np.array([math.pi, settings.speed_max], dtype=_F32)
    return spaces.Box(low, high, dtype=_F32)


def target_gone(g: GameState, target: int) -> bool:
    """Whether a target has left the game for good (captured or out of S)."""
    return g.targets[target].mode in (TargetMode.CAPTURED, TargetMode.ESCAPED)


def evader_observation(g: GameState, target: int, radius: float) -> dict:
    """The observation of the evader of ``target`` now (module docstring)."""
    n, side, now = len(g.sensors), g.side, g.time
    own = np.zeros(4)
    rows = np.zeros((n, len(EVADER_SENSOR_FIELDS)), dtype=_F32)
    mask = np.zeros(n, dtype=np.int8)
    live = g.in_game(target, now)
    if live:
        motion = g.targets[target].motion
        p = np.clip(motion.position(now, side), 0.0, side)  # within rounding of S
        own[:2], own[2:] = p, motion.velocity(now, side)
        seen = []
        for i, s in enumerate(g.sensors):
            x, y, theta = s.state
            d = math.hypot(x - p[0], y - p[1])
            if d <= radius:
                row = (min(max(x, 0.0), side), min(max(y, 0.0), side))
                seen.append((d, i, [*row, math.remainder(theta, 2 * math.pi), d]))
        seen.sort(key=lambda r: (r[0], r[1]))
        for k, (_, _, row) in enumerate(seen):
            rows[k] = row
            mask[k] = 1
    return {
        "own": own.astype(_F32),
        "in_game": int(live),
        "time": np.array([now], dtype=_F32),
        "sensors": rows,
        "sensors_mask": mask,
    }


def evader_action(
    agent: str, action: object, settings: EvaderSettings
) -> tuple[float, float, bool]:
    """An evader's action as ``(heading, speed, clipped)`` by the module's rule.

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        For an action that is not 2 finite numbers.
    """
    try:
        a = np.asarray(action, dtype=float)
    except (TypeError, ValueError):
        a = None
    if a is None or a.shape != (2,) or not np.all(np.isfinite(a)):
        fail(
            f"actions[{agent!r}]", "must be 2 finite numbers (heading in rad, speed in m/s)", action
        )
    heading = math.remainder(float(a[0]), 2 * math.pi)
    lo, hi = settings.speed_min, settings.speed_max
    speed = min(max(float(a[1]), lo), hi)
    clipped = not (float(_F32(lo)) <= float(a[1]) <= float(_F32(hi)))
    return heading, speed, clipped


def evader_rewards(
    events: list[Event],
    weights: RewardWeights,
    n_sensors: int,
    live: list[int],
    elapsed: float,
) -> dict[int, float]:
    """The zero-sum rewards of the live evaders for a step (module docstring).

    Parameters
    ----------
    events : list of Event
        The step's events.
    weights : RewardWeights
        The pursuers' reward weights.
    n_sensors : int
        N, the sensors (each is a pursuer agent).
    live : list of int
        The targets whose evaders were live at the step's start.
    elapsed : float
        The step's game time, s.

    Returns
    -------
    dict
        Target index -> its evader's reward.
    """
    w = weights
    per_event = n_sensors if w.team else 1  # how many sensors get a sensor's own reward
    own = dict.fromkeys(live, 0.0)
    shared = n_sensors * w.time * elapsed
    for e in events:
        j = e.target
        if e.kind is EventKind.ESCAPE:
            part = n_sensors * w.escape
        elif e.sensor is None:
            continue
        elif e.kind is EventKind.CAPTURE:
            part = per_event * w.capture
        elif e.kind is EventKind.DETECT:
            part = per_event * w.detection
        elif e.kind is EventKind.FALSE_ALARM:
            part, j = per_event * w.false_alarm, None
        else:
            continue
        if j is not None and j in own:
            own[j] -= part
        else:
            shared += part
    if not live:
        return {}
    share = shared / len(live)
    return {j: own[j] - share for j in live}
