"""First-day leftovers (issue 24, session 29): ``run`` names the files of an
earlier run left in its folder, ``place`` says how N sensors are placed and
what ``limit_reached`` means, and ``place``'s and ``sweep``'s errors name
their flags."""

from __future__ import annotations

import functools
import re
import tomllib

import pytest
from conftest import ROOT

import mpsensor.placement
from mpsensor.cli import main
from mpsensor.cli.run import stale_outputs
from mpsensor.io import load_scenario

SC2 = str(ROOT / "problems" / "scenario2.toml")
GUIDE = ROOT / "docs" / "guide" / "placement.rst"
CLI_DOC = ROOT / "docs" / "cli.rst"
SHORT = ["--t-max", "2", "--quiet"]


def _warnings(err: str) -> list[str]:
    return [x for x in err.splitlines() if x.startswith("mpsensor run: warning: ")]


# --------------------------------------------------------------------------
# 1. run: an earlier run's files in --out are named, never deleted


def test_a_run_names_the_earlier_runs_files_it_did_not_rewrite(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "runs" / "scenario2"
    argv = ["run", SC2, "--out", "runs/scenario2", "--no-figures", *SHORT]
    assert main([*argv, "--html"]) == 0
    planted = {"game_1_placement.png": b"png", "game.gif": b"gif", "notes.txt": b"mine"}
    for name, data in planted.items():
        (out / name).write_bytes(data)
    capsys.readouterr()
    assert main(argv) == 0
    warned = _warnings(capsys.readouterr().err)
    assert warned == [
        "mpsensor run: warning: runs/scenario2 also holds files of an earlier run: game.gif, "
        "game_1_placement.png, replay.html (not rewritten)"
    ]
    for name, data in planted.items():  # the user's files are kept as they were
        assert (out / name).read_bytes() == data
    assert (out / "replay.html").is_file()


def test_a_run_that_rewrites_every_file_warns_of_nothing(tmp_path, capsys):
    argv = ["run", SC2, "--out", str(tmp_path), "--no-figures", "--html", *SHORT]
    assert main(argv) == 0
    assert main(argv) == 0
    assert _warnings(capsys.readouterr().err) == []


def test_stale_outputs_lists_only_run_outputs_not_written(tmp_path):
    for name in ["events.csv", "summary.json", "game_6_final.png", "game.gif", "other.png"]:
        (tmp_path / name).write_text("x")
    (tmp_path / "replay.html").mkdir()  # not a file: not one of ours
    written = [tmp_path / "events.csv", tmp_path / "summary.json"]
    assert stale_outputs(tmp_path, written) == ["game.gif", "game_6_final.png"]
    assert stale_outputs(tmp_path, [*written, tmp_path / "game.gif"]) == ["game_6_final.png"]


# --------------------------------------------------------------------------
# 2. place: how N sensors are placed


def test_place_help_says_it_places_the_files_sensors(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["place", "--help"])
    assert exit_.value.code == 0
    text = " ".join(capsys.readouterr().out.split())  # argparse wraps the lines
    assert "places the scenario's [[sensors]] (their number and radii come from the file)" in text


def test_the_guides_n_sensor_file_places_its_sensors(tmp_path, capsys):
    guide = GUIDE.read_text(encoding="utf-8")
    section = guide.split("Placing N sensors\n-----------------\n", 1)[1]
    block = section.split(".. code-block:: toml\n", 1)[1].split("\n\n``mpsensor place", 1)[0]
    text = "\n".join(line.removeprefix("   ") for line in block.splitlines())
    src = tmp_path / "four.toml"
    src.write_text(text, encoding="utf-8")
    placed = tmp_path / "four_placed.toml"
    argv = ["place", str(src), "--method", "lloyd", "--write-scenario", str(placed), "-q"]
    assert main(argv) == 0
    assert "placement of 4 sensors, four" in capsys.readouterr().out
    before, after = load_scenario(src), load_scenario(placed)
    assert after.n_sensors == 4
    assert list(after.radii) == list(before.radii) == [1.5, 1.25, 1.0, 1.0]
    assert after.positions.tolist() != before.positions.tolist()


def test_the_cli_pages_snippet_is_two_sensors():
    page = CLI_DOC.read_text(encoding="utf-8")
    block = page.split("To place N sensors, list N entries, e.g. ::\n\n", 1)[1].split("\n\n")[0]
    data = tomllib.loads("\n".join(x.removeprefix("   ") for x in block.splitlines()))
    assert [s["radius"] for s in data["sensors"]] == [1.5, 1]


# --------------------------------------------------------------------------
# 3. place: limit_reached stays the status, the warning says what it means


def test_limit_reached_keeps_its_status_and_the_warning_says_usable(monkeypatch, capsys):
    one_iteration = functools.partial(mpsensor.placement.solve_placement, options={"max_iter": 1})
    monkeypatch.setattr(mpsensor.placement, "solve_placement", one_iteration)
    argv = ["place", SC2, "--separation", "disjoint", "--starts", "1", "-q"]
    assert main(argv) == 0
    captured = capsys.readouterr()
    row = next(x for x in captured.out.splitlines() if x.startswith("ipopt "))
    assert row.split()[3] == "limit_reached"  # the solver's status, unchanged
    warned = [x for x in captured.err.splitlines() if "warning: ipopt:" in x]
    assert len(warned) == 1
    line = warned[0]
    assert re.search(
        r"warning: ipopt: start \S+ stopped at its iteration limit; the exact refinement then "
        r"reached a certified local maximum \(\d\.\d{6} -> \d\.\d{6}\): the placement is usable",
        line,
    ), line
    assert "Maximum_Iterations_Exceeded" in line  # the solver's own words, after the verdict
    lo, hi = map(float, re.search(r"\((\d\.\d+) -> (\d\.\d+)\)", line).groups())
    assert lo <= hi
    assert f"{float(row.split()[1]):.5f}" == f"{hi:.5f}"  # the table's P_S^2 is the refined one


# --------------------------------------------------------------------------
# 4. place's and sweep's errors name the flag


@pytest.mark.parametrize(
    "args, message",
    [
        (["place", SC2, "--k", "0"], "--k: must be >= 1, got 0"),
        (["place", SC2, "--k", "99"], "--k: must be <= the number of sensors (N=5), got 99"),
        (["place", SC2, "--starts", "0"], "--starts: must be >= 1, got 0"),
        (["place", SC2, "--method", "ipopt", "--starts", "-1"], "--starts: must be >= 1"),
        (["place", SC2, "--separation", "-1"], "--separation: must be >= 0, got -1.0"),
        (["place", SC2, "--separation", "nan"], "--separation: must be finite, got nan"),
        (["place", SC2, "--separation", "near"], "--separation: must be a distance in metres"),
        (["place", SC2, "--seed", "-1"], "--seed: must be >= 0"),
        (["sweep", "--example", "smoke", "--workers", "0"], "--workers: must be >= 1, got 0"),
        (["sweep", "--example", "smoke", "--workers", "-2"], "--workers: must be >= 1, got -2"),
    ],
)
def test_place_and_sweep_errors_name_the_flag(args, message, tmp_path, capsys):
    if args[0] == "sweep":
        args = [*args, "--out", str(tmp_path / "x.jsonl")]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    assert err.startswith(f"mpsensor {args[0]}: error: {message}"), err
    assert not (tmp_path / "x.jsonl").exists()
