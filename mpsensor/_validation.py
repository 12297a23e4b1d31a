"""The one argument-validation kit of mpsensor (layer 0, private).

Two styles, one message grammar (``"name: rule, got value"``):

- **raise-first** ``check_*`` functions, for the arguments of a function:
  each returns the normalised value or raises
  :class:`~mpsensor.errors.InvalidArgumentError` naming the argument;
- the **collect-all** :class:`Checker`, for records and files, where every
  problem is reported at once (:class:`~mpsensor.errors.ScenarioError`).

Booleans are never numbers; NaN and infinities are rejected unless a check
says otherwise.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Sequence
from enum import Enum
from typing import Any, NoReturn, TypeVar

import numpy as np
from numpy.typing import NDArray

from mpsensor.errors import MISSING, InvalidArgumentError, Problem, ScenarioError

__all__ = [
    "Checker",
    "as_float_array",
    "broadcast_rows",
    "check_bool",
    "check_choice",
    "check_id",
    "check_instance",
    "check_int",
    "check_number_list",
    "check_per_problem",
    "check_points",
    "check_positive",
    "check_radii",
    "check_real",
    "check_rng",
    "check_rows",
    "check_times",
    "fail",
    "is_number",
    "is_sequence",
]

E = TypeVar("E", bound=Enum)


def fail(name: str, rule: str, value: Any = MISSING) -> NoReturn:
    """Raise :class:`~mpsensor.errors.InvalidArgumentError` for one argument."""
    raise InvalidArgumentError(Problem(name, value, rule))


def is_number(value: Any) -> bool:
    """A real number that is not a bool (numpy scalars included)."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def is_sequence(value: Any) -> bool:
    """A sequence or array that is not a string."""
    return isinstance(value, (Sequence, np.ndarray)) and not isinstance(value, (str, bytes))


def _as_float(value: Any) -> float:
    try:
        return float(value)
    except OverflowError:  # an int too large for a float
        return math.inf


#: The range of every integer argument (counts, indices, sizes): int64.
INT64_MIN, INT64_MAX = -(2**63), 2**63 - 1

#: The array kinds that are numbers: signed and unsigned integers, floats
#: (booleans, complex numbers, strings, bytes, dates and objects are not).
_NUMERIC_KINDS = "iuf"


def _float_array(value: Any, *, copy: bool) -> NDArray[np.float64]:
    """``value`` as a float array; TypeError for anything but real numbers.

    ``np.array(value, dtype=float)`` alone accepts ``"1.5"``, ``True``, a
    boolean array and (with a warning) a complex array, dropping the
    imaginary part; here the elements' kind is checked first.  An object
    array is accepted when every element is a real number (Python ints too
    large for int64, ``Fraction``); an int too large for a float is an
    OverflowError.
    """
    if isinstance(value, (str, bytes, bool, np.bool_)):
        raise TypeError("not a number")
    raw = np.asarray(value)
    if raw.dtype.kind not in _NUMERIC_KINDS:
        if raw.dtype.kind != "O" or not all(is_number(x) for x in raw.ravel()):
            raise TypeError("not an array of real numbers")
    return np.array(raw, dtype=float) if copy else np.asarray(raw, dtype=float)


def choice_values(choices: Iterable[Any] | type[Enum]) -> tuple[str, ...]:
    """The allowed values of a choice, as strings (an enum's values)."""
    if isinstance(choices, type) and issubclass(choices, Enum):
        return tuple(str(m.value) for m in choices)
    return tuple(str(c) for c in choices)


def _choice_rule(choices: Iterable[Any] | type[Enum], value: Any = None) -> str:
    """``must be one of 'a', 'b'``, and the closest choice to a string ``value``."""
    allowed = choice_values(choices)
    return "must be one of " + ", ".join(repr(c) for c in allowed) + _did_you_mean(value, allowed)


def _did_you_mean(value: Any, allowed: Sequence[str], quote: str = "'") -> str:
    """`` (did you mean 'x'?)`` for the choice closest to a string ``value``
    (``difflib``, cutoff 0.6), else ``""``."""
    if not isinstance(value, str):
        return ""
    import difflib

    close = difflib.get_close_matches(value, list(allowed), n=1, cutoff=0.6)
    return f" (did you mean {quote}{close[0]}{quote}?)" if close else ""


def unknown_key_rule(key: Any, allowed: Sequence[str]) -> str:
    """The rule of a table's unknown key: the allowed keys, and the closest
    one if a key is close (``difflib``, cutoff 0.6).

    Examples
    --------
    >>> unknown_key_rule("n_sensor", ("k", "n_sensors"))
    "unknown key (allowed: k, n_sensors) (did you mean 'n_sensors'?)"
    """
    return f"unknown key (allowed: {', '.join(allowed)}){_did_you_mean(str(key), allowed)}"


