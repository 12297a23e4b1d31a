"""
A sweep of Theorem 4.1 and its verdicts
=======================================

Theorem 4.1 says that :math:`N \\ge N_{\\min}` sensors end the game within
:math:`T_u`, provided that every target stays in S and the sensors start in a
totally covering layout. A sweep plays a grid of seeded games (one JSON Lines
record per game, appended as each game ends, resumable) and its report states
the verdict on each claim with 95 % Wilson intervals, and draws termination and
:math:`t_f` against :math:`N`. This grid is tiny (six games, one worker) so
that it runs in seconds; ``problems/sweeps/default.toml`` is the full study
(``mpsensor sweep`` and ``mpsensor report`` on the command line).

Run: ``python examples/sweep_report.py``
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

from mpsensor.bounds import n_min
from mpsensor.sweep import SweepSpec, load_records, report, run_sweep
from mpsensor.sweep.figures import t_f_vs_n_figure, termination_rate_figure

# %%
# The grid: L = 10 m, r = 2.5 m (so N_min = 9, or 8 with App. C's exception:
# 2L/r = 8 is an integer), k = 3, one target that reflects at the walls (it
# stays in S, each bounce restarting its track: a stand-in for App. C's
# straight track, not the theorem's premise), App. C's layouts, N in {7, 8, 9},
# two seeds each.
spec = SweepSpec(
    side=(10.0,), radius=(2.5,), k=(3,), n_sensors=(7, 8, 9), n_targets=(1,), seeds=(0, 1),
    target_motion="reflect", layout="theorem", name="gallery",
)  # fmt: skip
print(
    f"{spec.n_games} games; N_min = {n_min(10.0, 2.5, 3)} "
    f"({n_min(10.0, 2.5, 3, integer_exception=True)} with App. C's exception)"
)

# %%
# Play them, here one after the other in this process (``executor="serial"``;
# the default is a local process pool, ``executor="dask"`` a Dask cluster),
# and write the records and the report in a scratch folder. The records are
# a pandas DataFrame, one row per game.
with tempfile.TemporaryDirectory() as tmp:
    run_sweep(spec, out=Path(tmp) / "games.jsonl", executor="serial", progress=False)
    games = load_records(Path(tmp) / "games.jsonl")
    rep = report(games, Path(tmp) / "report")
    written = sorted(Path(p).name for p in rep.files)

print(games[["n_sensors", "seed", "premise", "terminated", "t_f", "t_u_corrected"]])
print(f"report files: {', '.join(written)}")
for v in rep.verdicts[:3]:
    print(f"{v.claim}: {v.verdict}")

# %%
# Two of the report's figures.
fig_termination = termination_rate_figure(rep.cells)
fig_times = t_f_vs_n_figure(rep.cells)
for fig in (fig_termination, fig_times):  # hand them to pyplot, so that show() shows them
    plt.figure(fig)
plt.show()
