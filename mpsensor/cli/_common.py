"""The machinery shared by the subcommands of :mod:`mpsensor.cli` (layer 6, private).

Written once for every subcommand, including those added later:

- the path checks (:mod:`mpsensor.cli._paths`: :func:`check_input_file`,
  :func:`check_output_path`, the default output folder), declared per
  argument with :meth:`Parser.add_path` and run by :func:`check_paths`
  before a command starts;
- argument errors renamed to the command-line flags (:func:`flag_names`);
- ``-q/--quiet`` and ``-v/--verbose`` (:func:`common_options`) and the
  ``mpsensor`` logger routed to stderr for one command (:func:`command_logging`);
- two-column result rows (:func:`print_rows`);
- text from the user (scenario names, ...) made harmless to a terminal:
  :func:`printable` escapes control characters (``\\x1b``), and
  :func:`command_logging` routes stdout and stderr through it for one command;
- the bound of ``--dpi`` (:func:`check_dpi`).
"""

from __future__ import annotations

import argparse
import contextlib
import difflib
import logging
import os
import re
import sys
import warnings
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, NoReturn

from mpsensor._validation import fail
from mpsensor.cli._examples import WHAT as _WHAT
from mpsensor.cli._examples import example_hint, resolve_example
from mpsensor.cli._paths import (
    MAX_FOLDER_NAME,
    PathKind,
    _regular_output,
    check_input_file,
    check_output_path,
    default_run_dir,
    safe_folder_name,
)
from mpsensor.errors import InvalidArgumentError, Problem

__all__ = [
    "EXIT_FAILURE",
    "EXIT_INTERRUPTED",
    "EXIT_NEGATIVE",
    "EXIT_USAGE",
    "MAX_DPI",
    "MAX_FOLDER_NAME",
    "MAX_GIF_DPI",
    "MAX_TOML_BYTES",
    "CommandListFormatter",
    "Parser",
    "PathKind",
    "check_dpi",
    "check_input_file",
    "check_output_path",
    "check_paths",
    "command_logging",
    "common_options",
    "default_run_dir",
    "did_you_mean",
    "flag_names",
    "log",
    "print_rows",
    "printable",
    "resolve_example",
    "safe_folder_name",
]

#: Exit status of bad input: usage, flags, files (as argparse).
EXIT_USAGE = 2
#: Exit status of an operating-system failure while running (a full disk, ...).
EXIT_FAILURE = 1
#: Exit status of a command that ran to its end with a negative result, said in
#: one line on stderr: no feasible placement (``place``: each method's status in
#: the table says why), every game of a sweep failed (``sweep``), a replayed game
#: differs from its record (``replay``).  A result, not a failure of the input
#: (2) or of the operating system (1).
EXIT_NEGATIVE = 3
#: Exit status after Ctrl-C (128 + SIGINT, the shell's convention).
EXIT_INTERRUPTED = 130

#: The logger of the command line (notes and warnings go to stderr through it).
log = logging.getLogger("mpsensor")

#: Largest TOML input (scenario, sweep spec) read, bytes: a bound on memory.
MAX_TOML_BYTES = 64 * 2**20
#: Largest ``--dpi`` of the figures: a 5.8 x 7.0 in figure is 3480 x 4200 px
#: (58 MB of RGBA) at 600 dpi.
MAX_DPI = 600
#: Largest ``--dpi`` with ``--animate``: the GIF writer keeps every frame (up to
#: 201 of 5.6 x 6.8 in, RGBA), 201 * 38.1 in^2 * 150^2 * 4 B = 0.69 GB at 150 dpi.
MAX_GIF_DPI = 150
#: Characters escaped by :func:`printable` when shown to a terminal: C0 (but
#: tab, newline and carriage return), DEL, C1, and the bidirectional overrides.
_UNSAFE = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069]")
_UNSAFE_NAME = re.compile("[\x00-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069]")


# --------------------------------------------------------------------------
# paths: the checks live in mpsensor.cli._paths; check_paths runs them


def check_paths(parser: Parser, args: argparse.Namespace) -> None:
    """Check every declared path argument of a parsed command (inputs first)."""
    resolve_example(args)
    inputs = []
    for dest, (flag, kind, max_bytes) in parser.paths.items():
        value = getattr(args, dest, None)
        if value is not None and kind is PathKind.INPUT:
            hint = example_hint(args, dest)
            if hint:
                fail(flag, f"must be an existing file (no such file{hint})", str(value))
            inputs.append(check_input_file(flag, value, max_bytes=max_bytes))
    seen: dict[Path, str] = {}
    for dest, (flag, kind, _) in parser.paths.items():
        value = getattr(args, dest, None)
        if value is None or kind is PathKind.INPUT:
            continue
        if kind is not PathKind.FOLDER:
            _regular_output(flag, str(value))  # before the link is resolved
        if kind is not PathKind.FOLDER and Path(value).is_symlink():
            # a link the user names as the file to write: its target is written
            # (replaced atomically); links inside an output folder stay errors
            value = os.path.realpath(value)
            setattr(args, dest, value)
        p = check_output_path(flag, value, kind, inputs=inputs)
        key = p.absolute()
        if key in seen:
            fail(flag, f"must differ from {seen[key]}", str(value))
        seen[key] = flag


