"""The mpsensor command line: output, JSON, exit codes, clean errors."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from conftest import ROOT

from mpsensor.cli import main

SC2 = str(ROOT / "problems" / "scenario2.toml")
BOUNDS = "--L 10 --r 1 --k 3 --M 2 --vt-min 0.3 --vt-mean 0.4 --vp-mean 0.8 --vp-max 1".split()


def test_coverage_prints_every_field(capsys, tmp_path):
    out_json = tmp_path / "cov.json"
    assert main(["coverage", SC2, "--k", "2", "--json", str(out_json)]) == 0
    out = capsys.readouterr().out
    for field in ("P_S^2", "model", "geometry", "step", "method", "time", "paper", "ray"):
        assert field in out
    data = json.loads(out_json.read_text())
    assert data["k"] == 2 and data["method"] == "sweep" and 0 < data["value"] < 1
    assert list(data) == [
        "scenario", "file", "value", "k", "model", "geometry", "boundary_step", "method",
        "wall_time", "n_sensors", "side",
    ]  # fmt: skip
    assert f"{data['value']:.12f}" in out


def test_coverage_step_and_limit_override_the_scenario(capsys, tmp_path):
    out_json = tmp_path / "cov.json"
    assert main(["coverage", SC2, "--limit", "--model", "isotropic", "--json", str(out_json)]) == 0
    out = capsys.readouterr().out
    assert "limit db -> 0" in out and "isotropic" in out
    data = json.loads(out_json.read_text())
    assert data["boundary_step"] == "limit" and data["model"] == "isotropic"
    assert main(["coverage", SC2, "--step", "0.5", "--geometry", "chord"]) == 0
    out = capsys.readouterr().out
    assert "0.5 m (80 intercepts)" in out and "chord" in out


def test_coverage_methods_agree(capsys):
    values = []
    for method in ("sweep", "cone_union", "inclusion_exclusion"):
        assert main(["coverage", SC2, "--k", "3", "--step", "0.5", "--method", method]) == 0
        line = next(ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("P_S^3"))
        values.append(float(line.split()[1]))
    assert max(values) - min(values) < 1e-11


def test_coverage_k_larger_than_n_is_a_clean_error(capsys):
    assert main(["coverage", SC2, "--k", "9"]) == 2
    err = capsys.readouterr().err
    assert "k: must be <= the number of sensors" in err
    assert "Traceback" not in err
    assert err.startswith("mpsensor coverage: error: --k: must be <= the number of sensors (N=5)")


def test_coverage_names_the_files_k_when_no_flag_gave_it(tmp_path, capsys):
    # the file's k is the file's key, not a flag the user never gave (a new-user review)
    path = tmp_path / "k9.toml"
    path.write_text(open(SC2).read().replace("k = 3 ", "k = 9 ", 1))
    assert main(["coverage", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(
        "mpsensor coverage: error: k: must be <= the number of sensors (N=5), got 9"
    )


def test_coverage_bad_file_exit_code_and_message(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        "schema_version = 1\nk = 0\n[workspace]\nside = 10.0\n"
        "[[sensors]]\nposition = [1.0, 1.0]\nradius = -1.0\n"
    )
    proc = subprocess.run(
        [sys.executable, "-m", "mpsensor.cli", "coverage", str(bad)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "sensors[0].radius: must be > 0" in proc.stderr
    assert "k: must be >= 1" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_bounds_prints_n_min_t_u_and_table(capsys):
    assert main(["bounds", *BOUNDS]) == 0
    out = capsys.readouterr().out
    assert "N_min = 21" in out and "T_u(N = 21)" in out
    rows = [ln.split() for ln in out.splitlines() if ln.strip()[:1].isdigit()]
    assert [int(r[0]) for r in rows] == [1, 2]  # floor(L / 4r) = 2 rings
    assert int(rows[0][1]) == 20 and int(rows[1][1]) == 32


def test_bounds_as_printed_differs(capsys):
    main(["bounds", *BOUNDS])
    corrected = capsys.readouterr().out
    main(["bounds", *BOUNDS, "--as-printed"])
    printed = capsys.readouterr().out
    assert "as printed" in printed and corrected != printed


def test_bounds_warns_below_n_min(capsys):
    assert main(["bounds", *BOUNDS, "--N", "5"]) == 0
    assert "N < N_min" in capsys.readouterr().out


def test_bounds_bad_speeds_clean_error(capsys):
    args = ["bounds", *BOUNDS[:-4], "--vp-mean", "0.3", "--vp-max", "0.35"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "--vp-max: must be > --vt-mean (0.4)" in err


@pytest.mark.parametrize(
    "changes, message",
    [
        (["--r", "-1"], "--r: must be > 0, got -1.0"),
        (["--k", "1"], "--k: must be >= 2, got 1"),
        (["--M", "0"], "--M: must be >= 1, got 0"),
        (["--N", "0"], "--N: must be >= 1, got 0"),
        (["--vt-min", "0.5"], "--vt-mean: must be >= --vt-min (0.5), got 0.4"),
        (["--vp-mean", "1.8"], "--vp-mean: must be <= --vp-max (1.0), got 1.8"),
    ],
)
def test_bounds_errors_name_the_flags(capsys, changes, message):
    args = list(BOUNDS)
    for flag, value in zip(changes[::2], changes[1::2], strict=True):
        if flag in args:
            args[args.index(flag) + 1] = value
        else:
            args += [flag, value]
    assert main(["bounds", *args]) == 2
    assert capsys.readouterr().err.strip() == f"mpsensor bounds: error: {message}"


def test_help_lists_subcommands(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "coverage" in out and "bounds" in out
    for sub in ("coverage", "bounds"):
        with pytest.raises(SystemExit):
            main([sub, "--help"])
        assert "example:" in capsys.readouterr().out


def test_place_prints_table_writes_figure_and_json(capsys, tmp_path):
    png, js = tmp_path / "p.png", tmp_path / "p.json"
    args = ["place", SC2, "--method", "ipopt", "--method", "lloyd", "--starts", "2"]
    assert main([*args, "--plot", str(png), "--json", str(js)]) == 0
    out = capsys.readouterr().out
    assert "ipopt" in out and "lloyd" in out and "P_S^2" in out
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"
    data = json.loads(js.read_text())
    assert set(data["results"]) == {"ipopt", "lloyd"}
    assert data["results"]["ipopt"]["objective"] > data["results"]["lloyd"]["objective"]
    lloyd = data["results"]["lloyd"]  # the PlacementResult record, serialised
    assert lloyd["method"] == "lloyd" and lloyd["status"] == "optimal"
    assert lloyd["surrogate_objective"] is None and lloyd["stats"]["solver"] == "lloyd"
    assert len(lloyd["positions"]) == 5 and lloyd["max_violation"] == 0.0


def test_place_bad_separation_is_a_clean_error(capsys):
    assert main(["place", SC2, "--separation", "-2"]) == 2
    assert "--separation: must be >= 0" in capsys.readouterr().err  # names the flag


def test_decompose_prints_counts_and_writes_figure(capsys, tmp_path):
    png, js = tmp_path / "d.png", tmp_path / "d.json"
    assert main(["decompose", SC2, "--sensor", "2", "--plot", str(png), "--json", str(js)]) == 0
    out = capsys.readouterr().out
    assert "observation" in out and "components   1" in out
    data = json.loads(js.read_text())
    n_cells = int(next(ln.split()[1] for ln in out.splitlines() if ln.startswith("cells")))
    assert len(data["cells"]) == n_cells
    assert any(c["kind"] == "observation" for c in data["cells"])
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_decompose_bad_sensor_index(capsys):
    assert main(["decompose", SC2, "--sensor", "7"]) == 2
    assert "--sensor: must be in 1..5" in capsys.readouterr().err


def _choices(parser, command: str, flag: str) -> list[str] | None:
    sub = parser._subparsers._group_actions[0].choices[command]
    (action,) = [a for a in sub._actions if flag in a.option_strings]
    return action.choices


def test_the_choices_are_the_enums():
    """Every choice list of the command line is its vocabulary's enum (one list)."""
    from mpsensor.cli import build_parser
    from mpsensor.cli.decompose import TrackSource
    from mpsensor.coverage import CoverageMethod
    from mpsensor.scenario.settings import (
        Controller,
        CoverageModel,
        PlacementMethod,
        PolicyName,
        TrackGeometry,
    )

    parser = build_parser()
    values = {
        ("coverage", "--model"): CoverageModel,
        ("coverage", "--geometry"): TrackGeometry,
        ("coverage", "--method"): CoverageMethod,
        ("run", "--policy"): PolicyName,
        ("run", "--controller"): Controller,
        ("decompose", "--tracks"): TrackSource,
    }
    for (command, flag), vocabulary in values.items():
        assert _choices(parser, command, flag) == [m.value for m in vocabulary], (command, flag)
    assert _choices(parser, "place", "--method") == [*(m.value for m in PlacementMethod), "all"]


