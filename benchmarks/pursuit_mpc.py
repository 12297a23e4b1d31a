"""Benchmark of :class:`mpsensor.control.UnicycleMPC`: solve time per MPC step.

Closed-loop runs (exact unicycle, :func:`mpsensor.control.unicycle_step`) of
the tracking MPC with horizon N = 20 and dt = 0.1 s (v_max = 1 m/s,
omega_max = 2 rad/s) along a channel-like polyline reference
(:func:`mpsensor.control.trajectory_from_waypoints`, 0.8 m/s, 1.6 rad/s;
265 steps), starting 0.25 m off the reference.  Every configuration is built
and given one untimed warm-up run of 30 steps; then ``--repeats`` rounds run
every configuration once each (round robin, so that load changes hit all
configurations alike) and the figures pool the steps of all rounds.

Configurations
    * ``gn`` / ``sqp`` / ``ipopt``: the module's three solvers (the
      condensed Gauss-Newton, which hands the steps it does not solve to
      ``sqp``; ``sqpmethod`` + ``qrqp`` with exact Hessian; IPOPT with exact
      Hessian); ``gn+jit``: ``gn`` with its two functions compiled (once per
      machine, cached on disk: the build time printed is a load after the
      first run), the default of ``UnicycleMPC`` (``jit=None``);
    * ``warm``: initial guess = previous solution shifted by one step, primal
      and multipliers (the default); ``cold``: every solve starts from the
      reference window with zero multipliers;
    * scenarios: ``free`` (no corridor) and ``corridor`` (per-step
      rectangles, 4 half-planes each padded to 6, around the channel's legs),
      both with seeded process noise (sigma 5 mm, 5 mm, 0.01 rad per step:
      model error, so that no step starts at the previous optimum), and
      ``exact_model`` (no corridor, no noise);
    * ``opti_ipopt_baseline``: a plain CasADi ``Opti`` + IPOPT MPC of the same
      problem (same cost, RK4 dynamics, ``opti.solve()`` per step after
      ``set_value``/``set_initial`` from the reference), scenario ``free``.

When do-mpc is installed (an optional extra, ``pip install do-mpc``), its
peer (``benchmarks/_dompc.py``: the same model, discretization, cost, bounds
and horizon, IPOPT, do-mpc's own warm start) solves the same state and
window as ``gn+jit`` (the default), ``gn`` and ``sqp`` at every step, the
order of the four drawn at random per step (seeded; a plain rotation put the
first MPC right after do-mpc in 3 of every 4 steps; scenario ``free``, one run
per repeat; the default's control drives the loop): each one's median per-step
time ratio is compared with the target of >= 25x, and the controls must
agree.  Every configuration's table row counts its constraint violations
(``viol``: steps whose plan exceeds a control bound or, with the corridor,
a half-plane by more than ``FEASIBILITY_TOL``).

A paired run (scenario ``free``) also calls a warm and a cold MPC on the same
state and window at every step, alternating which goes first, and reports
their per-step time ratio and the largest difference of their solutions.

Times: ``step`` = wall time of one ``UnicycleMPC.step`` call (argument
packing, solve, checks; the figure compared with the target), ``solve`` =
wall time of the solver call alone (``MPCStep.solve_time``).  The target
(issue 23) is <= 0.3 ms median per step with warm starts, quiet; acados (not run here) reaches about
0.1 ms on this problem size, and the factor to it is printed.  The machine
may be loaded by other jobs (the load average is printed and recorded):
medians are robust to that, p99 values much less so.

Run from the repository root::

    /work/venv/bin/python benchmarks/pursuit_mpc.py            # ~1 min
    /work/venv/bin/python benchmarks/pursuit_mpc.py --quick    # ~15 s
"""

from __future__ import annotations

import argparse
import math
import shlex
import time
from collections import Counter
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from _bench import finish, fmt_factor, provenance

from mpsensor.control import (
    MPCWeights,
    Reference,
    UnicycleMPC,
    trajectory_from_waypoints,
    unicycle_step,
)
from mpsensor.control.records import FEASIBILITY_TOL
from mpsensor.io import write_json

