r"""A second core for the placement: one forked helper process per solve (layer 3).

The multistart's NLP starts are independent, and so are the exact gains of
two sensors' moves from the same placement and the exact values of the
configurations of one batch.  :class:`Helper` forks one process (Linux,
``fork`` start method) that inherits the built problem, its NLP and every
cache, so a task sends only its small arguments (a start, a placement)
through a pipe and runs the same code on the same inputs: the results are
bit-identical to the serial ones, and the callers replay the serial
decisions in the serial order (:mod:`mpsensor.placement.multistart`,
:mod:`mpsensor.placement.refine`).

The helper lives for one :func:`~mpsensor.placement.solve_placement` call
(:func:`helping`): it is stopped (and reaped) when the call returns or
raises, it asks the kernel to kill it if its parent dies
(``PR_SET_PDEATHSIG``) and it ignores ``SIGINT`` (a Ctrl-C reaches the
parent, which stops it).  No helper is started in a process that is itself
a child of ``multiprocessing`` (a sweep's worker: its cores are taken),
when other threads run (a fork copies their locks), without ``fork``, or
on one core; then everything runs serially, with the same results.
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import warnings
from collections.abc import Callable, Iterator
from typing import Any

__all__ = ["Helper", "Session", "available_cores", "current", "helping"]

_PR_SET_PDEATHSIG = 1


def available_cores() -> int:
    """Cores this process may run on (``os.sched_getaffinity`` where it exists)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _can_fork() -> bool:
    """Whether a helper may be forked here (module docstring)."""
    return (
        sys.platform.startswith("linux")
        and "fork" in multiprocessing.get_all_start_methods()
        and multiprocessing.parent_process() is None
        and threading.active_count() == 1
        and available_cores() >= 2
    )


def _serve(conn: Any, tasks: dict[str, Callable[..., Any]]) -> None:
    """The helper's loop: ``(name, args)`` in, ``(ok, result)`` out; ``None`` ends it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        name, args = msg
        try:
            out = (True, tasks[name](*args))
        except Exception as exc:  # noqa: BLE001 - sent back and raised in the parent
            out = (False, exc)
        conn.send(out)


class Helper:
    """One forked process that runs named tasks (module docstring).

    Parameters
    ----------
    tasks : dict of str to callable
        The tasks, inherited by the fork (never pickled); their arguments
        and results are pickled.
    """

    def __init__(self, tasks: dict[str, Callable[..., Any]]):
        self.tasks = tasks
        ctx = multiprocessing.get_context("fork")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(child, tasks), daemon=True)
        with warnings.catch_warnings():
            # Python >= 3.12 warns on fork() beside native threads; the only ones
            # here are OpenBLAS's pool, which re-creates itself after a fork
            # (pthread_atfork); Python threads rule the helper out (_can_fork).
            warnings.filterwarnings(
                "ignore", message=r"This process .* is multi-threaded", category=DeprecationWarning
            )
            try:
                self._proc.start()
            except BaseException:
                self._conn.close()
                child.close()
                raise
        child.close()
        self._busy = self._stale = False
        self.alive = True
        self.tasks_run = 0

    def _drain(self) -> None:
        """Receive and drop the result of an abandoned task."""
        if self._stale:
            self._stale = False
            try:
                self._conn.recv()
            except (EOFError, OSError):
                self.alive = False

    def submit(self, name: str, *args: Any) -> None:
        """Send task ``name(*args)`` to the helper (one at a time)."""
        if self._busy:
            raise RuntimeError("the helper already runs a task")
        self._drain()
        if not self.alive:
            return
        try:
            self._conn.send((name, args))
            self._busy = True
        except (OSError, ValueError):
            self.alive = False

    def result(self, name: str, *args: Any) -> Any:
        """The result of the task submitted with these arguments; computed
        here if the helper died (the same function, the same result)."""
        if self._busy:
            self._busy = False
            try:
                ok, out = self._conn.recv()
            except (EOFError, OSError):
                self.alive = False
            else:
                self.tasks_run += 1
                if not ok:
                    raise out
                return out
        return self.tasks[name](*args)

    def ready(self, timeout: float = 0.0) -> bool:
        """Whether the submitted task's result can be taken without waiting
        (waiting up to ``timeout`` seconds for it); True when no task is
        submitted or the helper died (:meth:`result` then computes it here)."""
        if not self._busy:
            return True
        try:
            return bool(self._conn.poll(timeout))
        except (EOFError, OSError):
            return True

    def abandon(self) -> None:
        """Drop the submitted task's result (not needed after all): received
        before the next task is sent, so the parent does not wait for it now."""
        if self._busy:
            self._busy, self._stale = False, True

    def map(self, name: str, items: list[tuple]) -> list[Any]:
        """``[tasks[name](*a) for a in items]``, every second one in the helper."""
        out: list[Any] = [None] * len(items)
        for j in range(0, len(items), 2):
            if j + 1 < len(items):
                self.submit(name, *items[j + 1])
            out[j] = self.tasks[name](*items[j])
            if j + 1 < len(items):
                out[j + 1] = self.result(name, *items[j + 1])
        return out

    def stop(self) -> None:
        """End the helper and reap it (killed if it does not end within 1 s)."""
        with contextlib.suppress(OSError, ValueError):
            if self._busy or self._stale:  # a task may still run: do not wait for it
                self._proc.kill()
            else:
                self._conn.send(None)
        self._proc.join(1.0)
        if self._proc.exitcode is None:
            self._proc.kill()
            self._proc.join()
        self._conn.close()
        self.alive = False


class Session:
    """The helper of one solve, forked on first use (``get()``) and stopped by :func:`helping`."""

    def __init__(self, owner: Any, tasks: Callable[[], dict[str, Callable[..., Any]]]):
        self.owner = owner
        self._tasks = tasks
        self.helper: Helper | None = None
        self._tried = False

    def get(self) -> Helper | None:
        """The helper, forked now if not yet (``None``: serial, or it died)."""
        if not self._tried:
            self._tried = True
            if _can_fork():
                try:
                    self.helper = Helper(self._tasks())
                except OSError:  # no process could be made (EAGAIN, ENOMEM): serial
                    self.helper = None
        h = self.helper
        return h if h is not None and h.alive and not h._busy else None


#: The session of the running solve (None: serial).
_CURRENT: list[Session | None] = [None]


def current(owner: Any) -> Helper | None:
    """The helper of the running solve of ``owner`` (a problem), if any and
    idle: forked now if not yet; ``None`` outside such a solve or while the
    helper runs a task (a caller nested in that task's overlap runs serially)."""
    s = _CURRENT[0]
    return s.get() if s is not None and s.owner is owner else None


@contextlib.contextmanager
def helping(
    owner: Any, tasks: Callable[[], dict[str, Callable[..., Any]]], enabled: bool = True
) -> Iterator[Session | None]:
    """A :class:`Session` for the ``with`` block (``None``: serial), its helper
    stopped and reaped on exit.  ``tasks()`` builds the task table when the
    helper is forked (after the caller built what it should inherit)."""
    if not enabled or _CURRENT[0] is not None:
        yield None
        return
    session = Session(owner, tasks)
    _CURRENT[0] = session
    try:
        yield session
    finally:
        _CURRENT[0] = None
        if session.helper is not None:
            session.helper.stop()
