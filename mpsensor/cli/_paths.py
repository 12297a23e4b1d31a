"""The path checks of the command line (layer 6, private): the one place where
a subcommand's files are checked before any work starts.

:func:`check_input_file` for inputs, :func:`check_output_path` for outputs
(which also creates and removes a file in the folder that will hold the
output, so that a folder nothing can be written to -- read-only, ``/proc``,
a full quota -- is refused before the work, not after it), the safe default
run folder (:func:`safe_folder_name`, :func:`default_run_dir`).
:func:`mpsensor.cli._common.check_paths` runs them for every path a
subcommand declares with :meth:`~mpsensor.cli._common.Parser.add_path`.
"""

from __future__ import annotations

import contextlib
import enum
import os
import re
import stat
import tempfile
from collections.abc import Sequence
from pathlib import Path

from mpsensor._validation import fail

__all__ = [
    "MAX_FOLDER_NAME",
    "PathKind",
    "check_input_file",
    "check_output_path",
    "default_run_dir",
    "safe_folder_name",
]

#: Longest folder name made from a scenario name (``runs/<name>``).
MAX_FOLDER_NAME = 100


class PathKind(enum.Enum):
    """What a path argument of a subcommand is (how :func:`main` checks it)."""

    #: An input file: a readable, non-empty regular file.
    INPUT = "input"
    #: An output file (written, replaced, or appended to).
    FILE = "file"
    #: An output figure: an output file whose suffix is a matplotlib format.
    FIGURE = "figure"
    #: An output folder (created if missing).
    FOLDER = "folder"


def check_input_file(
    flag: str, path: str | os.PathLike[str], *, max_bytes: int | None = None
) -> Path:
    """Check an input file before anything is read: the one input check.

    Parameters
    ----------
    flag : str
        The flag or argument name used in the message, e.g. ``"scenario"``.
    path : str or path-like
        The file.
    max_bytes : int, optional
        Largest size accepted (a bound on memory), bytes.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    mpsensor.InvalidArgumentError
        ``flag: rule, got 'path'``: no such file, a folder, unreadable, empty
        or too large.
    """
    p = Path(path)
    try:
        st = p.stat()
    except FileNotFoundError:
        fail(flag, "must be an existing file (no such file)", str(p))
    except OSError as exc:
        fail(flag, f"must be a readable file ({exc.strerror or exc})", str(p))
    if p.is_dir():
        fail(flag, "must be a file, not a folder", str(p))
    if not p.is_file():
        fail(flag, "must be a regular file", str(p))
    if not os.access(p, os.R_OK):
        fail(flag, "must be a readable file (permission denied)", str(p))
    if st.st_size == 0:
        fail(flag, "must not be an empty file", str(p))
    if max_bytes is not None and st.st_size > max_bytes:
        fail(flag, f"must be at most {max_bytes // 2**20} MiB ({st.st_size:,} bytes)", str(p))
    return p


def _figure_formats() -> dict[str, str]:
    from matplotlib.backend_bases import FigureCanvasBase

    return FigureCanvasBase.get_supported_filetypes()


def _inside(path: Path, folder: Path) -> bool:
    try:
        path.relative_to(folder)
    except ValueError:
        return False
    return True


def _regular_output(flag: str, text: str) -> None:
    """Refuse ``-`` (not stdout here) and a path that is, or links to, a pipe,
    a device or a socket: an output is written to a temporary file and renamed."""
    if text == "-":
        fail(flag, "must be a file name ('-' does not mean stdout; ./- names a file '-')", text)
    try:
        mode = os.stat(text).st_mode  # follows links: /dev/stdout -> a pipe, a terminal
    except (OSError, ValueError):
        return
    if stat.S_ISFIFO(mode) or stat.S_ISCHR(mode) or stat.S_ISBLK(mode) or stat.S_ISSOCK(mode):
        fail(flag, "must be a regular file (not a pipe, a device or a socket)", text)


