"""Benchmark suite of :mod:`mpsensor.placement` (eq. 3.2): every method on every problem.

Nine problems (``PROBLEMS``): Scenario 2 with the box only and with
disjoint disks; a 15 m obstacle field with 12 sensors, without and with a
separation; heterogeneous radii with k = 3, obstacles and a separation; a
sparse L = 100 m, N = 16 field; N = 50 with 2L/r not an integer; the
paper's N = 50, r = 5, L = 100 case from random starts only; and an
isotropic-model, chord-geometry field.  For each problem and seed (default
5) every method of ``solve_placement`` is run and scored with the exact
:math:`P_S^k` (``PlacementResult.objective``), its wall time recorded.

Best known values come from ``benchmarks/results/placement_best_known.json``,
written by ``--best-known`` (a long differential evolution polished with
``refine_exact``, plus a long multistart; the budget is stated in the file);
a run of this script that finds a better placement uses it as the reference
(and says so in its JSON) but does not write the file.

Targets (medians over the seeds, measured side by side in one run):

* default ``solve_placement(problem)`` >= 99.5 % of the best known value,
  and >= every constructive baseline (lloyd, boundary, lattice, greedy);
* its median wall time <= 2 s for N <= 20 and <= 10 s for N = 50 (on the
  built NLP; the first call, with the CasADi JIT build, is reported too);
* >= 10x faster than differential evolution to reach the same value
  (DE's best-so-far after each generation; when DE never gets there within
  its budget the ratio is a lower bound);
* N = 50, r = 5, L = 100, k = 2 from random starts only: P_S^2 >= 0.995;
* the ipopt placement (median seed) is a local maximum of the exact
  objective: no feasible move of one sensor in 8 directions by 1e-3 L to
  1e-1 L raises it by more than 1e-4.

Run from the repository root::

    python benchmarks/placement.py                 # full run (~1 h)
    python benchmarks/placement.py --quick         # smoke run (~5 min)
    nice -n 10 python benchmarks/placement.py --best-known   # the references (~2 h)
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from _bench import finish, provenance

from mpsensor.io import load_scenario, write_json
from mpsensor.placement import (
    NLPSettings,
    PlacementProblem,
    feasibility,
    refine_exact,
    solve_placement,
)
from mpsensor.scenario import Obstacle, Workspace

ROOT = Path(__file__).resolve().parent.parent
RESULTS = Path("benchmarks") / "results"
DEFAULT_OUT = RESULTS / "placement.json"
QUICK_OUT = RESULTS / "placement_quick.json"
BEST_KNOWN = RESULTS / "placement_best_known.json"

#: Methods run on every problem (ipopt is the default solve_placement).
METHODS = ("ipopt", "sqp", "lloyd", "boundary", "lattice", "greedy", "differential_evolution")
CONSTRUCTIVE = ("lloyd", "boundary", "lattice", "greedy")
RATIO = 0.995  # of the best known
RANDOM_ONLY_TARGET = 0.995
#: The local-maximum property of issue 11: moves of one sensor in 8 directions by
#: steps from 1e-3 L to 1e-1 L (not only the refinement's own steps).
MOVE_DIRECTIONS = np.array([(math.cos(a), math.sin(a)) for a in np.arange(8) * math.pi / 4])
MOVE_STEPS = (1e-3, 1.7e-3, 4.3e-3, 8.9e-3, 0.0155, 0.0377, 0.0611, 0.1)
MOVE_GAIN_TARGET = 1e-4


# --------------------------------------------------------------------------
# The problems


def _field_obstacles() -> list[Obstacle]:
    return [
        Obstacle([[3.0, 3.0], [6.0, 3.0], [6.0, 5.0], [3.0, 5.0]]),
        Obstacle([[9.0, 8.0], [12.0, 8.0], [12.0, 11.0], [9.0, 11.0]]),
        Obstacle([[4.0, 10.0], [7.0, 10.0], [5.5, 12.5]]),
    ]


def _problems() -> dict[str, tuple[str, Callable[[], PlacementProblem], dict[str, Any]]]:
    s2 = ROOT / "problems" / "scenario2.toml"
    hetero = [
        Obstacle([[5.0, 5.0], [9.0, 5.0], [9.0, 8.0], [5.0, 8.0]]),
        Obstacle([[12.0, 12.0], [16.0, 13.0], [13.0, 16.0]]),
    ]
    return {
        "s2_box": (
            "problems/scenario2.toml, k = 2, box only: N = 5 (radii 1.5, 1.25, 1, 1, 1 m), "
            "L = 10 m, step 0.05 m, 2 obstacles, 0.25 m platforms",
            lambda: PlacementProblem.from_scenario(load_scenario(s2), k=2),
            {},
        ),
        "s2_disjoint": (
            "the same with min_separation = 'disjoint'",
            lambda: PlacementProblem.from_scenario(
                load_scenario(s2), k=2, min_separation="disjoint"
            ),
            {},
        ),
        "field12": (
            "L = 15 m, step 0.15 m, 3 obstacles, 12 sensors r = 1.5 m, k = 2, no separation",
            lambda: PlacementProblem(
                Workspace(15.0, _field_obstacles()), (1.5,) * 12, 2, boundary_step=0.15
            ),
            {},
        ),
        "field12_sep": (
            "the same with min_separation = 2 m",
            lambda: PlacementProblem(
                Workspace(15.0, _field_obstacles()),
                (1.5,) * 12,
                2,
                boundary_step=0.15,
                min_separation=2.0,
            ),
            {},
        ),
        "hetero_k3": (
            "L = 20 m, step 0.2 m, 2 obstacles, 10 sensors r = 3, 2.5, 2.5, 2, 2, 2, 1.5, 1.5, "
            "1.5, 1 m, k = 3, min_separation = 1 m",
            lambda: PlacementProblem(
                Workspace(20.0, hetero),
                (3.0, 2.5, 2.5, 2.0, 2.0, 2.0, 1.5, 1.5, 1.5, 1.0),
                3,
                boundary_step=0.2,
                min_separation=1.0,
            ),
            {},
        ),
        "iso_chord": (
            "L = 12 m, step 0.1 m, 1 obstacle, 8 sensors r = 1.8 m, k = 2, model 'isotropic', "
            "geometry 'chord'",
            lambda: PlacementProblem(
                Workspace(12.0, [Obstacle([[4.0, 4.0], [8.0, 4.0], [6.0, 7.0]])]),
                (1.8,) * 8,
                2,
                boundary_step=0.1,
                model="isotropic",
                geometry="chord",
            ),
            {},
        ),
        "sparse16": (
            "L = 100 m, step 1 m, 16 sensors r = 5 m, k = 2 (sparse)",
            lambda: PlacementProblem(Workspace(100.0), (5.0,) * 16, 2, boundary_step=1.0),
            {},
        ),
        "n50_r4.1": (
            "L = 100 m, step 1 m, 50 sensors r = 4.1 m (2L/r = 48.8, not an integer: the "
            "App. B/C boundary layout gives 0.9906, erratum B2), k = 2",
            lambda: PlacementProblem(Workspace(100.0), (4.1,) * 50, 2, boundary_step=1.0),
            {},
        ),
        "paper50_random": (
            "the paper's N = 50, r = 5 m, L = 100 m, step 1 m, k = 2, from random starts only "
            "(constructive=False)",
            lambda: PlacementProblem(Workspace(100.0), (5.0,) * 50, 2, boundary_step=1.0),
            {"constructive": False},
        ),
    }


PROBLEMS = _problems()


# --------------------------------------------------------------------------
# Formatting


def fmt_time(seconds: float | None) -> str:
    if seconds is None or not math.isfinite(seconds):
        return "-"
    return f"{seconds:.3g} s" if seconds >= 1.0 else f"{seconds * 1e3:.3g} ms"


def render_table(header: tuple[str, ...], rows: list[tuple[Any, ...]]) -> list[str]:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    return [
        fmt.format(*header).rstrip(),
        "  ".join("-" * w for w in widths),
        *(fmt.format(*map(str, r)).rstrip() for r in rows),
    ]


# --------------------------------------------------------------------------
# Runs


#: DE runs here are stopped by :class:`DETracker`'s time budget, with ``maxiter``
#: far above mpsensor's work budget (``mpsensor.budget``), which this benchmark
#: raises for them (``MPSENSOR_WORK_BUDGET``; a user who means it does the same).
DE_WORK_BUDGET = "1e9"


class DETracker:
    """DE callback: best exact objective after each generation; stops at ``budget_s``."""

    def __init__(self, budget_s: float):
        self.budget_s = budget_s
        self.t0 = time.perf_counter()
        self.history: list[tuple[float, float]] = []
        self.stopped_by_budget = False

    def __call__(self, intermediate_result) -> bool:
        t = time.perf_counter() - self.t0
        self.history.append((t, -float(intermediate_result.fun)))
        if t >= self.budget_s:
            self.stopped_by_budget = True
            return True
        return False

    def time_to(self, value: float) -> float | None:
        for t, v in self.history:
            if v >= value:
                return t
        return None


def record(res, seed: int, **extra: Any) -> dict[str, Any]:
    st = res.stats
    return {
        "seed": seed,
        "objective": float(res.objective),
        "status": str(res.status),
        "message": res.message,
        "wall_time_s": float(st.wall_time),
        "iterations": int(st.iterations),
        "stacked_pairs": len(res.stacked),
        "max_violation_m": float(res.max_violation),
        "certified": st.extra.get("certified"),
        "best_start": st.extra.get("best_start"),
        "time_parts_s": {
            part: st.extra.get(f"time_{part}_s") for part in ("starts", "nlp", "refine")
        },
        "positions_m": np.asarray(res.positions).tolist(),
        **extra,
    }


def run_method(problem, method: str, seeds: list[int], kw: dict[str, Any], de_s: float) -> dict:
    """Every seed of one method; NLP methods get an untimed-in-the-median first call
    (it builds and JIT-compiles the NLP)."""
    out: dict[str, Any] = {"runs": []}
    if method in ("ipopt", "sqp"):
        first = solve_placement(problem, method=method, rng=10_000, **kw)
        out["first_call_s"] = first.stats.wall_time
    for seed in seeds:
        if method == "differential_evolution":
            tracker = DETracker(de_s)
            opts = {"maxiter": 100_000, "popsize": 15, "callback": tracker}
            os.environ["MPSENSOR_WORK_BUDGET"] = DE_WORK_BUDGET
            tracker.t0 = time.perf_counter()
            res = solve_placement(problem, method=method, rng=seed, options=opts)
            out["runs"].append(
                record(
                    res,
                    seed,
                    history=tracker.history,
                    generations=len(tracker.history),
                    stopped_by_budget=tracker.stopped_by_budget,
                )
            )
        else:
            res = solve_placement(problem, method=method, rng=seed, **kw)
            out["runs"].append(record(res, seed))
    obj = np.array([r["objective"] for r in out["runs"]])
    times = np.array([r["wall_time_s"] for r in out["runs"]])
    out["summary"] = {
        "median_objective": float(np.median(obj)),
        "best_objective": float(obj.max()),
        "worst_objective": float(obj.min()),
        "median_time_s": float(np.median(times)),
        "status_counts": dict(Counter(r["status"] for r in out["runs"])),
    }
    return out


def best_move_gain(problem: PlacementProblem, positions: np.ndarray) -> float:
    """Largest exact gain of one feasible move of one sensor (MOVE_DIRECTIONS x
    MOVE_STEPS x L), each scored from scratch with ``problem.objective``."""
    base = problem.objective(positions)
    best = -math.inf
    for i in range(problem.n_sensors):
        for d in MOVE_DIRECTIONS:
            for s in MOVE_STEPS:
                moved = positions.copy()
                moved[i] += s * problem.side * d
                if feasibility(problem, moved) <= 0:
                    best = max(best, problem.objective(moved) - base)
    return best


def de_time_to(runs: list[dict[str, Any]], values: list[float]) -> tuple[float, bool]:
    """Median over seeds of DE's time to reach the seed's value; (median, lower bound?)."""
    times, bounds = [], []
    for r, v in zip(runs, values, strict=True):
        t = next((tt for tt, vv in r["history"] if vv >= v), None)
        times.append(r["wall_time_s"] if t is None else t)
        bounds.append(t is None)
    order = np.argsort(times)
    mid = order[(len(order) - 1) // 2 : len(order) // 2 + 1]
    return float(np.mean(np.array(times)[mid])), bool(any(np.array(bounds)[mid]))


# --------------------------------------------------------------------------
# Best known values


def load_best_known(path: Path) -> dict[str, Any]:
    if not path.exists():
        return {"problems": {}}
    import json

    return json.loads(path.read_text())


def best_known_search(args: argparse.Namespace, names: list[str]) -> int:
    """Long DE (polished with refine_exact) plus a long multistart per problem."""
    prov = provenance()
    path = Path(args.best_known_out)
    data = load_best_known(path)
    data.setdefault("problems", {})
    data["budget"] = {
        "differential_evolution": f"popsize 15, stopped after {args.de_long_s:g} s, best member "
        "polished with refine_exact",
        "multistart": f"{args.restarts} calls of solve_placement(n_starts={args.restart_starts}, "
        "rng=20000+i) (the first with the constructive starts)",
    }
    for name in names:
        _, build, kw = PROBLEMS[name]
        problem = build()
        entry = data["problems"].get(name, {"objective": -1.0})
        found: list[tuple[float, np.ndarray, str]] = []
        t0 = time.perf_counter()
        tracker = DETracker(args.de_long_s)
        opts = {"maxiter": 10**7, "popsize": 15, "callback": tracker}
        os.environ["MPSENSOR_WORK_BUDGET"] = DE_WORK_BUDGET
        de = solve_placement(problem, method="differential_evolution", rng=1, options=opts)
        if de.feasible:
            pol = refine_exact(problem, de.positions)
            found.append((pol.objective, pol.positions, f"DE {de.objective:.6f} + refine_exact"))
        t_de = time.perf_counter() - t0
        t1 = time.perf_counter()
        for i in range(args.restarts):
            res = solve_placement(
                problem,
                rng=20_000 + i,
                n_starts=args.restart_starts,
                nlp=NLPSettings(constructive=(i == 0) and kw.get("constructive", True)),
            )
            if res.feasible:
                found.append((res.objective, res.positions, f"multistart rng={20_000 + i}"))
        t_ms = time.perf_counter() - t1
        value, pos, source = max(found, key=lambda f: f[0])
        print(
            f"{name}: DE {de.objective:.6f} ({t_de:.0f} s), best of all {value:.6f} ({source}); "
            f"multistart {t_ms:.0f} s",
            flush=True,
        )
        if value > entry.get("objective", -1.0):
            entry = {"objective": value, "positions_m": np.asarray(pos).tolist(), "source": source}
        entry["search_wall_time_s"] = t_de + t_ms
        data["problems"][name] = entry
        data["provenance"] = finish(prov)
        write_json(path, data)
    return 0


# --------------------------------------------------------------------------
# Figures


def write_figures(results_path: Path, fig_dir: Path) -> list[Path]:
    """Per problem: the best seed of ipopt, greedy and DE, and the best known."""
    import json

    from mpsensor.plotting import placement_figure

    data = json.loads(Path(results_path).read_text())
    best = load_best_known(ROOT / BEST_KNOWN)["problems"]
    fig_dir.mkdir(parents=True, exist_ok=True)
    out = []
    for name, res in data["results"].items():
        problem = PROBLEMS[name][1]()
        panels = {}
        for m in ("ipopt", "greedy", "differential_evolution"):
            if m in res["methods"]:
                r = max(res["methods"][m]["runs"], key=lambda r: r["objective"])
                panels[f"{m} (seed {r['seed']}): {r['objective']:.4f}"] = np.array(r["positions_m"])
        if name in best:
            panels[f"best known: {best[name]['objective']:.4f}"] = np.array(
                best[name]["positions_m"]
            )
        path = fig_dir / f"placement_{name}.png"
        fig = placement_figure(
            problem.workspace, panels, problem.radii, platforms=problem.platforms, path=None
        )
        fig.suptitle(f"{name}: {res['description']}", fontsize=8)
        fig.savefig(path, dpi=100)
        out.append(path)
    return out


# --------------------------------------------------------------------------
# Main


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description="Placement benchmark suite (benchmarks/README.md).")
    p.add_argument("--quick", action="store_true", help="smoke run: 2 seeds, short DE, 5 problems")
    p.add_argument("--seeds", type=int, default=None, help="seeds 0..n-1 (default 5, quick 2)")
    p.add_argument("--problems", default=None, help="comma-separated problem names (default all)")
    p.add_argument("--de-seconds", type=float, default=None, help="DE budget per seed (60; 5)")
    p.add_argument("--out", type=Path, default=None, help=f"JSON output (default {DEFAULT_OUT})")
    p.add_argument("--best-known", action="store_true", help="run the long reference search")
    p.add_argument(
        "--figures-from",
        type=Path,
        default=None,
        help="only draw benchmarks/figures/placement_<problem>.png from a results JSON",
    )
    p.add_argument("--best-known-out", default=str(BEST_KNOWN), help="best-known JSON file")
    p.add_argument("--de-long-s", type=float, default=600.0, help="best-known DE budget (s)")
    p.add_argument("--restarts", type=int, default=12, help="best-known multistart calls")
    p.add_argument("--restart-starts", type=int, default=16, help="random starts per call")
    args = p.parse_args(argv)
    args.seeds = args.seeds or (2 if args.quick else 5)
    args.de_seconds = args.de_seconds or (5.0 if args.quick else 60.0)
    args.out = args.out or (QUICK_OUT if args.quick else DEFAULT_OUT)
    if args.problems:
        args.names = args.problems.split(",")
        bad = [n for n in args.names if n not in PROBLEMS]
        if bad:
            p.error(f"unknown problems {bad}; known: {', '.join(PROBLEMS)}")
    elif args.quick:
        args.names = ["s2_box", "field12", "hetero_k3", "sparse16", "paper50_random"]
    else:
        args.names = list(PROBLEMS)
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.best_known:
        return best_known_search(args, args.names)
    if args.figures_from is not None:
        for path in write_figures(args.figures_from, ROOT / "benchmarks" / "figures"):
            print(f"figure written to {path}")
        return 0
    prov = provenance(None if argv is None else [sys.argv[0], *argv])
    t_start = time.perf_counter()
    seeds = list(range(args.seeds))
    best = load_best_known(ROOT / BEST_KNOWN)
    results: dict[str, Any] = {}
    rows, target_rows, verdicts = [], [], []
    for name in args.names:
        desc, build, kw = PROBLEMS[name]
        problem = build()
        print(f"[{name}] {desc}", flush=True)
        ms: dict[str, Any] = {}
        methods = ("ipopt", "sqp", "differential_evolution") if kw else METHODS
        for m in methods:
            t0 = time.perf_counter()
            m_kw = kw if m in ("ipopt", "sqp") else {}
            ms[m] = run_method(problem, m, seeds, m_kw, args.de_seconds)
            s = ms[m]["summary"]
            print(
                f"  {m:<24} median {s['median_objective']:.6f}  best {s['best_objective']:.6f}  "
                f"median {fmt_time(s['median_time_s'])}  ({time.perf_counter() - t0:.0f} s)",
                flush=True,
            )
        best = load_best_known(ROOT / BEST_KNOWN)  # re-read: a --best-known run may add to it
        entry = best["problems"].get(name, {})
        stored = entry.get("objective", -1.0)
        run_best = max(r["objective"] for e in ms.values() for r in e["runs"])
        ref = max(stored, run_best)  # a better placement of this run raises the reference
        ip = ms["ipopt"]["summary"]
        ratio = ip["median_objective"] / ref
        de_t, de_lb = de_time_to(
            ms["differential_evolution"]["runs"], [r["objective"] for r in ms["ipopt"]["runs"]]
        )
        speedup = de_t / ip["median_time_s"]
        n = problem.n_sensors
        t_lim = 2.0 if n <= 20 else 10.0
        checks = [
            (f"ipopt / best known >= {RATIO}", ratio >= RATIO, f"{ratio:.4f}"),
            (
                f"ipopt median time <= {t_lim:g} s",
                ip["median_time_s"] <= t_lim,
                fmt_time(ip["median_time_s"]),
            ),
            (
                "speed-up over DE to ipopt's value >= 10x",
                speedup >= 10.0,
                f"{'> ' if de_lb else ''}{speedup:.3g}x",
            ),
        ]
        for b in CONSTRUCTIVE:
            if b in ms:
                ok = all(
                    ri["objective"] >= rb["objective"] - 1e-12
                    for ri, rb in zip(ms["ipopt"]["runs"], ms[b]["runs"], strict=True)
                )
                checks.append((f"ipopt >= {b} on every seed", ok, "yes" if ok else "NO"))
        # the local-maximum property, on the ipopt placement of the median seed
        med = sorted(ms["ipopt"]["runs"], key=lambda r: r["objective"])[(len(seeds) - 1) // 2]
        gain = best_move_gain(problem, np.asarray(med["positions_m"]))
        checks.append(
            (
                f"no one-sensor move gains > {MOVE_GAIN_TARGET:g} (median seed)",
                gain <= MOVE_GAIN_TARGET,
                f"{gain:.2e}",
            )
        )
        if name == "paper50_random":
            v = ip["median_objective"]
            label = f"P_S^2 >= {RANDOM_ONLY_TARGET} (random starts)"
            checks.append((label, v >= RANDOM_ONLY_TARGET, f"{v:.6f}"))
        for label, ok, meas in checks:
            passed = ok or (label.startswith("speed-up") and de_lb and speedup >= 10.0)
            target_rows.append((name, label, meas, "PASS" if passed else "MISS"))
            verdicts.append({"problem": name, "target": label, "measured": meas, "pass": passed})
        for m, e in ms.items():
            s = e["summary"]
            rows.append(
                (
                    name,
                    m,
                    f"{s['median_objective']:.6f}",
                    f"{s['median_objective'] / ref:.4f}",
                    fmt_time(s["median_time_s"]),
                    fmt_time(e.get("first_call_s")),
                )
            )
        results[name] = {
            "description": desc,
            "n_sensors": n,
            "best_known": ref,
            "best_known_stored": stored,
            "best_known_source": entry.get("source") if stored >= run_best else "this run",
            "methods": ms,
            "ipopt_ratio": ratio,
            "de_time_to_ipopt_s": de_t,
            "de_time_is_lower_bound": de_lb,
            "speedup_over_de": speedup,
        }
    table = render_table(
        ("problem", "method", "median P_S^k", "/ best known", "median time", "first call"), rows
    )
    targets = render_table(("problem", "target", "measured", "result"), target_rows)
    print()
    print("\n".join(table))
    print()
    print("\n".join(targets))
    n_pass = sum(v["pass"] for v in verdicts)
    print(f"\n{n_pass} of {len(verdicts)} targets met ({time.perf_counter() - t_start:.0f} s)")
    out = args.out if args.out.is_absolute() else Path.cwd() / args.out
    write_json(
        out,
        {
            "benchmark": "mpsensor.placement suite",
            "provenance": finish(prov),
            "quick": args.quick,
            "seeds": seeds,
            "de_budget_s": args.de_seconds,
            "best_known_file": str(BEST_KNOWN),
            "best_known_budget": best.get("budget"),
            "results": results,
            "table": table,
            "targets_table": targets,
            "verdicts": verdicts,
            "n_targets": len(verdicts),
            "n_met": n_pass,
            "wall_time_s": time.perf_counter() - t_start,
        },
    )
    print(f"JSON written to {out}")
    if not args.quick:
        for path in write_figures(out, ROOT / "benchmarks" / "figures"):
            print(f"figure written to {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
