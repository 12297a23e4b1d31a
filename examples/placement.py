"""
Optimal initial placement
=========================

Optimal initial placement (eq. 3.2) of Scenario 2's sensors: the CasADi NLP
against two baselines. The problem is data, the solver is a function, the
result is a record, always re-scored on the exact :math:`P_S^2`.

Run: ``python examples/placement.py [OUT.png]`` (the figure is also saved when
a path is given).
"""

import sys
from pathlib import Path

import matplotlib.pyplot as plt

from mpsensor.io import load_scenario
from mpsensor.placement import PlacementProblem, solve_placement
from mpsensor.plotting import placement_figure

# the repository (sphinx-gallery runs the examples from examples/, without __file__)
ROOT = Path(__file__).resolve().parents[1] if "__file__" in globals() else Path.cwd().parent
sc = load_scenario(ROOT / "problems" / "scenario2.toml")

# %%
# The problem is data: radii, platforms, obstacles, k = 2 as in the paper,
# disjoint disks for spatially distributed detections.
problem = PlacementProblem.from_scenario(sc, k=2, min_separation="disjoint")

# %%
# A solver is a function, a result is a record (always re-scored exactly).
results = {m: solve_placement(problem, method=m, rng=0) for m in ("ipopt", "lloyd", "greedy")}
for m, r in results.items():
    print(f"{m:>8}: P_S^2 = {r.objective:.4f}  status {r.status}  {r.stats.wall_time:.2f} s")

# %%
# One panel per placement (title: the method and its exact :math:`P_S^2`).
out = Path(sys.argv[1]) if len(sys.argv) > 1 and sys.argv[1].endswith(".png") else None
fig = placement_figure(
    sc.workspace,
    {f"{m}: {r.objective:.3f}": r.positions for m, r in results.items()},
    sc.radii,
    platforms=[s.platform for s in sc.sensors],
    path=out,
)
if out is not None:
    print("figure:", out)
plt.figure(fig)  # hand the pyplot-less figure to pyplot, so that show() shows it
plt.show()