@contextlib.contextmanager
def flag_names(names: Mapping[str, str]) -> Iterator[None]:
    """Re-raise an argument error with the command-line flags' names.

    Wrap only calls made after the input files were read and checked: an
    error raised there (a :class:`~mpsensor.errors.ScenarioError` too, for a
    scenario changed by a flag) comes from a flag, and is reported as one
    :class:`~mpsensor.errors.InvalidArgumentError` naming it.
    """
    try:
        yield
    except InvalidArgumentError as exc:
        problems = [Problem(names.get(p.path, p.path), p.value, p.rule) for p in exc.problems]
        raise InvalidArgumentError(problems) from None


def print_rows(rows: Sequence[tuple[str, str]]) -> None:
    """Print ``(name, value)`` rows as two columns, the names padded to one width
    (both through :func:`printable`)."""
    rows = [(printable(a), printable(b)) for a, b in rows]
    width = max(len(a) for a, _ in rows)
    for a, b in rows:
        print(f"{a:<{width}}  {b}")


def _escape(match: re.Match[str]) -> str:
    code = ord(match.group())
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


def printable(text: Any, *, keep_lines: bool = False) -> str:
    """``str(text)`` with the characters a terminal acts on escaped.

    Control characters (C0, DEL, C1) and the bidirectional overrides become
    ``\\xNN`` / ``\\uNNNN``, so that a name such as ``"\\x1b]0;owned\\x07"``
    shows as text instead of setting the window title.

    Parameters
    ----------
    text : Any
    keep_lines : bool
        Keep tab, newline and carriage return (for whole output, not names).

    Examples
    --------
    >>> printable("a\\x1b[2Jb\\n")
    'a\\\\x1b[2Jb\\\\x0a'
    """
    return (_UNSAFE if keep_lines else _UNSAFE_NAME).sub(_escape, str(text))


def check_dpi(flag: str, value: int | None, *, animate: bool = False) -> int | None:
    """``--dpi`` checked: an integer in ``[10, MAX_DPI]`` (``MAX_GIF_DPI`` with
    ``--animate``: a bound on memory); ``None`` passes."""
    if value is None:
        return None
    top = MAX_GIF_DPI if animate else MAX_DPI
    if value < 10:
        fail(flag, "must be >= 10", value)
    if value > top:
        fail(flag, f"must be <= {top}" + (" with --animate (memory)" if animate else ""), value)
    return value


class _Printable:
    """A text stream that escapes what a terminal would act on (:func:`printable`)."""

    def __init__(self, stream: Any) -> None:
        self._stream = stream

    def write(self, text: str) -> int:
        self._stream.write(printable(text, keep_lines=True))
        return len(text)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


class CommandListFormatter(argparse.HelpFormatter):
    """Help formatter that keeps each subcommand and its help on one line.

    argparse (3.11) sizes the name column without the extra indentation of
    subcommands, so a long name (``decompose``) pushes its help to the next
    line; this widens the column to fit every subcommand name, and never
    wraps a help text (the one-line summaries of the subcommands).
    """

    def _split_lines(self, text: str, width: int) -> list[str]:
        return [" ".join(text.split())]

    def add_argument(self, action: argparse.Action) -> None:
        super().add_argument(action)
        if action.help is not argparse.SUPPRESS:
            for sub in getattr(action, "_get_subactions", list)():
                width = len(self._format_action_invocation(sub)) + self._current_indent
                self._action_max_length = max(self._action_max_length, width + 2)


class Parser(argparse.ArgumentParser):
    """An argument parser that knows which of its arguments are paths.

    :meth:`add_path` declares a path argument (an input file, an output file,
    a figure or a folder); :func:`main` checks every declared path of the
    command before running it (:func:`check_input_file`,
    :func:`check_output_path`).
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        #: dest -> (flag shown in messages, kind, largest size of an input)
        self.paths: dict[str, tuple[str, PathKind, int | None]] = {}

    def add_path(
        self, *names: str, kind: PathKind, max_bytes: int | None = None, **kwargs: Any
    ) -> argparse.Action:
        """``add_argument`` for a path; ``kind`` says how :func:`main` checks it."""
        action = self.add_argument(*names, **kwargs)
        flag = action.option_strings[-1] if action.option_strings else action.dest
        self.paths[action.dest] = (flag, PathKind(kind), max_bytes)
        return action

    def add_scenario(self, text: str = "scenario file (TOML)") -> argparse.Action:
        """The positional ``scenario`` input file (at most :data:`MAX_TOML_BYTES`), or
        ``--example NAME``: a scenario shipped with the package (:mod:`mpsensor.examples`)."""
        return self.add_example_input("scenario", "scenario", text)

    def add_example_input(self, dest: str, kind: str, text: str) -> argparse.Action:
        """A positional TOML input file ``dest`` or ``--example NAME`` of ``kind``
        (``"scenario"`` or ``"sweep"``, see :func:`mpsensor.examples.names`)."""
        from mpsensor.examples import names

        try:
            shown = ", ".join(names(kind))
        except FileNotFoundError:  # a package built without its data: the error says so later
            shown = "none shipped"
        self.add_argument(
            "--example",
            metavar="NAME",
            help=f"a {_WHAT[kind]} shipped with mpsensor instead of a file ({shown})",
        )
        self.set_defaults(_example_input=(dest, kind))
        return self.add_path(
            dest, kind=PathKind.INPUT, max_bytes=MAX_TOML_BYTES, nargs="?", help=text
        )

    def error(self, message: str) -> NoReturn:
        """argparse's error with a ``did you mean`` for a mistyped choice or option."""
        super().error(message + did_you_mean(message, self))


