"""The example scenarios and sweep specs that ship with the package (layer 1).

The files live in the repository's ``problems/`` folder (the one source);
building the wheel copies their ``*.toml`` files into the package as
``mpsensor/_problems/`` (``setup.py``'s ``build_py`` step), so the same
names work from a clone, an editable install and an installed wheel:

>>> from mpsensor import examples
>>> examples.path("scenario2").name
'scenario2.toml'
>>> "sweeps/smoke" in examples.names()
True

A name is the file's path below ``problems/`` without ``.toml``
(``"scenario2"``, ``"sweeps/smoke"``); ``mpsensor run --example scenario2``
(every command that reads a scenario takes ``--example``) uses the same names.
"""

from __future__ import annotations

import difflib
from pathlib import Path

from mpsensor._validation import fail

__all__ = ["SUFFIX", "SWEEPS", "folder", "names", "path"]

#: The suffix of an example file (left out of its name).
SUFFIX = ".toml"
#: The folder of the sweep specs (their names start with ``"sweeps/"``).
SWEEPS = "sweeps"


def folder() -> Path:
    """The folder that holds the example files.

    Returns
    -------
    pathlib.Path
        ``mpsensor/_problems`` in an installed wheel, else the ``problems/``
        folder of the clone the package is imported from.

    Raises
    ------
    FileNotFoundError
        Neither folder exists (a package built without its data).
    """
    here = Path(__file__).resolve().parent
    for candidate in (here / "_problems", here.parent / "problems"):
        if (candidate / f"scenario2{SUFFIX}").is_file():
            return candidate
    raise FileNotFoundError(
        f"mpsensor's example files are missing (looked in {here / '_problems'} and "
        f"{here.parent / 'problems'})"
    )


def names(kind: str | None = None) -> tuple[str, ...]:
    """The names of the example files, sorted.

    Parameters
    ----------
    kind : {None, "scenario", "sweep"}, optional
        Every file (default), the scenarios only (``"scenario2"``, ...) or the
        sweep specs only (``"sweeps/smoke"``, ...).

    Returns
    -------
    tuple of str
    """
    root = folder()
    every = sorted(p.relative_to(root).with_suffix("").as_posix() for p in root.rglob(f"*{SUFFIX}"))
    if kind is None:
        return tuple(every)
    if kind not in ("scenario", "sweep"):
        fail("kind", "must be one of None, 'scenario', 'sweep'", kind)
    return tuple(n for n in every if n.startswith(f"{SWEEPS}/") == (kind == "sweep"))


def path(name: str, *, flag: str = "name", kind: str | None = None) -> Path:
    """The file of the example ``name``.

    Parameters
    ----------
    name : str
        ``"scenario2"``, ``"sweeps/smoke"``, ... (see :func:`names`); a
        trailing ``.toml`` is accepted.
    flag : str, optional
        The name used in an error message (the command line passes ``"--example"``).
    kind : {None, "scenario", "sweep"}, optional
        Accept only the names of :func:`names` of this kind.

    Returns
    -------
    pathlib.Path
        The TOML file (read it with :func:`mpsensor.io.load_scenario` or
        :func:`mpsensor.sweep.load_sweep_spec`).

    Raises
    ------
    mpsensor.InvalidArgumentError
        ``name: must be one of ... (did you mean '...'?), got '...'`` for an
        unknown name (the closest names by ``difflib``).
    """
    known = names(kind)
    key = str(name).removesuffix(SUFFIX)
    if key not in known:
        close = difflib.get_close_matches(key, known, n=3, cutoff=0.6)
        hint = f" (did you mean {' or '.join(repr(c) for c in close)}?)" if close else ""
        fail(flag, f"must be one of {', '.join(known)}{hint}", name)
    return folder() / f"{key}{SUFFIX}"
