r"""The discretised perimeter of (3.10): the entry points and their weight.

The corner rule of docs/DESIGN.md sec. 2 (erratum A5): each corner is used
exactly once, the left side at :math:`y = l\,\delta b`, the bottom at
:math:`x = l\,\delta b` (frame :math:`F_S`), the right side at
:math:`y = L - l\,\delta b` and the top at :math:`x = L - l\,\delta b`
(frame :math:`F'_S`), with :math:`l = 1..L/\delta b` on the left and right
and :math:`l = 0..L/\delta b - 1` on the bottom and top, weight
:math:`\delta b / (4 \pi L)`.  Total coverage then gives exactly 1 and the
value is exactly invariant under the 180-degree rotation of the square.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpsensor import budget
from mpsensor._validation import check_positive, fail
from mpsensor.geometry import INWARD_NORMALS, SQUARE_SIDES

__all__ = ["MAX_STEPS_PER_SIDE", "BoundaryIntercepts", "boundary_intercepts"]

# The line of each side of geometry.SQUARE_SIDES: the coordinate fixed on it
# (0: x, 1: y) and whether it is fixed at L (else at 0).
_SIDE_LINES = {"left": (0, False), "bottom": (1, False), "right": (0, True), "top": (1, True)}


def _side_line(s_index: int, side: float) -> tuple[int, float]:
    """``(axis, value)`` of side ``SQUARE_SIDES[s_index]``: the line ``x[axis] = value``."""
    axis, far = _SIDE_LINES[SQUARE_SIDES[s_index]]
    return axis, side if far else 0.0


@dataclass(frozen=True)
class BoundaryIntercepts:
    """Entry points of the discretized perimeter (corner rule of docs/DESIGN.md).

    Attributes
    ----------
    points : ndarray, shape (n_b, 2)
        Entry points :math:`b` on the perimeter, metres.  ``n_b = 4 L / db``.
    normals : ndarray, shape (n_b, 2)
        Inward unit normal of the side each point belongs to.
    side_index : ndarray of int, shape (n_b,)
        Index into :data:`mpsensor.geometry.SQUARE_SIDES`: 0 left
        (:math:`x = 0`), 1 bottom, 2 right, 3 top.
    weight : float
        Probability weight of one intercept, ``db / (4 L) = 1 / n_b``; the
        coverage is ``sum(fraction) / n_b``.
    """

    points: np.ndarray
    normals: np.ndarray
    side_index: np.ndarray
    weight: float


#: Largest number of boundary steps per side (memory: 4 intercepts a step).
MAX_STEPS_PER_SIDE = 2_500_000


def _steps_per_side(side: float, boundary_step: float) -> int:
    ratio = side / boundary_step
    if not ratio <= MAX_STEPS_PER_SIDE:
        fail(
            "boundary_step",
            f"must be >= side / {MAX_STEPS_PER_SIDE:,} (side = {side!r}: at most "
            f"{MAX_STEPS_PER_SIDE:,} steps per side)",
            boundary_step,
        )
    budget.check_work(
        "boundary_step",
        boundary_step,
        4 * ratio,
        budget.MAX_INTERCEPTS,
        f"boundary intercepts (4 side / boundary_step, side = {side!r})",
    )
    n = round(ratio)
    if n < 1 or abs(side / boundary_step - n) > 1e-9 * max(1.0, side / boundary_step):
        fail(
            "boundary_step",
            f"must divide side={side!r} into an integer number of steps",
            boundary_step,
        )
    return n


def boundary_intercepts(side: float, boundary_step: float) -> BoundaryIntercepts:
    """Discretize the perimeter of ``[0, side]^2`` with step ``boundary_step``.

    Parameters
    ----------
    side : float
        Side length :math:`L` of the square, metres.
    boundary_step : float
        Step :math:`\\delta b`, metres; must divide ``side``.

    Returns
    -------
    BoundaryIntercepts
        ``4 * side / boundary_step`` intercepts, each corner exactly once.
    """
    side = check_positive("side", side)
    boundary_step = check_positive("boundary_step", boundary_step)
    n = _steps_per_side(side, boundary_step)
    db = side / n
    up = np.arange(1, n + 1) * db  # l = 1..n
    across = np.arange(0, n) * db  # l = 0..n-1
    zeros = np.zeros(n)
    full = np.full(n, side)
    points = np.concatenate(  # the sides in the order of geometry.SQUARE_SIDES
        [
            np.column_stack([zeros, up]),  # left:   (0, l db)
            np.column_stack([across, zeros]),  # bottom: (l db, 0)
            np.column_stack([full, side - up]),  # right:  (L, L - l db)
            np.column_stack([side - across, full]),  # top:    (L - l db, L)
        ]
    )
    side_index = np.repeat(np.arange(4), n)
    return BoundaryIntercepts(points, INWARD_NORMALS[side_index], side_index, db / (4.0 * side))
