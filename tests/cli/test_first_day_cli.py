"""Four first-day findings on the command line (issue 24/25): a resumed sweep
says so, a records file of another spec is refused, bare sweep example names,
the ``--example`` hint, and outputs that are not regular files refused up front."""

from __future__ import annotations

import os
import sys

import bounded  # CPU-time bounds, not wall-clock ones
import pytest
from conftest import ROOT

from mpsensor.cli import main
from mpsensor.sweep import load_sweep_spec, run_sweep

SMOKE = ROOT / "problems" / "sweeps" / "smoke.toml"


@pytest.fixture(scope="module")
def smoke_file(tmp_path_factory):
    """The smoke sweep's records (8 games, played once, serially)."""
    out = tmp_path_factory.mktemp("smoke") / "smoke.jsonl"
    run_sweep(load_sweep_spec(SMOKE), executor="serial", out=out, progress=False)
    return out


def _copy(src, tmp_path):
    out = tmp_path / "smoke.jsonl"
    out.write_bytes(src.read_bytes())
    return out


def test_a_resumed_sweep_says_how_many_games_were_recorded(smoke_file, tmp_path, capsys):
    out = _copy(smoke_file, tmp_path)
    assert main(["sweep", "--example", "smoke", "--out", str(out), "-q"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert f"resumed   8 already recorded in {out}, 0 played" in lines
    assert out.read_bytes() == smoke_file.read_bytes()


def test_a_records_file_of_another_spec_is_refused_exit_2(smoke_file, tmp_path, capsys):
    out = _copy(smoke_file, tmp_path)
    assert main(["sweep", "--example", "arms_smoke", "--out", str(out), "-q"]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert "\n" not in err and not captured.out
    assert err.startswith("mpsensor sweep: error: --out: holds records of another sweep spec")
    assert "spec 'arms_smoke' has" in err and "use another --out or --no-resume" in err
    assert out.read_bytes() == smoke_file.read_bytes()


def test_report_warns_on_a_file_of_two_specs(smoke_file, tmp_path, capsys):
    out = tmp_path / "two.jsonl"
    text = smoke_file.read_text()
    h = next(line for line in text.splitlines()).split('"spec_hash": "')[1][:16]
    lines = text.splitlines()
    out.write_text("\n".join(lines[:4] + [x.replace(h, "f" * 16) for x in lines[4:]]) + "\n")
    assert main(["report", str(out), "--out", str(tmp_path / "rep"), "-q"]) == 0
    warned = [x for x in capsys.readouterr().err.splitlines() if "sweep specs" in x]
    assert len(warned) == 1 and "2 sweep specs" in warned[0] and "f" * 16 in warned[0]
    assert "**Warning:** the records come from 2" in (tmp_path / "rep" / "report.md").read_text()


@pytest.mark.parametrize(
    ("name", "expected"),
    [("smok", "(did you mean 'sweeps/smoke'?)"), ("nothing-like-it", "must be one of sweeps/")],
)
def test_an_unknown_sweep_example_is_one_line_with_did_you_mean(name, expected, tmp_path, capsys):
    argv = ["sweep", "--example", name, "--out", str(tmp_path / "x.jsonl")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert expected in err and err.count("\n") == 1
    assert not (tmp_path / "x.jsonl").exists()


def test_a_bare_sweep_example_name_is_its_spec():
    from mpsensor.cli._examples import example_key

    assert example_key("smoke", "sweep") == "sweeps/smoke"
    assert example_key("sweeps/smoke.toml", "sweep") == "sweeps/smoke"
    assert example_key("smoke", "scenario") is None  # a sweep is not a scenario
    assert example_key("scenario2", "sweep") is None


def test_a_missing_input_named_like_an_example_hints_example(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "scenario2"]) == 2
    err = capsys.readouterr().err
    assert "no such file; did you mean --example scenario2?" in err
    assert main(["sweep", "smoke.toml", "--out", "x.jsonl"]) == 2
    assert "did you mean --example smoke?" in capsys.readouterr().err
    assert main(["run", "no_such_scenario.toml"]) == 2
    assert "did you mean" not in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_dash_and_special_files_are_refused_before_any_work(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    (tmp_path / "link").symlink_to(fifo)  # /dev/stdout into a pipe is such a link
    for out, rule in [
        ("-", "must be a file name ('-' does not mean stdout"),
        ("fifo", "must be a regular file (not a pipe, a device or a socket)"),
        ("link", "must be a regular file (not a pipe, a device or a socket)"),
        (os.devnull, "must be a regular file (not a pipe, a device or a socket)"),
    ]:
        assert main(["decompose", "--example", "scenario2", "--json", out]) == 2, out
        captured = capsys.readouterr()
        assert f"--json: {rule}" in captured.err and not captured.out, out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fifo", "link"]


def test_json_to_dev_stdout_through_a_pipe_is_refused_up_front(tmp_path):
    proc = bounded.run(
        [sys.executable, "-m", "mpsensor", "decompose", "--example", "scenario2"]
        + ["--json", "/dev/stdout"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        cpu=120,
        check=False,
    )
    assert proc.returncode == 2 and not proc.stdout
    assert "--json: must be a regular file" in proc.stderr and "tmp" not in proc.stderr


def test_report_shows_every_games_verdict_where_none_is_in_scope(smoke_file, tmp_path, capsys):
    """The smoke grid's N = 6 games are out of scope: the terminal shows the
    all-games verdict report.md has, not only "no games in scope" (new-user review)."""
    assert main(["report", str(smoke_file), "--out", str(tmp_path / "rep")]) == 0
    lines = capsys.readouterr().out.splitlines()
    i = next(j for j, ln in enumerate(lines) if "N < N_min not guaranteed" in ln)
    assert lines[i].endswith("no games in scope")
    assert lines[i + 1].strip().startswith("all games: shown: 1 of 4 games not ended by 2 T_u")
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "shown: 1 of 4 games not ended by 2 T_u" in md
