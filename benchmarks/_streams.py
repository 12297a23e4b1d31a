"""Detection streams for ``benchmarks/tracking.py``: sensors, targets, detections, truth.

Why not the game's generator: :mod:`mpsensor.sim.events` draws detections
inside the game loop, where the sensors move by the policy's decisions on
the tracker's tracks, so a stream would depend on the tracker that reads it.
The benchmark needs *paired* streams (the same detections go to every
tracker), so the sensors here follow a fixed pattern and the detections are
drawn once, by the game's detection models (``[game] detection_model``):

``entry``
    A target entering a sensor's disk is detected there with probability
    ``p_detect`` (the detection carries the disk's centre and velocity,
    :class:`mpsensor.tracks.DiskEntry`, as the game's do); false alarms are
    Poisson in time, ``fa_rate`` per sensor-second, uniform in the disk, and
    carry a ``DiskEntry`` too (the game reports them like entries), with the
    disk's radius, as the game's do (the associator's rim gate uses it).
``scan``
    Every ``scan_interval`` s (at 0, dt, 2 dt, ...) each sensor reports every
    target inside its disk with probability ``p_detect``, plus a Poisson
    number of false alarms of mean ``fa_rate * scan_interval``, uniform in
    the disk.

Field (Scenario 2-like): S = [0, 10 m]^2, 9 sensors of radius 1.25 m (the
middle of Scenario 2's 1-1.5 m) whose centres patrol back and forth at
1 m/s (Scenario 2's sensors' v_max) along 2 m segments about a 3 x 3 grid
(L/6, L/2, 5L/6), each at its own angle (sensor i at i pi / 9); the moving
disks sweep over the targets (with static disks a target makes 1.7 entry
detections on average, with these 3.9).  A target that enters S inside a
disk is detected there without a ``DiskEntry`` (the game's "appeared
inside").  The trajectories are known (piecewise linear), which is what the negative
evidence (:class:`mpsensor.sim.trail.SensorTrail`) reads.  Three targets
enter S through its boundary at uniform times in [0, 20] s, heading inward
within 60 degrees of the normal, at speeds uniform in [0.4, 0.5] m/s (the
speeds of Scenario 2's targets); they leave S where their path does;
``t_max`` = 60 s.  Motions: ``cross`` (straight, the paper's) and
``manoeuvre`` (:func:`target_motion`).  Measurement noise: isotropic
Gaussian, ``noise`` m per coordinate.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from mpsensor import geometry
from mpsensor.scenario import GameConfig, Scenario, Sensor, Target, Workspace
from mpsensor.scenario.motion import Motion, Straight
from mpsensor.tracks import Detection, DiskEntry

__all__ = [
    "FIELD",
    "Field",
    "PiecewiseStraight",
    "Stream",
    "StreamSpec",
    "make_stream",
    "target_motion",
]

EPS = 1e-12


@dataclass(frozen=True)
class Field:
    """The fixed part of every stream: the square, the sensors, the targets' law."""

    side: float = 10.0
    radius: float = 1.25
    patrol_half: float = 1.0  # m: half-length of a sensor's patrol segment
    patrol_speed: float = 1.0  # m/s
    n_targets: int = 3
    t_enter_max: float = 20.0  # s
    speed_min: float = 0.4  # m/s
    speed_max: float = 0.5  # m/s
    max_off_normal: float = math.pi / 3  # rad
    t_max: float = 60.0  # s
    k: int = 3
    turn_rate: float = 1.0 / 8.0  # course changes per second (manoeuvre)
    turn_sd: float = 0.8  # rad

    @functools.lru_cache(maxsize=8)  # noqa: B019 (a few frozen fields: hashable, kept)
    def centres(self) -> np.ndarray:
        """The patrol centres (9, 2), m."""
        g = np.array([1.0, 3.0, 5.0]) * self.side / 6.0
        return np.array([(x, y) for y in g for x in g])

    @functools.lru_cache(maxsize=8)  # noqa: B019
    def directions(self) -> np.ndarray:
        """Unit direction of each sensor's patrol (9, 2)."""
        a = np.arange(len(self.centres())) * math.pi / 9.0
        return np.column_stack([np.cos(a), np.sin(a)])

    @property
    def half_period(self) -> float:
        """Time of one patrol leg (end to end), s."""
        return 2.0 * self.patrol_half / self.patrol_speed

    def sensor_position(self, i: int, t: np.ndarray | float) -> np.ndarray:
        """Centre of sensor ``i`` at ``t`` (a triangle wave along its segment), m, (..., 2).

        It starts at the segment's middle moving forward."""
        t = np.asarray(t, dtype=float)
        h = self.half_period
        u = np.mod(t + h / 2.0, 2.0 * h)  # phase: 0 at the back end
        s = np.where(u <= h, u, 2.0 * h - u) * self.patrol_speed - self.patrol_half
        return self.centres()[i] + s[..., None] * self.directions()[i]

    def sensor_position_all(self, t: float) -> np.ndarray:
        """Centres of all the sensors at ``t`` (9, 2), m."""
        return np.array([self.sensor_position(i, t) for i in range(len(self.centres()))])

    def sensor_velocity(self, i: int, t: float) -> np.ndarray:
        """Velocity of sensor ``i`` on the leg it is on at ``t`` (after a turn at t), m/s."""
        h = self.half_period
        u = math.fmod(t + h / 2.0, 2.0 * h)
        sign = 1.0 if u < h else -1.0
        return sign * self.patrol_speed * self.directions()[i]

    def sensor_turns(self, t_a: float, t_b: float) -> np.ndarray:
        """The times in (t_a, t_b) at which the sensors turn (all at once), s."""
        h = self.half_period
        k = np.arange(math.floor((t_a - h / 2) / h) + 1, math.ceil((t_b - h / 2) / h))
        ts = h / 2 + k * h
        return ts[(ts > t_a) & (ts < t_b)]


