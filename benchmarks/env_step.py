"""Benchmark of the environment step: steps/s with steady and random actions (issues 22, 23).

``mpsensor.envs.parallel_env("problems/scenario2.toml")`` (5 sensors, one
game step per environment step) is stepped with

- **steady** actions: every agent repeats one sampled action, so a held
  sensor keeps the waypoint it was sent to and is not re-planned;
- **random** actions: ``action_space(agent).sample()`` every step (what an
  untrained RL policy does): a new waypoint, hence a new plan and a new
  collision-safe reference, for every held sensor at every step.

The same measurement runs on this tree ("after") and on a baseline revision
exported with ``git archive`` into a temporary directory outside the
repository ("before"), in fresh interpreters, interleaved repeat by repeat,
so the ratios are side by side in one run.  Only ``env.step`` calls are
timed (resets when a game ends are not).  Target (issue 22): >= 200 steps/s
with random actions on a 2-core machine.

``--evaders agents`` measures the two-team environment instead
(``parallel_env(..., evaders="agents")``: the evaders are agents too, and
"random" samples every agent's action, both teams; issue 22's target is
on this one), against ``--baseline`` (default: the commit before the exact
caches of the waypoint path, :data:`AGENTS_BASELINE`).

Run: ``python benchmarks/env_step.py`` (``--baseline REV``, default the
commit before the vectorised trajectories; ``--evaders agents``: the two-team
environment; ``--ablate``: each exact cache of the two-team step switched off
alone, steps per CPU second, ``benchmarks/results/env_caches.json``;
``--profile`` prints the cProfile of the random-action run on this tree;
``--quick`` for a smoke run, no JSON unless ``--out``).  Writes
``benchmarks/results/env_step.json`` (``env_step_agents.json`` with
``--evaders agents``; ``--out FILE`` elsewhere), with the provenance of this
tree (``_bench.provenance``: its commit, the "after" side) and the baseline's
commit.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from _bench import export_tree, finish, provenance

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = "problems/scenario2.toml"
#: The last commit before the vectorised trajectories (issue 23's "Environment" item).
BASELINE = "f4f1ed8"
#: The last commit before the exact caches of the agents' waypoint paths (issue 22, two teams).
AGENTS_BASELINE = "bad7d68"


def measure(
    steps: int,
    seeds: list[int],
    kinds: tuple[str, ...] = ("steady", "random"),
    evaders: str = "motion",
) -> dict[str, list[float]]:
    """Steps/s per seed for each action kind, in this interpreter (the tree on ``sys.path``);
    ``evaders``: the environment's ``evaders`` argument (``"motion"``: not passed)."""
    import mpsensor.envs as envs

    extra = {} if evaders == "motion" else {"evaders": evaders}
    env = envs.parallel_env(str(ROOT / SCENARIO), **extra)
    out: dict[str, list[float]] = {kind: [] for kind in kinds}
    for kind in out:
        for seed in seeds:
            env.reset(seed=seed)
            for i, agent in enumerate(env.possible_agents):
                env.action_space(agent).seed(1000 * seed + i)
            fixed = {a: env.action_space(a).sample() for a in env.agents}
            spent = 0.0
            for _ in range(steps):
                if not env.agents:
                    env.reset(seed=seed + 1)
                acts = {
                    a: env.action_space(a).sample() if kind == "random" else fixed[a]
                    for a in env.agents
                }
                t0 = time.perf_counter()
                env.step(acts)
                spent += time.perf_counter() - t0
            out[kind].append(steps / spent)
    return out


def _run_tree(
    tree: Path, steps: int, seeds: list[int], evaders: str = "motion"
) -> dict[str, list[float]]:
    """:func:`measure` in a fresh interpreter that imports ``mpsensor`` from ``tree``."""
    code = (
        "import json, sys; sys.path.insert(0, sys.argv[1]); "
        "sys.path.insert(0, sys.argv[2]); import env_step; "
        "print(json.dumps(env_step.measure(int(sys.argv[3]), json.loads(sys.argv[4]), "
        "evaders=sys.argv[5])))"
    )
    env = dict(os.environ, PYTHONPATH=str(tree), PYTHONDONTWRITEBYTECODE="1")
    args = [str(tree), str(ROOT / "benchmarks"), str(steps), json.dumps(seeds), evaders]
    res = subprocess.run(
        [sys.executable, "-c", code, *args], env=env, capture_output=True, text=True, check=True
    )
    return json.loads(res.stdout.strip().splitlines()[-1])


