"""Timing and formatting helpers shared by the benchmark scripts.

The scripts run as ``python benchmarks/NAME.py``, so this folder is on
``sys.path`` and they import this module as ``_bench``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["fmt_factor", "stats", "timed"]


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
