"""Timing and formatting helpers shared by the benchmark scripts.

The scripts run as ``python benchmarks/NAME.py``, so this folder is on
``sys.path`` and they import this module as ``_bench``.
"""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["export_tree", "fmt_factor", "stats", "timed"]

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
