"""A subprocess bounded by its CPU time, not by the wall clock.

A test that runs a command (a script of ``benchmarks/`` or ``problems/``, an
example, ``python -m mpsensor ...``) must fail on a command that runs away,
not on a busy machine: on 2 shared cores at load 13-16 a test's process got
5-10 % of a core, so a command of 30 s of CPU took over 300 s of wall time and
a ``timeout=300`` failed a correct command.  :func:`run` limits the child's CPU
time instead (``RLIMIT_CPU``: the kernel ends the child, and every process it
starts, after that many seconds of its own CPU time, at any load) and keeps a
wall-clock bound only as a backstop for a child that blocks (``WALL_FACTOR``
times the CPU bound, at least ``MIN_WALL`` seconds).
"""

from __future__ import annotations

import signal
import subprocess
import sys
from typing import Any

#: The wall-clock backstop in multiples of the CPU bound.
WALL_FACTOR = 20.0
#: The wall-clock backstop's floor, in seconds.
MIN_WALL = 1800.0

#: Sets the limit, then becomes the command (``preexec_fn`` is not safe in a
#: process with threads, as a pytest-xdist worker is: the child can deadlock).
_LIMIT = (
    "import os, resource, sys; n = int(sys.argv[1]);"
    " resource.setrlimit(resource.RLIMIT_CPU, (n, n + 5)); os.execvp(sys.argv[2], sys.argv[2:])"
)


def run(cmd: list[str], cpu: float, **kwargs: Any) -> subprocess.CompletedProcess:
    """``subprocess.run(cmd, **kwargs)`` with the CPU time of the child (and of
    each process it starts) limited to ``cpu`` seconds (POSIX ``RLIMIT_CPU``,
    then ``SIGXCPU``); a child that reaches it fails the test, naming the bound.

    ``timeout`` may not be given: the backstop is ``max(WALL_FACTOR * cpu,
    MIN_WALL)`` seconds of wall time.  ``check=True`` is honoured after the
    CPU check."""
    if "timeout" in kwargs or "preexec_fn" in kwargs:
        raise TypeError("bounded.run: sets the time bounds itself")
    check = kwargs.pop("check", False)
    limit = max(1, int(cpu + 0.999))
    wrapped = [sys.executable, "-c", _LIMIT, str(limit), *map(str, cmd)]
    proc = subprocess.run(wrapped, timeout=max(WALL_FACTOR * cpu, MIN_WALL), **kwargs)
    if proc.returncode in (-signal.SIGXCPU, -signal.SIGKILL):
        raise AssertionError(
            f"{' '.join(map(str, cmd[:3]))} ...: ended by signal {-proc.returncode}"
            f" (its bound: {limit} s of CPU time)"
        )
    if check:
        proc.check_returncode()
    return proc
