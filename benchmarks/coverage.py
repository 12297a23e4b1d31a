"""Timing benchmark of :mod:`mpsensor.coverage` against the paper's figures.

Measures, in one run and on one machine, on the sensors of
``problems/large.toml`` (L = 100 km, N = 50, r = 5 km, k = 3, model "paper",
geometry "ray"):

1. ``track_coverage(method="sweep")`` at db = 1000 m and db = 100 m
   (400 and 4000 boundary intercepts);
2. ``method="cone_union"`` (App. D) at db = 1000 m and the speed-up of the
   sweep over it, with the agreement of the two values;
3. ``track_coverage_montecarlo`` with the number of tracks that gives a
   standard error of 1e-3, and the speed-up of the sweep at db = 100 m over
   it, with the discretization error of the sweep at db = 100 m;
4. ``coverage_gain`` for 10,000 candidate positions of sensor 0 at
   db = 1000 m, checked against differences of ``track_coverage``.

Items 1 and 4 are repeated on a seeded random placement of 50 sensors.
Every timing is ``time.perf_counter`` after one warm-up call; the median of
the repeats is the figure compared with the target (min and interquartile
range are reported too).  See ``benchmarks/README.md``.

Run from the repository root::

    /work/venv/bin/python benchmarks/coverage.py            # full run
    /work/venv/bin/python benchmarks/coverage.py --quick    # smoke run
"""

from __future__ import annotations

import argparse
import math
import os
import shlex
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from _bench import finish, fmt_factor, provenance, timed

from mpsensor.coverage import (
    LIMIT,
    CoverageSettings,
    boundary_intercepts,
    coverage_gain,
    track_coverage,
    track_coverage_montecarlo,
)
from mpsensor.io import load_scenario, write_json

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "problems" / "large.toml"
DEFAULT_OUT = Path("benchmarks") / "results" / "coverage.json"
QUICK_OUT = Path("benchmarks") / "results" / "coverage_quick.json"

MODEL = "paper"
GEOMETRY = "ray"
DB_COARSE = 1000.0  # metres ("db = 1" km in the paper)
DB_FINE = 100.0  # metres ("db = 0.1" km)
TARGET_SE = 1e-3  # Monte Carlo standard error to match
N_CANDIDATES = 10_000
MC_MAX_SECONDS = 60.0  # above this (estimated) a fraction of the tracks is timed
MC_FRACTION_SECONDS = 10.0  # ... chosen to take about this long
# Steps at which the discretization error of the sweep is tabulated (all divide L).
ERROR_STEPS = (1000.0, 500.0, 250.0, 200.0, 100.0, 50.0, 40.0, 25.0, 20.0, 10.0)

#: Targets: "max" = the median time must be at most this (seconds);
#: "min" = the ratio must be at least this.
TARGETS: dict[str, dict[str, Any]] = {
    "sweep_db1000": {"kind": "max", "value": 2e-3, "unit": "s"},
    "sweep_db100": {"kind": "max", "value": 20e-3, "unit": "s"},
    "speedup_sweep_over_cone_union": {"kind": "min", "value": 100.0, "unit": "x"},
    "speedup_sweep_db100_over_montecarlo": {"kind": "min", "value": 1000.0, "unit": "x"},
    "gain_10000_db1000": {"kind": "max", "value": 200e-3, "unit": "s"},
}


# --------------------------------------------------------------------------
# Timing and formatting helpers
# --------------------------------------------------------------------------


def fmt_time(seconds: float) -> str:
    if seconds >= 1.0:
        return f"{seconds:.4g} s"
    return f"{seconds * 1e3:.4g} ms"


def verdict(key: str, measured: float) -> dict[str, Any]:
    """Compare a measured figure with its target; never rounds a miss into a pass."""
    t = TARGETS[key]
    if t["kind"] == "max":
        factor = measured / t["value"]
        ok = measured <= t["value"]
        text = (
            f"PASS ({fmt_factor(factor, over=False)}x of target)"
            if ok
            else f"MISS: {fmt_factor(factor, over=True)}x over target"
        )
    else:
        factor = t["value"] / measured if measured > 0 else math.inf
        ok = measured >= t["value"]
        text = (
            f"PASS ({fmt_factor(measured / t['value'], over=False)}x the target)"
            if ok
            else f"MISS: {fmt_factor(factor, over=True)}x short of target"
        )
    return {"target": t, "measured": measured, "pass": ok, "miss_factor": factor, "text": text}


def fmt_target(key: str) -> str:
    t = TARGETS[key]
    if t["kind"] == "max":
        return f"<= {fmt_time(t['value'])}"
    return f">= {t['value']:g}x"


