"""The README's commands and code blocks run as written."""

from __future__ import annotations

import re
import shlex

import pytest
from conftest import ROOT

from mpsensor.cli import main

README = (ROOT / "README.md").read_text()


def _blocks(lang):
    return re.findall(rf"```{lang}\n(.*?)```", README, flags=re.S)


def test_readme_starts_with_the_two_commands():
    bash = _blocks("bash")
    assert bash[0].strip().startswith("python -m pip install . && mpsensor ")
    assert bash[1].strip() == "python -m pip install '.[test]' && python -m pytest"
    assert README.index("```bash") < README.index("```python")


def test_readme_main_job_command_runs(monkeypatch, capsys, tmp_path):
    cmd = _blocks("bash")[0].strip().split("&&", 1)[1].split()
    assert cmd[:2] == ["mpsensor", "run"]
    # run from a scratch directory (the command writes runs/<name>/ there)
    args = [str(ROOT / a) if a.endswith(".toml") else a for a in cmd[1:]]
    monkeypatch.chdir(tmp_path)
    assert main([*args, "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "Table 5.1" in out and "terminated" in out
    assert (tmp_path / "runs" / "scenario2" / "events.csv").exists()


@pytest.mark.parametrize("code", _blocks("python"))
def test_readme_python_blocks_run(code, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    exec(compile(code, "README.md", "exec"), {"__name__": "__readme__"})
    out = capsys.readouterr().out
    assert "P_S^2" in out


def test_readme_quick_start_is_short():
    assert len(_blocks("python")[0].strip().splitlines()) <= 20


@pytest.mark.parametrize(
    "line", [ln for b in _blocks("bash")[2:] for ln in b.splitlines() if ln.startswith("mpsensor")]
)
def test_readme_cli_examples_run(line, monkeypatch):
    monkeypatch.chdir(ROOT)
    args = shlex.split(line)[1:]
    if args == ["--help"]:
        with pytest.raises(SystemExit) as exc:
            main(args)
        assert exc.value.code == 0
    else:
        assert main(args) == 0


def test_readme_quick_start_prints_what_the_readme_shows(monkeypatch, capsys):
    """The output shown under the quick start is what it prints (exact values and
    a seeded Monte Carlo: the same on any machine)."""
    quick = README.split("## Quick start", 1)[1]
    shown = re.search(r"It prints.*?```text\n(.*?)```", quick, flags=re.S)
    assert shown is not None
    monkeypatch.chdir(ROOT)
    exec(compile(_blocks("python")[0], "README.md", "exec"), {"__name__": "__readme__"})
    assert capsys.readouterr().out == shown.group(1)


def test_readme_lists_every_subcommand():
    # the features list's command line names each command the parser has
    # (it once left out `replay`: a new-user review)
    from mpsensor.cli.parser import build_parser

    listed = re.search(r"\*\*Command line\*\*: `mpsensor ([^`]*)`", README).group(1)
    sub = build_parser()._subparsers._group_actions[0].choices  # type: ignore[union-attr]
    assert [c.strip() for c in " ".join(listed.split()).split("|")] == list(sub)