FIELD = Field()


class PiecewiseStraight(Motion):
    """Straight legs at a constant speed, turning by given angles at given times.

    A local stand-in for the package's manoeuvre model (the interface of
    :class:`mpsensor.scenario.motion.Motion`).

    Parameters
    ----------
    origin, heading, speed, t0
        As :class:`~mpsensor.scenario.motion.Motion`.
    changes : array_like, shape (n,)
        Times of the course changes, s, increasing, > t0.
    turns : array_like, shape (n,)
        Heading change at each, rad.
    """

    def __init__(self, origin, heading, speed, t0, changes=(), turns=()) -> None:
        super().__init__(origin, heading, speed, t0)
        self.changes = np.asarray(changes, dtype=float).reshape(-1)
        turns = np.asarray(turns, dtype=float).reshape(-1)
        heads = self.heading + np.concatenate([[0.0], np.cumsum(turns)])
        self._v = self.speed * np.column_stack([np.cos(heads), np.sin(heads)])
        starts = [self.origin]
        times = np.concatenate([[self.t0], self.changes])
        for k in range(len(self.changes)):
            starts.append(starts[-1] + (times[k + 1] - times[k]) * self._v[k])
        self._t = times
        self._p = np.array(starts)

    def _leg(self, t: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self._t, t, side="right") - 1, 0, len(self._t) - 1)

    def position(self, t, side=None):
        t = np.asarray(t, dtype=float)
        k = self._leg(t)
        return self._p[k] + (t - self._t[k])[..., None] * self._v[k]

    def velocity(self, t, side=None):
        return self._v[int(self._leg(np.asarray(float(t))))].copy()

    def course_changes(self, t_a, t_b, side=None):
        c = self.changes
        return c[(c > max(t_a, self.t0)) & (c <= t_b)]

    def exit_time(self, side):
        for k in range(len(self._t)):
            end = self._t[k + 1] if k + 1 < len(self._t) else math.inf
            dt = float(geometry.ray_exit(self._p[k], self._v[k], side))
            if self._t[k] + dt < end:
                return self._t[k] + dt
        return math.inf


def target_motion(kind: str, origin, heading, speed, t0, rng, fld: Field = FIELD) -> Motion:
    """The motion of one target: THE function to swap for the package's model.

    ``cross``: :class:`~mpsensor.scenario.motion.Straight`.  ``manoeuvre``:
    :class:`PiecewiseStraight` with Poisson course changes (rate
    ``fld.turn_rate``) and turns ~ N(0, ``fld.turn_sd``) rad; if no change
    falls inside S, one is placed at a uniform time on the first leg's
    crossing (at least one change per target inside S).
    """
    if kind == "cross":
        return Straight(origin, heading, speed, t0)
    if kind != "manoeuvre":
        raise ValueError(f"kind: must be 'cross' or 'manoeuvre', got {kind!r}")
    horizon = fld.t_max - t0
    n = int(rng.poisson(fld.turn_rate * horizon))
    changes = np.sort(t0 + rng.uniform(0.0, horizon, n))
    turns = rng.normal(0.0, fld.turn_sd, n)
    m = PiecewiseStraight(origin, heading, speed, t0, changes, turns)
    t_exit = m.exit_time(fld.side)
    if not np.any(changes < t_exit):
        t_first = Straight(origin, heading, speed, t0).exit_time(fld.side)
        tc = float(rng.uniform(t0 + 0.1 * (t_first - t0), t0 + 0.9 * (t_first - t0)))
        keep = changes > tc
        changes = np.concatenate([[tc], changes[keep]])
        turns = np.concatenate([[rng.normal(0.0, fld.turn_sd)], turns[keep]])
        m = PiecewiseStraight(origin, heading, speed, t0, changes, turns)
    return m


