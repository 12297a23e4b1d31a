"""Every script in examples/ runs as written, makes a figure, and is a gallery page.

Each runs in a scratch directory (nothing may be written there) with the Agg
backend; a small runner counts the matplotlib figures it makes (with pyplot
or :class:`matplotlib.figure.Figure` directly, as :mod:`mpsensor.plotting`
does) that end up with at least one axes.
"""

from __future__ import annotations

import ast
import os
import re
import sys

import bounded  # CPU-time bounds, not wall-clock ones
import pytest
from conftest import EXAMPLES as EXAMPLES_DIR  # noqa: E402

EXAMPLES = sorted(EXAMPLES_DIR.glob("*.py"))

RUNNER = """
import runpy, sys, weakref
import matplotlib
matplotlib.use("Agg")
from matplotlib.figure import Figure
made = []
init = Figure.__init__
def counting_init(self, *args, **kwargs):
    init(self, *args, **kwargs)
    made.append(self)
Figure.__init__ = counting_init
sys.argv = [sys.argv[1]]
runpy.run_path(sys.argv[0], run_name="__main__")
print("FIGURES", sum(1 for f in made if f.axes))
"""


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs_and_makes_a_figure(script, tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = bounded.run(
        [sys.executable, "-c", RUNNER, str(script)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        cpu=300,
        check=False,
        env=env,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
    out, _, count = proc.stdout.rpartition("FIGURES ")
    assert out.strip(), "an example prints what it computes"
    assert int(count) >= 1, f"{script.name} makes no figure"
    assert list(tmp_path.iterdir()) == []  # nothing written to the working directory


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_is_a_gallery_page(script):
    doc = ast.get_docstring(ast.parse(script.read_text()), clean=False) or ""
    lines = doc.strip("\n").splitlines()
    assert len(lines) > 3, f"{script.name}: a docstring with a title and a description"
    title, rule = lines[0], lines[1]
    assert re.fullmatch(r"=+", rule) and len(rule) == len(title), f"{script.name}: RST title"
    assert f"python examples/{script.name}" in doc, "the docstring says how to run it"


def test_the_gallery_has_a_header():
    readme = EXAMPLES[0].parent / "README.rst"
    assert readme.read_text().splitlines()[1].startswith("=")
