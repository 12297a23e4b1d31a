"""The local process pool of a sweep: started cleanly or not at all.

Three guarantees of :func:`~mpsensor.sweep.run_sweep`'s default executor:

- **The main guard.** A spawned worker re-imports the script that started
  the pool (as ``__mp_main__``).  A script that calls ``run_sweep`` at its
  top level, without ``if __name__ == "__main__":``, would call it again in
  every worker.  :func:`refuse_in_spawned_child` makes that inner call end
  the worker at once (status :data:`REIMPORT_EXIT`, no traceback, no file
  touched) and :func:`start_pool` waits for one worker to start before the
  records file is touched, so the parent raises one line
  (:class:`~mpsensor.sweep.MainGuardError`) and the file is left as it was.
- **Workers die with their parent.** Each worker asks the kernel to kill it
  when its parent dies (Linux ``PR_SET_PDEATHSIG``) and watches its parent's
  pid (every other system): a ``SIGKILL`` of the sweep leaves no worker, and
  the resource tracker, whose last writers were the workers, then exits.
- **Ctrl-C stops cleanly.** Workers ignore ``SIGINT`` (the terminal sends it
  to the whole process group): only the parent sees it, and
  :func:`stop_pool` ends the workers without waiting for their games.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator

from mpsensor.errors import MpsensorError

__all__ = [
    "REIMPORT_EXIT",
    "MainGuardError",
    "interrupt_as_future",
    "refuse_in_spawned_child",
    "start_pool",
    "stop_pool",
]

#: The exit status of a worker that re-imported an unguarded script.
REIMPORT_EXIT = 87

#: The one line of :class:`~mpsensor.sweep.MainGuardError`.
GUARD_RULE = (
    "the worker processes re-ran the script that called run_sweep: put the call under"
    ' `if __name__ == "__main__":` (or use executor="serial"); the records file was not touched'
)


#: The one line of :class:`~mpsensor.sweep.MainGuardError` when the main script
#: has no file the workers could run (``python -`` reads it from standard input).
NO_FILE_RULE = (
    "the worker processes cannot start: they re-run the main script, and {path!r} is not"
    " a file (a script read from standard input): save it to a file, with the call under"
    ' `if __name__ == "__main__":`, or use executor="serial"; the records file was not touched'
)


class MainGuardError(MpsensorError, RuntimeError):
    """A process pool started from a module that its spawned workers re-import
    (a script without ``if __name__ == "__main__":``, or one read from
    standard input, which they cannot re-run)."""


def _unrunnable_main() -> str | None:
    """The main script's path when spawned workers would fail to run it, else None.

    A spawned worker runs the parent's ``__main__`` again from its file
    (``multiprocessing.spawn``: by module name under ``python -m``, by path for
    a script, not at all for ``python -c`` or an interactive session); a
    script read from standard input has the path ``"<stdin>"``, which is no
    file, and every worker would die with ``FileNotFoundError``."""
    main = sys.modules.get("__main__")
    if getattr(getattr(main, "__spec__", None), "name", None) is not None:
        return None
    path = getattr(main, "__file__", None)
    if path is None:
        return None
    return None if os.path.isfile(path) else str(path)


def in_spawned_child_import() -> bool:
    """Whether this process is a spawned child still importing its parent's
    ``__main__`` (multiprocessing's own test, ``_inheriting``)."""
    return bool(getattr(multiprocessing.current_process(), "_inheriting", False))


def refuse_in_spawned_child() -> None:
    """End this process at once when it is a spawned worker re-running an
    unguarded script (called first by ``run_sweep``): status
    :data:`REIMPORT_EXIT`, nothing printed, no file opened."""
    if in_spawned_child_import():
        sys.stderr.flush()
        os._exit(REIMPORT_EXIT)


# --------------------------------------------------------------------------
# the workers


def _set_parent_death_signal() -> None:
    """Linux: SIGKILL this process when its parent dies (best effort)."""
    if not sys.platform.startswith("linux"):
        return
    with contextlib.suppress(OSError, AttributeError):
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG = 1


def _watch_parent(parent: int, period: float = 0.5) -> None:
    while True:
        if os.getppid() != parent:
            os._exit(1)
        time.sleep(period)


def init_worker(parent: int) -> None:
    """A pool worker's initializer: ignore SIGINT, die with the parent ``parent`` (a pid)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _set_parent_death_signal()
    if os.getppid() != parent:  # the parent died before the death signal was set
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


def _probe() -> int:
    return os.getpid()


@contextlib.contextmanager
def _sigint_held() -> Iterator[None]:
    """SIGINT blocked in this thread while workers are spawned.

    A spawned child inherits the mask, so a Ctrl-C (sent to the whole process
    group) during its start-up stays pending there instead of printing its
    traceback, and its initializer, which ignores SIGINT, discards it.  This
    process does not lose it: the kernel hands it to a thread that does not
    block it (Python then raises ``KeyboardInterrupt`` in the main thread) or
    keeps it pending until the window closes.  Before session 34 SIGINT was
    *ignored* in the window, and a Ctrl-C there was lost: the sweep played on
    (once in 579 interrupted sweeps of a stress loop; blocked in this thread
    with the action still "ignore", once in 100, presumably handed to a native
    thread such as the BLAS pool's; blocked alone, 0 in 90).  Without
    ``pthread_sigmask`` (Windows): ignored, as before.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    mask = getattr(signal, "pthread_sigmask", None)
    if mask is None:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            yield
        finally:
            signal.signal(signal.SIGINT, previous)
        return
    held = mask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        mask(signal.SIG_SETMASK, held)  # a Ctrl-C held meanwhile is delivered now


@contextlib.contextmanager
def interrupt_as_future() -> Iterator[cf.Future]:
    """While active (in the main thread), a Ctrl-C completes the yielded future
    instead of raising ``KeyboardInterrupt`` wherever the main thread is.

    Waited on together with a pool's futures (``as_completed``), it wakes the
    wait at once, and the caller raises ``KeyboardInterrupt`` at a point of its
    choosing.  Why: a ``KeyboardInterrupt`` raised while the main thread holds
    a future's lock (``as_completed`` takes every future's lock in turn, and
    ``result`` takes one) leaves that lock held, and the pool's manager thread,
    cancelling that future when the pool is stopped, blocks on it for ever; the
    interpreter's exit then waits for that thread (seen in a stress loop of
    interrupted sweeps: the manager thread in ``Future.cancel``, the main thread
    in ``concurrent.futures``' exit handler).  The handler only sets an event;
    a relay thread completes the future, so the handler takes no lock that the
    main thread may hold.  Elsewhere than the main thread: a future never
    completed, SIGINT untouched.
    """
    sentinel: cf.Future = cf.Future()
    if threading.current_thread() is not threading.main_thread():
        yield sentinel
        return
    fired, closing = threading.Event(), threading.Event()

    def relay() -> None:
        fired.wait()
        if not closing.is_set():
            sentinel.set_result(None)

    def handler(signum, frame) -> None:  # noqa: ARG001 (the signal module's signature)
        fired.set()

    thread = threading.Thread(target=relay, name="mpsensor-interrupt-relay", daemon=True)
    thread.start()
    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield sentinel
    finally:
        signal.signal(signal.SIGINT, previous)
        if not fired.is_set():
            closing.set()
            fired.set()
        thread.join(1.0)


def submit(pool: cf.Executor, fn, *args) -> cf.Future:
    """``pool.submit(fn, *args)`` with SIGINT held while it may spawn a worker
    (a process pool not yet full; :func:`_sigint_held`)."""
    procs = getattr(pool, "_processes", None)
    if procs is None or len(procs) >= getattr(pool, "_max_workers", 0):
        return pool.submit(fn, *args)
    with _sigint_held():
        return pool.submit(fn, *args)


def start_pool(workers: int) -> cf.ProcessPoolExecutor:
    """A spawn-context process pool of ``workers`` processes, one of which has
    started (ran its initializer and a probe task).

    Raises
    ------
    MainGuardError
        A worker re-imported an unguarded script (status :data:`REIMPORT_EXIT`),
        or the main script is no file a worker could run (read from standard
        input), found before any worker starts.
    RuntimeError
        Another failure to start a worker (its first line).
    """
    missing = _unrunnable_main()
    if missing is not None:
        raise MainGuardError(NO_FILE_RULE.format(path=missing))
    ctx = multiprocessing.get_context("spawn")
    pool = cf.ProcessPoolExecutor(
        max_workers=workers, mp_context=ctx, initializer=init_worker, initargs=(os.getpid(),)
    )
    try:
        probe = submit(pool, _probe)
        procs = list((getattr(pool, "_processes", None) or {}).values())  # spawned by submit
        probe.result()
    except cf.process.BrokenProcessPool as exc:
        codes = _exit_codes(pool, procs)
        if REIMPORT_EXIT in codes:
            raise MainGuardError(GUARD_RULE) from None
        raise RuntimeError(f"the sweep's worker processes did not start ({exc})") from None
    except BaseException:
        stop_pool(pool)
        raise
    return pool


def _exit_codes(pool: cf.ProcessPoolExecutor, procs: list, timeout: float = 10.0) -> list:
    """The exit statuses of a broken pool's workers ``procs``, once known.

    The pool's manager thread reaps the dead workers; until it has, a worker's
    ``exitcode`` can read ``None`` (its ``waitpid`` raced ours), so the thread is
    joined first (``shutdown(wait=True)`` of a broken pool returns once it has
    cleaned up) and the statuses polled until set."""
    pool.shutdown(wait=True, cancel_futures=True)
    stop_pool(pool)
    deadline = time.monotonic() + timeout
    while any(p.exitcode is None for p in procs) and time.monotonic() < deadline:
        time.sleep(0.01)
    return [p.exitcode for p in procs]


#: Seconds :func:`stop_pool` waits for the pool's manager thread, at most.
MANAGER_WAIT = 2.0


def stop_pool(pool: cf.ProcessPoolExecutor, timeout: float = 5.0) -> None:
    """End a pool now: pending games cancelled, running workers terminated.

    Then the pool's manager thread is given :data:`MANAGER_WAIT` (within
    ``timeout``) to finish its own teardown, so that it is done before the interpreter exits.  Why:
    once in 215 interrupted sweeps of a stress loop (before this wait; 0 in
    554 after) the command's last line was followed by ``OSError: [Errno 9]
    Bad file descriptor``; the rest
    of that output was not captured, and the cause named here is a
    presumption: at exit, Python 3.11's ``concurrent.futures`` wakes every
    manager thread's pipe without the lock that the thread takes to close it.
    A teardown that deadlocks (as in CPython gh-125451) is left to the
    console's exit guard (:mod:`mpsensor._console`)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    manager = getattr(pool, "_executor_manager_thread", None)  # cleared by the shutdown
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        with contextlib.suppress(Exception):
            p.terminate()
    deadline = time.monotonic() + timeout
    for p in procs:
        with contextlib.suppress(Exception):
            p.join(max(0.0, deadline - time.monotonic()))
            if p.is_alive():
                p.kill()
    if isinstance(manager, threading.Thread) and manager is not threading.current_thread():
        manager.join(min(MANAGER_WAIT, max(0.0, deadline - time.monotonic())))
