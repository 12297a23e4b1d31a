"""Speed of the default ``solve_placement`` on the 9 suite problems, before/after (issue 23).

For every problem of ``benchmarks/placement.py`` (``PROBLEMS``) the default
solver (``solve_placement(problem, rng=seed)``, the problem's own
``NLPSettings``) runs on this tree ("after") and on a baseline revision
exported with ``git archive`` into a temporary directory ("before"), each
in a fresh interpreter, one problem after the other (before, then after),
so the ratios are side by side in one run.  Each interpreter first makes
one untimed call (it builds and JIT-compiles the NLP), then times the
seeds.  Values are the exact :math:`P_S^k` of the returned placements; each
placement's SHA-256 (its float64 bytes) is recorded, so "the same
placements" is checked bit for bit (``placements_identical``, pair by pair).

Then differential evolution (scipy, on the exact objective, popsize 15) is
given 10x the after-median wall time of the default solver on each problem
(``--de-seeds`` seeds); the target is that it ends *below* the default's
median value on every problem.

Targets (issue 23; medians, 2-core machine): <= 1 s for N <= 20 and
<= 5 s for N = 50 (quiet), values >= the baseline's on every problem.

Run: ``python benchmarks/placement_speed.py`` (``--baseline REV``,
``--seeds 3``, ``--problems a,b``, ``--de-seeds 1``, ``--no-de``,
``--coarse-tracks 1000``: the "after" side with a lighter surrogate in the
coarse continuation stage, ``NLPSettings.coarse_tracks``; ``--after-serial``:
the "after" side without the helper process, ``NLPSettings(parallel=False)``;
``--after-far-pairs``: the "after" side with the CasADi surrogate of every
pair, ``NLPSettings(far_pairs=True)``; ``--interleave R``: before and after
in two persistent workers, seed by seed in ABBA order, R rounds, so that each
ratio compares two solves seconds apart ("paired": the median of those
ratios)).
CPU times are the solving process's; the helper process's CPU (reaped by each
solve) is recorded separately (``cpu_children_s``).
Writes ``benchmarks/results/placement_speed.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from _bench import export_tree, finish, provenance

ROOT = Path(__file__).resolve().parents[1]
#: The last commit before the issue-23 placement work.
BASELINE = "22df380"


def placement_sha256(positions) -> str:
    """The SHA-256 of a placement's float64 bytes (N, 2): equal hashes, the same
    placement bit for bit."""
    import hashlib

    import numpy as np

    return hashlib.sha256(np.ascontiguousarray(positions, dtype=np.float64).tobytes()).hexdigest()


def measure(name: str, seeds: list[int], extra: dict | None = None) -> dict[str, list]:
    """Default solve on problem ``name`` for each seed: values, wall times, best starts
    (``extra``: ``NLPSettings`` fields over the problem's own, e.g. ``coarse_tracks``)."""
    import time

    import placement as suite

    from mpsensor.placement import NLPSettings, solve_placement

    _, build, kw = suite.PROBLEMS[name]
    problem = build()
    nlp = NLPSettings(**{**kw, **(extra or {})})
    t0 = time.perf_counter()
    solve_placement(problem, rng=10_000, nlp=nlp)  # builds (and JIT-compiles) the NLP
    first = time.perf_counter() - t0
    out: dict[str, list] = {"objective": [], "time_s": [], "cpu_s": [], "best_start": []}
    out["first_call_s"] = [first]
    out["cpu_children_s"], out["helper_tasks"], out["positions_sha256"] = [], [], []
    for seed in seeds:
        t0, c0, k0 = time.perf_counter(), time.process_time(), os.times()
        res = solve_placement(problem, rng=seed, nlp=nlp)
        out["time_s"].append(time.perf_counter() - t0)
        out["cpu_s"].append(time.process_time() - c0)
        k1 = os.times()  # the placement's helper process, reaped by the solve
        out["cpu_children_s"].append(
            k1.children_user + k1.children_system - k0.children_user - k0.children_system
        )
        out["helper_tasks"].append(res.stats.extra.get("helper_tasks", 0))
        out["objective"].append(float(res.objective))
        out["best_start"].append(res.stats.extra.get("best_start"))
        out["positions_sha256"].append(placement_sha256(res.positions))
    return out


def de_run(name: str, budget_s: float, seed: int) -> dict[str, float]:
    """Differential evolution on problem ``name`` stopped after ``budget_s`` seconds."""
    import placement as suite

    from mpsensor.placement import solve_placement

    os.environ["MPSENSOR_WORK_BUDGET"] = suite.DE_WORK_BUDGET  # the tracker's time stops DE
    problem = suite.PROBLEMS[name][1]()
    tracker = suite.DETracker(budget_s)
    opts = {"maxiter": 100_000, "popsize": 15, "callback": tracker}
    tracker.t0 = __import__("time").perf_counter()
    res = solve_placement(problem, method="differential_evolution", rng=seed, options=opts)
    return {"objective": float(res.objective), "time_s": float(res.stats.wall_time)}


def serve(name: str, extra: dict | None = None) -> None:
    """A worker of ``--interleave``: builds problem ``name`` and solves it once
    untimed, then for each seed read from stdin prints one JSON line
    (wall and CPU seconds, the helper's CPU, the objective)."""
    import time

    import placement as suite

    from mpsensor.placement import NLPSettings, solve_placement

    _, build, kw = suite.PROBLEMS[name]
    problem = build()
    nlp = NLPSettings(**{**kw, **(extra or {})})
    solve_placement(problem, rng=10_000, nlp=nlp)
    print(json.dumps({"ready": True}), flush=True)
    for line in sys.stdin:
        seed = int(line)
        t0, c0, k0 = time.perf_counter(), time.process_time(), os.times()
        res = solve_placement(problem, rng=seed, nlp=nlp)
        wall, cpu, k1 = time.perf_counter() - t0, time.process_time() - c0, os.times()
        helper = k1.children_user + k1.children_system - k0.children_user - k0.children_system
        out = {"time_s": wall, "cpu_s": cpu, "cpu_children_s": helper}
        out["positions_sha256"] = placement_sha256(res.positions)
        print(json.dumps({**out, "objective": float(res.objective)}), flush=True)


def _worker(tree: Path, name: str, extra: dict | None) -> subprocess.Popen:
    """A :func:`serve` process importing mpsensor from ``tree``, once ready."""
    code = (
        "import json, sys; sys.path.insert(0, sys.argv[1]); sys.path.insert(0, sys.argv[2]); "
        "import placement_speed as m; m.serve(*json.loads(sys.argv[3]))"
    )
    env = dict(os.environ, PYTHONPATH=str(tree), PYTHONDONTWRITEBYTECODE="1")
    argv = [str(tree), str(ROOT / "benchmarks"), json.dumps([name, extra])]
    proc = subprocess.Popen(
        [sys.executable, "-c", code, *argv], env=env, stdin=subprocess.PIPE,
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    json.loads(proc.stdout.readline())  # ready
    return proc


def interleaved(tree: Path, name: str, seeds: list[int], reps: int, extra: dict | None) -> dict:
    """Before and after of problem ``name`` in two persistent workers, one solve
    at a time, seed by seed in ABBA order (``reps`` rounds): each pair of
    solves of one seed is seconds apart, so the machine's drift (its speed
    varied 1.5x within minutes here) cancels in the pair's ratio."""
    procs = {"before": _worker(tree, name, None), "after": _worker(ROOT, name, extra)}
    out: dict[str, dict[str, list]] = {
        side: {
            "objective": [],
            "time_s": [],
            "cpu_s": [],
            "cpu_children_s": [],
            "positions_sha256": [],
            "seed": [],
        }  # fmt: skip
        for side in procs
    }
    try:
        for rep in range(reps):
            for j, seed in enumerate(seeds):
                order = ("before", "after") if (rep + j) % 2 == 0 else ("after", "before")
                for side in order:
                    proc = procs[side]
                    proc.stdin.write(f"{seed}\n")
                    proc.stdin.flush()
                    row = json.loads(proc.stdout.readline())
                    for key, value in row.items():
                        out[side][key].append(value)
                    out[side]["seed"].append(seed)
    finally:
        for proc in procs.values():
            proc.stdin.close()
            proc.wait()
    return out


def _run_tree(tree: Path, call: str, *args: object) -> dict:
    """``call(*args)`` of this module in a fresh interpreter importing mpsensor from ``tree``."""
    code = (
        "import json, sys; sys.path.insert(0, sys.argv[1]); sys.path.insert(0, sys.argv[2]); "
        "import placement_speed as m; "
        f"print(json.dumps(m.{call}(*json.loads(sys.argv[3]))))"
    )
    env = dict(os.environ, PYTHONPATH=str(tree), PYTHONDONTWRITEBYTECODE="1")
    argv = [str(tree), str(ROOT / "benchmarks"), json.dumps(list(args))]
    res = subprocess.run(
        [sys.executable, "-c", code, *argv], env=env, capture_output=True, text=True, check=True
    )
    return json.loads(res.stdout.strip().splitlines()[-1])


def main() -> None:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import placement as suite

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default=BASELINE, help="git revision of the 'before' tree")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--problems", default=",".join(suite.PROBLEMS))
    ap.add_argument("--de-seeds", type=int, default=1)
    ap.add_argument("--no-de", action="store_true")
    ap.add_argument(
        "--coarse-tracks",
        type=int,
        default=None,
        help="NLPSettings.coarse_tracks of the 'after' side (default: the solver's default)",
    )
    ap.add_argument(
        "--after-serial",
        action="store_true",
        help="the 'after' side without the helper process (NLPSettings(parallel=False))",
    )
    ap.add_argument(
        "--after-far-pairs",
        action="store_true",
        help="the 'after' side with the CasADi surrogate of every pair "
        "(NLPSettings(far_pairs=True)): whether a value difference is the numpy surrogate's",
    )
    ap.add_argument(
        "--interleave",
        type=int,
        default=0,
        metavar="R",
        help="R rounds of before/after seed by seed in ABBA order in two persistent "
        "workers (ratios per pair: see interleaved); 0: before, then after",
    )
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/placement_speed.json")
    opts = ap.parse_args()
    prov = provenance()
    names, seeds = opts.problems.split(","), list(range(opts.seeds))
    load_start = os.getloadavg()
    runs: dict[str, dict] = {}
    after_kw = {} if opts.coarse_tracks is None else {"coarse_tracks": opts.coarse_tracks}
    if opts.after_serial:
        after_kw["parallel"] = False
    if opts.after_far_pairs:
        after_kw["far_pairs"] = True
    with tempfile.TemporaryDirectory(prefix="placement_speed_") as tmp:
        commit = export_tree(opts.baseline, Path(tmp))
        for name in names:
            if opts.interleave:
                runs[name] = interleaved(Path(tmp), name, seeds, opts.interleave, after_kw)
            else:
                runs[name] = {
                    "before": _run_tree(Path(tmp), "measure", name, seeds),
                    "after": _run_tree(ROOT, "measure", name, seeds, after_kw),
                }
            r = runs[name]
            print(
                f"{name:15s} before {statistics.median(r['before']['objective']):.6f} "
                f"{statistics.median(r['before']['time_s']):6.2f} s   after "
                f"{statistics.median(r['after']['objective']):.6f} "
                f"{statistics.median(r['after']['time_s']):6.2f} s   CPU "
                f"{statistics.median(r['before']['cpu_s']):.2f} -> "
                f"{statistics.median(r['after']['cpu_s']):.2f} s (+ helper "
                f"{statistics.median(r['after'].get('cpu_children_s', [0.0])):.2f} s) "
                f"(load {os.getloadavg()[0]:.1f})",
                flush=True,
            )
            if not opts.no_de:
                budget = 10.0 * statistics.median(r["after"]["time_s"])
                r["de"] = [_run_tree(ROOT, "de_run", name, budget, s) for s in range(opts.de_seeds)]
                r["de_budget_s"] = budget
    rows = []
    hdr = (
        f"{'problem':15s} {'N':>3s} {'before P':>9s} {'after P':>9s} {'before':>8s} "
        f"{'after':>8s} {'ratio':>6s} {'paired':>6s} {'DE@10x':>9s}"
    )
    print(
        f"\nmedians over seeds {seeds}; load at start {load_start[0]:.1f}, at end "
        f"{os.getloadavg()[0]:.1f} (2 cores, shared: not quiet)\n{hdr}"
    )
    for name, r in runs.items():
        n = len(suite.PROBLEMS[name][1]().radii)
        b_obj, a_obj = (statistics.median(r[t]["objective"]) for t in ("before", "after"))
        b_t, a_t = (statistics.median(r[t]["time_s"]) for t in ("before", "after"))
        pairs = [b / a for b, a in zip(r["before"]["time_s"], r["after"]["time_s"], strict=True)]
        de = max((d["objective"] for d in r.get("de", [])), default=float("nan"))
        row = {
            "problem": name,
            "n_sensors": n,
            "before_objective": b_obj,
            "after_objective": a_obj,
            "before_time_s": b_t,
            "after_time_s": a_t,
            "speedup": b_t / a_t,
            "paired_speedups": pairs,  # per (seed, round); the pairs of --interleave
            "median_paired_speedup": statistics.median(pairs),
            "before_cpu_s": statistics.median(r["before"]["cpu_s"]),
            "after_cpu_s": statistics.median(r["after"]["cpu_s"]),
            "after_cpu_helper_s": statistics.median(r["after"].get("cpu_children_s", [0.0])),
            "value_not_lower": a_obj >= b_obj - 1e-12,
            # the same placement bit for bit, pair by pair (same seed, same round)
            "placements_identical": r["before"].get("positions_sha256") is not None
            and r["before"]["positions_sha256"] == r["after"]["positions_sha256"],
            "de_best_at_10x": de,
            "de_below_default": de < a_obj if r.get("de") else None,
            "time_target_met_if_quiet": a_t <= (1.0 if n <= 20 else 5.0),
        }
        rows.append(row)
        print(
            f"{name:15s} {n:3d} {b_obj:9.6f} {a_obj:9.6f} {b_t:7.2f}s {a_t:7.2f}s "
            f"{b_t / a_t:6.2f} {statistics.median(pairs):6.2f} {de:9.6f} "
            f"{'same' if row['placements_identical'] else 'DIFFERENT'} placements"
        )
    result = {
        "benchmark": "placement_speed",
        "provenance": finish(prov),
        "baseline_commit": commit,
        "seeds": seeds,
        "interleave_rounds": opts.interleave,
        "after_nlp_settings": after_kw,
        "rows": rows,
        "runs": runs,
    }
    opts.out.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {opts.out}")


if __name__ == "__main__":
    main()
