"""A seeded corpus of corrupted records files (issue 25): the reader, ``mpsensor
report`` and ``mpsensor sweep`` resume answer each with a one-line error naming
the line (or read it), never a traceback; quarantine keeps the good lines."""

from __future__ import annotations

import json
import random
import re
import warnings
from pathlib import Path

import pytest
from conftest import ROOT

from mpsensor.cli import main
from mpsensor.errors import InvalidArgumentError
from mpsensor.sweep import load_records, quarantine_records, read_record_dicts

BASE = ROOT / "benchmarks" / "results" / "bounds_records_seeds30.jsonl"
SMOKE = ROOT / "problems" / "sweeps" / "smoke.toml"


def _base_lines(n: int = 6) -> list[str]:
    with BASE.open(encoding="utf-8") as f:
        return [next(f).rstrip("\n") for _ in range(n)]


_VALUES = [None, True, 0, -1, -1e-9, 2**70, 1.5, "x", "", [], [1], {}, {"a": 1}, [[{}]]]


def _wrong_type(rng: random.Random, rec: dict) -> dict:
    key = rng.choice(sorted(rec))
    rec[key] = rng.choice(_VALUES)
    return rec


def _bad_target(rng: random.Random, rec: dict) -> dict:
    rec["targets"] = rng.choice(
        [[1], "x", {"a": 1}, [None], [[1]], [{"t_entry": -1.0}], [{"fate": 3}], [{"speed": "x"}]]
    )
    return rec


def _negative_time(rng: random.Random, rec: dict) -> dict:
    key = rng.choice(["t_f", "end_time", "wall_time", "t_last_entry", "t_max_used"])
    rec[key] = -rng.uniform(1e-9, 1e3)
    return rec


def _line_edit(rng: random.Random, line: str) -> str:
    """A textual corruption of one JSON line."""
    kind = rng.randrange(12)
    if kind == 0:
        return line[: rng.randrange(1, len(line))]  # torn
    if kind == 1:
        depth = rng.choice([100, 1000, 5000, 100_000])
        return line[:-1] + ', "deep": ' + "[" * depth + "]" * depth + "}"
    if kind == 2:
        return line.replace('"t_f": ', '"t_f": NaN, "x": ', 1)
    if kind == 3:
        return line.replace('"dt": 0.5', rng.choice(['"dt": Infinity', '"dt": -Infinity']), 1)
    if kind == 4:
        return line.replace('"seed": 0', '"seed": 1' + "0" * rng.choice([10, 400, 5000]), 1)
    if kind == 5:
        return line.replace('"dt": 0.5', '"dt": 1e400', 1)
    if kind == 6:
        return "\ufeff" + line
    if kind == 7:
        return line.replace('"game_id": "', '"game_id": "\\ud800\x1b]0;t\x07', 1)
    if kind == 8:
        return line + "\r"
    if kind == 9:
        return "".join(chr(rng.randrange(32, 0x2FF)) for _ in range(rng.randrange(1, 80)))
    if kind == 10:
        return rng.choice(["{}", "[]", "1", '"s"', "null", '{"game_id": 3}', "{" * 3, "\x00"])
    return line.replace("{", '{"game_id": "dup", "game_id": ', 1)


def _corrupt(rng: random.Random, lines: list[str]) -> bytes:
    """One corrupted file: a few corruptions at random places."""
    lines = list(lines)
    for _ in range(rng.randrange(1, 4)):
        i = rng.randrange(len(lines))
        kind = rng.randrange(6)
        if kind < 3:
            try:
                rec = json.loads(lines[i])
            except ValueError:  # already corrupted
                continue
            if isinstance(rec, dict) and rec:
                edit = [_wrong_type, _bad_target, _negative_time][kind]
                lines[i] = json.dumps(edit(rng, rec))
        elif kind == 3:
            lines[i] = _line_edit(rng, lines[i])
        elif kind == 4:
            lines.insert(i, _line_edit(rng, lines[i]))
        else:
            lines = lines[: i + 1]
            lines[-1] = lines[-1][: rng.randrange(1, len(lines[-1]))]  # a torn end
    data = ("\n".join(lines) + rng.choice(["\n", ""])).encode("utf-8", "surrogatepass")
    if rng.random() < 0.05:
        j = rng.randrange(len(data))
        data = data[:j] + b"\xff\xfe" + data[j:]  # not UTF-8
    return data


