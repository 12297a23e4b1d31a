"""Exit statuses (issue 25): one rule for every command (``mpsensor.cli.main``).

0 a result, 2 bad input or work above the budget, 3 a negative result (no
feasible placement, every game failed, a replay differs), 1 the operating
system, 130 Ctrl-C.  A placement without a feasible answer used to exit 1, the
status documented for an operating-system failure."""

from __future__ import annotations

import json

import pytest
from conftest import ROOT

from mpsensor.cli import EXIT_FAILURE, EXIT_NEGATIVE, EXIT_USAGE, main
from mpsensor.cli._common import EXIT_INTERRUPTED
from mpsensor.cli.parser import main as parser_main

GOOD = ROOT / "tests" / "data" / "good_minimal.toml"
SC2 = ROOT / "problems" / "scenario2.toml"


def test_the_statuses_are_distinct_and_documented():
    codes = (0, EXIT_FAILURE, EXIT_USAGE, EXIT_NEGATIVE, EXIT_INTERRUPTED)
    assert codes == (0, 1, 2, 3, 130)
    doc = parser_main.__doc__
    for code in ("- 0:", "- 2 (", "- 3 (", "- 1 (", "- 130 ("):
        assert code in doc
    for command in ("place", "sweep", "replay", "coverage", "decompose", "run"):
        assert f"``{command}``" in doc


def test_no_feasible_placement_is_exit_3_not_an_os_failure(tmp_path, capsys):
    # the boundary layout of good_minimal.toml puts a square platform 0.25 m into
    # the boundary: infeasible (the table says so); a campaign case exited 1 here
    out, js = tmp_path / "w.toml", tmp_path / "p.json"
    argv = ["place", str(GOOD), "--method", "boundary", "--quiet"]
    assert main([*argv, "--json", str(js), "--write-scenario", str(out)]) == EXIT_NEGATIVE
    captured = capsys.readouterr()
    assert "infeasible" in captured.out  # the status column says why
    errors = [line for line in captured.err.splitlines() if ": error: " in line]
    assert errors == [
        "mpsensor place: error: no feasible placement: the status of each method above "
        "says why; --write-scenario not written"
    ]
    assert not out.exists()
    assert json.loads(js.read_text())["results"]["boundary"]["status"] == "infeasible"
    # without --write-scenario the same negative result, the same status
    assert main(argv) == EXIT_NEGATIVE


def test_one_feasible_method_is_a_result(tmp_path, capsys):
    out = tmp_path / "w.toml"
    argv = ["place", str(GOOD), "--method", "boundary", "--method", "lloyd", "--quiet"]
    assert main([*argv, "--write-scenario", str(out)]) == 0
    assert out.exists() and "(lloyd)" in out.read_text().splitlines()[0]
    assert ": error: " not in capsys.readouterr().err


def test_maxiter_flag(tmp_path, capsys):
    js = tmp_path / "p.json"
    argv = ["place", str(SC2), "--method", "differential_evolution", "--quiet", "--json", str(js)]
    assert main([*argv, "--maxiter", "1"]) == 0
    stats = json.loads(js.read_text())["results"]["differential_evolution"]["stats"]
    assert stats["iterations"] == 1  # one generation, not scipy's 200
    capsys.readouterr()
    assert main([*argv, "--maxiter", "-1"]) == EXIT_USAGE
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["mpsensor place: error: --maxiter: must be >= 0, got -1"]


@pytest.mark.parametrize("method", ["differential_evolution", "all"])
def test_differential_evolution_above_the_budget_is_refused_before_any_method(method, capsys):
    """``place problems/large.toml --method differential_evolution``: no answer in
    60 s in the last campaign (N = 50: 201 x 1,500 members x 400 intercepts)."""
    import time

    t0 = time.process_time()  # CPU time, the same at any load (DE would take minutes of it)
    code = main(["place", str(ROOT / "problems" / "large.toml"), "--method", method, "--quiet"])
    assert code == EXIT_USAGE and time.process_time() - t0 < 5.0
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("mpsensor place: error: maxiter: implies 8.53e+08")
    assert "--maxiter" in err[0] and "MPSENSOR_WORK_BUDGET" in err[0]
    assert captured.out == ""  # refused before any method ran


def test_maxiter_above_the_budget_names_the_flag(capsys):
    # scenario2: 301 x 150 members x 800 intercepts x sqrt(5) = 8.08e7 > 5.5e7
    argv = ["place", str(SC2), "--method", "differential_evolution", "--maxiter", "300"]
    assert main([*argv, "--quiet"]) == EXIT_USAGE
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("mpsensor place: error: --maxiter: implies 8.08e+07")
    assert err[0].endswith("got 300")