def test_one_module_per_command():
    """Each subcommand is a module of mpsensor.cli with its parser and its body."""
    from mpsensor.cli import build_parser
    from mpsensor.cli.parser import COMMANDS

    names = [m.__name__.rsplit(".", 1)[1] for m in COMMANDS]
    assert names == [
        "coverage",
        "bounds",
        "place",
        "decompose",
        "run",
        "sweep",
        "report",
        "replay",
    ]
    parser = build_parser()
    subs = parser._subparsers._group_actions[0].choices
    assert list(subs) == names
    for module in COMMANDS:
        name = module.__name__.rsplit(".", 1)[1]
        assert subs[name].get_default("func") is module.run


def test_python_m_mpsensor_cli():
    proc = subprocess.run(
        [sys.executable, "-m", "mpsensor.cli", "bounds", *BOUNDS],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert proc.returncode == 0 and proc.stdout.startswith("Theorem 4.1, corrected")


def test_bounds_says_the_ring_table_does_not_lower_n_min(capsys):
    """N_1 < N_min in the table (40 < 41): a line says termination still needs
    N >= N_min (new-user review)."""
    args = "--L 100000 --r 5000 --k 3 --M 10 --vt-min 5 --vt-mean 7 --vp-mean 15 --vp-max 20"
    assert main(["bounds", *args.split()]) == 0
    out = capsys.readouterr().out
    assert "N_min = 41" in out and "  1    40 " in out
    assert "termination itself needs N >= N_min)" in out.splitlines()[-1]


def test_coverage_json_has_the_k_partial_value_it_prints(tmp_path, capsys):
    """``coverage --json`` writes the P_S^k_partial line it prints (new-user review)."""
    import json

    out = tmp_path / "c.json"
    assert main(["coverage", "--example", "scenario2", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    (line,) = [ln for ln in printed.splitlines() if ln.startswith("P_S^2 ")]
    record = json.loads(out.read_text())
    assert record["k"] == 3 and record["k_partial"]["k"] == 2
    assert f"{record['k_partial']['value']:.12f}" == line.split()[1]
