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

The four speeds of :func:`t_u`, :func:`t_u_terms` and :func:`t_ell` are
given either loose (``v_target_min, v_target_mean, v_pursuer_mean,
v_pursuer_max``, positionally or by keyword) or as one :class:`Speeds`
record (in their place, or ``speeds=``).

Beyond the errata, the corrected :math:`T_u` and :math:`T_\ell` clamp the
distance legs :math:`\sqrt2 L - 2r` and :math:`\sqrt2 L - r` at 0 (they
would be negative for very large radii), and the corrected
:math:`N_\ell` keeps (C.8)'s :math:`M` (needed for :math:`k = 2`).

This module is longer than 600 lines because it is one theorem: each bound
is one function with its corrected and printed forms and the derivation of
its errata in the docstring; splitting it would part the errata from their
formulas.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from mpsensor._validation import check_choice, check_instance, check_int, check_positive, fail

__all__ = [
    "SPEED_ARGUMENTS",
    "Speeds",
    "TimeBound",
    "boundary_configuration",
    "capture_time_anywhere",
    "check_speeds",
    "concentric_configuration",
    "detection_time_bound",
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


#: Largest ratio side / radius the bounds accept (a finite, countable network).
MAX_SIDE_OVER_RADIUS = 1e9
#: Largest number of sensors :func:`boundary_configuration` lays out.
MAX_LAYOUT_SENSORS = 1_000_000


def _check_ratio(side: float, radius: float) -> None:
    """side / radius must be finite and at most :data:`MAX_SIDE_OVER_RADIUS`."""
    ratio = side / radius
    if not ratio <= MAX_SIDE_OVER_RADIUS:
        fail(
            "radius",
            f"must be >= side / {MAX_SIDE_OVER_RADIUS:g} (side = {side!r}; "
            "side / radius would count more sensors than any network)",
            radius,
        )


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


#: The names of the four speeds, in the order of the loose arguments.
SPEED_ARGUMENTS: tuple[str, ...] = (
    "v_target_min",
    "v_target_mean",
    "v_pursuer_mean",
    "v_pursuer_max",
)


def _checked_speeds(
    values: tuple[object, object, object, object], label: Callable[[str], str]
) -> tuple[float, float, float, float]:
    """The four speeds as floats, or the first broken rule raised (names by ``label``)."""
    n_vt_min, n_vt, n_vp, n_vp_max = (label(name) for name in SPEED_ARGUMENTS)
    vt_min = check_positive(n_vt_min, values[0])
    vt = check_positive(n_vt, values[1])
    vp = check_positive(n_vp, values[2])
    vp_max = check_positive(n_vp_max, values[3])
    if vt < vt_min:
        fail(n_vt, f"must be >= {n_vt_min} ({vt_min!r})", vt)
    if vp > vp_max:
        fail(n_vp, f"must be <= {n_vp_max} ({vp_max!r})", vp)
    if vp_max <= vt:
        fail(n_vp_max, f"must be > {n_vt} ({vt!r}) (the paper assumes V_p,max > V_tau,max)", vp_max)
    return vt_min, vt, vp, vp_max


@dataclass(frozen=True)
class Speeds:
    r"""The four speeds of Theorem 4.1, m/s.  Validated at construction.

    Parameters
    ----------
    v_target_min : float
        :math:`V_{\tau,\min} > 0`.
    v_target_mean : float
        :math:`\bar V_\tau \ge V_{\tau,\min}`.
    v_pursuer_mean : float
        :math:`\bar V_p > 0`, at most ``v_pursuer_max``.
    v_pursuer_max : float
        :math:`V_{p,\max} > \bar V_\tau` (the paper assumes
        :math:`V_{p,\max} > V_{\tau,\max}`).

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        Naming the first speed that breaks a rule.

    Examples
    --------
    >>> Speeds(0.3, 0.4, 0.8, 1.0).v_pursuer_max
    1.0
    """

    v_target_min: float
    v_target_mean: float
    v_pursuer_mean: float
    v_pursuer_max: float

    def __post_init__(self) -> None:
        values = _checked_speeds(self.astuple(), str)
        for name, value in zip(SPEED_ARGUMENTS, values, strict=True):
            object.__setattr__(self, name, value)

    def astuple(self) -> tuple[float, float, float, float]:
        """``(v_target_min, v_target_mean, v_pursuer_mean, v_pursuer_max)``."""
        return (self.v_target_min, self.v_target_mean, self.v_pursuer_mean, self.v_pursuer_max)


def check_speeds(
    v_target_min: float,
    v_target_mean: float,
    v_pursuer_mean: float,
    v_pursuer_max: float,
    *,
    names: Mapping[str, str] | None = None,
) -> Speeds:
    """The :class:`Speeds` of four loose speeds, the errors naming them by ``names``.

    Parameters
    ----------
    v_target_min, v_target_mean, v_pursuer_mean, v_pursuer_max : float
        As in :class:`Speeds`.
    names : mapping, optional
        Argument name (:data:`SPEED_ARGUMENTS`) -> the name to use in error
        messages, e.g. a command-line flag (``{"v_pursuer_max": "--vp-max"}``);
        names not in it are used as they are.

    Returns
    -------
    Speeds

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        For the first broken rule, its path and message in ``names``.
    """
    values = (v_target_min, v_target_mean, v_pursuer_mean, v_pursuer_max)
    names = dict(names or {})
    _checked_speeds(values, lambda name: names.get(name, name))
    return Speeds(*values)


def _speeds(
    v_target_min: float | Speeds | None,
    v_target_mean: float | None,
    v_pursuer_mean: float | None,
    v_pursuer_max: float | None,
    speeds: Speeds | None,
) -> Speeds:
    """The speeds of a call: a :class:`Speeds` (first loose argument or
    ``speeds=``) or the four loose ones."""
    if isinstance(v_target_min, Speeds):
        if speeds is not None:
            fail("speeds", "must be given once (a Speeds in place of v_target_min, or speeds=)")
        speeds, v_target_min = v_target_min, None
    loose = (v_target_min, v_target_mean, v_pursuer_mean, v_pursuer_max)
    if speeds is not None:
        check_instance("speeds", speeds, Speeds)
        if any(v is not None for v in loose):
            fail("speeds", "must not be combined with the loose speeds (v_target_min, ...)", speeds)
        return speeds
    for name, value in zip(SPEED_ARGUMENTS, loose, strict=True):
        if value is None:
            fail(name, "must be given (a speed in m/s), or pass speeds=")
    return Speeds(*loose)


def _is_integer(x: float) -> bool:
    """Whether x is an integer within the tolerance of :func:`_floor`."""
    return abs(x - round(x)) <= 1e-9 * max(1.0, abs(x))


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
    side = check_positive("side", side)
    radius = check_positive("radius", radius)
    _check_ratio(side, radius)
    k = check_int("k", k, minimum=2)
    if not isinstance(integer_exception, (bool, np.bool_)):
        fail("integer_exception", "must be a bool", integer_exception)
    ratio = 2.0 * side / radius
    first = _floor(ratio) + 1
    if integer_exception and _is_integer(ratio):
        first -= 1
    return max(first, k - 2, 1)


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
        fail("v_pursuer_max", f"must be > v_target ({vt!r})", vp)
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
        fail("v_pursuer_max", f"must be > v_target ({vt!r})", vp)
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
    v_target_min: float | Speeds | None = None,
    v_target_mean: float | None = None,
    v_pursuer_mean: float | None = None,
    v_pursuer_max: float | None = None,
    *,
    speeds: Speeds | None = None,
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

    Eleven parameters: the four speeds are kept loose for earlier callers;
    pass one :class:`Speeds` instead (in their place or as ``speeds=``).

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
    speeds : Speeds, optional
        The four speeds as one record (then the loose ones are not given).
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
    side = check_positive("side", side)
    radius = check_positive("radius", radius)
    _check_ratio(side, radius)
    k = check_int("k", k, minimum=2)
    m = check_int("n_targets", n_targets, minimum=1)
    n = check_int("n_sensors", n_sensors, minimum=1)
    vt_min, vt, vp, vp_max = _speeds(
        v_target_min, v_target_mean, v_pursuer_mean, v_pursuer_max, speeds
    ).astuple()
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
    v_target_min: float | Speeds | None = None,
    v_target_mean: float | None = None,
    v_pursuer_mean: float | None = None,
    v_pursuer_max: float | None = None,
    *,
    speeds: Speeds | None = None,
    as_printed: bool = False,
) -> float:
    """Upper bound :math:`T_u` on the game-end time, eqs. (4.2)-(4.3), seconds.

    The sum of :func:`t_u_terms` (see there for the formulas, parameters,
    errata and the two forms of the speeds).  Eleven parameters: the four
    speeds stay loose for earlier callers beside the :class:`Speeds` record.

    Examples
    --------
    >>> speeds = Speeds(v_target_min=0.3, v_target_mean=0.4, v_pursuer_mean=0.8,
    ...                 v_pursuer_max=1.0)
    >>> round(t_u(10.0, 1.0, 3, 2, 21, speeds), 4)
    58.5681
    >>> t_u(10.0, 1.0, 3, 2, 21, 0.3, 0.4, 0.8, 1.0) == t_u(10.0, 1.0, 3, 2, 21, speeds=speeds)
    True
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
        speeds=speeds,
        as_printed=as_printed,
    ).total


def ell_max(side: float, radius: float) -> int:
    r"""Largest ring count :math:`\lfloor L / 4r\rfloor` of the concentric
    packing (C.2); 0 when no ring beyond the boundary fits (:math:`r > L/4`)."""
    side = check_positive("side", side)
    radius = check_positive("radius", radius)
    _check_ratio(side, radius)
    return _floor(side / (4.0 * radius))


def _check_ell(side: float, radius: float, ell: int) -> int:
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
    side = check_positive("side", side)
    radius = check_positive("radius", radius)
    _check_ratio(side, radius)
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
    v_target_min: float | Speeds | None = None,
    v_target_mean: float | None = None,
    v_pursuer_mean: float | None = None,
    v_pursuer_max: float | None = None,
    *,
    speeds: Speeds | None = None,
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

    Ten parameters: the four speeds are kept loose for earlier callers;
    pass one :class:`Speeds` instead (in their place or as ``speeds=``).

    Parameters
    ----------
    side, radius : float
        Metres.
    ell : int
        ``1 <= ell <= ell_max(side, radius)``.
    v_target_min, v_target_mean, v_pursuer_mean, v_pursuer_max : float
        As in :func:`t_u_terms`.
    speeds : Speeds, optional
        The four speeds as one record (then the loose ones are not given).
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
    _check_ratio(side, radius)
    ell = _check_ell(side, radius, ell)
    if k is not None:
        k = check_int("k", k, minimum=2)
    vt_min, vt, vp, vp_max = _speeds(
        v_target_min, v_target_mean, v_pursuer_mean, v_pursuer_max, speeds
    ).astuple()
    detect = _detection_leg(side, radius, ell, as_printed) / vt_min
    if as_printed:
        observe = (_SQRT2 * side - radius) / vp
    else:
        observe = 0.0 if k == 2 else max(_SQRT2 * side - radius, 0.0) / vp
    return detect + observe + radius / (vp_max - vt)


def _detection_leg(side: float, radius: float, ell: int, as_printed: bool) -> float:
    """The distance of (C.3) (the third line as printed, the max corrected)."""
    if as_printed:
        return (
            _SQRT2 / 2 * side
            - 2 * _SQRT2 * radius * (ell - 1)
            + abs(2 * radius * (1 + _SQRT2 * (ell - 1)) - _SQRT2 / 2 * side)
        )
    return max(2 * radius, _SQRT2 * side - 2 * radius * (2 * _SQRT2 * (ell - 1) + 1))


def detection_time_bound(
    side: float, radius: float, ell: int, v_target_min: float, *, as_printed: bool = False
) -> float:
    r""":math:`\Delta T_d(N)` of (C.3): two detections per target with :math:`N \ge N_\ell`.

    .. math::
        \Delta T_d(N) = \frac{\max\{2r,\ \sqrt2 L - 2r[2\sqrt2(\ell-1)+1]\}}
        {V_{\tau,\min}}

    (erratum B5: the second line of (C.3) is a min; ``as_printed`` evaluates
    the third line, which is the max).  The first term of :func:`t_ell`;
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
    side = check_positive("side", side)
    radius = check_positive("radius", radius)
    _check_ratio(side, radius)
    ell = _check_ell(side, radius, ell)
    vt_min = check_positive("v_target_min", v_target_min)
    return _detection_leg(side, radius, ell, as_printed) / vt_min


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
    _check_ratio(side, radius)
    return 4 * max(1, _ceil(side / (2.0 * radius)))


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
    _check_ratio(side, radius)
    check_choice("layout", layout, ("paper", "sides"))
    if layout == "paper":
        n = _floor(2.0 * side / radius) if n_sensors is None else n_sensors
        if n_sensors is None and n < 1:
            fail("radius", f"must be <= 2 side ({2 * side!r}) for a boundary layout", radius)
        n = check_int("n_sensors", n, minimum=1, maximum=MAX_LAYOUT_SENSORS)
        spacing = 4.0 * side / n
        return _perimeter_point(side, spacing * (np.arange(n) + 0.5))
    per_side = max(1, _ceil(side / (2.0 * radius)))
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


