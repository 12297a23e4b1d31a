"""benchmarks/redetection_s38.py (issue 21): arms played apart are paired by seed."""

from __future__ import annotations

import json
import sys

import pytest
from conftest import BENCHMARKS

sys.path.insert(0, str(BENCHMARKS))
import redetection_s38 as S  # noqa: E402


def _part(path, arm, rows, sets=(), game=None):
    path.write_text(
        json.dumps(
            {"provenance": {}, "arm": arm, "set": list(sets), "game": game or {}, "rows": rows}
        )
    )
    return path


def _row(seed, term, log="a"):
    return {"seed": seed, "terminated": term, "end_time": 1.0, "wall_s": 1.0, "log_sha256": log}


def test_merge_pairs_by_seed_and_marks_changed_logs(tmp_path):
    off = _part(tmp_path / "off.json", "off", [_row(1, True), _row(2, False), _row(3, True)])
    on = _part(tmp_path / "on.json", "on", [_row(3, True), _row(2, True, "b")], ["x.Y=1"])
    a, b, _ = S.merge([off, on])
    assert [r["seed"] for r in a] == [2, 3] == [r["seed"] for r in b]
    assert [r["changed"] for r in a] == [True, False]
    assert [r["terminated"] for r in a] == [True, True] and b[0]["terminated"] is False


def test_merge_refuses_two_candidates(tmp_path):
    p1 = _part(tmp_path / "a.json", "on", [_row(1, True)], ["x.Y=1"])
    p2 = _part(tmp_path / "b.json", "on", [_row(2, True)], ["x.Y=2"])
    with pytest.raises(SystemExit, match="different candidates"):
        S.merge([p1, p2])
