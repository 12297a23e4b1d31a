"""The rules of the fields of a settings record (layer 1).

Each field of :class:`~mpsensor.scenario.GameConfig` declares its rule beside
it, as ``field(metadata={"rule": Number(gt=0)})``; one generic check
(:func:`mpsensor.scenario.settings.game_problems`) applies them, with the
grammar of :mod:`mpsensor._validation` (``"dt: must be > 0, got -1.0"``).
A new setting is one field with its rule.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from mpsensor._validation import Checker, unknown_key_rule
from mpsensor.errors import MISSING

__all__ = [
    "PLACEMENT_KEYS",
    "Flag",
    "Integer",
    "Number",
    "OneOf",
    "Placement",
    "Rule",
    "Separation",
]

#: Keys of the inline-table form of ``[game] placement``.
PLACEMENT_KEYS: tuple[str, ...] = ("method", "min_separation")


@dataclass(frozen=True, kw_only=True)
class Rule:
    """How one field of a settings record is checked (its ``metadata["rule"]``).

    The subclasses say what a value must be (:class:`Number`,
    :class:`Integer`, :class:`OneOf`, :class:`Flag`, :class:`Placement`,
    :class:`Separation`); :func:`~mpsensor.scenario.settings.game_problems`
    applies those of :class:`~mpsensor.scenario.GameConfig`.

    Parameters
    ----------
    optional : bool
        ``None`` is accepted (its meaning: the record's docstring).
    in_table : bool
        A key of the file's table (:data:`~mpsensor.scenario.GAME_KEYS`); false for
        ``placement_min_separation``, given there inside ``placement``.
    """

    optional: bool = False
    in_table: bool = True

    def check(self, chk: Checker, key: str, value: Any, out: dict[str, Any]) -> None:
        """Record the problems of ``value`` in ``chk``, its normalised form in ``out``."""
        if value is None:
            if not self.optional:
                chk.add(key, None, "must not be None")
            out[key] = None
        else:
            self.normalise(chk, key, value, out)

    def normalise(self, chk: Checker, key: str, value: Any, out: dict[str, Any]) -> None:
        """Check a value that is not None (the subclass's rule)."""
        raise NotImplementedError


@dataclass(frozen=True, kw_only=True)
class Number(Rule):
    """A finite real number, ``> gt``, ``>= ge``, ``<= le`` (those given)."""

    gt: float | None = None
    ge: float | None = None
    le: float | None = None

    def normalise(self, chk: Checker, key: str, value: Any, out: dict[str, Any]) -> None:
        out[key] = chk.number(key, value, gt=self.gt, ge=self.ge, le=self.le)


@dataclass(frozen=True, kw_only=True)
class Integer(Rule):
    """An integer (not a bool) in ``[ge, le]`` (``le`` None: no upper bound)."""

    ge: int
    le: int | None = None

    def normalise(self, chk: Checker, key: str, value: Any, out: dict[str, Any]) -> None:
        n = chk.integer(key, value, ge=self.ge)
        if n is not None and self.le is not None and n > self.le:
            chk.add(key, value, f"must be <= {self.le}")
            n = None
        out[key] = n


@dataclass(frozen=True, kw_only=True)
class OneOf(Rule):
    """A value of ``enum`` (stored as its member)."""

    enum: type[StrEnum]

    def normalise(self, chk: Checker, key: str, value: Any, out: dict[str, Any]) -> None:
        out[key] = chk.choice(key, value, self.enum)


@dataclass(frozen=True, kw_only=True)
class Flag(Rule):
    """``True`` or ``False`` (or ``None`` where ``optional``: unset, the default's own
    meaning; TOML has no null, so a file sets only true or false)."""

    optional: bool = False

    def normalise(self, chk: Checker, key: str, value: Any, out: dict[str, Any]) -> None:
        if isinstance(value, bool) or (value is None and self.optional):
            out[key] = value
        else:
            chk.add(key, value, "must be a boolean (true or false)")


@dataclass(frozen=True, kw_only=True)
class Placement(Rule):
    """A value of ``methods`` (the placement methods), or the table ``{method =
    ..., min_separation = ...}`` (split into ``placement`` and
    ``placement_min_separation``)."""

    methods: type[StrEnum]

    def normalise(self, chk: Checker, key: str, value: Any, out: dict[str, Any]) -> None:
        _placement(chk, value, self.methods, out)


@dataclass(frozen=True, kw_only=True)
class Separation(Rule):
    """A distance >= 0 in metres, or ``"disjoint"``."""

    def normalise(self, chk: Checker, key: str, value: Any, out: dict[str, Any]) -> None:
        out[key] = _separation(chk, key, value)


def _separation(chk: Checker, path: str, value: Any) -> float | str | None:
    """A placement's minimum separation: a distance >= 0 (m) or "disjoint"."""
    if value == "disjoint":
        return "disjoint"
    if isinstance(value, str):
        chk.add(path, value, 'must be a distance >= 0 in metres or "disjoint"')
        return None
    return chk.number(path, value, ge=0)


def _placement(chk: Checker, value: Any, methods: type[StrEnum], out: dict[str, Any]) -> None:
    """``placement``: a method name, or ``{method = ..., min_separation = ...}``."""
    if not isinstance(value, dict):
        out["placement"] = chk.choice("placement", value, methods)
        return
    for key in value:
        if key not in PLACEMENT_KEYS:
            chk.add(f"placement.{key}", value[key], unknown_key_rule(key, PLACEMENT_KEYS))
    if "method" not in value:
        chk.add("placement.method", MISSING, "required key is missing")
    else:
        out["placement"] = chk.choice("placement.method", value["method"], methods)
    if "min_separation" in value:
        sep = _separation(chk, "placement.min_separation", value["min_separation"])
        out["placement_min_separation"] = sep
