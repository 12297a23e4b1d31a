"""The ``mpsensor`` console script and ``python -m mpsensor``: a Ctrl-C at any
moment, also while the command line's modules are still being imported (about
0.2 s, before :func:`mpsensor.cli.main` can catch it), ends with one line and
exit status 130 instead of a traceback.

This module imports nothing of its own at load time (``mpsensor/__init__`` is
lazy), so the window left is the interpreter's own start-up.
"""

from __future__ import annotations

import sys

__all__ = ["main"]

#: The exit status of a Ctrl-C (128 + SIGINT), as :data:`mpsensor.cli.EXIT_INTERRUPTED`.
_INTERRUPTED = 130


def main(argv: list[str] | None = None) -> int:
    """Run the ``mpsensor`` command (:func:`mpsensor.cli.main`) with arguments
    ``argv`` (default ``sys.argv[1:]``); its exit status."""
    try:
        from mpsensor.cli.parser import main as run

        return run(argv)
    except KeyboardInterrupt:  # before (or after) the command's own handler
        print("mpsensor: interrupted (Ctrl-C)", file=sys.stderr)
        return _INTERRUPTED