# --------------------------------------------------------------------------
# Benchmark pieces
# --------------------------------------------------------------------------


def coverage_fn(pos, rad, side, k, db, method="sweep") -> Callable[[], float]:
    def fn() -> float:
        return track_coverage(
            pos, rad, side, k, coverage=CoverageSettings(db, MODEL, GEOMETRY), method=method
        )

    return fn


def bench_sweeps(pos, rad, side, k, repeats: int) -> dict[str, Any]:
    out = {}
    for name, db in (("db1000", DB_COARSE), ("db100", DB_FINE)):
        value, st = timed(coverage_fn(pos, rad, side, k, db), repeats)
        n_b = len(boundary_intercepts(side, db).points)
        out[name] = {"boundary_step_m": db, "n_intercepts": n_b, "value": value, "timing": st}
    return out


def bench_gain(pos, rad, side, k, candidates, repeats: int, rng) -> dict[str, Any]:
    def fn() -> np.ndarray:
        return coverage_gain(
            pos,
            rad,
            side,
            k,
            0,
            candidates,
            coverage=CoverageSettings(DB_COARSE, MODEL, GEOMETRY),
        )

    gains, st = timed(fn, repeats)
    base = coverage_fn(pos, rad, side, k, DB_COARSE)()
    checks = []
    for idx in rng.choice(len(candidates), size=3, replace=False):
        moved = np.array(pos, dtype=float)
        moved[0] = candidates[idx]
        direct = coverage_fn(moved, rad, side, k, DB_COARSE)() - base
        checks.append(
            {
                "candidate_index": int(idx),
                "candidate_m": candidates[idx].tolist(),
                "gain": float(gains[idx]),
                "difference_of_track_coverage": direct,
                "abs_error": abs(float(gains[idx]) - direct),
            }
        )
    return {
        "boundary_step_m": DB_COARSE,
        "sensor": 0,
        "n_candidates": len(candidates),
        "timing": st,
        "gain_min": float(gains.min()),
        "gain_max": float(gains.max()),
        "checks": checks,
        "max_abs_error": max(c["abs_error"] for c in checks),
    }


def bench_montecarlo(pos, rad, side, k, p: float, repeats: int) -> dict[str, Any]:
    n_full = math.ceil(p * (1.0 - p) / TARGET_SE**2)

    def run(n: int):
        return track_coverage_montecarlo(
            pos, rad, side, k, n_tracks=n, rng=0, coverage=CoverageSettings(LIMIT, MODEL, GEOMETRY)
        )

    # Pilot on a small fraction to decide whether the full n can be timed.
    n_pilot = min(n_full, 20_000)
    run(n_pilot)
    t0 = time.perf_counter()
    run(n_pilot)
    t_pilot = time.perf_counter() - t0
    est_full = t_pilot * n_full / n_pilot
    scaled = est_full > MC_MAX_SECONDS
    if scaled:
        n_timed = max(n_pilot, int(n_full * MC_FRACTION_SECONDS / est_full))
    else:
        n_timed = n_full
    est, st = timed(lambda: run(n_timed), repeats)
    scale = n_full / n_timed
    return {
        "p_used_for_n": p,
        "target_stderr": TARGET_SE,
        "n_tracks_for_target_stderr": n_full,
        "n_tracks_timed": n_timed,
        "scaled_linearly": scaled,
        "scale_factor": scale,
        "pilot_estimate_full_s": est_full,
        "timing_of_timed_run": st,
        "median_full_n_s": st["median_s"] * scale,
        "min_full_n_s": st["min_s"] * scale,
        "iqr_full_n_s": st["iqr_s"] * scale,
        "estimate": est.estimate,
        "stderr": est.stderr,
        "note": (
            f"timed {n_timed} of {n_full} tracks and scaled linearly by {scale:.4g}"
            if scaled
            else "full number of tracks timed (no scaling)"
        ),
    }


def discretization_errors(pos, rad, side, k, limit: float) -> list[dict[str, float]]:
    rows = []
    for db in ERROR_STEPS:
        v = coverage_fn(pos, rad, side, k, db)()
        rows.append({"boundary_step_m": db, "value": v, "error": v - limit})
    return rows


