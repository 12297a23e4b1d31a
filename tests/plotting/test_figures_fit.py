"""Every figure fits its canvas: no title, label, tick label or legend text is cut.

Each figure that :mod:`mpsensor.plotting` (and :mod:`mpsensor.sweep.figures`)
makes is drawn on small inputs at the resolution it is saved with, and the
window extent of every text that is drawn must lie inside the figure. The
game's figures and the animation's frames are checked as they are saved (a
hook on :meth:`matplotlib.figure.Figure.savefig`). The slow test runs every
example and checks every figure it makes, at the gallery's 100 dpi, and that
the example's closing ``plt.show()`` shows every figure the example keeps in
a variable (a figure made without pyplot is handed to pyplot with
``plt.figure(fig)``).
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import EXAMPLES, ROOT
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.text import Text

from mpsensor.plotting import (
    animate_game,
    decomposition_figure,
    game_figures,
    placement_figure,
)
from mpsensor.scenario import Obstacle, Platform, Workspace

#: A text may overhang the canvas by this much (pixels; antialiasing).
TOLERANCE = 0.5


def _drawn_texts(fig: Figure):
    """The non-empty texts of ``fig`` that a draw shows (tick labels of shown ticks only)."""
    tick_labels, shown = set(), set()
    for ax in fig.axes:
        for axis in ax._axis_map.values():
            for tick in [*axis.majorTicks, *axis.minorTicks]:
                tick_labels |= {id(tick.label1), id(tick.label2)}
            for tick in axis._update_ticks():  # the ticks inside the view limits
                shown |= {id(t) for t in (tick.label1, tick.label2) if t.get_visible()}
    for text in fig.findobj(Text):
        if id(text) in tick_labels and id(text) not in shown:
            continue
        if text.axes is not None and not text.axes.get_visible():
            continue
        if text.get_visible() and text.get_text().strip():
            yield text


def clipped_texts(fig: Figure, dpi: float | str | None = None) -> list[str]:
    """The texts of ``fig`` drawn at ``dpi`` whose box leaves the canvas (described)."""
    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    old = fig.dpi
    if dpi is not None and dpi != "figure":
        fig.set_dpi(float(dpi))
    try:
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        w, h = fig.bbox.width, fig.bbox.height
        out = []
        for text in _drawn_texts(fig):
            e = text.get_window_extent(renderer)
            if min(e.x0, e.y0) < -TOLERANCE or e.x1 > w + TOLERANCE or e.y1 > h + TOLERANCE:
                box = f"({e.x0:.0f}, {e.y0:.0f})-({e.x1:.0f}, {e.y1:.0f})"
                out.append(f"{text.get_text()!r} at {box} on {w:.0f} x {h:.0f} px")
        return out
    finally:
        fig.set_dpi(old)


@pytest.fixture
def saved_clipped(monkeypatch):
    """Check every figure as it is saved (not tight-boxed); the list of clipped texts."""
    found: list[str] = []
    save = Figure.savefig

    def checking_savefig(self, fname, *args, **kwargs):
        if kwargs.get("bbox_inches") != "tight":
            found.extend(f"{fname}: {c}" for c in clipped_texts(self, kwargs.get("dpi")))
        return save(self, fname, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", checking_savefig)
    return found


def test_the_checker_sees_a_clipped_title():
    fig = Figure(figsize=(2.0, 2.0))
    ax = fig.subplots()
    ax.set_title("a title much too long for a figure two inches wide")
    ax.set_xlabel("x (m)")
    clipped = clipped_texts(fig, 100)
    assert any("much too long" in c for c in clipped) and any("x (m)" in c for c in clipped)
    fig.set_layout_engine("constrained")
    ax.set_title("fits")
    assert clipped_texts(fig, 100) == []


@pytest.fixture
def scenario2_result(scenario2_game):
    return scenario2_game


@pytest.mark.parametrize("panels", [1, 2, 3, 4])
def test_placement_figure_fits(panels, tmp_path, saved_clipped):
    ws = Workspace(10.0, [Obstacle([[4, 4], [6, 4], [5, 6]])])
    pos = np.array([[2.0, 2.0], [8.0, 8.0], [2.0, 8.0]])
    placements = {f"method {i}: 0.321": pos for i in range(panels)}
    platforms = [Platform.square(0.3)] * 3
    placement_figure(ws, placements, [1.0, 1.5, 0.5], platforms=platforms, path=tmp_path / "p.png")
    assert (tmp_path / "p.png").is_file()
    assert saved_clipped == []


def test_decomposition_figure_fits(scenario2_result, tmp_path, saved_clipped):
    from mpsensor.decomposition import decompose
    from mpsensor.tracks import fit_track

    scenario, _ = scenario2_result
    track = fit_track([1.70, 5.45], np.array([[0.49, 6.99], [1.56, 8.06]]))
    sensor = scenario.sensors[1]
    dec = decompose(scenario.workspace, sensor.platform, scenario.radii[1], [track])
    decomposition_figure(dec, scenario.workspace, path=tmp_path / "d.png")
    assert (tmp_path / "d.png").is_file()
    assert saved_clipped == []


def test_game_figures_and_animation_frames_fit(scenario2_result, tmp_path, saved_clipped):
    _, result = scenario2_result
    # at the default 120 dpi (what ``mpsensor run`` writes); at 60 dpi the hinted
    # glyphs of the final figure's long title are 0.35 in wider and overhang 5 px
    written = game_figures(result, tmp_path / "figs")
    assert len(written) == 6
    animate_game(result, tmp_path / "game.gif", max_frames=4, dpi=40)
    assert len(saved_clipped) == 0, saved_clipped


RUNNER = """
import runpy, sys
sys.path[:0] = [sys.argv[2], sys.argv[3]]
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.figure import Figure
from test_figures_fit import clipped_texts
made = []
init = Figure.__init__
def counting_init(self, *args, **kwargs):
    init(self, *args, **kwargs)
    made.append(self)
Figure.__init__ = counting_init
shown = set()
def show(*args, **kwargs):  # what an interactive backend would show
    shown.update(id(plt.figure(num)) for num in plt.get_fignums())
plt.show = show
sys.argv = [sys.argv[1]]
names = runpy.run_path(sys.argv[0], run_name="__main__")
kept = {id(v) for v in names.values() if isinstance(v, Figure)}  # the example's own
for i, fig in enumerate(made):
    if fig.axes:
        for text in clipped_texts(fig, 100):
            print(f"CLIPPED figure {i + 1}: {text}")
        if id(fig) in kept and id(fig) not in shown:
            print(f"UNSHOWN figure {i + 1}: plt.show() does not show it")
print("CHECKED", sum(1 for f in made if f.axes))
"""


@pytest.mark.slow
@pytest.mark.parametrize("script", sorted(EXAMPLES.glob("*.py")), ids=lambda p: p.name)
def test_every_figure_of_every_example_fits(script, tmp_path):
    here = str(ROOT / "tests" / "plotting")
    proc = subprocess.run(
        [sys.executable, "-c", RUNNER, str(script), here, str(ROOT / "tests")],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    clipped = [line for line in proc.stdout.splitlines() if line.startswith(("CLIPPED", "UNSHOWN"))]
    assert clipped == []
    assert int(proc.stdout.rpartition("CHECKED ")[2]) >= 1
