"""Benchmark of the planning core: decomposition, rewards, A* (issue 4).

The paper's sec. 4 (Pentium 4, 3.06 GHz): a detection-mode deployment for
N = 50, k = 3, r = 5 km, L = 100 km took 0.797 s; pursuit A* took
0.078-0.235 s on 340 nodes / 338 arcs and 1.672-60.125 s on 9,590 nodes /
32,687 arcs.  Measured here, side by side in one run (medians of repeats):

1. detection round on problems/large.toml (N = 50, k = 3, r = 5 km, L = 100 km,
   two hypothesized tracks): decomposition, rewards of all cells
   (coverage_gain), and plan_detection (rewards + A* + waypoints); target
   <= 100 ms for decomposition + plan_detection;
2. the reward step against evaluating P_S^k from scratch for every
   observation cell (sweep, and the paper's cone union), target >= 100x;
3. pursuit A* on random obstacle workspaces of ~340 and ~9,600 cells;
   target <= 20 ms on the ~9,600-node graph;
4. (issue 23) the decomposition of the same random fields, today's slab
   method against the sweep-line method, side by side: times, cells, arcs,
   free area (1e-9 relative), reachability of 1,000 random point pairs, and
   the pursuit path lengths (within 1 %); target <= 1 s and >= 20x on the
   1,400-obstacle field.

Run: ``python benchmarks/planning.py`` (``--quick`` for a smoke run;
``--decomposition`` for part 4 alone; ``--exact`` to compare the exact
pursuit paths there too: agreement, length, paths leaving C_free, time;
``--fields 1400 --field-seed 1300 --pair-seed 1301`` for a hold-out field).
The JSON carries ``_bench.provenance()``.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import networkx as nx
import numpy as np
import shapely

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _bench import finish, provenance  # noqa: E402

from mpsensor.channel import cell_rewards, plan_detection, plan_pursuit_path  # noqa: E402
from mpsensor.coverage import CoverageProblem, CoverageSettings, track_coverage  # noqa: E402
from mpsensor.decomposition import decompose  # noqa: E402
from mpsensor.io import load_scenario  # noqa: E402
from mpsensor.scenario import Obstacle, Platform, Workspace  # noqa: E402


def timed(fn, repeats):
    fn()  # warm-up
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), min(ts), out


def chords(scenario, count):
    side = scenario.workspace.side
    square = shapely.box(0, 0, side, side)
    out = []
    for t in scenario.targets[:count]:
        far = t.position(t.t0 + 4 * side / t.speed)
        seg = shapely.LineString([t.entry_point, far]).intersection(square)
        out.append(np.asarray(seg.coords)[[0, -1]])
    return out


def random_workspace(n, side=100_000.0, seed=0):
    """n non-overlapping random convex obstacles (3-6 vertices)."""
    rng = np.random.default_rng(seed)
    square = shapely.box(0, 0, side, side)
    obs, tries = [], 0
    size = side / (3 * math.sqrt(n) + 5)
    while len(obs) < n and tries < 50 * n:
        tries += 1
        c = rng.uniform(0.03 * side, 0.97 * side, 2)
        m = int(rng.integers(3, 7))
        a = np.sort(rng.uniform(0, 2 * np.pi, m))
        rad = rng.uniform(0.2, 1.0, m) * size
        poly = shapely.Polygon(c + np.c_[rad * np.cos(a), rad * np.sin(a)]).convex_hull
        if poly.area <= 0 or not square.contains(poly):
            continue
        if any(poly.buffer(side * 0.002).intersects(o) for o in obs):
            continue
        obs.append(poly)
    return Workspace(side, [Obstacle(np.asarray(p.exterior.coords)[:-1]) for p in obs])


def _valid(dec, wps):
    """Whether a path lies in C_free grown by the package's 1e-9 perimeter."""
    pad = 1e-9 * max(1.0, dec.configuration_space.length)
    free = dec.__dict__.get("_bench_free")
    if free is None:
        free = dec.free_space.buffer(pad)
        shapely.prepare(free)
        object.__setattr__(dec, "_bench_free", free)
    return bool(free.covers(shapely.LineString(wps)))


def _paths(decs, pairs, exact):
    """Lengths (decs x pairs), invalid count, seconds per plan."""
    lengths, invalid, ts = [], 0, []
    for d in decs:
        row = []
        for a, b in pairs:
            t = time.perf_counter()
            r = plan_pursuit_path(d, a, b, exact=exact)
            ts.append(time.perf_counter() - t)
            row.append(r.length)
            invalid += not _valid(d, r.waypoints)
        lengths.append(row)
    return np.array(lengths), invalid, ts


