"""Reading the values of a sweep spec's keys (:mod:`mpsensor.sweep.spec`):
grid axes of numbers, pairs, vocabularies and booleans, and seed tables,
each recording its problems in a :class:`~mpsensor._validation.Checker`."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from enum import StrEnum
from typing import Any

from mpsensor._validation import Checker, check_int, check_number_list, is_number, unknown_key_rule
from mpsensor.errors import InvalidArgumentError

__all__ = [
    "MAX_GAMES",
    "bool_axis",
    "choice_axis",
    "collect",
    "seed_tables",
    "speed_ranges",
]

#: Largest number of games a spec may hold (checked before the grid is built):
#: listing them takes about 3 s; a larger study is several specs (or blocks
#: of one file run as separate specs).
MAX_GAMES = 200_000


def collect(chk: Checker, check: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """Run a raise-first check, recording its problem instead (None then)."""
    try:
        return check(*args, **kwargs)
    except InvalidArgumentError as exc:
        chk.extend(exc.problems)
        return None


def speed_ranges(chk: Checker, value: Any) -> tuple[tuple[float, float], ...] | None:
    """``v_target``: a list of ``(min, max)`` pairs (one pair alone is a list of one)."""
    if not isinstance(value, (list, tuple)):
        chk.add("v_target", value, "must be a list of [min, max] pairs")
        return None
    pairs = [value] if len(value) == 2 and all(is_number(x) for x in value) else list(value)
    if not pairs:
        chk.add("v_target", value, "must not be empty")
        return None
    out = []
    for i, pair in enumerate(pairs):
        name = f"v_target[{i}]"
        numbers = collect(chk, check_number_list, name, pair, float)
        if numbers is None:
            continue
        if len(numbers) != 2 or not 0 < numbers[0] <= numbers[1]:
            chk.add(name, pair, "must be a pair [min, max] with 0 < min <= max")
            continue
        out.append((numbers[0], numbers[1]))
    return tuple(out) if len(out) == len(pairs) else None


def choice_axis(
    chk: Checker, key: str, value: Any, vocabulary: type[StrEnum]
) -> tuple[str, ...] | None:
    """A list of values of ``vocabulary`` (a scalar is a list of one), as strings."""
    items = list(value) if isinstance(value, (list, tuple)) else [value]
    if not items:
        chk.add(key, value, "must not be empty")
        return None
    out = []
    for x in items:
        member = chk.choice(key, x, vocabulary)
        if member is None:
            return None
        out.append(str(member))
    return tuple(out)


def bool_axis(chk: Checker, key: str, value: Any) -> tuple[bool, ...] | None:
    """A list of booleans (a scalar is a list of one)."""
    items = list(value) if isinstance(value, (list, tuple)) else [value]
    if not items:
        chk.add(key, value, "must not be empty")
        return None
    for x in items:
        if not isinstance(x, bool):
            chk.add(key, x, "must be true or false")
            return None
    return tuple(items)


def seed_range(chk: Checker, table: Mapping[str, Any], where: str) -> tuple[int, ...] | None:
    """``seeds = { count = n, start = s }`` (at most :data:`MAX_GAMES` seeds)."""
    for key in table:
        if key not in ("count", "start"):
            chk.add(f"{where}.{key}", table[key], unknown_key_rule(key, ("count", "start")))
    if "count" not in table:
        chk.add(f"{where}.count", None, "required key is missing")
        return None
    count = collect(chk, check_int, f"{where}.count", table["count"], minimum=1, maximum=MAX_GAMES)
    start = collect(chk, check_int, f"{where}.start", table.get("start", 0), minimum=0)
    if count is None or start is None:
        return None
    return tuple(range(start, start + count))


def seed_tables(chk: Checker, data: dict[str, Any], where: str) -> None:
    """Replace a ``seeds = { count, start }`` table of ``data`` by its seeds."""
    if isinstance(data.get("seeds"), Mapping):
        seeds = seed_range(chk, data["seeds"], where)
        data["seeds"] = (0,) if seeds is None else seeds
