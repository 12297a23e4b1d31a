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
