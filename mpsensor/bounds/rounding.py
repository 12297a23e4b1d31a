"""The counting rules the bounds share: rounding within a tolerance, side / radius (layer 2)."""

from __future__ import annotations

import math

from mpsensor._validation import check_positive, fail

__all__ = ["MAX_SIDE_OVER_RADIUS"]

SQRT2 = math.sqrt(2.0)

#: Largest ratio side / radius the bounds accept (a finite, countable network).
MAX_SIDE_OVER_RADIUS = 1e9


def check_side_radius(side: float, radius: float) -> tuple[float, float]:
    """``side`` and ``radius`` as positive floats, their ratio at most
    :data:`MAX_SIDE_OVER_RADIUS`."""
    side = check_positive("side", side)
    radius = check_positive("radius", radius)
    if not side / radius <= MAX_SIDE_OVER_RADIUS:
        fail(
            "radius",
            f"must be >= side / {MAX_SIDE_OVER_RADIUS:g} (side = {side!r}; "
            "side / radius would count more sensors than any network)",
            radius,
        )
    return side, radius


def floor_count(x: float) -> int:
    """floor(x), treating x within 1e-9 (relative) of an integer as that
    integer, so that e.g. 2 * 0.7 / 0.1 counts as 14."""
    n = round(x)
    return int(n) if abs(x - n) <= 1e-9 * max(1.0, abs(x)) else math.floor(x)


def ceil_count(x: float) -> int:
    """ceil(x) with the same tolerance as :func:`floor_count`."""
    n = round(x)
    return int(n) if abs(x - n) <= 1e-9 * max(1.0, abs(x)) else math.ceil(x)


def ceil_div(a: int, b: int) -> int:
    return -(-a // b)


def is_integer(x: float) -> bool:
    """Whether x is an integer within the tolerance of :func:`floor_count`."""
    return abs(x - round(x)) <= 1e-9 * max(1.0, abs(x))
