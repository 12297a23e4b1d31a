"""``mpsensor sweep``: a grid of random games, one JSON Lines record each."""

from __future__ import annotations

import argparse
import logging
import math
import sys
import time
from typing import Any

from mpsensor._validation import fail
from mpsensor.cli._common import EXIT_INTERRUPTED, EXIT_NEGATIVE, PathKind, flag_names
from mpsensor.errors import InvalidArgumentError

log = logging.getLogger("mpsensor")

__all__ = ["register", "run"]


def _connect(args: argparse.Namespace) -> Any:
    """The Dask client of ``--scheduler`` (errors name the flag they are about)."""
    from mpsensor.sweep import connect_dask

    try:
        return connect_dask(args.scheduler, timeout=args.connect_timeout)
    except InvalidArgumentError as exc:
        problem = exc.problems[0]
        if problem.path == "timeout":
            fail("--connect-timeout", problem.rule, args.connect_timeout)
        fail("--scheduler", problem.rule, args.scheduler)


def _check_timeout(value: float) -> None:
    """``--connect-timeout``: in (0, MAX_CONNECT_TIMEOUT] s, whether or not it is used."""
    from mpsensor.sweep.remote import MAX_CONNECT_TIMEOUT

    if not (math.isfinite(value) and 0 < value <= MAX_CONNECT_TIMEOUT):
        fail("--connect-timeout", f"must be in (0, {MAX_CONNECT_TIMEOUT:g}] seconds", value)


def run(args: argparse.Namespace) -> int:
    """Play every game of the spec (resuming ``--out``) and print a summary.

    Exit status: 0; 3 when every game of the sweep failed; 130 after Ctrl-C
    (the records written so far are kept; the same command resumes).
    """
    from mpsensor.sweep import load_sweep_spec, run_sweep

    _check_timeout(args.connect_timeout)  # also without --scheduler: no flag is ignored
    spec = load_sweep_spec(args.spec)
    executor = None
    client = None
    if args.scheduler == "local-dask":
        executor = "dask"
    elif args.scheduler:
        executor = client = _connect(args)
    if args.quarantine:
        _quarantine(args.out)
    already = 0 if args.no_resume else _recorded(args.out, spec)
    t0 = time.perf_counter()
    try:
        with flag_names({"out": "--out", "workers": "--workers"}):
            records = run_sweep(
                spec,
                executor=executor,
                out=args.out,
                resume=not args.no_resume,
                workers=args.workers,
                progress=not args.quiet,
            )
    except KeyboardInterrupt:
        print(
            f"mpsensor sweep: interrupted; the records written so far are in {args.out}"
            " (the same command resumes)",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    finally:
        if client is not None:
            client.close()
    elapsed = time.perf_counter() - t0
    errors = sum(r["error"] is not None for r in records)
    done = sum(bool(r["terminated"]) for r in records)
    in_scope = sum(bool(r.get("premise")) for r in records)  # the archive key
    print(f"sweep     {spec.name or args.spec}: {len(records)} games ({spec.n_games} in the grid)")
    played = len(records) - already
    print(
        f"resumed   {already} already recorded in {args.out}, {played} played"
        if already
        else f"played    {played}"
    )
    not_ended = len(records) - done - errors
    print(
        f"ended     {done} terminated, {not_ended} not terminated by t_max, {errors} errors; "
        f"{in_scope} in scope (targets stay in S, layout totally covers)"
    )
    print(f"time      {elapsed:.1f} s")
    print(f"records   {args.out}")
    if records and errors == len(records):
        print(f"mpsensor sweep: error: every game failed ({errors} of {errors})", file=sys.stderr)
        return EXIT_NEGATIVE
    return 0


def _recorded(out: str, spec: Any) -> int:
    """How many games of ``spec`` the records file ``out`` already holds (0 if
    it does not exist or does not read: :func:`run_sweep` then says why)."""
    import warnings
    from pathlib import Path

    from mpsensor.sweep import read_record_dicts

    if not Path(out).is_file():
        return 0
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # run_sweep warns about a torn line
            found = {r["game_id"] for r in read_record_dicts(out, name="--out")}
    except (InvalidArgumentError, OSError):
        return 0
    return len(found & {g.game_id for g in spec.games()})


def _quarantine(out: str) -> None:
    """``--quarantine``: move the records file's bad lines to ``<out>.bad``."""
    from pathlib import Path

    from mpsensor.sweep import quarantine_records

    if not Path(out).is_file():
        return
    moved = quarantine_records(out)
    if moved.lines:
        numbers = ", ".join(map(str, moved.lines[:10])) + (" ..." if len(moved.lines) > 10 else "")
        log.warning(
            "%s: %d bad line(s) moved to %s (lines %s)", out, len(moved.lines), moved.bad, numbers
        )


def register(sub: Any, common: list[argparse.ArgumentParser]) -> None:
    """Add the ``sweep`` subcommand to the subparsers ``sub``."""
    p = sub.add_parser(
        "sweep",
        parents=common,
        help="play a grid of random games, one JSON Lines record each",
        description=(
            "Play every game of a sweep spec (problems/README.md, 'Sweep spec files') on a "
            "local process pool or a Dask cluster; resumes an interrupted run. Exit status 3 "
            "when every game failed (a negative result; some failed: 0, counted)."
        ),
        epilog=(
            "example: mpsensor sweep problems/sweeps/smoke.toml --out runs/smoke.jsonl --workers 2"
        ),
    )
    p.add_example_input("spec", "sweep", "sweep spec file (TOML)")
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
        help="seconds to wait for the Dask scheduler (default 3, at most 300)",
    )
    p.add_argument("--no-resume", action="store_true", help="start a new file")
    p.add_argument(
        "--quarantine",
        action="store_true",
        help="move the lines of --out that are not valid records to <out>.bad, then resume",
    )
    p.set_defaults(func=run)
