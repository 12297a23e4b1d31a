"""Packaging: the version in one place, LICENSE, py.typed, the changelog, the extras."""

from __future__ import annotations

import importlib.metadata
import re
import subprocess
import sys
import tomllib
import zipfile

import pytest
from conftest import ROOT

import mpsensor
from mpsensor.cli import main

PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_the_version_is_written_once():
    project = PYPROJECT["project"]
    assert "version" not in project and "version" in project["dynamic"]
    assert PYPROJECT["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "mpsensor.__version__"}
    assert re.fullmatch(r"\d+\.\d+\.\d+", mpsensor.__version__)
    # no other file spells the version out
    literal = re.compile(rf"""version\s*=\s*["']{re.escape(mpsensor.__version__)}["']""")
    hits = [
        p
        for p in [*ROOT.glob("*.toml"), *ROOT.glob("*.py"), *(ROOT / "mpsensor").rglob("*.py")]
        if literal.search(p.read_text(encoding="utf-8"))
    ]
    assert hits == [], hits
    assert importlib.metadata.version("mpsensor") == mpsensor.__version__


def test_cli_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"mpsensor {mpsensor.__version__}"


def test_license_is_the_mit_license_pyproject_names():
    text = (ROOT / "LICENSE").read_text()
    assert PYPROJECT["project"]["license"] == {"text": "MIT"}
    assert text.startswith("MIT License\n")
    assert "Permission is hereby granted, free of charge" in text
    assert 'THE SOFTWARE IS PROVIDED "AS IS"' in text


def test_py_typed_is_shipped():
    assert (ROOT / "mpsensor" / "py.typed").is_file()
    assert "py.typed" in PYPROJECT["tool"]["setuptools"]["package-data"]["mpsensor"]


def test_changelog_has_the_released_and_the_unreleased_version():
    text = (ROOT / "CHANGELOG.md").read_text()
    heads = re.findall(r"(?m)^## \[([^\]]+)\]", text)
    assert heads[0] == "Unreleased" and mpsensor.__version__ in heads
    for issue in range(10, 16):
        assert f"issue {issue}" in text


def test_the_test_extra_includes_the_docs_extra():
    extras = PYPROJECT["project"]["optional-dependencies"]
    names = {re.split(r"[<>=\[ ]", d)[0] for d in extras["docs"]}
    chosen = {"sphinx", "pydata-sphinx-theme", "numpydoc", "sphinx-gallery", "myst-parser"}
    # and MathJax's files for the offline site (docs/_ext/offline_math.py, issue 24)
    assert names == chosen | {"sphinx-mathjax-offline"}
    assert "mpsensor[docs]" in extras["test"]


@pytest.mark.slow
def test_the_wheel_ships_py_typed_license_and_the_version(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(ROOT)],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    (wheel,) = tmp_path.glob("mpsensor-*.whl")
    assert wheel.name.startswith(f"mpsensor-{mpsensor.__version__}-")
    names = zipfile.ZipFile(wheel).namelist()
    assert "mpsensor/py.typed" in names
    assert any(n.endswith("LICENSE") for n in names)


def test_the_examples_are_a_build_step_not_a_second_copy():
    # problems/ is the one source: setup.py copies it into the wheel, MANIFEST.in into the sdist
    assert not (ROOT / "mpsensor" / "_problems").exists()
    assert "problems" in (ROOT / "setup.py").read_text()
    assert "recursive-include problems *.toml" in (ROOT / "MANIFEST.in").read_text()


@pytest.mark.slow
def test_the_wheel_ships_the_example_files_of_problems(tmp_path):
    import shutil

    src = tmp_path / "src"  # a copy: pip builds in the source folder, never in the clone
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(".git", "build", "*.egg-info", "docs"))
    proc = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(src)],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    (wheel,) = tmp_path.glob("mpsensor-*.whl")
    with zipfile.ZipFile(wheel) as z:
        shipped = {
            n.removeprefix("mpsensor/_problems/"): z.read(n)
            for n in z.namelist()
            if n.startswith("mpsensor/_problems/")
        }
    problems = ROOT / "problems"
    expected = {p.relative_to(problems).as_posix(): p for p in problems.rglob("*.toml")}
    assert sorted(shipped) == sorted(expected) and "scenario2.toml" in shipped
    for name, data in shipped.items():
        assert data == expected[name].read_bytes(), name


def test_the_default_install_leaves_out_what_the_main_job_never_imports():
    """Issue 24's slim install: cvxpy without its default solvers (clarabel solves every
    cvxpy problem here) and Parquet support as an extra that the test extra pulls in."""
    deps = {re.split(r"[<>=\[ ]", d)[0] for d in PYPROJECT["project"]["dependencies"]}
    assert "cvxpy-base" in deps and "clarabel" in deps
    assert not deps & {"cvxpy", "pyarrow", "scs", "osqp", "highspy"}
    extras = PYPROJECT["project"]["optional-dependencies"]
    assert extras["parquet"] == ["pyarrow>=14"] and "mpsensor[parquet]" in extras["test"]


def test_every_cvxpy_problem_is_solved_by_clarabel():
    """What makes cvxpy-base enough: no cvxpy solve without ``solver=cp.CLARABEL``."""
    users = [p for p in (ROOT / "mpsensor").rglob("*.py") if "import cvxpy" in p.read_text()]
    assert users  # the check below would pass vacuously otherwise
    for path in users:
        solves = [ln for ln in path.read_text().splitlines() if ".solve(" in ln]
        assert solves, path.name
        for line in solves:
            assert "solver=cp.CLARABEL" in line, f"{path.name}: {line.strip()}"
