"""Results out (JSON) and the one atomic file writer of mpsensor (the one
exception: the sweep appends a record line with one ``write``, ``flush`` and
``os.fsync``, so that a crash loses at most that line; its file is opened by
:func:`open_append`).

No writer follows a symbolic link at the final component of its path: a new
file's data goes to a fresh temporary file in the same folder (created with
``O_CREAT | O_EXCL``, so never through a link), which :func:`os.replace`
moves onto the name; an appended file is opened with ``O_NOFOLLOW``.  A
destination that is already a symbolic link is refused
(:class:`~mpsensor.errors.InvalidArgumentError`) unless the caller passes
``follow_symlink=True``, meant for a path the user named explicitly as the
file to write: then the link's target is replaced, atomically, and the link
is kept.
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime as _dt
import enum
import json
import math
import os
import stat
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path, PurePath
from typing import IO, Any

import numpy as np

from mpsensor._validation import fail

__all__ = [
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_text",
    "dumps_json",
    "open_append",
    "to_jsonable",
    "write_json",
]

_SYMLINK_RULE = "must not be a symbolic link (name the file it points to)"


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


def _destination(path: str | os.PathLike[str], follow_symlink: bool) -> Path:
    """The file to replace: ``path``, or a symlink's target when followed."""
    dest = Path(path)
    if dest.is_symlink():
        if not follow_symlink:
            fail(str(path), _SYMLINK_RULE, str(path))
        dest = Path(os.path.realpath(dest))
    return dest


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], *, follow_symlink: bool = False) -> Iterator[Path]:
    """A fresh temporary file to write, moved onto ``path`` when the block ends.

    For writers that want a file name (``savefig``, ``to_parquet``, an
    animation): the temporary file lies in the destination's folder (created
    if needed), is new (``O_CREAT | O_EXCL``), and replaces ``path`` with
    :func:`os.replace` after the block, keeping the mode of the file it
    replaces (``0o644`` for a new file); on an exception it is removed and
    ``path`` is untouched.

    Parameters
    ----------
    path : str or path-like
        Destination file.
    follow_symlink : bool
        Whether a destination that is a symbolic link is allowed (its target
        is replaced); ``False``: it is an error.

    Yields
    ------
    pathlib.Path
        The temporary file (it exists, empty).

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        ``path: must not be a symbolic link ...``.
    """
    dest = _destination(path, follow_symlink)
    dest.parent.mkdir(parents=True, exist_ok=True)
    mode = dest.stat().st_mode & 0o777 if dest.exists() else 0o644
    fd, tmp = tempfile.mkstemp(dir=dest.parent, prefix=f".{dest.name}.", suffix=dest.suffix)
    os.close(fd)
    try:
        yield Path(tmp)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, dest)  # replaces a link itself, never writes through it
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_bytes(
    path: str | os.PathLike[str], data: bytes, *, follow_symlink: bool = False
) -> Path:
    """Write bytes to a file atomically: the one file writer of mpsensor.

    The data is written to a temporary file in the same folder, flushed to
    disk and moved over ``path`` with :func:`os.replace`, so a reader never
    sees a partial file (:func:`atomic_path`).  The parent folder is created
    if needed; the file keeps the mode of the file it replaces (``0o644`` for
    a new file).  A ``path`` that is a symbolic link is an error unless
    ``follow_symlink`` (then its target is replaced).

    Parameters
    ----------
    path : str or path-like
        Destination file.
    data : bytes
    follow_symlink : bool
        See :func:`atomic_path`.

    Returns
    -------
    pathlib.Path
        The destination.

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        ``path`` is a symbolic link and ``follow_symlink`` is false.
    """
    with atomic_path(path, follow_symlink=follow_symlink) as tmp, open(tmp, "wb") as f:
        f.write(data)
    return Path(path)


def open_append(path: str | os.PathLike[str]) -> IO[str]:
    """Open a text file (UTF-8) for appending, created (``0o644``) if missing,
    never through a symbolic link (``O_NOFOLLOW``).

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    file object
        Text, append mode; the caller closes it.

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        ``path`` is a symbolic link (or not a regular file).
    """
    flags = os.O_WRONLY | os.O_APPEND | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(path, flags, 0o644)
    except OSError as exc:
        if Path(path).is_symlink():
            fail(str(path), _SYMLINK_RULE, str(path))
        raise exc
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        fail(str(path), "must be a regular file", str(path))
    return os.fdopen(fd, "a", encoding="utf-8")


def atomic_write_text(
    path: str | os.PathLike[str], text: str, *, follow_symlink: bool = False
) -> Path:
    """Write text (UTF-8, newlines as given) to a file atomically
    (:func:`atomic_write_bytes` of the encoded text).

    Parameters
    ----------
    path : str or path-like
        Destination file.
    text : str
    follow_symlink : bool
        See :func:`atomic_path`.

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
    return atomic_write_bytes(path, text.encode("utf-8"), follow_symlink=follow_symlink)


def write_json(path: str | os.PathLike[str], obj: Any, *, follow_symlink: bool = False) -> Path:
    """Write ``obj`` as JSON (:func:`dumps_json` and a newline), atomically.

    Parameters
    ----------
    path : str or path-like
        Destination file (see :func:`atomic_write_bytes`).
    obj : Any
        Anything :func:`to_jsonable` accepts.
    follow_symlink : bool
        See :func:`atomic_path`.

    Returns
    -------
    pathlib.Path
        The destination.
    """
    return atomic_write_text(
        path, dumps_json(obj) + "\n", follow_symlink=follow_symlink
    )  # fails before any file is touched