def profile(steps: int, evaders: str = "motion") -> str:
    """The cProfile of ``steps`` random-action steps on this tree (top 25 by cumulative time)."""
    import cProfile
    import io
    import pstats

    sys.path.insert(0, str(ROOT))
    import mpsensor.envs  # noqa: F401  (imports are not profiled)

    prof = cProfile.Profile()
    prof.enable()
    measure(steps, [0], ("random",), evaders)
    prof.disable()
    buf = io.StringIO()
    pstats.Stats(prof, stream=buf).sort_stats("cumulative").print_stats(25)
    return buf.getvalue()


def _cache_switches() -> dict[str, tuple[Any, str, Any]]:
    """Issue 22's exact caches of this tree: name -> (module, attribute, its plain stand-in)."""
    import numpy as np
    import shapely

    import mpsensor.channel.pursuit as pursuit
    import mpsensor.channel.waypoints as waypoints
    import mpsensor.control.unicycle as unicycle
    import mpsensor.sim.agents as agents

    class NoStore(dict):
        def __setitem__(self, key, value) -> None:
            pass

    def padded(dec):
        free = dec.free_space.buffer(1e-9 * max(1.0, dec.configuration_space.length))
        shapely.prepare(free)
        return free

    return {
        "padded free space": (waypoints, "_padded_free_space", padded),
        "integrated step": (agents, "_INTEGRATED", NoStore()),
        "unwrap fast path": (unicycle, "_unwrap", np.unwrap),
        "centroid lists": (pursuit, "_centroid_lists", lambda dec: dec.centroids.T.tolist()),
    }


