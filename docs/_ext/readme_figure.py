"""The README's picture: Scenario 2 (sec. 5.2) at its first pursuit and at its end.

Plays ``problems/scenario2.toml`` (deterministic, about a second) and writes
``docs/_static/scenario2.png``: two snapshots drawn by
:func:`mpsensor.plotting.game_snapshot` with the legend of
:func:`mpsensor.plotting.game_legend_handles`. Regenerate it after a change
of the game or of its figures::

    python docs/_ext/readme_figure.py            # docs/_static/scenario2.png
    python docs/_ext/readme_figure.py out.png    # elsewhere
"""

from __future__ import annotations

import sys
from pathlib import Path

from matplotlib.figure import Figure

from mpsensor.io import load_scenario
from mpsensor.plotting import game_legend_handles, game_snapshot
from mpsensor.sim import GameConfig, simulate

ROOT = Path(__file__).resolve().parents[2]
#: Where the README's picture lives, and its resolution.
OUTPUT = ROOT / "docs" / "_static" / "scenario2.png"
DPI = 90


def scenario2_figure(scenario_path: str | Path = ROOT / "problems" / "scenario2.toml") -> Figure:
    """Scenario 2 at its first pursuit (left) and when its last target is captured (right)."""
    scenario = load_scenario(scenario_path)
    result = simulate(scenario, GameConfig.from_scenario(scenario))
    pursuit = next(e.time for e in result.events if e.kind == "pursue")
    fig = Figure(figsize=(10.0, 5.9), layout="compressed")
    axes = fig.subplots(1, 2)
    for ax, t, what in ((axes[0], pursuit, "first pursuit"), (axes[1], result.end_time, "end")):
        game_snapshot(ax, result, t)
        ax.set_title(f"t = {t:.2f} s: {what}", fontsize=10)
    n, m = len(scenario.sensors), len(scenario.targets)
    fig.suptitle(
        f"Scenario 2 (sec. 5.2): {n} mobile sensors detect, track and capture {m} targets",
        fontsize=11,
    )
    handles = game_legend_handles(result)
    fig.legend(handles=handles, loc="outside lower center", ncols=5, fontsize=8)
    return fig


def main(argv: list[str] | None = None) -> Path:
    """Write the picture (to ``argv[0]`` if given, else :data:`OUTPUT`); its path."""
    args = sys.argv[1:] if argv is None else argv
    out = Path(args[0]) if args else OUTPUT
    out.parent.mkdir(parents=True, exist_ok=True)
    scenario2_figure().savefig(out, dpi=DPI, metadata={"Software": None})
    print(f"wrote {out}")
    return out


if __name__ == "__main__":
    main()
