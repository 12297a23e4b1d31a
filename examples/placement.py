"""Optimal initial placement (eq. 3.2) of Scenario 2's sensors, NLP vs baselines.

Run: python examples/placement.py [OUT.png]   (default: placement.png in the
system temporary folder)
"""

import sys
import tempfile
from pathlib import Path

from mpsensor.io import load_scenario
from mpsensor.placement import PlacementProblem, solve_placement
from mpsensor.plotting import placement_figure

ROOT = Path(__file__).resolve().parents[1]
sc = load_scenario(ROOT / "problems" / "scenario2.toml")

# 1. The problem is data: radii, platforms, obstacles, k = 2 as in the paper,
#    disjoint disks for spatially distributed detections.
problem = PlacementProblem.from_scenario(sc, k=2, min_separation="disjoint")

# 2. A solver is a function, a result is a record (always re-scored exactly).
results = {m: solve_placement(problem, method=m, rng=0) for m in ("ipopt", "lloyd", "greedy")}
for m, r in results.items():
    print(f"{m:>8}: P_S^2 = {r.objective:.4f}  status {r.status}  {r.stats.wall_time:.2f} s")

# 3. A figure of the placements.
out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.gettempdir()) / "placement.png"
placement_figure(
    sc.workspace,
    {f"{m}: {r.objective:.3f}": r.positions for m, r in results.items()},
    sc.radii,
    platforms=[s.platform for s in sc.sensors],
    path=out,
)
print("figure:", out)
