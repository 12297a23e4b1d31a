"""Sensor layouts of App. B/C: the boundary ring (erratum B2), the concentric packing (C.2)."""

from __future__ import annotations

from enum import StrEnum

import numpy as np

from mpsensor._validation import check_choice, check_int, fail
from mpsensor.bounds.rounding import ceil_count, check_side_radius, floor_count

__all__ = [
    "MAX_LAYOUT_SENSORS",
    "BoundaryLayout",
    "boundary_configuration",
    "concentric_configuration",
    "total_coverage_count",
]

#: Largest number of sensors :func:`boundary_configuration` lays out.
MAX_LAYOUT_SENSORS = 1_000_000


class BoundaryLayout(StrEnum):
    """The boundary layouts of :func:`boundary_configuration` (``layout=``)."""

    PAPER = "paper"
    """App. C's claim: centres equally spaced by arc length along the perimeter."""
    SIDES = "sides"
    """The provable ring of :func:`total_coverage_count` (erratum B2)."""


def total_coverage_count(side: float, radius: float) -> int:
    r"""Number of boundary sensors that provably gives :math:`P_S^2 = 1` (erratum B2).

    The ``layout="sides"`` of :func:`boundary_configuration`:
    :math:`\lceil L / 2r\rceil` disks centred on each side, the first and
    last through the corners, so that every side is covered by its own disks
    and every corner lies in two disks.  A track enters S at a point of one
    side and leaves through another side, each point in a disk of its own
    side, so it meets two distinct disks: :math:`4\lceil L/2r\rceil` sensors.
    When :math:`L/2r` is an integer this is the paper's
    :math:`\lfloor 2L/r\rfloor`; otherwise the paper's count (even
    :math:`\lfloor 2L/r\rfloor + 1`) placed along the perimeter leaves tracks
    near the corners or in gaps detected fewer than twice.
    """
    side, radius = check_side_radius(side, radius)
    return 4 * max(1, ceil_count(side / (2.0 * radius)))


