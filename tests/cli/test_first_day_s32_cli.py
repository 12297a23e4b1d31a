"""The new-user review's leftovers (session 32): an output nothing can be
written to is refused before the work, one stacking warning per run, the
placement's refinement reports its own progress (and changes no value), and
``replay`` numbers targets from 1 as the summary and the figures do."""

from __future__ import annotations

import copy
import dataclasses
import errno
import gzip
import itertools
import json
import logging
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT
from guards import forbid_work

import mpsensor.cli._paths as paths_module
import mpsensor.cli._progress as progress_module
import mpsensor.placement
import mpsensor.sim.engine  # noqa: F401  (loaded before any test patches its imports)
import mpsensor.sweep.replay  # noqa: F401
import mpsensor.sweep.reporting  # noqa: F401
import mpsensor.sweep.run  # noqa: F401
from mpsensor.cli import PathKind, check_output_path, main
from mpsensor.cli import place as place_cli
from mpsensor.cli._common import command_logging, log
from mpsensor.errors import InvalidArgumentError
from mpsensor.io import load_scenario, write_scenario
from mpsensor.placement import NLPSettings, PlacementProblem, refine_exact, solve_placement
from mpsensor.scenario import Scenario, Sensor, Workspace

SC2 = str(ROOT / "problems" / "scenario2.toml")
SMOKE = str(ROOT / "problems" / "sweeps" / "smoke.toml")
BOUNDS = "--L 10 --r 1 --k 3 --M 2 --vt-min 0.3 --vt-mean 0.4 --vp-mean 0.8 --vp-max 1".split()
ARCHIVE = ROOT / "tests" / "data" / "replay_records.jsonl.gz"

#: Every command with an output option, with that option pointing at {out}.
OUTPUTS = [
    ["coverage", SC2, "--json", "{out}/c.json"],
    ["bounds", *BOUNDS, "--json", "{out}/b.json"],
    ["place", SC2, "--method", "lloyd", "--json", "{out}/p.json"],
    ["place", SC2, "--method", "lloyd", "--plot", "{out}/p.png"],
    ["place", SC2, "--method", "lloyd", "--write-scenario", "{out}/p.toml"],
    ["decompose", SC2, "--json", "{out}/d.json"],
    ["decompose", SC2, "--plot", "{out}/d.png"],
    ["run", SC2, "--no-figures", "--out", "{out}/run"],
    ["run", SC2, "--no-figures", "--out", "{out}"],  # an existing folder
    ["sweep", SMOKE, "--out", "{out}/s.jsonl"],
    ["report", "{records}", "--out", "{out}/rep"],
]


def _one_error(err: str, command: str) -> str:
    lines = [x for x in err.splitlines() if x.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith(f"mpsensor {command}: error: ")
    return lines[0]


# --------------------------------------------------------------------------
# 1. an output folder nothing can be written to: exit 2 before any work


@pytest.mark.parametrize("args", OUTPUTS, ids=lambda a: f"{a[0]}-{a[-2]}-{Path(a[-1]).name}")
def test_a_folder_that_refuses_files_is_exit_2_before_any_work(args, tmp_path, monkeypatch, capsys):
    """A read-only file system (EROFS), which ``os.access`` does not see for
    root: the probe file cannot be created, and the command stops at once."""
    monkeypatch.chdir(tmp_path)
    records = tmp_path / "records.jsonl"
    records.write_text('{"game_id": "g"}\n')
    out = tmp_path / "ro"
    out.mkdir()
    real = tempfile.mkstemp

    def mkstemp(*a, dir=None, **kw):
        if dir is not None and Path(dir).resolve() == out.resolve():
            raise OSError(errno.EROFS, "Read-only file system")
        return real(*a, dir=dir, **kw)

    monkeypatch.setattr(paths_module.tempfile, "mkstemp", mkstemp)
    forbid_work(monkeypatch)
    argv = [a.replace("{out}", str(out)).replace("{records}", str(records)) for a in args]
    assert main(argv) == 2
    line = _one_error(capsys.readouterr().err, args[0])
    flag = args[-2]
    assert f"{flag}: must be writable (no file can be created in {str(out)!r}: Read-only " in line
    assert list(out.iterdir()) == []


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="needs Linux's /proc")
@pytest.mark.parametrize("out", ["/proc/mpsensor-nope", "/proc/self"])
def test_proc_is_refused_before_the_game(out, tmp_path, monkeypatch, capsys):
    """The review's case: as root ``os.access`` said yes, the game was played and
    the write failed after it (exit 1)."""
    monkeypatch.chdir(tmp_path)
    forbid_work(monkeypatch)
    assert main(["run", SC2, "--out", out]) == 2
    line = _one_error(capsys.readouterr().err, "run")
    # (root: no file can be created there; another user: permission denied)
    assert line.startswith("mpsensor run: error: --out: must be writable (")
    assert line.endswith(f"got {out!r}")


