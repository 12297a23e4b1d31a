"""Argument checks shared by the numerical modules (layer 0, private).

Every check raises ``ValueError`` with a message that names the argument, the
rule and the offending value, e.g. ``radii[2]: must be > 0, got -1.0``.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

__all__ = [
    "check_choice",
    "check_int",
    "check_positive",
    "check_points",
    "check_radii",
    "check_real",
]


def _fail(name: str, rule: str, value: Any) -> None:
    raise ValueError(f"{name}: {rule}, got {value!r}")


def check_real(name: str, value: Any) -> float:
    """Return ``value`` as a finite float (booleans are not numbers)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        _fail(name, "must be a real number", value)
    x = float(value)
    if not math.isfinite(x):
        _fail(name, "must be finite", value)
    return x


def check_positive(name: str, value: Any, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a finite float that is > 0 (or >= 0)."""
    x = check_real(name, value)
    if allow_zero and x < 0:
        _fail(name, "must be >= 0", value)
    if not allow_zero and x <= 0:
        _fail(name, "must be > 0", value)
    return x


def check_int(name: str, value: Any, *, minimum: int | None = None) -> int:
    """Return ``value`` as an int (integral numpy types accepted, bool not)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        _fail(name, "must be an integer", value)
    n = int(value)
    if minimum is not None and n < minimum:
        _fail(name, f"must be >= {minimum}", value)
    return n


def check_choice(name: str, value: Any, choices: tuple[str, ...]) -> str:
    """Return ``value`` if it is one of ``choices``."""
    if value not in choices:
        _fail(name, "must be one of " + ", ".join(repr(c) for c in choices), value)
    return value


def check_points(name: str, value: Any, *, n: int | None = None) -> np.ndarray:
    """Return ``value`` as a finite float array of shape ``(n, 2)``.

    A single point of shape ``(2,)`` is accepted and returned as ``(1, 2)``.
    """
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        _fail(name, "must be an array of shape (n, 2) of numbers", value)
    if a.ndim == 1 and a.shape[0] == 2:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != 2:
        _fail(name, "must have shape (n, 2)", f"array of shape {a.shape}")
    if n is not None and a.shape[0] != n:
        _fail(name, f"must have {n} rows", f"array of shape {a.shape}")
    bad = ~np.isfinite(a).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        _fail(f"{name}[{i}]", "must be finite", a[i].tolist())
    return a


def check_radii(name: str, value: Any, n: int) -> np.ndarray:
    """Return radii as a float array of shape ``(n,)`` (a scalar is broadcast)."""
    try:
        r = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        _fail(name, "must be a number or an array of numbers", value)
    if r.ndim == 0:
        r = np.full(n, float(r))
    if r.shape != (n,):
        _fail(name, f"must be a scalar or have shape ({n},)", f"array of shape {r.shape}")
    for i, x in enumerate(r):
        if not math.isfinite(x):
            _fail(f"{name}[{i}]", "must be finite", float(x))
        if x <= 0:
            _fail(f"{name}[{i}]", "must be > 0", float(x))
    return r
