"""The mutable state of one sensor and one target in a running game.

:class:`SensorState` and :class:`TargetState` are the per-agent records that
:class:`mpsensor.sim.state.GameState` holds, :class:`TrackRecord` what the
network holds of one track; the other names are their helpers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mpsensor.association import Track
from mpsensor.control import Reference, trajectory_from_waypoints
from mpsensor.scenario.motion import Motion
from mpsensor.sim.outcomes import TargetStage
from mpsensor.sim.records import SensorMode, TargetMode
from mpsensor.tracks import TrackEstimate

__all__ = [
    "CloseWindow",
    "SensorState",
    "TargetState",
    "TrackRecord",
    "integrate_reference",
    "path_duration",
]


@dataclass(eq=False)
class SensorState:
    """The mutable state of one sensor in a game.

    Attributes
    ----------
    state : ndarray, shape (3,)
        Pose ``[x, y, theta]`` at time ``t_state`` (m, rad).
    t_state : float
        s.
    ref : Reference or None
        The reference followed, in local time from ``ref_start``.
    ref_start : float
        s.
    mode : SensorMode
    pursuing : int or None
        The track id of a pursuit.
    last_plan : float
        Time of the last interception plan, s.
    distance : float
        Travelled so far, m.
    u : ndarray, shape (2,)
        With the MPC controller: the control ``[v, omega]`` held since
        ``t_state`` (m/s, rad/s).
    """

    state: np.ndarray
    t_state: float = 0.0
    ref: Reference | None = None
    ref_start: float = 0.0
    mode: SensorMode = SensorMode.DETECTION
    pursuing: int | None = None
    last_plan: float = -math.inf
    distance: float = 0.0
    u: np.ndarray = field(default_factory=lambda: np.zeros(2))


@dataclass(frozen=True)
class CloseWindow:
    """The last interval in which a pursuer was within the capture radius of its target.

    Attributes
    ----------
    pursuer : int
    since : float
        Since when the pursuer has been close without interruption, s.
    entry, exit : float
        The interval of the last step in which it was close, s.
    """

    pursuer: int
    since: float
    entry: float
    exit: float


@dataclass(eq=False)
class TargetState:
    """The true state of one target in a game (the simulator's, hidden from the network).

    Attributes
    ----------
    t0, t_exit : float
        When it enters and leaves S, s.
    mode : TargetMode
        Its observation state as recorded (the most advanced of the live
        tracks whose majority target it is, ``UNOBSERVED`` if none), then
        ``CAPTURED`` or ``ESCAPED``.
    appeared : bool
        Whether its ``t0`` has passed (entries are then crossings of a circle).
    close : dict
        Pursuer -> :class:`CloseWindow`: the pursuers within the capture
        radius of it in the last step.
    all_times : list of float
        Every time it was detected (its own detections, not false alarms).
    restarts : int
        Bounces (motion ``"reflect"``): each starts a new straight line.
    fully_observed_at, pursuit_at : float or None
        First time a track of it (its majority target) was fully observed /
        got a pursuer, s.
    left_at : float or None
        When it left the game (capture or exit), s.
    stage_at_exit : TargetStage or None
        Its stage when it left the game.
    captured_by : int or None
        The sensor that captured it.
    motion : Motion or None
        The motion it follows in this game
        (:meth:`Motion.in_game <mpsensor.scenario.motion.Motion.in_game>`; the
        engine's truth of its positions, course changes and exit).
    """

    t0: float
    t_exit: float
    mode: TargetMode = TargetMode.UNOBSERVED
    appeared: bool = False
    close: dict[int, CloseWindow] = field(default_factory=dict)
    all_times: list[float] = field(default_factory=list)
    restarts: int = 0
    fully_observed_at: float | None = None
    pursuit_at: float | None = None
    left_at: float | None = None
    stage_at_exit: TargetStage | None = None
    captured_by: int | None = None
    motion: Motion | None = None

    @classmethod
    def start(cls, scenario: Any, index: int) -> TargetState:
        """The state of target ``index`` of ``scenario`` at the start of a game
        (its motion from :meth:`Motion.in_game <mpsensor.scenario.motion.Motion.in_game>`)."""
        motion = scenario.targets[index].trajectory.in_game(scenario, index)
        return cls(scenario.targets[index].t0, motion.exit_time(scenario.side), motion=motion)


@dataclass(eq=False)
class TrackRecord:
    """What the network holds of one live track in a game.

    Attributes
    ----------
    id : int
        The tracker's track id.
    track : Track
        The tracker's latest snapshot (detections, distinct times, estimate).
    mode : TargetMode
        ``SEEN``, ``PARTIALLY_OBSERVED`` or ``FULLY_OBSERVED`` (with the game's
        ``k_partial``: :func:`~mpsensor.sim.records.observation_mode` of its
        distinct detection times; ``FULLY_OBSERVED`` once confirmed).
    n_decided : int
        Its distinct detection times at its last decision (a new time
        triggers the next).
    pursuer : int or None
        The sensor pursuing it.
    missed_since : float or None
        Since when its pursuer has expected it inside its disk without seeing
        it there, s (``pursuit_timeout``).
    """

    id: int
    track: Track
    mode: TargetMode
    n_decided: int = 0
    pursuer: int | None = None
    missed_since: float | None = None

    @property
    def estimate(self) -> TrackEstimate | None:
        """The track's latest estimate (None with fewer than 2 detection times)."""
        return self.track.estimate


def integrate_reference(
    state: np.ndarray, ref: Reference | None, a: float, b: float
) -> tuple[np.ndarray, float]:
    """Follow a reference's controls exactly from local time ``a`` to ``b``:
    the new state and the distance travelled (m); :meth:`Reference.integrate`
    (``state`` unchanged without a reference).  The last few results are
    remembered by their exact inputs (the same numbers, a new array each call)."""
    if ref is None:
        return state, 0.0
    if type(state) is not np.ndarray or state.dtype != np.float64:
        return ref.integrate(state, a, b)
    key = (id(ref), a, b, state.tobytes())
    hit = _INTEGRATED.get(key)
    if hit is not None and hit[0] is ref:
        return hit[1].copy(), hit[2]
    out, dist = ref.integrate(state, a, b)
    if out is not state:
        if len(_INTEGRATED) >= 64:
            _INTEGRATED.clear()
        _INTEGRATED[key] = (ref, out.copy(), dist)
    return out, dist


#: (id of the reference, a, b, the state's bytes) -> (the reference, the state at b, the
#: distance): the game asks the same integration twice a step (the chord of the
#: motion events at the step's end, then :meth:`GameState.advance`); keyed on the exact
#: inputs (the reference itself is kept and checked, so a reused id cannot hit)
_INTEGRATED: dict[tuple[int, float, float, bytes], tuple[Reference, np.ndarray, float]] = {}


def path_duration(
    pose: np.ndarray, waypoints: np.ndarray, v_max: float, omega_max: float, side: float
) -> float:
    """How long a unicycle at ``pose`` takes along ``waypoints``, s.

    The duration of the filleted reference
    (:func:`mpsensor.control.trajectory_from_waypoints`: initial turn in
    place, fillets and straight pieces at ``v_max``) from the pose through
    the waypoints (the first one dropped when it is the pose, within
    ``1e-9 side``): the reference a sensor follows unless a fillet clips an
    obstacle (then it turns in place at the corners, a little longer).  Not
    checked for collisions, so that candidates are cheap to rank.
    """
    wps = np.asarray(waypoints, dtype=float).reshape(-1, 2)
    if len(wps) and np.hypot(*(wps[0] - pose[:2])) <= 1e-9 * side:
        wps = wps[1:]
    wps = np.vstack([pose[:2], wps])
    if len(wps) < 2:
        return 0.0
    # one sample per piece is enough: each piece's duration is exact
    coarse = float(np.sum(np.linalg.norm(np.diff(wps, axis=0), axis=1))) / v_max
    coarse += math.pi / omega_max
    ref = trajectory_from_waypoints(wps, v_max, omega_max, dt=coarse, start_heading=float(pose[2]))
    return float(ref.t_end)
