"""
Track fitting with false alarms
===============================

Least squares against a robust fit (sec. 2, track-before-detect). A target
crosses the square :math:`S = [0, 10]^2` in a straight line; sensors report
noisy timed positions, and a fifth of the detections associated with the
track are false alarms.

Run: ``python examples/track_fitting.py``
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np

from mpsensor.tracks import (
    Detection,
    associate,
    detection_arrays,
    distinct_times,
    fit_track,
    track_state,
)

L = 10.0  # side of the workspace S, metres
rng = np.random.default_rng(7)

# %%
# 1. The true track: enters at (0, 3) with heading 0.3 rad at 1 m/s.
heading, speed = 0.3, 1.0
entry = np.array([0.0, 3.0])
velocity = speed * np.array([math.cos(heading), math.sin(heading)])

# %%
# 2. Twenty detections along it (noise 5 cm), from three sensors.
times = np.sort(rng.uniform(0.0, 9.0, 20))
points = entry + times[:, None] * velocity + 0.05 * rng.standard_normal((20, 2))
detections = [
    Detection(t, p, sensor=i % 3, target="T1")
    for i, (t, p) in enumerate(zip(times, points, strict=True))
]

# %%
# 3. Five false alarms, uniform in S and in time, wrongly associated with T1.
detections += [
    Detection(t, p, sensor="clutter", target="T1")
    for t, p in zip(rng.uniform(0.0, 9.0, 5), rng.uniform(0.0, L, (5, 2)), strict=True)
]

# %%
# 4. Ground-truth association (sorted by time), then the track-before-detect
# state (k = 3).
track = associate(detections)["T1"]
t, p = detection_arrays(track)
clean = np.array([d.sensor != "clutter" for d in track])
print(f"{len(track)} detections -> state {track_state(len(distinct_times(t)), 3)}")


def show(name, est):
    print(
        f"{name:>14}: heading {est.heading:+.4f} rad (true {heading:+.4f}), "
        f"speed {est.speed:.4f} m/s (true {speed:.4f}), "
        f"{int((~est.inliers).sum())} rejected, status {est.status}"
    )


# %%
# 5. Least squares on the clean detections, then on all of them.
show("LS, clean", fit_track(t[clean], p[clean]))
show("LS, all", fit_track(t, p))

# %%
# 6. Robust fits (Huber and L1 via cvxpy + Clarabel) with gating.
huber = fit_track(t, p, robust=True, loss="huber")
show("Huber + gate", huber)
show("L1 + gate", fit_track(t, p, robust=True, loss="l1"))
print("    rejected = false alarms:", np.array_equal(~huber.inliers, ~clean))
print("   ", huber.message)

# %%
# 7. The estimated track as the paper's ray and as a chord of S.
entry_est, direction = huber.ray(L)
print(f"ray: entry {entry_est.round(3)}, direction {direction.round(4)}")
print(f"chord: {huber.chord(L).round(3).tolist()}")

# %%
# 8. Standard errors of heading and speed from the (vx, vy) covariance (delta method).
vx, vy = huber.velocity
cov_v = huber.covariance[2:, 2:]
j_heading = np.array([-vy, vx]) / huber.speed**2
j_speed = np.array([vx, vy]) / huber.speed
print(
    f"std errors: heading {math.sqrt(j_heading @ cov_v @ j_heading):.4f} rad, "
    f"speed {math.sqrt(j_speed @ cov_v @ j_speed):.4f} m/s"
)

# %%
# 9. The detections, the false alarms and the fitted lines.
fig, ax = plt.subplots(figsize=(6, 6), layout="constrained")
ax.plot(p[clean, 0], p[clean, 1], "o", color="tab:blue", ms=4, label="detections")
ax.plot(p[~clean, 0], p[~clean, 1], "x", color="crimson", ms=7, label="false alarms")
for name, est, colour in (("least squares", fit_track(t, p), "0.5"), ("Huber", huber, "k")):
    chord = est.chord(L)
    ax.plot(chord[:, 0], chord[:, 1], color=colour, lw=1.5, label=f"{name} fit")
truth = np.array([entry, entry + 12 * velocity])
ax.plot(*truth.T, ":", color="tab:green", lw=2, label="true track")
ax.set(xlim=(0, L), ylim=(0, L), xlabel="x (m)", ylabel="y (m)", aspect="equal")
ax.legend(loc="upper left", fontsize=8)
plt.show()
