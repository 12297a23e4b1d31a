"""``mpsensor place``: the optimal initial placement of the sensors (eq. 3.2)."""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path
from typing import Any

from mpsensor._validation import check_int
from mpsensor.budget import check_differential_evolution
from mpsensor.cli._common import EXIT_NEGATIVE, PathKind, flag_names, log
from mpsensor.errors import InvalidArgumentError, Problem
from mpsensor.scenario.settings import PlacementMethod

__all__ = ["register", "run"]

#: Argument of :func:`mpsensor.placement.solve_placement` (and of the problem) -> flag.
_PLACE_FLAGS = {
    "k": "--k",
    "n_starts": "--starts",
    "min_separation": "--separation",
    "rng": "--seed",
    "seed": "--seed",
    "maxiter": "--maxiter",
}


#: The methods that construct a placement rather than optimize one (their status
#: ``optimal`` means "built"; the table prints "done").
_CONSTRUCTIONS = frozenset(
    m.value
    for m in (
        PlacementMethod.BOUNDARY,
        PlacementMethod.LATTICE,
        PlacementMethod.LLOYD,
        PlacementMethod.GREEDY,
    )
)


def run(args: argparse.Namespace) -> int:
    """Place the scenario's sensors with each method asked for, print and write the results."""
    from mpsensor.io import load_scenario, write_json
    from mpsensor.placement import METHODS, PlacementProblem

    scenario = load_scenario(args.scenario)
    k = scenario.k_partial if args.k is None else args.k
    sep = _separation(args.separation, scenario)
    # after the file is checked: errors name the flag (a value taken from the file keeps its name)
    given = {"k": args.k, "min_separation": args.separation, "maxiter": args.maxiter}
    names = {a: f for a, f in _PLACE_FLAGS.items() if given.get(a, True) is not None}
    with flag_names(names):
        if k > scenario.n_sensors:
            scenario.replace(k=k).require_k_sensors()
        problem = PlacementProblem.from_scenario(scenario, k=k, min_separation=sep)
        methods = args.method or [str(scenario.game.placement or PlacementMethod.IPOPT.value)]
        if "all" in methods:
            methods = list(METHODS)
        if PlacementMethod.DIFFERENTIAL_EVOLUTION.value in methods:  # before any method runs
            intercepts = round(4 * problem.side / problem.boundary_step)
            check_differential_evolution(problem.n_sensors, intercepts, _options(args))
        results = {m: _solve(problem, m, args) for m in methods}
    best_m = _print_results(args, scenario, problem, results, k, sep)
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
    if best_m is None:  # a result, not a failure: the statuses above say why
        skipped = "; --write-scenario not written" if args.write_scenario else ""
        log.error("no feasible placement: the status of each method above says why%s", skipped)
        return EXIT_NEGATIVE
    if args.write_scenario:
        best = results[best_m]
        _write_placed(args.write_scenario, scenario, best.positions, best.objective, best_m, k)
    return 0


def _warn_if_file_placement_better(
    current: float, violation: float, best: Any, best_m: str, k: int, writing: str | None
) -> None:
    """Warn when the scenario file's own placement (value ``current``, largest
    ``violation``) is feasible and scores higher than the best method's: the
    method asked for is what ``--write-scenario`` writes, but not silently."""
    if current <= best.objective or violation > 0.0:
        return
    log.warning(
        "the scenario file's own placement scores higher than every method "
        "(P_S^%d = %.6f vs %.6f by %s)%s",
        k,
        current,
        best.objective,
        best_m,
        f"; --write-scenario writes {best_m}'s, as asked" if writing else "",
    )


def _options(args: argparse.Namespace) -> dict[str, Any]:
    """The options of differential evolution (``--maxiter``); none for the others."""
    if args.maxiter is None:
        return {}
    return {"maxiter": check_int("--maxiter", args.maxiter, minimum=0)}


def _separation(text: str | None, scenario: Any) -> Any:
    """``--separation``: a distance, ``"disjoint"``, or the scenario's own."""
    if text is None:  # the scenario's own [game] placement separation, if any
        return scenario.game.placement_min_separation
    if text == "disjoint":
        return text
    try:
        return float(text)
    except ValueError:
        raise InvalidArgumentError(
            Problem("--separation", text, "must be a distance in metres or 'disjoint'")
        ) from None


#: The NLP methods: their progress counts the starts, then one step for the
#: refinement (the best starts at the sharpest smoothing, then refined on the
#: exact objective, :func:`mpsensor.placement.solve_placement`).
_COUNTS_STARTS = (PlacementMethod.IPOPT.value, PlacementMethod.SQP.value)
#: What the other methods' progress counts.
_UNITS = {
    PlacementMethod.GREEDY.value: "sensors",
    PlacementMethod.DIFFERENTIAL_EVOLUTION.value: "generations",
}


