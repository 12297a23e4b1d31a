"""The processes a command leaves behind: the live members of its session.

A test starts the command with ``start_new_session=True``, so the command is
its session's leader and every process it forks (pool workers, the resource
tracker, the placement's helper) is in the session unless it makes its own.
"""

from __future__ import annotations

import os
import time

import psutil  # installed by distributed, a test dependency


def session(pid: int) -> list[psutil.Process]:
    """The live processes of the session led by ``pid`` (zombies excluded)."""
    out = []
    for p in psutil.process_iter(["pid", "status"]):
        try:
            if os.getsid(p.pid) == pid and p.info["status"] != psutil.STATUS_ZOMBIE:
                out.append(p)
        except (ProcessLookupError, PermissionError, psutil.Error):
            continue
    return out


def left_after(pid: int, seconds: float = 10.0) -> list[psutil.Process]:
    """The session's processes still alive ``seconds`` after its leader ended
    (sooner when none is left); the caller kills them before failing."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        left = session(pid)
        if not left:
            return []
        time.sleep(0.1)
    return session(pid)
