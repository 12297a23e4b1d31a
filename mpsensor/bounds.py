r"""Closed-form bounds of Theorem 4.1 (App. C), corrected and as printed.

Notation: :math:`L` side of the square, :math:`r` sensing radius (equal for
all sensors), :math:`k` required detections, :math:`M` targets,
:math:`N` sensors, :math:`V_{\tau,\min}` and :math:`\bar V_\tau` the minimum
and mean target speeds, :math:`\bar V_p` and :math:`V_{p,\max}` the mean and
maximum pursuer speeds.  SI units throughout.

Every function computes the **corrected** form by default and the paper's
printed form with ``as_printed=True``; the errata (docs/DESIGN.md sec. 4) are:

- **B1** (C.1) lacks an absolute value; (4.1) is
  :math:`N_{\min} = \max\{\lfloor 2L/r\rfloor + 1,\ k - 2\}`.
- **B2** "P_S^2 = 1 with :math:`\lfloor 2L/r\rfloor` boundary sensors" is
  false in general: see :func:`total_coverage_count` and
  :func:`boundary_configuration`.
- **B3** the third term of (4.3), :math:`r/(V_{p,\max}^2-\bar V_\tau^2)`, has
  wrong units; (C.6) derives :math:`r/(V_{p,\max}-\bar V_\tau)`.
- **B4** (C.7)'s second denominator is wrongly squared; (4.3)'s is right.
- **B5** the second line of (C.3) computes a min; the max is meant (the
  third line, and (4.5), are the max).
- **B6** with the printed (4.3), :math:`T_\ell \le T_u` fails for some
  parameters (whenever :math:`V_{p,\max}+\bar V_\tau > 1` in SI units, the
  printed capture term is too small).
- **B7** round counts :math:`\lfloor x\rfloor + 1` over-count when :math:`x`
  is an integer: :math:`\lceil x\rceil` rounds are needed (and 0 rounds of
  extra detections when :math:`k = 2`).
- **B8** (4.2) uses :math:`N` where (C.4), (C.7) use :math:`N_{\min}`: the
  number of sensors is an argument.

Beyond the errata, the corrected :math:`T_u` and :math:`T_\ell` clamp the
distance legs :math:`\sqrt2 L - 2r` and :math:`\sqrt2 L - r` at 0 (they
would be negative for very large radii), and the corrected
:math:`N_\ell` keeps (C.8)'s :math:`M` (needed for :math:`k = 2`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from mpsensor._validation import check_choice, check_int, check_positive

__all__ = [
    "TimeBound",
    "boundary_configuration",
    "capture_time_anywhere",
    "ell_max",
    "n_ell",
    "n_min",
    "t_ell",
    "t_u",
    "t_u_terms",
    "total_coverage_count",
    "worst_case_capture_time",
]

_SQRT2 = math.sqrt(2.0)


def _floor(x: float) -> int:
    """floor(x), treating x within 1e-9 (relative) of an integer as that
    integer, so that e.g. 2 * 0.7 / 0.1 counts as 14."""
    n = round(x)
    return int(n) if abs(x - n) <= 1e-9 * max(1.0, abs(x)) else math.floor(x)


def _ceil(x: float) -> int:
    """ceil(x) with the same tolerance as :func:`_floor`."""
    n = round(x)
    return int(n) if abs(x - n) <= 1e-9 * max(1.0, abs(x)) else math.ceil(x)


def _ceil_div(a: int, b: int) -> int:
    return -(-a // b)


def _speeds(v_target_min, v_target_mean, v_pursuer_mean, v_pursuer_max):
    vt_min = check_positive("v_target_min", v_target_min)
    vt = check_positive("v_target_mean", v_target_mean)
    vp = check_positive("v_pursuer_mean", v_pursuer_mean)
    vp_max = check_positive("v_pursuer_max", v_pursuer_max)
    if vt < vt_min:
        raise ValueError(f"v_target_mean: must be >= v_target_min ({vt_min!r}), got {vt!r}")
    if vp > vp_max:
        raise ValueError(f"v_pursuer_mean: must be <= v_pursuer_max ({vp_max!r}), got {vp!r}")
    if vp_max <= vt:
        raise ValueError(
            f"v_pursuer_max: must be > v_target_mean ({vt!r}) (the paper assumes "
            f"V_p,max > V_tau,max), got {vp_max!r}"
        )
    return vt_min, vt, vp, vp_max


def n_min(side: float, radius: float, k: int) -> int:
    r"""Minimum number of sensors that guarantees termination, eq. (4.1).

    :math:`N_{\min} = \max\{\lfloor 2L/r\rfloor + 1,\ k - 2\}` (erratum B1:
    (C.1) as printed drops the absolute value of (4.1); (4.1) itself is
    right, so there is no ``as_printed`` variant).

    Parameters
    ----------
    side : float
        :math:`L`, metres.
    radius : float
        :math:`r`, metres.
    k : int
        Required detections, ``k >= 2``.

    Returns
    -------
    int
    """
    side = check_positive("side", side)
    radius = check_positive("radius", radius)
    k = check_int("k", k, minimum=2)
    return max(_floor(2.0 * side / radius) + 1, k - 2)


def worst_case_capture_time(radius: float, v_pursuer_max: float, v_target: float) -> float:
    r"""Worst capture time by the sensor that made the k-th detection, (C.6).

    The sensor is within :math:`r` of the target and, in the worst case,
    straight ahead of it (:math:`\theta_p^* = \pi`):
    :math:`t_c^* = r / (V_{p,\max} - V_\tau)`.
    """
    radius = check_positive("radius", radius)
    vp = check_positive("v_pursuer_max", v_pursuer_max)
    vt = check_positive("v_target", v_target)
    if vp <= vt:
        raise ValueError(f"v_pursuer_max: must be > v_target ({vt!r}), got {vp!r}")
    return radius / (vp - vt)


def capture_time_anywhere(side: float, v_pursuer_max: float, v_target: float) -> float:
    r"""Paper's maximum capture time for a pursuer and a target anywhere in S.

    :math:`L\,[V_\tau + (2V_{p,\max}^2 - V_\tau^2)^{1/2}] / (V_{p,\max}^2 -
    V_\tau^2)` (App. C; the denominator is not squared, erratum B4).  It is
    the positive root of :math:`(V_p^2 - V_\tau^2)t^2 - 2LV_\tau t - 2L^2 = 0`:
    a target at distance :math:`\sqrt2 L` receding at 45 degrees.
    """
    side = check_positive("side", side)
    vp = check_positive("v_pursuer_max", v_pursuer_max)
    vt = check_positive("v_target", v_target)
    if vp <= vt:
        raise ValueError(f"v_pursuer_max: must be > v_target ({vt!r}), got {vp!r}")
    return side * (vt + math.sqrt(2.0 * vp**2 - vt**2)) / (vp**2 - vt**2)


class TimeBound(NamedTuple):
    """The terms of :math:`T_u` (App. C: :math:`T = \\Delta T_d + \\Delta T_o + \\Delta T_c`).

    Attributes
    ----------
    detect : float
        :math:`\\Delta T_d`: two detections per target, seconds.
    observe : float
        :math:`\\Delta T_o`: the extra :math:`k-2` detections per target.
    capture_first : float
        First capture round, (C.6).
    capture_rest : float
        Later capture rounds (sensors re-enter from anywhere in S).
    total : float
        :math:`T_u`, the sum.
    """

    detect: float
    observe: float
    capture_first: float
    capture_rest: float
    total: float


def t_u_terms(
    side: float,
    radius: float,
    k: int,
    n_targets: int,
    n_sensors: int,
    v_target_min: float,
    v_target_mean: float,
    v_pursuer_mean: float,
    v_pursuer_max: float,
    *,
    as_printed: bool = False,
) -> TimeBound:
    r"""Terms of the game-end bound :math:`T_u`, eqs. (4.2)-(4.3).

    Corrected (default)::

        detect        = max(sqrt2 L - 2r, 0) / V_tau,min
        observe       = ceil((k-2) M / N) (sqrt2 L - r) / mean(V_p)            (B7, B8)
        capture_first = r / (V_p,max - mean(V_tau))                            (B3)
        capture_rest  = (ceil(M / N) - 1) L (V + sqrt(2 V_p,max^2 - V^2))
                        / (V_p,max^2 - V^2),  V = mean(V_tau)                  (B4, B7)

    As printed: ``floor(x) + 1`` instead of ``ceil(x)`` for the observation
    rounds, ``floor(M / N)`` later capture rounds, and
    ``r / (V_p,max^2 - mean(V_tau)^2)`` for the first capture.

    The bound is a guarantee only for ``n_sensors >= n_min(side, radius, k)``
    (Theorem 4.1); it is computed for any ``n_sensors >= 1`` so that sweeps
    can tabulate it.

    Parameters
    ----------
    side, radius : float
        :math:`L` and :math:`r`, metres.
    k : int
        Required detections, ``k >= 2``.
    n_targets : int
        :math:`M >= 1`.
    n_sensors : int
        :math:`N >= 1` (erratum B8: the paper mixes :math:`N` and
        :math:`N_{\min}`).
    v_target_min, v_target_mean : float
        Target speeds, m/s, ``0 < min <= mean``.
    v_pursuer_mean, v_pursuer_max : float
        Pursuer speeds, m/s, ``0 < mean <= max`` and ``max > v_target_mean``.
    as_printed : bool
        Evaluate the paper's printed formula instead.

    Returns
    -------
    TimeBound
    """
    side = check_positive("side", side)
    radius = check_positive("radius", radius)
    k = check_int("k", k, minimum=2)
    m = check_int("n_targets", n_targets, minimum=1)
    n = check_int("n_sensors", n_sensors, minimum=1)
    vt_min, vt, vp, vp_max = _speeds(v_target_min, v_target_mean, v_pursuer_mean, v_pursuer_max)
    anywhere = capture_time_anywhere(side, vp_max, vt)
    if as_printed:
        detect = (_SQRT2 * side - 2.0 * radius) / vt_min
        observe = ((k - 2) * m // n + 1) * (_SQRT2 * side - radius) / vp
        first = radius / (vp_max**2 - vt**2)
        rest = (m // n) * anywhere
    else:
        detect = max(_SQRT2 * side - 2.0 * radius, 0.0) / vt_min
        observe = _ceil_div((k - 2) * m, n) * max(_SQRT2 * side - radius, 0.0) / vp
        first = radius / (vp_max - vt)
        rest = (_ceil_div(m, n) - 1) * anywhere
    return TimeBound(detect, observe, first, rest, detect + observe + first + rest)


def t_u(
    side: float,
    radius: float,
    k: int,
    n_targets: int,
    n_sensors: int,
    v_target_min: float,
    v_target_mean: float,
    v_pursuer_mean: float,
    v_pursuer_max: float,
    *,
    as_printed: bool = False,
) -> float:
    """Upper bound :math:`T_u` on the game-end time, eqs. (4.2)-(4.3), seconds.

    The sum of :func:`t_u_terms` (see there for the formulas, parameters and
    errata).
    """
    return t_u_terms(
        side,
        radius,
        k,
        n_targets,
        n_sensors,
        v_target_min,
        v_target_mean,
        v_pursuer_mean,
        v_pursuer_max,
        as_printed=as_printed,
    ).total


def ell_max(side: float, radius: float) -> int:
    r"""Largest ring count :math:`\lfloor L / 4r\rfloor` of the concentric
    packing (C.2); 0 when no ring beyond the boundary fits (:math:`r > L/4`)."""
    side = check_positive("side", side)
    radius = check_positive("radius", radius)
    return _floor(side / (4.0 * radius))


def _check_ell(side: float, radius: float, ell: int) -> int:
    ell = check_int("ell", ell, minimum=1)
    top = ell_max(side, radius)
    if ell > top:
        raise ValueError(
            f"ell: must be in 1..floor(L / (4 r)) = {top} (sec. 4)"
            + (" (none: r > L/4)" if top == 0 else "")
            + f", got {ell}"
        )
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
    side = check_positive("side", side)
    radius = check_positive("radius", radius)
    k = check_int("k", k, minimum=2)
    m = check_int("n_targets", n_targets, minimum=1)
    ell = _check_ell(side, radius, ell)
    ring = ell * _floor(2.0 * side / radius) - 4 * ell * (ell - 1)
    if as_printed:
        return (ring + (k - 2) * m + abs(ring - (k - 2) * m)) // 2
    return max(ring, (k - 2) * m, m)


def t_ell(
    side: float,
    radius: float,
    ell: int,
    v_target_min: float,
    v_target_mean: float,
    v_pursuer_mean: float,
    v_pursuer_max: float,
    *,
    k: int | None = None,
    as_printed: bool = False,
) -> float:
    r"""Game-end bound :math:`T_\ell` with :math:`N \ge N_\ell` sensors, eq. (4.5).

    .. math::
        T_\ell = \frac{\max\{2r,\ \sqrt2 L - 2r[2\sqrt2(\ell-1)+1]\}}{V_{\tau,\min}}
        + \frac{\sqrt2 L - r}{\bar V_p} + \frac{r}{V_{p,\max} - \bar V_\tau}

    (C.3 with erratum B5: the max; (4.5) prints it as
    :math:`\tfrac{\sqrt2}{2}L - 2\sqrt2 r(\ell-1) + |2r[1+\sqrt2(\ell-1)] -
    \tfrac{\sqrt2}{2}L|`, the same value).  With ``k=2`` the corrected form
    drops the observation term (no extra detections are needed, B7); the
    default ``k=None`` follows the paper (``k > 2``).

    Parameters
    ----------
    side, radius : float
        Metres.
    ell : int
        ``1 <= ell <= ell_max(side, radius)``.
    v_target_min, v_target_mean, v_pursuer_mean, v_pursuer_max : float
        As in :func:`t_u_terms`.
    k : int or None
        Required detections (``>= 2``); only ``k = 2`` changes the value.
    as_printed : bool
        Evaluate (4.5) literally.

    Returns
    -------
    float
        Seconds.
    """
    side = check_positive("side", side)
    radius = check_positive("radius", radius)
    ell = _check_ell(side, radius, ell)
    if k is not None:
        k = check_int("k", k, minimum=2)
    vt_min, vt, vp, vp_max = _speeds(v_target_min, v_target_mean, v_pursuer_mean, v_pursuer_max)
    if as_printed:
        detect = (
            _SQRT2 / 2 * side
            - 2 * _SQRT2 * radius * (ell - 1)
            + abs(2 * radius * (1 + _SQRT2 * (ell - 1)) - _SQRT2 / 2 * side)
        ) / vt_min
        observe = (_SQRT2 * side - radius) / vp
    else:
        detect = max(2 * radius, _SQRT2 * side - 2 * radius * (2 * _SQRT2 * (ell - 1) + 1)) / vt_min
        observe = 0.0 if k == 2 else max(_SQRT2 * side - radius, 0.0) / vp
    return detect + observe + radius / (vp_max - vt)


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
    side = check_positive("side", side)
    radius = check_positive("radius", radius)
    return 4 * _ceil(side / (2.0 * radius))


def _perimeter_point(side: float, s: np.ndarray) -> np.ndarray:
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
    layout: str = "paper",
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
    layout : {"paper", "sides"}
        ``"paper"``: centres equally spaced by arc length :math:`4L/N` along
        the perimeter, the first at :math:`2L/N` from the origin (a tangent
        chain when :math:`4L/N = 2r`).  ``"sides"``: the provable layout of
        :func:`total_coverage_count`.

    Returns
    -------
    ndarray, shape (N, 2)
        Sensor positions on the perimeter, metres.
    """
    side = check_positive("side", side)
    radius = check_positive("radius", radius)
    check_choice("layout", layout, ("paper", "sides"))
    if layout == "paper":
        n = _floor(2.0 * side / radius) if n_sensors is None else n_sensors
        n = check_int("n_sensors", n, minimum=1)
        spacing = 4.0 * side / n
        return _perimeter_point(side, spacing * (np.arange(n) + 0.5))
    per_side = _ceil(side / (2.0 * radius))
    if n_sensors is not None and n_sensors != 4 * per_side:
        raise ValueError(
            f"n_sensors: layout 'sides' has total_coverage_count = {4 * per_side} sensors, "
            f"got {n_sensors!r}"
        )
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
