"""
The game as a multi-agent environment
=====================================

:func:`mpsensor.envs.parallel_env` turns a scenario into a PettingZoo
``ParallelEnv`` whose agents are the sensors (``"sensor_1"``, ...).  Here the
paper's policy (:class:`~mpsensor.envs.PaperPolicyAgent`: every action is
"follow the game's own policy", which replays ``mpsensor run`` event for
event) and the random-waypoint mobility model
(:class:`~mpsensor.envs.RandomWaypointAgent`: every sensor goes to uniform
points of S) play Scenario 2, with the default rewards (capture +10,
detection +1, escape -5, time -0.1 per second).  We plot each team's
cumulative return and the sensors' trajectories.

Needs the ``envs`` extra: ``pip install 'mpsensor[envs]'``.
Run: ``python examples/plot_env_agents.py``
"""

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import mpsensor
from mpsensor.envs import PaperPolicyAgent, RandomWaypointAgent, parallel_env, rollout
from mpsensor.io import load_scenario
from mpsensor.plotting import plot_workspace

# the repository (sphinx-gallery runs the examples from examples/, without __file__)
ROOT = Path(__file__).resolve().parents[1] if "__file__" in globals() else Path.cwd().parent
sc = load_scenario(ROOT / "problems" / "scenario2.toml")

# %%
# The paper's policy replays the game of :func:`mpsensor.simulate` exactly.
env = parallel_env(sc)
paper = rollout(env, PaperPolicyAgent())
same = paper.result.events == mpsensor.simulate(sc).events
print(
    f"paper policy: {len(paper.times) - 1} steps, {paper.result.summary.captures} captures, "
    f"same events as simulate: {same}"
)

# %%
# Random waypoints: each agent its own generator (seeded: the episode is
# reproducible).  Held by their agents, the sensors capture whatever they
# come close enough to for the capture timeframe.
walkers = {a: RandomWaypointAgent(sc.side, rng=k) for k, a in enumerate(env.possible_agents)}
randoms = [rollout(env, walkers, seed=s, max_steps=1200) for s in range(3)]
for name, ro in [("paper policy", paper)] + [
    (f"random, seed {s}", r) for s, r in enumerate(randoms)
]:
    team = sum(ro.returns.values())
    end = "terminated" if ro.terminated else ("truncated" if ro.truncated else "stopped")
    print(
        f"{name:16s} team return {team:7.2f}  captures {ro.result.summary.captures}  "
        f"t = {ro.times[-1]:5.2f} s ({end})"
    )

# %%
# Cumulative team returns, and the trajectories of one episode of each.
fig, axes = plt.subplots(1, 3, figsize=(13, 4.2))
ax = axes[0]
for name, ro, style in [("paper policy", paper, "-")] + [
    (f"random waypoints, seed {s}", r, ":") for s, r in enumerate(randoms)
]:
    team = np.cumsum(np.sum([ro.rewards[a] for a in env.possible_agents], axis=0))
    ax.plot(ro.times[1:], team, style, label=name)
ax.set_xlabel("game time (s)")
ax.set_ylabel("cumulative team return")
ax.legend(fontsize=8)
ax.set_title("returns")
shown = [("paper policy", paper), ("random waypoints", randoms[0])]
for ax, (name, ro) in zip(axes[1:], shown, strict=True):
    plot_workspace(ax, sc.workspace)
    for i in range(sc.n_sensors):
        ax.plot(ro.positions[:, i, 0], ro.positions[:, i, 1], lw=1.2, label=f"sensor {i + 1}")
        ax.plot(*ro.positions[0, i], "o", color=ax.lines[-1].get_color(), ms=4)
    for e in ro.result.events:
        if str(e.kind) == "capture":
            ax.plot(*e.position, "k*", ms=10)
    ax.set_xlim(0, sc.side)
    ax.set_ylim(0, sc.side)
    ax.set_aspect("equal")
    ax.set_title(f"{name}: trajectories, captures *")
axes[1].legend(fontsize=7, loc="lower right")
fig.tight_layout()
plt.show()
