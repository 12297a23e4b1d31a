"""The records and vocabularies of interception (eq. 3.16): results, options, enums.

A plain string of a member's value is accepted wherever a member is.  The
private helpers below are shared by the modules of the package.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from mpsensor._validation import check_choice, check_instance, check_positive, fail
from mpsensor.geometry import side_distances
from mpsensor.scenario import Workspace
from mpsensor.scenario.checks import MAX_MAGNITUDE, MIN_MAGNITUDE
from mpsensor.status import SolverStats, Status

__all__ = [
    "HolonomicSolver",
    "InterceptMethod",
    "InterceptOptions",
    "InterceptSolution",
    "TurnRule",
    "TurnStraightPath",
]

WORKSPACE_RTOL = 1e-9  # points within 1e-9 L outside S count as inside
#: Problems whose length and speed lie within ``2**-UNIT_EXPONENT`` and
#: ``2**UNIT_EXPONENT`` (m, m/s) are solved as given; the others in units of
#: their own size (:func:`problem_units`), so that no square overflows.
UNIT_EXPONENT = 32


class InterceptMethod(StrEnum):
    """Root-finding methods of :func:`~mpsensor.interception.intercept`."""

    NEWTON = "newton"
    """Vectorized safeguarded Newton on the first continuous piece that changes sign."""
    BRACKET = "bracket"
    """Reference: a grid scan of the time equation, then Brent's method."""
    CASADI = "casadi"
    """CasADi's Newton rootfinder on the same piece as ``NEWTON``."""


class TurnRule(StrEnum):
    """Which circle the pursuer turns on (module docstring of :mod:`mpsensor.interception`)."""

    SHORTEST = "shortest"
    """The turn with the shorter path (time-optimal among turn-then-straight paths)."""
    PAPER = "paper"
    """The circle whose centre is nearest the point, as printed (ties to the right)."""


class HolonomicSolver(StrEnum):
    """Solvers of :func:`~mpsensor.interception.intercept_holonomic`."""

    CLOSED_FORM = "closed_form"
    """The smallest non-negative root of the quadratic, vectorized."""
    SOCP = "socp"
    """A second-order cone program (cvxpy, Clarabel), one problem at a time."""


@dataclass(frozen=True)
class InterceptOptions:
    """Options of :func:`~mpsensor.interception.intercept`, validated once.

    Attributes
    ----------
    method : InterceptMethod or str
        Root finder (:class:`InterceptMethod`; a plain string of a member's
        value is converted), default ``"newton"``.
    tol : float
        Relative tolerance on the residual (> 0; module docstring of
        :mod:`mpsensor.interception.unicycle`).
    turn_rule : TurnRule or str
        Turn selection (:class:`TurnRule`), default ``"shortest"``.

    Raises
    ------
    InvalidArgumentError
        For a value outside a vocabulary or a non-positive ``tol``.

    Examples
    --------
    >>> InterceptOptions(method="casadi").method is InterceptMethod.CASADI
    True
    """

    method: InterceptMethod = InterceptMethod.NEWTON
    tol: float = 1e-9
    turn_rule: TurnRule = TurnRule.SHORTEST

    def __post_init__(self) -> None:
        object.__setattr__(self, "method", check_choice("method", self.method, InterceptMethod))
        object.__setattr__(self, "tol", check_positive("tol", self.tol))
        object.__setattr__(self, "turn_rule", check_choice("turn_rule", self.turn_rule, TurnRule))


@dataclass(frozen=True)
class InterceptSolution:
    """Result of :func:`intercept` or :func:`intercept_holonomic`.

    Vectorized over ``P`` problems; every field is a scalar (``point`` of shape
    ``(2,)``) when all the inputs were single problems.  Fields of problems
    with status ``NO_SOLUTION`` are NaN (``turn`` is ``""``).  Not a
    :class:`~mpsensor.status.SolverResult`: ``status`` and ``message`` are
    arrays, one entry per problem; ``stats`` describes the whole call.

    Attributes
    ----------
    time : ndarray, shape (P,)
        Interception time :math:`t` from the start of the pursuit, s.
    point : ndarray, shape (P, 2)
        Interception point :math:`\\delta = \\tau_0 + t v_\\tau`, m.
    turn : ndarray of str, shape (P,)
        ``"L"`` or ``"R"``: the circle the pursuer turns on (``""`` for the
        holonomic pursuer, which does not turn).
    arc : ndarray, shape (P,)
        Turn angle swept, rad, in ``[0, 2 pi)`` (0 for the holonomic pursuer).
    path_length : ndarray, shape (P,)
        Length of the turn-then-straight path to ``point``, m.  It equals
        ``v_max * time`` up to ``residual``, and is shorter when
        ``exact_root`` is False (the pursuer arrives early).
    exact_root : ndarray of bool, shape (P,)
        True if the time equation has an exact root at ``time``; False when
        the equation jumps over 0 (erratum C2) and ``time`` is the earliest
        feasible time.
    residual : ndarray, shape (P,)
        :math:`|t V_{p,\\max} - \\ell(\\delta)|`, m.
    status : ndarray of Status, shape (P,)
        See :class:`~mpsensor.status.Status`.
    message : ndarray of str, shape (P,)
        What happened, per problem.
    stats : SolverStats
        Of the whole call: ``solver`` the method, ``iterations`` the most any
        problem took (0 where not counted: ``"bracket"``, ``"closed_form"``),
        ``wall_time`` in s.
    """

    time: NDArray[np.float64] | float
    point: NDArray[np.float64]
    turn: NDArray[np.str_] | str
    arc: NDArray[np.float64] | float
    path_length: NDArray[np.float64] | float
    exact_root: NDArray[np.bool_] | bool
    residual: NDArray[np.float64] | float
    status: NDArray[np.object_] | Status = field(kw_only=True)
    message: NDArray[np.object_] | str = field(kw_only=True)
    stats: SolverStats = field(default_factory=lambda: SolverStats("none"), kw_only=True)

    @property
    def ok(self) -> NDArray[np.bool_] | bool:
        """True where the status is ``OPTIMAL`` or ``OPTIMAL_INACCURATE``."""
        if isinstance(self.status, Status):
            return self.status.ok
        status = np.asarray(self.status, dtype=object)
        return (status == Status.OPTIMAL) | (status == Status.OPTIMAL_INACCURATE)


