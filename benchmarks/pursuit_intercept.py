"""Timing and accuracy benchmark of :func:`mpsensor.intercept` (eq. 3.16).

On ``n`` (default 10,000) seeded random problems (pursuer and target
uniform in [0, 100 m]^2, heading uniform, v_max in [1, 3] m/s, omega_max in
[0.05, 2] rad/s, target speed uniform in [0, 0.95 v_max] for 90 % of the
problems and in [1, 2] v_max for the rest, direction uniform), measures:

1. ``method="newton"`` (the default, vectorized): median wall time of the
   repeats divided by ``n``, the time per problem (target <= 20 us);
2. agreement with the bracketing reference ``method="bracket"`` (grid scan +
   brentq, one problem at a time): max |t_newton - t_bracket| over the
   problems that both solve (target <= 1e-7 s), and equal statuses;
3. (info) ``method="casadi"`` on the first ``--casadi-n`` problems, and the
   holonomic closed form (the lower bound) on all of them.

Every timing is ``time.perf_counter`` after one warm-up call.  The machine
may be loaded (other jobs, 2 CPUs): the figures are medians and the JSON keeps
every repeat.

Run from the repository root::

    /work/venv/bin/python benchmarks/pursuit_intercept.py            # full run
    /work/venv/bin/python benchmarks/pursuit_intercept.py --quick    # smoke run
"""

from __future__ import annotations

import argparse
import os
import shlex
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
from _bench import finish, provenance, timed

from mpsensor.interception import InterceptOptions, intercept, intercept_holonomic
from mpsensor.io import write_json

DEFAULT_OUT = Path("benchmarks") / "results" / "pursuit_intercept.json"
QUICK_OUT = Path("benchmarks") / "results" / "pursuit_intercept_quick.json"

TARGETS: dict[str, dict[str, Any]] = {
    "newton_time_per_problem": {"kind": "max", "value": 20e-6, "unit": "s"},
    "max_abs_dt_newton_vs_bracket": {"kind": "max", "value": 1e-7, "unit": "s"},
}


