"""Where the default placement's work goes, as a record (issue 23's profile of a miss).

For each named suite problem (``benchmarks/placement.py``) and seed, two
measurements in this process, after one untimed solve (it builds and
JIT-compiles the NLP):

1. **The work and its floor.**  The default ``solve_placement`` (with its
   helper process): wall time, this process's CPU and the helper's (reaped
   by the solve, ``os.times`` of the children).  On ``c`` cores no schedule
   ends before ``(CPU + helper CPU) / c``: the ``floor_s`` of the record.
2. **The parts of the work.**  The same solve serially
   (``NLPSettings(parallel=False)``, the same placement: the helper's
   results are the serial ones) under ``cProfile``, summed into parts:

   * ``ipopt_own_s``: the time inside CasADi's ``Function_call`` less the
     Python callbacks it calls (the surrogate): IPOPT's own work with CasADi's
     and the compiled constraints';
   * ``surrogate_s``: the numpy surrogate's callbacks (value and gradient);
   * ``refine_s``: the refinement on the exact objective (``_refine_best``);
   * ``exact_kernel_s``: inside the whole solve, the exact coverage values and
     gains (``coverage.discrete._values`` and ``coverage.gains._gain``);
   * ``total_s``: the profiled solve (cProfile slows Python-heavy parts more
     than compiled ones, so the shares, not the seconds, are the finding).

Run: ``python benchmarks/placement_profile.py --problems s2_box,hetero_k3,s2_disjoint
--seeds 0,1,2`` (``--out FILE``).  Writes
``benchmarks/results/placement_profile.json``.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import pstats
import statistics
import sys
import time
from pathlib import Path

from _bench import finish, provenance

ROOT = Path(__file__).resolve().parents[1]

#: (file suffix, function name) of the profile's parts; cumulative times.
PARTS = {
    "surrogate_s": (("placement/pairs.py", "eval_buffer"),),
    "refine_s": (("placement/polish.py", "_refine_best"),),
    "exact_kernel_s": (("coverage/discrete.py", "_values"), ("coverage/gains.py", "_gain")),
}


def _cumulative(stats: pstats.Stats, keys) -> float:
    """Cumulative seconds of the functions ``keys`` ((file suffix, name) pairs)."""
    total = 0.0
    for (path, _, name), (_, _, _, cum, _) in stats.stats.items():
        if any(path.endswith(p) and name == n for p, n in keys):
            total += cum
    return total


def _casadi_own(stats: pstats.Stats) -> float:
    """Seconds inside ``Function_call`` less the Python callbacks under it."""
    own = 0.0
    for (_, _, name), (_, _, tottime, _, _) in stats.stats.items():
        if "Function_call" in name:
            own += tottime
    return own


def measure(name: str, seed: int) -> dict:
    """The two measurements of one problem and seed (module docstring)."""
    import placement as suite

    from mpsensor.placement import NLPSettings, solve_placement

    _, build, kw = suite.PROBLEMS[name]
    problem = build()
    settings = NLPSettings(**kw)
    solve_placement(problem, rng=10_000, nlp=settings)  # build and compile, untimed
    t0, c0, k0 = time.perf_counter(), time.process_time(), os.times()
    res = solve_placement(problem, rng=seed, nlp=settings)
    wall, cpu, k1 = time.perf_counter() - t0, time.process_time() - c0, os.times()
    helper = k1.children_user + k1.children_system - k0.children_user - k0.children_system
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    prof = cProfile.Profile()
    serial = NLPSettings(**{**kw, "parallel": False})
    t1 = time.perf_counter()
    prof.enable()
    res_serial = solve_placement(problem, rng=seed, nlp=serial)
    prof.disable()
    total = time.perf_counter() - t1
    st = pstats.Stats(prof)
    parts = {key: _cumulative(st, funcs) for key, funcs in PARTS.items()}
    parts["ipopt_own_s"] = _casadi_own(st)
    return {
        "problem": name,
        "seed": seed,
        "objective": float(res.objective),
        "serial_same_objective": float(res_serial.objective) == float(res.objective),
        "wall_s": wall,
        "cpu_s": cpu,
        "cpu_helper_s": helper,
        "cores": cores,
        "floor_s": (cpu + helper) / max(cores, 1),
        "iterations": int(res.stats.iterations),
        "total_s": total,
        **parts,
        "shares": {k: v / total for k, v in parts.items()},
    }


def main() -> None:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import placement as suite

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", default="s2_box,hetero_k3,s2_disjoint")
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/placement_profile.json")
    opts = ap.parse_args()
    prov = provenance()
    names = opts.problems.split(",")
    for n in names:
        if n not in suite.PROBLEMS:
            ap.error(f"--problems: unknown problem {n!r}; known: {', '.join(suite.PROBLEMS)}")
    seeds = [int(s) for s in opts.seeds.split(",")]
    rows = []
    for n in names:
        for s in seeds:
            r = measure(n, s)
            rows.append(r)
            print(
                f"{n:12s} seed {s}: wall {r['wall_s']:.2f} s, CPU {r['cpu_s']:.2f} + helper "
                f"{r['cpu_helper_s']:.2f} s -> floor {r['floor_s']:.2f} s on {r['cores']} cores; "
                f"serial profile {r['total_s']:.2f} s: IPOPT own {r['ipopt_own_s']:.2f}, "
                f"surrogate {r['surrogate_s']:.2f}, refinement {r['refine_s']:.2f}, "
                f"exact kernel {r['exact_kernel_s']:.2f} s",
                flush=True,
            )
    summary = {}
    for n in names:
        mine = [r for r in rows if r["problem"] == n]
        summary[n] = {
            k: statistics.median(r[k] for r in mine)
            for k in ("wall_s", "floor_s", "cpu_s", "cpu_helper_s", "total_s")
        } | {
            f"share_{k}": statistics.median(r["shares"][k] for r in mine)
            for k in ("ipopt_own_s", "surrogate_s", "refine_s", "exact_kernel_s")
        }
    for n, s in summary.items():
        print(
            f"{n:12s} median wall {s['wall_s']:.2f} s, floor {s['floor_s']:.2f} s; shares of the "
            f"serial work: IPOPT own {s['share_ipopt_own_s']:.0%}, surrogate "
            f"{s['share_surrogate_s']:.0%}, refinement {s['share_refine_s']:.0%} (exact kernel "
            f"{s['share_exact_kernel_s']:.0%} of the whole)"
        )
    opts.out.parent.mkdir(parents=True, exist_ok=True)
    record = {"benchmark": "placement_profile", "rows": rows, "summary": summary}
    record["provenance"] = finish(prov)
    opts.out.write_text(json.dumps(record, indent=1) + "\n")
    print(f"wrote {opts.out}")


if __name__ == "__main__":
    main()
