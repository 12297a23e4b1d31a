"""Issue 25, the security model (docs/guide/security.rst): solver options on an
allow-list, no environment text in the JIT's shell command, no write through a
symbolic link, names escaped before printing, ``--dpi`` bounded."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import bounded  # CPU-time bounds, not wall-clock ones
import numpy as np
import pytest

from mpsensor._casadi import TRUSTED_ENV, check_solver_options
from mpsensor.cli._common import (
    MAX_DPI,
    MAX_GIF_DPI,
    check_dpi,
    command_logging,
    print_rows,
    printable,
)
from mpsensor.errors import InvalidArgumentError
from mpsensor.io import atomic_write_text, write_json
from mpsensor.io.files import atomic_path, open_append

ROOT = Path(__file__).resolve().parents[1]
SC2 = str(ROOT / "problems" / "scenario2.toml")

# --------------------------------------------------------------------------
# 1. solver options on an allow-list

REFUSED = [
    {"output_file": "/tmp/anywhere.txt"},
    {"ipopt.output_file": "/tmp/anywhere.txt"},
    {"option_file_name": "/etc/passwd"},
    {"ipopt.option_file_name": "/tmp/ipopt.opt"},
    {"hsllib": "/tmp/evil.so"},
    {"ipopt.pardisolib": "/tmp/evil.so"},
    {"linear_solver": "ma27"},
    {"compiler": "shell"},
    {"jit": True},
    {"jit_options": {"compiler": "gcc"}},
    {"qpsol_options": {"dump_dir": "/tmp"}},
    {"dump": True},
    {"print_level": "5; rm"},  # text where a number is due
    {"tol": float("nan")},
    {"max_iter": float("inf")},
    {"acceptable_tol": [1e-3]},
    {"iteration_callback": print},
]


@pytest.mark.parametrize("options", REFUSED, ids=[next(iter(o)) for o in REFUSED])
def test_file_library_and_compiler_options_are_refused_in_one_line(monkeypatch, options):
    monkeypatch.delenv(TRUSTED_ENV, raising=False)
    with pytest.raises(InvalidArgumentError) as err:
        check_solver_options("options", options)
    text = str(err.value)
    assert "\n" not in text and text.startswith(f"options[{next(iter(options))!r}]")
    assert ", got " in text


def test_numeric_tolerance_and_listed_options_pass_unchanged(monkeypatch):
    monkeypatch.delenv(TRUSTED_ENV, raising=False)
    opts = {
        "max_iter": 5,
        "ipopt.tol": 1e-8,
        "acceptable_tol": 1e-4,
        "sb": "yes",
        "linear_solver": "mumps",
        "hessian_approximation": "limited-memory",
        "jit": False,
        "qpsol": "qrqp",
        "qpsol_options": {"max_iter": 3, "print_iter": False},
        "print_level": np.int64(0),
    }
    assert check_solver_options("options", opts) == opts


def test_the_trusted_switch_is_the_keyword_or_the_environment_variable(monkeypatch):
    opts = {"output_file": "/tmp/x.txt", "linear_solver": "ma57", "hsllib": "libhsl.so"}
    monkeypatch.delenv(TRUSTED_ENV, raising=False)
    with pytest.raises(InvalidArgumentError):
        check_solver_options("options", opts)
    assert check_solver_options("options", opts, trusted=True) == opts
    for value in ("0", "yes", "true", ""):
        monkeypatch.setenv(TRUSTED_ENV, value)
        with pytest.raises(InvalidArgumentError):
            check_solver_options("options", opts)
    monkeypatch.setenv(TRUSTED_ENV, "1")
    assert check_solver_options("options", opts) == opts
    with pytest.raises(InvalidArgumentError):  # the keyword wins over the variable
        check_solver_options("options", opts, trusted=False)


@pytest.mark.parametrize(
    "options",
    [
        {"compiler": "rm -rf /tmp/x"},
        {"jit_options": {"compiler": "sh -c 'touch /tmp/x'"}},
        {"jit": True, "jit_options": {"flags": ["-O2; touch /tmp/x"]}},
        {"jit": "yes"},
    ],
)
def test_even_trusted_no_option_runs_a_program_of_the_callers_choosing(options):
    with pytest.raises(InvalidArgumentError):
        check_solver_options("options", options, trusted=True)


def test_placement_mpc_and_track_fit_refuse_before_any_file_is_written(tmp_path, monkeypatch):
    from mpsensor.control.mpc import UnicycleMPC
    from mpsensor.placement import PlacementProblem, solve_placement
    from mpsensor.scenario import Workspace
    from mpsensor.tracks import fit_track

    monkeypatch.delenv(TRUSTED_ENV, raising=False)
    out = tmp_path / "ipopt.out"
    problem = PlacementProblem(Workspace(10.0), (1.0, 1.1), 2, boundary_step=0.5)
    for method in ("ipopt", "sqp"):
        with pytest.raises(InvalidArgumentError, match=r"^options\['output_file'\]: "):
            solve_placement(problem, method=method, n_starts=1, options={"output_file": str(out)})
    with pytest.raises(InvalidArgumentError, match=r"^solver_options\['ipopt.hsllib'\]: "):
        UnicycleMPC(1.0, 2.0, solver="ipopt", solver_options={"ipopt.hsllib": str(out)})
    with pytest.raises(InvalidArgumentError, match=r"^solver_options\['solver_path'\]: "):
        fit_track([0.0, 1.0, 2.0], [[0, 0], [1, 0], [2, 0]], solver_options={"solver_path": "x"})
    assert not out.exists()


# --------------------------------------------------------------------------
# 2. TMPDIR never reaches the shell of the JIT

_JIT_SCRIPT = """
import casadi as ca
from mpsensor._casadi import in_jit_dir, jit_options, _jit_dir
opts = jit_options()
x = ca.SX.sym("x")
with in_jit_dir():
    f = ca.Function("f", [x], [x * x], opts)
