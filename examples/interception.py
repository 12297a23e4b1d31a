"""
Interception of a target by a unicycle pursuer
==============================================

The pursuit strategy of sec. 3.3 (eq. 3.16, errata C1-C3): a pursuer with a
turn radius :math:`r_t = V_{p,\\max}/\\omega_{\\max}` turns on a circle until
it faces the interception point :math:`\\delta`, then goes straight; the
interception time solves :math:`r_t\\phi + \\lVert p_1 - \\delta\\rVert =
V_{p,\\max} t`. One problem drawn with its turn-then-straight path, then
10,000 problems in one vectorised call: the capture time from every start
position of a grid.

Run: ``python examples/interception.py``
"""

import time

import matplotlib.pyplot as plt
import numpy as np

from mpsensor.interception import intercept, intercept_holonomic, turn_straight_path

# %%
# One pursuer at (2, 2) heading east, 1 m/s, 0.5 rad/s (turn radius 2 m);
# a target entering at (0, 8) at 0.4 m/s, heading slightly down.
pose = np.array([2.0, 2.0, 0.0])
v_max, omega_max = 1.0, 0.5
tau0 = np.array([0.0, 8.0])
v_tau = 0.4 * np.array([np.cos(-0.3), np.sin(-0.3)])

sol = intercept(pose, v_max, omega_max, tau0, v_tau)
print(
    f"capture at t = {sol.time:.3f} s at {np.round(sol.point, 3)}, turn {sol.turn} by "
    f"{sol.arc:.3f} rad, path {sol.path_length:.3f} m, status {sol.status}"
)

# %%
# The holonomic pursuer (no turn radius) is a lower bound, solved as a
# second-order cone program (cvxpy + Clarabel).
hol = intercept_holonomic(pose[:2], v_max, tau0, v_tau)
print(f"holonomic lower bound: t = {hol.time:.3f} s ({hol.status})")

# %%
# 10,000 pursuers on a grid, all heading east, against the same target: one call.
g = np.linspace(0.0, 10.0, 100)
xy = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)
poses = np.column_stack([xy, np.zeros(len(xy))])
t0 = time.perf_counter()
many = intercept(poses, v_max, omega_max, tau0, v_tau)
elapsed = time.perf_counter() - t0
print(f"{len(xy):,} problems in {elapsed * 1e3:.1f} ms ({elapsed / len(xy) * 1e6:.1f} us each)")

# %%
# Left, the path: the arc on the turn circle, then the tangent to
# :math:`\delta`; right, the capture time from every start of the grid.
path = turn_straight_path(pose, v_max / omega_max, sol.point)  # arrays of one problem
centre, p1 = path.centre[0], path.tangent_point[0]
a0 = np.arctan2(pose[1] - centre[1], pose[0] - centre[0])
sign = 1.0 if str(path.turn[0]) == "L" else -1.0
arc = a0 + sign * np.linspace(0.0, float(path.arc[0]), 60)
r_t = v_max / omega_max

fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(11, 5), layout="constrained")
ax0.add_patch(plt.Circle(centre, r_t, fill=False, ls=":", color="0.6"))
ax0.plot(centre[0] + r_t * np.cos(arc), centre[1] + r_t * np.sin(arc), "crimson", lw=2)
ax0.plot(*np.array([p1, sol.point]).T, "crimson", lw=2, label="pursuer: turn, then straight")
ax0.plot(*np.array([tau0, sol.point]).T, "tab:green", lw=2, label="target")
ax0.plot(*sol.point, "k*", ms=14, label=r"interception point $\delta$")
ax0.quiver(*pose[:2], np.cos(pose[2]), np.sin(pose[2]), color="crimson", scale=8)
ax0.set(xlim=(-0.5, 10), ylim=(-0.5, 10), aspect="equal", xlabel="x (m)", ylabel="y (m)")
ax0.set_title(f"t = {sol.time:.2f} s (holonomic bound {hol.time:.2f} s)")
ax0.legend(loc="upper right", fontsize=8)
im = ax1.imshow(
    np.asarray(many.time, float).reshape(g.size, g.size),
    origin="lower", extent=(0, 10, 0, 10), cmap="viridis",
)  # fmt: skip
ax1.plot(*np.array([tau0, tau0 + 25 * v_tau]).T, "w--", lw=1)
ax1.set(title="capture time from each start, heading east (s)", xlabel="x (m)", ylabel="y (m)")
fig.colorbar(im, ax=ax1, shrink=0.8)
plt.show()
