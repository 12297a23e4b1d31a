"""One status vocabulary for every solver of mpsensor (layer 0).

Each solver adapter (IPOPT, SQP, Clarabel, Newton, ...) translates its own
return codes into :class:`Status`, in the manner of cvxpy's per-solver
``STATUS_MAP``; results carry the status and the solver's message.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

__all__ = ["SolverStats", "Status", "from_nlpsol"]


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

    def __str__(self) -> str:
        return self.value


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


_IPOPT_STATUS = {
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


def from_nlpsol(solver: str, stats: dict[str, Any]) -> Status:
    """One :class:`Status` from the ``stats()`` of a CasADi ``nlpsol``.

    Parameters
    ----------
    solver : str
        ``"ipopt"`` (its ``return_status`` strings are mapped one by one) or
        another nlpsol plugin such as ``"sqp"`` (``success`` flag, then the
        text: iteration limits, infeasibility, a too small step).
    stats : dict
        ``solver.stats()``.
    """
    text = str(stats.get("return_status", ""))
    if solver == "ipopt":
        return _IPOPT_STATUS.get(text, Status.SOLVER_ERROR)
    if stats.get("success"):
        return Status.OPTIMAL
    low = text.lower().replace("_", " ")
    if "iteration" in low or "max iter" in low or "limit" in low:
        return Status.LIMIT_REACHED
    if "infeasib" in low:
        return Status.INFEASIBLE
    if "too small" in low or "acceptable" in low:
        return Status.OPTIMAL_INACCURATE
    return Status.SOLVER_ERROR
