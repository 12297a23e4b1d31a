"""
The MPC tracking a channel
==========================

A sensor follows the waypoints of a channel of cells around the obstacles
(the obstacle-free shortest channel of eq. 3.17): a time-parametrized
reference within the unicycle's speed and turn-rate limits (eq. 2.1),
tracked in closed loop by a model predictive controller built once with
CasADi and warm-started at every step.

Run: ``python examples/mpc_channel.py``
"""

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from mpsensor.channel import plan_pursuit_path
from mpsensor.control import UnicycleMPC, simulate_tracking, trajectory_from_waypoints
from mpsensor.decomposition import decompose
from mpsensor.io import load_scenario
from mpsensor.plotting import plot_workspace

# the repository (sphinx-gallery runs the examples from examples/, without __file__)
ROOT = Path(__file__).resolve().parents[1] if "__file__" in globals() else Path.cwd().parent
sc = load_scenario(ROOT / "problems" / "scenario2.toml")

# %%
# The cells of sensor 2 (index 1: the Python API numbers sensors from 0) and
# its obstacle-free channel to the far corner, past the two obstacles.
sensor = 1
s = sc.sensors[sensor]
dec = decompose(sc.workspace, s.platform, s.radius, [])
plan = plan_pursuit_path(dec, sc.positions[sensor], [9.0, 9.0])
print(plan.status, f"{len(plan.cells)} cells, {len(plan.waypoints)} waypoints, {plan.length:.2f} m")

# %%
# A reference through the waypoints at 80 % of the top speed (so that the
# vehicle can catch up), then closed-loop tracking with the MPC (horizon 20
# steps of 0.1 s), starting 0.28 m and 0.3 rad off.
v_max, omega_max, dt = s.v_max, s.omega_max, 0.1
reference = trajectory_from_waypoints(plan.waypoints, v_max, omega_max, dt=dt, v_ref=0.8 * v_max)
mpc = UnicycleMPC(v_max, omega_max, horizon=20, dt=dt)
x0 = reference.states[0] + np.array([0.2, -0.2, 0.3])
run = simulate_tracking(mpc, reference, x0)
print(
    f"{len(run.times)} steps: RMS position error {run.rms_position_error * 100:.1f} cm, "
    f"max {run.max_position_error * 100:.1f} cm, {run.failures} solver failures, "
    f"median solve {np.median(run.solve_times) * 1e3:.2f} ms ({run.status})"
)

# %%
# The channel, the reference and the tracked path; the inputs within the limits.
fig, (ax0, ax1) = plt.subplots(
    1, 2, figsize=(11, 4.8), layout="constrained", gridspec_kw={"width_ratios": [1, 1.3]}
)
plot_workspace(ax0, sc.workspace)
for cell in plan.cells:
    xy = np.asarray(dec.graph.nodes[cell]["polygon"].exterior.coords)
    ax0.fill(*xy.T, color="tab:orange", alpha=0.15)
ax0.plot(*plan.waypoints.T, "o", color="tab:orange", ms=4, label="waypoints")
ax0.plot(*reference.states[:, :2].T, "k--", lw=1, label="reference")
ax0.plot(*run.states[:, :2].T, "crimson", lw=1.5, label="MPC, closed loop")
ax0.set_title("channel cells (orange), reference and tracked path", fontsize=9)
ax0.set_aspect("equal")
ax0.legend(loc="lower right", fontsize=7)
t = run.times[: len(run.controls)]
ax1.plot(t, run.controls[:, 0], label="v (m/s)")
ax1.plot(t, run.controls[:, 1], label=r"$\omega$ (rad/s)")
for y in (v_max, omega_max, -omega_max):
    ax1.axhline(y, color="0.7", lw=0.8, ls=":")
ax1.set(xlabel="t (s)", title="inputs and their limits")
ax1.legend(fontsize=8)
plt.show()
