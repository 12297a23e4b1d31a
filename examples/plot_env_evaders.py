"""
Two teams: sensors against evaders
==================================

``parallel_env(scenario, evaders="agents")`` makes every target of the
scenario an agent (``"evader_1"``, ...) that picks a heading and a speed in
``[V_tau,min, V_tau,max]`` from what it sees: its own position and velocity
and the sensors within its sensing radius (by default the largest sensor
radius).  Its reward is the opposite of the sensors' (zero-sum).

Here Scenario 2's sensors, driven by the paper's policy
(:class:`~mpsensor.envs.PaperPolicyAgent`) or by random waypoints
(:class:`~mpsensor.envs.RandomWaypointAgent`), play against three evader
teams: targets that keep their straight line (no action: the game of
``mpsensor run``), random headings and speeds, and the scripted
:class:`~mpsensor.envs.FleeingEvader` (away from the nearest sensor it
sees, towards the nearest exit ahead) with three sensing radii.  We print
the capture rate of each match and plot the targets' tracks.

Needs the ``envs`` extra: ``pip install 'mpsensor[envs]'``.
Run: ``python examples/plot_env_evaders.py``
"""

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from mpsensor.envs import FleeingEvader, PaperPolicyAgent, RandomWaypointAgent, parallel_env
from mpsensor.io import load_scenario
from mpsensor.plotting import plot_workspace

# the repository (sphinx-gallery runs the examples from examples/, without __file__)
ROOT = Path(__file__).resolve().parents[1] if "__file__" in globals() else Path.cwd().parent
sc = load_scenario(ROOT / "problems" / "scenario2.toml")


def play(env, sensors, evaders, seed, max_steps):
    """One game; (captures, targets' tracks: list of (K, 2) arrays)."""
    obs, _ = env.reset(seed=seed)
    for k, a in enumerate(env.possible_agents):
        env.action_space(a).seed(seed + k)
    g = env.game.state
    tracks = [[] for _ in range(sc.n_targets)]
    steps = 0
    while env.agents and steps < max_steps:
        for j in range(sc.n_targets):
            if g.in_game(j, g.time):
                tracks[j].append(g.target_position(j))
        acts = {}
        for a in env.agents:
            policy = sensors[a] if a.startswith("sensor") else evaders(a)
            action = policy(obs[a]) if policy is not None else None
            if action is not None:
                acts[a] = action
        obs, *_ = env.step(acts)
        steps += 1
    captures = env.result().summary.captures
    return captures, [np.array(t).reshape(-1, 2) for t in tracks]


# %%
# The matches.  Scenario 2 has no random draws of its own (no noise, no false
# alarms), so only the random agents change with the seed.
paper = {f"sensor_{i + 1}": PaperPolicyAgent() for i in range(sc.n_sensors)}
speed_max = float(parallel_env(sc, evaders="agents").action_space("evader_1").high[1])
results, shown = {}, {}
matches = [("straight lines", None, [0]), ("random", "random", [0, 1, 2, 3])]
matches += [(f"fleeing, sees {r} m", r, [0]) for r in (0.5, 1.0, 1.5)]
for pursuers in ("paper policy", "random waypoints"):
    for name, kind, seeds in matches:
        captured = games = 0
        for seed in seeds if pursuers == "paper policy" else seeds[:2]:
            radius = kind if isinstance(kind, float) else None
            env = parallel_env(sc, evaders="agents", evader_radius=radius)
            if pursuers == "paper policy":
                sensors, limit = paper, 2000
            else:
                sensors = {
                    a: RandomWaypointAgent(sc.side, rng=seed * 10 + k)
                    for k, a in enumerate(env.possible_agents[: sc.n_sensors])
                }
                limit = 200  # 10 s of game time: random waypoints are slow to plan
            if kind is None:
                evaders = lambda a: None  # noqa: E731 - keep the scenario's line
            elif kind == "random":
                evaders = lambda a, env=env: lambda o: env.action_space(a).sample()  # noqa: E731
            else:
                flee = FleeingEvader(sc.side, speed_max)
                evaders = lambda a, flee=flee: flee  # noqa: E731
            c, tracks = play(env, sensors, evaders, seed, limit)
            captured += c
            games += 1
            shown.setdefault((pursuers, name), tracks)
        results[(pursuers, name)] = captured / (games * sc.n_targets)
        print(
            f"{pursuers:16s} vs {name:20s}: capture rate {results[(pursuers, name)]:.2f} "
            f"({captured} of {games * sc.n_targets} targets, {games} games)"
        )

# %%
# Capture rates, and the targets' tracks against the paper's policy.
fig, axes = plt.subplots(1, 3, figsize=(14, 4.4))
ax = axes[0]
names = [m[0] for m in matches]
x = np.arange(len(names))
for k, pursuers in enumerate(("paper policy", "random waypoints")):
    ax.bar(x + 0.38 * (k - 0.5), [results[(pursuers, n)] for n in names], 0.38, label=pursuers)
ax.set_xticks(x, names, rotation=20, fontsize=8)
ax.set_ylabel("capture rate")
ax.set_ylim(0, 1.05)
ax.legend(fontsize=8)
ax.set_title("evaders against sensors")
for ax, name in zip(axes[1:], ("straight lines", "fleeing, sees 0.5 m"), strict=True):
    plot_workspace(ax, sc.workspace)
    for j, track in enumerate(shown[("paper policy", name)]):
        ax.plot(track[:, 0], track[:, 1], lw=1.5, label=f"target {j + 1}")
        ax.plot(*track[-1], "kx", ms=7)
    for s in sc.sensors:
        ax.plot(*s.position, "o", color="0.4", ms=4)
    ax.set_xlim(0, sc.side)
    ax.set_ylim(0, sc.side)
    ax.set_aspect("equal")
    ax.set_title(f"paper policy vs {name}", fontsize=9)
axes[1].legend(fontsize=7, loc="lower right")
fig.tight_layout()
plt.show()
