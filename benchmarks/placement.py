"""Benchmark of :mod:`mpsensor.placement` (eq. 3.2): the NLP against baselines.

Measures, in one run and on one machine, every placement method on every
problem for several seeds (default 0..4), all scored with the exact
objective :math:`P_S^2` (``PlacementResult.objective``):

* Problem A: ``problems/scenario2.toml`` (N = 5, radii 1.5, 1.25, 1, 1, 1 m,
  L = 10 m, step 0.05 m, two obstacles, 0.25 m square platforms), k = 2,
  once with the box only and once with ``min_separation="disjoint"``.
  Methods: ipopt, sqp, boundary, lattice, lloyd, greedy,
  differential_evolution (DE, ``maxiter=150, popsize=15``).
  Target: ipopt within 1 % (relative) of the best objective any method finds
  over all seeds, in <= 1 s median wall time per solve.
* Problem B: ``problems/large.toml``-sized, N = 50, r = 5 m, L = 100 m,
  step 1 m, k = 2, no obstacles.  ipopt with its default multistart (which
  includes the App. B/C boundary layout as one start) and ipopt from one
  seeded uniform random start only; DE with a wall-clock budget; lattice,
  lloyd, greedy and boundary.  Targets: P_S^2 >= 0.99 in <= 3 s median, and
  >= 20x faster than DE to P_S^2 >= 0.99.

``solve_placement`` caches the CasADi NLP per problem (build once, solve
many).  The first call of each NLP method on each problem therefore includes
the build (and JIT compile); it is made with seed 0 and timed separately
("first call").  Then every seed, seed 0 included, is solved again on the
built NLP; the median of those calls is the figure compared with the target.
Times are ``PlacementResult.stats.wall_time``.  See ``benchmarks/README.md``.

Run from the repository root::

    /work/venv/bin/python benchmarks/placement.py            # full run, ~20 min
    /work/venv/bin/python benchmarks/placement.py --quick    # smoke run, ~2 min
"""

from __future__ import annotations

import argparse
import datetime as _dt
import math
import os
import platform
import shlex
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import scipy
from _bench import fmt_factor  # noqa: E402
from matplotlib.figure import Figure

import mpsensor
from mpsensor.io import load_scenario, write_json
from mpsensor.placement import PlacementProblem, solve_placement
from mpsensor.plotting import placement_figure
from mpsensor.scenario import Workspace

ROOT = Path(__file__).resolve().parent.parent
SCENARIO_A = ROOT / "problems" / "scenario2.toml"
DEFAULT_OUT = Path("benchmarks") / "results" / "placement.json"
QUICK_OUT = Path("benchmarks") / "results" / "placement_quick.json"
FIG_DIR = Path("benchmarks") / "figures"

K = 2
THRESHOLD_B = 0.99  # P_S^2 to reach on problem B

#: Targets: "max" = the measured figure must be at most this; "min" = at least.
TARGETS: dict[str, dict[str, Any]] = {
    "A_box_gap": {"kind": "max", "value": 0.01, "unit": "rel"},
    "A_box_time": {"kind": "max", "value": 1.0, "unit": "s"},
    "A_disjoint_gap": {"kind": "max", "value": 0.01, "unit": "rel"},
    "A_disjoint_time": {"kind": "max", "value": 1.0, "unit": "s"},
    "B_objective": {"kind": "min", "value": THRESHOLD_B, "unit": "P"},
    "B_time": {"kind": "max", "value": 3.0, "unit": "s"},
    "B_speedup": {"kind": "min", "value": 20.0, "unit": "x"},
}

NLP_METHODS = ("ipopt", "sqp")
LABELS = {
    "ipopt": "ipopt",
    "ipopt_random": "ipopt (random start)",
    "sqp": "sqp",
    "lloyd": "lloyd",
    "lattice": "lattice",
    "boundary": "boundary",
    "greedy": "greedy",
    "differential_evolution": "DE",
}


# --------------------------------------------------------------------------
# Formatting helpers (as in benchmarks/coverage.py)
# --------------------------------------------------------------------------


def fmt_time(seconds: float | None) -> str:
    if seconds is None or not math.isfinite(seconds):
        return "-"
    if seconds >= 1.0:
        return f"{seconds:.4g} s"
    return f"{seconds * 1e3:.4g} ms"


def fmt_measured(key: str, value: float) -> str:
    unit = TARGETS[key]["unit"]
    if unit == "s":
        return fmt_time(value)
    if unit == "rel":
        return f"{100 * value:.3g} %"
    if unit == "x":
        return f"{value:.4g}x"
    return f"{value:.6f}"