DEFAULT_OUT = Path("benchmarks") / "results" / "pursuit_mpc.json"
QUICK_OUT = Path("benchmarks") / "results" / "pursuit_mpc_quick.json"

V_MAX, OMEGA_MAX, HORIZON, DT = 1.0, 2.0, 20, 0.1
V_REF, OMEGA_REF = 0.8, 1.6
WAYPOINTS = np.array([[0.5, 0.5], [6.0, 0.5], [6.0, 4.0], [2.0, 4.0], [2.0, 7.0], [8.0, 7.0]])
HALF_WIDTH = 0.5  # corridor rectangles: the legs of the channel, +- 0.5 m
X0_OFFSET = np.array([-0.1, 0.25, 0.3])
NOISE_SIGMA = np.array([0.005, 0.005, 0.01])

TARGET_MEDIAN_S = 3e-4  # issue 23 (was 2 ms)
TARGET_DOMPC_RATIO = 25.0  # issue 23: >= 25x faster than do-mpc, side by side
ACADOS_MEDIAN_S = 1e-4
PLAIN_OPTI_COLD_S = 6e-3  # the figure for a plain Opti + IPOPT MPC, cold


# --------------------------------------------------------------------------
# Formatting (as in benchmarks/coverage.py)
# --------------------------------------------------------------------------


