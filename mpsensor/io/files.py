"""Results out (JSON) and the one atomic file writer of mpsensor (the one
exception: the sweep appends a record line with one ``write``, ``flush`` and
``os.fsync``, so that a crash loses at most that line).
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import enum
import json
import math
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path, PurePath
from typing import Any

import numpy as np

__all__ = ["atomic_write_bytes", "atomic_write_text", "dumps_json", "to_jsonable", "write_json"]


def _float(x: float) -> float | None:
    return x if math.isfinite(x) else None


def to_jsonable(obj: Any) -> Any:
    """Convert an object to plain JSON-compatible Python data.

    Handles, recursively: dataclass instances (a dict of their fields),
    mappings (keys turned into strings), lists, tuples and sets, numpy
    arrays and scalars, :class:`enum.Enum` (its value), paths (``str``),
    dates and times (ISO 8601), objects with a ``__geo_interface__`` (shapely
    geometry, as GeoJSON) and floats, non-finite floats becoming ``None``
    (JSON ``null``).

    Parameters
    ----------
    obj : Any
        The object.

    Returns
    -------
    Any
        ``None``, bool, int, float, str, list or dict, nested.

    Raises
    ------
    TypeError
        For objects of any other type.
    """
    if isinstance(obj, enum.Enum):
        return to_jsonable(obj.value)
    if obj is None or isinstance(obj, (bool, int)):
        return obj
    if isinstance(obj, float):
        return _float(obj)
    if isinstance(obj, str):
        return str(obj)
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind == "f":
            out = obj.astype(object)
            out[~np.isfinite(obj)] = None
            return out.tolist()
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return to_jsonable(obj.item())
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, Mapping):
        return {_key(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(x) for x in obj]
    if isinstance(obj, (set, frozenset)):
        items = [to_jsonable(x) for x in obj]
        try:
            return sorted(items)
        except TypeError:
            return items
    if isinstance(obj, PurePath):
        return str(obj)
    if isinstance(obj, (_dt.datetime, _dt.date, _dt.time)):
        return obj.isoformat()
    if hasattr(obj, "__geo_interface__"):
        return to_jsonable(obj.__geo_interface__)
    raise TypeError(f"cannot convert an object of type {type(obj).__name__} to JSON")


def _key(k: Any) -> str:
    k = to_jsonable(k)
    return k if isinstance(k, str) else json.dumps(k)


def dumps_json(obj: Any) -> str:
    """Serialise ``obj`` (through :func:`to_jsonable`) as indented JSON.

    Parameters
    ----------
    obj : Any
        Anything :func:`to_jsonable` accepts.

    Returns
    -------
    str
        JSON text with ``indent=2``, no trailing newline; never ``NaN``.
    """
    return json.dumps(to_jsonable(obj), indent=2, allow_nan=False)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write bytes to a file atomically: the one file writer of mpsensor.

    The data is written to a temporary file in the same folder, flushed to
    disk and moved over ``path`` with :func:`os.replace`, so a reader never
    sees a partial file.  The parent folder is created if needed; the file
    keeps the mode of the file it replaces (``0o644`` for a new file).

    Parameters
    ----------
    path : str or path-like
        Destination file.
    data : bytes

    Returns
    -------
    pathlib.Path
        The destination.
    """
    dest = Path(path)
    dest.parent.mkdir(parents=True, exist_ok=True)
    mode = dest.stat().st_mode & 0o777 if dest.exists() else 0o644
    fd, tmp = tempfile.mkstemp(dir=dest.parent, prefix=f".{dest.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, dest)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return dest


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write text (UTF-8, newlines as given) to a file atomically
    (:func:`atomic_write_bytes` of the encoded text).

    Parameters
    ----------
    path : str or path-like
        Destination file.
    text : str

    Returns
    -------
    pathlib.Path
        The destination.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = atomic_write_text(pathlib.Path(tempfile.mkdtemp()) / "a.txt", "one\\n")
    >>> path.read_text()
    'one\\n'
    """
    return atomic_write_bytes(path, text.encode("utf-8"))


def write_json(path: str | os.PathLike[str], obj: Any) -> Path:
    """Write ``obj`` as JSON (:func:`dumps_json` and a newline), atomically.

    Parameters
    ----------
    path : str or path-like
        Destination file (see :func:`atomic_write_bytes`).
    obj : Any
        Anything :func:`to_jsonable` accepts.

    Returns
    -------
    pathlib.Path
        The destination.
    """
    return atomic_write_text(path, dumps_json(obj) + "\n")  # fails before any file is touched