def test_the_probe_leaves_nothing_and_creates_no_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "there").mkdir()
    assert check_output_path("--out", "there", PathKind.FOLDER) == Path("there")
    assert check_output_path("--out", "new/run", PathKind.FOLDER) == Path("new/run")
    assert check_output_path("--json", "there/a.json", PathKind.FILE) == Path("there/a.json")
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["there"]
    with pytest.raises(InvalidArgumentError, match="cannot be created: .* is not a folder"):
        (tmp_path / "afile").write_text("x")
        check_output_path("--out", "afile/sub", PathKind.FOLDER)


# --------------------------------------------------------------------------
# 2. one warning per cause per run


def _four(tmp_path) -> str:
    """Four r = 1 disks, k = 2: the greedy stacks them in pairs."""
    path = tmp_path / "four.toml"
    sc = Scenario(Workspace(10.0), tuple(Sensor((1.0 + i, 5.0), 1.0) for i in range(4)), k=2)
    write_scenario(path, sc)
    return str(path)


def test_the_stacking_warning_is_one_line_for_every_method(tmp_path, monkeypatch, capsys):
    """Two methods that stack (both the greedy here), one of them failed with
    the stacking note in its message: one stacking line, and the failure's
    line without the note."""
    from mpsensor.placement.problem import stacking_note
    from mpsensor.status import Status

    real = mpsensor.placement.solve_placement
    path = _four(tmp_path)

    def fake(problem, *, method, **kw):
        res = real(problem, method="greedy")
        assert res.stacked
        if method == "sqp":
            note = stacking_note(res.stacked)
            res = dataclasses.replace(
                res, status=Status.SOLVER_ERROR, message=f"sqp: it broke; {note}"
            )
        return res

    monkeypatch.setattr(mpsensor.placement, "solve_placement", fake)
    assert main(["place", path, "--method", "ipopt", "--method", "sqp", "-q"]) == 0
    warnings_ = [x for x in capsys.readouterr().err.splitlines() if "warning" in x]
    stacked = [x for x in warnings_ if "stacked" in x or "near-coincident" in x]
    assert len(stacked) == 1, warnings_
    assert "warning: ipopt: sensors " in stacked[0] and "; sqp: sensors " in stacked[0]
    assert "--separation" in stacked[0]
    assert "mpsensor place: warning: sqp: it broke" in warnings_


def test_a_warning_text_is_shown_once_per_command_and_errors_always(capsys):
    with command_logging("run", 0, False):
        for _ in range(3):
            log.warning("the same cause")
        log.warning("another cause")
        log.error("an error")
        log.error("an error")
    err = capsys.readouterr().err.splitlines()
    assert err.count("mpsensor run: warning: the same cause") == 1
    assert err.count("mpsensor run: warning: another cause") == 1
    assert err.count("mpsensor run: error: an error") == 2
    with command_logging("run", 0, False):  # a new command shows it again
        log.warning("the same cause")
    assert "the same cause" in capsys.readouterr().err
    assert logging.getLogger("mpsensor").handlers == []


# --------------------------------------------------------------------------
# 3. the refinement's own progress


def _problem_and_start() -> tuple[PlacementProblem, np.ndarray]:
    sc = load_scenario(SC2)
    return PlacementProblem.from_scenario(sc, k=2), np.asarray(sc.positions, dtype=float)


