"""Does CasADi's JIT pay for itself in placement? (issue 25)

One fresh process per (method, mode): ``first`` is the first
``solve_placement`` of the process (NLP build, C compile when JIT, one start),
``next`` the mean of three more (built object cached).  ``vm`` forces CasADi's
virtual machine.  Scenario 2, ``n_starts=1``, seeds 0-3.

Usage: ``python benchmarks/jit_speed.py [out.json]``
(default ``benchmarks/results/jit_speed.json``).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from _bench import finish, provenance

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, sys, time
import mpsensor._casadi as C
from mpsensor.io import load_scenario
from mpsensor.placement import PlacementProblem, solve_placement
mode, method, scenario = sys.argv[1:4]
if mode == "vm":
    C._JIT = {}
sc = load_scenario(scenario)
prob = PlacementProblem.from_scenario(sc, k=sc.k_partial)
t0 = time.perf_counter()
r = solve_placement(prob, method=method, n_starts=1, rng=0)
first = time.perf_counter() - t0
ts = []
for seed in (1, 2, 3):
    t0 = time.perf_counter()
    solve_placement(prob, method=method, n_starts=1, rng=seed)
    ts.append(time.perf_counter() - t0)
print(json.dumps({"first": first, "next": sum(ts) / 3, "objective": float(r.objective),
                  "jit": bool(C.jit_options()) and mode == "jit"}))
"""


def main() -> None:
    prov = provenance()
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "benchmarks/results/jit_speed.json"
    scenario = str(ROOT / "problems" / "scenario2.toml")
    rows = {}
    for method in ("ipopt", "sqp"):
        for mode in ("jit", "vm"):
            run = subprocess.run(
                [sys.executable, "-c", CHILD, mode, method, scenario],
                capture_output=True,
                text=True,
                check=True,
            )
            rows[f"{method}/{mode}"] = json.loads(run.stdout.strip().splitlines()[-1])
            print(method, mode, rows[f"{method}/{mode}"], flush=True)
    for method in ("ipopt", "sqp"):
        jit, vm = rows[f"{method}/jit"], rows[f"{method}/vm"]
        print(
            f"{method}: JIT first {jit['first']:.2f} s vs VM {vm['first']:.2f} s; "
            f"next {jit['next']:.2f} s vs {vm['next']:.2f} s ({vm['next'] / jit['next']:.2f}x); "
            f"same objective: {jit['objective'] == vm['objective']}"
        )
    out.parent.mkdir(parents=True, exist_ok=True)
    record = {"provenance": finish(prov), **rows}
    out.write_text(json.dumps(record, indent=2) + "\n")


if __name__ == "__main__":
    main()
