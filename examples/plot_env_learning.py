"""
Learning a pursuit gain on the flat environment (CEM, numpy only)
=================================================================

``parallel_env(..., flatten=True)`` gives every agent one ``float32``
observation vector and one ``Box`` action ``[mode, x, y]``
(:mod:`mpsensor.envs.flat`), the form that SuperSuit's wrappers and
single-vector learners (Stable-Baselines3, CleanRL) take;
``random_targets=True`` draws a new target at every reset from the reset's
seed (:mod:`mpsensor.envs.drawn`).  In the spirit of CleanRL's one-file
scripts, with numpy only, the cross-entropy method (CEM) tunes a linear
policy over the *nearest track* slice of the flat observation (found with
:meth:`~mpsensor.envs.SensorNetworkEnv.flat_layout`): the held sensor goes
to ``c + K (p - c) + T v``, where ``p`` and ``v`` are the track's estimated
position and velocity, ``c`` the centre of S, ``K`` a gain and ``T`` a lead
time (two parameters).  ``K = T = 0`` holds the sensor at the centre;
``K = 1, T = 0`` goes to the estimate.

One sensor (1 m/s) that sees all of S (a scan every second) chases one
target (0.2-0.4 m/s) drawn at random; reward +10 for the capture, -0.1 per
second.  What it learns, measured on 32 held-out seeds (targets never seen
in training; the numbers are printed below): the start (``K = T = 0``)
captures none; CEM's policy captures most.  The learning curve is the mean
return of CEM's mean policy on the three training seeds.

Needs the ``envs`` extra: ``pip install 'mpsensor[envs]'``.
Run: ``python examples/plot_env_learning.py``
"""

import matplotlib.pyplot as plt
import numpy as np

from mpsensor.envs import RewardWeights, parallel_env
from mpsensor.scenario import GameConfig, Scenario, Sensor, Target, Workspace

game = GameConfig(
    dt=1.0,
    t_max=20.0,
    capture_radius=0.5,
    capture_timeframe=0.0,
    policy="static",
    detection_model="scan",
    scan_interval=1.0,
    target_speed_min=0.2,
    target_speed_max=0.4,
)
sensor = Sensor((5.0, 5.0), 7.0, v_max=1.0, omega_max=3.0)
target = Target((0.0, 5.0), 0.0, 0.3)  # replaced at every reset (random_targets)
scenario = Scenario(Workspace(10.0), (sensor,), (target,), k=2, name="chase", game=game)
env = parallel_env(
    scenario,
    flatten=True,
    random_targets=True,
    max_tracks=1,
    max_detections=1,
    rewards=RewardWeights(capture=10.0, detection=0.0, escape=0.0, time=-0.1),
)
tracks = env.flat_layout("sensor_1").field("tracks")  # the slice [5:12]: x, y, vx, vy, ...
shape = env.observation_space("sensor_1").shape
print(f"flat observation {shape}, tracks at [{tracks.start}:{tracks.stop}]")
centre = np.full(2, scenario.side / 2)


def play(theta, seed):
    """One episode of the policy ``theta = (K, T)``; its return."""
    obs, _ = env.reset(seed=int(seed))
    total = 0.0
    while env.agents:
        x, y, vx, vy = obs["sensor_1"][tracks.start : tracks.start + 4]
        waypoint = centre + theta[0] * (np.array([x, y]) - centre) + theta[1] * np.array([vx, vy])
        obs, rewards, _, _, _ = env.step({"sensor_1": np.array([1.0, *waypoint], np.float32)})
        total += rewards["sensor_1"]
    return total


def captures():
    return sum(e.kind == "capture" for e in env.game.state.events)


# %%
# CEM: a Gaussian over (K, T); each iteration plays ten samples on the same
# three training seeds, keeps the best three and refits.  A waypoint outside
# S is fine: the environment clips it (``infos["clipped"]``).
rng = np.random.default_rng(0)
train = 100 + np.arange(3)
mean, std = np.zeros(2), np.array([0.6, 2.0])
curve = [np.mean([play(mean, q) for q in train])]
for it in range(6):
    samples = mean + std * rng.standard_normal((10, 2))
    scores = np.array([np.mean([play(s, q) for q in train]) for s in samples])
    elite = samples[np.argsort(scores)[-3:]]
    mean, std = elite.mean(axis=0), elite.std(axis=0) + 0.02
    curve.append(np.mean([play(mean, q) for q in train]))
    print(f"iteration {it + 1}: K = {mean[0]:5.2f}, T = {mean[1]:5.2f} s, return {curve[-1]:5.2f}")

# %%
# Before and after, on 32 held-out seeds.
held_out = 1000 + np.arange(32)
results = {}
for name, theta in (("start (K = T = 0)", np.zeros(2)), ("CEM", mean)):
    rets, caught = [], 0
    for q in held_out:
        rets.append(play(theta, q))
        caught += captures()
    results[name] = (float(np.mean(rets)), caught)
    print(f"{name:18s} held-out mean return {results[name][0]:6.2f}, captures {caught}/32")

fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
axes[0].plot(np.arange(len(curve)), curve, "o-")
axes[0].set_xlabel("CEM iteration")
axes[0].set_ylabel("mean return, 3 training seeds")
axes[0].set_title("learning curve")
names = list(results)
axes[1].bar(names, [results[n][1] for n in names], color=["0.6", "C0"])
axes[1].set_ylabel("captures, 32 held-out seeds")
axes[1].set_ylim(0, 32)
axes[1].set_title("before / after")
fig.tight_layout()
plt.show()
