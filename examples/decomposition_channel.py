"""Cell decomposition (sec. 3.2), the detection channel (3.3) and a pursuit path.

Run: python examples/decomposition_channel.py
"""

from pathlib import Path

import numpy as np

from mpsensor.channel import plan_detection, plan_pursuit_path
from mpsensor.decomposition import decompose
from mpsensor.io import load_scenario
from mpsensor.tracks import fit_track

ROOT = Path(__file__).resolve().parents[1]
sc = load_scenario(ROOT / "problems" / "scenario2.toml")

# 1. Two detections of target 1 (Table 5.1) give a partially observed track.
track = fit_track([1.70, 5.45], np.array([[0.49, 6.99], [1.56, 8.06]]))
print(f"track: heading {track.heading:.3f} rad, speed {track.speed:.3f} m/s")

# 2. Cells of sensor 2's configuration space with that track's C-target.
sensor = 1
dec = decompose(sc.workspace, sc.sensors[sensor].platform, sc.radii[sensor], [track])
print(f"{dec.graph.number_of_nodes()} cells, {len(dec.observation_cells())} observation cells")

# 3. The detection channel: reward (3.1) = P_R + coverage gain, A* on non-negative costs.
plan = plan_detection(dec, sc.positions, sc.radii, 10.0, 3, sensor, boundary_step=0.05)
print(plan.status, plan.message)
print("waypoints:", np.round(plan.waypoints, 2).tolist())

# 4. An obstacle-free pursuit path to a point beyond the obstacles.
path = plan_pursuit_path(dec, sc.positions[sensor], [9.0, 9.0])
print(path.status, f"length {path.length:.2f} m via {len(path.waypoints)} waypoints")