def _agreement(lengths, prefix=""):
    rel = np.abs(lengths[1:] / lengths[0] - 1.0) if lengths.shape[1] else np.zeros((1, 0))
    return {
        f"{prefix}path_rel_diff_median": float(np.median(rel)) if rel.size else 0.0,
        f"{prefix}path_rel_diff_max": float(rel.max()) if rel.size else 0.0,
        f"{prefix}paths_over_1pct": int((rel > 0.01).sum()),
        f"{prefix}path_length_ratio_median": float(np.median(lengths[1:] / lengths[0]))
        if rel.size
        else 1.0,
    }


def reachability_and_paths(decs, side, n_pairs, n_paths, seed=2, exact=False):
    """Compare decompositions on random point pairs of S.

    Reachable = both points in C_free (located) and in one connected component.
    Path lengths (pursuit waypoints) are compared on the first ``n_paths``
    pairs reachable in all; with ``exact`` also the exact paths
    (``plan_pursuit_path(..., exact=True)``): their agreement, their length
    against the default's, the paths of each leaving C_free, time per plan.
    """
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0.0, side, (n_pairs, 2, 2))
    answers = []
    for d in decs:
        comp = np.full(d.graph.number_of_nodes(), -1)
        for k, cc in enumerate(nx.connected_components(d.graph)):
            comp[list(cc)] = k
        a, b = d.locate(pts[:, 0]), d.locate(pts[:, 1])
        ok = (a >= 0) & (b >= 0)
        answers.append(ok & (comp[np.maximum(a, 0)] == comp[np.maximum(b, 0)]))
    same = np.all([ans == answers[0] for ans in answers], axis=0)
    both = np.flatnonzero(np.all(answers, axis=0))[:n_paths]
    lengths, invalid, ts = _paths(decs, pts[both], False)
    out = {
        "pairs": n_pairs,
        "reachable": int(answers[0].sum()),
        "same_answer": int(same.sum()),
        "paths_compared": len(both),
        **_agreement(lengths),
    }
    if exact:
        ex, ex_invalid, ex_ts = _paths(decs, pts[both], True)
        ratio = ex / lengths
        out.update(_agreement(ex, "exact_"))
        out |= {
            "invalid_default": invalid,
            "invalid_exact": ex_invalid,
            "plans_checked": int(lengths.size),
            "exact_to_default_median": float(np.median(ratio)),
            "exact_to_default_p10": float(np.percentile(ratio, 10)),
            "exact_to_default_max": float(ratio.max()),
            "exact_longer_than_default": int((ratio > 1 + 1e-9).sum()),
            "ms_per_plan_default_median": 1e3 * statistics.median(ts),
            "ms_per_plan_exact_median": 1e3 * statistics.median(ex_ts),
            "ms_per_plan_default_p90": 1e3 * float(np.percentile(ts, 90)),
            "ms_per_plan_exact_p90": 1e3 * float(np.percentile(ex_ts, 90)),
        }
    return out


def compare_decompositions(n_obs, reps, n_pairs, n_paths, exact=False, seeds=(0, 2)):
    """Part 4: slab vs sweep on one random field, side by side.

    ``seeds``: of the field (``random_workspace``) and of the point pairs.
    """
    ws = random_workspace(n_obs, seed=seeds[0])
    plat = Platform.square(10.0)
    out = {"obstacles": len(ws.obstacles), "field_seed": seeds[0], "pair_seed": seeds[1]}
    decs = []
    for method, r in (("slab", 1 if n_obs > 500 else reps), ("sweep", reps)):
        ts = []
        for _ in range(r):
            t = time.perf_counter()
            d = decompose(ws, plat, 5000.0, method=method)
            ts.append(time.perf_counter() - t)
        g = d.graph
        out[method] = {
            "median_s": statistics.median(ts),
            "times_s": ts,
            "nodes": g.number_of_nodes(),
            "arcs": g.number_of_edges(),
            "arcs_per_node": g.number_of_edges() / g.number_of_nodes(),
            "area": float(sum(a for _, a in g.nodes(data="area"))),
            "components": nx.number_connected_components(g),
        }
        decs.append(d)
    a0 = out["slab"]["area"]
    out["area_rel_diff"] = abs(out["sweep"]["area"] - a0) / a0
    out["free_space_area_rel_diff"] = abs(out["sweep"]["area"] - decs[0].free_space.area) / a0
    out["speedup"] = out["slab"]["median_s"] / out["sweep"]["median_s"]
    out["agreement"] = reachability_and_paths(
        decs, ws.side, n_pairs, n_paths, seed=seeds[1], exact=exact
    )
    return out