def _progress_label(method: str, done: int, total: int, rounds: int = 0) -> str:
    """The placement bar's description after ``progress(done, total)`` of ``method``.

    The NLP methods' ``total`` is their starts plus one step, the refinement:
    the description says which one runs (``"placing (ipopt): start 3 of 12,
    then the refinement"``, then ``"placing (ipopt): refining the best
    start"`` while the last step runs, with the ``rounds`` of exact
    evaluations it has begun once there are some (``"..., round 40"``), and
    ``"placing (ipopt): 12 starts and the refinement"`` at the end); the
    other methods' is ``"placing (<method>)"``.
    """
    if method not in _COUNTS_STARTS or total < 2:
        return f"placing ({method})"
    if done < total - 1:
        return f"placing ({method}): start {done + 1} of {total - 1}, then the refinement"
    if done == total - 1:
        text = f"placing ({method}): refining the best start"
        return f"{text}, round {rounds}" if rounds else text
    return f"placing ({method}): {total - 1} starts and the refinement"


def _solve(problem: Any, method: str, args: argparse.Namespace) -> Any:
    """One method's placement, with a progress bar on stderr after a second."""
    from mpsensor.cli._progress import progress_bar
    from mpsensor.placement import NLPSettings, solve_placement

    # a bar on stderr for the methods that take more than a second (tqdm's delay);
    # a plain line every 30 s when stderr is not a terminal
    unit = "steps" if method in _COUNTS_STARTS else _UNITS.get(method, "steps")
    desc = f"placing ({method})"
    with progress_bar(desc, 1, quiet=args.quiet, unit=unit, delay=1.0, leave=False) as bar:
        t_bar = time.monotonic()
        calls = [0]  # calls at done = total - 1: the last start's, then the refinement's

        def progress(done: int, total: int, bar: Any = bar, t0: float = t_bar) -> None:
            bar.total, bar.n = total, done
            calls[0] = calls[0] + 1 if done == total - 1 else 0
            bar.desc = _progress_label(method, done, total, max(calls[0] - 1, 0))
            if time.monotonic() - t0 >= 1.0:  # shown only after a second
                bar.refresh()

        de = method == PlacementMethod.DIFFERENTIAL_EVOLUTION.value
        extra = {"options": _options(args)} if de and args.maxiter is not None else {}
        return solve_placement(
            problem,
            method=method,
            **extra,
            n_starts=args.starts,
            nlp=NLPSettings(constructive=not args.random_only),
            rng=args.seed,
            progress=progress,
        )


def _print_results(
    args: argparse.Namespace, scenario: Any, problem: Any, results: dict[str, Any], k: int, sep: Any
) -> str | None:
    """Print the table of the methods and the best feasible positions; warn of
    stacked sensors and failed methods. Returns the best feasible method."""
    from mpsensor.placement.problem import feasibility, violation_parts

    current = problem.objective(scenario.positions)
    violation = feasibility(problem, scenario.positions)
    print(
        f"placement of {scenario.n_sensors} sensors, {scenario.name or args.scenario}: "
        f"P_S^{k} ({problem.model}, {problem.geometry}, step {problem.boundary_step:g} m), "
        f"separation {sep if sep is not None else 'none'}"
    )
    head = f"{'method':<24} {'P_S^' + str(k):>9} {'surrogate':>9} {'status':<19} {'time (s)':>8}"
    print(head)
    print("-" * len(head))
    # the file's own placement may break this problem's constraints (a platform over the
    # boundary, a separation): said in its status, as for the methods' results
    state = ""
    if violation > 0.0:  # and which constraint: the largest of each kind
        parts = violation_parts(problem, scenario.positions)
        state = f"violates {violation:.3g} m ({max(parts, key=parts.__getitem__)})"
    print(f"{'(scenario file)':<24} {current:>9.5f} {'':>9} {state:<19} {'':>8}")
    for m, r in results.items():
        # a construction (boundary, lattice, Lloyd, greedy) optimizes nothing and has no
        # surrogate: "done" and "-", not "optimal" and "nan" (the records keep the status)
        status = "done" if m in _CONSTRUCTIONS and r.status.ok else str(r.status)
        surrogate = "-" if math.isnan(r.surrogate_objective) else f"{r.surrogate_objective:.4f}"
        print(f"{m:<24} {r.objective:>9.5f} {surrogate:>9} {status:<19} {r.stats.wall_time:>8.2f}")
    feasible = {m: r for m, r in results.items() if r.feasible}
    best_m = max(feasible, key=lambda m: feasible[m].objective) if feasible else None
    if best_m is not None:
        best = feasible[best_m]
        print()
        print(f"positions ({best_m}, P_S^{k} = {best.objective:.5f}):")
        print(f"{'sensor':>6}  {'name':<12} {'radius (m)':>10} {'x (m)':>10} {'y (m)':>10}")
        for i, (s, p) in enumerate(zip(scenario.sensors, best.positions, strict=True), 1):
            print(f"{i:>6}  {s.name:<12} {s.radius:>10.4g} {p[0]:>10.4f} {p[1]:>10.4f}")
    from mpsensor.placement.problem import stacking_note  # loaded: the results came from it

    _warn_stacked(results)
    for m, r in results.items():
        if not r.status.ok:  # not "ipopt: ipopt:", nor the stacking note a second time
            text = r.message.removeprefix(f"{m}: ")
            note = stacking_note(r.stacked)
            text = text.replace(f"; {note}", "") if note else text
            log.warning("%s: %s", m, text)
    if best_m is not None:
        _warn_if_file_placement_better(
            current, violation, feasible[best_m], best_m, k, args.write_scenario
        )
    return best_m


