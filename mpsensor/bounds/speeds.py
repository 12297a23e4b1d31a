"""The four speeds of Theorem 4.1: the :class:`Speeds` record and its check (layer 2)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

from mpsensor._validation import check_positive, fail

__all__ = ["SPEED_ARGUMENTS", "Speeds", "check_speeds"]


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
