"""The one status vocabulary: CasADi nlpsol outcomes mapped to Status."""

from __future__ import annotations

import pytest

from mpsensor.status import Status, from_nlpsol


@pytest.mark.parametrize(
    "solver, stats, expected",
    [
        ("ipopt", {"return_status": "Solve_Succeeded"}, Status.OPTIMAL),
        ("ipopt", {"return_status": "Solved_To_Acceptable_Level"}, Status.OPTIMAL_INACCURATE),
        ("ipopt", {"return_status": "Maximum_Iterations_Exceeded"}, Status.LIMIT_REACHED),
        ("ipopt", {"return_status": "Infeasible_Problem_Detected"}, Status.INFEASIBLE),
        ("ipopt", {"return_status": "Restoration_Failed"}, Status.SOLVER_ERROR),
        ("ipopt", {"return_status": "something new"}, Status.SOLVER_ERROR),
        ("sqp", {"return_status": "Solve_Succeeded", "success": True}, Status.OPTIMAL),
        ("sqp", {"return_status": "Maximum_Iterations_Exceeded"}, Status.LIMIT_REACHED),
        ("sqp", {"return_status": "Search_Direction_Becomes_Too_Small"}, Status.OPTIMAL_INACCURATE),
        ("sqp", {"return_status": "QP infeasible"}, Status.INFEASIBLE),
        ("sqp", {}, Status.SOLVER_ERROR),
    ],
)
def test_from_nlpsol(solver, stats, expected):
    assert from_nlpsol(solver, stats) is expected
    assert expected.ok == (expected in (Status.OPTIMAL, Status.OPTIMAL_INACCURATE))


def test_status_prints_as_its_value():
    for s in Status:
        assert str(s) == f"{s}" == s.value
