"""The placement bar says what its last step is: the refinement, not a start.

``solve_placement``'s NLP methods report ``progress(done, total)`` with
``total`` = starts + 1, the last step being the exploitation and exact
refinement of the best starts (``mpsensor.placement.multistart``).
"""

from __future__ import annotations

import itertools

import pytest

import mpsensor.cli._progress as progress_module
import mpsensor.placement
from mpsensor.cli import main
from mpsensor.cli import place as place_cli


def test_the_labels_name_the_start_then_the_refinement():
    labels = [place_cli._progress_label("ipopt", done, 4) for done in range(5)]
    assert labels == [
        "placing (ipopt): start 1 of 3, then the refinement",
        "placing (ipopt): start 2 of 3, then the refinement",
        "placing (ipopt): start 3 of 3, then the refinement",
        "placing (ipopt): refining the best start",
        "placing (ipopt): 3 starts and the refinement",
    ]
    assert place_cli._progress_label("greedy", 2, 5) == "placing (greedy)"


@pytest.mark.parametrize(
    ("method", "unit"),
    [("sqp", "steps"), ("greedy", "sensors"), ("differential_evolution", "generations")],
)
def test_the_plain_lines_carry_the_label_and_unit(monkeypatch, capsys, method, unit):
    """``mpsensor place`` off a terminal, with a stand-in solver reporting 3 of 3
    steps and a clock that moves 10 s per reading (so every line is shown)."""
    clock = itertools.count(0.0, 10.0)
    monkeypatch.setattr(place_cli.time, "monotonic", lambda: next(clock))  # the time module
    monkeypatch.setattr(progress_module, "PLAIN_INTERVAL", 0.0)
    real = mpsensor.placement.solve_placement

    def fake(problem, *, method, progress, **kw):
        for done in (1, 2, 3):
            progress(done, 3)
        return real(problem, method="lattice")

    monkeypatch.setattr(mpsensor.placement, "solve_placement", fake)
    assert main(["place", "--example", "scenario2", "--method", method]) == 0
    lines = [ln for ln in capsys.readouterr().err.splitlines() if "placing" in ln]
    if method == "sqp":
        assert lines[0].startswith(
            "mpsensor place: placing (sqp): start 2 of 2, then the refinement: 33% (1/3 steps)"
        )
        assert lines[1].startswith(
            "mpsensor place: placing (sqp): refining the best start: 67% (2/3 steps)"
        )
        assert lines[2].startswith(
            "mpsensor place: placing (sqp): 2 starts and the refinement: 100% (3/3 steps)"
        )
    else:
        assert lines[0].startswith(f"mpsensor place: placing ({method}): 33% (1/3 {unit})")
