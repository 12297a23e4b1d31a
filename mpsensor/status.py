"""One status vocabulary for every solver of mpsensor, and every adapter (layer 0).

Each solver's own return codes are translated into :class:`Status` here and
nowhere else, one adapter per solver (``from_nlpsol``, ``from_cvxpy``,
``from_rootfinder``, ``from_scipy``), in the manner of cvxpy's per-solver
``STATUS_MAP``.  An adapter reports what the solver said; a caller that
verifies the answer independently may only *downgrade* it.  Result records
share one core, :class:`SolverResult` (``status``, ``message``, ``stats``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from mpsensor._interrupt import check as check_interrupt

__all__ = [
    "CVXPY_STATUS_MAP",
    "IPOPT_STATUS_MAP",
    "SolverResult",
    "SolverStats",
    "Status",
    "from_cvxpy",
    "from_nlpsol",
    "from_rootfinder",
    "from_scipy",
]


class Status(StrEnum):
    """Outcome of a numerical solve.

    ``OPTIMAL`` and ``OPTIMAL_INACCURATE`` are the only statuses whose result
    may be used as a solution without further checks; the others come with
    the best point found (if any) and a message.
    """

    OPTIMAL = "optimal"
    OPTIMAL_INACCURATE = "optimal_inaccurate"
    INFEASIBLE = "infeasible"
    LIMIT_REACHED = "limit_reached"
    SOLVER_ERROR = "solver_error"
    NO_SOLUTION = "no_solution"

    @property
    def ok(self) -> bool:
        """True for ``OPTIMAL`` and ``OPTIMAL_INACCURATE``."""
        return self in (Status.OPTIMAL, Status.OPTIMAL_INACCURATE)


@dataclass(frozen=True)
class SolverStats:
    """Statistics of one solve.

    Attributes
    ----------
    solver : str
        Name of the solver (``"ipopt"``, ``"clarabel"``, ``"sweep"``, ...).
    iterations : int
        Iterations (or function evaluations, where that is what the solver
        counts); 0 when not applicable.
    wall_time : float
        Wall-clock time in seconds.
    extra : dict
        Solver-specific figures (starts tried, restoration phases, ...).
    """

    solver: str
    iterations: int = 0
    wall_time: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, kw_only=True)
class SolverResult:
    """The core every result record of mpsensor shares.

    Subclasses are frozen dataclasses that add their own fields; these three
    are keyword-only, so they come last in a subclass's signature.

    Attributes
    ----------
    status : Status
    message : str
        The solver's own text and any notes, for a person.
    stats : SolverStats
    """

    status: Status
    message: str = ""
    stats: SolverStats = field(default_factory=lambda: SolverStats("none"))

    @property
    def ok(self) -> bool:
        """``status.ok``: the result may be used as a solution."""
        return self.status.ok


#: IPOPT ``return_status`` -> Status.
IPOPT_STATUS_MAP: dict[str, Status] = {
    "Solve_Succeeded": Status.OPTIMAL,
    "Solved_To_Acceptable_Level": Status.OPTIMAL_INACCURATE,
    "Feasible_Point_Found": Status.OPTIMAL_INACCURATE,
    "Maximum_Iterations_Exceeded": Status.LIMIT_REACHED,
    "Maximum_CpuTime_Exceeded": Status.LIMIT_REACHED,
    "Maximum_WallTime_Exceeded": Status.LIMIT_REACHED,
    "Infeasible_Problem_Detected": Status.INFEASIBLE,
    "Restoration_Failed": Status.SOLVER_ERROR,
    "Search_Direction_Becomes_Too_Small": Status.OPTIMAL_INACCURATE,
    "Diverging_Iterates": Status.SOLVER_ERROR,
    "Error_In_Step_Computation": Status.SOLVER_ERROR,
    "Invalid_Number_Detected": Status.SOLVER_ERROR,
    "Not_Enough_Degrees_Of_Freedom": Status.SOLVER_ERROR,
    "Invalid_Option": Status.SOLVER_ERROR,
    "Internal_Error": Status.SOLVER_ERROR,
}


def _from_text(text: str) -> Status:
    """A solver's free-text status (plugins without a table of their own)."""
    low = text.lower().replace("_", " ")
    if "iteration" in low or "max iter" in low or "limit" in low:
        return Status.LIMIT_REACHED
    if "infeasib" in low:
        return Status.INFEASIBLE
    if "too small" in low or "acceptable" in low:
        return Status.OPTIMAL_INACCURATE
    return Status.SOLVER_ERROR


