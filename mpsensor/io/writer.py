"""Scenario files out: a scenario written back as TOML that loads as an equal scenario."""

from __future__ import annotations

import dataclasses
import enum
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mpsensor.errors import MISSING, InvalidArgumentError, Problem
from mpsensor.io.files import atomic_write_text
from mpsensor.io.loader import SCHEMA_VERSION
from mpsensor.scenario import Platform, Scenario

__all__ = ["dumps_scenario", "write_scenario"]


def _toml_string(text: str) -> str:
    """A TOML basic string (JSON escapes are TOML escapes; DEL is escaped too)."""
    return json.dumps(text, ensure_ascii=False).replace("\x7f", "\\u007F")


def _toml_value(value: Any) -> str:
    """One TOML value: booleans, integers, floats (``repr``: exact round trip),
    strings and string enums, arrays and inline tables."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, enum.Enum):
        return _toml_string(str(value.value))
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        x = float(value)
        if not math.isfinite(x):  # the records reject these; never written
            raise ValueError(f"cannot write the non-finite number {x!r} to a scenario file")
        return repr(x)
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    if isinstance(value, (Sequence, np.ndarray)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} to a scenario file")


def _record_keys(record: Any, always: Sequence[str] = ()) -> list[tuple[str, Any]]:
    """``(key, value)`` of a record's fields that differ from their defaults
    (and those in ``always``), in field order; ``None`` values are left out."""
    out = []
    for f in dataclasses.fields(record):
        value = getattr(record, f.name)
        default = f.default if f.default is not dataclasses.MISSING else MISSING
        if value is None or (f.name not in always and value == default):
            continue
        out.append((f.name, value))
    return out


def _given(params: Any) -> dict[str, Any]:
    """The fields of a motion's parameter record that differ from their defaults
    (``max_turn_rate = inf`` is a default, never written)."""
    return dict(_record_keys(params))


def dumps_scenario(scenario: Scenario) -> str:
    """A scenario as the text of a scenario file (TOML, ``schema_version = 1``).

    Every value is written exactly (floats by ``repr``), so that
    :func:`load_scenario` of the text gives back an equal scenario:
    ``parse_scenario(tomllib.loads(dumps_scenario(sc))) == sc``.  Keys at
    their defaults are left out, except ``k_partial`` and the resolved
    ``coverage.boundary_step``; sensors and targets keep their names;
    platforms are written as vertices; the ``[game]`` table holds the
    settings that differ from the defaults (a placement with a separation as
    ``placement = { method = ..., min_separation = ... }``).  Comments of the
    file a scenario was read from are not kept.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    str

    Examples
    --------
    >>> import tomllib
    >>> from mpsensor.io.loader import parse_scenario
    >>> from mpsensor.scenario import Scenario, Sensor, Workspace
    >>> sc = Scenario(Workspace(10.0), (Sensor((2.0, 3.0), 1.5),), k=1)
    >>> print(dumps_scenario(sc))  # doctest: +ELLIPSIS
    schema_version = 1
    k = 1
    k_partial = 1
    <BLANKLINE>
    [coverage]
    boundary_step = 0.1
    ...
    >>> parse_scenario(tomllib.loads(dumps_scenario(sc))) == sc
    True
    """
    if not isinstance(scenario, Scenario):
        raise InvalidArgumentError(Problem("scenario", scenario, "must be a Scenario"))
    lines = [f"schema_version = {SCHEMA_VERSION}"]
    for key in ("name", "description"):
        if getattr(scenario, key):
            lines.append(f"{key} = {_toml_value(getattr(scenario, key))}")
    lines += [f"k = {scenario.k}", f"k_partial = {scenario.k_partial}", "", "[coverage]"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in _record_keys(scenario.coverage, ("model",))]
    lines += ["", "[workspace]", f"side = {_toml_value(scenario.workspace.side)}"]
    for obstacle in scenario.workspace.obstacles:
        lines += ["", "[[workspace.obstacles]]"]
        lines += [f"{k} = {_toml_value(v)}" for k, v in _record_keys(obstacle, ("vertices",))]
    for sensor in scenario.sensors:
        lines += ["", "[[sensors]]"]
        for key, value in _record_keys(sensor, ("name", "position", "radius")):
            if isinstance(value, Platform):
                value = {"vertices": value.vertices}
            lines.append(f"{key} = {_toml_value(value)}")
    for target in scenario.targets:
        lines += ["", "[[targets]]"]
        for key, value in _record_keys(target, ("name",)):
            if key == "motion_params":  # the table named after the model, its given keys
                key, value = str(target.motion), _given(value)
                if not value:
                    continue
            lines.append(f"{key} = {_toml_value(value)}")
    game = scenario.game.given()
    if "placement_min_separation" in game:
        sep = game.pop("placement_min_separation")
        game["placement"] = {"method": game.get("placement"), "min_separation": sep}
    if game:
        lines += ["", "[game]"] + [f"{k} = {_toml_value(v)}" for k, v in game.items()]
    return "\n".join(lines) + "\n"


def write_scenario(path: str | os.PathLike[str], scenario: Scenario) -> Path:
    """Write a scenario file (:func:`dumps_scenario`), atomically.

    Parameters
    ----------
    path : str or path-like
        Destination file (see :func:`atomic_write_bytes`).
    scenario : Scenario

    Returns
    -------
    pathlib.Path
        The destination; :func:`load_scenario` of it equals ``scenario``.
    """
    return atomic_write_text(path, dumps_scenario(scenario))  # fails before any file is touched