# --------------------------------------------------------------------------
# Main
# --------------------------------------------------------------------------


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(
        description="Time mpsensor.coverage against the paper's figures (see benchmarks/README.md)."
    )
    p.add_argument(
        "--repeats",
        type=int,
        default=None,
        help="timed repeats of the fast items (sweep, gain); default 25 (3 with --quick)",
    )
    p.add_argument(
        "--cone-repeats",
        type=int,
        default=None,
        help="timed repeats of method='cone_union'; default 3 (1 with --quick)",
    )
    p.add_argument(
        "--mc-repeats",
        type=int,
        default=None,
        help="timed repeats of the Monte Carlo run; default 5 (1 with --quick)",
    )
    p.add_argument("--quick", action="store_true", help="fast smoke run with few repeats")
    p.add_argument(
        "--seed", type=int, default=12345, help="seed of the random layout and the candidates"
    )
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help=f"JSON output; default {DEFAULT_OUT} ({QUICK_OUT} with --quick)",
    )
    args = p.parse_args(argv)
    if args.repeats is None:
        args.repeats = 3 if args.quick else 25
    if args.cone_repeats is None:
        args.cone_repeats = 1 if args.quick else 3
    if args.mc_repeats is None:
        args.mc_repeats = 1 if args.quick else 5
    if args.out is None:
        args.out = QUICK_OUT if args.quick else DEFAULT_OUT
    for name in ("repeats", "cone_repeats", "mc_repeats"):
        if getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    prov = provenance(None if argv is None else [__file__, *argv])
    cwd = os.getcwd()
    t_start = time.perf_counter()

    sc = load_scenario(SCENARIO)
    pos = np.array([s.position for s in sc.sensors], dtype=float)
    rad = np.array([s.radius for s in sc.sensors], dtype=float)
    side = float(sc.workspace.side)
    k = int(sc.k)
    n = len(pos)
    print(
        f"mpsensor.coverage benchmark: {SCENARIO.relative_to(ROOT)}: L = {side:g} m, N = {n}, "
        f"r = {np.unique(rad).tolist()} m, k = {k}, model {MODEL!r}, geometry {GEOMETRY!r}"
    )
    print(
        f"repeats: {args.repeats} (sweep, gain), {args.cone_repeats} (cone_union), "
        f"{args.mc_repeats} (Monte Carlo); median after one warm-up call each"
        + ("  [--quick]" if args.quick else "")
    )

    rng = np.random.default_rng(args.seed)
    candidates = rng.uniform(0.0, side, size=(N_CANDIDATES, 2))
    rand_pos = rng.uniform(0.0, side, size=(n, 2))
    rand_rad = np.full(n, 5000.0)

    # 1. sweep
    print("[1] sweep ...", flush=True)
    sweeps = bench_sweeps(pos, rad, side, k, args.repeats)

    # 2. cone_union
    print("[2] cone_union ...", flush=True)
    cu_value, cu_st = timed(
        coverage_fn(pos, rad, side, k, DB_COARSE, "cone_union"), args.cone_repeats
    )
    cone = {
        "boundary_step_m": DB_COARSE,
        "value": cu_value,
        "timing": cu_st,
        "abs_diff_vs_sweep": abs(cu_value - sweeps["db1000"]["value"]),
        "speedup_sweep_over_cone_union": cu_st["median_s"] / sweeps["db1000"]["timing"]["median_s"],
    }

    # 3. Monte Carlo
    print("[3] db -> 0 limit (adaptive quadrature) and Monte Carlo ...", flush=True)
    t0 = time.perf_counter()
    limit = coverage_fn(pos, rad, side, k, LIMIT)()
    t_limit = time.perf_counter() - t0
    mc = bench_montecarlo(pos, rad, side, k, limit, args.mc_repeats)
    disc = discretization_errors(pos, rad, side, k, limit)
    err100 = abs(sweeps["db100"]["value"] - limit)
    mc["limit_value"] = limit
    mc["limit_eval_s"] = t_limit
    mc["abs_diff_sweep_db100_vs_limit"] = err100
    mc["sweep_db100_error_below_target_stderr"] = err100 < TARGET_SE
    mc["abs_diff_estimate_vs_limit_in_stderr"] = abs(mc["estimate"] - limit) / mc["stderr"]
    mc["speedup_sweep_db100_over_montecarlo"] = (
        mc["median_full_n_s"] / sweeps["db100"]["timing"]["median_s"]
    )
    mc["discretization_error_table"] = disc
    # Supplementary: the sweep at the coarsest tabulated step whose
    # discretization error is below the Monte Carlo standard error.
    ok_steps = [r for r in disc if abs(r["error"]) < TARGET_SE]
    if ok_steps:
        db_match = max(r["boundary_step_m"] for r in ok_steps)
        v_match, st_match = timed(coverage_fn(pos, rad, side, k, db_match), args.repeats)
        mc["sweep_at_matched_accuracy"] = {
            "boundary_step_m": db_match,
            "value": v_match,
            "abs_error_vs_limit": abs(v_match - limit),
            "timing": st_match,
            "speedup_over_montecarlo": mc["median_full_n_s"] / st_match["median_s"],
        }

    # 4. coverage_gain
    print("[4] coverage_gain ...", flush=True)
    gain = bench_gain(pos, rad, side, k, candidates, args.repeats, np.random.default_rng(args.seed))

    # Random layout: items 1 and 4.
    print("[R] random layout: sweep and coverage_gain ...", flush=True)
    r_sweeps = bench_sweeps(rand_pos, rand_rad, side, k, args.repeats)
    r_gain = bench_gain(
        rand_pos, rand_rad, side, k, candidates, args.repeats, np.random.default_rng(args.seed)
    )
    r_limit = coverage_fn(rand_pos, rand_rad, side, k, None)()

    verdicts = {
        "sweep_db1000": verdict("sweep_db1000", sweeps["db1000"]["timing"]["median_s"]),
        "sweep_db100": verdict("sweep_db100", sweeps["db100"]["timing"]["median_s"]),
        "speedup_sweep_over_cone_union": verdict(
            "speedup_sweep_over_cone_union", cone["speedup_sweep_over_cone_union"]
        ),
        "speedup_sweep_db100_over_montecarlo": verdict(
            "speedup_sweep_db100_over_montecarlo", mc["speedup_sweep_db100_over_montecarlo"]
        ),
        "gain_10000_db1000": verdict("gain_10000_db1000", gain["timing"]["median_s"]),
        "random_sweep_db1000": verdict("sweep_db1000", r_sweeps["db1000"]["timing"]["median_s"]),
        "random_sweep_db100": verdict("sweep_db100", r_sweeps["db100"]["timing"]["median_s"]),
        "random_gain_10000_db1000": verdict("gain_10000_db1000", r_gain["timing"]["median_s"]),
    }

    # ---------------------------------------------------------------- table
    def trow(label, st, target, res):
        return (
            label,
            fmt_time(st["median_s"]),
            fmt_time(st["min_s"]),
            fmt_time(st["iqr_s"]),
            target,
            res,
        )

    rows = [
        trow(
            "1  sweep, large.toml, db=1000 m (400 b)",
            sweeps["db1000"]["timing"],
            fmt_target("sweep_db1000"),
            verdicts["sweep_db1000"]["text"],
        ),
        trow(
            "1  sweep, large.toml, db=100 m (4000 b)",
            sweeps["db100"]["timing"],
            fmt_target("sweep_db100"),
            verdicts["sweep_db100"]["text"],
        ),
        trow("2  cone_union, large.toml, db=1000 m", cu_st, "-", "(reference for speed-up)"),
        (
            "2  speed-up sweep over cone_union",
            f"{cone['speedup_sweep_over_cone_union']:.4g}x",
            "",
            "",
            fmt_target("speedup_sweep_over_cone_union"),
            verdicts["speedup_sweep_over_cone_union"]["text"],
        ),
        (
            f"3  Monte Carlo, n={mc['n_tracks_for_target_stderr']} (SE 1e-3)"
            + (" [SCALED]" if mc["scaled_linearly"] else ""),
            fmt_time(mc["median_full_n_s"]),
            fmt_time(mc["min_full_n_s"]),
            fmt_time(mc["iqr_full_n_s"]),
            "-",
            "(reference for speed-up)",
        ),
        (
            "3  speed-up sweep db=100 m over MC",
            f"{mc['speedup_sweep_db100_over_montecarlo']:.4g}x",
            "",
            "",
            fmt_target("speedup_sweep_db100_over_montecarlo"),
            verdicts["speedup_sweep_db100_over_montecarlo"]["text"],
        ),
        trow(
            "4  coverage_gain, 10000 cand., db=1000 m",
            gain["timing"],
            fmt_target("gain_10000_db1000"),
            verdicts["gain_10000_db1000"]["text"],
        ),
        trow(
            "1R sweep, random layout, db=1000 m",
            r_sweeps["db1000"]["timing"],
            fmt_target("sweep_db1000"),
            verdicts["random_sweep_db1000"]["text"],
        ),
        trow(
            "1R sweep, random layout, db=100 m",
            r_sweeps["db100"]["timing"],
            fmt_target("sweep_db100"),
            verdicts["random_sweep_db100"]["text"],
        ),
        trow(
            "4R coverage_gain, random layout",
            r_gain["timing"],
            fmt_target("gain_10000_db1000"),
            verdicts["random_gain_10000_db1000"]["text"],
        ),
    ]
    if "sweep_at_matched_accuracy" in mc:
        m = mc["sweep_at_matched_accuracy"]
        rows.insert(
            6,
            (
                f"3+ speed-up sweep db={m['boundary_step_m']:g} m over MC",
                f"{m['speedup_over_montecarlo']:.4g}x",
                "",
                "",
                "(info)",
                f"sweep {fmt_time(m['timing']['median_s'])}, |err| {m['abs_error_vs_limit']:.2e}",
            ),
        )
    header = ("item", "median", "min", "IQR", "target", "result")
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    line = "  ".join("-" * w for w in widths)
    table_lines = [
        "  ".join(str(c).ljust(w) for c, w in zip(header, widths, strict=True)).rstrip(),
        line,
        *(
            "  ".join(str(c).ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()
            for r in rows
        ),
    ]

    checks = [
        f"P_S^3 large.toml: sweep db=1000 m {sweeps['db1000']['value']:.12f}, "
        f"db=100 m {sweeps['db100']['value']:.12f}, limit db->0 {limit:.12f}",
        f"2  |sweep - cone_union| at db=1000 m = {cone['abs_diff_vs_sweep']:.3e}",
        f"3  |sweep(db=100 m) - limit| = {err100:.3e}: "
        + (
            "below 1e-3"
            if err100 < TARGET_SE
            else "NOT below 1e-3 (the discretization error at db = 100 m is not "
            "well below the Monte Carlo standard error for this layout)"
        ),
        "3  discretization error sweep - limit by db (m): "
        + ", ".join(f"{r['boundary_step_m']:g}: {r['error']:+.2e}" for r in disc),
        f"3  Monte Carlo estimate {mc['estimate']:.6f} +- {mc['stderr']:.2e} "
        f"(|est - limit| = {mc['abs_diff_estimate_vs_limit_in_stderr']:.2f} SE); "
        f"n = p(1-p)/1e-6 with p = limit; {mc['note']}",
        f"4  coverage_gain vs difference of two track_coverage calls, 3 candidates: "
        f"max abs error {gain['max_abs_error']:.3e}",
        f"R  random layout (seed {args.seed}): P_S^3 db=1000 m {r_sweeps['db1000']['value']:.6f}, "
        f"db=100 m {r_sweeps['db100']['value']:.6f}, limit {r_limit:.6f} "
        f"(|db=100 m - limit| = {abs(r_sweeps['db100']['value'] - r_limit):.2e}); "
        f"gain max abs error {r_gain['max_abs_error']:.3e}",
    ]
    n_miss = sum(not v["pass"] for v in verdicts.values())
    reproduce = f"cd {shlex.quote(cwd)} && {prov['command']}"

    print()
    print("\n".join(table_lines))
    print()
    print("Checks:")
    for c in checks:
        print("  " + c)
    print()
    print(
        f"{len(verdicts) - n_miss} of {len(verdicts)} targets met, {n_miss} missed "
        f"(medians; run took {time.perf_counter() - t_start:.1f} s)"
    )

    result = {
        "benchmark": "mpsensor.coverage",
        "provenance": finish(prov),
        "quick": args.quick,
        "repeats": {
            "sweep_and_gain": args.repeats,
            "cone_union": args.cone_repeats,
            "montecarlo": args.mc_repeats,
            "warmup_calls": 1,
        },
        "statistic": "median of repeats (min and IQR also given), time.perf_counter",
        "scenario": {
            "file": str(SCENARIO.relative_to(ROOT)),
            "side_m": side,
            "n_sensors": n,
            "radii_m": np.unique(rad).tolist(),
            "k": k,
            "model": MODEL,
            "geometry": GEOMETRY,
        },
        "targets": TARGETS,
        "verdicts": verdicts,
        "large": {
            "sweep": sweeps,
            "cone_union": cone,
            "montecarlo": mc,
            "gain": gain,
        },
        "random_layout": {
            "seed": args.seed,
            "positions_m": rand_pos.tolist(),
            "radius_m": 5000.0,
            "limit_value": r_limit,
            "sweep": r_sweeps,
            "gain": r_gain,
        },
        "candidates": {"n": N_CANDIDATES, "seed": args.seed, "distribution": "uniform in S"},
        "table": table_lines,
        "checks": checks,
        "n_targets": len(verdicts),
        "n_missed": n_miss,
    }
    out = args.out if args.out.is_absolute() else Path(cwd) / args.out
    write_json(out, result)
    print(f"JSON written to {out}")
    print(f"Reproduce with: {reproduce}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