def test_refine_exact_reports_its_evaluations_and_changes_nothing():
    problem, start = _problem_and_start()
    seen: list[int] = []
    quiet = refine_exact(problem, start, max_evaluations=40)
    loud = refine_exact(problem, start, max_evaluations=40, progress=seen.append)
    assert np.array_equal(quiet.positions, loud.positions)
    assert quiet.objective == loud.objective and quiet.evaluations == loud.evaluations
    assert len(seen) >= 3 and seen == sorted(seen) and seen[-1] == loud.evaluations
    with pytest.raises(InvalidArgumentError, match="progress: must be a callable"):
        refine_exact(problem, start, progress=3)


def test_solve_placement_reports_the_refinement_as_its_last_step_and_changes_nothing():
    problem, _ = _problem_and_start()
    calls: list[tuple[int, int]] = []
    kw = {"method": "ipopt", "n_starts": 1, "rng": 0, "nlp": NLPSettings(constructive=False)}
    quiet = solve_placement(problem, **kw)
    loud = solve_placement(problem, **kw, progress=lambda d, t: calls.append((d, t)))
    assert np.array_equal(quiet.positions, loud.positions) and quiet.message == loud.message
    total = calls[-1][1]
    assert calls[-1] == (total, total)
    assert calls == sorted(calls)  # never backwards
    refining = calls.count((total - 1, total)) - 1  # the last start's call, then the rounds
    assert "refined on the exact objective" in loud.message
    assert refining >= 2


def test_the_label_counts_the_refinement_rounds():
    assert place_cli._progress_label("ipopt", 3, 4) == "placing (ipopt): refining the best start"
    assert (
        place_cli._progress_label("ipopt", 3, 4, 7)
        == "placing (ipopt): refining the best start, round 7"
    )
    assert place_cli._progress_label("greedy", 3, 4, 7) == "placing (greedy)"


def _fake_nlp(calls):
    real = mpsensor.placement.solve_placement

    def fake(problem, *, method, progress, **kw):
        for done in calls:
            progress(done, 3)
        return real(problem, method="lattice")

    return fake


def test_the_plain_lines_show_the_refinement_rounds(monkeypatch, capsys):
    """Off a terminal, a stand-in NLP reporting 2 starts, then 3 rounds of
    refinement (progress(2, 3) again), then the end; a clock that moves 10 s
    per reading and no interval, so every call is a line."""
    clock = itertools.count(0.0, 10.0)
    monkeypatch.setattr(place_cli.time, "monotonic", lambda: next(clock))
    monkeypatch.setattr(progress_module, "PLAIN_INTERVAL", 0.0)
    monkeypatch.setattr(mpsensor.placement, "solve_placement", _fake_nlp((1, 2, 2, 2, 2, 3)))
    assert main(["place", SC2, "--method", "ipopt"]) == 0
    lines = [x for x in capsys.readouterr().err.splitlines() if "placing" in x]
    assert [x.split(": ")[2] for x in lines[:6]] == [
        "start 2 of 2, then the refinement",
        "refining the best start",
        "refining the best start, round 1",
        "refining the best start, round 2",
        "refining the best start, round 3",
        "2 starts and the refinement",
    ]


def test_quiet_shows_no_progress(monkeypatch, capsys):
    monkeypatch.setattr(progress_module, "PLAIN_INTERVAL", 0.0)
    monkeypatch.setattr(mpsensor.placement, "solve_placement", _fake_nlp((1, 2, 2, 2, 3)))
    assert main(["place", SC2, "--method", "ipopt", "-q"]) == 0
    assert "placing" not in capsys.readouterr().err


# --------------------------------------------------------------------------
# 4. replay numbers targets from 1, as the summary and the figures


def test_replay_names_a_target_as_the_summary_numbers_it(tmp_path, capsys):
    with gzip.open(ARCHIVE, "rt") as fh:
        record = json.loads(fh.readline())
    assert record["targets"][1]["target"] == 1  # the record's 0-based index
    bad = copy.deepcopy(record)
    bad["targets"][1]["t_capture"] = 1.0
    path = tmp_path / "r.jsonl"
    path.write_text(json.dumps(bad) + "\n")
    assert main(["replay", str(path)]) == 3
    captured = capsys.readouterr()
    line = next(x for x in captured.out.splitlines() if x.startswith("different"))
    assert "  target 2 t_capture (record field targets[1].t_capture): archived 1.0, " in line
    assert "field target 2 t_capture (record field targets[1].t_capture))" in captured.err
