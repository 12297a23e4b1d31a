"""The README's quick start runs and prints what the README says it prints."""

from __future__ import annotations

import contextlib
import io
import re

from conftest import ROOT


def _blocks() -> tuple[str, str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    quick = text.split("## Quick start", 1)[1]
    code = re.search(r"```python\n(.*?)```", quick, re.S)
    shown = re.search(r"It prints.*?```text\n(.*?)```", quick, re.S)
    assert code is not None and shown is not None
    return code.group(1), shown.group(1)


def test_the_quick_start_prints_what_the_readme_shows(monkeypatch):
    code, shown = _blocks()
    out = io.StringIO()
    monkeypatch.chdir(ROOT)  # the snippet reads problems/scenario2.toml, relative to the clone
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md quick start", "exec"), {"__name__": "quickstart"})
    assert out.getvalue() == shown
