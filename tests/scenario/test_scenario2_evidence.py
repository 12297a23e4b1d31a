"""problems/scenario2_evidence.py --quick: the claims of problems/scenario2.md
about how much of Table 5.1 the calibration explains (issue 20)."""

from __future__ import annotations

import importlib.util
import json
import math
import os
import sys

import bounded  # CPU-time bounds, not wall-clock ones
import numpy as np
import pytest
from conftest import PROBLEMS, ROOT

from mpsensor.io import load_scenario


@pytest.fixture(scope="module")
def evidence():
    spec = importlib.util.spec_from_file_location(
        "scenario2_evidence", PROBLEMS / "scenario2_evidence.py"
    )
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # its dataclasses look their module up
    try:
        spec.loader.exec_module(mod)
    except BaseException:
        del sys.modules[spec.name]
        raise
    return mod


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("s2") / "evidence.json"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = bounded.run(
        [sys.executable, str(PROBLEMS / "scenario2_evidence.py"), "--quick", "--json", str(out)],
        capture_output=True,
        text=True,
        env=env,
        cwd=ROOT,
        cpu=300,
        check=True,
    )
    assert "1. RANGES" in proc.stdout and "4. SEARCH" in proc.stdout
    return json.loads(out.read_text())


def test_calibrated_run_matches_at_the_tables_resolution(report):
    c = report["calibrated"]
    assert c["loss"] == 0 and c["matches_0.05"] == 12 and c["matches_0.1"] == 12
    assert report["time_tol_loss"] == pytest.approx(0.05, abs=1e-6)
    # the corrected sentence: sensor 3 starts its pursuit less than 1 m away
    assert c["sensor3_to_target1_at_pursuit"] == pytest.approx(0.783, abs=0.002)
    assert [round(e, 3) for e in c["capture_position_errors"]] == [0.063, 0.446]


def test_ranges_contain_the_value_and_their_ends_flip_a_row(report, evidence):
    sc = load_scenario(PROBLEMS / "scenario2.toml")
    by_name = {p.name: p for p in evidence.params(sc)}
    assert len(report["ranges"]) == len(evidence.QUICK_PARAMS)
    for r in report["ranges"]:
        assert r["lo"] <= r["value"] <= r["hi"], r["name"]
        p = by_name[r["name"]]
        assert evidence.loss(p.set(sc, r["lo"])) == 0 and evidence.loss(p.set(sc, r["hi"])) == 0
        if not r["lo_bound"]:
            assert evidence.loss(p.set(sc, r["lo"] - r["resolution"])) > 0, r["name"]
            assert r["lo_flip"].startswith("row ")
        if not r["hi_bound"]:
            assert evidence.loss(p.set(sc, r["hi"] + r["resolution"])) > 0, r["name"]
    v3 = next(r for r in report["ranges"] if r["name"] == "sensor3.v_max")
    assert v3["hi"] - v3["lo"] > 1.0  # "v3 = 1.96 m/s" is not a finding


def test_holdout_names_what_the_rows_cannot_fit(report):
    by = {h["label"]: h for h in report["holdout"]}
    assert set(by) == {"rows 1-8", "detection rows"}
    for h in by.values():
        assert "eps" in h["held_at_calibrated"]  # only the capture rows fix it
        assert all(r["match_0.1"] for r in h["rows"] if r["held_in"])
        assert len(h["rows"]) == 12
    assert {"y2", "v2"} <= set(by["rows 1-8"]["held_at_calibrated"])
    assert {"y2", "v2"} <= set(by["detection rows"]["fitted"])


def test_alternatives_do_not_reproduce_the_table(report):
    cal, placed, reward, _ = report["alternatives"]
    assert cal["matches_0.1"] == 12 and cal["ps2"] == pytest.approx(0.201, abs=1e-3)
    assert placed["ps2"] >= 0.39 and placed["matches_0.1"] < 12
    assert reward["matches_0.1"] < 12 and reward["first_difference"].startswith("row 4")


def test_search_finds_no_table_consistent_layout_near_the_optimum(report, evidence):
    s = report["search"]
    assert s["calibrated_violation"] == 0  # the conditions are necessary: the file meets them
    assert s["best"]["max_ps2"] < evidence.PS2_GOAL
    assert s["best"]["max_ps2"] <= s["polished"]["max_ps2"] < evidence.PS2_GOAL
    best = np.array(s["best"]["layout"])
    assert evidence.violation(best, s["best"]["radii"]) < 1e-3  # (rounded to 0.1 mm)
    # the paper-optimal layout breaks the necessary conditions
    placed = report["alternatives"][1]
    radii = [1.0, 1.5, 1.0, 1.25, 1.0]
    assert evidence.violation(np.array(placed["positions"]), radii) > 0
    assert not math.isnan(s["best"]["max_ps2"])


def test_it_says_how_long_it_expects_then_a_line_per_part(evidence, monkeypatch, capsys):
    """The estimate: one game's time here x each part's game-times in the
    reference run (PART_GAMES); stderr only, so the report on stdout is unchanged."""
    clock = iter([0.0, 100.0, 160.0, 400.0])  # start, part 1, part 2, end
    monkeypatch.setattr(evidence.time, "perf_counter", lambda: next(clock))
    monkeypatch.setitem(evidence.PART_GAMES, "quick", {"ranges": 200.0, "search": 100.0})
    progress = evidence.Progress(0.5, quick=True)
    progress.part("ranges")
    progress.part("search")
    progress.end()
    out, err = capsys.readouterr()
    assert out == ""
    assert err.splitlines() == [
        "scenario2_evidence: about 2.5 min in all (one game takes 0.50 s here; "
        "the parts took 300 game-times in a reference run)",
        "scenario2_evidence: part 1/2: ranges (about 1.7 min; 1.7 min so far, about 2.5 min left)",
        "scenario2_evidence: part 2/2: search (about 50 s; 2.7 min so far, about 50 s left)",
    ]
    assert progress.seconds == {"ranges": 60.0, "search": 240.0}
    assert set(evidence.PART_GAMES["full"]) == {
        "ranges",
        "mpc",
        "hold-out",
        "alternatives",
        "search",
    }
    assert all(v > 0 for v in evidence.PART_GAMES["full"].values())
