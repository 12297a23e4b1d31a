"""``mpsensor replay``: play archived games again and compare them with their records."""

from __future__ import annotations

import argparse
import re
import sys
from typing import Any

from mpsensor.cli._common import EXIT_NEGATIVE, PathKind, flag_names

__all__ = ["register", "run"]


#: A target's field in a record: ``targets[<0-based index>].<name>``.
_TARGET_FIELD = re.compile(r"targets\[(\d+)\]\.(\w+)")


def _readable_field(field: str) -> str:
    """A record field as a person reads it: targets numbered from 1, as in
    ``mpsensor run``'s summary, events.csv and figures, and the record's own
    (0-based) path after it.

    Examples
    --------
    >>> _readable_field("targets[1].t_capture")
    'target 2 t_capture (record field targets[1].t_capture)'
    >>> _readable_field("end_time")
    'end_time'
    """
    m = _TARGET_FIELD.fullmatch(field)
    if m is None:
        return field
    return f"target {int(m[1]) + 1} {m[2]} (record field {field})"


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 200 else text[:197] + "..."


def run(args: argparse.Namespace) -> int:
    """Replay the games (all, or a seeded sample); 0 when every one is identical, 3 otherwise."""
    from mpsensor._validation import fail
    from mpsensor.sweep.files import read_record_dicts
    from mpsensor.sweep.replay import replay_record, sample_records

    records = read_record_dicts(args.records, name="records")
    if not records:
        fail("records", "holds no game record", args.records)
    with flag_names({"sample": "--sample", "seed": "--seed"}):
        picked = sample_records(records, args.sample, seed=args.seed)
    different = []
    for rec in picked:
        res = replay_record(rec)
        if res.identical:
            print(f"identical  {res.game_id}")
        else:
            different.append(res)
            more = len(res.fields) - 1
            others = ", ".join(_readable_field(f) for f in res.fields[1:])
            also = f" (and {more} more: {others})" if more else ""
            print(
                f"different  {res.game_id}  {_readable_field(res.field)}: "
                f"archived {_show(res.archived)}, "
                f"replayed {_show(res.replayed)}{also}"
            )
    print(
        f"replayed   {len(picked)} of {len(records)} games: "
        f"{len(picked) - len(different)} identical, {len(different)} different"
    )
    if different:
        first = different[0]
        print(
            f"mpsensor replay: {len(different)} of {len(picked)} games differ "
            f"(first: {first.game_id}, field {_readable_field(first.field)})",
            file=sys.stderr,
        )
        return EXIT_NEGATIVE
    return 0


def register(sub: Any, common: list[argparse.ArgumentParser]) -> None:
    """Add the ``replay`` subcommand to the subparsers ``sub``."""
    p = sub.add_parser(
        "replay",
        parents=common,
        help="play archived games again and compare them with their records",
        description=(
            "Play the games of a records file again (all, or a seeded sample) from their "
            "parameters and compare each new record with the archived one field by field "
            "(floats exactly; wall_time and the provenance fields versions, "
            "mpsensor_version, commit, dirty, spec_hash not compared). A target's field is "
            "named with the target numbered from 1, as in the summary and the figures of "
            "mpsensor run, then its 0-based path in the record ('target 2 t_capture (record "
            "field targets[1].t_capture)'). Exit status 0 when "
            "every game is identical, 3 when one differs (its first differing field is "
            "printed), 2 on bad input."
        ),
        epilog=(
            "example (in a clone of the repository; gzip-compressed records are read as "
            "they are): mpsensor replay tests/data/replay_records.jsonl.gz --sample 10 --seed 1"
        ),
    )
    p.add_path("records", kind=PathKind.INPUT, help="JSON Lines records of mpsensor sweep")
    p.add_argument("--sample", type=int, metavar="N", help="replay N games drawn at random")
    p.add_argument(
        "--seed", type=int, default=0, metavar="S", help="seed of the sample (default 0)"
    )
    p.set_defaults(func=run)
