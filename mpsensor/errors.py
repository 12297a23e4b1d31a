"""Exceptions of mpsensor (layer 0).

Only misuse raises: a routine solver failure is reported through
:class:`mpsensor.status.Status` in a result record, never as an exception.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["MpsensorError", "Problem", "ScenarioError"]


class MpsensorError(Exception):
    """Base class of every exception raised by mpsensor."""


@dataclass(frozen=True)
class Problem:
    """One validation problem: where, what was found, and the rule it breaks.

    Attributes
    ----------
    path : str
        Key path in the scenario, e.g. ``"sensors[2].radius"`` (empty for the
        whole document).
    value : Any
        The offending value (``None`` when the key is missing).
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
        where = self.path or "<scenario>"
        if self.value is _MISSING:
            return f"{where}: {self.rule}"
        return f"{where}: {self.rule}, got {self.value!r}"


class _Missing:
    def __repr__(self) -> str:
        return "<missing>"


#: Sentinel used as :attr:`Problem.value` for a missing key.
_MISSING: Any = _Missing()


class ScenarioError(MpsensorError, ValueError):
    """Invalid scenario data; lists every problem found, one per line.

    Parameters
    ----------
    problems : list of Problem
        All problems found (never empty).
    """

    def __init__(self, problems: list[Problem] | Problem):
        if isinstance(problems, Problem):
            problems = [problems]
        self.problems: list[Problem] = list(problems)
        n = len(self.problems)
        head = f"{n} problem{'s' if n != 1 else ''} in scenario:"
        super().__init__("\n".join([head, *(f"  {p}" for p in self.problems)]))

    def prefixed(self, prefix: str) -> ScenarioError:
        """Return a new error whose problem paths start with ``prefix``."""
        return ScenarioError([p.prefixed(prefix) for p in self.problems])
