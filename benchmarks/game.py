"""Game benchmark (issue 6): wall time of whole detection-pursuit games.

Runs, in one process:

1. ``problems/scenario2.toml`` (the paper's Table 5.1 game, calibrated) with
   the file's configuration (dt = 0.05 s, the faithful policy, the exact
   controller): wall time against simulated time up to the last capture
   (``final_rearrangement`` off), target at least 20x faster than real time
   (one untimed warm-up run, then the median of ``--repeats`` runs), and
   whether every row of Table 5.1 matches;
2. the same game with ``controller = "mpc"`` (the tracking MPC in the
   loop), side by side: real-time factor (target >= 20x), both targets
   captured, MPC steps, status counts, fallbacks and tracking error;
3. both again with the file's final rearrangement (Fig. 5.7): the game goes
   on to the next coverage interval and the network moves for area
   coverage; real-time factor over the whole simulated time;
4. the game preceded by the initial placement (``--placement``, default
   ``ipopt``, k = k_partial), for the share of the placement module;
5. ``problems/large.toml`` (L = 100 km, N = 50, M = 10) with a time limit of
   ``--large-t-max`` = 6000 s of simulated time and dt = 5 s: wall time,
   target <= 60 s, and whether the game terminated within the limit (the
   targets enter one by one until t = 5400 s, so it cannot: within 6000 s
   each is detected once, on entry);
6. the same with ``--large-full-t-max`` = 30000 s, long enough for the game
   to end: wall time (target <= 60 s) and end time.

For each run, the share of the wall time spent in each module, measured by
the simulator with ``time.perf_counter`` around the calls
(``SimulationResult.summary.module_time``): placement, decomposition,
rewards and A* (``plan_detection``), interception and pursuit paths
(``plan_interception``), trajectory generation, track fitting; the rest is
the simulator itself (events, integration, bookkeeping).

Prints a table with PASS/MISS and the factor to the target, writes
``benchmarks/results/game.json``.

Run: ``python benchmarks/game.py`` (``--quick``: no placement run, large
game with t_max = 1000 s, one repeat, results in ``game_quick.json``).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

from _bench import finish, provenance

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mpsensor.io import load_scenario, write_json  # noqa: E402
from mpsensor.sim import MODULES, GameConfig, compare_events, simulate  # noqa: E402


def run(path: Path, config: GameConfig | None, repeats: int, **overrides) -> dict:
    scenario = load_scenario(path)
    config = GameConfig.from_scenario(scenario, **overrides) if config is None else config
    walls = []
    result = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = simulate(scenario, config)
        walls.append(time.perf_counter() - t0)
    assert result is not None
    wall = statistics.median(walls)
    s = result.summary
    module_time = {k: float(s.module_time[k]) for k in MODULES}
    share = {k: v / s.wall_time for k, v in module_time.items()}
    share["simulator"] = max(0.0, 1.0 - sum(share.values()))
    table = compare_events(result.events) if scenario.name == "scenario2" else None
    return {
        "scenario": str(path.relative_to(ROOT)),
        "config": {
            "dt": config.dt,
            "t_max": config.t_max,
            "placement": config.placement,
            "seed": config.seed,
            "policy": str(config.policy),
            "controller": str(config.controller),
            "final_rearrangement": config.final_rearrangement,
        },
        "wall_time": wall,
        "wall_times": walls,
        "end_time": float(result.end_time),
        "simulated_time": float(s.simulated_time),
        "speedup": float(s.simulated_time) / wall,
        "control": s.control.to_dict(),
        "table_5_1": None if table is None else table.verdict(),
        "table_5_1_all_match": None if table is None else table.all_match,
        "terminated": bool(result.terminated),
        "captures": s.captures,
        "detections": s.detections,
        "escapes": s.escapes,
        "events": len(result.events),
        "steps": s.steps,
        "module_time": module_time,
        "module_share": share,
        "placement": None if s.placement is None else s.placement.to_dict(),
        "event_table": result.event_table(),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smoke run")
    ap.add_argument("--repeats", type=int, default=3, help="timed runs of Scenario 2 (3)")
    ap.add_argument("--placement", default="ipopt", help="placement method of run 2 (ipopt)")
    ap.add_argument("--large-t-max", type=float, default=None, help="s (6000; 1000 quick)")
    ap.add_argument("--large-full-t-max", type=float, default=30000.0, help="s (30000)")
    ap.add_argument("--large-dt", type=float, default=5.0, help="s (5)")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    prov = provenance(None if argv is None else [__file__, *argv])
    large_t_max = args.large_t_max or (1000.0 if args.quick else 6000.0)
    out = args.out or ROOT / "benchmarks" / "results" / (
        "game_quick.json" if args.quick else "game.json"
    )
    s2 = ROOT / "problems" / "scenario2.toml"
    sc2 = load_scenario(s2)
    for ctl in ("exact", "mpc"):  # warm-up: imports, caches, the MPC's NLP
        simulate(sc2, GameConfig.from_scenario(sc2, controller=ctl))
    repeats = 1 if args.quick else args.repeats
    runs = {}
    for ctl in ("exact", "mpc"):
        runs[f"scenario2_{ctl}"] = run(s2, None, repeats, controller=ctl, final_rearrangement=False)
        runs[f"scenario2_{ctl}_rearranged"] = run(s2, None, repeats, controller=ctl)
    if not args.quick:
        runs["scenario2_placement"] = run(
            s2, None, 1, placement=args.placement, final_rearrangement=False
        )
    large_cfg = GameConfig(dt=args.large_dt, t_max=large_t_max)
    large = ROOT / "problems" / "large.toml"
    runs["large"] = run(large, large_cfg, 1)
    if not args.quick:
        full_cfg = GameConfig(dt=args.large_dt, t_max=args.large_full_t_max)
        runs["large_full"] = run(large, full_cfg, 1)

    checks = []
    for key, what in (
        ("scenario2_exact", "scenario2, exact: simulated / wall time"),
        ("scenario2_mpc", "scenario2, MPC: simulated / wall time"),
        ("scenario2_exact_rearranged", "scenario2 + rearrangement, exact: sim / wall"),
        ("scenario2_mpc_rearranged", "scenario2 + rearrangement, MPC: sim / wall"),
    ):
        r = runs[key]
        checks.append(
            {
                "item": what,
                "value": r["speedup"],
                "target": ">= 20",
                "pass": r["speedup"] >= 20,
                "factor": r["speedup"] / 20,
            }
        )
    for key in ("scenario2_exact", "scenario2_mpc"):
        r = runs[key]
        checks.append(
            {
                "item": f"{key}: Table 5.1 rows matching, captures",
                "value": float(r["captures"]),
                "target": "12/12, 2",
                "pass": bool(r["table_5_1_all_match"]) and r["captures"] == 2,
                "factor": 1.0 if r["table_5_1_all_match"] else 0.0,
            }
        )
    checks += [
        {
            "item": f"large: wall time (t_max {large_t_max:g} s, dt {args.large_dt:g} s)",
            "value": runs["large"]["wall_time"],
            "target": "<= 60 s",
            "pass": runs["large"]["wall_time"] <= 60,
            "factor": 60 / runs["large"]["wall_time"],
        },
    ]
    if "large_full" in runs:
        full = runs["large_full"]
        checks.append(
            {
                "item": f"large: wall time (t_max {args.large_full_t_max:g} s, dt "
                f"{args.large_dt:g} s)",
                "value": full["wall_time"],
                "target": "<= 60 s",
                "pass": full["wall_time"] <= 60,
                "factor": 60 / full["wall_time"],
            }
        )
    print(runs["scenario2_exact"]["event_table"])
    print(runs["scenario2_exact"]["table_5_1"])
    print()
    print(f"{'check':58s} {'value':>10s} {'target':>8s} {'factor':>8s}  result")
    for c in checks:
        print(
            f"{c['item']:58s} {c['value']:10.3f} {c['target']:>8s} {c['factor']:7.2f}x"
            f"  {'PASS' if c['pass'] else 'MISS'}"
        )
    print()
    names = [*MODULES, "simulator"]
    print(
        f"{'run':22s} {'wall s':>8s} {'sim s':>8s} {'term':>5s} "
        + " ".join(f"{n[:12]:>12s}" for n in names)
    )
    for key, r in runs.items():
        shares = " ".join(f"{100 * r['module_share'][n]:11.1f}%" for n in names)
        print(
            f"{key:22s} {r['wall_time']:8.3f} {r['simulated_time']:8.1f} "
            f"{str(r['terminated']):>5s} {shares}"
        )
    print()
    for key in ("scenario2_mpc", "scenario2_mpc_rearranged"):
        c = runs[key]["control"]
        counts = ", ".join(f"{k} {v}" for k, v in sorted(c["status_counts"].items()))
        print(
            f"{key}: {c['steps']} MPC steps every {c['period']:g} s ({counts}), "
            f"{c['fallbacks']} fallbacks, tracking error rms {c['tracking_rms']:.4f} m, "
            f"max {c['tracking_max']:.4f} m, MPC solve time {c['solve_time']:.3f} s"
        )
    print()
    for key in ("large", "large_full"):
        if key in runs:
            r = runs[key]
            print(
                f"{key}: t_max {r['config']['t_max']:g} s, terminated={r['terminated']}, "
                f"end time {r['simulated_time']:.1f} s, captures {r['captures']}/10, "
                f"detections {r['detections']}, escapes {r['escapes']}"
            )
    data = {
        "benchmark": "game",
        "provenance": finish(prov),
        "checks": checks,
        "runs": {
            k: {kk: vv for kk, vv in r.items() if kk != "event_table"} for k, r in runs.items()
        },
        "scenario2_event_table": runs["scenario2_exact"]["event_table"],
    }
    write_json(out, data)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
