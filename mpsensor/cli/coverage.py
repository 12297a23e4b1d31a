"""``mpsensor coverage``: the track coverage P_S^k of a scenario's sensors (sec. 3.1)."""

from __future__ import annotations

import argparse
import warnings
from typing import Any

from mpsensor.cli._common import PathKind, flag_names, log, print_rows
from mpsensor.coverage import CoverageMethod
from mpsensor.scenario.settings import CoverageModel, TrackGeometry

__all__ = ["register", "run"]


#: Argument of :func:`mpsensor.coverage.coverage_report` -> flag of ``mpsensor coverage``.
_COVERAGE_FLAGS = {
    "k": "--k",
    "boundary_step": "--step",
    "model": "--model",
    "geometry": "--geometry",
    "method": "--method",
}


def run(args: argparse.Namespace) -> int:
    """Print P_S^k of the scenario's sensors (and write it as JSON with ``--json``)."""
    from mpsensor.coverage import LIMIT, coverage_report
    from mpsensor.io import load_scenario, to_jsonable, write_json

    scenario = load_scenario(args.scenario)
    overrides = {}
    if args.limit:
        overrides["boundary_step"] = LIMIT
    elif args.step is not None:  # --step 0 is an error, not "the file's step"
        overrides["boundary_step"] = args.step
    given = {
        "k": args.k is not None,
        "boundary_step": bool(overrides),
        "model": args.model is not None,
        "geometry": args.geometry is not None,
        "method": args.method is not None,
    }
    # a rule broken by a flag's value names the flag; by the file's, the file's key
    with flag_names({key: flag for key, flag in _COVERAGE_FLAGS.items() if given[key]}):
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
    kp = scenario.k_partial
    partial = None
    if args.k is None and kp != report.k and kp <= scenario.n_sensors:
        # the k that `mpsensor place` maximizes by default (its --k defaults to k_partial);
        # the same scenario and settings as above: its warnings were shown there, once
        with flag_names(_COVERAGE_FLAGS), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            partial = coverage_report(
                scenario, kp, model=args.model, geometry=args.geometry, method=args.method,
                **overrides,
            )  # fmt: skip
        note = "(k_partial: what place maximizes without --k)"
        rows.insert(3, (f"P_S^{kp}", f"{partial.value:.12f}  {note}"))
    print_rows(rows)
    if args.json:
        fields = to_jsonable(report)
        record = {"scenario": fields.pop("scenario"), "file": str(args.scenario), **fields}
        if partial is not None:  # printed beside P_S^k: written too
            record["k_partial"] = {"k": kp, "value": partial.value}
        write_json(args.json, record)
        log.info("wrote %s", args.json)
    return 0


def register(sub: Any, common: list[argparse.ArgumentParser]) -> None:
    """Add the ``coverage`` subcommand to the subparsers ``sub``."""
    p = sub.add_parser(
        "coverage",
        parents=common,
        help="track coverage P_S^k of a scenario's sensors (sec. 3.1)",
        description="Probability that a straight track is detected by at least k sensors.",
        epilog="example: mpsensor coverage problems/scenario2.toml --k 2 --step 0.05",
    )
    p.add_scenario("scenario file (TOML, see problems/README.md)")
    p.add_argument("--k", type=int, help="required detections (default: the scenario's k)")
    step = p.add_mutually_exclusive_group()
    step.add_argument("--step", type=float, help="boundary step db in metres (default: scenario)")
    step.add_argument("--limit", action="store_true", help="the db -> 0 limit (quadrature)")
    p.add_argument("--model", choices=[m.value for m in CoverageModel], help="track model")
    p.add_argument("--geometry", choices=[m.value for m in TrackGeometry], help="track geometry")
    p.add_argument(
        "--method",
        choices=[m.value for m in CoverageMethod],
        default=CoverageMethod.SWEEP.value,
        help="evaluation method (default: sweep)",
    )
    p.add_path("--json", kind=PathKind.FILE, metavar="PATH", help="also write the result as JSON")
    p.set_defaults(func=run)
