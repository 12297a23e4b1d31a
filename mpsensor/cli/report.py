"""``mpsensor report``: the verdicts, tables and figures of a sweep (Theorem 4.1)."""

from __future__ import annotations

import argparse
from typing import Any

from mpsensor._validation import fail
from mpsensor.cli._common import PathKind

__all__ = ["register", "run"]


def run(args: argparse.Namespace) -> int:
    """Check each claim of Theorem 4.1 on the records and write the report."""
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
    print(
        f"games     {s.games} ({s.errors} errors, {s.premise_games} in scope: "
        "targets stay in S, layout totally covers)"
    )
    width = max((len(v.claim) for v in rep.verdicts), default=0)
    every = {(v.claim, v.k): v for v in rep.all_games_verdicts}
    for v in rep.verdicts:
        k = "" if v.k is None else f"k={v.k}  "
        print(f"{k}{v.claim:<{width}}  {v.verdict}")
        other = every.get((f"all: {v.claim}", v.k))
        empty = v.holds is not None and v.holds.trials == 0
        if empty and other is not None and other.holds is not None and other.holds.trials:
            # nothing in scope: what report.md says of every game, not silence
            print(f"{' ' * len(k)}{'':<{width}}  all games: {other.verdict}")
    for path in rep.files:
        print(f"wrote {path}")
    return 0


def register(sub: Any, common: list[argparse.ArgumentParser]) -> None:
    """Add the ``report`` subcommand to the subparsers ``sub``."""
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
        help="also write games.parquet and targets.parquet "
        "(the parquet extra: pip install 'mpsensor[parquet]', in a clone pip install '.[parquet]')",
    )
    p.set_defaults(func=run)
