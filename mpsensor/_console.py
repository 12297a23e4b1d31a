"""The ``mpsensor`` console script and ``python -m mpsensor``: a Ctrl-C at any
moment, also while the command line's modules are still being imported (about
0.2 s, before :func:`mpsensor.cli.main` can catch it), ends with one line and
exit status 130 instead of a traceback.

This module imports nothing of its own at load time (``mpsensor/__init__`` is
lazy), so the window left is the interpreter's own start-up.

After an interrupted command the interpreter's exit is bounded
(:func:`_exit_guard`).  In stress loops of interrupted sweeps some exits
waited for ever for a process pool's manager thread (deadlocked on a future's
lock kept by the interrupted main thread: prevented since by
:func:`mpsensor.sweep.pool.interrupt_as_future`); CPython gh-125451 (fixed in
3.12.8 and 3.13.1, not in 3.11) is another such teardown deadlock.  The guard
bounds what is not prevented.
"""

from __future__ import annotations

import os
import sys
import threading
import time

__all__ = ["main"]

#: The exit status of a Ctrl-C (128 + SIGINT), as :data:`mpsensor.cli.EXIT_INTERRUPTED`.
_INTERRUPTED = 130

#: Seconds the interpreter may take to exit after an interrupted command
#: before :func:`_exit_guard` ends the process (its normal exit takes < 1 s).
EXIT_GRACE = 5.0


def _exit_guard(status: int, grace: float | None = None) -> None:
    """End the process with ``status`` if it is still alive ``grace`` seconds
    (default :data:`EXIT_GRACE`) from now: a daemon thread, which keeps running
    while the interpreter's exit joins the other threads and runs its exit
    handlers, and dies with a normal exit."""
    grace = EXIT_GRACE if grace is None else grace

    def guard() -> None:
        time.sleep(grace)
        try:
            print(
                f"mpsensor: the interpreter did not exit within {grace:g} s of the interrupt "
                "(a worker pool's teardown); exiting",
                file=sys.stderr,
                flush=True,
            )
        finally:
            os._exit(status)

    threading.Thread(target=guard, name="mpsensor-exit-guard", daemon=True).start()


def main(argv: list[str] | None = None) -> int:
    """Run the ``mpsensor`` command (:func:`mpsensor.cli.main`) with arguments
    ``argv`` (default ``sys.argv[1:]``); its exit status."""
    try:
        from mpsensor.cli.parser import main as run

        status = run(argv)
    except KeyboardInterrupt:  # before (or after) the command's own handler
        print("mpsensor: interrupted (Ctrl-C)", file=sys.stderr)
        status = _INTERRUPTED
    if status == _INTERRUPTED:
        _exit_guard(status)
    return status