def _square_ring(side: float, inset: float, n: int) -> np.ndarray:
    """``n`` points equally spaced by arc length along the perimeter of the
    square ``[inset, side - inset]^2``, the first at half a spacing from its
    lower-left corner (the rule of ``boundary_configuration(layout="paper")``)."""
    inner = side - 2.0 * inset
    if inner <= 0.0:
        return np.full((n, 2), side / 2.0)
    spacing = 4.0 * inner / n
    return _perimeter_point(inner, spacing * (np.arange(n) + 0.5)) + inset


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
    side = check_positive("side", side)
    radius = check_positive("radius", radius)
    _check_ratio(side, radius)
    tcc = total_coverage_count(side, radius)
    n = check_int("n_sensors", n_sensors, minimum=tcc, maximum=MAX_LAYOUT_SENSORS)
    rings = [boundary_configuration(side, radius, layout="sides")]
    left = n - tcc
    per_ring = _floor(2.0 * side / radius)
    ell = 2
    while left > 0:
        inset = 2.0 * radius * (ell - 1)
        count = per_ring - 8 * (ell - 1)
        if count <= 0 or side - 2.0 * inset <= 0.0:
            rings.append(np.full((left, 2), side / 2.0))
            break
        take = min(count, left)
        rings.append(_square_ring(side, inset, take))
        left -= take
        ell += 1
    return np.vstack(rings)
