"""
The detection-pursuit game
==========================

The game of sec. 5 (Algorithm 1) on the paper's Scenario 2: detections,
track hypotheses, deployments, pursuits and captures, printed as the event
table of Table 5.1 (sensors and targets numbered from 1, like the paper; the
Python API numbers them from 0) and compared row by row with the paper; the
same game with the tracking MPC in the loop and with the reward policy of
sec. 3; a target that reflects at the walls; two snapshots in the style of
Figs. 5.5 and 5.7.

Run: ``python examples/game.py``
"""

from pathlib import Path

import matplotlib.pyplot as plt

from mpsensor.io import load_scenario
from mpsensor.plotting import game_snapshot
from mpsensor.scenario import Target
from mpsensor.sim import GameConfig, compare_events, simulate

# the repository (sphinx-gallery runs the examples from examples/, without __file__)
ROOT = Path(__file__).resolve().parents[1] if "__file__" in globals() else Path.cwd().parent
sc = load_scenario(ROOT / "problems" / "scenario2.toml")

# %%
# Settings come from the scenario's ``[game]`` table (the faithful policy, the
# calibrated capture threshold, the final rearrangement for area coverage).
config = GameConfig.from_scenario(sc)

# %%
# Play, print the event log and compare every row with the paper's Table 5.1.
result = simulate(sc, config)
print(result.event_table())  # sensors and targets numbered from 1, like the paper
print(compare_events(result.events).verdict())
for o in result.summary.outcomes:  # the Python API is 0-based
    print(
        f"target {o.target + 1}: {o.fate}, captured at {o.capture_time:.2f} s by sensor "
        f"{o.capturing_sensor + 1}, detections at {[round(t, 2) for t in o.detection_times]}"
    )

# %%
# The same game with the tracking MPC in the loop, and with the reward policy of sec. 3.
mpc = simulate(sc, GameConfig.from_scenario(sc, controller="mpc", final_rearrangement=False))
c = mpc.summary.control
print(
    f"MPC: {c.steps} steps, {c.status_counts}, {c.fallbacks} fallbacks, "
    f"tracking error rms {c.tracking_rms:.3f} m; captures {mpc.summary.captures}"
)
reward = simulate(sc, GameConfig.from_scenario(sc, policy="reward"))
print(f"reward policy: {compare_events(reward.events).verdict()}")

# %%
# A target that reflects at the walls stays in S for ever; each bounce
# restarts its track (App. C assumes one straight track that is maintained,
# so this is a stand-in, not Theorem 4.1's premise).
bouncing = Target(None, 2.2, 0.4, start=(6.0, 1.0), motion="reflect", name="bouncer")
game = simulate(sc.replace(targets=(bouncing,)), GameConfig(t_max=90.0))
(o,) = game.summary.outcomes
print(f"reflecting target: {o.fate} at {o.capture_time:.2f} s after {o.track_restarts} bounces")

# %%
# The first pursuit and the end of the game.
pursuits = [e.time for e in result.events if e.kind == "pursue"]
times = [pursuits[0] if pursuits else result.end_time / 2, result.end_time]
fig, axes = plt.subplots(1, 2, figsize=(10, 5), layout="compressed")
for ax, t in zip(axes, times, strict=True):
    game_snapshot(ax, result, t)
    ax.set_title(f"t = {t:.2f} s")
plt.show()
