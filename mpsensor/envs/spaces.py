r"""What an agent of the environment sees and does: spaces, observations, actions, rewards.

Every agent is one sensor.  Its observation is a ``gymnasium.spaces.Dict``
of fixed shapes (``float32``; padded rows carry a 0 in their mask):

=====================  ==========  ====================================================
key                    shape       content
=====================  ==========  ====================================================
``"pose"``             (3,)        own ``x, y`` (m, in [0, L]) and heading (rad, [-pi, pi])
``"mode"``             ()          own mode, ``Discrete(2)``: 0 detection, 1 pursuit
``"time"``             (1,)        the game's clock, s, in [0, t_max]
``"others"``           (N - 1, 4)  the other sensors, in agent order: ``x, y, heading, mode``
``"tracks"``           (T, 7)      the network's live tracks, nearest first:
                                   ``x, y, vx, vy`` (the estimate now, m, m/s; one
                                   detection: its position, zero velocity),
                                   ``times`` (distinct detection times), ``level``
                                   (1 seen, 2 partially, 3 fully observed),
                                   ``pursuer`` (0 none, 1 this sensor, 2 another)
``"tracks_mask"``      (T,)        ``MultiBinary``: 1 for a real row
``"detections"``       (D, 4)      the network's last detections, newest first:
                                   ``age`` (s), ``x, y`` (m, as measured), ``mine``
                                   (1: made by this sensor); false alarms included,
                                   the network cannot tell them apart
``"detections_mask"``  (D,)        ``MultiBinary``
=====================  ==========  ====================================================

``T = max_tracks``, ``D = max_detections`` (options of
:func:`~mpsensor.envs.parallel_env`).  No observation holds a target's
identity or true position: tracks are the tracker's
(:class:`mpsensor.association.Associator`), detections carry no target.

The action of an agent is a ``Dict``: ``"mode"`` (``Discrete(2)``,
:class:`ActionMode`: 0 follow the game's own policy, 1 go to the waypoint)
and ``"waypoint"`` (``Box`` of shape (2,) in [0, L]^2, m; used with mode 1).

The global :func:`state` (for centralised critics) is the truth: every
sensor's ``x, y, heading, mode``, every target's ``x, y, in_game`` (zeros
when it is out of the game) and the time, flat.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from enum import IntEnum

import numpy as np
from gymnasium import spaces

from mpsensor._validation import check_real, fail
from mpsensor.sim.records import SensorMode, TargetMode
from mpsensor.sim.state import GameState

__all__ = [
    "DETECTION_FIELDS",
    "SENSOR_FIELDS",
    "TRACK_FIELDS",
    "ActionMode",
    "RewardWeights",
    "action_space",
    "observation",
    "observation_space",
    "state",
    "state_space",
]

#: Columns of a row of ``"others"`` (and of the sensors in :func:`state`).
SENSOR_FIELDS = ("x", "y", "heading", "mode")
#: Columns of a row of ``"tracks"``.
TRACK_FIELDS = ("x", "y", "vx", "vy", "times", "level", "pursuer")
#: Columns of a row of ``"detections"``.
DETECTION_FIELDS = ("age", "x", "y", "mine")

_LEVEL = {
    TargetMode.SEEN: 1.0,
    TargetMode.PARTIALLY_OBSERVED: 2.0,
    TargetMode.FULLY_OBSERVED: 3.0,
}
_F32 = np.float32


class ActionMode(IntEnum):
    """The ``"mode"`` of an action."""

    POLICY = 0
    """Follow the game's own policy (what ``mpsensor run`` does)."""
    WAYPOINT = 1
    """Go to the action's ``"waypoint"`` (the agent holds the sensor)."""


@dataclass(frozen=True)
class RewardWeights:
    """The weights of the reward, per agent and per environment step.

    An agent earns ``capture`` for each capture it makes, ``detection`` for each
    detection of a target it makes (a true one: the reward is the
    simulator's, not the network's), ``false_alarm`` for each false alarm of
    its own, ``escape`` for each target that leaves S uncaptured (every
    agent), and ``time`` per second of game time (every agent; a negative
    value is the usual time penalty).  With ``team=True`` every agent gets
    the whole team's captures, detections and false alarms.

    Parameters
    ----------
    capture, detection, false_alarm, escape, time : float
    team : bool
    """

    capture: float = 10.0
    detection: float = 1.0
    false_alarm: float = 0.0
    escape: float = -5.0
    time: float = -0.1
    team: bool = False

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "team":
                if not isinstance(value, (bool, np.bool_)):
                    fail("rewards.team", "must be True or False", value)
            else:
                object.__setattr__(self, f.name, check_real(f"rewards.{f.name}", value))


def _sensor_rows(side: float) -> tuple[np.ndarray, np.ndarray]:
    low = np.array([0.0, 0.0, -math.pi, 0.0], dtype=_F32)
    high = np.array([side, side, math.pi, 1.0], dtype=_F32)
    return low, high


