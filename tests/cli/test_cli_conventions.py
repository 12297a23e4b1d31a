"""Conventions every ``mpsensor`` subcommand shares (issue 15, issue 13's audit).

Each case goes through :func:`mpsensor.cli.main`: unknown options show the
subcommand's usage; ``--quiet``/``--verbose`` through logging; missing or
empty inputs and unwritable outputs are exit status 2 with one line, checked
before any work starts; the default run folder stays in the working
directory; sensors and targets are numbered from 1 in printed tables.
"""

from __future__ import annotations

import json
import re
import warnings
from pathlib import Path

import pytest
from conftest import ROOT
from guards import forbid_work

import mpsensor.sim.engine  # noqa: F401  (loaded before any test patches its imports)
import mpsensor.sweep.reporting  # noqa: F401
import mpsensor.sweep.run  # noqa: F401
from mpsensor import bounds
from mpsensor.cli import (
    PathKind,
    build_parser,
    check_output_path,
    default_run_dir,
    main,
    safe_folder_name,
)
from mpsensor.cli.bounds import ring_rows
from mpsensor.errors import InvalidArgumentError

SC2 = str(ROOT / "problems" / "scenario2.toml")
SMOKE = str(ROOT / "problems" / "sweeps" / "smoke.toml")
BOUNDS = "--L 10 --r 1 --k 3 --M 2 --vt-min 0.3 --vt-mean 0.4 --vp-mean 0.8 --vp-max 1".split()

#: A valid call of every subcommand (output paths filled in by the tests).
VALID = {
    "coverage": [SC2],
    "bounds": BOUNDS,
    "place": [SC2, "--method", "lloyd"],
    "decompose": [SC2],
    "run": [SC2, "--no-figures"],
    "sweep": [SMOKE, "--out", "out.jsonl"],
    "report": ["results.jsonl", "--out", "rep"],
    "replay": ["results.jsonl"],
}
#: Subcommand -> its input argument (the position of the file in VALID).
INPUTS = {
    "coverage": "scenario",
    "place": "scenario",
    "decompose": "scenario",
    "run": "scenario",
    "sweep": "spec",
    "report": "results",
    "replay": "records",
}


def _commands() -> list[str]:
    sub = build_parser()._subparsers._group_actions[0]
    return sorted(sub.choices)


def _one_line_error(err: str, command: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"mpsensor {command}: error: "), err
    assert "Traceback" not in err
    return lines[0]


def test_every_command_is_covered_by_these_tests():
    assert set(VALID) == set(_commands())


# --------------------------------------------------------------------------
# unknown options, --quiet and --verbose


