"""load_records' column-wise reader against the record-by-record path
(records_frame of validated dicts), on archived records files and on files
with missing, extra, old and hostile keys."""

from __future__ import annotations

import gc
import gzip
import json
import warnings
from pathlib import Path

import pandas as pd
import pytest

from mpsensor.errors import InvalidArgumentError
from mpsensor.sweep import load_records, read_record_dicts
from mpsensor.sweep.files import records_frame

RESULTS = Path(__file__).resolve().parents[2] / "benchmarks" / "results"


def _per_record(path: Path) -> pd.DataFrame:
    """The frame of the record-by-record path (every line parsed by the json
    module and validated by GameRecord.from_dict)."""
    opener = gzip.open if path.suffix == ".gz" else open
    with opener(path, "rt", encoding="utf-8") as f:
        recs = [json.loads(line) for line in f if line.strip()]
    seen, kept = set(), []
    for rec in recs:
        if rec["game_id"] not in seen:
            seen.add(rec["game_id"])
            kept.append(rec)
    return records_frame(kept)


@pytest.mark.parametrize(
    "name", ["bounds_records_seeds30.jsonl", "motion_study_records_seeds20.jsonl.gz"]
)
def test_archived_records_load_to_the_per_record_frame(name):
    """An old study (old target keys, no commit) and a new one (motion options)."""
    path = RESULTS / name
    df = load_records(path)
    ref = _per_record(path)
    pd.testing.assert_frame_equal(df, ref, check_exact=True)
    assert [str(t) for t in df.dtypes] == [str(t) for t in ref.dtypes]
    assert df["targets"].map(len).sum() > 0


def _write(path: Path, lines: list[str]) -> Path:
    path.write_text("".join(line + "\n" for line in lines), encoding="utf-8")
    return path


#: A target record with an old key (``detect_time``) and the optional ones missing.
_TARGET = {
    "target": 0,
    "fate": "captured",
    "stage": "never_detected",
    "speed": 0.1,
    "t_entry": 0.0,
    "detect_time": 1.0,
}


def test_missing_extra_and_old_keys_load_like_the_per_record_path(tmp_path):
    recs = [
        {"game_id": "a", "n_sensors": 9, "side": 10, "terminated": True, "t_max_used": 3.5},
        {"game_id": "b", "radius": 2.5, "targets": [_TARGET]},
        {
            "game_id": "c",
            "versions": {"numpy": "2.0", "casadi": None},
            "motion_options": {"x": [1]},
        },
        {"game_id": "a", "n_sensors": 10},  # a duplicate: the first is kept
        {"game_id": "d", "layout": "theorem", "error": "ValueError: x: -1", "targets": []},
        {"game_id": "e", "versions": {}, "t_f": 0, "k": 2**60},
    ]
    path = _write(tmp_path / "r.jsonl", [json.dumps(r) for r in recs])
    df = load_records(path)
    pd.testing.assert_frame_equal(df, _per_record(path), check_exact=True)
    assert list(df["game_id"]) == ["a", "b", "c", "d", "e"]
    assert int(df.loc[0, "n_sensors"]) == 9 and df.loc[4, "t_f"] == 0.0
    assert df.loc[1, "targets"] == [_TARGET]
    assert json.loads(df.loc[2, "versions"]) == {"casadi": None, "numpy": "2.0"}
    assert pd.isna(df.loc[4, "versions"]) and df.loc[3, "targets"] == []
    assert [r["game_id"] for r in read_record_dicts(path)] == ["a", "b", "c", "d", "e"]


def test_shared_and_look_alike_versions_keep_their_own_texts(tmp_path):
    """Versions dicts are written once per distinct dict of strings; equal
    dicts in another key order give the same sorted text, and values that
    compare equal but are not strings (1, true, 1.0) keep their own texts."""
    same = {"numpy": "2.0", "casadi": "3.7"}
    versions = [same, dict(same), dict(reversed(same.items())), {"x": 1}, {"x": True}, {"x": 1.0}]
    recs = [{"game_id": f"g{i}", "versions": v} for i, v in enumerate(versions)]
    path = _write(tmp_path / "r.jsonl", [json.dumps(r) for r in recs])
    df = load_records(path)
    pd.testing.assert_frame_equal(df, _per_record(path), check_exact=True)
    assert list(df["versions"]) == [json.dumps(v, sort_keys=True) for v in versions]
    assert df.loc[2, "versions"] == df.loc[0, "versions"]
    assert len(set(df.loc[3:, "versions"])) == 3


