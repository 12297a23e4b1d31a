"""Two-team environment benchmark (issue 22): environment steps per second on Scenario 2.

Plays ``mpsensor.envs.parallel_env("problems/scenario2.toml", ...)`` with
random actions and counts environment steps (one step of dt = 0.05 s each)
per second of wall time.  Conditions, in one process:

1. ``evaders="motion"`` (the sensors' environment of before), pursuers
   steady (every sensor follows the game's policy: no action): the
   reference;
2. ``evaders="agents"``, evaders that send no action (they keep their
   legs: the same game as 1), pursuers steady: the cost of the evaders'
   observations and rewards alone;
3. ``evaders="agents"``, evaders random (``action_space.sample()``: a new
   heading and speed, so a new straight leg, every step), pursuers steady:
   what the evader team costs (the part of the ``i22-agents`` branch);
4. ``evaders="agents"``, both teams random (the sensors' waypoint changes
   every step: the pursuers' waypoint path, which another branch speeds up).

A game that ends is reset with the next seed (the resets are timed too).
The games differ between conditions: random evaders start on the boundary
of S in Scenario 2 and often leave at once (short games, more resets; the
table prints the games played).  Each condition: one untimed warm-up of
``--warmup`` steps, then ``--repeats`` timed runs of ``--steps`` steps
(``--random-steps`` for condition 4); the figure is the median.  The
evader part of the wall time (their observations, the steering of the
targets, their rewards: wrapped with ``time.perf_counter``) is printed as a
share.  Target: >= 200 steps/s with random actions (issue 22).

Prints a table, writes ``benchmarks/results/env_agents.json``.

Run: ``python benchmarks/env_agents.py`` (``--quick``: fewer steps, results
in ``env_agents_quick.json``).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

from _bench import finish, provenance

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import mpsensor.envs.game_env as game_env  # noqa: E402
from mpsensor.envs import parallel_env  # noqa: E402
from mpsensor.io import write_json  # noqa: E402

SCENARIO = ROOT / "problems" / "scenario2.toml"
TARGET = 200.0

#: (name, evaders, what the evaders do, whether the pursuers act at random)
CONDITIONS = (
    ("motion, pursuers steady", "motion", None, False),
    ("agents, evaders keep, pursuers steady", "agents", "keep", False),
    ("agents, evaders random, pursuers steady", "agents", "random", False),
    ("agents, both random", "agents", "random", True),
)


class _Clock:
    """Wall time spent in the wrapped evader functions, s."""

    def __init__(self) -> None:
        self.total = 0.0

    def wrap(self, fn):
        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.total += time.perf_counter() - t0

        return timed


def play(env, n_steps: int, random_evaders: bool, random_pursuers: bool, seed: int):
    """``n_steps`` environment steps (resets included); (wall time s, games started).

    An agent that does not act random sends no action (a sensor: the game's
    policy; an evader: it keeps its leg)."""
    obs, _ = env.reset(seed=seed)
    for k, a in enumerate(env.possible_agents):
        env.action_space(a).seed(seed + k)
    games = 1
    t0 = time.perf_counter()
    for _ in range(n_steps):
        if not env.agents:
            env.reset(seed=seed + games)
            games += 1
        acts = {
            a: env.action_space(a).sample()
            for a in env.agents
            if (random_evaders if a.startswith("evader") else random_pursuers)
        }
        env.step(acts)
    return time.perf_counter() - t0, games


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=1200)
    ap.add_argument("--random-steps", type=int, default=300)
    ap.add_argument("--warmup", type=int, default=50)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    prov = provenance(None if argv is None else [__file__, *argv])
    if args.quick:
        args.steps, args.random_steps, args.repeats = 200, 60, 1
    out = args.out or ROOT / "benchmarks" / "results" / (
        "env_agents_quick.json" if args.quick else "env_agents.json"
    )
    clock = _Clock()
    # the evader team's share: its observation, steering and reward functions
    game_env.evader_observation = clock.wrap(game_env.evader_observation)
    game_env.evader_rewards = clock.wrap(game_env.evader_rewards)
    game_env.SensorNetworkEnv._steer = clock.wrap(game_env.SensorNetworkEnv._steer)
    rows = []
    head = f"{'condition':42s} {'steps/s':>9s} {'min':>8s} {'max':>8s} {'evader %':>9s}"
    print(f"{head} {'games':>6s}  target")
    for name, evaders, evader_action, random_pursuers in CONDITIONS:
        random_evaders = evader_action == "random"
        env = parallel_env(SCENARIO, evaders=evaders)
        n = args.random_steps if random_pursuers else args.steps
        play(env, args.warmup, random_evaders, random_pursuers, seed=1000)
        rates, shares, games = [], [], []
        for r in range(args.repeats):
            clock.total = 0.0
            wall, g = play(env, n, random_evaders, random_pursuers, seed=r)
            rates.append(n / wall)
            shares.append(clock.total / wall)
            games.append(g)
        med = statistics.median(rates)
        verdict = "PASS" if med >= TARGET else f"MISS ({med / TARGET:.2f}x of {TARGET:.0f})"
        print(
            f"{name:42s} {med:9.1f} {min(rates):8.1f} {max(rates):8.1f} "
            f"{100 * statistics.median(shares):8.1f}% {sum(games):6d}  {verdict}"
        )
        rows.append(
            {
                "condition": name,
                "evaders": evaders,
                "evader_actions": evader_action,
                "random_pursuers": random_pursuers,
                "steps": n,
                "steps_per_s_median": med,
                "steps_per_s": rates,
                "evader_share": shares,
                "games": games,
                "meets_200": med >= TARGET,
            }
        )
    write_json(
        out,
        {
            "benchmark": "env_agents",
            "provenance": finish(prov),
            "scenario": "problems/scenario2.toml",
            "target_steps_per_s": TARGET,
            "repeats": args.repeats,
            "warmup": args.warmup,
            "rows": rows,
        },
    )
    print(f"wrote {out}\nreproduce: {prov['command']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
