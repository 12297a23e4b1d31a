"""One status vocabulary for every solver of mpsensor (layer 0).

Each solver adapter (IPOPT, SQP, Clarabel, Newton, ...) translates its own
return codes into :class:`Status`, in the manner of cvxpy's per-solver
``STATUS_MAP``; results carry the status and the solver's message.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

__all__ = ["SolverStats", "Status"]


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
