"""Ctrl-C that reaches through a solver (layer 0, private).

CasADi catches a ``KeyboardInterrupt`` raised inside an ``nlpsol`` or
``rootfinder`` call and returns a failed status (IPOPT:
``NonIpopt_Exception_Thrown``), so a Ctrl-C during a placement was swallowed:
the start counted as a solver error and the next start ran.  While
:func:`catching` is active (the command-line tool wraps every command in it)
SIGINT is recorded before it raises as Python's default handler does, and
:func:`check`, called by every translation of a CasADi solver's status
(:func:`mpsensor.status.from_nlpsol`, the root finders), raises it again once
the solver has returned.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType

__all__ = ["active", "catching", "check"]

_pending = False


def _handler(signum: int, frame: FrameType | None) -> None:
    global _pending
    _pending = True
    raise KeyboardInterrupt


@contextlib.contextmanager
def catching() -> Iterator[None]:
    """Record SIGINT while the block runs (main thread, default handler only).

    Elsewhere (a worker thread, a process that ignores SIGINT such as a sweep's
    pool worker, a handler someone else installed) it does nothing.
    """
    global _pending
    if (
        threading.current_thread() is not threading.main_thread()
        or signal.getsignal(signal.SIGINT) is not signal.default_int_handler
    ):
        yield
        return
    previous = signal.signal(signal.SIGINT, _handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        _pending = False


def check() -> None:
    """Raise ``KeyboardInterrupt`` if a Ctrl-C arrived while a solver ran."""
    global _pending
    if _pending:
        _pending = False
        raise KeyboardInterrupt


def active() -> bool:
    """Whether :func:`catching` records SIGINT now (the command-line tool)."""
    return signal.getsignal(signal.SIGINT) is _handler