@dataclass(frozen=True)
class StreamSpec:
    """One setting of the benchmark."""

    model: str = "entry"  # "entry" or "scan"
    fa_rate: float = 0.0  # false alarms per sensor-second
    noise: float = 0.0  # m, per coordinate
    motion: str = "cross"  # "cross" or "manoeuvre"
    p_detect: float = 1.0
    scan_interval: float = 1.0  # s (the game's default)

    @property
    def name(self) -> str:
        return f"{self.model}/fa{self.fa_rate:g}/sd{self.noise:g}/{self.motion}"


@dataclass(frozen=True, eq=False)
class Stream:
    """One stream: what every tracker is given, and the truth to score it.

    Attributes
    ----------
    spec : StreamSpec
    seed : int
    motions : tuple of Motion
        The targets' motions (the truth).
    t_in, t_out : ndarray, shape (M,)
        When each target enters and leaves S, s (``t_out`` capped at t_max).
    detections : tuple of Detection
        Sorted by time, with their true ``target`` (None: a false alarm).
    scenario : Scenario
        The field as a scenario (sensors at their patrol centres at t = 0,
        the targets' first legs, the game settings), for
        :func:`mpsensor.sim.network.association_settings` and ``SensorTrail``.
    """

    spec: StreamSpec
    seed: int
    motions: tuple[Motion, ...]
    t_in: np.ndarray
    t_out: np.ndarray
    detections: tuple[Detection, ...]
    scenario: Scenario
    fld: Field = field(default=FIELD)

    def batches(self) -> list[tuple[float, list[Detection]]]:
        """The detections grouped by time (a scan, or one entry), in time order."""
        out: list[tuple[float, list[Detection]]] = []
        for d in self.detections:
            if out and abs(d.time - out[-1][0]) <= 1e-9:
                out[-1][1].append(d)
            else:
                out.append((d.time, [d]))
        return out

    def truth_at(self, t: float) -> np.ndarray:
        """Positions of the targets at ``t`` (M, 2), m; NaN for a target not in S."""
        out = np.full((len(self.motions), 2), np.nan)
        for j, m in enumerate(self.motions):
            if self.t_in[j] <= t < self.t_out[j]:
                out[j] = m.position(t, self.fld.side)
        return out