def check_output_path(
    flag: str,
    path: str | os.PathLike[str],
    kind: PathKind = PathKind.FILE,
    *,
    inputs: Sequence[str | os.PathLike[str]] = (),
) -> Path:
    """Check an output path before any work is done: the one output check.

    An output file must not be an existing folder, an output folder not an
    existing file; an output must not be one of the ``inputs``; a figure's
    name must end in a format matplotlib writes. An output file must not be
    ``-`` nor (through links) a pipe, a device or a socket: every output is
    written to a temporary file and renamed, and the check comes before the work.
    The folder that will hold the output must be writable (a file is created
    and removed there to make sure); missing parent
    folders are created later only when they lie inside the working directory
    (nothing is written elsewhere but where the user pointed).

    Parameters
    ----------
    flag : str
        The flag named in the message, e.g. ``"--json"``.
    path : str or path-like
    kind : PathKind
        :attr:`PathKind.FILE`, :attr:`PathKind.FIGURE` or :attr:`PathKind.FOLDER`.
    inputs : sequence of path-like
        Input files the output must not replace.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    mpsensor.InvalidArgumentError
        ``flag: rule, got 'path'``.
    """
    if kind is PathKind.INPUT:
        raise ValueError("check_output_path: kind must be an output kind, got PathKind.INPUT")
    p = Path(path)
    text = str(path)
    if not text or "\0" in text:
        fail(flag, "must be a path", text)
    if kind is not PathKind.FOLDER:
        _regular_output(flag, text)
    if kind is PathKind.FOLDER:
        if p.exists() and not p.is_dir():
            fail(flag, "must be a folder, not an existing file", text)
    else:
        if p.is_dir() or text.endswith(("/", os.sep)):
            fail(flag, "must be a file, not a folder", text)
        if p.exists() and not p.is_file():
            fail(flag, "must be a regular file", text)
        for other in inputs:
            with contextlib.suppress(OSError):
                if p.exists() and p.samefile(other):
                    fail(flag, f"must not overwrite the input file {str(other)!r}", text)
    if kind is PathKind.FIGURE:
        formats = _figure_formats()
        suffix = p.suffix[1:].lower()
        if suffix not in formats:
            shown = ", ".join(f".{f}" for f in ("png", "pdf", "svg") if f in formats)
            fail(flag, f"must end in a figure format ({shown}, ...)", text)
    # the folder that holds the output, and the nearest one that exists
    holder = p.absolute().parent
    existing = holder
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        fail(flag, f"cannot be created: {str(existing)!r} is not a folder", text)
    if existing != holder and not _inside(holder, Path.cwd().absolute()):
        fail(
            flag,
            f"must be in an existing folder ({str(holder)!r} does not exist; missing "
            "folders are created only inside the working directory)",
            text,
        )
    if not os.access(existing, os.W_OK | os.X_OK):
        fail(flag, f"must be writable (folder {str(existing)!r}: permission denied)", text)
    # an existing output folder is written into; else the nearest existing folder
    _probe_writable(flag, p if kind is PathKind.FOLDER and p.is_dir() else existing, text)
    return p


def _probe_writable(flag: str, folder: Path, text: str) -> None:
    """Create and remove a file in ``folder``: the test that the output can be
    written there (``os.access`` answers yes to root for read-only mounts and
    ``/proc``, and knows nothing of quotas or full disks). Leaves nothing."""
    try:
        fd, name = tempfile.mkstemp(prefix=".mpsensor-check-", dir=folder)
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        fail(flag, f"must be writable (no file can be created in {str(folder)!r}: {reason})", text)
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(name)


def safe_folder_name(name: str, *, fallback: str = "game") -> str:
    """A scenario name made into one folder name: no separators, no ``..``.

    Characters other than letters, digits, ``.``, ``_`` and ``-`` become
    ``_``; leading and trailing dots, dashes and underscores go; at most
    ``MAX_FOLDER_NAME`` (100) characters; ``fallback`` if nothing is left.

    Examples
    --------
    >>> safe_folder_name("../../x"), safe_folder_name("/etc/passwd"), safe_folder_name("..")
    ('x', 'etc_passwd', 'game')
    >>> safe_folder_name("Scenario 2 (paper)")
    'Scenario_2_paper'
    """
    text = re.sub(r"[^A-Za-z0-9._-]+", "_", str(name)).strip("._-")[:MAX_FOLDER_NAME]
    text = text.strip("._-")
    return text or fallback


def default_run_dir(scenario_name: str | None, scenario_file: str | os.PathLike[str]) -> Path:
    """``runs/<name>`` in the working directory, for ``mpsensor run`` without ``--out``.

    The name is the scenario's ``name`` (or the file's stem) through
    :func:`safe_folder_name`, so that a name such as ``"../../x"`` or an
    absolute path never leads outside the working directory; the folder is
    checked like ``--out``.
    """
    stem = safe_folder_name(Path(scenario_file).stem)
    out = Path("runs") / safe_folder_name(scenario_name or stem, fallback=stem)
    return check_output_path("--out", out, PathKind.FOLDER)