def observation_space(
    n_sensors: int, side: float, t_max: float, max_tracks: int, max_detections: int
) -> spaces.Dict:
    """The observation space of one agent (module docstring)."""
    lo, hi = _sensor_rows(side)
    inf = np.inf
    track_lo = np.array([-inf, -inf, -inf, -inf, 0.0, 0.0, 0.0], dtype=_F32)
    track_hi = np.array([inf, inf, inf, inf, inf, 3.0, 2.0], dtype=_F32)
    det_lo = np.array([0.0, -inf, -inf, 0.0], dtype=_F32)
    det_hi = np.array([inf, inf, inf, 1.0], dtype=_F32)
    t, d, o = max_tracks, max_detections, n_sensors - 1
    return spaces.Dict(
        {
            "pose": spaces.Box(lo[:3], hi[:3], dtype=_F32),
            "mode": spaces.Discrete(2),
            "time": spaces.Box(0.0, t_max, shape=(1,), dtype=_F32),
            "others": spaces.Box(np.tile(lo, (o, 1)), np.tile(hi, (o, 1)), dtype=_F32),
            "tracks": spaces.Box(np.tile(track_lo, (t, 1)), np.tile(track_hi, (t, 1)), dtype=_F32),
            "tracks_mask": spaces.MultiBinary(t),
            "detections": spaces.Box(np.tile(det_lo, (d, 1)), np.tile(det_hi, (d, 1)), dtype=_F32),
            "detections_mask": spaces.MultiBinary(d),
        }
    )


def action_space(side: float) -> spaces.Dict:
    """The action space of one agent (module docstring)."""
    return spaces.Dict(
        {
            "mode": spaces.Discrete(len(ActionMode)),
            "waypoint": spaces.Box(0.0, side, shape=(2,), dtype=_F32),
        }
    )


def state_space(n_sensors: int, n_targets: int, side: float, t_max: float) -> spaces.Box:
    """The space of :func:`state`."""
    lo, hi = _sensor_rows(side)
    tlo, thi = np.zeros(3, dtype=_F32), np.array([side, side, 1.0], dtype=_F32)
    low = np.concatenate([np.tile(lo, n_sensors), np.tile(tlo, n_targets), [0.0]])
    high = np.concatenate([np.tile(hi, n_sensors), np.tile(thi, n_targets), [t_max]])
    return spaces.Box(low.astype(_F32), high.astype(_F32), dtype=_F32)


def _sensor_row(g: GameState, i: int) -> np.ndarray:
    x, y, theta = g.sensors[i].state
    side = g.side
    return np.array(
        [
            min(max(x, 0.0), side),  # within rounding of S
            min(max(y, 0.0), side),
            math.remainder(theta, 2 * math.pi),
            float(g.sensors[i].mode is SensorMode.PURSUIT),
        ]
    )


def observation(g: GameState, sensor: int, max_tracks: int, max_detections: int) -> dict:
    """The observation of ``sensor`` now (module docstring); ``g.time`` is now."""
    now = g.time
    me = _sensor_row(g, sensor)
    n = len(g.sensors)
    others = np.array([_sensor_row(g, i) for i in range(n) if i != sensor]).reshape(n - 1, 4)
    rows = []
    for tid, rec in sorted(g.live_tracks.items()):
        tr = rec.track
        est = tr.estimate
        if est is not None:
            pos, vel = est.position_at(now), est.velocity
        else:
            pos, vel = np.asarray(tr.detections[-1].position, dtype=float), np.zeros(2)
        who = 0.0 if rec.pursuer is None else (1.0 if rec.pursuer == sensor else 2.0)
        dist = float(np.hypot(*(pos - me[:2])))
        row = [pos[0], pos[1], vel[0], vel[1], tr.n_times, _LEVEL.get(rec.mode, 0.0), who]
        rows.append((dist, tid, row))
    rows.sort(key=lambda r: (r[0], r[1]))
    tracks = np.zeros((max_tracks, len(TRACK_FIELDS)), dtype=_F32)
    tmask = np.zeros(max_tracks, dtype=np.int8)
    for k, (_, _, row) in enumerate(rows[:max_tracks]):
        tracks[k] = row
        tmask[k] = 1
    dets = np.zeros((max_detections, len(DETECTION_FIELDS)), dtype=_F32)
    dmask = np.zeros(max_detections, dtype=np.int8)
    recent = g.book.detections[-max_detections:]
    for k, d in enumerate(reversed(recent)):
        dets[k] = [max(0.0, now - d.time), d.position[0], d.position[1], float(d.sensor == sensor)]
        dmask[k] = 1
    return {
        "pose": me[:3].astype(_F32),
        "mode": int(me[3]),
        "time": np.array([now], dtype=_F32),
        "others": others.astype(_F32),
        "tracks": tracks,
        "tracks_mask": tmask,
        "detections": dets,
        "detections_mask": dmask,
    }


def state(g: GameState) -> np.ndarray:
    """The global state now (module docstring): the truth, for centralised critics."""
    n, m = len(g.sensors), len(g.targets)
    out = [_sensor_row(g, i) for i in range(n)]
    for j in range(m):
        if g.in_game(j, g.time):
            p = np.clip(g.target_position(j), 0.0, g.side)
            out.append(np.array([p[0], p[1], 1.0]))
        else:
            out.append(np.zeros(3))
    out.append(np.array([g.time]))
    return np.concatenate(out).astype(_F32)
