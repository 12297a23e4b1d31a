r"""The motion-parameter axis of a sweep: ``motion_options`` (issue 22).

A game's ``motion_options`` are parameters of its ``target_motion`` model:
fields of the model's :attr:`Motion.Params <mpsensor.scenario.motion.Motion.Params>`
record (e.g. ``rate``, ``turn_sd``, ``max_turn_rate`` of
:class:`~mpsensor.scenario.manoeuvre.ManoeuvreParams`), the others keeping
their defaults.  Generic over every registered model with parameters: a
model registered later (``"evade"``, ``"avoid"``) works unchanged.

Normal form: a tuple of ``(field, value)`` pairs sorted by field (a frozen,
hashable value; ``()`` is "the model's defaults" and leaves a game and its
id as they were before the axis existed).  In a record and a spec file it is
a table (``{ rate = 0.05 }``).

``seed`` is never an option: a target's path seed stays derived from the
game's seed, ``SeedSequence([seed, 3, j])`` for target ``j``
(:func:`target_params`), so the games of two cells with one seed meet the
same entry points, headings and speeds and, for a random model, draw their
course changes from the same stream (the cells are paired by seed).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from mpsensor._validation import Checker, fail
from mpsensor.errors import InvalidArgumentError, Problem
from mpsensor.scenario.motion import MOTIONS

__all__ = [
    "NOT_OPTIONS",
    "grid_problems",
    "normalise_options",
    "options_axis",
    "options_label",
    "options_problems",
    "target_params",
]

#: A tuple of ``(field, value)`` pairs sorted by field (module docstring).
MotionOptions = tuple[tuple[str, Any], ...]

#: Fields of a model's parameters that a sweep sets itself (not options).
NOT_OPTIONS = ("seed",)


def normalise_options(value: Any, path: str = "motion_options") -> MotionOptions:
    """The normal form of one game's motion options.

    Parameters
    ----------
    value : mapping, sequence of (str, value) pairs or None
        ``None`` or empty: the model's defaults.
    path : str
        The name in an error message.

    Returns
    -------
    tuple of (str, value)
        Sorted by field; numbers as given (ints stay ints).

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        For a value that is not a table of field names.

    Examples
    --------
    >>> normalise_options({"turn_sd": 0.5, "rate": 0.05})
    (('rate', 0.05), ('turn_sd', 0.5))
    >>> normalise_options(None)
    ()
    """
    if value is None:
        return ()
    if isinstance(value, Mapping):
        items = list(value.items())
    elif isinstance(value, (list, tuple)) and all(
        isinstance(p, (list, tuple)) and len(p) == 2 for p in value
    ):
        items = [tuple(p) for p in value]
    else:
        fail(path, "must be a table of motion parameters ({ rate = 0.05 })", value)
    if not all(isinstance(k, str) for k, _ in items):
        fail(path, "must have string keys (parameter names)", value)
    if len({k for k, _ in items}) < len(items):
        fail(path, "must not repeat a parameter", value)
    for k, v in items:
        if not (v is None or isinstance(v, (bool, int, float, str))):
            fail(f"{path}.{k}", "must be a number, a string, a boolean or null", v)
    return tuple(sorted(((k, v) for k, v in items), key=lambda kv: kv[0]))


def options_axis(value: Any) -> tuple[MotionOptions, ...]:
    """A spec's ``motion_options``: a list of tables (a table alone is a list of
    one), each in :func:`normalise_options`' form.

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        For an empty list or an entry that is not a table of scalars.

    Examples
    --------
    >>> options_axis([{"rate": 0.02}, {}])
    ((('rate', 0.02),), ())
    """
    items = [value] if isinstance(value, Mapping) else value
    if not isinstance(items, (list, tuple)) or not items:
        fail("motion_options", "must be a non-empty list of tables ([{ rate = 0.05 }])", value)
    return tuple(normalise_options(o, f"motion_options[{i}]") for i, o in enumerate(items))


def grid_problems(motions: Any, axis: Any) -> list[Problem]:
    """Every entry of a spec's ``motion_options`` checked against every
    ``target_motion`` of the grid (:func:`options_problems`; none when either
    axis did not validate)."""
    normal = isinstance(axis, tuple) and all(
        isinstance(o, tuple) and all(isinstance(p, tuple) for p in o) for o in axis
    )
    if not isinstance(motions, tuple) or not normal:
        return []
    out = []
    for motion in motions:
        for i, options in enumerate(axis):
            out.extend(options_problems(motion, options, f"motion_options[{i}]"))
    return out


def _params_class(motion: str) -> type | None:
    cls = MOTIONS.get(str(motion))
    return None if cls is None else cls.Params


def options_problems(motion: str, options: MotionOptions, path: str) -> list[Problem]:
    """What is wrong with ``options`` for the model ``motion`` (empty: nothing).

    A key must be a field of the model's ``Params`` (the problem names the
    valid ones; ``seed`` is not settable); the values are checked by the
    ``Params`` record itself (its problems, prefixed by ``path``).

    Parameters
    ----------
    motion : str
        A registered motion name.
    options : tuple of (str, value)
        :func:`normalise_options`' form.
    path : str
        Prefix of the problems' paths (``"motion_options[1]"``).

    Returns
    -------
    list of Problem

    Examples
    --------
    >>> [str(p) for p in options_problems("manoeuvre", (("rat", 1.0),), "o")][0][:40]
    "o.rat: unknown parameter of motion 'mano"
    >>> options_problems("manoeuvre", (("rate", 0.05),), "o")
    []
    """
    if not options:
        return []
    params = _params_class(motion)
    if params is None:
        rule = f'must be empty: motion "{motion}" takes no parameters'
        return [Problem(path, dict(options), rule)]
    valid = [f.name for f in dataclasses.fields(params) if f.name not in NOT_OPTIONS]
    chk = Checker()
    for key, value in options:
        if key in NOT_OPTIONS:
            chk.add(
                f"{path}.{key}",
                value,
                "is not settable (each target's path seed is derived from the game seed)",
            )
        elif key not in valid:
            chk.add(
                f"{path}.{key}",
                value,
                f"unknown parameter of motion {motion!r} (valid: {', '.join(valid)})",
            )
    if chk.problems:
        return chk.problems
    try:
        params(**dict(options))
    except InvalidArgumentError as exc:
        return [p.prefixed(path) for p in exc.problems]
    except (TypeError, ValueError) as exc:
        return [Problem(path, dict(options), f"must be parameters of motion {motion!r} ({exc})")]
    return []


def target_params(motion: str, options: MotionOptions, seed: int, j: int) -> Any:
    """The ``motion_params`` of target ``j`` of a game (module docstring).

    Parameters
    ----------
    motion : str
        A registered motion name.
    options : tuple of (str, value)
        The game's options (checked by :func:`options_problems`).
    seed : int
        The game's seed.
    j : int
        The target's index.

    Returns
    -------
    Params instance or None
        None for a model without parameters, and for a model without a
        ``seed`` field and no options (its defaults, as before the axis
        existed); with a ``seed`` field, that seed is
        ``SeedSequence([seed, 3, j])``'s first word.

    Examples
    --------
    >>> p = target_params("manoeuvre", (("rate", 0.05),), 7, 0)
    >>> p.rate, p.seed == target_params("manoeuvre", (), 7, 0).seed
    (0.05, True)
    """
    params = _params_class(motion)
    if params is None:
        if options:
            fail("motion_options", f'must be empty: motion "{motion}" takes no parameters', options)
        return None
    fields = {f.name for f in dataclasses.fields(params)}
    values = dict(options)
    if "seed" in fields:  # target j's own path (stream [seed, 3, j])
        (path_seed,) = np.random.SeedSequence([int(seed), 3, int(j)]).generate_state(1)
        values["seed"] = int(path_seed)
    elif not values:
        return None
    return params(**values)


def _short(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float) and math.isfinite(value):
        return f"{value:g}"
    return str(value)


def options_label(options: MotionOptions, sep: str = "") -> str:
    """A short text of the options: ``"rate0.05-turn_sd0.5"`` (``sep=""``, the
    game id's part) or ``"rate=0.05 turn_sd=0.5"`` (``sep="="``); ``""`` for none.

    Examples
    --------
    >>> options_label((("rate", 0.05), ("turn_sd", 0.5)))
    'rate0.05-turn_sd0.5'
    >>> options_label((("rate", 0.05),), sep="=")
    'rate=0.05'
    """
    joiner = "-" if not sep else " "
    return joiner.join(f"{k}{sep}{_short(v)}" for k, v in options)