def from_nlpsol(solver: str, stats: Mapping[str, Any]) -> Status:
    """One :class:`Status` from the ``stats()`` of a CasADi ``nlpsol``.

    Parameters
    ----------
    solver : str
        ``"ipopt"`` (its ``return_status`` strings are mapped one by one,
        :data:`IPOPT_STATUS_MAP`) or another nlpsol plugin such as
        ``"sqp"`` (``success`` flag, then the text: iteration limits,
        infeasibility, a too small step).
    stats : Mapping
        ``solver.stats()``.

    Examples
    --------
    >>> from_nlpsol("ipopt", {"return_status": "Solve_Succeeded"})
    <Status.OPTIMAL: 'optimal'>
    """
    check_interrupt()  # a Ctrl-C that CasADi caught inside the solve
    text = str(stats.get("return_status", ""))
    if solver == "ipopt":
        return IPOPT_STATUS_MAP.get(text, Status.SOLVER_ERROR)
    if stats.get("success"):
        return Status.OPTIMAL
    return _from_text(text)


#: cvxpy status string -> Status (cvxpy's own names, ``cvxpy.settings``).
CVXPY_STATUS_MAP: dict[str, Status] = {
    "optimal": Status.OPTIMAL,
    "optimal_inaccurate": Status.OPTIMAL_INACCURATE,
    "infeasible": Status.INFEASIBLE,
    "infeasible_inaccurate": Status.INFEASIBLE,
    "unbounded": Status.SOLVER_ERROR,
    "unbounded_inaccurate": Status.SOLVER_ERROR,
    "infeasible_or_unbounded": Status.SOLVER_ERROR,
    "user_limit": Status.LIMIT_REACHED,
    "solver_error": Status.SOLVER_ERROR,
}


def from_cvxpy(status: str | None) -> Status:
    """One :class:`Status` from a cvxpy ``problem.status`` (:data:`CVXPY_STATUS_MAP`).

    ``None`` (the problem was never solved) and unknown strings are
    ``SOLVER_ERROR``.  A problem that cannot be infeasible by construction
    (an unconstrained fit) and is reported infeasible still gets
    ``INFEASIBLE``: the caller decides what that means, the map does not.

    Examples
    --------
    >>> from_cvxpy("optimal_inaccurate")
    <Status.OPTIMAL_INACCURATE: 'optimal_inaccurate'>
    """
    return CVXPY_STATUS_MAP.get(str(status), Status.SOLVER_ERROR)


def from_rootfinder(stats: Mapping[str, Any]) -> Status:
    """One :class:`Status` from the ``stats()`` of a CasADi ``rootfinder``.

    ``success`` -> ``OPTIMAL``; a ``return_status`` naming the iteration
    limit (``"max_iteration_reached"``) -> ``LIMIT_REACHED``; anything else
    ``SOLVER_ERROR``.
    """
    check_interrupt()  # a Ctrl-C that CasADi caught inside the solve
    if stats.get("success", False):
        return Status.OPTIMAL
    text = str(stats.get("return_status", "")).lower()
    if "max_iter" in text or "iteration" in text:
        return Status.LIMIT_REACHED
    return Status.SOLVER_ERROR


def from_scipy(result: Any) -> Status:
    """One :class:`Status` from a :class:`scipy.optimize.OptimizeResult`.

    ``success`` -> ``OPTIMAL``; a message naming an iteration or evaluation
    limit (``maxiter``, ``maxfev``) or a stop requested by the caller's
    ``callback`` (a budget) -> ``LIMIT_REACHED``; otherwise the text decides
    as for nlpsol plugins (infeasibility, tolerances), else ``SOLVER_ERROR``.
    """
    if bool(getattr(result, "success", False)):
        return Status.OPTIMAL
    text = str(getattr(result, "message", ""))
    low = text.lower()
    if "maximum" in low or "maxiter" in low or "maxfev" in low or "exceeded" in low:
        return Status.LIMIT_REACHED
    if "callback" in low:  # "callback function requested stop early", "`callback` raised ..."
        return Status.LIMIT_REACHED
    return _from_text(text)