def corpus(seed: int, n: int) -> list[bytes]:
    rng = random.Random(seed)
    base = _base_lines()
    return [_corrupt(rng, base) for _ in range(n)]


def _one_line_naming_a_line(text: str) -> bool:
    return "\n" not in text.strip() and "line " in text and "Traceback" not in text


def _check_reader(path: Path) -> str:
    """load_records of one file: 'ok', 'warned' or 'error' (else the test fails)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            df = load_records(path)
        except InvalidArgumentError as exc:
            assert _one_line_naming_a_line(str(exc)), str(exc)
            return "error"
    assert len(df) >= 1 or caught  # a file of one torn line reads as empty (warned)
    for w in caught:
        assert "line" in str(w.message) and "\n" not in str(w.message)
    return "warned" if caught else "ok"


N_FILES = 240


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("corrupt")
    out = []
    for i, data in enumerate(corpus(25, N_FILES)):
        path = folder / f"c{i:03d}.jsonl"
        path.write_bytes(data)
        out.append(path)
    return out


def test_the_reader_answers_every_corrupted_file_in_one_line(files):
    seen = [_check_reader(p) for p in files]
    # the corpus exercises every answer (a guard against a corpus of no-ops)
    assert seen.count("error") > N_FILES // 2 and "warned" in seen


def test_quarantine_keeps_every_good_line_and_resume_reads(files, tmp_path):
    base = set(_base_lines())
    for src in files[:80]:
        path = tmp_path / src.name
        path.write_bytes(src.read_bytes())
        original = path.read_bytes().decode("utf-8", "replace").splitlines()
        try:
            moved = quarantine_records(path)
        except InvalidArgumentError as exc:  # not UTF-8: the whole file does not read
            assert "cannot be read" in str(exc) and "line " in str(exc)
            continue
        kept = path.read_text(encoding="utf-8").splitlines()
        assert moved.kept == len(kept)
        assert set(original) & base <= set(kept)  # no intact record lost
        bad = [json.loads(x) for x in moved.bad.read_text().splitlines()] if moved.lines else []
        assert [b["line"] for b in bad] == list(moved.lines)
        assert all(original[b["line"] - 1] == b["text"] for b in bad)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            assert len(read_record_dicts(path)) == len({json.loads(x)["game_id"] for x in kept})


def _only_warnings_and_one_error(err: str, failed: bool) -> bool:
    """stderr: warning lines (each naming a line) and, when ``failed``, one
    error line naming a line; nothing else."""
    lines = err.splitlines()
    errors = [x for x in lines if ": error: " in x]
    warned = [x for x in lines if ": warning: " in x]
    assert len(errors) == int(failed) and len(errors) + len(warned) == len(lines), err
    assert all("line " in x for x in lines), err
    return True


class _NoPool:
    def shutdown(self, **kwargs):
        pass


@pytest.mark.parametrize(
    "index",
    [
        i if i % 12 == 0 else pytest.param(i, marks=pytest.mark.slow)  # all: -m slow
        for i in range(N_FILES)
    ],
)
def test_report_and_resume_answer_in_one_line(files, index, tmp_path, capsys, monkeypatch):
    """``report`` and the resume of ``sweep`` (the games not played: only the
    reading and the rewriting of the file are under test)."""
    import mpsensor.sweep.run as run_mod

    monkeypatch.setattr(run_mod, "_iter_results", lambda *args: iter(()))
    monkeypatch.setattr(run_mod, "start_pool", lambda workers: _NoPool())
    src = files[index]
    code = main(["report", str(src), "--out", str(tmp_path / "rep"), "--quiet"])
    err = capsys.readouterr().err
    assert code in (0, 2) and _only_warnings_and_one_error(err, code == 2)
    out = tmp_path / "r.jsonl"
    out.write_bytes(src.read_bytes())
    before = out.read_bytes()
    code = main(["sweep", str(SMOKE), "--out", str(out), "--quiet", "--workers", "1"])
    err = capsys.readouterr().err
    assert _only_warnings_and_one_error(err, code == 2)
    if code == 2:
        assert out.read_bytes() == before  # an unreadable file is left as it was
    else:
        assert code == 0


def test_quarantine_then_resume_goes_on(tmp_path, capsys):
    out = tmp_path / "r.jsonl"
    lines = _base_lines(3)
    out.write_text(
        "\n".join([lines[0], "garbage {", lines[1], '{"targets": [1]}', lines[2]]) + "\n"
    )
    assert main(["report", str(out), "--out", str(tmp_path / "rep"), "--quiet"]) == 2
    assert "line 2" in capsys.readouterr().err
    moved = quarantine_records(out)
    assert moved.lines == (2, 4) and moved.kept == 3
    assert out.read_text().splitlines() == lines
    assert [json.loads(x)["text"] for x in moved.bad.read_text().splitlines()] == [
        "garbage {",
        '{"targets": [1]}',
    ]
    assert len(load_records(out)) == 3


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (lambda r: {**r, "targets": [1]}, "line 2.targets[0]: must be a target record"),
        (lambda r: {**r, "targets": [{"t_entry": 0.0}]}, "line 2.targets[0]: must have the fields"),
        (lambda r: {**r, "t_f": -1.0}, "line 2.t_f: must be >= 0"),
        (lambda r: {**r, "seed": 2**70}, "line 2.seed: must fit in 64 bits"),
        (lambda r: {**r, "n_sensors": "9"}, "line 2.n_sensors"),
    ],
)
def test_each_hostile_value_names_its_line_and_field(edit, expected, tmp_path):
    lines = _base_lines(3)
    lines[1] = json.dumps(edit(json.loads(lines[1])))
    path = tmp_path / "r.jsonl"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InvalidArgumentError, match=re.escape(expected)):
        load_records(path)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ('"deep": ' + "[" * 1000 + "]" * 1000, "line 2 is nested too deep"),
        ('"t_f": NaN', "line 2 holds NaN"),
        ('"t_f": 1e400', "line 2.t_f: must be finite"),
        ('"t_f": 1' + "0" * 5000, "line 2 holds"),
    ],
)
def test_each_hostile_token_names_its_line(text, expected, tmp_path):
    lines = _base_lines(3)
    lines[1] = lines[1][:-1] + ", " + text + "}"
    path = tmp_path / "r.jsonl"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InvalidArgumentError, match=re.escape(expected)):
        load_records(path)


def test_a_bom_is_read_and_a_torn_last_line_warns(tmp_path):
    lines = _base_lines(3)
    path = tmp_path / "r.jsonl"
    path.write_text("\ufeff" + "\n".join(lines) + "\n" + lines[0][:40], encoding="utf-8")
    with pytest.warns(UserWarning, match="line 4 is truncated"):
        assert len(load_records(path)) == 3


def test_sweep_quarantine_flag_moves_the_bad_lines_and_resumes(tmp_path, capsys, monkeypatch):
    import mpsensor.sweep.run as run_mod

    monkeypatch.setattr(run_mod, "_iter_results", lambda *args: iter(()))
    monkeypatch.setattr(run_mod, "start_pool", lambda workers: _NoPool())
    out = tmp_path / "r.jsonl"
    lines = _base_lines(2)
    out.write_text("\n".join([lines[0], "{oops", lines[1]]) + "\n")
    argv = ["sweep", str(SMOKE), "--out", str(out), "--workers", "1"]
    assert main(argv) == 2  # without the flag: the bad line blocks the resume, named
    assert "line 2 is not a JSON record" in capsys.readouterr().err
    assert main([*argv, "--quarantine"]) == 0
    err = capsys.readouterr().err
    assert "1 bad line(s) moved to" in err and "(lines 2)" in err
    assert out.read_text().splitlines() == lines
    assert json.loads((tmp_path / "r.jsonl.bad").read_text())["text"] == "{oops"