# --------------------------------------------------------------------------
# raise-first checks


def check_real(name: str, value: Any) -> float:
    """Return ``value`` as a finite float (booleans are not numbers)."""
    if not is_number(value):
        fail(name, "must be a real number", value)
    x = _as_float(value)
    if not math.isfinite(x):
        fail(name, "must be finite", value)
    return x


def check_positive(name: str, value: Any, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a finite float that is > 0 (or >= 0)."""
    x = check_real(name, value)
    if allow_zero and x < 0:
        fail(name, "must be >= 0", value)
    if not allow_zero and x <= 0:
        fail(name, "must be > 0", value)
    return x


def check_int(
    name: str, value: Any, *, minimum: int | None = None, maximum: int | None = None
) -> int:
    """Return ``value`` as an int (integral numpy types accepted, bool not)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        fail(name, "must be an integer", value)
    n = int(value)
    if minimum is not None and n < minimum:
        fail(name, f"must be >= {minimum}", value)
    if maximum is not None and n > maximum:
        fail(name, f"must be <= {maximum}", value)
    if not INT64_MIN <= n <= INT64_MAX:  # counts and indices are 64-bit integers
        fail(name, f"must be <= {INT64_MAX} in magnitude (a 64-bit integer)", value)
    return n


def check_bool(name: str, value: Any) -> bool:
    """Return ``value`` if it is a bool (a numpy bool too): not 1, not ``"yes"``."""
    if not isinstance(value, (bool, np.bool_)):
        fail(name, "must be True or False", value)
    return bool(value)


def check_choice(name: str, value: Any, choices: Iterable[Any] | type[E]) -> Any:
    """Return ``value`` if it is one of ``choices``.

    ``choices`` is a tuple of strings or a (string) :class:`~enum.Enum`
    class; for an enum the member is returned.
    """
    if isinstance(choices, type) and issubclass(choices, Enum):
        if isinstance(value, choices):
            return value
        if isinstance(value, str):
            try:
                return choices(value)
            except ValueError:
                pass
        fail(name, _choice_rule(choices, value), value)
    allowed = tuple(choices)
    if not isinstance(value, str) or value not in allowed:
        fail(name, _choice_rule(allowed, value), value)
    return value


def check_instance(name: str, value: Any, cls: type | tuple[type, ...], what: str = "") -> Any:
    """Return ``value`` if it is an instance of ``cls`` (``what`` names it)."""
    if not isinstance(value, cls):
        if not what:
            names = cls if isinstance(cls, tuple) else (cls,)
            what = " or ".join(c.__name__ for c in names)
        fail(name, f"must be a {what}", value)
    return value


def as_float_array(
    name: str, value: Any, *, shape: tuple[int, ...] | None = None, finite: bool = True
) -> NDArray[np.float64]:
    """``value`` as a float array (a new one), checked.

    Parameters
    ----------
    name : str
        The argument's name, for the message.
    value : array_like
    shape : tuple of int, optional
        Required trailing shape (e.g. ``(2,)`` for points, ``(3,)`` for poses).
    finite : bool
        Reject NaN and infinities.
    """
    try:
        a = _float_array(value, copy=True)
    except (TypeError, ValueError, OverflowError):
        fail(name, "must be an array of numbers", value)
    if shape is not None and a.shape[a.ndim - len(shape) :] != shape:
        want = ", ".join(["..."] + [str(n) for n in shape])
        fail(name, f"must have shape ({want})", f"array of shape {a.shape}")
    if finite and not np.all(np.isfinite(a)):
        fail(name, "must be finite", value if a.size <= 8 else f"array of shape {a.shape}")
    return a


def _asarray(name: str, value: Any, rule: str) -> NDArray[np.float64]:
    """``np.asarray(value, dtype=float)``, or fail with ``rule``."""
    try:
        return _float_array(value, copy=False)
    except (TypeError, ValueError, OverflowError):
        fail(name, rule, value)


def check_points(name: str, value: Any, *, n: int | None = None) -> NDArray[np.float64]:
    """Return ``value`` as a finite float array of shape ``(n, 2)``.

    A single point of shape ``(2,)`` is accepted and returned as ``(1, 2)``.
    """
    a, _ = check_rows(name, value, 2)
    if n is not None and a.shape[0] != n:
        fail(name, f"must have {n} rows", f"array of shape {a.shape}")
    return a


def check_rows(name: str, value: Any, width: int) -> tuple[NDArray[np.float64], bool]:
    """``value`` as a finite ``(P, width)`` float array; True if it was one row."""
    a = _asarray(name, value, f"must be an array of shape (P, {width}) or ({width},) of numbers")
    single = a.ndim == 1
    if single:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != width:
        fail(
            name, f"must have shape (P, {width}) or ({width},)", f"array of shape {np.shape(value)}"
        )
    bad = ~np.isfinite(a).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        fail(name if single else f"{name}[{i}]", "must be finite", a[i].tolist())
    return a, single


def check_radii(name: str, value: Any, n: int) -> NDArray[np.float64]:
    """Return radii as a float array of shape ``(n,)`` (a scalar is broadcast)."""
    r = _asarray(name, value, "must be a number or an array of numbers")
    if r.ndim == 0:
        r = np.full(n, float(r))
    if r.shape != (n,):
        fail(name, f"must be a scalar or have shape ({n},)", f"array of shape {r.shape}")
    for i, x in enumerate(r):
        if not math.isfinite(x):
            fail(f"{name}[{i}]", "must be finite", float(x))
        if x <= 0:
            fail(f"{name}[{i}]", "must be > 0", float(x))
    return r


def check_per_problem(
    name: str, value: Any, *, allow_inf: bool = False
) -> tuple[NDArray[np.float64], bool]:
    """A positive scalar or ``(P,)`` array; True if it was a scalar."""
    if np.ndim(value) == 0:
        if allow_inf and is_number(value) and value == math.inf:
            return np.array([math.inf]), True
        return np.array([check_positive(name, value)]), True
    a = _asarray(name, value, "must be a number or an array of shape (P,) of numbers")
    if a.ndim != 1:
        fail(name, "must be a number or have shape (P,)", f"array of shape {a.shape}")
    finite = np.isfinite(a) | ((a == math.inf) if allow_inf else False)
    bad = ~finite | ~(a > 0)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        fail(f"{name}[{i}]", "must be finite" if not finite[i] else "must be > 0", float(a[i]))
    return a, False


def broadcast_rows(arrays: dict[str, NDArray[Any]]) -> tuple[int, dict[str, NDArray[Any]]]:
    """Broadcast the leading dimension of named arrays to a common ``P``.

    The first argument with more than one row sets ``P``; an argument with
    another number of rows (not 1) is reported by name.
    """
    first = next((k for k, a in arrays.items() if len(a) != 1), None)
    n = 1 if first is None else len(arrays[first])
    out = {}
    for name, a in arrays.items():
        if len(a) not in (1, n):
            fail(name, f"must have 1 row or {n} rows like {first}", f"{len(a)} rows")
        out[name] = np.broadcast_to(a, (n, *a.shape[1:])) if len(a) == 1 else a
    return n, out


def check_rng(name: str, value: Any) -> np.random.Generator:
    """A :class:`numpy.random.Generator` from a Generator, a seed (int >= 0) or None."""
    if value is None or isinstance(value, np.random.Generator):
        return np.random.default_rng(value)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        fail(name, "must be a numpy.random.Generator, an integer seed >= 0 or None", value)
    if int(value) < 0:
        fail(name, "must be >= 0 (a seed)", value)
    return np.random.default_rng(int(value))


def check_times(name: str, value: Any) -> NDArray[np.float64]:
    """A finite 1-D float array of shape ``(n,)``."""
    t = _asarray(name, value, "must be a 1-D array of numbers")
    if t.ndim != 1:
        fail(name, "must be a 1-D array of shape (n,)", f"array of shape {t.shape}")
    bad = ~np.isfinite(t)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        fail(f"{name}[{i}]", "must be finite", float(t[i]))
    return t


def check_id(name: str, value: Any, *, optional: bool = False) -> int | str | None:
    """An identifier: an int or a str (or ``None`` when ``optional``)."""
    if value is None and optional:
        return None
    if isinstance(value, str):
        return value
    if isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_)):
        return int(value)
    fail(name, "must be an int, a str or None" if optional else "must be an int or a str", value)


