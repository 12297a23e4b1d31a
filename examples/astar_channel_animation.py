"""
A* searching for a channel, animated
====================================

In the spirit of PythonRobotics: the A* search of an obstacle-free channel
(sec. 3.3, eq. 3.17) watched cell by cell. The configuration space of a
square platform among obstacles is decomposed into convex cells (sec. 3.2);
A* expands cells (dark) from the start, guided by the straight-line
heuristic, keeps a frontier (light), and the channel found is mapped to
waypoints through the portals between cells.

The search is networkx's own ``astar_path``; the animation only records the
order in which it expands cells (through its weight callback) and discovers
them (through its heuristic).

Run: ``python examples/astar_channel_animation.py [OUT.gif]``
"""

import math
import sys

import matplotlib.pyplot as plt
import networkx as nx
import numpy as np
from matplotlib.animation import FuncAnimation
from matplotlib.collections import PolyCollection

from mpsensor.channel import waypoints_through
from mpsensor.decomposition import decompose
from mpsensor.plotting import plot_workspace
from mpsensor.scenario import Obstacle, Platform, Workspace

# %%
# A 20 m square with 16 random rectangular obstacles in staggered rows, a
# 0.5 m square platform with a 1 m sensing radius, no tracks: only void cells.
rng = np.random.default_rng(4)
obstacles = []
for row, y in enumerate((2.5, 6.5, 10.5, 14.5)):
    for x in np.arange(4) * 4.5 + (0.5 if row % 2 else 3.0):
        w, h = rng.uniform(1.5, 2.8), rng.uniform(0.8, 1.8)
        x0, y0 = min(x + rng.uniform(0.0, 0.6), 19.5 - w), y + rng.uniform(-0.6, 0.6)
        obstacles.append(Obstacle([(x0, y0), (x0 + w, y0), (x0 + w, y0 + h), (x0, y0 + h)]))
workspace = Workspace(20.0, tuple(obstacles))
dec = decompose(workspace, Platform.square(0.5), 1.0, [])
start, goal = np.array([1.0, 1.0]), np.array([19.0, 19.0])
c0, cf = (int(c) for c in dec.locate(np.vstack([start, goal])))
print(f"{dec.graph.number_of_nodes()} cells, {dec.graph.number_of_edges()} arcs")

# %%
# A* on the centroid distances with the straight-line heuristic, recording
# the expansions (the weight callback is called for each neighbour of the
# cell being expanded) and the discoveries (the heuristic is called once per
# cell pushed onto the queue).
xy = dec.centroids
events: list[tuple[str, int]] = []  # ("discover" | "expand", cell), in search order
expanding: list[int] = []


def heuristic(u: int, v: int) -> float:
    events.append(("discover", u))
    return math.hypot(*(xy[u] - xy[v]))


def weight(u: int, v: int, data: dict) -> float:
    if not expanding or expanding[-1] != u:  # the calls for one expansion are consecutive
        expanding.append(u)
        events.append(("expand", u))
    return data["distance"]


cells = nx.astar_path(dec.graph, c0, cf, heuristic=heuristic, weight=weight)
waypoints = waypoints_through(dec, cells, start, goal)
length = float(np.linalg.norm(np.diff(waypoints, axis=0), axis=1).sum())
order = list(dict.fromkeys(c for kind, c in events if kind == "expand"))
print(
    f"A* expanded {len(order)} of {len(xy)} cells; channel of "
    f"{len(cells)} cells, {len(waypoints)} waypoints, {length:.2f} m"
)

# %%
# The animation: one frame per expansion, then the channel and its waypoints.
polys = [np.asarray(p.exterior.coords) for p in dec.polygons]
fig, ax = plt.subplots(figsize=(5.5, 5.5), layout="compressed", dpi=72)
plot_workspace(ax, workspace)
for co in dec.c_obstacles:
    ax.fill(*np.asarray(co.exterior.coords).T, color="0.8", zorder=0)
cell_art = PolyCollection(polys, facecolors="none", edgecolors="tab:blue", lw=0.3, zorder=1)
ax.add_collection(cell_art)
ax.plot(*start, "go", ms=8, zorder=4)
ax.plot(*goal, "r*", ms=12, zorder=4)
(path_line,) = ax.plot([], [], "-o", color="crimson", lw=2, ms=3, zorder=5)
title = ax.set_title("")
# the state after each expansion: the cells expanded and the frontier
states = []
done: set[int] = set()
seen: set[int] = set()
for kind, c in events:
    (done if kind == "expand" else seen).add(c)
    if kind == "expand" and len(done) > len(states):
        states.append((set(done), seen - done))
states.append((set(done), seen - done))
step = max(1, len(states) // 40)  # at most about 40 search frames
frames = list(range(0, len(states) - 1, step)) + [len(states) - 1] * 8


def draw(n: int) -> None:
    closed, frontier = states[n]
    colours = [
        (0.12, 0.35, 0.75, 0.55) if c in closed else
        (0.55, 0.75, 1.0, 0.35) if c in frontier else (1, 1, 1, 0)
        for c in range(len(polys))
    ]  # fmt: skip
    cell_art.set_facecolors(colours)
    if n == len(states) - 1:
        path_line.set_data(*waypoints.T)
        title.set_text(f"channel: {len(cells)} cells, {length:.1f} m")
    else:
        path_line.set_data([], [])
        title.set_text(f"A*: {len(closed)} cells expanded, {len(frontier)} in the frontier")


draw(frames[0])  # the first frame's title before the first layout: it is not cut
animation = FuncAnimation(fig, draw, frames=frames, interval=120, repeat_delay=1500)
if len(sys.argv) > 1 and sys.argv[1].endswith(".gif"):
    animation.save(sys.argv[1], writer="pillow", fps=8)
    print("animation:", sys.argv[1])
plt.show()
