r"""The files of a sweep's records: JSON Lines (plain or gzip), pandas DataFrames, Parquet."""

from __future__ import annotations

import dataclasses
import gzip
import json
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

from mpsensor._validation import fail
from mpsensor.errors import InvalidArgumentError, Problem
from mpsensor.io import atomic_write_text, to_jsonable
from mpsensor.sweep.records import (
    DURATION_FIELDS,
    GAME_RECORD_FIELDS,
    TARGET_FIELDS,
    GameRecord,
    TargetRecord,
)

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "append_record",
    "dumps_record",
    "load_records",
    "read_record_dicts",
    "records_frame",
    "target_table",
    "write_records",
]


# --------------------------------------------------------------------------
# the JSON Lines file


def dumps_record(record: Mapping[str, Any]) -> str:
    """One JSON line (without its newline): sorted keys, never ``NaN``."""
    return json.dumps(to_jsonable(record), sort_keys=True, allow_nan=False)


def read_record_dicts(path: str | os.PathLike[str], *, name: str = "path") -> list[dict[str, Any]]:
    """The records of a JSON Lines file as plain dicts, validated.

    A last line that does not parse (a truncated line after a crash) is
    skipped; duplicates of a ``game_id`` keep the first.

    Parameters
    ----------
    path : str or path-like
        An existing records file (:func:`mpsensor.sweep.run_sweep`), or
        its gzip-compressed copy (a name ending in ``.gz``).
    name : str
        The argument name in error messages.

    Returns
    -------
    list of dict
        :meth:`GameRecord.to_dict` dicts, in file order.

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        Naming ``path`` for a missing or unreadable file, a line other than
        the last that is not JSON, or a record that is not a
        :class:`GameRecord` (the line number and the field).
    """
    if not isinstance(path, (str, os.PathLike)):
        fail(name, "must be the path of a records file", path)
    p = Path(path)
    if not p.is_file():
        what = "is a directory" if p.is_dir() else "no such records file"
        fail(name, f"{what} (mpsensor sweep writes one)", os.fspath(path))
    try:
        if p.suffix == ".gz":  # a compressed archive of a study's records
            with gzip.open(p, "rt", encoding="utf-8") as f:
                lines = f.read().splitlines()
        else:
            lines = p.read_text(encoding="utf-8").splitlines()
    except (OSError, EOFError, UnicodeDecodeError) as exc:
        fail(name, f"cannot be read ({exc})", os.fspath(path))
    out: list[dict[str, Any]] = []
    seen: set[str] = set()
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            if number == len(lines):
                continue  # a truncated last line: the game is played again
            fail(name, f"line {number} is not a JSON record", os.fspath(path))
        if not isinstance(rec, dict) or not isinstance(rec.get("game_id"), str):
            fail(name, f"line {number} is not a game record (no game_id)", os.fspath(path))
        try:
            GameRecord.from_dict(rec)
        except InvalidArgumentError as exc:
            err = InvalidArgumentError(
                [
                    Problem(q.path.replace("record", f"line {number}", 1), q.value, q.rule)
                    for q in exc.problems
                ]
            )
            err.add_note(f"(in {os.fspath(path)})")
            raise err from None
        if rec["game_id"] in seen:
            continue
        seen.add(rec["game_id"])
        out.append(rec)
    return out


#: pandas dtypes of the record fields (nullable, so that None survives and
#: the frame round-trips through Parquet).
def _dtype(annotation: str) -> str | None:
    head = annotation.split("|")[0].strip().split("[")[0]
    return {"float": "Float64", "int": "Int64", "bool": "boolean", "str": "string"}.get(head)


def _frame(rows: Sequence[Mapping[str, Any]], columns: Sequence[str], types: Mapping[str, str]):
    import pandas as pd

    df = pd.DataFrame.from_records(list(rows), columns=list(columns))
    for name in columns:
        dtype = types.get(name)
        if dtype is not None:
            df[name] = df[name].astype(dtype)
    return df


