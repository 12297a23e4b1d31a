"""The ``mpsensor`` command line (layer 6).

Subcommands::

    mpsensor coverage SCENARIO.toml   track coverage P_S^k of a scenario's sensors
    mpsensor bounds --L ... --r ...   N_min, T_u and the N_l, T_l table (Theorem 4.1)
    mpsensor place SCENARIO.toml      optimal initial placement (eq. 3.2)
    mpsensor decompose SCENARIO.toml  cells and connectivity graph (sec. 3.2)

Bad input (a scenario file that does not validate, an impossible parameter)
prints a clean message to stderr and exits with status 2; no traceback.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence

from mpsensor import __version__
from mpsensor.errors import MpsensorError

__all__ = ["main"]

EXIT_USAGE = 2


def _cmd_coverage(args: argparse.Namespace) -> int:
    from mpsensor.coverage import boundary_intercepts, track_coverage
    from mpsensor.io import load_scenario, write_json

    scenario = load_scenario(args.scenario)
    k = scenario.k if args.k is None else args.k
    if k > scenario.n_sensors:
        scenario.replace(k=k).require_k_sensors()
    settings = scenario.coverage
    model = args.model or settings.model
    geometry = args.geometry or settings.geometry
    step = None if args.limit else (args.step or settings.boundary_step)
    side = scenario.workspace.side
    t0 = time.perf_counter()
    value = track_coverage(
        scenario.positions,
        scenario.radii,
        side,
        k,
        boundary_step=step,
        model=model,
        geometry=geometry,
        method=args.method,
    )
    elapsed = time.perf_counter() - t0
    if step is None:
        step_text = "limit db -> 0 (adaptive quadrature)"
    else:
        n_b = len(boundary_intercepts(side, step).points)
        step_text = f"{step:g} m ({n_b} intercepts)"
    rows = [
        ("scenario", f"{scenario.name or '-'} ({args.scenario})"),
        ("sensors", f"{scenario.n_sensors} in a {side:g} m square"),
        (f"P_S^{k}", f"{value:.12f}"),
        ("k", str(k)),
        ("model", model),
        ("geometry", geometry),
        ("step", step_text),
        ("method", args.method),
        ("time", f"{elapsed * 1e3:.3f} ms"),
    ]
    width = max(len(a) for a, _ in rows)
    for a, b in rows:
        print(f"{a:<{width}}  {b}")
    if args.json:
        write_json(
            args.json,
            {
                "scenario": scenario.name,
                "file": str(args.scenario),
                "value": value,
                "k": k,
                "model": model,
                "geometry": geometry,
                "boundary_step": step,
                "method": args.method,
                "wall_time": elapsed,
                "n_sensors": scenario.n_sensors,
                "side": side,
            },
        )
    return 0


def _cmd_bounds(args: argparse.Namespace) -> int:
    from mpsensor import bounds

    speeds = (args.vt_min, args.vt_mean, args.vp_mean, args.vp_max)
    nmin = bounds.n_min(args.L, args.r, args.k)
    n = nmin if args.N is None else args.N
    terms = bounds.t_u_terms(args.L, args.r, args.k, args.M, n, *speeds, as_printed=args.as_printed)
    form = "as printed in the paper" if args.as_printed else "corrected (errata B1-B8)"
    print(f"Theorem 4.1, {form}")
    print(f"  L = {args.L:g} m, r = {args.r:g} m, k = {args.k}, M = {args.M}")
    print(
        f"  V_tau,min = {args.vt_min:g}, mean V_tau = {args.vt_mean:g}, "
        f"mean V_p = {args.vp_mean:g}, V_p,max = {args.vp_max:g} m/s"
    )
    print(f"N_min = {nmin}")
    note = "" if n >= nmin else "  (N < N_min: not a guarantee, the game may never end)"
    print(f"T_u(N = {n}) = {terms.total:.6g} s{note}")
    print(f"  detection     {terms.detect:.6g} s")
    print(f"  observation   {terms.observe:.6g} s")
    print(f"  first capture {terms.capture_first:.6g} s")
    print(f"  later capture {terms.capture_rest:.6g} s")
    top = bounds.ell_max(args.L, args.r)
    if top == 0:
        print("N_l, T_l: no concentric ring beyond the boundary fits (r > L/4)")
        return 0
    print(f"{'l':>4} {'N_l':>8} {'T_l (s)':>12}")
    for ell in range(1, top + 1):
        n_l = bounds.n_ell(args.L, args.r, args.k, args.M, ell, as_printed=args.as_printed)
        t_l = bounds.t_ell(args.L, args.r, ell, *speeds, k=args.k, as_printed=args.as_printed)
        print(f"{ell:>4} {n_l:>8} {t_l:>12.6g}")
    return 0


def _cmd_place(args: argparse.Namespace) -> int:
    import numpy as np

    from mpsensor.io import load_scenario, write_json
    from mpsensor.placement import METHODS, PlacementProblem, solve_placement

    scenario = load_scenario(args.scenario)
    k = scenario.k_partial if args.k is None else args.k
    if k > scenario.n_sensors:
        scenario.replace(k=k).require_k_sensors()
    sep = args.separation
    if sep is not None and sep != "disjoint":
        sep = float(sep)
    problem = PlacementProblem.from_scenario(scenario, k=k, min_separation=sep)
    methods = args.method or ["ipopt"]
    if "all" in methods:
        methods = list(METHODS)
    results = {}
    for m in methods:
        results[m] = solve_placement(problem, method=m, n_starts=args.starts, rng=args.seed)
    current = problem.objective(scenario.positions)
    print(
        f"placement of {scenario.n_sensors} sensors, {scenario.name or args.scenario}: "
        f"P_S^{k} ({problem.model}, {problem.geometry}, step {problem.boundary_step:g} m), "
        f"separation {sep if sep is not None else 'none'}"
    )
    head = f"{'method':<24} {'P_S^' + str(k):>9} {'surrogate':>9} {'status':<19} {'time (s)':>8}"
    print(head)
    print("-" * len(head))
    print(f"{'(scenario file)':<24} {current:>9.5f} {'':>9} {'':<19} {'':>8}")
    for m, r in results.items():
        print(
            f"{m:<24} {r.objective:>9.5f} {r.surrogate_objective:>9.4f} {str(r.status):<19} "
            f"{r.stats.wall_time:>8.2f}"
        )
    for m, r in results.items():
        if not r.status.ok:
            print(f"note: {m}: {r.message}")
    if args.plot:
        from mpsensor.plotting import placement_figure

        panels = {"scenario file": scenario.positions}
        panels.update({f"{m}: P = {r.objective:.4f}": r.positions for m, r in results.items()})
        platforms = [s.platform for s in scenario.sensors]
        placement_figure(
            scenario.workspace, panels, scenario.radii, platforms=platforms, path=args.plot
        )
        print(f"figure written to {args.plot}")
    if args.json:
        write_json(
            args.json,
            {
                "scenario": scenario.name,
                "k": k,
                "results": {
                    m: {
                        "positions": np.asarray(r.positions).tolist(),
                        "objective": r.objective,
                        "surrogate_objective": r.surrogate_objective,
                        "status": str(r.status),
                        "message": r.message,
                        "wall_time": r.stats.wall_time,
                        "iterations": r.stats.iterations,
                    }
                    for m, r in results.items()
                },
            },
        )
    return 0


def _cmd_decompose(args: argparse.Namespace) -> int:
    import networkx as nx
    import numpy as np
    import shapely

    from mpsensor.decomposition import decompose
    from mpsensor.io import load_scenario, write_json

    scenario = load_scenario(args.scenario)
    n = scenario.n_sensors
    if not 0 <= args.sensor < n:
        raise ValueError(f"--sensor: must be in 0..{n - 1}, got {args.sensor}")
    sensor = scenario.sensors[args.sensor]
    side = scenario.workspace.side
    tracks = []
    if args.tracks == "targets":  # the targets' true lines as hypothesized tracks
        square = shapely.box(0.0, 0.0, side, side)
        for t in scenario.targets:
            far = t.position(t.t0 + 4.0 * side / t.speed)
            chord = shapely.LineString([t.entry_point, far]).intersection(square)
            if not chord.is_empty and chord.length > 0:
                tracks.append(np.asarray(chord.coords)[[0, -1]])
    t0 = time.perf_counter()
    dec = decompose(scenario.workspace, sensor.platform, sensor.radius, tracks)
    elapsed = time.perf_counter() - t0
    g = dec.graph
    rows = [
        ("scenario", f"{scenario.name or '-'} ({args.scenario})"),
        ("sensor", f"{sensor.name} (radius {sensor.radius:g} m)"),
        ("tracks", str(len(tracks))),
        ("cells", str(g.number_of_nodes())),
        ("observation", str(len(dec.observation_cells()))),
        ("arcs", str(g.number_of_edges())),
        ("components", str(nx.number_connected_components(g))),
        ("C_free area", f"{dec.free_space.area:.6g} m^2"),
        ("time", f"{elapsed * 1e3:.2f} ms"),
    ]
    width = max(len(a) for a, _ in rows)
    for a, b in rows:
        print(f"{a:<{width}}  {b}")
    if args.plot:
        from mpsensor.plotting import decomposition_figure

        decomposition_figure(dec, scenario.workspace, path=args.plot)
        print(f"figure written to {args.plot}")
    if args.json:
        write_json(
            args.json,
            {
                "cells": [
                    {
                        "id": i,
                        "kind": d["kind"],
                        "track": sorted(d["track"]),
                        "centroid": d["centroid"],
                        "polygon": np.asarray(d["polygon"].exterior.coords)[:-1],
                    }
                    for i, d in g.nodes(data=True)
                ],
                "arcs": [
                    {"cells": [u, v], "portal": e["portal"], "distance": e["distance"]}
                    for u, v, e in g.edges(data=True)
                ],
            },
        )
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``mpsensor`` command."""
    parser = argparse.ArgumentParser(
        prog="mpsensor",
        description="Mobile sensor networks that detect and intercept moving targets.",
    )
    parser.add_argument("--version", action="version", version=f"mpsensor {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser(
        "coverage",
        help="track coverage P_S^k of a scenario's sensors (sec. 3.1)",
        description="Probability that a straight track is detected by at least k sensors.",
        epilog="example: mpsensor coverage problems/scenario2.toml --k 2 --step 0.05",
    )
    p.add_argument("scenario", help="scenario file (TOML, see problems/README.md)")
    p.add_argument("--k", type=int, help="required detections (default: the scenario's k)")
    p.add_argument("--step", type=float, help="boundary step db in metres (default: scenario)")
    p.add_argument("--limit", action="store_true", help="the db -> 0 limit (quadrature)")
    p.add_argument("--model", choices=("paper", "isotropic"), help="track model")
    p.add_argument("--geometry", choices=("ray", "chord"), help="track geometry")
    p.add_argument(
        "--method",
        choices=("sweep", "cone_union", "inclusion_exclusion"),
        default="sweep",
        help="evaluation method (default: sweep)",
    )
    p.add_argument("--json", metavar="PATH", help="also write the result as JSON")
    p.set_defaults(func=_cmd_coverage)

    p = sub.add_parser(
        "bounds",
        help="N_min, T_u and the N_l, T_l table of Theorem 4.1",
        description="Closed-form bounds of Theorem 4.1 (corrected unless --as-printed).",
        epilog=(
            "example: mpsensor bounds --L 100000 --r 5000 --k 3 --M 10 "
            "--vt-min 5 --vt-mean 7 --vp-mean 15 --vp-max 20"
        ),
    )
    p.add_argument("--L", type=float, required=True, help="side of the square, m")
    p.add_argument("--r", type=float, required=True, help="sensing radius, m")
    p.add_argument("--k", type=int, required=True, help="required detections (>= 2)")
    p.add_argument("--M", type=int, required=True, help="number of targets")
    p.add_argument("--vt-min", type=float, required=True, help="minimum target speed, m/s")
    p.add_argument("--vt-mean", type=float, required=True, help="mean target speed, m/s")
    p.add_argument("--vp-mean", type=float, required=True, help="mean pursuer speed, m/s")
    p.add_argument("--vp-max", type=float, required=True, help="maximum pursuer speed, m/s")
    p.add_argument("--N", type=int, help="number of sensors for T_u (default N_min)")
    p.add_argument("--as-printed", action="store_true", help="the paper's printed formulas")
    p.set_defaults(func=_cmd_bounds)

    p = sub.add_parser(
        "place",
        help="optimal initial placement of the sensors (eq. 3.2)",
        description="Place the scenario's sensors to maximize P_S^k (CasADi NLP or a baseline).",
        epilog=(
            "example: mpsensor place problems/scenario2.toml --method ipopt --method lloyd "
            "--separation disjoint --plot placement.png"
        ),
    )
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument(
        "--method",
        action="append",
        choices=(
            "ipopt",
            "sqp",
            "boundary",
            "lattice",
            "lloyd",
            "greedy",
            "differential_evolution",
            "all",
        ),
        help="method (repeatable; default ipopt; 'all' for every method)",
    )
    p.add_argument("--starts", type=int, default=4, help="NLP starts (default 4)")
    p.add_argument("--k", type=int, help="detections (default: the scenario's k_partial)")
    p.add_argument("--separation", help="minimum separation in metres, or 'disjoint'")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--plot", metavar="PNG", help="save a figure of the placements")
    p.add_argument("--json", metavar="PATH", help="write the results as JSON")
    p.set_defaults(func=_cmd_place)

    p = sub.add_parser(
        "decompose",
        help="cell decomposition and connectivity graph of a sensor (sec. 3.2)",
        description="Void and observation cells of C_free and their connectivity graph.",
        epilog="example: mpsensor decompose problems/scenario2.toml --sensor 1 --plot cells.png",
    )
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument("--sensor", type=int, default=0, help="sensor index (default 0)")
    p.add_argument(
        "--tracks",
        choices=("targets", "none"),
        default="targets",
        help="C-targets from the targets' lines (default) or none",
    )
    p.add_argument("--plot", metavar="PNG", help="save Figs. 3.3/3.4-style figures")
    p.add_argument("--json", metavar="PATH", help="write cells and arcs as JSON")
    p.set_defaults(func=_cmd_decompose)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``mpsensor`` console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (MpsensorError, ValueError) as exc:
        print(f"mpsensor {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
