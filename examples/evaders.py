"""
A game against reactive evaders
===============================

Issue 22's reactive evaders (``motion = "evade"``, the paper's future work,
sec. 6): a target flies its straight line until a mobile sensor comes
within its own sensing radius, then turns, at most every ``reaction_time``
seconds and only at the game's step boundaries, away from the nearest one
with a preference for the nearest exit of S, at ``flee_speed`` (below the
sensors' ``v_max``: the paper's V_tau,max < V_p,max).  The game
(:mod:`mpsensor.sim.evasion`) asks each evader's rule at every step, with
what it sees (the true positions of the sensors in its radius, never the
network's estimates), and steers it onto a new straight leg, on which the
detections stay exact.

``problems/evade.toml`` plays Scenario 2's sensors against two evaders that
start on Scenario 2's target lines; the same targets flying straight (the
control) are captured.

Run: ``python examples/evaders.py``
"""

import dataclasses
from pathlib import Path

import matplotlib.pyplot as plt

from mpsensor.io import load_scenario
from mpsensor.plotting import game_snapshot
from mpsensor.scenario.evade import flee_heading
from mpsensor.sim import GameConfig
from mpsensor.sim.stepping import GameRun

# the repository (sphinx-gallery runs the examples from examples/, without __file__)
ROOT = Path(__file__).resolve().parents[1] if "__file__" in globals() else Path.cwd().parent
sc = load_scenario(ROOT / "problems" / "evade.toml")
config = GameConfig.from_scenario(sc)
print(sc.targets[0].motion, sc.targets[0].motion_params)

# %%
# The rule is a pure function of positions: fleeing a pursuer 2 m to the west
# of an evader 2 m above the bottom wall, with ``exit_bias = 0.5``, is the
# heading of ``0.5 (1, 0) + 0.5 (0, -1)``: -45 degrees.
print(f"flee heading: {flee_heading((5.0, 2.0), [(3.0, 2.0)], 10.0, 0.5):.4f} rad")

# %%
# Play the game against the evaders, step by step (each step first lets the
# evaders steer), and list each target's course changes.
run = GameRun(sc, config)
evaded = run.run()
print(evaded.event_table())
for j, tg in enumerate(run.state.targets):
    times = getattr(tg.motion, "times", [])
    print(f"target {j + 1}: {len(times)} course changes, at t = {[round(t, 2) for t in times]}")
    print(f"  {evaded.summary.outcomes[j].fate.value}")

# %%
# The control: the same targets (start, heading, speed) flying straight.
plain = [dataclasses.replace(t, motion="cross", motion_params=None) for t in sc.targets]
straight = sc.replace(targets=tuple(plain))
control = GameRun(straight, config).run()
for name, res in (("evaders", evaded), ("straight", control)):
    fates = [o.fate.value for o in res.summary.outcomes]
    print(f"{name:>8}: {fates}, game over at t = {res.end_time:.2f} s")

# %%
# The final states: the evaders' bent tracks (left), the straight control (right).
fig, axes = plt.subplots(1, 2, figsize=(10, 5), layout="compressed")
for ax, res in zip(axes, (evaded, control), strict=True):
    game_snapshot(ax, res, res.end_time)
axes[0].set_title("reactive evaders")
axes[1].set_title("the same targets, straight")
plt.show()
