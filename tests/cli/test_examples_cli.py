"""``python -m mpsensor``, ``--example NAME`` (the packaged scenarios) and ``did you mean``."""

from __future__ import annotations

import sys

import bounded  # CPU-time bounds, not wall-clock ones
import pytest
from conftest import PROBLEMS, ROOT

from mpsensor import examples
from mpsensor.cli import main
from mpsensor.errors import InvalidArgumentError


def test_python_dash_m_mpsensor_is_the_command():
    proc = bounded.run(
        [sys.executable, "-m", "mpsensor", "coverage", "--example", "scenario2", "--k", "2"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        cpu=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert "P_S^2     0.2010" in proc.stdout
    bad = bounded.run(
        [sys.executable, "-m", "mpsensor", "rn"], capture_output=True, text=True, cpu=120
    )
    assert bad.returncode == 2 and "(did you mean 'run'?)" in bad.stderr


def test_the_example_names_are_the_files_of_problems():
    files = sorted(
        p.relative_to(PROBLEMS).with_suffix("").as_posix() for p in PROBLEMS.rglob("*.toml")
    )
    assert list(examples.names()) == files
    assert "scenario2" in examples.names("scenario") and "sweeps/smoke" in examples.names("sweep")
    assert not set(examples.names("scenario")) & set(examples.names("sweep"))
    assert examples.path("scenario2").read_bytes() == (PROBLEMS / "scenario2.toml").read_bytes()
    assert examples.path("sweeps/smoke.toml") == examples.path("sweeps/smoke")


def test_an_unknown_example_names_the_closest():
    with pytest.raises(InvalidArgumentError, match=r"did you mean 'scenario2'.*got 'scenari2'"):
        examples.path("scenari2")
    with pytest.raises(InvalidArgumentError, match="must be one of"):
        examples.path("sweeps/smoke", kind="scenario")


def test_example_flag_is_the_same_as_the_file(capsys):
    assert main(["coverage", "--example", "scenario2"]) == 0
    by_name = capsys.readouterr().out.splitlines()[2]
    assert main(["coverage", str(PROBLEMS / "scenario2.toml")]) == 0
    assert capsys.readouterr().out.splitlines()[2] == by_name
    assert by_name.startswith("P_S^3")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["coverage"], "scenario: is required: a scenario file (TOML) or --example NAME"),
        (["coverage", "x.toml", "--example", "scenario2"], "--example: must not be given with"),
        (["place", "--example", "sweeps/smoke"], "--example: must be one of"),
        (["run", "--example", "scenaro2"], "(did you mean 'scenario2'"),
        (["sweep", "--out", "x.jsonl"], "spec: is required: a sweep spec file (TOML) or --example"),
        (["sweep", "--example", "scenario2", "--out", "x.jsonl"], "--example: must be one of"),
    ],
)
def test_example_errors(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"mpsensor {argv[0]}: error: ") and message in err


@pytest.mark.parametrize(
    ("argv", "hint"),
    [
        (["rnu"], "(did you mean 'run'?)"),
        (["coverage", "--example", "scenario2", "--stpe", "0.1"], "(did you mean '--step'?)"),
        (["run", "--example", "scenario2", "--policy", "rewrd"], "(did you mean 'reward'?)"),
    ],
)
def test_did_you_mean_for_a_mistyped_word(capsys, argv, hint):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert hint in err and "error:" in err


def test_no_suggestion_for_a_word_far_from_every_choice(capsys):
    with pytest.raises(SystemExit):
        main(["xyzzy"])
    assert "did you mean" not in capsys.readouterr().err


def test_a_mistyped_scenario_key_names_the_closest(tmp_path, capsys):
    text = (PROBLEMS / "scenario2.toml").read_text()
    bad = tmp_path / "typo.toml"
    bad.write_text(text.replace("\nk_partial =", "\nk_partal =", 1))
    assert main(["coverage", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "k_partal: unknown key (allowed: " in err and "(did you mean 'k_partial'?)" in err
    bad.write_text(text + "\nzzzzzz = 1\n")
    assert main(["coverage", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "zzzzzz: unknown key" in err and "did you mean" not in err


def test_the_no_targets_warning_is_printed_once(tmp_path, capsys):
    text = (PROBLEMS / "scenario2.toml").read_text()
    bare = tmp_path / "bare.toml"
    bare.write_text(
        text[: text.index("[[targets]]")].replace('name = "scenario2"', 'name = "bare"')
    )
    argv = ["run", str(bare), "--no-figures", "--out", str(tmp_path / "out")]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert err.count("has no targets") == 1, err
    assert main([*argv, "--quiet"]) == 0
    assert capsys.readouterr().err.count("has no targets") == 1


def test_progress_is_a_plain_line_when_stderr_is_not_a_terminal(tmp_path, capsys, monkeypatch):
    import mpsensor.cli._progress as progress

    argv = ["run", "--example", "scenario2", "--t-max", "1", "--no-figures"]
    assert main([*argv, "--out", str(tmp_path / "a")]) == 0  # 30 s: no line in a short game
    assert "simulating" not in capsys.readouterr().err
    monkeypatch.setattr(progress, "PLAIN_INTERVAL", 0.0)
    assert main([*argv, "--out", str(tmp_path / "b")]) == 0
    lines = [ln for ln in capsys.readouterr().err.splitlines() if "simulating" in ln]
    assert lines and "\r" not in "".join(lines)
    assert lines[-1].startswith("mpsensor run: simulating scenario2: 100% (1.00/1 s) after ")
    assert main([*argv, "--out", str(tmp_path / "c"), "--quiet"]) == 0
    assert "simulating" not in capsys.readouterr().err


def test_plain_progress_counts_like_tqdm(capsys):
    from mpsensor.cli._common import command_logging
    from mpsensor.cli._progress import PlainProgress

    with command_logging("place", 0, False), PlainProgress("placing", 4, interval=0.0) as bar:
        bar.update(1)
        bar.total, bar.n = 5, 2
        bar.refresh()
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("mpsensor place: placing: 25% (1/4) after ")
    assert err[1].startswith("mpsensor place: placing: 40% (2/5) after ")
    assert len(err) == 3  # and the last line at close


def test_scenario_errors_add_the_sensor_and_target_numbers(tmp_path, capsys):
    text = (PROBLEMS / "scenario2.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("\nradius = 1.5", "\nradius = -1.5", 1))
    assert main(["coverage", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "sensors[1].radius: must be > 0, got -1.5 (sensor 2)" in err