def ablate(steps: int, seeds: list[int], repeats: int) -> dict[str, list[float]]:
    """Both-random steps per CPU second (``time.process_time``, less sensitive to the
    other processes than wall time) of the two-team environment on this tree with
    all caches, none, and each one switched off alone; the configurations run in a
    shuffled order every repeat (seeded), in this one interpreter."""
    import random

    sys.path.insert(0, str(ROOT))
    import mpsensor.envs as envs

    switches = _cache_switches()
    plain = {name: getattr(mod, attr) for name, (mod, attr, _) in switches.items()}
    env = envs.parallel_env(str(ROOT / SCENARIO), evaders="agents")

    def rate(seed: int) -> float:
        env.reset(seed=seed)
        for i, agent in enumerate(env.possible_agents):
            env.action_space(agent).seed(1000 * seed + i)
        spent = 0.0
        for _ in range(steps):
            if not env.agents:
                env.reset(seed=seed + 1)
            acts = {a: env.action_space(a).sample() for a in env.agents}
            t0 = time.process_time()
            env.step(acts)
            spent += time.process_time() - t0
        return steps / spent

    configs = ["all caches", "no caches"] + [f"without {name}" for name in switches]
    out: dict[str, list[float]] = {c: [] for c in configs}
    order = list(configs)
    rng = random.Random(0)
    rate(99)  # warm-up
    for _ in range(repeats):
        rng.shuffle(order)
        for config in order:
            for name, (mod, attr, off) in switches.items():
                on = config == "all caches" or (config != "no caches" and name not in config)
                setattr(mod, attr, plain[name] if on else off)
            out[config] += [rate(seed) for seed in seeds]
    for name, (mod, attr, _) in switches.items():
        setattr(mod, attr, plain[name])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default=None, help="git revision of the 'before' tree")
    ap.add_argument("--evaders", choices=("motion", "agents"), default="motion")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=None, help="JSON output (default: see above)")
    ap.add_argument(
        "--ablate",
        action="store_true",
        help="the two-team environment on this tree with each exact cache switched off alone",
    )
    opts = ap.parse_args()
    opts.provenance = provenance(root=ROOT)  # the "after" tree
    if opts.ablate:
        _main_ablate(opts)
        return
    if opts.quick:
        opts.steps, opts.repeats, opts.seeds = 40, 1, 1
    if opts.baseline is None:
        opts.baseline = BASELINE if opts.evaders == "motion" else AGENTS_BASELINE
    seeds = list(range(opts.seeds))
    load_start = os.getloadavg()[0]
    runs: dict[str, dict[str, list[float]]] = {
        t: {"steady": [], "random": []} for t in ("before", "after")
    }
    with tempfile.TemporaryDirectory(prefix="env_step_") as tmp:
        commit = export_tree(opts.baseline, Path(tmp))
        for _ in range(opts.repeats):
            for tree, path in (("before", Path(tmp)), ("after", ROOT)):
                for kind, rates in _run_tree(path, opts.steps, seeds, opts.evaders).items():
                    runs[tree][kind] += rates
    med = {t: {k: statistics.median(v) for k, v in r.items()} for t, r in runs.items()}
    print(
        f"environment steps/s on {SCENARIO} (evaders={opts.evaders}), {opts.steps} steps x "
        f"{opts.seeds} seeds x {opts.repeats} repeats, before = {opts.baseline} "
        f"(median; load {load_start:.2f} -> {os.getloadavg()[0]:.2f})"
    )
    print(f"{'actions':8s} {'before':>10s} {'after':>10s} {'ratio':>7s}")
    for kind in ("steady", "random"):
        b, a = med["before"][kind], med["after"][kind]
        print(f"{kind:8s} {b:10.1f} {a:10.1f} {a / b:7.2f}")
    target = med["after"]["random"] >= 200.0
    print(f"target >= 200 steps/s with random actions: {'met' if target else 'MISSED'}")
    prof = profile(opts.steps, opts.evaders) if opts.profile else None
    if prof:
        print(prof)
    result = {
        "benchmark": "env_step",
        "provenance": finish(opts.provenance),
        "scenario": SCENARIO,
        "evaders": opts.evaders,
        "baseline_commit": commit,
        "steps": opts.steps,
        "seeds": seeds,
        "repeats": opts.repeats,
        "steps_per_s": runs,
        "median_steps_per_s": med,
        "ratio_after_over_before": {k: med["after"][k] / med["before"][k] for k in med["after"]},
        "target_random_200_met": target,
        "profile_after_random": prof,
    }
    if opts.out is not None or not opts.quick:
        name = "env_step.json" if opts.evaders == "motion" else "env_step_agents.json"
        out = opts.out or ROOT / "benchmarks" / "results" / name
        out.write_text(json.dumps(result, indent=1) + "\n")
        print(f"wrote {out}")


def _main_ablate(opts: argparse.Namespace) -> None:
    """``--ablate``: print the table, write ``benchmarks/results/env_caches.json``."""
    if opts.quick:
        opts.steps, opts.repeats, opts.seeds = 40, 1, 1
    seeds = list(range(opts.seeds))
    load_start = os.getloadavg()[0]
    runs = ablate(opts.steps, seeds, opts.repeats)
    med = {c: statistics.median(v) for c, v in runs.items()}
    ref = med["all caches"]
    print(
        f"two-team environment, both teams random, {opts.steps} steps x {opts.seeds} seeds x "
        f"{opts.repeats} repeats: steps per CPU second (median; load {load_start:.2f} -> "
        f"{os.getloadavg()[0]:.2f})"
    )
    print(f"{'configuration':34s} {'steps/cpu-s':>12s} {'all/this':>9s}")
    for config, m in med.items():
        print(f"{config:34s} {m:12.1f} {ref / m:9.2f}")
    if opts.out is not None or not opts.quick:
        out = opts.out or ROOT / "benchmarks" / "results" / "env_caches.json"
        result = {
            "benchmark": "env_step --ablate",
            "provenance": finish(opts.provenance),
            "scenario": SCENARIO,
            "clock": "time.process_time",
            "steps": opts.steps,
            "seeds": seeds,
            "repeats": opts.repeats,
            "steps_per_cpu_s": runs,
            "median_steps_per_cpu_s": med,
            "all_over_this": {c: ref / m for c, m in med.items()},
        }
        out.write_text(json.dumps(result, indent=1) + "\n")
        print(f"wrote {out}")


if __name__ == "__main__":
    main()
