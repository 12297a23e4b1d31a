r"""The files of a sweep's records: JSON Lines (plain or gzip), pandas DataFrames, Parquet."""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import gc
import gzip
import itertools
import json
import math
import operator
import os
import re
import warnings
import zlib
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

from mpsensor._validation import fail
from mpsensor.errors import InvalidArgumentError, Problem
from mpsensor.io import atomic_write_text, to_jsonable
from mpsensor.sim.outcomes import STAGE_RENAMES, TargetFate, TargetStage
from mpsensor.sweep.records import (
    _OLD_DERIVED,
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
    skipped with a warning; duplicates of a ``game_id`` keep the first.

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
        the last that is not JSON (or nested too deep, or holding ``NaN`` /
        ``Infinity``), or a record that is not a :class:`GameRecord` (the
        line number and the field; a negative time or a target that is not
        a mapping too).
    """
    return _read(path, name)[0]


def _read(path: str | os.PathLike[str], name: str) -> tuple[list[dict[str, Any]], dict | None]:
    """The validated, de-duplicated record dicts and, when the fast check
    passed, their columns (field -> list of values, one per record)."""
    text = _text(path, name)
    lines = text.splitlines()
    with _no_gc():
        return _parse(path, name, lines, _negatives(text))


def _negatives(text: str) -> bool:
    """Whether a member's value in ``text`` is a negative number."""
    return _NEGATIVE.search(text) is not None


@contextlib.contextmanager
def _no_gc() -> Iterator[None]:
    """The cyclic garbage collector paused: parsing a study allocates a
    million objects, no cycles, and the collector's passes over them cost a
    third of the time."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


#: A member's value that is a negative number (``"key": -1.5``).
_NEGATIVE = re.compile(r":[ \t\r\n]*-")


def _parse(path: Any, name: str, lines: list[str], negatives: bool):
    recs, numbers = [], []
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        rule = None
        try:
            rec = _DECODER.decode(line)
        except json.JSONDecodeError:
            if number == len(lines):
                warnings.warn(
                    f"{os.fspath(path)}: line {number} is truncated (skipped; a resumed"
                    " sweep plays that game again)",
                    stacklevel=4,
                )
                continue
            rule = f"line {number} is not a JSON record"
        except RecursionError:
            rule = f"line {number} is nested too deep (not a game record)"
        except ValueError as exc:  # NaN or Infinity (never written by a sweep)
            rule = f"line {number} holds {exc} (not JSON; a sweep never writes it)"
        if rule is None and (type(rec) is not dict or type(rec.get("game_id")) is not str):
            rule = f"line {number} is not a game record (no game_id)"
        if rule is not None:
            _check_each(recs, numbers, path)  # an earlier line's error comes first
            fail(name, rule, os.fspath(path))
        recs.append(rec)
        numbers.append(number)
    columns = _columns(recs, negatives)
    if columns is None:
        _check_each(recs, numbers, path)  # raises (or accepts what the fast check could not)
    keep = _first_of_each(recs)
    if keep is not None:
        recs = [recs[i] for i in keep]
        if columns is not None:
            columns = {key: [col[i] for i in keep] for key, col in columns.items()}
    return recs, columns


def _text(path: str | os.PathLike[str], name: str) -> str:
    if not isinstance(path, (str, os.PathLike)):
        fail(name, "must be the path of a records file", path)
    p = Path(path)
    if not p.is_file():
        what = "is a directory" if p.is_dir() else "no such records file"
        fail(name, f"{what} (mpsensor sweep writes one)", os.fspath(path))
    try:
        if p.suffix == ".gz":  # a compressed archive of a study's records
            with gzip.open(p, "rb") as f:
                data = f.read()
        else:
            data = p.read_bytes()
    except (OSError, EOFError, zlib.error) as exc:
        fail(name, f"cannot be read ({exc})", os.fspath(path))
    try:
        return data.decode("utf-8").removeprefix("\ufeff")  # an editor's BOM
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        fail(name, f"cannot be read: line {line} is not UTF-8 ({exc.reason})", os.fspath(path))


def _no_constant(text: str) -> Any:
    raise ValueError(text)


#: JSON without the constants ``NaN``, ``Infinity``, ``-Infinity``.
_DECODER = json.JSONDecoder(parse_constant=_no_constant)


def _first_of_each(recs: Sequence[Mapping[str, Any]]) -> list[int] | None:
    """The indices of the first record of each ``game_id`` (None: no duplicates)."""
    ids = [r["game_id"] for r in recs]
    if len(set(ids)) == len(ids):
        return None
    seen: set[str] = set()
    keep = []
    for i, gid in enumerate(ids):
        if gid not in seen:
            seen.add(gid)
            keep.append(i)
    return keep


# --------------------------------------------------------------------------
# validation: by column (fast, exact JSON types) or record by record


def _number_problems(values: Mapping[str, Any], where: str) -> list[Problem]:
    """Numbers that do not fit the frame's columns: an int beyond int64, a
    float that overflowed to infinity (``1e400``)."""
    out = []
    for key, value in values.items():
        if type(value) is int and not -(2**63) <= value < 2**63:
            out.append(Problem(f"{where}.{key}", value, "must fit in 64 bits"))
        elif type(value) is float and not math.isfinite(value):
            out.append(Problem(f"{where}.{key}", value, "must be finite"))
    return out


def _time_problems(rec: Mapping[str, Any], where: str) -> list[Problem]:
    """Negative times of a record and its targets (no game or target time is
    < 0), and numbers out of range (:func:`_number_problems`)."""
    out = _number_problems(rec, where)
    out += [
        Problem(f"{where}.{key}", rec[key], "must be >= 0 (a time, s)")
        for key in _TIME_FIELDS
        if isinstance(rec.get(key), (int, float)) and rec[key] < 0
    ]
    targets = rec.get("targets")
    for i, t in enumerate(targets if isinstance(targets, (list, tuple)) else ()):
        if not isinstance(t, Mapping):
            out.append(Problem(f"{where}.targets[{i}]", t, "must be a target record (a mapping)"))
            continue
        out += _number_problems(t, f"{where}.targets[{i}]")
        out += _target_problems(t, f"{where}.targets[{i}]")
        for key, value in t.items():
            if key.startswith("t_") and type(value) in (int, float) and value < 0:
                out.append(
                    Problem(f"{where}.targets[{i}].{key}", value, "must be >= 0 (a time, s)")
                )
    return out


def _target_problems(t: Mapping[str, Any], where: str) -> list[Problem]:
    """The problems of one target record (:meth:`TargetRecord.from_dict`)."""
    missing = sorted(_TARGET_REQUIRED - t.keys())
    if missing:
        return [Problem(where, t, f"must have the fields {', '.join(missing)}")]
    try:
        TargetRecord.from_dict(t)
    except InvalidArgumentError as exc:
        return [Problem(q.path.replace("target", where, 1), q.value, q.rule) for q in exc.problems]
    except (TypeError, ValueError) as exc:  # pragma: no cover - named by the checks above
        return [Problem(where, t, f"must be a target record ({exc})")]
    return []


def _check_each(recs: Sequence[Mapping[str, Any]], numbers: Sequence[int], path: Any) -> None:
    """Validate record by record (:meth:`GameRecord.from_dict`): the first bad
    record's problems, its fields named ``line <number>.<field>``."""
    for number, rec in zip(numbers, recs, strict=True):
        problems = _time_problems(rec, "record")
        try:
            GameRecord.from_dict(rec)
        except InvalidArgumentError as exc:
            problems = [*exc.problems, *problems]
        except TypeError:  # a target that is not a mapping: named above
            pass
        if problems:
            err = InvalidArgumentError(
                [
                    Problem(q.path.replace("record", f"line {number}", 1), q.value, q.rule)
                    for q in problems
                ]
            )
            err.add_note(f"(in {os.fspath(path)})")
            raise err from None


_NONE = type(None)
#: The exact JSON types each annotation accepts (a stricter test than
#: :class:`GameRecord`'s, so that a column passing it is a valid column).
_JSON_TYPES = {"float": {float, int}, "int": {int}, "bool": {bool}, "str": {str}}
_JSON_TYPES.update({"dict": {dict}, "tuple": {list}})


def _kinds() -> dict[str, set[type] | None]:
    out: dict[str, set[type] | None] = {}
    for f in dataclasses.fields(GameRecord):
        ann = str(f.type)
        allowed = _JSON_TYPES.get(ann.split("|")[0].strip().split("[")[0])
        out[f.name] = None if allowed is None else allowed | ({_NONE} if "None" in ann else set())
    return out


_KINDS = _kinds()
#: The number fields of a record (ints or floats).
_NUMERIC_FIELDS = tuple(k for k, a in _KINDS.items() if a is not None and int in a)


def _target_kinds() -> tuple[frozenset[str], dict[str, tuple[set[type], Any]]]:
    """(the required target fields, field -> (exact JSON types, default))."""
    required, kinds = set(), {}
    for f in dataclasses.fields(TargetRecord):
        head = str(f.type).split("|")[0].strip()
        allowed = _JSON_TYPES.get(head, {str}) | ({_NONE} if "None" in str(f.type) else set())
        if f.default is dataclasses.MISSING:
            required.add(f.name)
        kinds[f.name] = (allowed, None if f.default is dataclasses.MISSING else f.default)
    for name in (*DURATION_FIELDS, *_OLD_DERIVED):
        kinds[name] = ({float, int, _NONE}, None)
    return frozenset(required), kinds


_TARGET_REQUIRED, _TARGET_KINDS = _target_kinds()
#: The target fields holding a vocabulary's word (old stage names included).
_TARGET_WORDS = {
    "fate": {str(m) for m in TargetFate},
    "stage": {str(m) for m in TargetStage} | set(STAGE_RENAMES),
}


#: The numbers of a column the frame holds: within int64 (and so finite).
_INT64 = (-(2**63), 2**63 - 1)


def _in_range(values: Iterable[Any]) -> bool:
    """Whether numbers (ints, floats, None) are all within int64, tested in one
    pass by the sum of their magnitudes (a large sum, or ``1e400`` = inf,
    sends the records to the record-by-record check, which refuses only ints
    beyond int64 and infinities)."""
    return sum(map(abs, filter(None, values))) <= _INT64[1]


def _targets_valid(targets: list[dict[str, Any]]) -> bool:
    """Whether every target dict is a valid :class:`TargetRecord` (field by
    field over all targets at once: exact JSON types, the required fields, no
    unknown field, the fate and stage words)."""
    if not targets:
        return True
    keysets = set(map(tuple, targets))  # the key orders (one, for a sweep's file)
    for keys in keysets:
        if not _TARGET_REQUIRED <= set(keys) <= _TARGET_KINDS.keys():
            return False
    if len(keysets) == 1:  # the common case: one C call per target, then transposed
        names = keysets.pop()  # >= 5 names (the required ones)
        columns = zip(*map(operator.itemgetter(*names), targets), strict=True)
        values = dict(zip(names, columns, strict=True))
    else:  # a missing optional field has its default (of an allowed type)
        values = {
            key: list(map(operator.methodcaller("get", key, default), targets))
            for key, (_, default) in _TARGET_KINDS.items()
        }
    for key, column in values.items():
        allowed = _TARGET_KINDS[key][0]
        if not set(map(type, column)) <= allowed or (int in allowed and not _in_range(column)):
            return False
    return all(set(values[key]) <= words for key, words in _TARGET_WORDS.items())


#: The game's times (s): never negative.
_TIME_FIELDS = tuple(k for k in _KINDS if k.startswith("t_") or k in ("end_time", "wall_time"))


def _columns(recs: Sequence[Mapping[str, Any]], negatives: bool) -> dict[str, list[Any]] | None:
    """Field -> the records' values (None where missing) when every value has
    an exact JSON type of its field and no time is negative; else None (the
    records are then checked one by one).  ``negatives``: whether the text
    holds a negative number as a member's value (else no target's time can be
    negative)."""
    if set().union(*recs) - _KINDS.keys():
        return None  # an unknown field
    keys = tuple(_KINDS)
    transposed = zip(*(tuple(map(r.get, keys)) for r in recs), strict=True)
    columns = dict(zip(keys, map(list, transposed), strict=True)) if recs else {}
    columns = {key: columns.get(key, []) for key in keys}
    for key, allowed in _KINDS.items():
        if allowed is not None and not set(map(type, columns[key])) <= allowed:
            return None
    if not _in_range(itertools.chain.from_iterable(columns[k] for k in _NUMERIC_FIELDS)):
        return None
    for key in _TIME_FIELDS:
        values = [v for v in columns[key] if v is not None]
        if values and min(values) < 0:
            return None
    targets = list(itertools.chain.from_iterable(filter(None, columns["targets"])))
    if not set(map(type, targets)) <= {dict} or not _targets_valid(targets):
        return None
    if negatives:  # some value in the file is negative: is it a target's time?
        for t in targets:
            if any(k[:2] == "t_" and type(v) in (int, float) and v < 0 for k, v in t.items()):
                return None
    return columns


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


def _game_types() -> dict[str, str]:
    types = {f.name: _dtype(str(f.type)) for f in dataclasses.fields(GameRecord)}
    types["versions"] = "string"
    return {k: v for k, v in types.items() if v}


def records_frame(records: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """The DataFrame of :func:`load_records` from record dicts (validated)."""
    rows = []
    for rec in records:
        row = GameRecord.from_dict(rec).to_dict()
        row.setdefault("t_max_used", None)
        row["targets"] = list(row["targets"] or [])
        row["versions"] = json.dumps(row["versions"], sort_keys=True) if row["versions"] else None
        rows.append(row)
    return _frame(rows, GAME_RECORD_FIELDS, _game_types())


def _columns_frame(columns: Mapping[str, list[Any]]) -> pd.DataFrame:
    """:func:`records_frame` of validated columns, built column by column; the
    values are one file's fresh parse (no object twice), so ``targets`` go in uncopied."""
    import pandas as pd

    types = _game_types()
    data: dict[str, Any] = {}
    for key in GAME_RECORD_FIELDS:
        col = columns[key]
        if key == "targets":
            col = [ts or [] for ts in col]
        elif key == "versions":
            col = _versions_texts(col)
        dtype = types.get(key)
        data[key] = pd.array(col, dtype=dtype) if dtype else _objects(col)
    return pd.DataFrame(data, columns=list(GAME_RECORD_FIELDS))


def _versions_texts(values: list[Any]) -> list[str | None]:
    """``json.dumps(v, sort_keys=True)`` of each versions dict (None for an empty or
    missing one); a dict of strings is written once however many games share it."""
    dumps = functools.partial(json.dumps, sort_keys=True)
    once = functools.lru_cache(maxsize=None)(lambda items: dumps(dict(items)))
    strings = [bool(v) and all(type(x) is str for x in v.values()) for v in values]
    # (only strings are keys: 1 == True == 1.0 would share one text)
    return [
        once(tuple(v.items())) if s else dumps(v) if v else None
        for v, s in zip(values, strings, strict=True)
    ]


def _objects(values: list[Any]):
    import numpy as np

    out = np.empty(len(values), dtype=object)
    out[:] = values
    return out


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
        them), ``versions`` a JSON string, ``motion_options`` the game's
        target-motion options (a dict, or None; object dtype).
        ``df.to_parquet(...)`` writes it (pyarrow: ``pip install
        '.[parquet]'``).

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
    recs, columns = _read(path, "path")
    return records_frame(recs) if columns is None else _columns_frame(columns)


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
