"""
A sweep of Theorem 4.1 and its report
=====================================

Theorem 4.1 says that :math:`N \\ge N_{\\min}` sensors end the game within
:math:`T_u`. A sweep plays a grid of seeded random games (one JSON Lines
record per game, appended as each game ends, resumable) and its report
checks the claim: the termination rate against :math:`N - N_{\\min}` and the
ratio :math:`t_f / T_u`, corrected and as printed. This grid is tiny (six
games, one worker) so that it runs in seconds; ``problems/sweeps/default.toml``
is the full study (``mpsensor sweep`` and ``mpsensor report`` on the command
line).

Run: ``python examples/sweep_report.py``
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

from mpsensor.bounds import n_min
from mpsensor.plotting import termination_rate_figure, tf_over_tu_figure
from mpsensor.sweep import SweepSpec, report, run_sweep

# %%
# The grid: L = 10 m, r = 2.5 m (so N_min = 9), k = 3, one target, N in
# {6, 9, 12}, two seeds each.
spec = SweepSpec(
    side=(10.0,), radius=(2.5,), k=(3,), n_sensors=(6, 9, 12), n_targets=(1,), seeds=(0, 1),
    name="gallery",
)  # fmt: skip
print(f"{spec.n_games} games; N_min = {n_min(10.0, 2.5, 3)}")

# %%
# Play them, here one after the other in this process (``executor="serial"``;
# the default is a local process pool, ``executor="dask"`` a Dask cluster),
# and write the records and the report in a scratch folder.
with tempfile.TemporaryDirectory() as tmp:
    records = run_sweep(spec, out=Path(tmp) / "games.jsonl", executor="serial", progress=False)
    rep = report(Path(tmp) / "games.jsonl", Path(tmp) / "report")
    written = sorted(Path(p).name for p in rep.files)

for r in records:
    print(
        f"N = {r['n_sensors']:>2}, seed {r['seed']}: terminated {r['terminated']!s:<5} "
        f"t_f = {r['t_f'] if r['t_f'] is None else round(r['t_f'], 2)}"
    )
a = rep.answers
print(f"report files: {', '.join(written)}")
print(f"N >= N_min terminated: {a.terminated_n_ge_n_min}/{a.games_n_ge_n_min}")

# %%
# The report's two figures.
fig_termination = termination_rate_figure(rep.termination)
fig_ratio = tf_over_tu_figure(rep.t_f_over_t_u)
plt.show()