def check_number_list(name: str, value: Any, kind: type = float) -> tuple[Any, ...]:
    """A non-empty list of finite numbers (``kind=int``: of integers); a scalar is a list of one."""
    items = value if isinstance(value, (list, tuple)) else [value]
    out: list[Any] = []
    for x in items:
        if kind is int:
            if isinstance(x, (bool, np.bool_)) or not isinstance(x, numbers.Integral):
                fail(name, "must be a list of integers", value)
            out.append(int(x))
        else:
            if not is_number(x):
                fail(name, "must be a list of numbers", value)
            f = _as_float(x)
            if not math.isfinite(f):
                fail(name, "must be a list of finite numbers", value)
            out.append(f)
    if not out:
        fail(name, "must not be empty", value)
    return tuple(out)


# --------------------------------------------------------------------------
# collect-all checker

Point = tuple[float, float]
Vertices = tuple[Point, ...]


def _bound(x: float) -> str:
    return f"{x:g}"


class Checker:
    """Collects :class:`~mpsensor.errors.Problem` s; each check returns the
    normalised value, or ``None`` after recording a problem."""

    def __init__(self) -> None:
        self.problems: list[Problem] = []

    def add(self, path: str, value: Any, rule: str) -> None:
        """Record one problem."""
        self.problems.append(Problem(path, value, rule))

    def extend(self, problems: Iterable[Problem], prefix: str = "") -> None:
        """Record problems found elsewhere, their paths prefixed."""
        self.problems.extend(p.prefixed(prefix) for p in problems)

    def raise_if_any(self, error: type[InvalidArgumentError] = ScenarioError) -> None:
        """Raise ``error`` listing every problem recorded, if any."""
        if self.problems:
            raise error(self.problems)

    def number(
        self,
        path: str,
        value: Any,
        *,
        gt: float | None = None,
        ge: float | None = None,
        le: float | None = None,
    ) -> float | None:
        """A finite real number, optionally bounded."""
        if not is_number(value):
            self.add(path, value, "must be a number")
            return None
        x = _as_float(value)
        if not math.isfinite(x):
            self.add(path, value, "must be finite")
            return None
        if gt is not None and not x > gt:
            self.add(path, x, f"must be > {_bound(gt)}")
            return None
        if ge is not None and not x >= ge:
            self.add(path, x, f"must be >= {_bound(ge)}")
            return None
        if le is not None and not x <= le:
            self.add(path, x, f"must be <= {_bound(le)}")
            return None
        return x

    def integer(
        self, path: str, value: Any, *, ge: int | None = None, le: int | None = None
    ) -> int | None:
        """An integer (not a bool), optionally bounded."""
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
            self.add(path, value, "must be an integer")
            return None
        n = int(value)
        if ge is not None and n < ge:
            self.add(path, n, f"must be >= {ge}")
            return None
        if le is not None and n > le:
            self.add(path, n, f"must be <= {le}")
            return None
        return n

    def string(self, path: str, value: Any) -> str | None:
        """A string."""
        if not isinstance(value, str):
            self.add(path, value, "must be a string")
            return None
        return value

    def choice(self, path: str, value: Any, choices: Sequence[str] | type[E]) -> Any:
        """One of ``choices`` (strings, or the values of a string enum: the member)."""
        if isinstance(choices, type) and issubclass(choices, Enum):
            if isinstance(value, choices):
                return value
            if isinstance(value, str) and value in choice_values(choices):
                return choices(value)
        elif isinstance(value, str) and value in choices:
            return value
        allowed = choice_values(choices)
        rule = "must be one of " + ", ".join(f'"{c}"' for c in allowed)
        self.add(path, value, rule + _did_you_mean(value, allowed, quote='"'))
        return None

    @staticmethod
    def _pair(value: Any) -> bool:
        if not is_sequence(value):
            return False
        try:
            items = list(value)
        except TypeError:  # 0-d array
            return False
        return len(items) == 2 and all(is_number(x) for x in items)

    def point(self, path: str, value: Any) -> Point | None:
        """A finite 2-D point ``(x, y)``."""
        if not self._pair(value):
            self.add(path, value, "must be a list of 2 numbers")
            return None
        x, y = (_as_float(c) for c in value)
        if not (math.isfinite(x) and math.isfinite(y)):
            self.add(path, value, "must be finite")
            return None
        return (x, y)

    def vertices(self, path: str, value: Any) -> Vertices | None:
        """A list of finite ``[x, y]`` pairs."""
        ok = is_sequence(value)
        items: list[Any] = []
        if ok:
            try:
                items = list(value)
            except TypeError:
                ok = False
        if not ok or not all(self._pair(p) for p in items):
            self.add(path, value, "must be a list of [x, y] pairs")
            return None
        out = tuple((_as_float(p[0]), _as_float(p[1])) for p in items)
        if not all(math.isfinite(c) for p in out for c in p):
            self.add(path, value, "must be finite")
            return None
        return out

    def instance(self, path: str, value: Any, cls: type, what: str = "") -> Any:
        """An instance of ``cls`` (``what`` names it in the message)."""
        if not isinstance(value, cls):
            self.add(path, value, f"must be a {what or cls.__name__}")
            return None
        return value