@pytest.mark.parametrize("command", sorted(VALID))
def test_unknown_option_shows_the_subcommands_usage(command, capsys):
    with pytest.raises(SystemExit) as exc:
        main([command, *VALID[command], "--no-such-flag"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith(f"usage: mpsensor {command} ")
    assert f"mpsensor {command}: error: unrecognized arguments: --no-such-flag" in err


@pytest.mark.parametrize("command", sorted(VALID))
def test_quiet_and_verbose_on_every_command(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    out = capsys.readouterr().out
    assert "-q, --quiet" in out and "-v, --verbose" in out
    with pytest.raises(SystemExit) as exc:
        main([command, *VALID[command], "-q", "-v"])
    assert exc.value.code == 2
    assert "not allowed with argument" in capsys.readouterr().err


def test_notes_go_to_stderr_through_logging_quiet_hides_them(tmp_path, capsys):
    js = tmp_path / "d.json"
    assert main(["decompose", SC2, "--json", str(js)]) == 0
    captured = capsys.readouterr()
    assert captured.err == f"mpsensor decompose: wrote {js}\n"
    assert "cells" in captured.out  # the results stay on stdout
    assert main(["decompose", SC2, "--json", str(js), "--quiet"]) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and "cells" in captured.out


def test_verbose_adds_debug_notes_and_the_errors_traceback(capsys):
    assert main(["bounds", *BOUNDS, "-v"]) == 0
    assert "mpsensor bounds: mpsensor 0.1.0, Python" in capsys.readouterr().err
    assert main(["bounds", *BOUNDS[:2], "--r", "-1", *BOUNDS[4:], "--verbose"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" in err and err.rstrip().endswith("--r: must be > 0, got -1.0")
    assert main(["bounds", *BOUNDS[:2], "--r", "-1", *BOUNDS[4:]]) == 2
    assert "Traceback" not in capsys.readouterr().err


def test_python_warnings_are_one_line_on_stderr_even_when_quiet(monkeypatch, capsys):
    import mpsensor.coverage

    real = mpsensor.coverage.coverage_report

    def warns(*args, **kwargs):
        warnings.warn("the sky is falling", UserWarning, stacklevel=2)
        return real(*args, **kwargs)

    monkeypatch.setattr(mpsensor.coverage, "coverage_report", warns)
    assert main(["coverage", SC2, "--quiet"]) == 0
    assert capsys.readouterr().err == "mpsensor coverage: warning: the sky is falling\n"


def test_main_leaves_logging_as_it_found_it(capsys):
    import logging

    logger = logging.getLogger("mpsensor")
    before = (list(logger.handlers), logger.level, logger.propagate)
    main(["bounds", *BOUNDS, "-v"])
    assert (list(logger.handlers), logger.level, logger.propagate) == before


# --------------------------------------------------------------------------
# input files: missing, empty, a folder -> exit 2, one line


@pytest.mark.parametrize("command", sorted(INPUTS))
@pytest.mark.parametrize("case", ["missing", "empty", "folder"])
def test_bad_input_file_is_exit_2_with_one_line(command, case, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    bad = tmp_path / "input.toml"
    if case == "empty":
        bad.write_text("")
    elif case == "folder":
        bad.mkdir()
    args = [command, str(bad), *VALID[command][1:]]
    assert main(args) == 2
    line = _one_line_error(capsys.readouterr().err, command)
    rule = {
        "missing": "must be an existing file (no such file)",
        "empty": "must not be an empty file",
        "folder": "must be a file, not a folder",
    }[case]
    assert line == f"mpsensor {command}: error: {INPUTS[command]}: {rule}, got {str(bad)!r}"
    assert sorted(p.name for p in tmp_path.iterdir()) == (
        ["input.toml"] if case != "missing" else []
    )


def test_report_on_a_missing_file_is_exit_2(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["report", "nope.jsonl", "--out", "rep"]) == 2
    line = _one_line_error(capsys.readouterr().err, "report")
    assert "results: must be an existing file (no such file), got 'nope.jsonl'" in line
    assert list(tmp_path.iterdir()) == []  # no report folder made


# --------------------------------------------------------------------------
# output paths: checked before any work, exit 2, one line


@pytest.mark.parametrize(
    "args, rule",
    [
        (["coverage", SC2, "--json", "{tmp}"], "--json: must be a file, not a folder"),
        (["bounds", *BOUNDS, "--json", "{tmp}/"], "--json: must be a file, not a folder"),
        (["place", SC2, "--plot", "/unwritable/x.png"], "--plot: must be in an existing folder"),
        (["place", SC2, "--plot", "{tmp}/x.nope"], "--plot: must end in a figure format"),
        (["decompose", SC2, "--plot", "{tmp}/x"], "--plot: must end in a figure format"),
        (["decompose", SC2, "--json", "{tmp}/a.json", "--plot", "{tmp}/a.json"], "--plot: must"),
        (["run", SC2, "--out", "{tmp}/existing_file"], "--out: must be a folder, not an existing"),
        (["run", SC2, "--out", "{tmp}/existing_file/x"], "is not a folder"),
        (["sweep", SMOKE, "--out", "{tmp}"], "--out: must be a file, not a folder"),
        (["coverage", SC2, "--json", SC2], "--json: must not overwrite the input file"),
        (["report", "{tmp}/existing_file", "--out", "{tmp}/existing_file"], "--out: must be a"),
    ],
)
def test_bad_output_path_is_exit_2_before_any_work(args, rule, tmp_path, monkeypatch, capsys):
    forbid_work(monkeypatch)
    (tmp_path / "existing_file").write_text("{}\n")
    before = sorted(tmp_path.iterdir())
    argv = [a.replace("{tmp}", str(tmp_path)) for a in args]
    assert main(argv) == 2
    line = _one_line_error(capsys.readouterr().err, args[0])
    assert rule in line
    assert sorted(tmp_path.iterdir()) == before
    assert not Path("/unwritable").exists()


def test_missing_output_folders_are_created_only_inside_the_working_directory(
    tmp_path, monkeypatch, capsys
):
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    assert main(["bounds", *BOUNDS, "--json", "a/b/bounds.json"]) == 0
    assert json.loads((work / "a" / "b" / "bounds.json").read_text())["n_min"] == 21
    outside = tmp_path / "elsewhere" / "bounds.json"
    assert main(["bounds", *BOUNDS, "--json", str(outside)]) == 2
    assert (
        "missing folders are created only inside the working directory" in capsys.readouterr().err
    )
    assert not outside.parent.exists()
    (tmp_path / "elsewhere").mkdir()  # an existing folder outside is fine
    assert main(["bounds", *BOUNDS, "--json", str(outside)]) == 0 and outside.is_file()


def test_check_output_path_rules(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert check_output_path("--out", "new/run", PathKind.FOLDER) == Path("new/run")
    assert not (tmp_path / "new").exists()  # checked, not created
    with pytest.raises(InvalidArgumentError, match="--plot: must end in a figure format"):
        check_output_path("--plot", "fig.txt", PathKind.FIGURE)
    assert check_output_path("--plot", "fig.PDF", PathKind.FIGURE) == Path("fig.PDF")
    with pytest.raises(InvalidArgumentError, match="--json: must be a path"):
        check_output_path("--json", "")
    with pytest.raises(ValueError, match="an output kind"):
        check_output_path("--json", "x.json", PathKind.INPUT)


def test_a_failing_write_is_one_line_and_status_1(monkeypatch, tmp_path, capsys):
    import mpsensor.io

    def full(path, obj):
        raise OSError(28, "No space left on device", str(path))

    monkeypatch.setattr(mpsensor.io, "write_json", full)
    assert main(["bounds", *BOUNDS, "--json", str(tmp_path / "b.json")]) == 1
    line = _one_line_error(capsys.readouterr().err, "bounds")
    assert line.endswith(f"No space left on device: {str(tmp_path / 'b.json')!r}")


# --------------------------------------------------------------------------
# the default run folder never leaves the working directory


@pytest.mark.parametrize(
    "name, folder",
    [("../../x", "x"), ("/etc/passwd", "etc_passwd"), ("..", "scen"), ("a b/c", "a_b_c")],
)
def test_default_run_folder_is_safe(name, folder, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = default_run_dir(name, "some/where/scen.toml")
    assert out == Path("runs") / folder
    assert out.absolute().resolve().is_relative_to(tmp_path.resolve())


def test_safe_folder_name_is_bounded_and_plain():
    name = safe_folder_name("é" * 500 + "x" * 500)
    assert len(name) <= 100 and re.fullmatch(r"[A-Za-z0-9._-]+", name)
    assert safe_folder_name("...", fallback="f") == "f"


def test_run_with_a_hostile_scenario_name_writes_in_the_working_directory(
    tmp_path, monkeypatch, capsys
):
    text = Path(SC2).read_text()
    text = re.sub(r'(?m)^name = "scenario2"$', 'name = "../../escaped"', text, count=1)
    assert 'name = "../../escaped"' in text
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    (work / "sc.toml").write_text(text)
    monkeypatch.chdir(work)
    assert main(["run", "sc.toml", "--no-figures", "--quiet", "--t-max", "2"]) == 0
    assert (work / "runs" / "escaped" / "events.csv").is_file()
    assert sorted(p.name for p in tmp_path.rglob("*") if p.is_file()) == [
        "events.csv", "sc.toml", "summary.json",
    ]  # fmt: skip


# --------------------------------------------------------------------------
# flags: one-line errors naming the flag


@pytest.mark.parametrize(
    "args, message",
    [
        (["coverage", SC2, "--step", "0"], "--step: must be > 0, got 0.0"),
        (["coverage", SC2, "--step", "nan"], "--step: must be finite, got nan"),
        (["coverage", SC2, "--step", "1e-9"], "--step: must be >= side / 2,500,000"),
        (["coverage", SC2, "--k", "0"], "--k: must be >= 1, got 0"),
        (["coverage", SC2, "--k", "1000000"], "--k: must be <= the number"),
        (["coverage", SC2, "--k", "100000000000000000000"], "--k: must be <= 922337203685477"),
        (["bounds", *BOUNDS, "--rows", "0"], "--rows: must be >= 1, got 0"),
        (["bounds", *BOUNDS, "--rows", "1000000000"], "--rows: must be <= 10000"),
        (["bounds", *BOUNDS[:2], "--r", "1e-300", *BOUNDS[4:]], "--r: must be >= side / 1e+09"),
        (["bounds", "--L", "inf", *BOUNDS[2:]], "--L: must be finite, got inf"),
        (["decompose", SC2, "--sensor", "0"], "--sensor: must be in 1..5"),
    ],
)
def test_bad_flags_are_one_line_naming_the_flag(args, message, capsys):
    assert main(args) == 2
    line = _one_line_error(capsys.readouterr().err, args[0])
    assert message in line


def test_coverage_step_zero_is_not_the_files_step(capsys):
    assert main(["coverage", SC2, "--step", "0"]) == 2
    assert capsys.readouterr().out == ""  # nothing computed with the file's 0.05 m


# --------------------------------------------------------------------------
# bounds: the N_l, T_l table stays short; --json


def test_ring_rows_spread_and_bounded():
    assert ring_rows(5, 20) == [1, 2, 3, 4, 5]
    for top, limit in [(25, 20), (10**9, 20), (250_000_000, 7), (21, 20), (100, 1)]:
        rows = ring_rows(top, limit)
        assert len(rows) == min(top, limit) and rows[-1] == top
        assert rows == sorted(set(rows)) and rows[0] == (1 if limit > 1 else top)


def test_bounds_with_a_tiny_radius_prints_a_bounded_table(tmp_path, capsys):
    args = ["bounds", "--L", "10", "--r", "1e-8", *BOUNDS[4:]]
    js = tmp_path / "b.json"
    assert main([*args, "--json", str(js)]) == 0
    out = capsys.readouterr().out
    assert len(out.splitlines()) < 40
    assert "(20 of the 250,000,000 rings l = 1..250,000,000; --rows to show more)" in out
    data = json.loads(js.read_text())
    assert data["l_max"] == 250_000_000 and len(data["rings"]) == 20
    speeds = bounds.check_speeds(0.3, 0.4, 0.8, 1.0)
    for ring in (data["rings"][0], data["rings"][-1]):  # the library's values, row by row
        assert ring["n_l"] == bounds.n_ell(10.0, 1e-8, 3, 2, ring["l"])
        assert ring["t_l"] == bounds.t_ell(10.0, 1e-8, ring["l"], speeds, k=3)
    assert data["n_min"] == bounds.n_min(10.0, 1e-8, 3)
    assert data["t_u"]["total"] == bounds.t_u(10.0, 1e-8, 3, 2, data["n_min"], speeds)


def test_bounds_json_small_case(tmp_path, capsys):
    js = tmp_path / "b.json"
    assert main(["bounds", *BOUNDS, "--as-printed", "--json", str(js)]) == 0
    data = json.loads(js.read_text())
    assert data["form"] == "printed" and data["inputs"]["vp-max"] == 1.0
    assert [r["l"] for r in data["rings"]] == [1, 2]
    assert data["rings"][1]["n_l"] == bounds.n_ell(10.0, 1.0, 3, 2, 2, as_printed=True)


# --------------------------------------------------------------------------
# numbering for people: from 1


def test_run_table_numbers_sensors_and_targets_from_1(tmp_path, capsys):
    from mpsensor.io import load_scenario
    from mpsensor.sim import GameConfig, simulate

    assert main(["run", SC2, "--out", str(tmp_path), "--no-figures", "--quiet"]) == 0
    out = capsys.readouterr().out
    left = [ln.split("|")[0].split() for ln in out.splitlines()[3:]]
    rows = [r for r in left if r and r[0] in {"Detect", "Deploy", "Pursue", "Capture"}]
    sc = load_scenario(SC2)
    result = simulate(sc, GameConfig.from_scenario(sc))
    kinds = {"detect", "deploy", "pursue", "capture"}  # the table's rows (no later updates)
    events = [e for e in result.events if e.kind in kinds and e.time <= result.end_time]
    assert len(rows) == len(events) > 0
    for row, e in zip(rows, events, strict=True):
        assert row[-2] == str(e.sensor + 1)  # the API is 0-based, the table 1-based
        assert row[-1] == ("-" if e.target is None else str(e.target + 1))
    assert {r[-2] for r in rows} <= {"1", "2", "3", "4", "5"}


def test_decompose_names_the_sensor_by_its_number(capsys):
    assert main(["decompose", SC2, "--sensor", "1", "--tracks", "none"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"(?m)^sensor\s+1: sensor1 \(radius", out)


def test_the_files_a_help_example_reads_exist():
    """Every input file an ``example:`` of a command's help names (under problems/
    or tests/) is in the repository (replay's once named a file shipped gzipped)."""
    import argparse

    from mpsensor.cli.parser import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    named = [
        (name, token.rstrip("."))
        for name, parser in sub.choices.items()
        for token in re.findall(r"(?:problems|tests)/[\w./-]+", parser.epilog or "")
    ]
    assert len(named) >= 6  # the examples were read
    assert [(cmd, f) for cmd, f in named if not (ROOT / f).is_file()] == []