def random_problems(n: int, seed: int, fast_fraction: float = 0.1):
    """Seeded random problems (see the module docstring)."""
    rng = np.random.default_rng(seed)
    pose = np.column_stack([rng.uniform(0, 100, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
    v_max = rng.uniform(1.0, 3.0, n)
    omega = rng.uniform(0.05, 2.0, n)
    tau0 = rng.uniform(0, 100, (n, 2))
    speed = v_max * rng.uniform(0.0, 0.95, n)
    fast = rng.random(n) < fast_fraction
    speed[fast] = v_max[fast] * rng.uniform(1.0, 2.0, int(fast.sum()))
    ang = rng.uniform(-np.pi, np.pi, n)
    vel = np.column_stack([speed * np.cos(ang), speed * np.sin(ang)])
    return pose, v_max, omega, tau0, vel


def fmt_factor(f: float, over: bool) -> str:
    """Format a factor so that a value > 1 never prints as 1 (or below)."""
    if not over and f < 0.01:
        return f"{f:.1e}"
    for digits in range(2, 8):
        s = f"{f:.{digits}f}" if f < 10 else f"{f:.{max(0, digits - 2)}f}"
        if not over or float(s) > 1.0:
            return s
    return repr(f)


def verdict(key: str, measured: float) -> dict[str, Any]:
    """Compare a measured figure with its (maximum) target; never rounds a miss into a pass."""
    t = TARGETS[key]
    factor = measured / t["value"]
    ok = bool(measured <= t["value"])
    text = (
        f"PASS ({fmt_factor(factor, over=False)}x of target)"
        if ok
        else f"MISS: {fmt_factor(factor, over=True)}x over target"
    )
    return {"target": t, "measured": measured, "pass": ok, "factor": factor, "text": text}


def fmt_seconds(x: float) -> str:
    if x >= 1.0:
        return f"{x:.4g} s"
    if x >= 1e-3:
        return f"{x * 1e3:.4g} ms"
    if x >= 1e-7:
        return f"{x * 1e6:.4g} us"
    return f"{x:.3e} s"


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description="Time mpsensor.intercept (eq. 3.16).")
    p.add_argument("--n", type=int, default=None, help="problems (default 10000; 1000 quick)")
    p.add_argument("--repeats", type=int, default=None, help="timed repeats (15; 3 quick)")
    p.add_argument("--casadi-n", type=int, default=1000, help="problems for the casadi check")
    p.add_argument("--seed", type=int, default=12345)
    p.add_argument("--quick", action="store_true", help="smoke run")
    p.add_argument("--out", type=Path, default=None, help=f"JSON output (default {DEFAULT_OUT})")
    args = p.parse_args(argv)
    if args.n is None:
        args.n = 1000 if args.quick else 10_000
    if args.repeats is None:
        args.repeats = 3 if args.quick else 15
    if args.out is None:
        args.out = QUICK_OUT if args.quick else DEFAULT_OUT
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    prov = provenance(None if argv is None else [__file__, *argv])
    cwd = os.getcwd()
    t_start = time.perf_counter()
    n = args.n
    problems = random_problems(n, args.seed)
    pose, v_max, omega, tau0, vel = problems

    newton, st_newton = timed(lambda: intercept(*problems), args.repeats)
    per_problem = st_newton["median_s"] / n
    t0 = time.perf_counter()
    bracket = intercept(*problems, options=InterceptOptions(method="bracket"))
    bracket_s = time.perf_counter() - t0
    m = min(args.casadi_n, n)
    sub = tuple(a[:m] for a in problems)
    t0 = time.perf_counter()
    cas = intercept(*sub, options=InterceptOptions(method="casadi"))
    casadi_s = time.perf_counter() - t0
    _, st_hol = timed(lambda: intercept_holonomic(pose[:, :2], v_max, tau0, vel), args.repeats)

    s_newton = np.array([str(s) for s in newton.status])
    s_bracket = np.array([str(s) for s in bracket.status])
    s_cas = np.array([str(s) for s in cas.status])
    both = newton.ok & bracket.ok
    dt = np.abs(newton.time[both] - bracket.time[both])
    max_dt = float(dt.max()) if dt.size else 0.0
    both_c = newton.ok[:m] & cas.ok
    dt_c = np.abs(newton.time[:m][both_c] - cas.time[both_c])
    max_dt_c = float(dt_c.max()) if dt_c.size else 0.0
    jumps = int((newton.ok & ~newton.exact_root).sum())
    max_residual = float(np.nanmax(newton.residual[newton.exact_root]))
    counts = dict(Counter(s_newton.tolist()))

    verdicts = {
        "newton_time_per_problem": verdict("newton_time_per_problem", per_problem),
        "max_abs_dt_newton_vs_bracket": verdict("max_abs_dt_newton_vs_bracket", max_dt),
    }
    w = 44
    table = [
        f"{'figure':<{w}} {'target':>12} {'measured':>12}  verdict",
        "-" * (w + 50),
        f"{'newton, time per problem (median)':<{w}} {'<= 20 us':>12} "
        f"{fmt_seconds(per_problem):>12}  {verdicts['newton_time_per_problem']['text']}",
        f"{'max |t_newton - t_bracket|':<{w}} {'<= 1e-7 s':>12} "
        f"{max_dt:>12.3e}  {verdicts['max_abs_dt_newton_vs_bracket']['text']}",
        f"{'newton, whole batch (median)':<{w}} {'(info)':>12} "
        f"{fmt_seconds(st_newton['median_s']):>12}  "
        f"min {fmt_seconds(st_newton['min_s'])}, IQR {fmt_seconds(st_newton['iqr_s'])}",
        f"{'bracket reference, whole batch (1 run)':<{w}} {'(info)':>12} "
        f"{fmt_seconds(bracket_s):>12}  {bracket_s / n * 1e6:.1f} us per problem",
        f"{f'casadi, {m} problems (1 run)':<{w}} {'(info)':>12} "
        f"{fmt_seconds(casadi_s):>12}  max |dt| vs newton {max_dt_c:.3e} s",
        f"{'holonomic closed form, per problem':<{w}} {'(info)':>12} "
        f"{fmt_seconds(st_hol['median_s'] / n):>12}",
    ]
    checks = [
        f"statuses newton: {counts}",
        f"statuses equal newton/bracket: {bool((s_newton == s_bracket).all())}, "
        f"newton/casadi: {bool((s_newton[:m] == s_cas).all())}",
        f"exact_root equal newton/bracket: {bool((newton.exact_root == bracket.exact_root).all())}",
        f"C2 jumps (earliest feasible time, exact_root=False): {jumps}",
        f"max residual of exact roots: {max_residual:.3e} m",
    ]
    n_miss = sum(not v["pass"] for v in verdicts.values())
    reproduce = f"cd {shlex.quote(cwd)} && {prov['command']}"
    note = (
        "Note: the machine may be loaded (other jobs share its CPUs); timings are medians "
        "of repeats after a warm-up, and a rerun can differ."
    )
    print()
    print(f"mpsensor.intercept on {n} random problems (seed {args.seed})")
    print("\n".join(table))
    print()
    print("Checks:")
    for c in checks:
        print("  " + c)
    print()
    print(note)
    print(
        f"{len(verdicts) - n_miss} of {len(verdicts)} targets met, {n_miss} missed "
        f"(run took {time.perf_counter() - t_start:.1f} s)"
    )
    result = {
        "benchmark": "mpsensor.intercept",
        "provenance": finish(prov),
        "quick": args.quick,
        "note": note,
        "problems": {
            "n": n,
            "seed": args.seed,
            "distribution": "pursuer, target uniform in [0,100]^2 m; heading uniform; "
            "v_max U[1,3] m/s; omega_max U[0.05,2] rad/s; target speed U[0,0.95] v_max "
            "(90 %) or U[1,2] v_max (10 %), direction uniform",
        },
        "targets": TARGETS,
        "verdicts": verdicts,
        "newton": {**st_newton, "time_per_problem_s": per_problem, "status_counts": counts},
        "bracket": {"wall_time_s": bracket_s, "max_abs_dt_vs_newton_s": max_dt},
        "casadi": {"n": m, "wall_time_s": casadi_s, "max_abs_dt_vs_newton_s": max_dt_c},
        "holonomic_closed_form": st_hol,
        "c2_jumps": jumps,
        "max_residual_exact_roots_m": max_residual,
        "table": table,
        "checks": checks,
        "n_missed": n_miss,
    }
    out = args.out if args.out.is_absolute() else Path(cwd) / args.out
    write_json(out, result)
    print(f"JSON written to {out}")
    print(f"Reproduce with: {reproduce}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
