"""How long: the game-end bounds T_u (eqs. 4.2-4.3) and T_ell (eq. 4.5), their terms (layer 2)."""

from __future__ import annotations

import math
from typing import NamedTuple

from mpsensor._validation import check_instance, check_int, check_positive, fail
from mpsensor.bounds.counts import check_ell
from mpsensor.bounds.rounding import SQRT2, ceil_div, check_side_radius
from mpsensor.bounds.speeds import Speeds

__all__ = [
    "TimeBound",
    "capture_time_anywhere",
    "detection_time_bound",
    "t_ell",
    "t_u",
    "t_u_terms",
    "worst_case_capture_time",
]


def _pursuit_speeds(v_pursuer_max: float, v_target: float) -> tuple[float, float]:
    """``(v_pursuer_max, v_target)``, positive, the pursuer faster."""
    vp = check_positive("v_pursuer_max", v_pursuer_max)
    vt = check_positive("v_target", v_target)
    if vp <= vt:
        fail("v_pursuer_max", f"must be > v_target ({vt!r})", vp)
    return vp, vt


def worst_case_capture_time(radius: float, v_pursuer_max: float, v_target: float) -> float:
    r"""Worst capture time by the sensor that made the k-th detection, (C.6).

    The sensor is within :math:`r` of the target and, in the worst case,
    straight ahead of it (:math:`\theta_p^* = \pi`):
    :math:`t_c^* = r / (V_{p,\max} - V_\tau)`.
    """
    radius = check_positive("radius", radius)
    vp, vt = _pursuit_speeds(v_pursuer_max, v_target)
    return radius / (vp - vt)


def capture_time_anywhere(side: float, v_pursuer_max: float, v_target: float) -> float:
    r"""Paper's maximum capture time for a pursuer and a target anywhere in S.

    :math:`L\,[V_\tau + (2V_{p,\max}^2 - V_\tau^2)^{1/2}] / (V_{p,\max}^2 -
    V_\tau^2)` (App. C; the denominator is not squared, erratum B4).  It is
    the positive root of :math:`(V_p^2 - V_\tau^2)t^2 - 2LV_\tau t - 2L^2 = 0`:
    a target at distance :math:`\sqrt2 L` receding at 45 degrees.
    """
    side = check_positive("side", side)
    vp, vt = _pursuit_speeds(v_pursuer_max, v_target)
    x = vt / vp  # in (0, 1): the same formula without squaring large speeds
    return side * (x + math.sqrt(2.0 - x * x)) / (vp * (1.0 - x) * (1.0 + x))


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
    speeds: Speeds,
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
    speeds : Speeds
        The four speeds, m/s (:math:`V_{\tau,\min}`, :math:`\bar V_\tau`,
        :math:`\bar V_p`, :math:`V_{p,\max}`), validated by the record.
    as_printed : bool
        Evaluate the paper's printed formula instead.

    Returns
    -------
    TimeBound

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        Naming the first bad argument.
    """
    side, radius = check_side_radius(side, radius)
    k = check_int("k", k, minimum=2)
    m = check_int("n_targets", n_targets, minimum=1)
    n = check_int("n_sensors", n_sensors, minimum=1)
    vt_min, vt, vp, vp_max = check_instance("speeds", speeds, Speeds).astuple()
    anywhere = capture_time_anywhere(side, vp_max, vt)
    if as_printed:
        detect = (SQRT2 * side - 2.0 * radius) / vt_min
        observe = ((k - 2) * m // n + 1) * (SQRT2 * side - radius) / vp
        first = radius / (vp_max**2 - vt**2)
        rest = (m // n) * anywhere
    else:
        detect = max(SQRT2 * side - 2.0 * radius, 0.0) / vt_min
        observe = ceil_div((k - 2) * m, n) * max(SQRT2 * side - radius, 0.0) / vp
        first = radius / (vp_max - vt)
        rest = (ceil_div(m, n) - 1) * anywhere
    return TimeBound(detect, observe, first, rest, detect + observe + first + rest)


def t_u(
    side: float,
    radius: float,
    k: int,
    n_targets: int,
    n_sensors: int,
    speeds: Speeds,
    *,
    as_printed: bool = False,
) -> float:
    """Upper bound :math:`T_u` on the game-end time, eqs. (4.2)-(4.3), seconds.

    The sum of :func:`t_u_terms` (see there for the formulas, parameters and
    errata).

    Examples
    --------
    >>> speeds = Speeds(v_target_min=0.3, v_target_mean=0.4, v_pursuer_mean=0.8,
    ...                 v_pursuer_max=1.0)
    >>> round(t_u(10.0, 1.0, 3, 2, 21, speeds), 4)
    58.5681
    >>> t_u(10.0, 1.0, 3, 2, 21, speeds) == t_u(10.0, 1.0, 3, 2, 21, speeds=speeds)
    True
    """
    return t_u_terms(side, radius, k, n_targets, n_sensors, speeds, as_printed=as_printed).total


def t_ell(
    side: float,
    radius: float,
    ell: int,
    speeds: Speeds,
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
    speeds : Speeds
        The four speeds, m/s, as in :func:`t_u_terms`.
    k : int or None
        Required detections (``>= 2``); only ``k = 2`` changes the value.
    as_printed : bool
        Evaluate (4.5) literally.

    Returns
    -------
    float
        Seconds.
    """
    side, radius = check_side_radius(side, radius)
    ell = check_ell(side, radius, ell)
    if k is not None:
        k = check_int("k", k, minimum=2)
    vt_min, vt, vp, vp_max = check_instance("speeds", speeds, Speeds).astuple()
    detect = detection_leg(side, radius, ell, as_printed) / vt_min
    if as_printed:
        observe = (SQRT2 * side - radius) / vp
    else:
        observe = 0.0 if k == 2 else max(SQRT2 * side - radius, 0.0) / vp
    return detect + observe + radius / (vp_max - vt)


def detection_leg(side: float, radius: float, ell: int, as_printed: bool) -> float:
    """The distance of (C.3) (the third line as printed, the max corrected)."""
    if as_printed:
        return (
            SQRT2 / 2 * side
            - 2 * SQRT2 * radius * (ell - 1)
            + abs(2 * radius * (1 + SQRT2 * (ell - 1)) - SQRT2 / 2 * side)
        )
    return max(2 * radius, SQRT2 * side - 2 * radius * (2 * SQRT2 * (ell - 1) + 1))


def detection_time_bound(
    side: float, radius: float, ell: int, v_target_min: float, *, as_printed: bool = False
) -> float:
    r""":math:`\Delta T_d(N)` of (C.3): two detections per target with :math:`N \ge N_\ell`.

    The first term of :func:`t_ell` (erratum B5: the second line of (C.3) is
    a min; ``as_printed`` evaluates the third line, which is the max);
    with :math:`N_{\min}` sensors the detection term of :func:`t_u_terms`
    is :math:`(\sqrt2 L - 2r)/V_{\tau,\min}` instead (App. C).

    Parameters
    ----------
    side, radius : float
        Metres.
    ell : int
        ``1 <= ell <= ell_max(side, radius)``.
    v_target_min : float
        m/s, > 0.
    as_printed : bool

    Returns
    -------
    float
        Seconds.

    Examples
    --------
    >>> round(detection_time_bound(10.0, 1.25, 2, 0.1), 6)   # (sqrt2 L - 2r (2 sqrt2 + 1)) / V
    45.710678
    """
    side, radius = check_side_radius(side, radius)
    ell = check_ell(side, radius, ell)
    vt_min = check_positive("v_target_min", v_target_min)
    return detection_leg(side, radius, ell, as_printed) / vt_min