def test_an_empty_file_is_an_empty_frame_with_the_columns(tmp_path):
    path = _write(tmp_path / "r.jsonl", [])
    pd.testing.assert_frame_equal(load_records(path), records_frame([]))


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ('{"game_id": "g", "motion_options": ' + "[" * 1000 + "]" * 1000 + "}", "nested too deep"),
        ('{"game_id": "g", "targets": [1]}', "line 2.targets[0]: must be a target record"),
        ('{"game_id": "g", "targets": "ab"}', "line 2.targets: must be tuple or null"),
        ('{"game_id": "g", "t_f": NaN}', "line 2 holds NaN"),
        ('{"game_id": "g", "targets": [{"t_entry": -Infinity}]}', "line 2 holds -Infinity"),
        ('{"game_id": "g", "wall_time": -1.0}', "line 2.wall_time: must be >= 0"),
        (
            '{"game_id": "g", "targets": [{"t_capture": -2}]}',
            "line 2.targets[0].t_capture: must be >= 0",
        ),
        ('{"game_id": "g", "n_sensors": 9.0}', "line 2.n_sensors: must be int or null, got 9.0"),
        ('{"game_id": "g", "terminated": 1}', "line 2.terminated: must be bool or null"),
        ('{"game_id": "g", "side": true}', "line 2.side: must be float or null"),
        ('{"game_id": "g", "zzz": 1}', "line 2.zzz: unknown field of GameRecord"),
        ('{"n_sensors": 9}', "line 2 is not a game record (no game_id)"),
        ("[1, 2]", "line 2 is not a game record (no game_id)"),
        ("garbage", "line 2 is not a JSON record"),
    ],
)
def test_a_hostile_line_is_one_clear_error(tmp_path, line, message):
    good = '{"game_id": "ok", "n_sensors": 9}'
    path = _write(tmp_path / "r.jsonl", [good, line, good])
    for read in (load_records, read_record_dicts):
        with pytest.raises(InvalidArgumentError) as info:
            read(path)
        assert message in str(info.value)
        assert "\n" not in str(info.value)


def test_the_first_bad_line_is_named_whatever_its_kind(tmp_path):
    path = _write(tmp_path / "r.jsonl", ['{"game_id": "g", "k": "x"}', "garbage", "{}"])
    with pytest.raises(InvalidArgumentError, match=r"line 1\.k: must be int"):
        load_records(path)
    path = _write(tmp_path / "s.jsonl", ["garbage", '{"game_id": "g", "k": "x"}'])
    with pytest.raises(InvalidArgumentError, match="line 1 is not a JSON record"):
        load_records(path)


def test_a_truncated_last_line_is_skipped_with_a_warning(tmp_path):
    path = tmp_path / "r.jsonl"
    path.write_text('{"game_id": "g1", "n_sensors": 9}\n{"game_id": "g2", "n_se', encoding="utf-8")
    with pytest.warns(UserWarning, match="line 2 is truncated"):
        df = load_records(path)
    assert list(df["game_id"]) == ["g1"]


def test_the_garbage_collector_is_left_as_it_was(tmp_path):
    path = _write(tmp_path / "r.jsonl", ['{"game_id": "g1"}'])
    assert gc.isenabled()
    load_records(path)
    assert gc.isenabled()
    gc.disable()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            load_records(path)
        assert not gc.isenabled()
    finally:
        gc.enable()
    with pytest.raises(InvalidArgumentError):
        load_records(_write(tmp_path / "bad.jsonl", ["x", "y"]))
    assert gc.isenabled()
