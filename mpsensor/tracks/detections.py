"""Detections: timed positions of targets, and their grouping by ground truth (layer 2)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from mpsensor._validation import as_float_array, check_id, check_instance, check_positive, fail
from mpsensor.errors import InvalidArgumentError

__all__ = ["Detection", "DetectionArrays", "DiskEntry", "associate", "detection_arrays"]


def _check_position(value: Any, name: str = "position") -> tuple[float, float]:
    """A finite point ``(x, y)``: exactly two numbers (not an array of points)."""
    try:
        pos = as_float_array(name, value, finite=False)
    except InvalidArgumentError:
        fail(name, "must be a sequence of 2 numbers (x, y)", value)
    if pos.shape != (2,):
        fail(name, "must be a sequence of 2 numbers (x, y)", value)
    if not np.all(np.isfinite(pos)):
        fail(name, "must be finite", value)
    return float(pos[0]), float(pos[1])


@dataclass(frozen=True)
class DiskEntry:
    r"""How a sensor's disk moved when a target entered it (:attr:`Detection.entry`).

    A detection made *at the entry* of a target into the disk tells more than
    a position: the target's velocity relative to the disk points into it,
    :math:`(v - u) \cdot (c - z) \ge 0` (``z`` the detection, ``c`` the centre,
    ``u`` its velocity).  :mod:`mpsensor.association` gates on it.

    Attributes
    ----------
    centre : tuple of float, length 2
        Centre of the disk at the detection time, metres.
    velocity : tuple of float, length 2
        Velocity of the disk (of the sensor) then, m/s; ``(0, 0)`` for a static
        sensor.
    radius : float or None, optional
        Radius of the disk, m (> 0): a target entering it is on its rim, so
        :math:`\lvert z - c\rvert = r` within the noise (the association's
        rim gate).  None: unknown, no such gate.
    """

    centre: tuple[float, float]
    velocity: tuple[float, float] = (0.0, 0.0)
    radius: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _check_position(self.centre, "centre"))
        object.__setattr__(self, "velocity", _check_position(self.velocity, "velocity"))
        if self.radius is not None:
            object.__setattr__(self, "radius", check_positive("radius", self.radius))


@dataclass(frozen=True)
class Detection:
    """One timed position measurement of a target by a sensor.

    Attributes
    ----------
    time : float
        Time of the detection, seconds, finite and ``>= 0``.
    position : tuple of float, length 2
        Measured target position ``(x, y)``, metres (stored as a tuple of
        floats, so that detections are hashable and compare by value).
    sensor : int or str
        Id of the sensor that made the detection.
    target : int, str or None
        Ground-truth id of the target (simulations); ``None`` for a detection
        that belongs to no target (a false alarm).  Only :func:`associate`
        (ground truth) and the metrics of :mod:`mpsensor.association` read
        it; the associator never does.
    entry : DiskEntry or None
        Set when the detection was reported as the target entering the
        sensor's disk (the entry detection model); ``None`` otherwise (a scan,
        a target that appeared inside the disk).
    """

    time: float
    position: tuple[float, float]
    sensor: int | str
    target: int | str | None = None
    entry: DiskEntry | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "time", check_positive("time", self.time, allow_zero=True))
        object.__setattr__(self, "position", _check_position(self.position))
        object.__setattr__(self, "sensor", check_id("sensor", self.sensor))
        object.__setattr__(self, "target", check_id("target", self.target, optional=True))
        if self.entry is not None:
            check_instance("entry", self.entry, DiskEntry, "DiskEntry or None")


def _check_detections(detections: Iterable[Any]) -> list[Detection]:
    out = list(detections)
    for i, d in enumerate(out):
        if not isinstance(d, Detection):
            fail(f"detections[{i}]", "must be a Detection", d)
    return out


def associate(
    detections: Iterable[Detection], *, include_unassigned: bool = False
) -> dict[int | str | None, list[Detection]]:
    """Group detections by their ground-truth target.

    The paper assumes a data-association algorithm; mpsensor's simulations
    use the ground truth instead (:attr:`Detection.target`).

    Parameters
    ----------
    detections : iterable of Detection
    include_unassigned : bool, optional
        Also return the detections with ``target=None`` under the key
        ``None`` (default: they are dropped).

    Returns
    -------
    dict
        Target id -> its detections sorted by time (ties keep the input
        order); keys in order of first appearance.
    """
    check_instance("include_unassigned", include_unassigned, bool)
    groups: dict[int | str | None, list[Detection]] = {}
    for d in _check_detections(detections):
        if d.target is None and not include_unassigned:
            continue
        groups.setdefault(d.target, []).append(d)
    return {key: sorted(group, key=lambda d: d.time) for key, group in groups.items()}


class DetectionArrays(NamedTuple):
    """Times and positions of detections (:func:`detection_arrays`).

    Attributes
    ----------
    times : ndarray, shape (n,)
        Seconds.
    positions : ndarray, shape (n, 2)
        Metres.
    """

    times: np.ndarray
    positions: np.ndarray


def detection_arrays(detections: Sequence[Detection]) -> DetectionArrays:
    """Times and positions of detections, as arrays for :func:`fit_track`.

    Parameters
    ----------
    detections : sequence of Detection, length n

    Returns
    -------
    DetectionArrays
        ``(times, positions)``: shapes ``(n,)`` (s) and ``(n, 2)`` (m).
    """
    dets = _check_detections(detections)
    times = np.array([d.time for d in dets], dtype=float)
    positions = np.array([d.position for d in dets], dtype=float).reshape(-1, 2)
    return DetectionArrays(times, positions)
