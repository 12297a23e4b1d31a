"""Synthetic detection streams for the association tests (no game engine).

Static sensor disks and straight targets, written out from the problem
statement (sec. 2) independently of :mod:`mpsensor.sim`:

- **entry model**: a target is detected when it enters a disk (the smaller
  root of ``|q0 + (t - t0) v - c| = r``), or at ``t0`` if it starts inside
  (then with no :class:`~mpsensor.tracks.DiskEntry`), each with probability
  ``p_detect``;
- **scan model**: every sensor looks at ``scan_interval, 2 scan_interval, ...``
  and detects each target inside its disk with probability ``p_detect``;
- **false alarms**: Poisson, ``false_alarm_rate`` per sensor-second (entry
  model; reported as entries, like any detection) or ``false_alarms_per_scan``
  per sensor and scan, uniform in the disk (clipped to S);
- **noise**: isotropic Gaussian, ``noise`` m per coordinate.

Every detection carries its true ``target`` (``None`` for a false alarm), for
the metrics only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from conftest import ROOT

from mpsensor.geometry import INWARD_HEADINGS, SQUARE_SIDES, ray_exit
from mpsensor.io import load_scenario
from mpsensor.tracks import Detection, DiskEntry


@dataclass(frozen=True)
class Line:
    """A straight target: at ``entry`` (on the boundary) at ``t0``, velocity ``v``."""

    entry: tuple[float, float]
    v: tuple[float, float]
    t0: float
    t_exit: float

    def at(self, t: float) -> np.ndarray:
        return np.asarray(self.entry) + (t - self.t0) * np.asarray(self.v)


@dataclass(frozen=True)
class Layout:
    side: float
    centres: np.ndarray  # (N, 2)
    radii: np.ndarray  # (N,)


def line(entry, heading, speed, t0, side) -> Line:
    v = (speed * math.cos(heading), speed * math.sin(heading))
    return Line(tuple(entry), v, t0, t0 + float(ray_exit(entry, v, side)))


def scenario2() -> tuple[Layout, list[Line]]:
    """The sensors (static, at their initial positions) and targets of Scenario 2."""
    sc = load_scenario(ROOT / "problems" / "scenario2.toml")
    lay = Layout(sc.side, sc.positions, sc.radii)
    lines = []
    for t in sc.targets:  # Scenario 2's targets start inside S: back to their entry point
        back = float(ray_exit(t.origin, -t.velocity, sc.side))
        entry = t.origin - back * t.velocity
        lines.append(line(entry, t.heading, t.speed, t.t0 - back, sc.side))
    return lay, lines


def grid(side=10.0, n=4, radius=1.0) -> Layout:
    """``n x n`` static disks of one radius at the centres of a grid of S."""
    c = (np.arange(n) + 0.5) * side / n
    xx, yy = np.meshgrid(c, c)
    return Layout(side, np.column_stack([xx.ravel(), yy.ravel()]), np.full(n * n, radius))


def random_lines(rng, n, side, speed_min, speed_max, t_span, spread=1.0) -> list[Line]:
    """``n`` targets entering at a uniform point of a uniform side (away from the
    corners), heading the inward normal +- ``spread``, at a uniform time in
    ``[0, t_span]`` and speed in ``[speed_min, speed_max]``."""
    out = []
    for _ in range(n):
        k = int(rng.integers(4))
        a = float(rng.uniform(0.05, 0.95)) * side
        entry = {0: (a, 0.0), 1: (side, a), 2: (side - a, side), 3: (0.0, side - a)}[k]
        heading = INWARD_HEADINGS[SQUARE_SIDES.index(("bottom", "right", "top", "left")[k])]
        heading += float(rng.uniform(-spread, spread))
        speed = float(rng.uniform(speed_min, speed_max))
        out.append(line(entry, heading, speed, float(rng.uniform(0, t_span)), side))
    return out


def _noisy(rng, z, noise, side):
    if noise > 0:
        z = z + rng.normal(0.0, noise, 2)
    return (float(z[0]), float(z[1]))


def _false_alarm(rng, c, r, side):
    rho = r * math.sqrt(float(rng.random()))
    phi = 2 * math.pi * float(rng.random())
    z = np.clip(c + rho * np.array([math.cos(phi), math.sin(phi)]), 0.0, side)
    return (float(z[0]), float(z[1]))


def entry_stream(
    lay, targets, *, rng, t_max, p_detect=1.0, false_alarm_rate=0.0, noise=0.0
) -> list[Detection]:
    """Detections of the entry model, sorted by time (then sensor)."""
    out = []
    for j, tg in enumerate(targets):
        q0, v = np.asarray(tg.entry), np.asarray(tg.v)
        for i, (c, r) in enumerate(zip(lay.centres, lay.radii, strict=True)):
            d0 = q0 - c
            if d0 @ d0 <= r * r:
                t_e, entry = tg.t0, None
            else:
                a, b, cc = v @ v, d0 @ v, d0 @ d0 - r * r
                disc = b * b - a * cc
                if disc < 0 or b >= 0:
                    continue
                t_e = tg.t0 + (-b - math.sqrt(disc)) / a
                entry = DiskEntry((float(c[0]), float(c[1])))
            if t_e > min(tg.t_exit, t_max) or rng.random() >= p_detect:
                continue
            z = _noisy(rng, tg.at(t_e), noise, lay.side)
            out.append(Detection(float(t_e), z, i, target=j, entry=entry))
    if false_alarm_rate > 0:
        for i, (c, r) in enumerate(zip(lay.centres, lay.radii, strict=True)):
            for _ in range(int(rng.poisson(false_alarm_rate * t_max))):
                t = float(rng.uniform(0.0, t_max))
                z = _false_alarm(rng, c, r, lay.side)
                entry = DiskEntry((float(c[0]), float(c[1])))
                out.append(Detection(t, z, i, target=None, entry=entry))
    return sorted(out, key=lambda d: (d.time, str(d.sensor)))


def scan_stream(
    lay,
    targets,
    *,
    rng,
    t_max,
    scan_interval=1.0,
    p_detect=1.0,
    false_alarms_per_scan=0.0,
    noise=0.0,
) -> list[Detection]:
    """Detections of the scan model, sorted by time (then sensor)."""
    out = []
    n_scans = int(math.floor(t_max / scan_interval + 1e-9))
    for s in range(1, n_scans + 1):
        t = s * scan_interval
        for i, (c, r) in enumerate(zip(lay.centres, lay.radii, strict=True)):
            for j, tg in enumerate(targets):
                if not tg.t0 <= t < tg.t_exit:
                    continue
                q = tg.at(t)
                if np.hypot(*(q - c)) <= r and rng.random() < p_detect:
                    out.append(Detection(t, _noisy(rng, q, noise, lay.side), i, target=j))
            for _ in range(int(rng.poisson(false_alarms_per_scan))):
                out.append(Detection(t, _false_alarm(rng, c, r, lay.side), i, target=None))
    return out
