"""The parser of the ``mpsensor`` command and its entry point :func:`main`.

Each subcommand is one module of :mod:`mpsensor.cli` with a ``register(sub,
common)`` that adds its parser (and sets ``func``, the body) and a
``run(args)`` that parses nothing, calls the library and prints; a new
command is one module plus its line in ``COMMANDS``.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from collections.abc import Sequence

import mpsensor.cli.bounds as bounds_command
import mpsensor.cli.coverage as coverage_command
import mpsensor.cli.decompose as decompose_command
import mpsensor.cli.place as place_command
import mpsensor.cli.replay as replay_command
import mpsensor.cli.report as report_command
import mpsensor.cli.run as run_command
import mpsensor.cli.sweep as sweep_command
from mpsensor import __version__
from mpsensor._interrupt import catching
from mpsensor.cli._common import (
    EXIT_FAILURE,
    EXIT_INTERRUPTED,
    EXIT_USAGE,
    CommandListFormatter,
    Parser,
    check_paths,
    command_logging,
    common_options,
    log,
    printable,
)
from mpsensor.errors import MpsensorError

__all__ = ["COMMANDS", "build_parser", "main", "numbered"]

#: The subcommands' modules, in the order ``mpsensor --help`` lists them.
COMMANDS = (
    coverage_command,
    bounds_command,
    place_command,
    decompose_command,
    run_command,
    sweep_command,
    report_command,
    replay_command,
)


_INDEX = re.compile(r"\b(sensors|targets)\[(\d+)\]")


def numbered(message: str) -> str:
    r"""Each line of an error that names ``sensors[i]`` or ``targets[j]`` (the
    file's 0-based array index) followed by the numbers of the tables (from 1).

    Examples
    --------
    >>> numbered("sensors[0].radius: must be > 0, got -1.0")
    'sensors[0].radius: must be > 0, got -1.0 (sensor 1)'
    >>> numbered("2 problems:\n  targets[1].speed: must be > 0, got 0.0")
    '2 problems:\n  targets[1].speed: must be > 0, got 0.0 (target 2)'
    """
    lines = []
    for line in message.splitlines():
        seen = dict.fromkeys(f"{k[:-1]} {int(i) + 1}" for k, i in _INDEX.findall(line))
        lines.append(f"{line} ({', '.join(seen)})" if seen else line)
    return "\n".join(lines)


def _located(exc: Exception) -> str:
    """The error's message (:func:`numbered`), led by the file it came from
    when a loader recorded it (``exc.source``) and the message does not name it."""
    text = numbered(str(exc))
    source = getattr(exc, "source", "")
    if source and str(source) not in text:
        text = f"{printable(source)}: {text}"
    return text


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``mpsensor`` command."""
    parser = Parser(
        prog="mpsensor",
        description="Mobile sensor networks that detect and intercept moving targets.",
        formatter_class=CommandListFormatter,
        epilog="mpsensor COMMAND --help shows the options of a command.",
    )
    parser.add_argument("--version", action="version", version=f"mpsensor {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    common = [common_options()]
    for command in COMMANDS:
        command.register(sub, common)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``mpsensor`` console script; returns the exit status.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status, the same rule for every command:

        - 0: the command ran and printed its result; a game that ended with
          targets escaped (``run``, ``sweep``), a placement that is feasible
          but not certified optimal (``place``, a warning) are results;
        - 2 (:data:`~mpsensor.cli.EXIT_USAGE`): bad input, one line naming the flag or the
          file's key, before any work; so is work above the work budget
          (:mod:`mpsensor.budget`; the line names the value, the estimate, the
          limit and ``MPSENSOR_WORK_BUDGET``); argparse also exits 2 on an
          unknown option after showing the subcommand's usage;
        - 3 (:data:`~mpsensor.cli.EXIT_NEGATIVE`): the command ran to its end and its result
          is negative, said in one line on stderr after the results: ``place``
          found no feasible placement (each method's status in the table says
          why; ``--write-scenario`` is not written, ``--json`` and ``--plot``
          are), ``sweep``: every game failed, ``replay``: a game differs from
          its record;
        - 1 (:data:`~mpsensor.cli.EXIT_FAILURE`): the operating system failed the command (a
          full disk, a refused write, a closed pipe);
        - 130 (:data:`~mpsensor.cli.EXIT_INTERRUPTED`): Ctrl-C, one line.

        ``coverage``, ``bounds``, ``decompose`` and ``run`` have no negative
        result: valid input gives 0.
    """
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    command = parser._subparsers._group_actions[0].choices[args.command]  # type: ignore[union-attr]
    if extra:  # the usage of the subcommand, not of mpsensor
        command.error(f"unrecognized arguments: {' '.join(extra)}")
    with command_logging(args.command, args.verbose, args.quiet):
        log.debug("mpsensor %s, Python %s", __version__, sys.version.split()[0])
        try:
            check_paths(command, args)
            with catching():  # Ctrl-C reaches through CasADi's solvers (mpsensor._interrupt)
                return args.func(args)
        except KeyboardInterrupt:
            print(f"mpsensor {args.command}: interrupted (Ctrl-C)", file=sys.stderr)
            return EXIT_INTERRUPTED
        except (MpsensorError, ValueError) as exc:
            log.debug("the error's traceback", exc_info=True)
            print(f"mpsensor {args.command}: error: {_located(exc)}", file=sys.stderr)
            return EXIT_USAGE
        except BrokenPipeError:  # the reader left (`| head`): stop quietly, as a filter does
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no flush error at exit
            return EXIT_FAILURE
        except OSError as exc:  # the disk, not the input: one line, status 1
            log.debug("the error's traceback", exc_info=True)
            what = f"{exc.strerror or exc}" + (f": {exc.filename!r}" if exc.filename else "")
            print(f"mpsensor {args.command}: error: {what}", file=sys.stderr)
            return EXIT_FAILURE
