"""
The detection-pursuit game
==========================

The game of sec. 5 (Algorithm 1) on the paper's Scenario 2: detections,
track hypotheses, deployments, pursuits and captures, printed as the event
table of Table 5.1 (sensors and targets numbered from 1, like the paper; the
Python API numbers them from 0), and two snapshots in the style of
Figs. 5.5 and 5.7.

Run: ``python examples/game.py``
"""

from pathlib import Path

import matplotlib.pyplot as plt

from mpsensor.io import load_scenario
from mpsensor.plotting import game_snapshot
from mpsensor.sim import GameConfig, simulate

# the repository (sphinx-gallery runs the examples from examples/, without __file__)
ROOT = Path(__file__).resolve().parents[1] if "__file__" in globals() else Path.cwd().parent
sc = load_scenario(ROOT / "problems" / "scenario2.toml")

# %%
# Settings come from the scenario's ``[game]`` table (defaults otherwise).
config = GameConfig.from_scenario(sc)

# %%
# Play, and print the event log.
result = simulate(sc, config)
print(result.event_table())
print(f"terminated: {result.terminated} at t = {result.end_time:.2f} s")

# %%
# The first pursuit and the end of the game.
pursuits = [e.time for e in result.events if e.kind == "pursue"]
times = [pursuits[0] if pursuits else result.end_time / 2, result.end_time]
fig, axes = plt.subplots(1, 2, figsize=(10, 5), layout="constrained")
for ax, t in zip(axes, times, strict=True):
    game_snapshot(ax, result, t)
    ax.set_title(f"t = {t:.2f} s")

# %%
# The same seed gives the same game; false alarms go through the robust fit.
noisy = simulate(sc, GameConfig.from_scenario(sc, false_alarm_rate=0.005, seed=1))
print(
    f"with false alarms: {noisy.summary['false_alarms']} false alarms, "
    f"{noisy.summary['captures']} captures, terminated {noisy.terminated}"
)
plt.show()
