"""Timing, formatting and provenance helpers shared by the benchmark scripts.

The scripts run as ``python benchmarks/NAME.py``, so this folder is on
``sys.path`` and they import this module as ``_bench``.

Every JSON file a script writes into ``benchmarks/results/`` carries a
``"provenance"`` entry, made the one way: ``prov = provenance()`` when the
script starts, ``"provenance": finish(prov)`` in the record it writes (the
commit and state of the measured tree, the date, the command, the machine and
its load before and after, the wall time).
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime as _dt
import os
import platform
import shlex
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np


def _versions() -> dict[str, Any]:
    """The package versions of the record (imported on use, as ``git_output``)."""
    from mpsensor.sweep.provenance import versions

    return versions()


__all__ = [
    "association_fields",
    "export_tree",
    "finish",
    "fmt_factor",
    "git_state",
    "provenance",
    "stats",
    "timed",
]

#: The repository the scripts belong to.
ROOT = Path(__file__).resolve().parents[1]


def stats(times: list[float]) -> dict[str, Any]:
    """Median, extremes and quartiles of repeated timings, seconds."""
    a = np.asarray(times, dtype=float)
    q1, med, q3 = np.percentile(a, [25.0, 50.0, 75.0])
    return {
        "median_s": float(med),
        "min_s": float(a.min()),
        "max_s": float(a.max()),
        "q1_s": float(q1),
        "q3_s": float(q3),
        "iqr_s": float(q3 - q1),
        "repeats": int(a.size),
        "times_s": a.tolist(),
    }


def timed(fn: Callable[[], Any], repeats: int) -> tuple[Any, dict[str, Any]]:
    """One warm-up call, then ``repeats`` timed calls; (warm-up result, stats)."""
    result = fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return result, stats(times)


def fmt_factor(f: float, over: bool) -> str:
    """Format a factor so that a value > 1 never prints as 1 (or below)."""
    for digits in range(2, 8):
        s = f"{f:.{digits}f}" if f < 10 else f"{f:.{max(0, digits - 2)}f}"
        if not over or float(s) > 1.0:
            return s
    return repr(f)


def export_tree(rev: str, into: Path, *, package_only: bool = False) -> str:
    """A revision's tree (``git archive``) extracted into ``into``: the "before" side of a
    before/after benchmark run side by side.  ``package_only``: only ``mpsensor/``,
    byte-compiled (so that start-up timings do not pay for compiling it).  Returns the
    full commit id."""
    git = ["git", "-C", str(ROOT)]
    full = subprocess.run(
        [*git, "rev-parse", rev], capture_output=True, text=True, check=True
    ).stdout.strip()
    archive = subprocess.run(
        [*git, "archive", full, *(["mpsensor"] if package_only else [])], capture_output=True
    )
    archive.check_returncode()
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive.stdout, check=True)
    if package_only:
        subprocess.run(
            [sys.executable, "-m", "compileall", "-q", str(into / "mpsensor")], check=True
        )
    return full


#: Left out of the ``dirty`` flag: the benchmarks' own output folder.
_RESULTS = "benchmarks/results"


def git_state(root: Path) -> tuple[str, bool | None]:
    """``(commit, dirty)`` of the git work tree whose top folder is ``root``.

    Parameters
    ----------
    root : Path
        The folder that holds the imported ``mpsensor/`` package.

    Returns
    -------
    commit : str
        The 40 hex digits of ``HEAD``, or ``"unknown"`` when ``root`` is not
        the top of a git work tree (an exported tree, an installed wheel) or
        git fails.
    dirty : bool or None
        Whether ``git status --porcelain`` lists anything (modified, staged
        or untracked files) outside ``benchmarks/results/``; None with an
        unknown commit.
    """
    root = Path(root).resolve()
    # imported on use: a benchmark's worker may import this module with a
    # baseline tree's mpsensor first on sys.path (one without these helpers)
    from mpsensor.sweep.provenance import git_output

    top = git_output(root, "rev-parse", "--show-toplevel")
    commit = git_output(root, "rev-parse", "HEAD") if top is not None else None
    if top is None or Path(top).resolve() != root or not commit:
        return "unknown", None
    status = git_output(root, "status", "--porcelain", "--", ".", f":(exclude){_RESULTS}")
    return commit, None if status is None else bool(status)


def _load() -> list[float] | None:
    """The 1-, 5- and 15-minute load averages (None where the OS has none)."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        return None


def provenance(argv: Sequence[str] | None = None, *, root: Path | None = None) -> dict[str, Any]:
    """Where a benchmark record comes from; call it when the script starts.

    Parameters
    ----------
    argv : sequence of str, optional
        The command line after the interpreter, script first (default
        ``sys.argv``); a ``main(argv)`` called with a list passes
        ``[script, *argv]``.
    root : Path, optional
        The tree to describe (default: the folder holding the imported
        ``mpsensor`` package, i.e. the code measured).

    Returns
    -------
    dict
        ``commit`` (40 hex digits or ``"unknown"``), ``dirty`` (bool, None
        outside git; see :func:`git_state`), ``package_root``, ``date``
        (UTC, ISO 8601, milliseconds), ``command`` (shell-quoted, with the
        interpreter), ``cwd``, ``machine`` (``cpus``, ``cpus_available``,
        ``python``, ``platform``), ``versions`` (installed versions of
        mpsensor, numpy, scipy, casadi, shapely) and ``load_at_start`` (the
        1-, 5-, 15-minute load averages, or None).  :func:`finish` adds the
        load at the end and the wall time.
    """
    if root is None:
        import mpsensor

        root = Path(mpsensor.__file__).resolve().parents[1]
    commit, dirty = git_state(root)
    try:
        available: int | None = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        available = None
    return {
        "commit": commit,
        "dirty": dirty,
        "package_root": str(Path(root).resolve()),
        "date": _dt.datetime.now(_dt.UTC).isoformat(timespec="milliseconds"),
        "command": shlex.join([sys.executable, *(sys.argv if argv is None else argv)]),
        "cwd": os.getcwd(),
        "machine": {
            "cpus": os.cpu_count(),
            "cpus_available": available,
            "python": platform.python_version(),
            "platform": platform.platform(),
        },
        "versions": _versions(),
        "load_at_start": _load(),
    }


def finish(prov: dict[str, Any]) -> dict[str, Any]:
    """``prov`` (from :func:`provenance`) completed when the script is about to write.

    Returns
    -------
    dict
        A copy of ``prov`` with ``load_at_end`` (the 1-, 5-, 15-minute load
        averages, or None) and ``wall_s`` (seconds since ``prov["date"]``).
    """
    started = _dt.datetime.fromisoformat(prov["date"])
    wall = (_dt.datetime.now(_dt.UTC) - started).total_seconds()
    return {**prov, "load_at_end": _load(), "wall_s": round(wall, 3)}


@contextlib.contextmanager
def association_fields(**fields: Any):
    """Inside: the games' association settings with ``fields`` replaced (patches
    :func:`mpsensor.sim.network.association_settings`, a benchmark's one-change
    switch such as ``likelihood_ties=True``); restored on exit."""
    import mpsensor.sim.network as network

    orig = network.association_settings

    def settings(scenario, config):
        return dataclasses.replace(orig(scenario, config), **fields)

    network.association_settings = settings
    try:
        yield None
    finally:
        network.association_settings = orig
