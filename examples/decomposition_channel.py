"""
Cell decomposition, detection channel and pursuit path
======================================================

The cells of a sensor's configuration space (sec. 3.2, Figs. 3.3-3.4) with
the C-target of a partially observed track, the detection channel that
maximizes the reward (3.1)-(3.3), and an obstacle-free pursuit path (3.17).

Run: ``python examples/decomposition_channel.py``
"""

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from mpsensor.channel import plan_detection, plan_pursuit_path
from mpsensor.coverage import CoverageProblem, CoverageSettings
from mpsensor.decomposition import decompose
from mpsensor.io import load_scenario
from mpsensor.plotting import decomposition_figure
from mpsensor.tracks import fit_track

# the repository (sphinx-gallery runs the examples from examples/, without __file__)
ROOT = Path(__file__).resolve().parents[1] if "__file__" in globals() else Path.cwd().parent
sc = load_scenario(ROOT / "problems" / "scenario2.toml")

# %%
# Two detections of target 1 (Table 5.1) give a partially observed track.
track = fit_track([1.70, 5.45], np.array([[0.49, 6.99], [1.56, 8.06]]))
print(f"track: heading {track.heading:.3f} rad, speed {track.speed:.3f} m/s")

# %%
# The cells of sensor 2's configuration space with that track's C-target
# (index 1: the Python API numbers sensors from 0).
sensor = 1
dec = decompose(sc.workspace, sc.sensors[sensor].platform, sc.radii[sensor], [track])
print(f"{dec.graph.number_of_nodes()} cells, {len(dec.observation_cells())} observation cells")

# %%
# The detection channel: reward (3.1) = :math:`P_R` + coverage gain, found by
# A* on non-negative arc costs.
problem = CoverageProblem(10.0, sc.radii, 3, CoverageSettings(boundary_step=0.05))
plan = plan_detection(dec, problem, sc.positions, sensor)
print(plan.status, plan.message)
print("waypoints:", np.round(plan.waypoints, 2).tolist())

# %%
# An obstacle-free pursuit path to a point beyond the obstacles (3.17).
path = plan_pursuit_path(dec, sc.positions[sensor], [9.0, 9.0])
print(path.status, f"length {path.length:.2f} m via {len(path.waypoints)} waypoints")

# %%
# The cells (Fig. 3.3) and the connectivity graph (Fig. 3.4), with the
# detection channel (orange) and the pursuit path (red) on the cells.
fig = decomposition_figure(dec, sc.workspace, number_cells=False)
ax = fig.axes[0]
ax.plot(*plan.waypoints.T, "-o", color="tab:orange", ms=3, lw=2, label="detection channel")
ax.plot(*path.waypoints.T, "-o", color="crimson", ms=3, lw=2, label="pursuit path")
ax.plot(*sc.positions[sensor], "k^", ms=8, label="sensor 2")
ax.legend(loc="lower right", fontsize=7)
plt.figure(fig)  # hand the pyplot-less figure to pyplot, so that show() shows it
plt.show()