def fmt_target(key: str) -> str:
    t = TARGETS[key]
    op = "<=" if t["kind"] == "max" else ">="
    if t["unit"] == "s":
        return f"{op} {fmt_time(t['value'])}"
    if t["unit"] == "rel":
        return f"{op} {100 * t['value']:g} %"
    if t["unit"] == "x":
        return f"{op} {t['value']:g}x"
    return f"{op} {t['value']:g}"


def verdict(
    key: str,
    measured: float | None,
    *,
    lower_bound: bool = False,
    precondition: str | None = None,
    note: str = "",
) -> dict[str, Any]:
    """Compare a measured figure with its target; never rounds a miss into a pass.

    ``lower_bound``: ``measured`` is only a lower bound (for "min" targets a
    bound at or above the target still passes, one below it is undetermined).
    ``precondition``: if given, the target is missed for that reason.
    """
    t = TARGETS[key]
    out: dict[str, Any] = {
        "target": t,
        "measured": measured,
        "lower_bound": lower_bound,
        "note": note,
    }
    if precondition is not None:
        out.update(pass_=False, outcome="MISS", miss_factor=None, text=f"MISS: {precondition}")
    elif t["kind"] == "max":
        factor = measured / t["value"]
        ok = measured <= t["value"]
        text = (
            f"PASS ({fmt_factor(factor, over=False)}x of target)"
            if ok
            else f"MISS: {fmt_factor(factor, over=True)}x over target"
        )
        out.update(pass_=ok, outcome="PASS" if ok else "MISS", miss_factor=factor, text=text)
    else:
        factor = t["value"] / measured if measured > 0 else math.inf
        ok = measured >= t["value"]
        if ok:
            text = f"PASS ({fmt_factor(measured / t['value'], over=False)}x the target)"
            if lower_bound:
                text = f"PASS (lower bound > {fmt_measured(key, measured)})"
            out.update(pass_=True, outcome="PASS", miss_factor=factor, text=text)
        elif lower_bound:
            text = (
                f"UNDETERMINED: only > {fmt_measured(key, measured)} shown "
                f"(a lower bound {fmt_factor(factor, over=True)}x short of target)"
            )
            out.update(pass_=False, outcome="UNDETERMINED", miss_factor=None, text=text)
        else:
            text = f"MISS: {fmt_factor(factor, over=True)}x short of target"
            out.update(pass_=False, outcome="MISS", miss_factor=factor, text=text)
    out["pass"] = out.pop("pass_")
    if note:
        out["text"] += f"; {note}"
    return out