def perimeter_point(side: float, s: np.ndarray) -> np.ndarray:
    """Points at arc length ``s`` (counter-clockwise from the origin along the
    bottom side) on the perimeter of ``[0, side]^2``."""
    s = np.mod(s, 4.0 * side)
    q = np.minimum((s // side).astype(int), 3)
    t = s - q * side
    x = np.choose(q, [t, np.full_like(t, side), side - t, np.zeros_like(t)])
    y = np.choose(q, [np.zeros_like(t), t, np.full_like(t, side), side - t])
    return np.column_stack([x, y])


def boundary_configuration(
    side: float,
    radius: float,
    n_sensors: int | None = None,
    *,
    layout: BoundaryLayout | str = BoundaryLayout.PAPER,
) -> np.ndarray:
    """Boundary sensor layouts of App. B/C (Fig. B.1).

    Parameters
    ----------
    side, radius : float
        Metres.
    n_sensors : int or None
        ``layout="paper"``: number of sensors, default
        :math:`\\lfloor 2L/r\\rfloor` (App. C's total-coverage claim).
        ``layout="sides"``: must be ``None`` or :func:`total_coverage_count`.
    layout : BoundaryLayout or {"paper", "sides"}
        ``"paper"``: centres equally spaced by arc length :math:`4L/N` along
        the perimeter, the first at :math:`2L/N` from the origin (a tangent
        chain when :math:`4L/N = 2r`).  ``"sides"``: the provable layout of
        :func:`total_coverage_count`.

    Returns
    -------
    ndarray, shape (N, 2)
        Sensor positions on the perimeter, metres.
    """
    side, radius = check_side_radius(side, radius)
    layout = check_choice("layout", layout, BoundaryLayout)
    if layout is BoundaryLayout.PAPER:
        n = floor_count(2.0 * side / radius) if n_sensors is None else n_sensors
        if n_sensors is None and n < 1:
            fail("radius", f"must be <= 2 side ({2 * side!r}) for a boundary layout", radius)
        n = check_int("n_sensors", n, minimum=1, maximum=MAX_LAYOUT_SENSORS)
        spacing = 4.0 * side / n
        return perimeter_point(side, spacing * (np.arange(n) + 0.5))
    per_side = max(1, ceil_count(side / (2.0 * radius)))
    if n_sensors is not None and n_sensors != 4 * per_side:
        rule = f"layout 'sides' has total_coverage_count = {4 * per_side} sensors"
        fail("n_sensors", rule, n_sensors)
    if per_side == 1:
        along = np.array([side / 2.0])
    else:
        along = radius + np.arange(per_side) * ((side - 2.0 * radius) / (per_side - 1))
        along[-1] = side - radius  # exact distance r to the far corner
    zeros = np.zeros(per_side)
    full = np.full(per_side, side)
    return np.concatenate(
        [
            np.column_stack([along, zeros]),  # bottom
            np.column_stack([full, along]),  # right
            np.column_stack([side - along, full]),  # top
            np.column_stack([zeros, side - along]),  # left
        ]
    )


def square_ring(side: float, inset: float, n: int) -> np.ndarray:
    """``n`` points equally spaced by arc length along the perimeter of the
    square ``[inset, side - inset]^2``, the first at half a spacing from its
    lower-left corner (the rule of ``boundary_configuration(layout="paper")``)."""
    inner = side - 2.0 * inset
    if inner <= 0.0:
        return np.full((n, 2), side / 2.0)
    spacing = 4.0 * inner / n
    return perimeter_point(inner, spacing * (np.arange(n) + 0.5)) + inset


def concentric_configuration(side: float, radius: float, n_sensors: int) -> np.ndarray:
    r"""The concentric packing of App. C, eq. (C.2) and Fig. B.1.

    Ring 1 is the provable boundary ring of :func:`total_coverage_count`
    (``boundary_configuration(layout="sides")``, :math:`P_S^2 = 1`; erratum
    B2).  Ring :math:`\ell \ge 2` lies on the square inset by
    :math:`2r(\ell - 1)` and holds (C.2)'s
    :math:`\lfloor 2L/r\rfloor - 8(\ell - 1)` sensors (each ring has 8
    fewer, the triangular-number term :math:`8T_{\ell-1}` summed), equally
    spaced along it (a tangent chain when :math:`L/2r` is an integer); rings
    are filled in order and the sensors left after the last full ring are
    spread the same way on the next one.  Where no ring fits (the inset
    square vanishes) the rest sit at the centre.  With :math:`N = N_\ell`
    sensors (eq. 4.4) and :math:`L/2r` an integer the layout is exactly the
    packing of :math:`\ell` rings of (C.2); otherwise ring 1 holds
    ``total_coverage_count`` rather than :math:`\lfloor 2L/r\rfloor`.

    Parameters
    ----------
    side, radius : float
        Metres.
    n_sensors : int
        ``>= total_coverage_count(side, radius)``.

    Returns
    -------
    ndarray, shape (n_sensors, 2)
        Ring 1 first, then ring 2, ..., metres.

    Examples
    --------
    >>> p = concentric_configuration(10.0, 1.25, 24)   # N_2 = 2 * 16 - 8
    >>> p.shape, sorted({float(min(x, y, 10 - x, 10 - y)) for x, y in p})
    ((24, 2), [0.0, 2.5])
    """
    side, radius = check_side_radius(side, radius)
    tcc = total_coverage_count(side, radius)
    n = check_int("n_sensors", n_sensors, minimum=tcc, maximum=MAX_LAYOUT_SENSORS)
    rings = [boundary_configuration(side, radius, layout=BoundaryLayout.SIDES)]
    left = n - tcc
    per_ring = floor_count(2.0 * side / radius)
    ell = 2
    while left > 0:
        inset = 2.0 * radius * (ell - 1)
        count = per_ring - 8 * (ell - 1)
        if count <= 0 or side - 2.0 * inset <= 0.0:
            rings.append(np.full((left, 2), side / 2.0))
            break
        take = min(count, left)
        rings.append(square_ring(side, inset, take))
        left -= take
        ell += 1
    return np.vstack(rings)
