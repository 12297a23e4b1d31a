"""``mpsensor sweep``: a grid of random games, one JSON Lines record each."""

from __future__ import annotations

import argparse
import time
from typing import Any

from mpsensor._validation import fail
from mpsensor.cli._common import PathKind
from mpsensor.errors import InvalidArgumentError

__all__ = ["register", "run"]


def run(args: argparse.Namespace) -> int:
    """Play every game of the spec (resuming ``--out``) and print a summary."""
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
    in_scope = sum(bool(r.get("premise")) for r in records)  # the archive key
    print(f"sweep     {spec.name or args.spec}: {len(records)} games ({spec.n_games} in the grid)")
    print(
        f"ended     {done} terminated, {errors} errors, {in_scope} in scope "
        "(targets stay in S, layout totally covers)"
    )
    print(f"time      {elapsed:.1f} s")
    print(f"records   {args.out}")
    return 0


def register(sub: Any, common: list[argparse.ArgumentParser]) -> None:
    """Add the ``sweep`` subcommand to the subparsers ``sub``."""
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
        help="seconds to wait for the Dask scheduler (default 3)",
    )
    p.add_argument("--no-resume", action="store_true", help="start a new file")
    p.set_defaults(func=run)
