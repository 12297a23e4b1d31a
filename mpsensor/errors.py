"""Exceptions of mpsensor (layer 0).

Only misuse raises (:class:`InvalidArgumentError`, ``"name: rule, got
value"``); a routine solver failure is reported through
:class:`mpsensor.status.Status` in a result record.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

__all__ = [
    "InvalidArgumentError",
    "MissingExtraError",
    "MpsensorError",
    "Problem",
    "ScenarioError",
    "require_extra",
]


class MpsensorError(Exception):
    """Base class of every exception raised by mpsensor."""


@dataclass(frozen=True)
class Problem:
    """One validation problem: where, what was found, and the rule it breaks.

    Attributes
    ----------
    path : str
        Argument name or key path, e.g. ``"radius"`` or
        ``"sensors[2].radius"`` (empty for the whole document).
    value : Any
        The offending value (:data:`MISSING` when the key is missing).
    rule : str
        The rule, phrased so that ``f"{path}: {rule}, got {value!r}"`` reads
        as a sentence, e.g. ``"must be > 0"``.
    """

    path: str
    value: Any
    rule: str

    def prefixed(self, prefix: str) -> Problem:
        """Return the same problem with ``prefix`` prepended to its path."""
        if not prefix:
            return self
        if not self.path:
            path = prefix
        elif self.path.startswith("["):
            path = prefix + self.path
        else:
            path = f"{prefix}.{self.path}"
        return Problem(path, self.value, self.rule)

    def __str__(self) -> str:
        where = _visible(self.path) or "<scenario>"
        if self.value is MISSING:
            return f"{where}: {self.rule}"
        return f"{where}: {self.rule}, got {_short_repr(self.value)}"


class _Missing:
    def __repr__(self) -> str:
        return "<missing>"


#: Sentinel used as :attr:`Problem.value` for a missing key or value.
MISSING: Any = _Missing()

_REPR_LIMIT = 200  # characters of a value shown in a message


def _visible(text: str) -> str:
    """``text`` with control and format characters escaped (``"\\n"``, ``"\\u202e"``):
    a key of a file is printed as one line that cannot drive the terminal."""
    if text.isprintable():
        return text
    escaped = (c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in text)
    return "".join(escaped)


def _short_repr(value: Any) -> str:
    """``repr(value)``, cut to about 200 characters (a message stays one line)."""
    try:
        text = repr(value)
    except Exception:  # a value whose repr fails still gets a message
        text = f"<{type(value).__name__}>"
    if len(text) > _REPR_LIMIT:
        text = text[: _REPR_LIMIT - 20] + f"... ({len(text)} characters)"
    return text


class InvalidArgumentError(MpsensorError, ValueError):
    """An argument (or a field of a record) breaks a rule.

    The message is ``"name: rule, got value"``, one such sentence per
    problem (joined by ``"; "``); :attr:`problems` keeps them as records and
    :attr:`argument` names the first offending argument.

    Parameters
    ----------
    problems : Problem or iterable of Problem
        Never empty.
    """

    def __init__(self, problems: Problem | Iterable[Problem]):
        if isinstance(problems, Problem):
            problems = [problems]
        self.problems: list[Problem] = list(problems)
        if not self.problems:
            raise ValueError("InvalidArgumentError needs at least one problem")
        super().__init__(self._text())

    def _text(self) -> str:
        return "; ".join(str(p) for p in self.problems)

    @property
    def argument(self) -> str:
        """Name (key path) of the first offending argument."""
        return self.problems[0].path

    def prefixed(self, prefix: str) -> InvalidArgumentError:
        """A new error of the same class whose problem paths start with ``prefix``."""
        return type(self)([p.prefixed(prefix) for p in self.problems])


class ScenarioError(InvalidArgumentError):
    """Invalid scenario data; lists every problem found, one per line.

    Raised by the records of :mod:`mpsensor.scenario` and by the loaders of
    :mod:`mpsensor.io`, with key paths relative to the object checked.

    Parameters
    ----------
    problems : Problem or iterable of Problem
        All problems found (never empty).
    """

    def _text(self) -> str:
        n = len(self.problems)
        head = f"{n} problem{'s' if n != 1 else ''} in scenario:"
        return "\n".join([head, *(f"  {p}" for p in self.problems)])


class MissingExtraError(MpsensorError, ImportError):
    """A feature needs a package of an optional extra that is not installed.

    The message is one line: what needs it and the ``pip install`` that adds it
    (the command-line tool prints it and exits with status 2).
    """


def require_extra(module: str, extra: str, feature: str) -> Any:
    """Import ``module`` for ``feature``, or raise :class:`MissingExtraError`.

    Parameters
    ----------
    module : str
        The module to import (e.g. ``"pyarrow"``).
    extra : str
        The extra of mpsensor that installs it (e.g. ``"parquet"``).
    feature : str
        What needs it, as the user asked for it (e.g. ``"report --parquet"``).

    Returns
    -------
    module
        The imported module.
    """
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingExtraError(
            f"{feature} needs {module}, which is not installed: pip install 'mpsensor[{extra}]'"
            f" (in a clone of the repository: pip install '.[{extra}]')"
        ) from None