def render_table(header: tuple[str, ...], rows: list[tuple[str, ...]]) -> list[str]:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    line = "  ".join("-" * w for w in widths)
    return [
        "  ".join(str(c).ljust(w) for c, w in zip(header, widths, strict=True)).rstrip(),
        line,
        *(
            "  ".join(str(c).ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()
            for r in rows
        ),
    ]


def machine_info() -> dict[str, Any]:
    import casadi
    import matplotlib

    try:
        affinity = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        affinity = None
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor(),
        "python": sys.version,
        "python_implementation": platform.python_implementation(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "casadi": casadi.__version__,
        "matplotlib": matplotlib.__version__,
        "mpsensor": getattr(mpsensor, "__version__", "unknown"),
        "cpu_count": os.cpu_count(),
        "cpus_available": affinity,
    }


# --------------------------------------------------------------------------
# Runs
# --------------------------------------------------------------------------


class DETracker:
    """DE callback: best exact objective over time; stops after ``budget_s``."""

    def __init__(self, budget_s: float | None = None):
        self.budget_s = budget_s
        self.t0 = time.perf_counter()
        self.history: list[tuple[float, float]] = []
        self.stopped_by_budget = False

    def start(self) -> None:
        self.t0 = time.perf_counter()
        self.history = []
        self.stopped_by_budget = False

    def callback(self):
        def cb(intermediate_result) -> bool:
            t = time.perf_counter() - self.t0
            self.history.append((t, -float(intermediate_result.fun)))
            if self.budget_s is not None and t >= self.budget_s:
                self.stopped_by_budget = True
                return True
            return False

        return cb

    def time_to(self, threshold: float) -> float | None:
        """Time (s, at the end of a generation) the best first reached ``threshold``."""
        for t, v in self.history:
            if v >= threshold:
                return t
        return None


def record(res, seed: int, outer_s: float, **extra) -> dict[str, Any]:
    st = res.stats
    return {
        "seed": seed,
        "objective": float(res.objective),
        "surrogate_objective": float(res.surrogate_objective),
        "status": str(res.status),
        "message": res.message,
        "wall_time_s": float(st.wall_time),
        "outer_time_s": outer_s,
        "iterations": int(st.iterations),
        "starts": st.extra.get("starts"),
        "start_objectives": st.extra.get("objectives"),
        "n_tracks": st.extra.get("n_tracks"),
        "max_violation_m": float(res.max_violation),
        "positions_m": np.asarray(res.positions).tolist(),
        **extra,
    }


def solve(problem, method, seed, **kw) -> tuple[Any, float]:
    t0 = time.perf_counter()
    res = solve_placement(problem, method=method, rng=seed, **kw)
    return res, time.perf_counter() - t0


def run_nlp(problem, method, seeds, *, random_start: bool = False, built: bool = False):
    """Cold first call (seed 0; includes the NLP build unless ``built``), then
    every seed on the built NLP."""

    def kwargs(seed):
        if not random_start:
            return {}
        init = np.random.default_rng(seed).uniform(0.0, problem.side, (problem.n_sensors, 2))
        return {"initial": init, "n_starts": 1}

    res0, t0 = solve(problem, method, seeds[0], **kwargs(seeds[0]))
    first = record(res0, seeds[0], t0, includes_build=not built)
    runs = []
    for seed in seeds:
        kw = kwargs(seed)
        res, t = solve(problem, method, seed, **kw)
        extra = {}
        if random_start:
            extra["initial_objective"] = float(problem.objective(kw["initial"]))
        runs.append(record(res, seed, t, **extra))
    first["same_objective_as_warm_call"] = bool(first["objective"] == runs[0]["objective"])
    return {"first_call": first, "runs": runs}


def run_baseline(problem, method, seeds):
    runs = []
    for seed in seeds:
        res, t = solve(problem, method, seed)
        runs.append(record(res, seed, t))
    return {"first_call": runs[0], "runs": runs}


def run_de(problem, seeds, options, budget_s=None):
    runs = []
    for seed in seeds:
        tracker = DETracker(budget_s)
        opts = dict(options, callback=tracker.callback())
        tracker.start()
        res, t = solve(problem, "differential_evolution", seed, options=opts)
        runs.append(
            record(
                res,
                seed,
                t,
                history=tracker.history,
                generations=len(tracker.history),
                stopped_by_budget=tracker.stopped_by_budget,
                time_to_threshold_s=tracker.time_to(THRESHOLD_B),
            )
        )
    return {
        "first_call": runs[0],
        "runs": runs,
        "options": {k: v for k, v in options.items()},
        "budget_s": budget_s,
    }


def summarize(entry: dict[str, Any]) -> dict[str, Any]:
    runs = entry["runs"]
    obj = np.array([r["objective"] for r in runs])
    times = np.array([r["wall_time_s"] for r in runs])
    best = int(np.argmax(obj))
    s = {
        "median_objective": float(np.median(obj)),
        "best_objective": float(obj.max()),
        "worst_objective": float(obj.min()),
        "best_seed": runs[best]["seed"],
        "median_time_s": float(np.median(times)),
        "min_time_s": float(times.min()),
        "max_time_s": float(times.max()),
        "first_call_s": entry["first_call"]["wall_time_s"],
        "first_call_includes_build": entry["first_call"].get("includes_build", False),
        "status_counts": dict(Counter(r["status"] for r in runs)),
    }
    entry["summary"] = s
    return s


def de_time_to(runs: list[dict[str, Any]], threshold: float) -> dict[str, Any]:
    """Median over seeds of DE's time to ``threshold``; a lower bound if the
    median run did not get there (its run time then bounds it)."""
    vals = []
    for r in runs:
        t = None
        for tt, v in r["history"]:
            if v >= threshold:
                t = tt
                break
        vals.append((math.inf if t is None else t, t is None, r["wall_time_s"]))
    per_seed = [None if v[1] else v[0] for v in vals]
    vals.sort(key=lambda v: v[0])
    n = len(vals)
    mid = [vals[(n - 1) // 2], vals[n // 2]]
    lower = any(v[1] for v in mid)
    value = float(np.mean([v[2] if v[1] else v[0] for v in mid]))
    return {
        "threshold": threshold,
        "median_s": value,
        "is_lower_bound": lower,
        "reached": sum(not v[1] for v in vals),
        "of": n,
        "per_seed_s": per_seed,
        "longest_run_s": max(r["wall_time_s"] for r in runs),
    }


# --------------------------------------------------------------------------
# Figures
# --------------------------------------------------------------------------


def coverage_bar_figure(results: dict[str, dict[str, Any]], path: Path) -> None:
    groups = [
        ("A_box", "A: scenario2, box"),
        ("A_disjoint", "A: scenario2, disjoint"),
        ("B", "B: N=50, r=5, L=100"),
    ]
    methods = [
        "ipopt",
        "ipopt_random",
        "sqp",
        "lloyd",
        "lattice",
        "boundary",
        "greedy",
        "differential_evolution",
    ]
    colors = dict(
        zip(
            methods,
            ["tab:blue", "tab:cyan", "tab:purple", "tab:green", "tab:olive", "tab:gray"]
            + ["tab:orange", "tab:red"],
            strict=True,
        )
    )
    fig = Figure(figsize=(11.0, 4.6), layout="constrained")
    ax = fig.subplots()
    width = 0.8 / len(methods)
    seen = set()
    for gi, (gkey, _) in enumerate(groups):
        for mi, m in enumerate(methods):
            entry = results[gkey]["methods"].get(m)
            if entry is None:
                continue
            obj = np.array([r["objective"] for r in entry["runs"]])
            med = float(np.median(obj))
            x = gi + (mi - (len(methods) - 1) / 2) * width
            ax.bar(
                x,
                med,
                width * 0.92,
                color=colors[m],
                label=None if m in seen else LABELS[m],
                yerr=[[med - obj.min()], [obj.max() - med]],
                capsize=2,
                error_kw={"lw": 0.8},
            )
            seen.add(m)
            ax.text(x, med + 0.01, f"{med:.3f}", ha="center", va="bottom", fontsize=6, rotation=90)
    ax.set_xticks(range(len(groups)), [g[1] for g in groups])
    ax.set_ylabel("exact $P_S^2$ (median over seeds; bars: min-max)")
    ax.set_ylim(0, 1.12)
    ax.axhline(THRESHOLD_B, color="k", lw=0.6, ls=":")
    ax.legend(fontsize=8, ncols=4, loc="upper left")
    ax.set_title("Placement (eq. 3.2): exact $P_S^2$ by method", fontsize=10)
    fig.savefig(path, dpi=120)


def layouts_figure(problem, panels: dict[str, np.ndarray], title: str, path: Path) -> None:
    fig = placement_figure(
        problem.workspace, panels, problem.radii, platforms=problem.platforms, path=None
    )
    fig.suptitle(title, fontsize=10)
    fig.savefig(path, dpi=120)


# --------------------------------------------------------------------------
# Main
# --------------------------------------------------------------------------


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        description="Benchmark mpsensor.placement against baselines (see benchmarks/README.md)."
    )
    p.add_argument(
        "--seeds", type=int, default=None, help="number of seeds 0..n-1; default 5 (2 with --quick)"
    )
    p.add_argument(
        "--de-maxiter",
        type=int,
        default=None,
        help="DE generations on problem A; default 150 (15 with --quick)",
    )
    p.add_argument(
        "--de-popsize",
        type=int,
        default=None,
        help="DE popsize (members per variable) on A and B; default 15 (10 with --quick)",
    )
    p.add_argument(
        "--de-seconds",
        type=float,
        default=None,
        help="DE wall-clock budget per seed on problem B; default 120 (20 with --quick)",
    )
    p.add_argument("--quick", action="store_true", help="fast smoke run: 2 seeds, small DE budget")
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help=f"JSON output; default {DEFAULT_OUT} ({QUICK_OUT} with --quick)",
    )
    p.add_argument(
        "--figures",
        type=Path,
        default=None,
        help=f"folder of the PNG figures; default {FIG_DIR} (not written with --quick "
        "unless given)",
    )
    args = p.parse_args(argv)
    if args.seeds is None:
        args.seeds = 2 if args.quick else 5
    if args.de_maxiter is None:
        args.de_maxiter = 15 if args.quick else 150
    if args.de_popsize is None:
        args.de_popsize = 10 if args.quick else 15
    if args.de_seconds is None:
        args.de_seconds = 20.0 if args.quick else 120.0
    if args.out is None:
        args.out = QUICK_OUT if args.quick else DEFAULT_OUT
    if args.figures is None and not args.quick:
        args.figures = FIG_DIR
    for name in ("seeds", "de_maxiter", "de_popsize"):
        if getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1")
    if args.de_seconds <= 0:
        p.error("--de-seconds must be > 0")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    script_argv = sys.argv if argv is None else ["benchmarks/placement.py", *argv]
    command = shlex.join([sys.executable, *script_argv])
    cwd = os.getcwd()
    started = _dt.datetime.now(_dt.UTC)
    t_start = time.perf_counter()
    seeds = list(range(args.seeds))

    sc = load_scenario(SCENARIO_A)
    problems = {
        "A_box": PlacementProblem.from_scenario(sc, k=K, min_separation=None),
        "A_disjoint": PlacementProblem.from_scenario(sc, k=K, min_separation="disjoint"),
        "B": PlacementProblem(Workspace(100.0), (5.0,) * 50, K, boundary_step=1.0),
    }
    descriptions = {
        "A_box": f"{SCENARIO_A.relative_to(ROOT)}, k=2, box only (min_separation=None)",
        "A_disjoint": f"{SCENARIO_A.relative_to(ROOT)}, k=2, min_separation='disjoint'",
        "B": "Workspace(100), N=50, r=5, k=2, boundary_step=1, no obstacles",
    }
    de_a = {"maxiter": args.de_maxiter, "popsize": args.de_popsize}
    de_b = {"maxiter": 10**6, "popsize": args.de_popsize}
    print(
        f"mpsensor.placement benchmark: seeds {seeds}; DE on A {de_a}; DE on B popsize "
        f"{args.de_popsize}, stopped after {args.de_seconds:g} s"
        + ("  [--quick]" if args.quick else "")
    )
    for key, pr in problems.items():
        print(
            f"  {key}: {descriptions[key]}: L = {pr.side:g} m, N = {pr.n_sensors}, "
            f"step {pr.boundary_step:g} m, {len(pr.workspace.obstacles)} obstacles"
        )

    results: dict[str, dict[str, Any]] = {}
    for key in ("A_box", "A_disjoint"):
        pr = problems[key]
        ms: dict[str, Any] = {}
        for m in ("ipopt", "sqp"):
            print(f"[{key}] {m} ...", flush=True)
            ms[m] = run_nlp(pr, m, seeds)
        for m in ("boundary", "lattice", "lloyd", "greedy"):
            print(f"[{key}] {m} ...", flush=True)
            ms[m] = run_baseline(pr, m, seeds)
        print(f"[{key}] differential_evolution {de_a} ...", flush=True)
        ms["differential_evolution"] = run_de(pr, seeds, de_a)
        results[key] = {"description": descriptions[key], "methods": ms}

    pr = problems["B"]
    ms = {}
    print("[B] ipopt (default multistart) ...", flush=True)
    ms["ipopt"] = run_nlp(pr, "ipopt", seeds)
    print("[B] ipopt (one uniform random start) ...", flush=True)
    ms["ipopt_random"] = run_nlp(pr, "ipopt", seeds, random_start=True, built=True)
    for m in ("boundary", "lattice", "lloyd", "greedy"):
        print(f"[B] {m} ...", flush=True)
        ms[m] = run_baseline(pr, m, seeds)
    print(f"[B] differential_evolution, {args.de_seconds:g} s per seed ...", flush=True)
    ms["differential_evolution"] = run_de(pr, seeds, de_b, budget_s=args.de_seconds)
    results["B"] = {"description": descriptions["B"], "methods": ms}

    for res in results.values():
        for entry in res["methods"].values():
            summarize(entry)

    # ---------------------------------------------------------------- extra facts
    boundary_b = np.array(ms["boundary"]["runs"][0]["positions_m"])
    for r in ms["ipopt"]["runs"]:
        objs = r["start_objectives"] or []
        finite = [o for o in objs if o is not None and math.isfinite(o)]
        r["best_start"] = int(np.nanargmax(np.array(objs, float))) if finite else None
        r["returned_boundary_layout"] = bool(
            np.allclose(np.array(r["positions_m"]), boundary_b, atol=1e-9)
        )
    for key in ("A_box", "A_disjoint", "B"):
        for r in results[key]["methods"]["greedy"]["runs"]:
            r["distinct_positions"] = len(np.unique(np.array(r["positions_m"]), axis=0))

    # ---------------------------------------------------------------- verdicts
    verdicts: dict[str, dict[str, Any]] = {}
    for key in ("A_box", "A_disjoint"):
        ms_ = results[key]["methods"]
        best_any = max(e["summary"]["best_objective"] for e in ms_.values())
        best_by = [m for m, e in ms_.items() if e["summary"]["best_objective"] == best_any]
        s = ms_["ipopt"]["summary"]
        gap_med = (best_any - s["median_objective"]) / best_any
        gap_worst = (best_any - s["worst_objective"]) / best_any
        results[key]["best_any"] = {"objective": best_any, "methods": best_by}
        verdicts[f"{key}_gap"] = verdict(
            f"{key}_gap",
            gap_med,
            note=f"median ipopt {s['median_objective']:.6f} vs best {best_any:.6f} "
            f"({', '.join(LABELS[m] for m in best_by)}); worst seed gap {100 * gap_worst:.3g} %",
        )
        verdicts[f"{key}_time"] = verdict(
            f"{key}_time",
            s["median_time_s"],
            note=f"first call with build {fmt_time(s['first_call_s'])}",
        )

    de_runs = ms["differential_evolution"]["runs"]
    de_reach = de_time_to(de_runs, THRESHOLD_B)
    results["B"]["de_time_to_threshold"] = de_reach
    for variant, label in (("ipopt", "default starts"), ("ipopt_random", "random start")):
        s = ms[variant]["summary"]
        verdicts[f"B_{variant}_objective"] = verdict(
            "B_objective",
            s["median_objective"],
            note=f"ipopt, {label}; worst seed {s['worst_objective']:.6f}",
        )
        verdicts[f"B_{variant}_time"] = verdict(
            "B_time", s["median_time_s"], note=f"ipopt, {label}"
        )
        if s["median_objective"] < THRESHOLD_B:
            own = de_time_to(de_runs, s["median_objective"])
            results["B"][f"de_time_to_{variant}_median"] = own
            extra = (
                f"(info: DE reaches this variant's median {s['median_objective']:.4f} in "
                + (">" if own["is_lower_bound"] else "")
                + f"{own['median_s']:.3g} s = "
                + (">" if own["is_lower_bound"] else "")
                + f"{own['median_s'] / s['median_time_s']:.3g}x ipopt's time)"
            )
            verdicts[f"B_{variant}_speedup"] = verdict(
                "B_speedup",
                None,
                precondition=f"ipopt ({label}) does not reach P_S^2 >= {THRESHOLD_B} "
                f"(median {s['median_objective']:.4f}) {extra}",
            )
        else:
            ratio = de_reach["median_s"] / s["median_time_s"]
            note = (
                f"DE median time to {THRESHOLD_B}: "
                + (
                    f"not reached in {de_reach['median_s']:.3g} s "
                    f"({de_reach['reached']}/{de_reach['of']} seeds reached it)"
                    if de_reach["is_lower_bound"]
                    else f"{de_reach['median_s']:.3g} s ({de_reach['reached']}/"
                    f"{de_reach['of']} seeds)"
                )
                + f"; ipopt ({label}) {fmt_time(s['median_time_s'])}"
            )
            verdicts[f"B_{variant}_speedup"] = verdict(
                "B_speedup", ratio, lower_bound=de_reach["is_lower_bound"], note=note
            )

    # ---------------------------------------------------------------- tables
    rows = []
    for key in ("A_box", "A_disjoint", "B"):
        for m, e in results[key]["methods"].items():
            s = e["summary"]
            if m in NLP_METHODS or m == "ipopt_random":
                first = fmt_time(s["first_call_s"]) + (
                    " (build+solve)" if s["first_call_includes_build"] else " (NLP built)"
                )
            else:
                first = fmt_time(s["first_call_s"])
            rows.append(
                (
                    key,
                    LABELS[m],
                    f"{s['median_objective']:.6f}",
                    f"{s['best_objective']:.6f}",
                    f"{s['worst_objective']:.6f}",
                    fmt_time(s["median_time_s"]),
                    first,
                    ", ".join(f"{k} {v}" for k, v in sorted(s["status_counts"].items())),
                )
            )
    header = (
        "problem",
        "method",
        "median P_S^2",
        "best",
        "worst",
        "median time",
        "first call",
        "status counts",
    )
    table_lines = render_table(header, rows)

    target_rows = []
    order = [
        ("A_box_gap", "A box: ipopt gap to best of all methods"),
        ("A_box_time", "A box: ipopt median time (built NLP)"),
        ("A_disjoint_gap", "A disjoint: ipopt gap to best of all methods"),
        ("A_disjoint_time", "A disjoint: ipopt median time (built NLP)"),
        ("B_ipopt_objective", "B: ipopt default starts, median P_S^2"),
        ("B_ipopt_time", "B: ipopt default starts, median time"),
        ("B_ipopt_speedup", "B: ipopt default starts, speed-up over DE to 0.99"),
        ("B_ipopt_random_objective", "B: ipopt random start, median P_S^2"),
        ("B_ipopt_random_time", "B: ipopt random start, median time"),
        ("B_ipopt_random_speedup", "B: ipopt random start, speed-up over DE to 0.99"),
    ]
    for vkey, label in order:
        v = verdicts[vkey]
        tkey = vkey if vkey in TARGETS else "B_" + vkey.rsplit("_", 1)[1]
        meas = "-" if v["measured"] is None else fmt_measured(tkey, v["measured"])
        if v["lower_bound"] and v["measured"] is not None:
            meas = "> " + meas
        target_rows.append((label, meas, fmt_target(tkey), v["text"]))
    targets_lines = render_table(("target", "measured", "required", "result"), target_rows)

    # ---------------------------------------------------------------- notes
    notes = []
    rb = ms["ipopt"]["runs"]
    n_bl = sum(r["returned_boundary_layout"] for r in rb)
    best_starts = Counter(r["best_start"] for r in rb)
    notes.append(
        f"B, ipopt default starts: start 0 is the App. B/C boundary layout (P_S^2 = "
        f"{ms['boundary']['summary']['median_objective']:.6f} by itself); best start per seed: "
        + ", ".join(f"start {i} in {c}/{len(rb)}" for i, c in sorted(best_starts.items(), key=str))
        + f"; the returned placement IS the boundary layout (unchanged) in {n_bl}/{len(rb)} "
        "seeds"
    )
    rr = ms["ipopt_random"]["runs"]
    notes.append(
        "B, ipopt random start: P_S^2 of the start -> result per seed: "
        + ", ".join(f"{r['initial_objective']:.4f} -> {r['objective']:.4f}" for r in rr)
    )
    notes.append(
        f"B, DE (popsize {args.de_popsize}, {pr.n_sensors * 2 * args.de_popsize} members): "
        + "; ".join(
            f"seed {r['seed']}: {r['generations']} generations in {r['wall_time_s']:.1f} s, "
            f"best {r['objective']:.4f}, "
            + (
                f"reached {THRESHOLD_B} at {r['time_to_threshold_s']:.1f} s"
                if r["time_to_threshold_s"] is not None
                else f"{THRESHOLD_B} not reached in {r['wall_time_s']:.1f} s"
            )
            for r in de_runs
        )
    )
    for key in ("A_box", "A_disjoint"):
        de = results[key]["methods"]["differential_evolution"]
        target = results[key]["methods"]["ipopt"]["summary"]["median_objective"]
        reach = de_time_to(de["runs"], target)
        results[key]["de_time_to_ipopt_median"] = reach
        notes.append(
            f"{key}, DE ({de['options']}): median {de['summary']['median_objective']:.6f} in "
            f"{fmt_time(de['summary']['median_time_s'])}; time to ipopt's median "
            f"{target:.6f}: "
            + (
                f"not reached in {reach['median_s']:.3g} s"
                if reach["is_lower_bound"]
                else f"{reach['median_s']:.3g} s"
            )
            + f" ({reach['reached']}/{reach['of']} seeds reached it)"
        )
    for key in ("A_box", "A_disjoint", "B"):
        g = results[key]["methods"]["greedy"]["runs"][0]
        notes.append(
            f"{key}, greedy: {g['distinct_positions']} distinct positions for "
            f"{problems[key].n_sensors} sensors"
        )
    first_diff = [
        f"{key}/{m}"
        for key in results
        for m, e in results[key]["methods"].items()
        if (m in NLP_METHODS or m == "ipopt_random")
        and not e["first_call"]["same_objective_as_warm_call"]
    ]
    notes.append(
        "first (cold) call and the warm call of seed 0 give the same objective: "
        + ("yes, for every NLP entry" if not first_diff else f"NO for {', '.join(first_diff)}")
    )

    n_pass = sum(v["pass"] for v in verdicts.values())
    n_und = sum(v["outcome"] == "UNDETERMINED" for v in verdicts.values())
    n_miss = len(verdicts) - n_pass - n_und
    reproduce = f"cd {shlex.quote(cwd)} && {command}"

    print()
    print("Exact P_S^2 over seeds; times are stats.wall_time. NLP rows (ipopt, sqp): 'median time'")
    print("is the median over all seeds re-solved on the already built NLP; 'first call' is the")
    print("first solve_placement call (seed 0), which builds (JIT-compiles) the CasADi NLP.")
    print()
    print("\n".join(table_lines))
    print()
    print("\n".join(targets_lines))
    print()
    print("Notes:")
    for n_ in notes:
        print("  " + n_)
    print()
    print(
        f"{n_pass} of {len(verdicts)} targets met, {n_miss} missed, {n_und} undetermined "
        f"(run took {time.perf_counter() - t_start:.1f} s)"
    )

    # ---------------------------------------------------------------- figures
    figures = []
    if args.figures is not None:
        fig_dir = args.figures if args.figures.is_absolute() else Path(cwd) / args.figures
        fig_dir.mkdir(parents=True, exist_ok=True)
        p1 = fig_dir / "placement_coverage.png"
        coverage_bar_figure(results, p1)

        def best_pos(key, m):
            e = results[key]["methods"][m]
            r = max(e["runs"], key=lambda r: r["objective"])
            return r, np.array(r["positions_m"])

        panels = {}
        for key, m in (
            ("A_box", "ipopt"),
            ("A_disjoint", "ipopt"),
            ("A_box", "sqp"),
            ("A_box", "differential_evolution"),
            ("A_disjoint", "differential_evolution"),
            ("A_box", "greedy"),
            ("A_box", "lloyd"),
            ("A_box", "lattice"),
            ("A_box", "boundary"),
        ):
            r, pos = best_pos(key, m)
            name = key.split("_", 1)[1]
            panels[f"{LABELS[m]} ({name}, seed {r['seed']}): P_S^2 = {r['objective']:.4f}"] = pos
        p2 = fig_dir / "placement_layouts.png"
        layouts_figure(
            problems["A_box"], panels, "Problem A (scenario2.toml, k = 2): best seed per method", p2
        )
        panels = {}
        for m in (
            "ipopt",
            "ipopt_random",
            "differential_evolution",
            "lattice",
            "lloyd",
            "boundary",
            "greedy",
        ):
            r, pos = best_pos("B", m)
            panels[f"{LABELS[m]} (seed {r['seed']}): P_S^2 = {r['objective']:.4f}"] = pos
        p3 = fig_dir / "placement_layouts_large.png"
        layouts_figure(
            problems["B"], panels, "Problem B (N = 50, r = 5, L = 100, k = 2): best seed", p3
        )
        figures = [p1, p2, p3]
        for f in figures:
            print(f"Figure written to {f}")

    result = {
        "benchmark": "mpsensor.placement",
        "date_utc": started.isoformat(),
        "command": command,
        "cwd": cwd,
        "reproduce": reproduce,
        "quick": args.quick,
        "seeds": seeds,
        "de": {
            "problem_A_options": de_a,
            "problem_B_options": de_b,
            "problem_B_budget_s": args.de_seconds,
        },
        "timing": (
            "PlacementResult.stats.wall_time (time.perf_counter). NLP methods: first_call = "
            "first solve_placement call of seed 0, includes the CasADi NLP build unless "
            "includes_build is false; runs = every seed re-solved on the built NLP; the "
            "median of runs is compared with the targets."
        ),
        "machine": machine_info(),
        "problems": {
            key: {
                "description": descriptions[key],
                "side_m": pr_.side,
                "n_sensors": pr_.n_sensors,
                "radii_m": list(pr_.radii),
                "k": pr_.k,
                "boundary_step_m": pr_.boundary_step,
                "model": pr_.model,
                "geometry": pr_.geometry,
                "min_separation": pr_.min_separation,
                "n_obstacles": len(pr_.workspace.obstacles),
            }
            for key, pr_ in problems.items()
        },
        "targets": TARGETS,
        "verdicts": verdicts,
        "results": results,
        "table": table_lines,
        "targets_table": targets_lines,
        "notes": notes,
        "figures": [str(f) for f in figures],
        "n_targets": len(verdicts),
        "n_met": n_pass,
        "n_missed": n_miss,
        "n_undetermined": n_und,
        "wall_time_s": time.perf_counter() - t_start,
    }
    out = args.out if args.out.is_absolute() else Path(cwd) / args.out
    write_json(out, result)
    print(f"JSON written to {out}")
    print(f"Reproduce with: {reproduce}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
