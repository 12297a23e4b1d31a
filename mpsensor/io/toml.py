"""The one TOML reader of mpsensor (scenario and sweep spec files), with its limits."""

from __future__ import annotations

import os
import tomllib
from pathlib import Path
from typing import Any

from mpsensor.errors import MISSING, InvalidArgumentError, Problem

__all__ = ["MAX_FILE_BYTES", "MAX_NESTING", "as_path", "read_toml"]

#: Largest TOML file :func:`read_toml` reads, bytes (read no further).
MAX_FILE_BYTES = 16 * 2**20

#: Deepest nesting of arrays and tables in a TOML document (``tomllib``
#: recurses once per level).
MAX_NESTING = 32


def as_path(name: str, value: Any) -> Path:
    """A file path argument: a str or path-like (not bytes, not a number)."""
    if not isinstance(value, (str, os.PathLike)) or isinstance(value, bytes):
        raise InvalidArgumentError(Problem(name, value, "must be a file path (str or path-like)"))
    return Path(value)


def read_toml(path: str | os.PathLike[str], *, what: str = "TOML file") -> dict[str, Any]:
    """Read a TOML file: the one TOML reader of mpsensor.

    Parameters
    ----------
    path : str or path-like
        The file.
    what : str
        What the file is, for the message (``"scenario file"``).

    Returns
    -------
    dict
        The document, as :func:`tomllib.load` returns it.

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        Naming ``path`` if the file cannot be read (missing, a folder,
        unreadable), is larger than :data:`MAX_FILE_BYTES`, is not valid
        UTF-8, not valid TOML, or nests arrays and tables deeper than
        :data:`MAX_NESTING` levels.

    Examples
    --------
    >>> read_toml("nope.toml")
    Traceback (most recent call last):
    ...
    mpsensor.errors.InvalidArgumentError: path: cannot read TOML file 'nope.toml': no such file
    """
    p = as_path("path", path)
    deep = f"arrays and tables nested deeper than {MAX_NESTING} levels"
    try:
        with p.open("rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)  # never more (a device, a huge file)
        if len(raw) > MAX_FILE_BYTES:
            rule = f"cannot read {what} {str(p)!r}: larger than {MAX_FILE_BYTES:,} bytes"
        else:
            data = tomllib.loads(raw.decode("utf-8"))
            if _nesting(data) <= MAX_NESTING:
                return data
            rule = f"cannot parse TOML file {str(p)!r}: {deep}"
    except FileNotFoundError:
        rule = f"cannot read {what} {str(p)!r}: no such file"
    except OSError as exc:
        rule = f"cannot read {what} {str(p)!r}: {exc.strerror or exc}"
    except tomllib.TOMLDecodeError as exc:
        rule = f"cannot parse TOML file {str(p)!r}: {exc}"
    except UnicodeDecodeError as exc:
        rule = f"cannot parse TOML file {str(p)!r}: not valid UTF-8 ({exc.reason})"
    except RecursionError:  # tomllib recurses once per level of nesting
        rule = f"cannot parse TOML file {str(p)!r}: {deep}"
    raise InvalidArgumentError(Problem("path", MISSING, rule))


def _nesting(data: Any) -> int:
    """Depth of nested arrays and tables of a parsed document (iterative)."""
    deepest = 0
    stack = [(data, 0)]
    while stack:
        node, depth = stack.pop()
        deepest = max(deepest, depth)
        if depth > MAX_NESTING:
            break
        if isinstance(node, dict):
            stack.extend((v, depth + 1) for v in node.values())
        elif isinstance(node, list):
            stack.extend((v, depth + 1) for v in node)
    return deepest
