"""The ``mpsensor`` command line (layer 6): a package, one module per subcommand.

Subcommands::

    mpsensor coverage SCENARIO.toml   track coverage P_S^k of a scenario's sensors
    mpsensor bounds --L ... --r ...   N_min, T_u and the N_l, T_l table (Theorem 4.1)
    mpsensor place SCENARIO.toml      optimal initial placement (eq. 3.2)
    mpsensor decompose SCENARIO.toml  cells and connectivity graph (sec. 3.2)
    mpsensor run SCENARIO.toml        the detection-pursuit game (sec. 5, Algorithm 1)
    mpsensor sweep SPEC.toml          many random games (JSON Lines records), local or Dask
    mpsensor report RESULTS.jsonl     tables and figures of a sweep (Theorem 4.1 benchmark)

Conventions shared by every subcommand:

- results (tables) go to stdout; notes, warnings and progress go to stderr
  through :mod:`logging` (logger ``"mpsensor"``): ``-q/--quiet`` keeps only
  warnings and errors, ``-v/--verbose`` adds debugging notes (and the
  traceback of an error);
- bad input prints one message naming the flag and the rule to stderr and
  exits with status 2, with no traceback (an unknown option also shows the
  usage), and so does work above the work budget (:mod:`mpsensor.budget`);
  an operating-system failure while running is one line and status 1; a
  command that ran to its end with a negative result (no feasible placement,
  every game of a sweep failed, a replayed game that differs) says so in one
  line and exits with status 3; Ctrl-C is one line and status 130;
- every path is checked before any work starts (:func:`check_input_file`,
  :func:`check_output_path`: no folder where a file is written, no
  overwritten input, missing parents created only inside the working directory);
- sensors and targets are numbered from 1 wherever a person reads them
  (printed tables, messages, command-line flags, agent names and the files a
  game writes: ``events.csv``, ``summary.json``, the figures) and indexed from
  0 wherever code reads them (the Python API and the sweep records, JSON
  Lines).

A new subcommand is one module (``register`` and ``run``; a path argument
declared with ``Parser.add_path``) and its line in
``mpsensor.cli.parser.COMMANDS``.
"""

from __future__ import annotations

from mpsensor.cli._common import (
    EXIT_FAILURE,
    EXIT_INTERRUPTED,
    EXIT_NEGATIVE,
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
    "EXIT_INTERRUPTED",
    "EXIT_NEGATIVE",
    "EXIT_USAGE",
    "PathKind",
    "build_parser",
    "check_input_file",
    "check_output_path",
    "default_run_dir",
    "main",
    "safe_folder_name",
]