def _entry_point(rng, fld: Field) -> tuple[np.ndarray, float]:
    """A uniform point of the boundary and an inward heading (within max_off_normal)."""
    s = rng.uniform(0.0, 4.0 * fld.side)
    side_no, u = int(s // fld.side), s % fld.side
    pts = [(0.0, u), (u, 0.0), (fld.side, u), (u, fld.side)]  # left, bottom, right, top
    normals = [0.0, math.pi / 2, math.pi, -math.pi / 2]
    heading = normals[side_no] + rng.uniform(-fld.max_off_normal, fld.max_off_normal)
    return np.array(pts[side_no]), heading


def _disk_point(rng, centre: np.ndarray, r: float, side: float) -> tuple[float, float]:
    rho, phi = r * math.sqrt(rng.random()), rng.uniform(0.0, 2.0 * math.pi)
    z = np.clip(centre + rho * np.array([math.cos(phi), math.sin(phi)]), 0.0, side)
    return float(z[0]), float(z[1])


def _entries(fld: Field, m: Motion, t_a: float, t_b: float, i: int) -> list[float]:
    """Times in (t_a, t_b] at which the target of ``m`` enters sensor ``i``'s disk."""
    cuts = np.concatenate([[t_a], m.course_changes(t_a, t_b, fld.side), [t_b]])
    cuts = np.unique(np.concatenate([cuts, fld.sensor_turns(t_a, t_b)]))
    r = fld.radius
    out = []
    for s0, s1 in zip(cuts[:-1], cuts[1:], strict=True):
        if s1 - s0 <= EPS:
            continue
        d0 = m.position(s0, fld.side) - fld.sensor_position(i, s0)
        v = m.velocity(s0, fld.side) - fld.sensor_velocity(i, s0)
        e = v * (s1 - s0)
        a, b, c = e @ e, d0 @ e, d0 @ d0 - r * r
        disc = b * b - a * c
        if c > 0 and a > 0 and disc > 0:
            s_in = (-b - math.sqrt(disc)) / a
            if 0.0 < s_in <= 1.0:
                out.append(s0 + s_in * (s1 - s0))
    return out


def _scenario(fld: Field, spec: StreamSpec, starts, headings, speeds, t0s) -> Scenario:
    sensors = tuple(
        Sensor(position=(float(c[0]), float(c[1])), radius=fld.radius, v_max=1.0, omega_max=2.0)
        for c in fld.sensor_position_all(0.0)
    )
    targets = tuple(
        # the motion label is the network's prior (legs on for manoeuvring
        # streams, as in the game); the truth is the stream's own motions
        Target((float(p[0]), float(p[1])), float(h), float(v), t0=float(t), motion=spec.motion)
        for p, h, v, t in zip(starts, headings, speeds, t0s, strict=True)
    )
    cfg = GameConfig(
        t_max=fld.t_max,
        detection_model=spec.model,
        scan_interval=spec.scan_interval,
        false_alarm_rate=spec.fa_rate,
        measurement_noise=spec.noise,
        p_detect=spec.p_detect,
        target_speed_min=fld.speed_min,
        target_speed_max=fld.speed_max,
    )
    return Scenario(Workspace(fld.side), sensors, targets, k=fld.k, game=cfg)


def make_stream(spec: StreamSpec, seed: int, fld: Field = FIELD) -> Stream:
    """Draw one stream (deterministic per ``(spec, seed)``).

    The targets (and their manoeuvres) depend on ``seed`` and the motion only,
    so the streams of one seed share their targets across the detection
    models, false-alarm rates and noise levels.
    """
    rng_t = np.random.default_rng([seed, 0 if spec.motion == "cross" else 1])
    rng_d = np.random.default_rng(
        [
            seed,
            2,
            ["entry", "scan"].index(spec.model),
            int(round(spec.fa_rate * 1000)),
            int(round(spec.noise * 1000)),
        ]
    )
    n_s = len(fld.centres())
    starts, headings, speeds, t0s, motions = [], [], [], [], []
    for _ in range(fld.n_targets):
        p, h = _entry_point(rng_t, fld)
        v = float(rng_t.uniform(fld.speed_min, fld.speed_max))
        t0 = float(rng_t.uniform(0.0, fld.t_enter_max))
        starts.append(p), headings.append(h), speeds.append(v), t0s.append(t0)
        motions.append(target_motion(spec.motion, p, h, v, t0, rng_t, fld))
    t_in = np.array(t0s)
    t_out = np.array([min(m.exit_time(fld.side), fld.t_max) for m in motions])
    dets: list[Detection] = []

    def measure(q: np.ndarray) -> tuple[float, float]:
        z = q + (rng_d.normal(0.0, spec.noise, 2) if spec.noise > 0 else 0.0)
        return float(z[0]), float(z[1])

    if spec.model == "entry":
        for j, m in enumerate(motions):
            for i in range(n_s):
                c = fld.sensor_position(i, t_in[j])
                if math.hypot(*(m.position(t_in[j], fld.side) - c)) <= fld.radius:
                    if spec.p_detect >= 1 or rng_d.random() < spec.p_detect:
                        z = measure(m.position(t_in[j], fld.side))
                        dets.append(Detection(float(t_in[j]), z, i, j))
                for te in _entries(fld, m, t_in[j], t_out[j], i):
                    if spec.p_detect < 1 and not rng_d.random() < spec.p_detect:
                        continue
                    c, u = fld.sensor_position(i, te), fld.sensor_velocity(i, te)
                    disk = DiskEntry(
                        (float(c[0]), float(c[1])), (float(u[0]), float(u[1])), fld.radius
                    )
                    dets.append(Detection(te, measure(m.position(te, fld.side)), i, j, disk))
        for i in range(n_s):
            for _ in range(int(rng_d.poisson(spec.fa_rate * fld.t_max))):
                te = float(rng_d.uniform(0.0, fld.t_max))
                c, u = fld.sensor_position(i, te), fld.sensor_velocity(i, te)
                disk = DiskEntry((float(c[0]), float(c[1])), (float(u[0]), float(u[1])), fld.radius)
                dets.append(
                    Detection(te, _disk_point(rng_d, c, fld.radius, fld.side), i, None, disk)
                )
    else:
        dt = spec.scan_interval
        for k in range(int(math.floor(fld.t_max / dt + 1e-9)) + 1):
            ts = k * dt
            for i in range(n_s):
                c = fld.sensor_position(i, ts)
                for j, m in enumerate(motions):
                    if not t_in[j] <= ts < t_out[j]:
                        continue
                    q = m.position(ts, fld.side)
                    if math.hypot(*(q - c)) > fld.radius:
                        continue
                    if spec.p_detect < 1 and not rng_d.random() < spec.p_detect:
                        continue
                    dets.append(Detection(ts, measure(q), i, j))
                for _ in range(int(rng_d.poisson(spec.fa_rate * dt))):
                    dets.append(Detection(ts, _disk_point(rng_d, c, fld.radius, fld.side), i, None))
    dets.sort(key=lambda d: (d.time, d.sensor, -1 if d.target is None else d.target))
    sc = _scenario(fld, spec, starts, headings, speeds, t0s)
    return Stream(spec, seed, tuple(motions), t_in, t_out, tuple(dets), sc, fld)
