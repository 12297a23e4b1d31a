"""Figures render headless and contain what they should."""

from __future__ import annotations

import numpy as np
from matplotlib.patches import Circle

from mpsensor.plotting import placement_figure
from mpsensor.scenario import Obstacle, Platform, Workspace


def test_placement_figure_draws_every_disk(tmp_path):
    ws = Workspace(10.0, [Obstacle([[4, 4], [6, 4], [5, 6]])])
    pos = np.array([[2.0, 2.0], [8.0, 8.0], [2.0, 8.0]])
    fig = placement_figure(
        ws,
        {"a": pos, "b": pos[::-1]},
        [1.0, 1.5, 0.5],
        platforms=[Platform.square(0.3)] * 3,
        path=tmp_path / "f.png",
    )
    ax = fig.axes[0]
    circles = [p for p in ax.patches if isinstance(p, Circle)]
    assert sorted(c.radius for c in circles) == [0.5, 1.0, 1.5]
    assert (tmp_path / "f.png").stat().st_size > 5_000
    assert [a.get_title() for a in fig.axes if a.get_visible()] == ["a", "b"]


def test_the_sweep_figures_live_beside_the_sweep():
    """The sweep's figures are in mpsensor.sweep.figures; plotting imports no sweep module."""
    import subprocess
    import sys

    import mpsensor.plotting
    import mpsensor.sweep.figures as figures

    assert not hasattr(mpsensor.plotting, "sweep_figures")
    assert callable(figures.sweep_figures) and callable(figures.termination_rate_figure)
    code = (
        "import sys, mpsensor.plotting\n"
        "bad = [m for m in sys.modules if m.startswith('mpsensor.sweep')]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
