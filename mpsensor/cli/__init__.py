"""The ``mpsensor`` command line (layer 6): a package, one module per subcommand.

Subcommands::

    mpsensor coverage SCENARIO.toml   track coverage P_S^k of a scenario's sensors
    mpsensor bounds --L ... --r ...   N_min, T_u and the N_l, T_l table (Theorem 4.1)
    mpsensor place SCENARIO.toml      optimal initial placement (eq. 3.2)
    mpsensor decompose SCENARIO.toml  cells and connectivity graph (sec. 3.2)
    mpsensor run SCENARIO.toml        the detection-pursuit game (sec. 5, Algorithm 1)
    mpsensor sweep SPEC.toml          many random games (JSON Lines records), local or Dask
    mpsensor report RESULTS.jsonl     tables and figures of a sweep (Theorem 4.1 benchmark)

One module per subcommand (:mod:`~mpsensor.cli.coverage`,
:mod:`~mpsensor.cli.bounds`, :mod:`~mpsensor.cli.place`,
:mod:`~mpsensor.cli.decompose`, :mod:`~mpsensor.cli.run`,
:mod:`~mpsensor.cli.sweep`, :mod:`~mpsensor.cli.report`), each with its
parser (``register``) and its body (``run``); the parser and :func:`main` in
:mod:`~mpsensor.cli.parser`; the machinery shared by every subcommand, written
once for the commands added later too, in ``mpsensor.cli._common``.

Conventions shared by every subcommand:

- results (tables) go to stdout; notes, warnings and progress go to stderr
  through :mod:`logging` (logger ``"mpsensor"``): ``-q/--quiet`` keeps only
  warnings and errors (and hides progress bars), ``-v/--verbose`` adds
  debugging notes (and the traceback of an error);
- bad input (an unknown option, a missing or empty input file, an output path
  that cannot be written, a scenario file that does not validate, an
  impossible parameter) prints one message naming the flag and the rule to
  stderr and exits with status 2, with no traceback; an unknown option also
  shows the subcommand's usage; an operating-system failure while running
  (a full disk) is one line and status 1;
- every path is checked before any work starts: an input file
  (:func:`check_input_file`) must be a readable, non-empty regular file; an
  output (:func:`check_output_path`) must not be a folder where a file is
  written (or a file where a folder is), must not overwrite an input, and
  its missing parent folders are created only inside the working directory;
- sensors and targets are numbered from 1 in every table printed (the
  Python API and the files it writes are 0-based).

A new path argument is declared with ``Parser.add_path``
(``mpsensor.cli._common``) so that :func:`main` checks it up front; a new
subcommand is one module (``register`` and ``run``) and its line in
``mpsensor.cli.parser.COMMANDS``.
"""

from __future__ import annotations

from mpsensor.cli._common import (
    EXIT_FAILURE,
    EXIT_USAGE,
    PathKind,
    check_input_file,
    check_output_path,
    default_run_dir,
    safe_folder_name,
)
from mpsensor.cli.parser import build_parser, main

__all__ = [
    "EXIT_FAILURE",
    "EXIT_USAGE",
    "PathKind",
    "build_parser",
    "check_input_file",
    "check_output_path",
    "default_run_dir",
    "main",
    "safe_folder_name",
]