def fmt_time(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "-"
    if seconds >= 1.0:
        return f"{seconds:.4g} s"
    return f"{seconds * 1e3:.3g} ms"


def verdict(measured: float, target: float) -> dict[str, Any]:
    """``measured <= target``; never rounds a miss into a pass."""
    factor = measured / target
    ok = measured <= target
    text = (
        f"PASS ({fmt_factor(factor, over=False)}x of target)"
        if ok
        else f"MISS: {fmt_factor(factor, over=True)}x over target"
    )
    return {"target_s": target, "measured_s": measured, "pass": ok, "factor": factor, "text": text}


def stats(times: list[float] | np.ndarray) -> dict[str, float]:
    t = np.asarray(times, dtype=float)
    return {
        "n": int(len(t)),
        "median_s": float(np.median(t)),
        "p99_s": float(np.percentile(t, 99)),
        "mean_s": float(np.mean(t)),
        "min_s": float(np.min(t)),
        "max_s": float(np.max(t)),
    }


# --------------------------------------------------------------------------
# Scenario
# --------------------------------------------------------------------------


def reference() -> Reference:
    return trajectory_from_waypoints(WAYPOINTS, V_REF, OMEGA_REF, dt=DT)


def corridor_rectangles() -> list[tuple[np.ndarray, np.ndarray]]:
    """One axis-aligned rectangle (A p <= b) around each leg of the channel."""
    a = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    rects = []
    for p, q in zip(WAYPOINTS[:-1], WAYPOINTS[1:], strict=True):
        lo = np.minimum(p, q) - HALF_WIDTH
        hi = np.maximum(p, q) + HALF_WIDTH
        rects.append((a, np.array([hi[0], -lo[0], hi[1], -lo[1]])))
    return rects


def corridor_for(window: np.ndarray, rects) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per predicted step: the latest rectangle (along the channel) that
    contains the reference point, never going back."""
    out, leg = [], 0
    for p in window[1:, :2]:
        for j in range(len(rects) - 1, leg - 1, -1):
            a, b = rects[j]
            if np.all(a @ p <= b + 1e-12):
                leg = j
                break
        out.append(rects[leg])
    return out


def closed_loop(
    mpc: UnicycleMPC, ref: Reference, steps: int, seed: int, corridor: bool, noise: bool
):
    rng = np.random.default_rng(seed)
    sigma = NOISE_SIGMA if noise else np.zeros(3)
    rects = corridor_rectangles() if corridor else None
    mpc.reset()
    x = ref.states[0] + X0_OFFSET
    step_t, solve_t, iters, statuses, errors, excess = [], [], [], [], [], []
    lo, hi = np.array([0.0, -OMEGA_MAX]), np.array([V_MAX, OMEGA_MAX])
    for j in range(steps):
        t = j * DT
        window = ref.window(t, HORIZON, DT)
        spec = corridor_for(window, rects) if corridor else None
        t0 = time.perf_counter()
        res = mpc.step(x, window, spec)
        step_t.append(time.perf_counter() - t0)
        solve_t.append(res.solve_time)
        iters.append(res.iterations)
        statuses.append(str(res.status))
        excess.append(constraint_excess(res, spec, lo, hi))
        x = unicycle_step(x, res.control, DT) + rng.normal(0.0, sigma)
        errors.append(float(np.linalg.norm(x[:2] - ref.sample(t + DT)[:2])))
    return step_t, solve_t, iters, statuses, errors, excess


def constraint_excess(res, spec, lo, hi) -> float:
    """Largest excess of a step's plan over its constraints: control bounds
    (m/s, rad/s) and, with a corridor, every predicted position 1..N (m)."""
    u = res.planned_controls
    worst = max(float(np.max(lo - u)), float(np.max(u - hi)), 0.0)
    if spec is not None:
        for (a, b), q in zip(spec, res.predicted[1:, :2], strict=True):
            worst = max(worst, float(np.max(a @ q - b)))
    return worst


class OptiBaseline:
    """A plain CasADi Opti + IPOPT tracking MPC of the same size (RK4, same
    cost terms), solved with ``opti.solve()`` at every step."""

    def __init__(self) -> None:
        opti = ca.Opti()
        n = HORIZON
        X = opti.variable(3, n + 1)
        U = opti.variable(2, n)
        self.x0 = opti.parameter(3)
        self.ref = opti.parameter(3, n + 1)
        self.uref = opti.parameter(2, n)
        self.uprev = opti.parameter(2)
        w = MPCWeights()

        def f(x, u):
            return ca.vertcat(u[0] * ca.cos(x[2]), u[0] * ca.sin(x[2]), u[1])

        cost = 0
        opti.subject_to(X[:, 0] == self.x0)
        for k in range(n):
            x, u = X[:, k], U[:, k]
            k1 = f(x, u)
            k2 = f(x + DT / 2 * k1, u)
            k3 = f(x + DT / 2 * k2, u)
            k4 = f(x + DT * k3, u)
            opti.subject_to(X[:, k + 1] == x + DT / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
            c = w.terminal if k == n - 1 else 1.0
            e = X[:2, k + 1] - self.ref[:2, k + 1]
            cost += c * (w.position * ca.sumsqr(e))
            cost += c * w.heading * 2 * (1 - ca.cos(X[2, k + 1] - self.ref[2, k + 1]))
            last = self.uprev if k == 0 else U[:, k - 1]
            cost += w.v * (u[0] - self.uref[0, k]) ** 2 + w.omega * (u[1] - self.uref[1, k]) ** 2
            cost += w.dv * (u[0] - last[0]) ** 2 + w.domega * (u[1] - last[1]) ** 2
        opti.subject_to(opti.bounded(0, U[0, :], V_MAX))
        opti.subject_to(opti.bounded(-OMEGA_MAX, U[1, :], OMEGA_MAX))
        opti.minimize(cost)
        opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})
        self.opti, self.X, self.U = opti, X, U
        self.last = None

    def step(self, x, window):
        theta = np.unwrap(window[:, 2])
        omega = np.diff(theta) / DT
        v = np.linalg.norm(np.diff(window[:, :2], axis=0), axis=1) / (
            DT * np.sinc(omega * DT / 2 / np.pi)
        )
        uref = np.vstack([np.clip(v, 0, V_MAX), np.clip(omega, -OMEGA_MAX, OMEGA_MAX)])
        o = self.opti
        o.set_value(self.x0, x)
        o.set_value(self.ref, window.T)
        o.set_value(self.uref, uref)
        o.set_value(self.uprev, uref[:, 0] if self.last is None else self.last)
        o.set_initial(self.X, np.column_stack([x, window[1:].T]))
        o.set_initial(self.U, uref)
        t0 = time.perf_counter()
        try:
            sol = o.solve()
            u = np.asarray(sol.value(self.U))[:, 0]
            ok = True
        except RuntimeError:
            u = np.zeros(2)
            ok = False
        dt = time.perf_counter() - t0
        self.last = u
        return u, dt, ok


def paired_loop(solver: str, ref: Reference, steps: int, seed: int) -> dict[str, Any]:
    """Warm and cold MPCs solve the same problem at every step (the warm one
    drives the loop; scenario ``free``): per-step time ratios are immune to
    slow changes of the machine's load, and the solutions must agree."""
    warm = UnicycleMPC(V_MAX, OMEGA_MAX, HORIZON, DT, solver=solver, warm_start=True)
    cold = UnicycleMPC(V_MAX, OMEGA_MAX, HORIZON, DT, solver=solver, warm_start=False)
    rng = np.random.default_rng(seed)
    x = ref.states[0] + X0_OFFSET
    tw, tc, iw, ic, diff = [], [], [], [], []
    for j in range(steps):
        window = ref.window(j * DT, HORIZON, DT)
        first, second = (warm, cold) if j % 2 == 0 else (cold, warm)  # alternate the order
        t0 = time.perf_counter()
        r1 = first.step(x, window)
        t1 = time.perf_counter()
        r2 = second.step(x, window)
        t2 = time.perf_counter()
        if j % 2 == 0:
            (sw, dw), (sc, dc) = (r1, t1 - t0), (r2, t2 - t1)
        else:
            (sc, dc), (sw, dw) = (r1, t1 - t0), (r2, t2 - t1)
        tw.append(dw)
        tc.append(dc)
        iw.append(sw.iterations)
        ic.append(sc.iterations)
        diff.append(float(np.max(np.abs(sw.predicted - sc.predicted))))
        x = unicycle_step(x, sw.control, DT) + rng.normal(0.0, NOISE_SIGMA)
    ratio = np.asarray(tw) / np.asarray(tc)
    return {
        "warm_step": stats(tw),
        "cold_step": stats(tc),
        "warm_iterations_mean": float(np.mean(iw)),
        "cold_iterations_mean": float(np.mean(ic)),
        "median_time_ratio_warm_over_cold": float(np.median(ratio)),
        "max_prediction_difference_m": float(np.max(diff)),
    }


#: The MPCs timed side by side with do-mpc: (solver, jit); the first is the default
#: (``UnicycleMPC()``: gn, compiled once per machine and shape, jit=None).
DOMPC_CONFIGS = {"gn+jit": ("gn", True), "gn": ("gn", False), "sqp": ("sqp", False)}
DEFAULT = next(iter(DOMPC_CONFIGS))


def _timed(fn, *args):
    t0 = time.perf_counter()
    out = fn(*args)
    return out, time.perf_counter() - t0


def dompc_paired_loop(ref: Reference, steps: int, seed: int) -> dict[str, Any]:
    """The MPCs of :data:`DOMPC_CONFIGS` (warm) and the do-mpc peer solve the
    same state and window at every step, in a seeded random order per step
    (the default MPC's control drives the loop; scenario ``free``):
    each one's per-step time ratio to do-mpc is measured side by side, and
    the controls must agree."""
    import _dompc

    mpcs = {
        name: UnicycleMPC(V_MAX, OMEGA_MAX, HORIZON, DT, solver=solver, jit=jit)
        for name, (solver, jit) in DOMPC_CONFIGS.items()
    }
    peer = _dompc.DoMPCPeer(V_MAX, OMEGA_MAX, HORIZON, DT)
    rng = np.random.default_rng(seed)
    shuffle = np.random.default_rng([seed, 1])
    x = ref.states[0] + X0_OFFSET
    names = ["do-mpc", *mpcs]
    times: dict[str, list[float]] = {name: [] for name in names}
    diff: dict[str, list[float]] = {name: [] for name in mpcs}
    t_peer_solve, fails = [], 0
    for j in range(steps):
        window = ref.window(j * DT, HORIZON, DT)
        # a seeded random order per step: a plain rotation put the first MPC right after
        # do-mpc (whose solve evicts the caches) in 3 of every 4 steps and the last never
        order = [names[i] for i in shuffle.permutation(len(names))]
        controls = {}
        for name in order:
            if name == "do-mpc":
                (u, solve, ok), dt = _timed(peer.step, x, window)
                t_peer_solve.append(solve)
                fails += not ok
            else:
                res, dt = _timed(mpcs[name].step, x, window)
                controls[name] = res.control
            times[name].append(dt)
        for name, control in controls.items():
            diff[name].append(float(np.max(np.abs(u - control))))
        x = unicycle_step(x, controls[DEFAULT], DT) + rng.normal(0.0, NOISE_SIGMA)
    t_peer = times["do-mpc"]
    configs = {}
    for name in mpcs:
        ratio = np.asarray(t_peer) / np.asarray(times[name])
        configs[name] = {
            "mpc_step": {**stats(times[name]), "times_s": times[name]},
            "ratios": ratio.tolist(),
            "median_time_ratio_dompc_over_mpc": float(np.median(ratio)),
            "ratio_of_medians": float(np.median(t_peer) / np.median(times[name])),
            "max_control_difference": float(np.max(diff[name])),
            "median_control_difference": float(np.median(diff[name])),
        }
    return {
        "do_mpc_version": _dompc.version(),
        **configs[DEFAULT],
        "default": DEFAULT,
        "do_mpc_step": {**stats(t_peer), "times_s": t_peer},
        "do_mpc_make_step": {**stats(t_peer_solve), "times_s": t_peer_solve},
        "do_mpc_failures": fails,
        "configs": configs,
    }


def _pool_dompc(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """The side-by-side runs of several rounds, pooled (medians of all steps)."""
    out = dict(runs[0])
    peer = np.concatenate([r["do_mpc_step"]["times_s"] for r in runs])
    for key in ("do_mpc_step", "do_mpc_make_step"):
        out[key] = stats(np.concatenate([r[key]["times_s"] for r in runs]))
    out["do_mpc_failures"] = sum(r["do_mpc_failures"] for r in runs)
    configs = {}
    for name in runs[0]["configs"]:
        parts = [r["configs"][name] for r in runs]
        times = np.concatenate([c["mpc_step"]["times_s"] for c in parts])
        ratios = np.concatenate([c["ratios"] for c in parts])
        configs[name] = {
            "mpc_step": stats(times),
            "ratios": ratios.tolist(),
            "median_time_ratio_dompc_over_mpc": float(np.median(ratios)),
            "ratio_of_medians": float(np.median(peer) / np.median(times)),
            "max_control_difference": max(c["max_control_difference"] for c in parts),
            "median_control_difference": float(
                np.median([c["median_control_difference"] for c in parts])
            ),
        }
    out.update(configs[DEFAULT])
    out["configs"] = configs
    return out


def baseline_loop(ref: Reference, steps: int, seed: int):
    base = OptiBaseline()
    rng = np.random.default_rng(seed)
    x = ref.states[0] + X0_OFFSET
    times, fails = [], 0
    for j in range(steps):
        u, dt, ok = base.step(x, ref.window(j * DT, HORIZON, DT))
        times.append(dt)
        fails += not ok
        x = unicycle_step(x, np.clip(u, [0, -OMEGA_MAX], [V_MAX, OMEGA_MAX]), DT)
        x = x + rng.normal(0.0, NOISE_SIGMA)
    return times, fails


# --------------------------------------------------------------------------
# Main
# --------------------------------------------------------------------------


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeats", type=int, default=None, help="timed runs per configuration")
    p.add_argument("--steps", type=int, default=None, help="steps per run (default: reference)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--quick", action="store_true", help="one timed run of 100 steps")
    p.add_argument("--jit", action="store_true", help="also time sqp with CasADi JIT")
    p.add_argument("--no-baseline", action="store_true", help="skip the plain Opti baseline")
    p.add_argument("--no-dompc", action="store_true", help="skip the do-mpc peer")
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args(argv)
    if args.repeats is None:
        args.repeats = 1 if args.quick else 3
    if args.out is None:
        args.out = QUICK_OUT if args.quick else DEFAULT_OUT
    if args.repeats < 1:
        p.error("--repeats must be >= 1")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    prov = provenance(None if argv is None else [__file__, *argv])
    ref = reference()
    steps = args.steps or (100 if args.quick else math.ceil(ref.duration / DT))
    print(
        f"UnicycleMPC benchmark: N = {HORIZON}, dt = {DT} s, v_max = {V_MAX} m/s, "
        f"omega_max = {OMEGA_MAX} rad/s; {steps} closed-loop steps x {args.repeats} run(s)"
    )
    print(
        f"NOTE: the machine may be loaded by other jobs (load average "
        f"{prov['load_at_start']}, {prov['machine']['cpus_available']} CPUs): medians are "
        "robust to that, p99 much less."
    )

    # scenario: (corridor, process noise)
    scenarios = {"free": (False, True), "corridor": (True, True), "exact_model": (False, False)}
    configs = []
    for solver in ("sqp", "ipopt", "gn"):
        for scen in scenarios:
            for warm in (True, False):
                configs.append({"solver": solver, "warm": warm, "scenario": scen, "jit": False})
    for scen in scenarios:  # gn's compiled functions are cached on disk: built once per machine
        configs.append({"solver": "gn", "warm": True, "scenario": scen, "jit": True})
    if args.jit:
        configs.append({"solver": "sqp", "warm": True, "scenario": "free", "jit": True})

    runs: dict[str, dict[str, Any]] = {}
    for cfg in configs:
        name = (
            f"{cfg['solver']}{'+jit' if cfg['jit'] else ''} "
            f"{'warm' if cfg['warm'] else 'cold'} {cfg['scenario']}"
        )
        corridor, noise = scenarios[cfg["scenario"]]
        t0 = time.perf_counter()
        mpc = UnicycleMPC(
            V_MAX,
            OMEGA_MAX,
            HORIZON,
            DT,
            corridor_halfplanes=6 if corridor else None,
            solver=cfg["solver"],
            warm_start=cfg["warm"],
            jit=cfg["jit"],
        )
        build = time.perf_counter() - t0
        closed_loop(mpc, ref, min(steps, 30), args.seed + 1000, corridor, noise)  # warm-up
        runs[name] = {"cfg": cfg, "mpc": mpc, "build": build, "out": [[], [], [], [], [], []]}
        print(f"  built {name:26s} ({fmt_time(build)}; same-shape MPCs share the NLP)", flush=True)
    # round robin over the configurations, so that load changes hit all of them alike
    for r in range(args.repeats):
        for run in runs.values():
            corridor, noise = scenarios[run["cfg"]["scenario"]]
            out = closed_loop(run["mpc"], ref, steps, args.seed + r, corridor, noise)
            for acc, part in zip(run["out"], out, strict=True):
                acc += part
        print(f"  timed round {r + 1}/{args.repeats}", flush=True)
    results: dict[str, Any] = {}
    for name, run in runs.items():
        step_t, solve_t, iters, statuses, errors, excess = run["out"]
        corridor, noise = scenarios[run["cfg"]["scenario"]]
        results[name] = {
            **run["cfg"],
            "corridor": corridor,
            "process_noise": noise,
            "build_s": run["build"],
            "step": stats(step_t),
            "solve": stats(solve_t),
            "iterations_mean": float(np.mean(iters)),
            "statuses": dict(Counter(statuses)),
            "rms_position_error_m": float(np.sqrt(np.mean(np.square(errors)))),
            "max_constraint_excess": float(np.max(excess)),
            "constraint_violations": int(np.sum(np.asarray(excess) > FEASIBILITY_TOL)),
            "step_times_s": step_t,
        }

    paired = {}
    for solver in ("sqp", "ipopt", "gn"):
        paired[solver] = paired_loop(solver, ref, steps, args.seed)
        print(f"  ran paired warm/cold {solver}", flush=True)

    dompc = None
    if not args.no_dompc:
        import _dompc

        if _dompc.available():
            runs_d = [dompc_paired_loop(ref, steps, args.seed + r) for r in range(args.repeats)]
            dompc = runs_d[-1] if len(runs_d) == 1 else _pool_dompc(runs_d)
            print(f"  ran the do-mpc peer side by side (do-mpc {_dompc.version()})", flush=True)
        else:
            print("  do-mpc not installed: no do-mpc peer (pip install do-mpc)", flush=True)

    baseline = None
    if not args.no_baseline:
        times, fails = [], 0
        baseline_loop(ref, min(steps, 30), args.seed + 1000)
        for r in range(args.repeats):
            t, f = baseline_loop(ref, steps, args.seed + r)
            times += t
            fails += f
        baseline = {"solve": stats(times), "failures": fails, "solve_times_s": times}
        print("  ran opti_ipopt_baseline (cold, reference initial guess)", flush=True)

    print()
    header = (
        f"{'configuration':28s} {'step median':>11s} {'step p99':>9s} {'solve median':>12s} "
        f"{'iters':>6s} {'rms err':>8s} {'viol':>4s}  statuses"
    )
    print(header)
    print("-" * len(header))
    for name, r in results.items():
        print(
            f"{name:28s} {fmt_time(r['step']['median_s']):>11s} "
            f"{fmt_time(r['step']['p99_s']):>9s} {fmt_time(r['solve']['median_s']):>12s} "
            f"{r['iterations_mean']:6.2f} {r['rms_position_error_m']:7.4f}m "
            f"{r['constraint_violations']:4d}  {r['statuses']}"
        )
    if baseline:
        print(
            f"{'opti_ipopt_baseline cold':28s} {'-':>11s} {'-':>9s} "
            f"{fmt_time(baseline['solve']['median_s']):>12s} {'':>6s} {'':>8s}  "
            f"failures {baseline['failures']}"
        )

    best = results["gn+jit warm free"]  # the default (jit=None compiles gn)
    verdicts = {
        "sqp_warm_free_step_median": verdict(
            results["sqp warm free"]["step"]["median_s"], TARGET_MEDIAN_S
        ),
        "sqp_warm_corridor_step_median": verdict(
            results["sqp warm corridor"]["step"]["median_s"], TARGET_MEDIAN_S
        ),
        "ipopt_warm_free_step_median": verdict(
            results["ipopt warm free"]["step"]["median_s"], TARGET_MEDIAN_S
        ),
    }
    for name in ("gn warm free", "gn warm corridor", "gn+jit warm free", "gn+jit warm corridor"):
        key = name.replace(" ", "_").replace("+", "_") + "_step_median"
        verdicts[key] = verdict(results[name]["step"]["median_s"], TARGET_MEDIAN_S)
    print()
    print(f"{'target (median per step, warm)':40s} {'measured':>9s}  verdict")
    for key, v in verdicts.items():
        label = f"{key} <= {fmt_time(TARGET_MEDIAN_S)}"
        print(f"{label:40s} {fmt_time(v['measured_s']):>9s}  {v['text']}")
    if dompc:
        print(
            f"vs do-mpc {dompc['do_mpc_version']} (same problem, same states, side by side, "
            f"do-mpc median {fmt_time(dompc['do_mpc_step']['median_s'])} per step, "
            f"failures {dompc['do_mpc_failures']}):"
        )
        for name, cfg in dompc["configs"].items():
            ratio = cfg["median_time_ratio_dompc_over_mpc"]
            ok = ratio >= TARGET_DOMPC_RATIO
            key = "dompc_ratio" if name == DEFAULT else f"dompc_ratio_{name.replace('+', '_')}"
            verdicts[key] = {
                "target": TARGET_DOMPC_RATIO,
                "measured": ratio,
                "pass": ok,
                "text": "PASS" if ok else f"MISS: {ratio:.1f}x < {TARGET_DOMPC_RATIO:g}x",
            }
            print(
                f"  {name:7s} median {fmt_time(cfg['mpc_step']['median_s'])} per step, median "
                f"per-step ratio {ratio:.1f}x (target >= {TARGET_DOMPC_RATIO:g}x: "
                f"{verdicts[key]['text']}); controls agree to "
                f"{cfg['max_control_difference']:.1e} (max)"
            )
    acados = best["step"]["median_s"] / ACADOS_MEDIAN_S
    relation = (
        f"{fmt_factor(acados, over=True)}x slower"
        if acados > 1
        else f"{fmt_factor(1 / acados, over=False)}x faster"
    )
    print(
        f"\nvs acados (~0.1 ms, quoted, not run here): the default MPC (gn+jit warm free) is "
        f"{relation} per step."
    )
    comparisons = {"acados_factor": acados}
    if baseline:
        sp = baseline["solve"]["median_s"] / best["step"]["median_s"]
        comparisons["speedup_vs_opti_baseline"] = sp
        print(
            f"vs a plain Opti + IPOPT MPC measured here (cold, median "
            f"{fmt_time(baseline['solve']['median_s'])}; the issue quotes ~6 ms): "
            f"{fmt_factor(sp, over=False)}x faster."
        )
    print()
    for solver, pr in paired.items():
        print(
            f"paired warm vs cold ({solver}, free, same problem each step): "
            f"{pr['warm_iterations_mean']:.2f} vs {pr['cold_iterations_mean']:.2f} iterations, "
            f"median {fmt_time(pr['warm_step']['median_s'])} vs "
            f"{fmt_time(pr['cold_step']['median_s'])}, median per-step time ratio "
            f"{pr['median_time_ratio_warm_over_cold']:.3f}; solutions agree to "
            f"{pr['max_prediction_difference_m']:.1e} m"
        )
    for solver in ("sqp", "ipopt", "gn"):
        for scen in scenarios:
            w, c = results[f"{solver} warm {scen}"], results[f"{solver} cold {scen}"]
            print(
                f"warm vs cold ({solver}, {scen}): {w['iterations_mean']:.2f} vs "
                f"{c['iterations_mean']:.2f} iterations, step median "
                f"{fmt_time(w['step']['median_s'])} vs {fmt_time(c['step']['median_s'])}."
            )

    out = {
        "benchmark": "mpsensor.control.UnicycleMPC",
        "provenance": finish(prov),
        "quick": args.quick,
        "machine_note": "the machine may be loaded by other jobs; see provenance.load_at_*",
        "problem": {
            "horizon": HORIZON,
            "dt_s": DT,
            "v_max": V_MAX,
            "omega_max": OMEGA_MAX,
            "reference": "trajectory_from_waypoints(WAYPOINTS, 0.8, 1.6, dt=0.1)",
            "waypoints_m": WAYPOINTS.tolist(),
            "steps_per_run": steps,
            "repeats": args.repeats,
            "x0_offset": X0_OFFSET.tolist(),
            "noise_sigma": NOISE_SIGMA.tolist(),
            "corridor": "per-step axis-aligned rectangles around the legs, +-0.5 m, 6 rows",
        },
        "timing": (
            "step = wall time of UnicycleMPC.step (time.perf_counter); solve = MPCStep."
            "solve_time (solver call only); one untimed warm-up run of 30 steps per "
            "configuration after the build; figures pool all timed steps."
        ),
        "targets": {"median_step_warm_s": TARGET_MEDIAN_S, "acados_quoted_s": ACADOS_MEDIAN_S},
        "results": results,
        "paired_warm_cold": paired,
        "opti_ipopt_baseline": baseline,
        "do_mpc_side_by_side": dompc,
        "verdicts": verdicts,
        "comparisons": comparisons,
    }
    path = write_json(args.out, out)
    print(f"\nResults written to {path}")
    print(f"Reproduce with: cd {shlex.quote(prov['cwd'])} && {prov['command']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