class TurnStraightPath(NamedTuple):
    """Turn-then-straight paths of :func:`turn_straight_path` (arrays of shape (P,) or (P, 2)).

    Attributes
    ----------
    length : ndarray, shape (P,)
        Path length :math:`r_t\\phi + \\lVert p_1 - \\delta\\rVert`, m.
    arc : ndarray, shape (P,)
        Turn angle swept, rad.
    turn : ndarray of str, shape (P,)
        ``"L"`` or ``"R"``.
    centre : ndarray, shape (P, 2)
        Centre of the turn circle, m.
    tangent_point : ndarray, shape (P, 2)
        :math:`p_1`, where the pursuer leaves the circle, m.
    final_heading : ndarray, shape (P,)
        Heading on the straight leg, rad, in ``(-pi, pi]``.
    """

    length: NDArray[np.float64]
    arc: NDArray[np.float64]
    turn: NDArray[np.str_]
    centre: NDArray[np.float64]
    tangent_point: NDArray[np.float64]
    final_heading: NDArray[np.float64]


STATUSES = np.empty(len(Status), dtype=object)
STATUSES[:] = list(Status)  # STATUSES[code] -> object array of Status, vectorized
CODE = {st: i for i, st in enumerate(Status)}


def status_array(n: int, status: Status) -> NDArray[np.object_]:
    """Object array of ``n`` Status members (``np.full`` would store plain str)."""
    out = np.empty(n, dtype=object)
    out[:] = [status] * n
    return out


def check_workspace(workspace: Any) -> Workspace | None:
    if workspace is not None:
        check_instance("workspace", workspace, Workspace, "mpsensor.scenario.Workspace or None")
    return workspace


def check_limits(name: str, a: NDArray, single: bool, *, positive: bool = False) -> None:
    """Refuse numbers beyond mpsensor's limits (:mod:`mpsensor.scenario.checks`).

    Every entry of ``a`` (rows of a ``(P, k)`` array, or a ``(P,)`` array)
    must have a magnitude ``<= MAX_MAGNITUDE``; with ``positive`` (speeds,
    turn rates: ``inf`` passes), every entry must be ``>= MIN_MAGNITUDE``.
    """
    big = np.abs(a) > MAX_MAGNITUDE
    if positive:
        big &= ~np.isinf(a)
    small = (a < MIN_MAGNITUDE) if positive else np.zeros(a.shape, dtype=bool)
    for bad, rule in (
        (big, f"must have a magnitude <= {MAX_MAGNITUDE:g} (limit of mpsensor)"),
        (small, f"must be >= {MIN_MAGNITUDE:g} (limit of mpsensor)"),
    ):
        rows = bad if bad.ndim == 1 else bad.any(axis=1)
        if rows.any():
            i = int(np.flatnonzero(rows)[0])
            value = a[i].tolist() if a.ndim == 2 else float(a[i])
            fail(name if single else f"{name}[{i}]", rule, value)


def problem_units(length: NDArray, speed: NDArray) -> tuple[NDArray, NDArray]:
    """Length and speed units of problems (m, m/s; shape (n,)): powers of 2.

    ``length`` and ``speed`` are each problem's size (its largest length and
    speed); within ``2**-UNIT_EXPONENT .. 2**UNIT_EXPONENT`` both units are 1
    (the problem is solved as given, bit for bit); else the powers of 2
    nearest them, so that the scaled problem has sizes near 1.  Scaling by
    powers of 2 is exact in binary floating point.
    """
    units = []
    for x in (length, speed):
        e = np.zeros(x.shape)
        pos = x > 0.0
        e[pos] = np.round(np.log2(x[pos]))
        units.append(e)
    normal = (np.abs(units[0]) <= UNIT_EXPONENT) & (np.abs(units[1]) <= UNIT_EXPONENT)
    return tuple(np.where(normal, 1.0, np.exp2(e)) for e in units)


def outside(points: NDArray, workspace: Workspace) -> NDArray:
    """Points more than ``1e-9 L`` outside ``S`` (:func:`~mpsensor.geometry.side_distances`)."""
    side = workspace.side
    return (side_distances(points, side) < -WORKSPACE_RTOL * side).any(axis=-1)


def package_solution(single: bool, stats: SolverStats, **fields: Any) -> InterceptSolution:
    if single:
        out = {}
        for key, value in fields.items():
            v = value[0]
            if key == "point":
                out[key] = np.array(v, dtype=float)
            elif key == "status":
                out[key] = v
            elif key == "exact_root":
                out[key] = bool(v)
            elif key in ("turn", "message"):
                out[key] = str(v)
            else:
                out[key] = float(v)
        return InterceptSolution(**out, stats=stats)
    for value in fields.values():
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
    return InterceptSolution(**fields, stats=stats)
