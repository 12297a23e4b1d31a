r"""Replay archived games and compare them with their records, field by field.

A record of :func:`mpsensor.sweep.run_sweep` holds every parameter of its
game (:class:`~mpsensor.sweep.params.GameParams`); :func:`replay_record`
plays the game again (:func:`~mpsensor.sweep.run.play_game`) and
:func:`compare_records` reports the first field where the new record
differs from the archived one.  Floats are compared exactly (a JSON float
round-trips exactly); ``wall_time`` and the provenance fields
(:data:`~mpsensor.sweep.provenance.PROVENANCE_FIELDS`) are not compared,
nor a field the archived line does not have (a record written before the
field existed), nor the targets' derived durations.  ``mpsensor replay`` is
the command.
"""

from __future__ import annotations

import json
import random
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from mpsensor._validation import check_int, fail
from mpsensor.sim.outcomes import STAGE_RENAMES
from mpsensor.sweep.files import dumps_record
from mpsensor.sweep.params import GameParams
from mpsensor.sweep.provenance import PROVENANCE_FIELDS
from mpsensor.sweep.records import DURATION_FIELDS, GAME_RECORD_FIELDS, TARGET_FIELDS

__all__ = [
    "IGNORED_FIELDS",
    "Replay",
    "compare_records",
    "replay_all",
    "replay_record",
    "sample_records",
]

#: Record fields a replay does not compare: the wall time and the provenance.
IGNORED_FIELDS: tuple[str, ...] = ("wall_time", *PROVENANCE_FIELDS)


@dataclass(frozen=True)
class Replay:
    """The comparison of one archived game with its replay.

    Attributes
    ----------
    game_id : str
    field : str or None
        The first differing field (``"t_f"``, ``"targets[1].t_capture"``,
        ``"targets"`` for a different number of targets); None: identical.
    archived, replayed : Any
        The two values of ``field`` (None when identical).
    fields : tuple of str
        Every differing field (for the targets, the first differing one).
    """

    game_id: str
    field: str | None = None
    archived: Any = None
    replayed: Any = None
    fields: tuple[str, ...] = ()

    @property
    def identical(self) -> bool:
        """Whether every compared field is equal."""
        return self.field is None


def _target_fields(archived: Mapping[str, Any]) -> list[str]:
    return [k for k in TARGET_FIELDS if k in archived and k not in DURATION_FIELDS]


def _first_target_difference(archived: Any, replayed: Any) -> tuple[str, Any, Any] | None:
    a, b = list(archived or ()), list(replayed or ())
    if len(a) != len(b):
        return "targets", a, b
    for i, (ta, tb) in enumerate(zip(a, b, strict=True)):
        ta = dict(ta)
        if isinstance(ta.get("stage"), str):
            ta["stage"] = STAGE_RENAMES.get(ta["stage"], ta["stage"])
        for key in _target_fields(ta):
            if ta[key] != tb.get(key):
                return f"targets[{i}].{key}", ta[key], tb.get(key)
    return None


def compare_records(archived: Mapping[str, Any], replayed: Mapping[str, Any]) -> Replay:
    """The first field where two records of one game differ.

    Parameters
    ----------
    archived : mapping
        The archived record (a parsed JSON line).
    replayed : mapping
        The replayed record (:func:`~mpsensor.sweep.run.play_game`).

    Returns
    -------
    Replay
        Fields in the order of :data:`~mpsensor.sweep.records.GAME_RECORD_FIELDS`
        (the targets' fields in the order of
        :data:`~mpsensor.sweep.records.TARGET_FIELDS`); only the fields the
        archived record has, :data:`IGNORED_FIELDS` aside.

    Examples
    --------
    >>> compare_records({"game_id": "g", "t_f": 1.0}, {"game_id": "g", "t_f": 1.0}).identical
    True
    >>> compare_records({"game_id": "g", "t_f": 1.0}, {"game_id": "g", "t_f": 1.0000000000000002})
    Replay(game_id='g', field='t_f', archived=1.0, replayed=1.0000000000000002, fields=('t_f',))
    """
    replayed = json.loads(dumps_record(replayed))  # the JSON form, as archived
    game = str(archived.get("game_id"))
    diffs: list[tuple[str, Any, Any]] = []
    for key in GAME_RECORD_FIELDS:
        if key in IGNORED_FIELDS or key not in archived:
            continue
        if key == "targets":
            diff = _first_target_difference(archived[key], replayed.get(key))
            if diff is not None:
                diffs.append(diff)
        elif archived[key] != replayed.get(key):
            diffs.append((key, archived[key], replayed.get(key)))
    if not diffs:
        return Replay(game)
    return Replay(game, *diffs[0], fields=tuple(d[0] for d in diffs))


def replay_record(archived: Mapping[str, Any]) -> Replay:
    """Play an archived game again from its record and compare (:func:`compare_records`).

    Parameters
    ----------
    archived : mapping
        A record of :func:`~mpsensor.sweep.run_sweep` (a parsed JSON line).

    Returns
    -------
    Replay

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        When the record does not hold the parameters of a game.
    """
    from mpsensor.sweep.run import play_game

    params = GameParams.from_dict(archived)
    if params.game_id != archived.get("game_id"):
        fail("record.game_id", "must be the game_id of its parameters", archived.get("game_id"))
    return compare_records(archived, play_game(params))


def sample_records(
    records: Sequence[Mapping[str, Any]], n: int | None = None, *, seed: int = 0
) -> list[Mapping[str, Any]]:
    """All records, or a seeded random sample of ``n`` of them in file order.

    Parameters
    ----------
    records : sequence of mapping
    n : int, optional
        Sample size (>= 1); None or ``n >= len(records)``: all.
    seed : int
        Seed of the sample (Python's ``random.Random``, >= 0).

    Returns
    -------
    list of mapping
    """
    seed = check_int("seed", seed, minimum=0)
    if n is None:
        return list(records)
    n = check_int("sample", n, minimum=1)
    if n >= len(records):
        return list(records)
    picked = sorted(random.Random(seed).sample(range(len(records)), n))
    return [records[i] for i in picked]


def replay_all(records: Sequence[Mapping[str, Any]]) -> Iterator[Replay]:
    """:func:`replay_record` of each record, in order."""
    for rec in records:
        yield replay_record(rec)