def part4(quick, reps, n_pairs, n_paths, exact=False, fields=None, seeds=(0, 2)):
    """Print and return part 4 (slab vs sweep decomposition) on the fields of
    ``fields`` obstacles (default 50 and 1,400; ``quick``: 50 and 300)."""
    res = {}
    print(
        f"{'field':<16} {'slab s':>9} {'sweep s':>9} {'speed-up':>9} {'nodes':>13} "
        f"{'arcs/node':>11} {'area diff':>10} {'reach same':>11} {'path diff med/max':>18}"
    )
    for n_obs in fields or ((50, 300) if quick else (50, 1400)):
        r = compare_decompositions(n_obs, reps, n_pairs, n_paths, exact, seeds)
        res[f"{n_obs} obstacles"] = r
        a, sl, sw = r["agreement"], r["slab"], r["sweep"]
        print(
            f"{n_obs:>5} obstacles {sl['median_s']:>9.3f} {sw['median_s']:>9.3f} "
            f"{r['speedup']:>8.1f}x {sl['nodes']:>6}/{sw['nodes']:<6} "
            f"{sl['arcs_per_node']:>5.2f}/{sw['arcs_per_node']:<5.2f} {r['area_rel_diff']:>10.1e} "
            f"{a['same_answer']:>5}/{a['pairs']:<5} "
            f"{a['path_rel_diff_median']:>8.2%}/{a['path_rel_diff_max']:.2%}"
        )
        print(f"   {a['paths_over_1pct']} of {a['paths_compared']} pursuit paths off by > 1 %")
        if exact:
            print(
                f"   exact: {a['exact_paths_over_1pct']} of {a['paths_compared']} off by > 1 %"
                f" (max {a['exact_path_rel_diff_max']:.2%}); leaving C_free: default "
                f"{a['invalid_default']}, exact {a['invalid_exact']} of {a['plans_checked']}; "
                f"exact/default length median {a['exact_to_default_median']:.4f}, p10 "
                f"{a['exact_to_default_p10']:.4f}, max {a['exact_to_default_max']:.4f}; "
                f"ms/plan median default {a['ms_per_plan_default_median']:.1f}, exact "
                f"{a['ms_per_plan_exact_median']:.1f} (p90 {a['ms_per_plan_default_p90']:.0f}"
                f" / {a['ms_per_plan_exact_p90']:.0f})"
            )
        if n_obs >= 1400:
            ok = sw["median_s"] <= 1.0 and r["speedup"] >= 20
            print(f"   target <= 1 s and >= 20x: {'PASS' if ok else 'MISS'}")
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="few repeats, smaller graphs")
    ap.add_argument("--repeats", type=int, default=None)
    ap.add_argument("--out", default=None)
    ap.add_argument("--decomposition", action="store_true", help="part 4 alone")
    ap.add_argument("--pairs", type=int, default=1000, help="point pairs of part 4")
    ap.add_argument("--paths", type=int, default=200, help="path lengths compared in part 4")
    ap.add_argument(
        "--exact",
        action="store_true",
        help="part 4 also compares plan_pursuit_path(..., exact=True)",
    )
    ap.add_argument(
        "--fields", type=int, nargs="+", default=None, help="obstacle counts of part 4's fields"
    )
    ap.add_argument(
        "--field-seed", type=int, default=0, help="seed of part 4's fields (hold-out: not 0)"
    )
    ap.add_argument("--pair-seed", type=int, default=2, help="seed of part 4's point pairs")
    args = ap.parse_args(argv)
    prov = provenance(None if argv is None else [__file__, *argv])
    reps = args.repeats or (3 if args.quick else 15)
    if args.decomposition:
        return _main_part4(args, reps, prov)
    out = Path(
        args.out
        or ROOT
        / "benchmarks"
        / "results"
        / ("planning_quick.json" if args.quick else "planning.json")
    )
    rows, results = [], {}

    # 1. detection round on large.toml
    sc = load_scenario(ROOT / "problems" / "large.toml")
    side, k, step = sc.workspace.side, sc.k, sc.boundary_step
    sensor = 44  # an interior sensor
    plat, radius = sc.sensors[sensor].platform, sc.radii[sensor]
    tracks = chords(sc, 2)
    settings = CoverageSettings(step)
    problem = CoverageProblem(side, sc.radii, k, settings)
    t_dec, _, dec = timed(lambda: decompose(sc.workspace, plat, radius, tracks), reps)
    n_cells, n_arcs = dec.graph.number_of_nodes(), dec.graph.number_of_edges()
    obs = dec.observation_cells()
    t_rew, _, _ = timed(
        lambda: cell_rewards(dec, problem, sc.positions, sensor),
        reps,
    )
    t_plan, _, plan = timed(
        lambda: plan_detection(dec, problem, sc.positions, sensor),
        reps,
    )
    t_round = t_dec + t_plan
    rows.append(
        (
            "1 decomposition (large.toml, 2 tracks)",
            t_dec,
            None,
            f"{n_cells} cells, {len(obs)} observation, {n_arcs} arcs",
        )
    )
    rows.append(("1 rewards of all cells (coverage_gain)", t_rew, None, f"{n_cells} cells"))
    rows.append(("1 plan_detection (rewards + A* + waypoints)", t_plan, None, plan.message))
    rows.append(("1 detection round: decompose + plan", t_round, 0.100, "paper: 0.797 s"))

    # 2. reward step vs from scratch per observation cell
    def scratch(method):
        vals = []
        for c in obs:
            moved = sc.positions.copy()
            moved[sensor] = dec.graph.nodes[c]["centroid"]
            vals.append(
                track_coverage(
                    moved, sc.radii, side, k, coverage=CoverageSettings(step), method=method
                )
            )
        return vals

    t_scratch, _, _ = timed(lambda: scratch("sweep"), max(1, reps // 3))
    n_cu = len(obs) if not args.quick else min(2, len(obs))
    t0 = time.perf_counter()
    for c in obs[:n_cu]:
        moved = sc.positions.copy()
        moved[sensor] = dec.graph.nodes[c]["centroid"]
        track_coverage(
            moved, sc.radii, side, k, coverage=CoverageSettings(step), method="cone_union"
        )
    t_cu = (time.perf_counter() - t0) * len(obs) / max(n_cu, 1)
    ratio_sweep = t_scratch / t_rew
    ratio_cu = t_cu / t_rew
    rows.append(
        (
            "2 from scratch, sweep, per observation cell",
            t_scratch,
            None,
            f"{len(obs)} cells; reward step {ratio_sweep:.1f}x faster",
        )
    )
    rows.append(
        (
            "2 from scratch, cone union (App. D), per cell",
            t_cu,
            None,
            f"reward step {ratio_cu:.0f}x faster"
            + ("" if n_cu == len(obs) else f" (timed {n_cu} cells, scaled)"),
        )
    )

    # 3. pursuit A*
    pursuit = {}
    results_many: dict = {}
    sizes = [("~340 nodes", 50), ("~9,600 nodes", 300 if args.quick else 1400)]
    for label, n_obs in sizes:
        ws = random_workspace(n_obs)
        t0 = time.perf_counter()
        d = decompose(ws, Platform.square(10.0), 5000.0)
        t_build = time.perf_counter() - t0
        g = d.graph
        rng = np.random.default_rng(1)
        pts = rng.uniform(0, side, (400, 2))
        pts = pts[d.locate(pts) >= 0]
        pairs = [(pts[i], pts[i + 1]) for i in range(0, min(len(pts) - 1, 2 * reps * 2), 2)]
        t_astar, t_full, lens = [], [], []
        xs, ys = d.centroids.T.tolist()

        def heuristic(u, v, xs=xs, ys=ys):
            return math.hypot(xs[u] - xs[v], ys[u] - ys[v])

        for a, b in pairs:
            c0, cf = (int(c) for c in d.locate(np.array([a, b])))
            if not nx.has_path(g, c0, cf):
                continue
            t = time.perf_counter()
            nx.astar_path(g, c0, cf, weight="distance", heuristic=heuristic)
            t_astar.append(time.perf_counter() - t)
            t = time.perf_counter()
            res = plan_pursuit_path(d, a, b)
            t_full.append(time.perf_counter() - t)
            lens.append(len(res.cells))
        pursuit[label] = {
            "obstacles": len(ws.obstacles),
            "nodes": g.number_of_nodes(),
            "arcs": g.number_of_edges(),
            "decomposition_s": t_build,
            "astar_median_s": statistics.median(t_astar),
            "astar_max_s": max(t_astar),
            "plan_pursuit_path_median_s": statistics.median(t_full),
            "channel_cells_median": statistics.median(lens),
            "pairs": len(t_astar),
        }
        if "340" in label:  # reward of every cell vs from scratch, many cells
            t_g, _, _ = timed(
                lambda d=d: cell_rewards(
                    d,
                    CoverageProblem(side, sc.radii, k, CoverageSettings(step)),
                    sc.positions,
                    sensor,
                ),
                reps,
            )

            def scratch_all(d=d):
                for c in range(d.graph.number_of_nodes()):
                    moved = sc.positions.copy()
                    moved[sensor] = d.graph.nodes[c]["centroid"]
                    track_coverage(moved, sc.radii, side, k, coverage=CoverageSettings(step))

            t_s, _, _ = timed(scratch_all, 1)
            many = {
                "cells": g.number_of_nodes(),
                "rewards_s": t_g,
                "scratch_s": t_s,
                "ratio": t_s / t_g,
            }
            results_many.update(many)
            rows.append(
                (
                    f"2 rewards of all {g.number_of_nodes()} cells (340-node workspace)",
                    t_g,
                    None,
                    f"from scratch {t_s * 1e3:.0f} ms",
                )
            )
            rows.append(
                (f"2 reward step speed-up, {g.number_of_nodes()} cells", t_s / t_g, 100, "ratio")
            )
        target = 0.020 if "9,600" in label else None
        rows.append(
            (
                f"3 A* ({g.number_of_nodes()} nodes, {g.number_of_edges()} arcs)",
                statistics.median(t_astar),
                target,
                f"max {max(t_astar) * 1e3:.1f} ms; decomposition {t_build:.2f} s; "
                f"with locate+waypoints {statistics.median(t_full) * 1e3:.1f} ms",
            )
        )
    rows.append(
        (
            f"2 reward step speed-up, {len(obs)} observation cells (large.toml)",
            ratio_sweep,
            100,
            "ratio",
        )
    )

    print(f"{'item':<52} {'median':>10} {'target':>10}  result / notes")
    print("-" * 110)
    verdicts = []
    for name, value, target, note in rows:
        if note == "ratio":
            ok = value >= target
            verdicts.append((name, ok, value / target))
            print(
                f"{name:<52} {value:>9.1f}x {'>= ' + str(target) + 'x':>10}  "
                f"{'PASS' if ok else f'MISS: {target / value:.1f}x short'}"
            )
            continue
        v = f"{value * 1e3:.2f} ms"
        if target is None:
            print(f"{name:<52} {v:>10} {'-':>10}  {note}")
        else:
            ok = value <= target
            verdicts.append((name, ok, value / target))
            verdict = "PASS" if ok else f"MISS: {value / target:.1f}x over"
            print(f"{name:<52} {v:>10} {f'<= {target * 1e3:g} ms':>10}  {verdict}; {note}")
    results = {
        "provenance": finish(prov),
        "detection_round": {
            "decompose_s": t_dec,
            "rewards_s": t_rew,
            "plan_s": t_plan,
            "round_s": t_round,
            "cells": n_cells,
            "observation_cells": len(obs),
            "arcs": n_arcs,
            "target_s": 0.1,
        },
        "reward_vs_scratch": {
            "sweep_scratch_s": t_scratch,
            "cone_union_scratch_s": t_cu,
            "rewards_s": t_rew,
            "ratio_sweep": ratio_sweep,
            "ratio_cone_union": ratio_cu,
            "target_ratio": 100,
        },
        "pursuit": pursuit,
        "verdicts": [{"item": n, "pass": ok, "ratio_to_target": r} for n, ok, r in verdicts],
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2))
    print(f"\nJSON written to {out}")
    print("Reproduce with: python benchmarks/planning.py" + (" --quick" if args.quick else ""))


def _main_part4(args, reps, prov):
    load = prov["load_at_start"]
    if load:
        print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} (2 cores; not quiet)")
    seeds = (args.field_seed, args.pair_seed)
    res = part4(args.quick, min(reps, 5), args.pairs, args.paths, args.exact, args.fields, seeds)
    out = Path(
        args.out
        or ROOT / "benchmarks" / "results" / f"decomposition{'_quick' if args.quick else ''}.json"
    )
    doc = {"provenance": finish(prov), "fields": res}
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(doc, indent=2))
    print(f"JSON written to {out}")


if __name__ == "__main__":
    main()
