"""The ``mpsensor`` command line (layer 6).

Subcommands::

    mpsensor coverage SCENARIO.toml   track coverage P_S^k of a scenario's sensors
    mpsensor bounds --L ... --r ...   N_min, T_u and the N_l, T_l table (Theorem 4.1)
    mpsensor place SCENARIO.toml      optimal initial placement (eq. 3.2)
    mpsensor decompose SCENARIO.toml  cells and connectivity graph (sec. 3.2)
    mpsensor run SCENARIO.toml        the detection-pursuit game (sec. 5, Algorithm 1)
    mpsensor sweep SPEC.toml          many random games (JSON Lines records), local or Dask
    mpsensor report RESULTS.jsonl     tables and figures of a sweep (Theorem 4.1 benchmark)

Conventions shared by every subcommand (the machinery is written once, in
``mpsensor._cli``, for the commands added later too; the public checks are
re-exported here):

- results (tables) go to stdout; notes, warnings and progress go to stderr
  through :mod:`logging` (logger ``"mpsensor"``): ``-q/--quiet`` keeps only
  warnings and errors (and hides progress bars), ``-v/--verbose`` adds
  debugging notes (and the traceback of an error);
- bad input (an unknown option, a missing or empty input file, an output path
  that cannot be written, a scenario file that does not validate, an
  impossible parameter) prints one message naming the flag and the rule to
  stderr and exits with status 2, with no traceback; an unknown option also
  shows the subcommand's usage; an operating-system failure while running
  (a full disk) is one line and status 1;
- every path is checked before any work starts: an input file
  (:func:`check_input_file`) must be a readable, non-empty regular file; an
  output (:func:`check_output_path`) must not be a folder where a file is
  written (or a file where a folder is), must not overwrite an input, and
  its missing parent folders are created only inside the working directory;
- sensors and targets are numbered from 1 in every table printed (the
  Python API and the files it writes are 0-based).

The module is one piece beyond 600 lines: the parser of seven subcommands and
their bodies (each one parses, calls the library and prints; nothing is
computed here), kept together while the commands are edited in parallel
branches; the shared machinery is in ``mpsensor._cli``.

A new path argument is declared with ``Parser.add_path`` (``mpsensor._cli``) so that
:func:`main` checks it up front.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from typing import Any

from mpsensor import __version__
from mpsensor._cli import (
    EXIT_FAILURE,
    EXIT_USAGE,
    MAX_TOML_BYTES,
    CommandListFormatter,
    Parser,
    PathKind,
    check_input_file,
    check_output_path,
    check_paths,
    command_logging,
    common_options,
    default_run_dir,
    flag_names,
    log,
    ring_rows,
    safe_folder_name,
)
from mpsensor._validation import check_int, fail
from mpsensor.errors import InvalidArgumentError, MpsensorError, Problem

__all__ = [
    "EXIT_FAILURE",
    "EXIT_USAGE",
    "PathKind",
    "build_parser",
    "check_input_file",
    "check_output_path",
    "default_run_dir",
    "main",
    "safe_folder_name",
]


# --------------------------------------------------------------------------
# the commands


#: Argument of :func:`mpsensor.coverage.coverage_report` -> flag of ``mpsensor coverage``.
_COVERAGE_FLAGS = {
    "k": "--k",
    "boundary_step": "--step",
    "model": "--model",
    "geometry": "--geometry",
    "method": "--method",
}


def _cmd_coverage(args: argparse.Namespace) -> int:
    from mpsensor.coverage import LIMIT, coverage_report
    from mpsensor.io import load_scenario, to_jsonable, write_json

    scenario = load_scenario(args.scenario)
    overrides = {}
    if args.limit:
        overrides["boundary_step"] = LIMIT
    elif args.step is not None:  # --step 0 is an error, not "the file's step"
        overrides["boundary_step"] = args.step
    with flag_names(_COVERAGE_FLAGS):
        report = coverage_report(
            scenario,
            args.k,
            model=args.model,
            geometry=args.geometry,
            method=args.method,
            **overrides,
        )
    if report.boundary_step is LIMIT:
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
    _print_rows(rows)
    if args.json:
        fields = to_jsonable(report)
        write_json(
            args.json, {"scenario": fields.pop("scenario"), "file": str(args.scenario), **fields}
        )
        log.info("wrote %s", args.json)
    return 0


def _print_rows(rows: Sequence[tuple[str, str]]) -> None:
    width = max(len(a) for a, _ in rows)
    for a, b in rows:
        print(f"{a:<{width}}  {b}")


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

#: Default and largest number of rows of the N_l, T_l table of ``mpsensor bounds``.
BOUNDS_ROWS, MAX_BOUNDS_ROWS = 20, 10_000


def _cmd_bounds(args: argparse.Namespace) -> int:
    with flag_names(_BOUNDS_FLAGS):  # name the command-line flags, not the arguments
        return _bounds(args)


def _bounds(args: argparse.Namespace) -> int:
    from mpsensor import bounds

    rows_limit = check_int("--rows", args.rows, minimum=1, maximum=MAX_BOUNDS_ROWS)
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
    rings = []
    if top == 0:
        print("N_l, T_l: no concentric ring beyond the boundary fits (r > L/4)")
    else:
        for ell in ring_rows(top, rows_limit):
            n_l = bounds.n_ell(args.L, args.r, args.k, args.M, ell, as_printed=args.as_printed)
            t_l = bounds.t_ell(args.L, args.r, ell, speeds, k=args.k, as_printed=args.as_printed)
            rings.append({"l": ell, "n_l": n_l, "t_l": t_l})
        cells = [(str(x["l"]), str(x["n_l"]), f"{x['t_l']:.6g}") for x in rings]
        w = [max(len(head), *(len(c[i]) for c in cells)) for i, head in enumerate(("l", "N_l"))]
        print(f"{'l':>{w[0] + 2}} {'N_l':>{w[1] + 2}} {'T_l (s)':>12}")
        for a, b, c in cells:
            print(f"{a:>{w[0] + 2}} {b:>{w[1] + 2}} {c:>12}")
        if len(rings) < top:
            print(f"({len(rings)} of the {top:,} rings l = 1..{top:,}; --rows to show more)")
    if args.json:
        from mpsensor.io import write_json

        inputs = {flag.lstrip("-"): getattr(args, name) for name, flag in _BOUNDS_ARGS.items()}
        inputs["N"] = n
        record = {
            "form": "printed" if args.as_printed else "corrected",
            "inputs": inputs,
            "n_min": nmin,
            "t_u": terms._asdict(),
            "l_max": top,
            "rings": rings,
        }
        write_json(args.json, record)
        log.info("wrote %s", args.json)
    return 0


#: Namespace attribute of ``mpsensor bounds`` -> its flag (the JSON record's inputs).
_BOUNDS_ARGS = {
    "L": "--L",
    "r": "--r",
    "k": "--k",
    "M": "--M",
    "vt_min": "--vt-min",
    "vt_mean": "--vt-mean",
    "vp_mean": "--vp-mean",
    "vp_max": "--vp-max",
}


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
    quiet = args.quiet or not sys.stderr.isatty()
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
            log.warning(
                "%s: sensors %s are (nearly) stacked: eq. (3.2) counts two coincident disks as "
                "two detections; use --separation DIST or --separation disjoint (or [game] "
                "placement = { method = ..., min_separation = ... }) for spatially distributed "
                "detections",
                m,
                pairs,
            )
        if not r.status.ok:
            log.warning("%s: %s", m, r.message)
    if args.plot:
        from mpsensor.plotting import placement_figure

        panels = {"scenario file": scenario.positions}
        panels.update({f"{m}: P = {r.objective:.4f}": r.positions for m, r in results.items()})
        platforms = [s.platform for s in scenario.sensors]
        placement_figure(
            scenario.workspace, panels, scenario.radii, platforms=platforms, path=args.plot
        )
        log.info("wrote %s", args.plot)
    if args.json:
        write_json(args.json, {"scenario": scenario.name, "k": k, "results": results})
        log.info("wrote %s", args.json)
    if args.write_scenario:
        if best_m is None:
            log.error("no feasible placement: --write-scenario not written")
            return EXIT_FAILURE
        sensors = tuple(
            dataclasses.replace(s, position=(float(p[0]), float(p[1])))
            for s, p in zip(scenario.sensors, feasible[best_m].positions, strict=True)
        )
        # the sensors are placed: the written file does not place them again
        game = dataclasses.replace(scenario.game, placement=None, placement_min_separation=None)
        placed = scenario.replace(sensors=sensors, game=game)
        write_scenario(args.write_scenario, placed)
        log.info("placed scenario (%s) written to %s", best_m, args.write_scenario)
    return 0


def _cmd_decompose(args: argparse.Namespace) -> int:
    import networkx as nx

    from mpsensor.decomposition import decompose
    from mpsensor.io import load_scenario, write_json

    scenario = load_scenario(args.scenario)
    n = scenario.n_sensors
    if not 1 <= args.sensor <= n:
        fail("--sensor", f"must be in 1..{n} (sensors are numbered from 1)", args.sensor)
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
        ("sensor", f"{args.sensor}: {sensor.name} (radius {sensor.radius:g} m)"),
        ("tracks", str(len(tracks))),
        ("cells", str(g.number_of_nodes())),
        ("observation", str(len(dec.observation_cells()))),
        ("arcs", str(g.number_of_edges())),
        ("components", str(nx.number_connected_components(g))),
        ("C_free area", f"{dec.free_space.area:.6g} m^2"),
        ("time", f"{elapsed * 1e3:.2f} ms"),
    ]
    _print_rows(rows)
    if args.plot:
        from mpsensor.plotting import decomposition_figure

        decomposition_figure(dec, scenario.workspace, path=args.plot)
        log.info("wrote %s", args.plot)
    if args.json:
        write_json(args.json, dec.to_dict())
        log.info("wrote %s", args.json)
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
    # after the file is checked (exit 2 first)
    from mpsensor.sim import GameConfig, compare_events, simulate

    overrides: dict[str, Any] = {}
    for flag, field, value in (
        ("--t-max", "t_max", args.t_max),
        ("--dt", "dt", args.dt),
    ):
        if value is not None:
            if not value > 0:
                fail(flag, "must be > 0", value)
            overrides[field] = value
    for field, value in (
        ("seed", args.seed),
        ("policy", args.policy),
        ("controller", args.controller),
    ):
        if value is not None:
            overrides[field] = value
    for flag, value, low in (("--fps", args.fps, 1), ("--dpi", args.dpi, 10)):
        if value is not None and value < low:
            fail(flag, f"must be >= {low}", value)
    config = GameConfig.from_scenario(scenario)
    if overrides:
        config = dataclasses.replace(config, **overrides)
    name = scenario.name or Path(args.scenario).stem
    # the default folder is runs/<name> with the name made safe (never outside the cwd)
    out = Path(args.out) if args.out is not None else default_run_dir(scenario.name, args.scenario)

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

    s = result.summary
    if scenario.name == "scenario2":
        comparison = compare_events(result.events)
        print(comparison.format(left=f"this run (seed {config.seed}, policy {s.policy})"))
    else:
        print(result.event_table())
    if result.terminated:
        state = f"terminated at t = {result.end_time:.2f} s"
    else:
        state = f"NOT terminated at t_max = {config.t_max:g} s (end time {result.end_time:.2f} s)"
    speed = f" ({s.simulated_time / wall:.0f}x real time)" if wall > 0 else ""
    if result.terminated and s.simulated_time > result.end_time:  # only the rearrangement plays on
        speed += ", including the final rearrangement after the game"
    print(
        f"game {state}; captures {s.captures}/{scenario.n_targets}, detections "
        f"{s.detections}; simulated {s.simulated_time:.2f} s in {wall:.2f} s of wall time{speed}"
    )
    fates = ", ".join(f"target {o.target + 1} {o.fate} ({o.stage})" for o in s.outcomes)
    if fates:
        print(f"targets: {fates}")
    c = s.control
    if c.controller == "mpc":
        counts = ", ".join(f"{k} {v}" for k, v in sorted(c.status_counts.items()))
        print(
            f"MPC: {c.steps} steps every {c.period:g} s ({counts}), {c.fallbacks} fallbacks; "
            f"tracking error rms {c.tracking_rms:.3f} m, max {c.tracking_max:.3f} m"
        )

    out.mkdir(parents=True, exist_ok=True)
    written = [out / "events.csv", out / "summary.json"]
    result.to_csv(written[0])
    result.to_json(written[1])
    if not args.no_figures or args.animate:
        from mpsensor import plotting

        dpi = {} if args.dpi is None else {"dpi": args.dpi}
        if not args.no_figures:
            written += plotting.game_figures(result, out, **dpi)
        if args.animate:
            fps = {} if args.fps is None else {"fps": args.fps}
            written.append(plotting.animate_game(result, out / "game.gif", **fps, **dpi))
    print(f"wrote {len(written)} files to {out}: " + ", ".join(p.name for p in written))
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from mpsensor.sweep import connect_dask, load_sweep_spec, run_sweep

    spec = load_sweep_spec(args.spec)
    executor = None
    client = None
    if args.scheduler == "local-dask":
        executor = "dask"
    elif args.scheduler:
        try:
            client = connect_dask(args.scheduler, timeout=args.connect_timeout)
        except InvalidArgumentError as exc:
            fail("--scheduler", exc.problems[0].rule, args.scheduler)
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
    premise = sum(bool(r.get("premise")) for r in records)
    print(f"sweep     {spec.name or args.spec}: {len(records)} games ({spec.n_games} in the grid)")
    print(f"ended     {done} terminated, {errors} errors, {premise} under the premise")
    print(f"time      {elapsed:.1f} s")
    print(f"records   {args.out}")
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    import json
    from pathlib import Path

    from mpsensor.sweep import report

    worst = []
    for path in args.worst_case or ():
        try:
            data = json.loads(Path(path).read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            fail("--worst-case", f"must be a worst-case JSON file ({exc})", path)
        if isinstance(data, dict) and "worst_cases" in data:  # benchmarks/results/bounds.json
            data = data["worst_cases"]
        found = data if isinstance(data, list) else [data]
        if not all(isinstance(w, dict) and "best" in w for w in found):
            fail("--worst-case", "must hold WorstCaseResult.to_dict() records", path)
        worst += found
    rep = report(args.results, args.out, worst_cases=worst, parquet=args.parquet)
    s = rep.summary
    print(f"games     {s.games} ({s.errors} errors, {s.premise_games} under the premise)")
    width = max((len(v.claim) for v in rep.verdicts), default=0)
    for v in rep.verdicts:
        print(f"{v.claim:<{width}}  {v.verdict}")
    for path in rep.files:
        print(f"wrote {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``mpsensor`` command."""
    parser = Parser(
        prog="mpsensor",
        description="Mobile sensor networks that detect and intercept moving targets.",
        formatter_class=CommandListFormatter,
        epilog="mpsensor COMMAND --help shows the options of a command.",
    )
    parser.add_argument("--version", action="version", version=f"mpsensor {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    common = [common_options()]

    p = sub.add_parser(
        "coverage",
        parents=common,
        help="track coverage P_S^k of a scenario's sensors (sec. 3.1)",
        description="Probability that a straight track is detected by at least k sensors.",
        epilog="example: mpsensor coverage problems/scenario2.toml --k 2 --step 0.05",
    )
    p.add_path(
        "scenario",
        kind=PathKind.INPUT,
        max_bytes=MAX_TOML_BYTES,
        help="scenario file (TOML, see problems/README.md)",
    )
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
    p.add_path("--json", kind=PathKind.FILE, metavar="PATH", help="also write the result as JSON")
    p.set_defaults(func=_cmd_coverage)

    p = sub.add_parser(
        "bounds",
        parents=common,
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
    p.add_argument(
        "--rows",
        type=int,
        default=BOUNDS_ROWS,
        help=f"at most this many rows of the N_l, T_l table, spread over l = 1..floor(L/4r) "
        f"(default {BOUNDS_ROWS}, at most {MAX_BOUNDS_ROWS:,})",
    )
    p.add_path("--json", kind=PathKind.FILE, metavar="PATH", help="also write the bounds as JSON")
    p.set_defaults(func=_cmd_bounds)

    p = sub.add_parser(
        "place",
        parents=common,
        help="optimal initial placement of the sensors (eq. 3.2)",
        description="Place the scenario's sensors to maximize P_S^k (CasADi NLP or a baseline).",
        epilog=(
            "example: mpsensor place problems/scenario2.toml --method ipopt --method lloyd "
            "--separation disjoint --plot placement.png"
        ),
    )
    p.add_path(
        "scenario", kind=PathKind.INPUT, max_bytes=MAX_TOML_BYTES, help="scenario file (TOML)"
    )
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
    p.add_path(
        "--plot", kind=PathKind.FIGURE, metavar="PNG", help="save a figure of the placements"
    )
    p.add_path("--json", kind=PathKind.FILE, metavar="PATH", help="write the results as JSON")
    p.add_path(
        "--write-scenario",
        kind=PathKind.FILE,
        metavar="OUT.toml",
        help="write the scenario with its sensors at the best feasible placement (TOML, "
        "loadable by every command)",
    )
    p.set_defaults(func=_cmd_place)

    p = sub.add_parser(
        "decompose",
        parents=common,
        help="cell decomposition and connectivity graph of a sensor (sec. 3.2)",
        description="Void and observation cells of C_free and their connectivity graph.",
        epilog="example: mpsensor decompose problems/scenario2.toml --sensor 2 --plot cells.png",
    )
    p.add_path(
        "scenario", kind=PathKind.INPUT, max_bytes=MAX_TOML_BYTES, help="scenario file (TOML)"
    )
    p.add_argument("--sensor", type=int, default=1, help="sensor number, from 1 (default 1)")
    p.add_argument(
        "--tracks",
        choices=("targets", "none"),
        default="targets",
        help="C-targets from the targets' lines (default) or none",
    )
    p.add_path(
        "--plot", kind=PathKind.FIGURE, metavar="PNG", help="save a Figs. 3.3/3.4-style figure"
    )
    p.add_path("--json", kind=PathKind.FILE, metavar="PATH", help="write cells and arcs as JSON")
    p.set_defaults(func=_cmd_decompose)

    p = sub.add_parser(
        "run",
        parents=common,
        help="play the detection-pursuit game (sec. 5, Algorithm 1)",
        description=(
            "Simulate the detection-pursuit game of a scenario (Algorithm 1): print the "
            "event log (for the paper's Scenario 2, next to Table 5.1 with a verdict per row) "
            "and a summary, and write events.csv and summary.json (sensors and targets "
            "numbered from 1), figures in the style of Figs. 5.2-5.7 and optionally a GIF "
            "into --out."
        ),
        epilog="example: mpsensor run problems/scenario2.toml --out runs/scenario2 --animate",
    )
    p.add_path(
        "scenario", kind=PathKind.INPUT, max_bytes=MAX_TOML_BYTES, help="scenario file (TOML)"
    )
    p.add_path(
        "--out",
        kind=PathKind.FOLDER,
        metavar="DIR",
        help="output directory (default runs/<scenario name>)",
    )
    p.add_argument("--seed", type=int, help="random seed (default: the scenario's)")
    p.add_argument("--t-max", type=float, metavar="S", help="time limit, s (default: scenario)")
    p.add_argument("--dt", type=float, metavar="S", help="time step, s (default: scenario)")
    p.add_argument(
        "--policy",
        choices=("faithful", "reward", "static"),
        help="decision rules (default: the scenario's [game] policy, else reward)",
    )
    p.add_argument(
        "--controller",
        choices=("exact", "mpc"),
        help="path following: the reference's controls or the tracking MPC (default: scenario)",
    )
    p.add_argument("--animate", action="store_true", help="also write game.gif")
    p.add_argument("--fps", type=int, metavar="N", help="frames per second of game.gif (10)")
    p.add_argument("--dpi", type=int, metavar="N", help="resolution of the figures and the GIF")
    p.add_argument("--no-figures", action="store_true", help="do not write the PNG figures")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser(
        "sweep",
        parents=common,
        help="play a grid of random games, one JSON Lines record each",
        description=(
            "Play every game of a sweep spec (problems/README.md, 'Sweep spec files') on a "
            "local process pool or a Dask cluster; resumes an interrupted run."
        ),
        epilog=(
            "example: mpsensor sweep problems/sweeps/smoke.toml --out runs/smoke.jsonl --workers 2"
        ),
    )
    p.add_path("spec", kind=PathKind.INPUT, max_bytes=MAX_TOML_BYTES, help="sweep spec file (TOML)")
    p.add_path("--out", kind=PathKind.FILE, required=True, metavar="PATH", help="JSON Lines output")
    p.add_argument("--workers", type=int, help="worker processes (default: CPU count)")
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="Dask scheduler address, or 'local-dask' for a LocalCluster (default: local pool)",
    )
    p.add_argument(
        "--connect-timeout",
        type=float,
        default=3.0,
        metavar="S",
        help="seconds to wait for the Dask scheduler (default 3)",
    )
    p.add_argument("--no-resume", action="store_true", help="start a new file")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser(
        "report",
        parents=common,
        help="verdicts, tables and figures of a sweep (Theorem 4.1)",
        description=(
            "Check each claim of Theorem 4.1 on a sweep's records (95 % Wilson intervals, "
            "paired McNemar tests at N_min) and write report.md, report.json and PNG figures."
        ),
        epilog="example: mpsensor report runs/smoke.jsonl --out runs/smoke-report",
    )
    p.add_path("results", kind=PathKind.INPUT, help="JSON Lines records of mpsensor sweep")
    p.add_path("--out", kind=PathKind.FOLDER, required=True, metavar="DIR", help="output directory")
    p.add_argument(
        "--worst-case",
        action="append",
        metavar="JSON",
        help="worst-case searches to state too: a WorstCaseResult JSON, a list of them, or "
        "benchmarks/results/bounds.json (repeatable)",
    )
    p.add_argument(
        "--parquet",
        action="store_true",
        help="also write games.parquet and targets.parquet (pandas + pyarrow)",
    )
    p.set_defaults(func=_cmd_report)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``mpsensor`` console script; returns the exit status.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 on success, :data:`EXIT_USAGE` (2) for bad input, :data:`EXIT_FAILURE`
        (1) when the operating system fails a write; argparse exits (2) on
        an unknown option after showing the subcommand's usage.
    """
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    command = parser._subparsers._group_actions[0].choices[args.command]  # type: ignore[union-attr]
    if extra:  # the usage of the subcommand, not of mpsensor
        command.error(f"unrecognized arguments: {' '.join(extra)}")
    with command_logging(args.command, args.verbose, args.quiet):
        log.debug("mpsensor %s, Python %s", __version__, sys.version.split()[0])
        try:
            check_paths(command, args)
            return args.func(args)
        except (MpsensorError, ValueError) as exc:
            log.debug("the error's traceback", exc_info=True)
            print(f"mpsensor {args.command}: error: {exc}", file=sys.stderr)
            return EXIT_USAGE
        except OSError as exc:  # the disk, not the input: one line, status 1
            log.debug("the error's traceback", exc_info=True)
            what = f"{exc.strerror or exc}" + (f": {exc.filename!r}" if exc.filename else "")
            print(f"mpsensor {args.command}: error: {what}", file=sys.stderr)
            return EXIT_FAILURE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