def records_frame(records: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """The DataFrame of :func:`load_records` from record dicts (validated)."""
    rows = []
    for rec in records:
        row = GameRecord.from_dict(rec).to_dict()
        row.setdefault("t_max_used", None)
        row["targets"] = list(row["targets"] or [])
        row["versions"] = json.dumps(row["versions"], sort_keys=True) if row["versions"] else None
        rows.append(row)
    types = {f.name: _dtype(str(f.type)) for f in dataclasses.fields(GameRecord)}
    types["versions"] = "string"
    return _frame(rows, GAME_RECORD_FIELDS, {k: v for k, v in types.items() if v})


def load_records(path: str | os.PathLike[str]) -> pd.DataFrame:
    """The records of a JSON Lines file as a DataFrame, one row per game.

    Parameters
    ----------
    path : str or path-like
        A records file of :func:`mpsensor.sweep.run_sweep`.

    Returns
    -------
    pandas.DataFrame
        The columns of :data:`GAME_RECORD_FIELDS`, in file order, with
        nullable dtypes (``Float64``, ``Int64``, ``boolean``, ``string``;
        a missing value is ``<NA>``); ``targets`` holds each game's list of
        :meth:`TargetRecord.to_dict` dicts (:func:`target_table` flattens
        them), ``versions`` a JSON string.  ``df.to_parquet(...)`` writes it
        (pyarrow).

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        As :func:`read_record_dicts`.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "r.jsonl"
    >>> _ = path.write_text('{"game_id": "g1", "n_sensors": 9, "terminated": true}\\n')
    >>> df = load_records(path)
    >>> len(df), int(df.loc[0, "n_sensors"]), bool(df.loc[0, "terminated"])
    (1, 9, True)
    """
    return records_frame(read_record_dicts(path))


#: The game columns repeated in every row of :func:`target_table`.
_TARGET_KEYS = (
    "game_id",
    "side",
    "radius",
    "k",
    "n_sensors",
    "n_targets",
    "target_motion",
    "layout",
    "seed",
    "premise",
    "n_min",
    "n_min_exception",
    "t_d_bound",
    "t_o_bound",
    "t_c_bound",
    "t_d_bound_printed",
    "t_o_bound_printed",
    "t_c_bound_printed",
    "t_d_ell",
)


def target_table(records: pd.DataFrame | Iterable[Mapping[str, Any]] | str | os.PathLike[str]):
    """One row per target of every game that ran: its outcome and its game's keys.

    Parameters
    ----------
    records : DataFrame, iterable of dict or path
        :func:`load_records`' frame, record dicts, or a records file.

    Returns
    -------
    pandas.DataFrame
        The game columns ``game_id``, ``side``, ``radius``, ``k``,
        ``n_sensors``, ``n_targets``, ``target_motion``, ``layout``,
        ``seed``, ``premise`` (in scope: targets stay in S, layout totally
        covers), ``n_min``, ``n_min_exception``, the phase
        bounds, then :data:`TARGET_FIELDS`.
    """
    if isinstance(records, (str, os.PathLike)):
        records = read_record_dicts(records, name="records")
    if hasattr(records, "to_dict") and hasattr(records, "columns"):
        records = records.to_dict("records")  # type: ignore[union-attr]
    if isinstance(records, (bytes, Mapping)) or not isinstance(records, Iterable):
        fail("records", "must be a DataFrame, an iterable of records or a path", records)
    records = list(records)
    for i, rec in enumerate(records):
        if not isinstance(rec, Mapping):
            fail(f"records[{i}]", "must be a record (a mapping)", rec)
    rows = []
    for rec in records:
        game = {key: _plain(rec.get(key)) for key in _TARGET_KEYS}
        for t in rec.get("targets") or ():
            rows.append({**game, **TargetRecord.from_dict(t).to_dict()})
    types = {f.name: _dtype(str(f.type)) for f in dataclasses.fields(GameRecord)}
    types.update({f.name: _dtype(str(f.type)) for f in dataclasses.fields(TargetRecord)})
    types.update({name: "Float64" for name in DURATION_FIELDS})
    types.update({"fate": "string", "stage": "string"})
    columns = (*_TARGET_KEYS, *TARGET_FIELDS)
    return _frame(rows, columns, {k: v for k, v in types.items() if v and k in columns})


def _plain(value: Any) -> Any:
    """pandas' missing value as None."""
    try:
        import pandas as pd

        if value is pd.NA:
            return None
    except ImportError:  # pragma: no cover - pandas is a dependency
        pass
    return value


def write_records(path: str | os.PathLike[str], records: Sequence[Mapping[str, Any]]) -> Path:
    """Replace ``path`` atomically by exactly these records (keeping its mode)."""
    return atomic_write_text(path, "".join(dumps_record(r) + "\n" for r in records))


def append_record(f: IO[str], record: Mapping[str, Any]) -> None:
    """Append one record to an open JSON Lines file, durably.

    The one file write of mpsensor that is not atomic, by design: the full
    line in one ``write``, then ``flush`` and ``os.fsync``, so that a crash
    loses at most this line (:func:`read_record_dicts` skips a truncated one).
    """
    f.write(dumps_record(record) + "\n")
    f.flush()
    os.fsync(f.fileno())