def did_you_mean(message: str, parser: argparse.ArgumentParser) -> str:
    """`` (did you mean 'run'?)`` for an argparse message on a mistyped word, else ``""``.

    The word is an invalid choice (a subcommand, ``--policy``'s values, ...)
    or an unrecognized option; the candidates are the choices or the
    parser's options, the closest by :func:`difflib.get_close_matches`.

    Examples
    --------
    >>> p = argparse.ArgumentParser()
    >>> _ = p.add_argument("--seed")
    >>> did_you_mean("unrecognized arguments: --sede 3", p)
    " (did you mean '--seed'?)"
    >>> did_you_mean("argument COMMAND: invalid choice: 'rn' (choose from 'run', 'place')", p)
    " (did you mean 'run'?)"
    """
    found = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)", message)
    if found:
        word, candidates = found[1], re.findall(r"'([^']*)'", found[2])
        cutoff = 0.6
    else:
        found = re.search(r"unrecognized arguments: (.*)", message)
        words = [w.split("=")[0] for w in (found[1].split() if found else []) if w[:1] == "-"]
        if not words:
            return ""
        word = words[0]
        candidates = [o for a in parser._actions for o in a.option_strings]
        cutoff = 0.7  # higher: the shared "--" makes every two options look alike
    close = difflib.get_close_matches(word, candidates, n=2, cutoff=cutoff)
    return f" (did you mean {' or '.join(repr(c) for c in close)}?)" if close else ""


def common_options() -> argparse.ArgumentParser:
    """``-q/--quiet`` and ``-v/--verbose``, shared by every subcommand."""
    common = argparse.ArgumentParser(add_help=False)
    group = common.add_argument_group("output")
    loud = group.add_mutually_exclusive_group()
    loud.add_argument(
        "-q", "--quiet", action="store_true", help="only results, warnings and errors; no progress"
    )
    loud.add_argument(
        "-v",
        "--verbose",
        action="count",
        default=0,
        help="also debugging notes (and the traceback of an error)",
    )
    return common


class _StderrHandler(logging.StreamHandler):  # type: ignore[type-arg]
    """A handler that writes to the *current* ``sys.stderr`` (tests swap it)."""

    def __init__(self) -> None:
        super().__init__(sys.stderr)

    @property  # type: ignore[override]
    def stream(self) -> Any:
        return sys.stderr

    @stream.setter
    def stream(self, value: Any) -> None:
        pass


class _Formatter(logging.Formatter):
    def __init__(self, command: str) -> None:
        super().__init__()
        self.prefix = f"mpsensor {command}: "

    def format(self, record: logging.LogRecord) -> str:
        text = record.getMessage()
        if record.levelno >= logging.WARNING:
            text = f"{record.levelname.lower()}: {text}"
        if record.exc_info and record.levelno <= logging.DEBUG:
            text += "\n" + self.formatException(record.exc_info)
        return self.prefix + text


@contextlib.contextmanager
def command_logging(command: str, verbose: int, quiet: bool) -> Iterator[None]:
    """Route the ``mpsensor`` logger and Python warnings to stderr for one command."""
    handler = _StderrHandler()
    handler.setFormatter(_Formatter(command))
    level = logging.WARNING if quiet else logging.DEBUG if verbose else logging.INFO
    saved = (log.level, log.propagate)
    log.addHandler(handler)
    log.setLevel(level)
    log.propagate = False

    # a warning is shown once per command: one the library both logs and raises
    # (the no-targets warning), or the same text logged again (a second game, method, ...)
    logged: set[str] = set()

    def remember(record: logging.LogRecord) -> bool:
        if record.levelno < logging.WARNING:
            return True
        text = record.getMessage()
        if record.levelno == logging.WARNING and text in logged:
            return False  # errors are always shown
        logged.add(text)
        return True

    handler.addFilter(remember)

    def show(message: Any, category: type[Warning], *args: Any, **kwargs: Any) -> None:
        if str(message) not in logged:
            log.warning("%s", message)

    streams = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = _Printable(sys.stdout), _Printable(sys.stderr)
    try:
        with warnings.catch_warnings():
            warnings.showwarning = show
            yield
    finally:
        sys.stdout, sys.stderr = streams
        log.removeHandler(handler)
        log.setLevel(saved[0])
        log.propagate = saved[1]
