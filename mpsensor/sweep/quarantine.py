"""Quarantine of a records file: its bad lines moved to ``<file>.bad``, the rest kept.

``mpsensor sweep --quarantine`` calls :func:`~mpsensor.sweep.quarantine_records` before it
resumes: a garbage line in the middle of a records file no longer blocks the
resume (the only way on was ``--no-resume``, which empties the file).
"""

from __future__ import annotations

import dataclasses
import json
import os
import warnings
from pathlib import Path
from typing import Any

from mpsensor.errors import InvalidArgumentError
from mpsensor.io import atomic_write_text
from mpsensor.io.files import open_append
from mpsensor.sweep.files import _negatives, _no_gc, _parse, _text

__all__ = ["Quarantined", "quarantine_records"]


@dataclasses.dataclass(frozen=True)
class Quarantined:
    """What :func:`~mpsensor.sweep.quarantine_records` did.

    Attributes
    ----------
    kept : int
        The valid records left in the file.
    lines : tuple of int
        The 1-based numbers of the lines moved (in the original file).
    bad : pathlib.Path
        ``<file>.bad``, where they were appended (unchanged when none).
    """

    kept: int
    lines: tuple[int, ...]
    bad: Path


def _bad_line(path: Any, line: str) -> bool:
    """Whether one line, alone, is not a valid record (a torn line included)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            _parse(path, "path", [line], _negatives(line))
    except (InvalidArgumentError, Warning):
        return True
    return False


def quarantine_records(path: str | os.PathLike[str]) -> Quarantined:
    """Move the lines of a records file that are not valid records to
    ``<path>.bad`` (appended, with their line numbers) and keep the rest.

    Each line is checked alone as :func:`~mpsensor.sweep.read_record_dicts` checks it (JSON,
    depth, no ``NaN``, the record's fields and types, no negative time); a
    torn last line is moved too.  The file is replaced atomically by its
    valid lines (in order, byte for byte), so a resumed sweep goes on and
    replays only the games of the moved lines.

    Parameters
    ----------
    path : str or path-like
        A plain (not gzip) records file.

    Returns
    -------
    Quarantined

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        Naming ``path`` for a missing or unreadable file.
    """
    text = _text(path, "path")
    bad_path = Path(os.fspath(path) + ".bad")
    keep, moved = [], []
    with _no_gc():
        for number, line in enumerate(text.splitlines(), start=1):
            if not line.strip():
                continue
            if _bad_line(path, line):
                moved.append((number, line))
            else:
                keep.append(line)
    if moved:
        with open_append(bad_path) as f:
            f.write("".join(f"{_dumps_bad(path, n, line)}\n" for n, line in moved))
            f.flush()
            os.fsync(f.fileno())
        atomic_write_text(path, "".join(line + "\n" for line in keep))
    return Quarantined(kept=len(keep), lines=tuple(n for n, _ in moved), bad=bad_path)


def _dumps_bad(path: Any, number: int, line: str) -> str:
    """A quarantined line as one JSON line: where it came from and its text."""
    return json.dumps({"file": os.fspath(path), "line": number, "text": line})