def _warn_stacked(results: dict[str, Any]) -> None:
    """One warning for the stacked sensors of every method (one cause, one warning)."""
    stacked = [
        f"{m}: sensors {', '.join(f'{i + 1} and {j + 1}' for i, j in r.stacked)}"
        for m, r in results.items()
        if r.stacked
    ]
    if stacked:
        log.warning(
            "%s are (nearly) stacked: eq. (3.2) counts two coincident disks as two detections; "
            "use --separation DIST or --separation disjoint (or [game] placement = { method = "
            "..., min_separation = ... }) for spatially distributed detections",
            "; ".join(stacked),
        )


def _write_placed(
    path: str, scenario: Any, positions: Any, objective: float, method: str, k: int
) -> None:
    """Write the scenario with its sensors at ``positions`` (not placed again).

    The written scenario is named ``<name>_placed`` (so that ``mpsensor run``
    does not compare it with Table 5.1), its description and a comment at the
    top of the file record the method, ``k`` and the P_S^k it was placed for;
    ``mpsensor coverage`` of the file prints P_S^k_partial beside P_S^k, which
    is the value ``place`` maximized unless ``--k`` said otherwise.
    """
    import dataclasses

    from mpsensor.io import write_scenario

    sensors = tuple(
        dataclasses.replace(s, position=(float(p[0]), float(p[1])))
        for s, p in zip(scenario.sensors, positions, strict=True)
    )
    # the sensors are placed: the written file does not place them again
    game = dataclasses.replace(scenario.game, placement=None, placement_min_separation=None)
    note = f"sensors placed by mpsensor place ({method}) for P_S^{k} = {objective:.5f}"
    description = f"{scenario.description} ({note})" if scenario.description else note
    name = f"{scenario.name or 'scenario'}_placed"
    placed = scenario.replace(sensors=sensors, game=game, name=name, description=description)
    write_scenario(path, placed)
    check = f"mpsensor coverage {path}" + ("" if k == scenario.k_partial else f" --k {k}")
    text = Path(path).read_text(encoding="utf-8")
    Path(path).write_text(f"# {note}, k = {k}; check: {check}\n{text}", encoding="utf-8")
    log.info("placed scenario (%s, P_S^%d) written to %s; check with: %s", method, k, path, check)


def register(sub: Any, common: list[argparse.ArgumentParser]) -> None:
    """Add the ``place`` subcommand to the subparsers ``sub``."""
    p = sub.add_parser(
        "place",
        parents=common,
        help="optimal initial placement of the sensors (eq. 3.2)",
        description=(
            "Optimal initial placement (eq. 3.2): places the scenario's [[sensors]] (their "
            "number and radii come from the file) to maximize P_S^k, with a CasADi NLP or a "
            "baseline; to place N sensors, give the file N [[sensors]] entries. Exit status 3 "
            "when no method finds a feasible placement (a negative result: the status column "
            "says why); 2 for bad input, or differential evolution above the work budget."
        ),
        epilog=(
            "example: mpsensor place problems/scenario2.toml --method ipopt --method lloyd "
            "--separation disjoint --plot placement.png"
        ),
    )
    p.add_scenario()
    p.add_argument(
        "--method",
        action="append",
        choices=[*(m.value for m in PlacementMethod), "all"],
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
    p.add_argument(
        "--maxiter",
        type=int,
        help="generations of differential_evolution (default 200; the work budget bounds "
        "them: see MPSENSOR_WORK_BUDGET)",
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
    p.set_defaults(func=run)
