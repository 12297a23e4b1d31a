"""The ``mpsensor`` command line (layer 6).

Subcommands::

    mpsensor coverage SCENARIO.toml   track coverage P_S^k of a scenario's sensors
    mpsensor bounds --L ... --r ...   N_min, T_u and the N_l, T_l table (Theorem 4.1)
    mpsensor place SCENARIO.toml      optimal initial placement (eq. 3.2)
    mpsensor decompose SCENARIO.toml  cells and connectivity graph (sec. 3.2)
    mpsensor run SCENARIO.toml        the detection-pursuit game (sec. 5, Algorithm 1)
    mpsensor sweep SPEC.toml          many random games (JSON Lines records), local or Dask
    mpsensor report RESULTS.jsonl     tables and figures of a sweep (Theorem 4.1 benchmark)

Bad input (a scenario file that does not validate, an impossible parameter)
prints a clean message to stderr and exits with status 2; no traceback.

This module is longer than 600 lines because it is one parser and one
printer per subcommand, and the commands share its error handling.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from typing import Any

from mpsensor import __version__
from mpsensor._validation import fail
from mpsensor.errors import InvalidArgumentError, MpsensorError, Problem

__all__ = ["main"]

EXIT_USAGE = 2


def _cmd_coverage(args: argparse.Namespace) -> int:
    from mpsensor.coverage import coverage_report
    from mpsensor.io import load_scenario, to_jsonable, write_json

    scenario = load_scenario(args.scenario)
    overrides = {}
    if args.limit:
        overrides["boundary_step"] = None
    elif args.step:
        overrides["boundary_step"] = args.step
    report = coverage_report(
        scenario,
        args.k,
        model=args.model,
        geometry=args.geometry,
        method=args.method,
        **overrides,
    )
    if report.boundary_step is None:
        step_text = "limit db -> 0 (adaptive quadrature)"
    else:
        step_text = f"{report.boundary_step:g} m ({report.n_intercepts} intercepts)"
    rows = [
        ("scenario", f"{scenario.name or '-'} ({args.scenario})"),
        ("sensors", f"{report.n_sensors} in a {report.side:g} m square"),
        (f"P_S^{report.k}", f"{report.value:.12f}"),
        ("k", str(report.k)),
        ("model", str(report.model)),
        ("geometry", str(report.geometry)),
        ("step", step_text),
        ("method", str(report.method)),
        ("time", f"{report.wall_time * 1e3:.3f} ms"),
    ]
    width = max(len(a) for a, _ in rows)
    for a, b in rows:
        print(f"{a:<{width}}  {b}")
    if args.json:
        fields = to_jsonable(report)
        write_json(
            args.json, {"scenario": fields.pop("scenario"), "file": str(args.scenario), **fields}
        )
    return 0


#: Argument of :mod:`mpsensor.bounds` -> the flag of ``mpsensor bounds`` that sets it.
_BOUNDS_FLAGS = {
    "side": "--L",
    "radius": "--r",
    "k": "--k",
    "n_targets": "--M",
    "n_sensors": "--N",
    "v_target_min": "--vt-min",
    "v_target_mean": "--vt-mean",
    "v_pursuer_mean": "--vp-mean",
    "v_pursuer_max": "--vp-max",
}


def _cmd_bounds(args: argparse.Namespace) -> int:
    try:
        return _bounds(args)
    except InvalidArgumentError as exc:  # name the command-line flags, not the arguments
        problems = [
            Problem(_BOUNDS_FLAGS.get(p.path, p.path), p.value, p.rule) for p in exc.problems
        ]
        raise InvalidArgumentError(problems) from None


def _bounds(args: argparse.Namespace) -> int:
    from mpsensor import bounds

    nmin = bounds.n_min(args.L, args.r, args.k)
    n = nmin if args.N is None else args.N
    # the speeds are checked with the flags' names (a rule may name another speed)
    speeds = bounds.check_speeds(
        args.vt_min, args.vt_mean, args.vp_mean, args.vp_max, names=_BOUNDS_FLAGS
    )
    terms = bounds.t_u_terms(args.L, args.r, args.k, args.M, n, speeds, as_printed=args.as_printed)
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
        t_l = bounds.t_ell(args.L, args.r, ell, speeds, k=args.k, as_printed=args.as_printed)
        print(f"{ell:>4} {n_l:>8} {t_l:>12.6g}")
    return 0


def _writable(flag: str, path: str, write: Any) -> None:
    """Run ``write(path)``; an OS error (unwritable folder, ...) is a clean error."""
    try:
        write(path)
    except OSError as exc:
        raise InvalidArgumentError(
            Problem(flag, path, f"cannot be written ({exc.strerror or exc})")
        ) from None


def _cmd_place(args: argparse.Namespace) -> int:
    import dataclasses

    from tqdm import tqdm

    from mpsensor.io import load_scenario, write_json, write_scenario
    from mpsensor.placement import METHODS, PlacementProblem, solve_placement

    scenario = load_scenario(args.scenario)
    k = scenario.k_partial if args.k is None else args.k
    if k > scenario.n_sensors:
        scenario.replace(k=k).require_k_sensors()
    sep = args.separation
    if sep is None:  # the scenario's own [game] placement separation, if any
        sep = scenario.game.placement_min_separation
    elif sep != "disjoint":
        try:
            sep = float(sep)
        except ValueError:
            raise InvalidArgumentError(
                Problem("--separation", sep, "must be a distance in metres or 'disjoint'")
            ) from None
    problem = PlacementProblem.from_scenario(scenario, k=k, min_separation=sep)
    methods = args.method or [str(scenario.game.placement or "ipopt")]
    if "all" in methods:
        methods = list(METHODS)
    quiet = not sys.stderr.isatty()
    results = {}
    for m in methods:
        # a bar on stderr for the methods that take more than a second (tqdm's delay)
        with tqdm(
            total=1, desc=f"placing ({m})", file=sys.stderr, disable=quiet, delay=1.0, leave=False
        ) as bar:
            t_bar = time.monotonic()

            def progress(done: int, total: int, bar: Any = bar, t0: float = t_bar) -> None:
                bar.total, bar.n = total, done
                if time.monotonic() - t0 >= 1.0:  # shown only after a second
                    bar.refresh()

            results[m] = solve_placement(
                problem,
                method=m,
                n_starts=args.starts,
                constructive=not args.random_only,
                rng=args.seed,
                progress=progress,
            )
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
    feasible = {m: r for m, r in results.items() if r.feasible}
    best_m = max(feasible, key=lambda m: feasible[m].objective) if feasible else None
    if best_m is not None:
        best = feasible[best_m]
        print()
        print(f"positions ({best_m}, P_S^{k} = {best.objective:.5f}):")
        print(f"{'sensor':>6}  {'name':<12} {'radius (m)':>10} {'x (m)':>10} {'y (m)':>10}")
        for i, (s, p) in enumerate(zip(scenario.sensors, best.positions, strict=True), 1):
            print(f"{i:>6}  {s.name:<12} {s.radius:>10.4g} {p[0]:>10.4f} {p[1]:>10.4f}")
    for m, r in results.items():
        if r.stacked:
            pairs = ", ".join(f"{i + 1} and {j + 1}" for i, j in r.stacked)
            print(
                f"warning: {m}: sensors {pairs} are (nearly) stacked: eq. (3.2) counts two "
                "coincident disks as two detections; use --separation DIST or "
                "--separation disjoint (or [game] placement = { method = ..., "
                "min_separation = ... }) for spatially distributed detections"
            )
        if not r.status.ok:
            print(f"note: {m}: {r.message}")
    if args.plot:
        from mpsensor.plotting import placement_figure

        panels = {"scenario file": scenario.positions}
        panels.update({f"{m}: P = {r.objective:.4f}": r.positions for m, r in results.items()})
        platforms = [s.platform for s in scenario.sensors]
        _writable(
            "--plot",
            args.plot,
            lambda path: placement_figure(
                scenario.workspace, panels, scenario.radii, platforms=platforms, path=path
            ),
        )
        print(f"figure written to {args.plot}")
    if args.json:
        _writable(
            "--json",
            args.json,
            lambda path: write_json(path, {"scenario": scenario.name, "k": k, "results": results}),
        )
    if args.write_scenario:
        if best_m is None:
            print("error: no feasible placement: --write-scenario not written", file=sys.stderr)
            return 1
        sensors = tuple(
            dataclasses.replace(s, position=(float(p[0]), float(p[1])))
            for s, p in zip(scenario.sensors, feasible[best_m].positions, strict=True)
        )
        # the sensors are placed: the written file does not place them again
        game = dataclasses.replace(scenario.game, placement=None, placement_min_separation=None)
        placed = scenario.replace(sensors=sensors, game=game)
        _writable("--write-scenario", args.write_scenario, lambda p: write_scenario(p, placed))
        print(f"placed scenario ({best_m}) written to {args.write_scenario}")
    return 0


def _cmd_decompose(args: argparse.Namespace) -> int:
    import networkx as nx

    from mpsensor.decomposition import decompose
    from mpsensor.io import load_scenario, write_json

    scenario = load_scenario(args.scenario)
    n = scenario.n_sensors
    if not 1 <= args.sensor <= n:
        fail("--sensor", f"must be in 1..{n} (1-based)", args.sensor)
    sensor = scenario.sensors[args.sensor - 1]
    side = scenario.workspace.side
    tracks = []
    if args.tracks == "targets":  # the targets' true lines as hypothesized tracks
        chords = (t.chord(side) for t in scenario.targets)
        tracks = [c for c in chords if c is not None]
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
        write_json(args.json, dec.to_dict())
    return 0


def __getattr__(name: str) -> Any:
    # PAPER_TABLE_5_1 lives in mpsensor.sim.records; imported on first use so
    # that the command line starts without the simulator
    if name == "PAPER_TABLE_5_1":
        from mpsensor.sim.records import PAPER_TABLE_5_1

        return PAPER_TABLE_5_1
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def paper_table_5_1() -> list[str]:
    """Table 5.1 of the paper as lines of text (title, header, rule, 12 rows):
    :data:`mpsensor.sim.PAPER_TABLE_5_1` formatted by :func:`mpsensor.sim.event_table`."""
    from mpsensor.sim.records import PAPER_TABLE_5_1, event_table

    return ["Table 5.1 of the paper (Scenario 2)", *event_table(PAPER_TABLE_5_1).splitlines()]


def side_by_side(left: Sequence[str], right: Sequence[str], *, gap: str = "   |   ") -> str:
    """Two blocks of lines next to each other (the left one padded)."""
    width = max((len(x) for x in left), default=0)
    n = max(len(left), len(right))
    rows = []
    for i in range(n):
        a = left[i] if i < len(left) else ""
        b = right[i] if i < len(right) else ""
        rows.append(f"{a:<{width}}{gap}{b}".rstrip() if b else a.rstrip())
    return "\n".join(rows)


def _cmd_run(args: argparse.Namespace) -> int:
    import dataclasses
    from pathlib import Path

    from tqdm import tqdm

    from mpsensor.io import load_scenario

    scenario = load_scenario(args.scenario)
    from mpsensor.sim import GameConfig, simulate  # after the file is checked (exit 2 first)

    overrides = {}
    for flag, field, value in (
        ("--t-max", "t_max", args.t_max),
        ("--dt", "dt", args.dt),
    ):
        if value is not None:
            if not value > 0:
                fail(flag, "must be > 0", value)
            overrides[field] = value
    if args.seed is not None:
        overrides["seed"] = args.seed
    config = GameConfig.from_scenario(scenario)
    if overrides:
        config = dataclasses.replace(config, **overrides)
    name = scenario.name or Path(args.scenario).stem
    out = Path(args.out) if args.out is not None else Path("runs") / name

    quiet = args.quiet or not sys.stderr.isatty()
    bar = tqdm(
        total=float(config.t_max),
        unit="s",
        desc=f"simulating {name}",
        file=sys.stderr,
        disable=quiet,
        bar_format=(
            "{desc}: {percentage:3.0f}%|{bar}| t = {n:.2f}/{total:g} s [{elapsed}<{remaining}]"
        ),
    )

    def progress(t: float, t_max: float) -> None:
        if bar.total != t_max:
            bar.total = float(t_max)
        step = min(float(t), float(t_max)) - bar.n
        if step > 0:
            bar.update(step)

    t0 = time.perf_counter()
    try:
        result = simulate(scenario, config, progress=progress)
    finally:
        bar.close()
    wall = time.perf_counter() - t0

    table = result.event_table().rstrip("\n").splitlines()
    if scenario.name == "scenario2":
        print(side_by_side([f"this run (seed {config.seed})", *table], paper_table_5_1()))
    else:
        print("\n".join(table))
    n_det, n_cap = result.summary.detections, result.summary.captures
    if result.terminated:
        state = f"terminated at t = {result.end_time:.2f} s"
    else:
        state = f"NOT terminated at t_max = {config.t_max:g} s (end time {result.end_time:.2f} s)"
    speed = f" ({result.end_time / wall:.0f}x real time)" if wall > 0 else ""
    print(
        f"game {state}; captures {n_cap}/{scenario.n_targets}, detections {n_det}, "
        f"wall time {wall:.2f} s{speed}"
    )

    out.mkdir(parents=True, exist_ok=True)
    written = [out / "events.csv", out / "summary.json"]
    result.to_csv(written[0])
    result.to_json(written[1])
    if not args.no_figures or args.animate:
        from mpsensor import plotting

        if not args.no_figures:
            written += plotting.game_figures(result, out)
        if args.animate:
            written.append(plotting.animate_game(result, out / "game.gif"))
    print(f"wrote {len(written)} files to {out}: " + ", ".join(p.name for p in written))
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from mpsensor.sweep import load_sweep_spec, run_sweep

    spec = load_sweep_spec(args.spec)
    executor = None
    client = None
    if args.scheduler == "local-dask":
        executor = "dask"
    elif args.scheduler:
        import distributed

        client = distributed.Client(args.scheduler)
        executor = client
    t0 = time.perf_counter()
    try:
        records = run_sweep(
            spec,
            executor=executor,
            out=args.out,
            resume=not args.no_resume,
            workers=args.workers,
            progress=not args.quiet,
        )
    finally:
        if client is not None:
            client.close()
    elapsed = time.perf_counter() - t0
    errors = sum(r["error"] is not None for r in records)
    done = sum(bool(r["terminated"]) for r in records)
    print(f"sweep     {spec.name or args.spec}: {len(records)} games ({spec.n_games} in the grid)")
    print(f"ended     {done} terminated, {errors} errors")
    print(f"time      {elapsed:.1f} s")
    print(f"records   {args.out}")
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from mpsensor.sweep import report

    rep = report(args.results, args.out)
    a = rep.answers

    def f(x: float | None) -> str:
        return "-" if x is None else f"{x:.3f}"

    rows = [
        ("games", f"{a.games} ({a.errors} errors)"),
        (
            "N >= N_min terminated",
            f"{f(a.fraction_terminated_n_ge_n_min)} "
            f"({a.terminated_n_ge_n_min}/{a.games_n_ge_n_min})",
        ),
        (
            "N < N_min not terminated",
            f"{f(a.fraction_not_terminated_n_lt_n_min)} "
            f"({a.not_terminated_n_lt_n_min}/{a.games_n_lt_n_min})",
        ),
        ("max t_f/T_u corrected", f(a.max_t_f_over_t_u_corrected)),
        ("max t_f/T_u printed", f(a.max_t_f_over_t_u_printed)),
    ]
    width = max(len(x) for x, _ in rows)
    for x, y in rows:
        print(f"{x:<{width}}  {y}")
    for path in rep.files:
        print(f"wrote {path}")
    return 0


class _CommandListFormatter(argparse.HelpFormatter):
    """Help formatter that keeps each subcommand and its help on one line.

    argparse (3.11) sizes the name column without the extra indentation of
    subcommands, so a long name (``decompose``) pushes its help to the next
    line; this widens the column to fit every subcommand name, and never
    wraps a help text (the one-line summaries of the subcommands).
    """

    def _split_lines(self, text: str, width: int) -> list[str]:
        return [" ".join(text.split())]

    def add_argument(self, action: argparse.Action) -> None:
        super().add_argument(action)
        if action.help is not argparse.SUPPRESS:
            for sub in getattr(action, "_get_subactions", list)():
                width = len(self._format_action_invocation(sub)) + self._current_indent
                self._action_max_length = max(self._action_max_length, width + 2)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``mpsensor`` command."""
    parser = argparse.ArgumentParser(
        prog="mpsensor",
        description="Mobile sensor networks that detect and intercept moving targets.",
        formatter_class=_CommandListFormatter,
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
    step = p.add_mutually_exclusive_group()
    step.add_argument("--step", type=float, help="boundary step db in metres (default: scenario)")
    step.add_argument("--limit", action="store_true", help="the db -> 0 limit (quadrature)")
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
        help="method (repeatable; default: the scenario's [game] placement, else ipopt; "
        "'all' for every method)",
    )
    p.add_argument(
        "--starts",
        type=int,
        default=None,
        help="random starts of the NLP methods (default: 12 for N <= 5 down to 4 for N >= 15)",
    )
    p.add_argument(
        "--random-only",
        action="store_true",
        help="NLP methods: random starts only (no constructive baselines among the starts)",
    )
    p.add_argument("--k", type=int, help="detections (default: the scenario's k_partial)")
    p.add_argument(
        "--separation",
        help="minimum separation in metres, or 'disjoint' (default: the scenario's [game] "
        "placement min_separation, else none)",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--plot", metavar="PNG", help="save a figure of the placements")
    p.add_argument("--json", metavar="PATH", help="write the results as JSON")
    p.add_argument(
        "--write-scenario",
        metavar="OUT.toml",
        help="write the scenario with its sensors at the best feasible placement (TOML, "
        "loadable by every command)",
    )
    p.set_defaults(func=_cmd_place)

    p = sub.add_parser(
        "decompose",
        help="cell decomposition and connectivity graph of a sensor (sec. 3.2)",
        description="Void and observation cells of C_free and their connectivity graph.",
        epilog="example: mpsensor decompose problems/scenario2.toml --sensor 2 --plot cells.png",
    )
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument("--sensor", type=int, default=1, help="sensor number, 1-based (default 1)")
    p.add_argument(
        "--tracks",
        choices=("targets", "none"),
        default="targets",
        help="C-targets from the targets' lines (default) or none",
    )
    p.add_argument("--plot", metavar="PNG", help="save Figs. 3.3/3.4-style figures")
    p.add_argument("--json", metavar="PATH", help="write cells and arcs as JSON")
    p.set_defaults(func=_cmd_decompose)

    p = sub.add_parser(
        "run",
        help="play the detection-pursuit game (sec. 5, Algorithm 1)",
        description=(
            "Simulate the detection-pursuit game of a scenario (Algorithm 1): print the "
            "event log and a summary, and write events.csv, summary.json, figures in the "
            "style of Figs. 5.2-5.7 and optionally a GIF into --out."
        ),
        epilog="example: mpsensor run problems/scenario2.toml --out runs/scenario2 --animate",
    )
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument("--out", metavar="DIR", help="output directory (default runs/<scenario name>)")
    p.add_argument("--seed", type=int, help="random seed (default: the scenario's)")
    p.add_argument("--t-max", type=float, metavar="S", help="time limit, s (default: scenario)")
    p.add_argument("--dt", type=float, metavar="S", help="time step, s (default: scenario)")
    p.add_argument("--animate", action="store_true", help="also write game.gif")
    p.add_argument("--no-figures", action="store_true", help="do not write the PNG figures")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser(
        "sweep",
        help="play a grid of random games, one JSON Lines record each",
        description=(
            "Play every game of a sweep spec (problems/README.md, 'Sweep spec files') on a "
            "local process pool or a Dask cluster; resumes an interrupted run."
        ),
        epilog=(
            "example: mpsensor sweep problems/sweeps/smoke.toml --out runs/smoke.jsonl --workers 2"
        ),
    )
    p.add_argument("spec", help="sweep spec file (TOML)")
    p.add_argument("--out", required=True, metavar="PATH", help="JSON Lines output")
    p.add_argument("--workers", type=int, help="worker processes (default: CPU count)")
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="Dask scheduler address, or 'local-dask' for a LocalCluster (default: local pool)",
    )
    p.add_argument("--no-resume", action="store_true", help="start a new file")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser(
        "report",
        help="tables and figures of a sweep (N_min, T_u, T_l)",
        description="Write report.md, report.json and PNG figures of a sweep's records.",
        epilog="example: mpsensor report runs/smoke.jsonl --out runs/smoke-report",
    )
    p.add_argument("results", help="JSON Lines records of mpsensor sweep")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    p.set_defaults(func=_cmd_report)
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
