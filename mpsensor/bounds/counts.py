"""How many sensors: N_min of Theorem 4.1, eq. (4.1), and N_ell, eq. (4.4) (layer 2)."""

from __future__ import annotations

import numpy as np

from mpsensor._validation import check_int, fail
from mpsensor.bounds.rounding import check_side_radius, floor_count, is_integer

__all__ = ["ell_max", "n_ell", "n_min"]


def n_min(side: float, radius: float, k: int, integer_exception: bool = False) -> int:
    r"""Minimum number of sensors that guarantees termination, eq. (4.1) / (C.1).

    .. math::
        N_{\min} = \max\{\lfloor 2L/r\rfloor + 1,\ k - 2,\ 1\}

    which (4.1) writes as :math:`\tfrac12[\lfloor 2L/r\rfloor + k - 1 +
    |\lfloor 2L/r\rfloor - k + 3|]` (erratum B1: the second form of (C.1)
    drops that absolute value; (4.1) itself is right, so there is no
    ``as_printed`` variant).

    App. C's proof of the converse ("if :math:`N < N_{\min}` the game cannot
    be guaranteed to terminate") adds: "with the notable exception that if
    :math:`2L/r` is an integer, then :math:`N_{\min}` should be decreased by
    one" -- :math:`N \ge 2L/r` sensors can then cover the whole perimeter (a
    tangent chain, Fig. B.1), so the interval :math:`\mathcal I_m` of
    uncovered intercepts the proof needs need not exist.  The exception
    belongs to the first case of the proof (the :math:`\lfloor 2L/r\rfloor
    + 1` branch); with ``integer_exception=True``:

    .. math::
        N_{\min} = \max\{\lfloor 2L/r\rfloor + 1 - [2L/r \in \mathbb Z],\
        k - 2,\ 1\}.

    ``2L/r`` counts as an integer within a relative ``1e-9`` (so that e.g.
    ``2 * 0.7 / 0.1`` is 14).

    Parameters
    ----------
    side : float
        :math:`L`, metres.
    radius : float
        :math:`r`, metres.
    k : int
        Required detections, ``k >= 2``.
    integer_exception : bool
        Apply App. C's exception (default False: eq. 4.1 as stated).

    Returns
    -------
    int

    Examples
    --------
    >>> n_min(10.0, 1.0, 3)   # floor(2 L / r) + 1
    21
    >>> n_min(10.0, 1.0, 3, integer_exception=True)   # 2 L / r = 20 is an integer
    20
    >>> n_min(10.0, 3.0, 3, integer_exception=True)   # 2 L / r = 6.67: no exception
    7
    >>> n_min(10.0, 5.0, 8, integer_exception=True)   # the k - 2 branch: unchanged
    6
    """
    side, radius = check_side_radius(side, radius)
    k = check_int("k", k, minimum=2)
    if not isinstance(integer_exception, (bool, np.bool_)):
        fail("integer_exception", "must be a bool", integer_exception)
    ratio = 2.0 * side / radius
    first = floor_count(ratio) + 1
    if integer_exception and is_integer(ratio):
        first -= 1
    return max(first, k - 2, 1)


def ell_max(side: float, radius: float) -> int:
    r"""Largest ring count :math:`\lfloor L / 4r\rfloor` of the concentric
    packing (C.2); 0 when no ring beyond the boundary fits (:math:`r > L/4`)."""
    side, radius = check_side_radius(side, radius)
    return floor_count(side / (4.0 * radius))


def check_ell(side: float, radius: float, ell: int) -> int:
    ell = check_int("ell", ell, minimum=1)
    top = ell_max(side, radius)
    if ell > top:
        rule = f"must be in 1..floor(side / (4 radius)) = {top} (sec. 4)"
        fail("ell", rule + (" (none: radius > side / 4)" if top == 0 else ""), ell)
    return ell


def n_ell(
    side: float,
    radius: float,
    k: int,
    n_targets: int,
    ell: int,
    *,
    as_printed: bool = False,
) -> int:
    r"""Sensors for the faster bound :math:`T_\ell`, eq. (4.4) / (C.8).

    Corrected (default): :math:`\max\{\ell\lfloor 2L/r\rfloor - 4\ell(\ell-1),
    (k-2)M, M\}` (C.8: :math:`M` pursuers for simultaneous captures).  As
    printed, (4.4) drops :math:`M` ("since k > 2"), which matters only for
    ``k = 2``.  Termination itself needs ``N >= n_min`` (Theorem 4.1), one
    more than the ``ell = 1`` ring.

    Parameters
    ----------
    side, radius : float
        Metres.
    k : int
        ``k >= 2``.
    n_targets : int
        :math:`M >= 1`.
    ell : int
        Number of concentric rings, ``1 <= ell <= ell_max(side, radius)``.
    as_printed : bool
        Evaluate (4.4) literally.

    Returns
    -------
    int
    """
    side, radius = check_side_radius(side, radius)
    k = check_int("k", k, minimum=2)
    m = check_int("n_targets", n_targets, minimum=1)
    ell = check_ell(side, radius, ell)
    ring = ell * floor_count(2.0 * side / radius) - 4 * ell * (ell - 1)
    if as_printed:
        return (ring + (k - 2) * m + abs(ring - (k - 2) * m)) // 2
    return max(ring, (k - 2) * m, m)
