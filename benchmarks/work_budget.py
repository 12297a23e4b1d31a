"""Calibration of the work budget (issue 25, session 30): CPU time of crowd games and of
differential evolution, against the estimates of :mod:`mpsensor.budget`.

``crowd N,M,MOBILE,SEED,T_MAX ...``: one ``mpsensor run --no-figures`` per spec on
Scenario 2's square without obstacles, with ``N`` sensors (radius 0.5 m; ``-``: the
file's 5) at seeded random positions and ``M`` targets (entering at x = 0, heading 0,
0.4 m/s; ``-``: the file's 2); prints wall and CPU seconds (CPU: the child's
``ru_utime + ru_stime``, fair on a loaded machine) and the budget's estimate.  The cost
of a step is the difference of two horizons of the same game over their steps.

``de PATH,N,GENERATIONS[,STEP] ...``: :func:`mpsensor.placement.solve_placement` with
``method="differential_evolution"``, ``maxiter=GENERATIONS``, ``tol=0`` on the file's
problem (``N`` sensors: the file's radii repeated; ``-``: the file's), wall time per
member evaluation and per unit of :func:`mpsensor.budget.de_work`.

``search SPEC,INDEX,MAXITER,POPSIZE ...``: :func:`mpsensor.sweep.worst_case_search` (one
optimiser seed, in this process) on game ``INDEX`` of the sweep spec ``SPEC``; CPU
seconds (``time.process_time``) per game and per unit of the search's estimate (games x
the game's own estimate, :func:`mpsensor.budget.check_search`).

Run with ``MPSENSOR_WORK_BUDGET=100`` so that nothing is refused, e.g.::

    MPSENSOR_WORK_BUDGET=100 python benchmarks/work_budget.py crowd -,30,0,5,5 -,30,0,5,20
    python benchmarks/work_budget.py de problems/scenario2.toml,-,10 problems/large.toml,-,2

Each line is JSON; ``--out`` appends them to a JSON Lines file.
"""

from __future__ import annotations

import json
import math
import os
import resource
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))

from fuzz_grammar import dumps  # noqa: E402

from mpsensor import budget  # noqa: E402

TMP = Path(os.environ.get("WORK_BUDGET_TMP", "/tmp/mpsensor_work_budget"))


def crowd(spec: str) -> dict:
    """One crowd game (module docstring)."""
    n_text, m_text, mobile, seed, t_max = spec.split(",")
    doc = tomllib.loads((ROOT / "problems" / "scenario2.toml").read_text(encoding="utf-8"))
    doc["workspace"]["obstacles"] = []
    rng, side = np.random.default_rng(int(seed)), 10.0
    if n_text != "-":
        xy = rng.uniform(0.05 * side, 0.95 * side, (int(n_text), 2)).round(6)
        extra = {"v_max": 1.0, "omega_max": 2.0} if mobile == "1" else {}
        doc["sensors"] = [{"position": p.tolist(), "radius": 0.5, **extra} for p in xy]
        doc["k"] = 3
        doc.pop("k_partial", None)
    if m_text != "-":
        y = rng.uniform(0.05 * side, 0.95 * side, int(m_text)).round(6).tolist()
        doc["targets"] = [{"entry_point": [0.0, v], "heading": 0.0, "speed": 0.4} for v in y]
    name = spec.replace(",", "_")
    TMP.mkdir(parents=True, exist_ok=True)
    path = TMP / f"{name}.toml"
    path.write_text(dumps(doc), encoding="utf-8")
    argv = [sys.executable, "-m", "mpsensor", "run", str(path), "--no-figures", "--quiet"]
    argv += ["--out", str(TMP / name), "--t-max", t_max]
    t0, ru0 = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.run(argv, capture_output=True, text=True, check=False)
    wall, ru1 = time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)
    n, m = len(doc["sensors"]), len(doc["targets"])
    steps = math.ceil(float(t_max) / 0.05)
    radii = [s["radius"] for s in doc["sensors"]]
    events = budget.disk_crossings([t["speed"] for t in doc["targets"]], radii, float(t_max), side)
    units = steps * budget.step_work(n, m) + budget.DISK_CROSSING_WORK * events
    return {
        "kind": "crowd", "spec": spec, "n": n, "m": m, "t_max": float(t_max), "steps": steps,
        "rc": proc.returncode, "wall_s": round(wall, 2), "cpu_s": round(cpu, 2),
        "load": round(os.getloadavg()[0], 2), "units": units, "stderr": proc.stderr[-200:],
    }  # fmt: skip


def de(spec: str) -> dict:
    """One differential evolution (module docstring)."""
    from mpsensor.io import load_scenario
    from mpsensor.placement import PlacementProblem, solve_placement

    path, n_text, gens, *step = spec.split(",")
    sc = load_scenario(path)
    p = PlacementProblem.from_scenario(sc, k=sc.k_partial)
    n = p.n_sensors if n_text == "-" else int(n_text)
    radii = tuple(p.radii[i % len(p.radii)] for i in range(n))
    h = float(step[0]) if step else p.boundary_step
    p = PlacementProblem(p.workspace, radii, p.k, h, p.model, p.geometry, p.min_separation)
    intercepts = round(4 * p.side / p.boundary_step)
    t0 = time.perf_counter()
    res = solve_placement(
        p, method="differential_evolution", rng=0, options={"maxiter": int(gens), "tol": 0}
    )
    wall = time.perf_counter() - t0
    evals = (int(gens) + 1) * 15 * 2 * n
    units = budget.de_work(n, intercepts, int(gens), 15 * 2 * n)
    return {
        "kind": "de", "spec": spec, "n": n, "intercepts": intercepts, "generations": int(gens),
        "nit": res.stats.iterations, "wall_s": round(wall, 3),
        "us_per_eval": round(wall / evals * 1e6, 1), "us_per_unit": round(wall / units * 1e6, 3),
        "load": round(os.getloadavg()[0], 2),
    }  # fmt: skip


def search(spec: str) -> dict:
    """One worst-case search (module docstring)."""
    from mpsensor.sweep import load_sweep_spec, worst_case_search
    from mpsensor.sweep.worst import _game_work

    path, index, gens, popsize = spec.split(",")
    params = load_sweep_spec(path).games()[int(index)]
    work = _game_work(params)
    t0, c0 = time.perf_counter(), time.process_time()
    res = worst_case_search(params, maxiter=int(gens), popsize=int(popsize), seeds=(0,))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    games = res.evaluations + 1
    return {
        "kind": "search", "spec": spec, "n": params.n_sensors, "m": params.n_targets,
        "motion": params.target_motion, "games": games, "game_units": work,
        "units": games * work, "wall_s": round(wall, 2), "cpu_s": round(cpu, 2),
        "us_per_unit": round(cpu / (games * work) * 1e6, 4),
        "load": round(os.getloadavg()[0], 2),
    }  # fmt: skip


KINDS = {"crowd": crowd, "de": de, "search": search}


def main() -> None:
    args = sys.argv[1:]
    out = None
    if "--out" in args:
        i = args.index("--out")
        out, args = Path(args[i + 1]), args[:i] + args[i + 2 :]
    kind, specs = args[0], args[1:]
    for spec in specs:
        row = KINDS[kind](spec)
        line = json.dumps(row)
        print(line, flush=True)
        if out is not None:
            with out.open("a", encoding="utf-8") as f:
                f.write(line + "\n")


if __name__ == "__main__":
    main()