print(bool(opts), float(f(3.0)), _jit_dir())
"""


def test_a_hostile_tmpdir_runs_nothing(tmp_path):
    hostile = tmp_path / "x;touch P;#"
    hostile.mkdir()
    env = dict(os.environ, TMPDIR=str(hostile), PYTHONPATH=str(ROOT))
    env.pop(TRUSTED_ENV, None)
    run = bounded.run(
        [sys.executable, "-c", _JIT_SCRIPT],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        cpu=120,
    )
    assert run.returncode == 0, run.stderr
    jit, value, folder = run.stdout.split()
    assert value == "9.0"
    assert list(tmp_path.rglob("P")) == []
    if jit == "True":  # a compiler is here: the JIT ran, in a folder of no TMPDIR text
        assert folder.startswith(("/tmp/mpsensor-jit-", "/var/tmp/mpsensor-jit-"))
        assert ";" not in folder and "touch" not in folder


def test_the_jit_folder_an_earlier_process_made_is_used_again(tmp_path, monkeypatch):
    """A second process finds the private folder made by the first one and JIT-compiles
    in it (a FileExistsError was once caught as an OSError, so every later process
    skipped the folder and ran CasADi's virtual machine: 5.0 s vs 3.5 s for Scenario 2's
    placement on a quiet machine)."""
    import mpsensor._casadi as C

    monkeypatch.setattr(C, "JIT_BASES", (str(tmp_path),))
    monkeypatch.setattr(C, "_JIT_DIR", None)
    first = C._jit_dir()
    assert first == os.path.join(str(tmp_path), f"mpsensor-jit-{os.getuid()}")
    monkeypatch.setattr(C, "_JIT_DIR", None)  # a new process: the folder exists now
    assert C._jit_dir() == first
    os.chmod(first, 0o755)  # no longer private: refused
    monkeypatch.setattr(C, "_JIT_DIR", None)
    assert C._jit_dir() is None


# --------------------------------------------------------------------------
# 3. no file is written through a symbolic link


@pytest.fixture
def planted(tmp_path):
    """An output folder with a planted link ``out/report.json -> victim.txt``."""
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.json").symlink_to(victim)
    return out, victim


def test_the_writers_refuse_a_planted_symlink(planted):
    out, victim = planted
    link = out / "report.json"
    for write in (
        lambda: write_json(link, {"a": 1}),
        lambda: atomic_write_text(link, "x"),
        lambda: open_append(link),
    ):
        with pytest.raises(InvalidArgumentError, match="must not be a symbolic link"):
            write()
    with pytest.raises(InvalidArgumentError), atomic_path(link) as tmp:
        tmp.write_text("x")  # pragma: no cover
    assert victim.read_text() == "precious\n" and link.is_symlink()
    assert sorted(p.name for p in out.iterdir()) == ["report.json"]  # no temporary left


def test_follow_symlink_replaces_the_named_links_target_atomically(planted):
    out, victim = planted
    link = out / "report.json"
    write_json(link, {"a": 1}, follow_symlink=True)
    assert link.is_symlink() and json.loads(victim.read_text()) == {"a": 1}


def test_atomic_path_and_open_append_write_regular_files(tmp_path):
    with atomic_path(tmp_path / "sub" / "a.bin") as tmp:
        assert tmp.parent == tmp_path / "sub" and tmp.exists()
        tmp.write_bytes(b"abc")
    assert (tmp_path / "sub" / "a.bin").read_bytes() == b"abc"
    with pytest.raises(RuntimeError), atomic_path(tmp_path / "sub" / "a.bin") as tmp:
        tmp.write_bytes(b"torn")
        raise RuntimeError("a writer failed")
    assert (tmp_path / "sub" / "a.bin").read_bytes() == b"abc"
    assert sorted(p.name for p in (tmp_path / "sub").iterdir()) == ["a.bin"]
    for line in ("one\n", "two\n"):
        with open_append(tmp_path / "r.jsonl") as f:
            f.write(line)
    assert (tmp_path / "r.jsonl").read_text() == "one\ntwo\n"


def test_a_figure_is_not_written_through_a_planted_symlink(tmp_path):
    from mpsensor.plotting.workspace import placement_figure
    from mpsensor.scenario import Workspace

    victim = tmp_path / "victim.png"
    victim.write_bytes(b"precious")
    (tmp_path / "fig.png").symlink_to(victim)
    args = (Workspace(10.0), {"a": np.array([[2.0, 2.0]])}, [1.0])
    with pytest.raises(InvalidArgumentError):
        placement_figure(*args, path=tmp_path / "fig.png")
    assert victim.read_bytes() == b"precious"
    placement_figure(*args, path=tmp_path / "new.png")
    assert (tmp_path / "new.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.filterwarnings("ignore:.*truncated:UserWarning")
def test_a_sweep_records_file_that_is_a_symlink_is_refused(tmp_path):
    from mpsensor.sweep import load_sweep_spec, run_sweep

    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    (tmp_path / "games.jsonl").symlink_to(victim)
    spec = load_sweep_spec(ROOT / "problems" / "sweeps" / "smoke.toml")
    for resume in (True, False):
        with pytest.raises(InvalidArgumentError, match="symbolic link"):
            run_sweep(
                spec, executor="serial", out=tmp_path / "games.jsonl", resume=resume, progress=False
            )
    assert victim.read_text() == "precious\n"


# --------------------------------------------------------------------------
# 4. names escaped before printing; --dpi bounded


def test_printable_escapes_what_a_terminal_acts_on():
    name = "s\x1b]0;owned\x07\x1b[2J\u202eevil\x9b"
    shown = printable(name)
    assert shown == "s\\x1b]0;owned\\x07\\x1b[2J\\u202eevil\\x9b"
    assert all(c.isprintable() for c in shown)
    assert printable("Scenario 2 (paper) ä") == "Scenario 2 (paper) ä"
    assert printable("a\nb\tc") == "a\\x0ab\\x09c"
    assert printable("a\nb\tc", keep_lines=True) == "a\nb\tc"


def test_command_output_is_escaped(capsys):
    with command_logging("test", 0, False):
        print("name: \x1b[2Jx")
        print_rows([("scenario", "\x1b]0;t\x07")])
        print("err \x1b[31m", file=sys.stderr)
    out, err = capsys.readouterr()
    assert "\x1b" not in out + err and "\x07" not in out
    assert "name: \\x1b[2Jx\n" in out and "\\x1b]0;t\\x07" in out and "err \\x1b[31m" in err
    print("\x1b")  # restored afterwards
    assert capsys.readouterr().out == "\x1b\n"


def test_dpi_is_bounded():
    assert check_dpi("--dpi", None) is None
    assert check_dpi("--dpi", MAX_DPI) == MAX_DPI
    assert check_dpi("--dpi", MAX_GIF_DPI, animate=True) == MAX_GIF_DPI
    for value, animate in ((MAX_DPI + 1, False), (MAX_GIF_DPI + 1, True), (9, False)):
        with pytest.raises(InvalidArgumentError, match=r"^--dpi: must be"):
            check_dpi("--dpi", value, animate=animate)


def test_run_refuses_a_huge_dpi_at_once(capsys, tmp_path):
    from mpsensor.cli.parser import main

    assert main(["run", SC2, "--dpi", "100000", "--out", str(tmp_path / "o")]) == 2
    assert f"--dpi: must be <= {MAX_DPI}, got 100000" in capsys.readouterr().err
    assert main(["run", SC2, "--animate", "--dpi", "300", "--out", str(tmp_path / "o")]) == 2
    assert f"--dpi: must be <= {MAX_GIF_DPI}" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_the_cli_writes_a_link_the_user_names_through_to_its_target(tmp_path, capsys):
    from mpsensor.cli.parser import main

    target = tmp_path / "real.json"
    target.write_text("{}\n")
    link = tmp_path / "named.json"
    link.symlink_to(target)
    bounds = ["bounds", *"--L 10 --r 1 --k 3 --M 2 --vt-min 0.3 --vt-mean 0.4".split()]
    bounds += "--vp-mean 0.8 --vp-max 1".split()
    assert main([*bounds, "--json", str(link)]) == 0, capsys.readouterr().err
    assert link.is_symlink() and target.read_text() not in ("", "{}\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["named.json", "real.json"]
