"""``place --write-scenario`` then ``coverage`` and ``run`` of the written file (issue 24)."""

from __future__ import annotations

import re

import pytest

from mpsensor.cli import main
from mpsensor.cli.run import is_scenario2
from mpsensor.examples import path
from mpsensor.io import load_scenario


def _value(out: str, label: str) -> float:
    (line,) = [ln for ln in out.splitlines() if ln.startswith(label + " ")]
    return float(line.split()[1])


@pytest.fixture
def placed(tmp_path, capsys):
    out = tmp_path / "out.toml"
    argv = ["place", "--example", "scenario2", "--method", "lloyd", "--write-scenario", str(out)]
    assert main(argv) == 0
    text = capsys.readouterr().out
    value = float(re.search(r"positions \(lloyd, P_S\^2 = ([0-9.]+)\)", text)[1])
    return out, value


def test_coverage_of_a_placed_file_reports_the_placed_k(placed, capsys):
    out, value = placed
    assert main(["coverage", str(out)]) == 0
    text = capsys.readouterr().out
    assert _value(text, "P_S^2") == pytest.approx(value, abs=6e-6)  # place prints 5 decimals
    assert _value(text, "P_S^3") < value  # k = 3 still reported, and smaller
    header = out.read_text().splitlines()[0]
    assert header.startswith("# sensors placed by mpsensor place (lloyd) for P_S^2 = ")
    assert f"check: mpsensor coverage {out}" in header


def test_an_explicit_k_is_the_only_k_printed(capsys):
    assert main(["coverage", "--example", "scenario2", "--k", "3"]) == 0
    assert "P_S^2" not in capsys.readouterr().out


def test_a_placed_scenario2_is_not_compared_with_table_5_1(placed, tmp_path, capsys):
    out, _ = placed
    placed_scenario = load_scenario(out)
    assert placed_scenario.name == "scenario2_placed" and not is_scenario2(placed_scenario)
    assert is_scenario2(load_scenario(path("scenario2")))
    # an old placed file that kept the name: the sensors moved, so no comparison either
    renamed = placed_scenario.replace(name="scenario2")
    assert not is_scenario2(renamed)
    assert (
        main(["run", str(out), "--t-max", "2", "--no-figures", "--out", str(tmp_path / "r")]) == 0
    )
    text = capsys.readouterr().out
    assert "Table 5.1" not in text and "rows match" not in text


def test_a_file_placement_better_than_every_method_is_said(tmp_path, capsys):
    """Scenario 2's own sensors (P_S^2 = 0.20101) beat the lattice (0.19033): a
    warning says so; the method asked for is what is written."""
    out = tmp_path / "lattice.toml"
    argv = ["place", "--example", "scenario2", "--method", "lattice", "--write-scenario", str(out)]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert (
        "the scenario file's own placement scores higher than every method "
        "(P_S^2 = 0.201008 vs 0.190326 by lattice); --write-scenario writes lattice's, as asked"
    ) in err
    assert "(lattice)" in out.read_text().splitlines()[0]


def test_an_infeasible_file_placement_is_marked(tmp_path, capsys):
    """large.toml's layout puts platforms over the boundary (4.9 m): its P_S^2 = 1 is
    shown with the violation, and no warning calls it better."""
    out = tmp_path / "large.toml"
    argv = ["place", "--example", "large", "--method", "lattice", "--write-scenario", str(out)]
    assert main(argv) == 0
    captured = capsys.readouterr()
    (row,) = [ln for ln in captured.out.splitlines() if ln.startswith("(scenario file)")]
    assert "violates 4.9 m (box)" in row  # and which constraint
    assert "scores higher" not in captured.err
    assert "(lattice)" in out.read_text().splitlines()[0]


def test_a_construction_reads_done_without_a_surrogate(capsys):
    """lattice builds a placement, optimizes nothing: ``done`` and ``-`` in the table,
    ``optimal`` kept in the JSON (the API's status)."""
    assert main(["place", "--example", "scenario2", "--method", "lattice"]) == 0
    (row,) = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("lattice ")]
    assert row.split()[2:4] == ["-", "done"]


def test_the_file_placements_broken_constraint_is_named(capsys):
    """Scenario 2's own layout overlaps two disks by 1.8 mm: with
    ``--separation disjoint`` its row says which constraint it breaks."""
    argv = ["place", "--example", "scenario2", "--method", "lloyd", "--separation", "disjoint"]
    assert main(argv) == 0
    (row,) = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("(scenario file)")]
    assert "violates 0.00184 m (separation)" in row
