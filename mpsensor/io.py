"""Scenario files in (TOML), results out (JSON), one atomic file writer (layer 1).

The scenario schema (``schema_version = 1``) is documented, key by key, in
``problems/README.md``.  :func:`load_scenario` and :func:`parse_scenario`
never let bad input escape as a raw traceback: they raise one
:class:`~mpsensor.errors.ScenarioError` listing every problem found, with
full key paths (``sensors[2].radius``, ``workspace.obstacles[0].vertices``):
unknown and missing keys, wrong types, non-finite numbers, the checks of the
dataclasses of :mod:`mpsensor.scenario` and the cross-object checks of
:func:`mpsensor.scenario.scenario_problems`.  An object that fails its own
checks (a sensor with a bad radius, say) is left out of the cross-object
checks, which still run on the others.

:func:`read_toml` is the one TOML reader (scenario and sweep spec files);
:func:`atomic_write_bytes` is the one file writer of mpsensor (every JSON,
Markdown, JSON Lines and PNG file it writes goes through it or
:func:`atomic_write_text`).  The one exception, by design, is the
append-one-line path of :func:`mpsensor.sweep.run_sweep`: a record is
appended to the JSON Lines file with one ``write`` of its full line, then
``flush`` and ``os.fsync``, so that a crash loses at most the line being
written (resume drops a truncated last line and rewrites the file
atomically).

:func:`dumps_scenario` / :func:`write_scenario` write a scenario back as a
scenario file that :func:`load_scenario` reads as an equal scenario.

This module is longer than 600 lines because the scenario schema is read
and written here, in one place: the parser, the writer and the file
helpers share its key lists.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import enum
import json
import math
import os
import tempfile
import tomllib
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path, PurePath
from typing import Any

import numpy as np

from mpsensor._validation import Checker
from mpsensor.errors import MISSING, InvalidArgumentError, Problem, ScenarioError
from mpsensor.scenario import (
    GAME_KEYS,
    CoverageSettings,
    GameConfig,
    Obstacle,
    Platform,
    Scenario,
    Sensor,
    Target,
    Workspace,
    scenario_problems,
    workspace_problems,
)
from mpsensor.scenario.checks import (
    MAX_SENSORS,
    MAX_TARGETS,
    check_counts,
    count_at_most,
    obstacle_counts,
    with_default_names,
)

__all__ = [
    "MAX_FILE_BYTES",
    "MAX_NESTING",
    "SCHEMA_VERSION",
    "atomic_write_bytes",
    "atomic_write_text",
    "dumps_json",
    "dumps_scenario",
    "load_scenario",
    "parse_scenario",
    "read_toml",
    "to_jsonable",
    "write_json",
    "write_scenario",
]

#: The only scenario-file schema version this version of mpsensor reads.
SCHEMA_VERSION = 1

#: Largest TOML file :func:`read_toml` reads, bytes (read no further).
MAX_FILE_BYTES = 16 * 2**20

#: Deepest nesting of arrays and tables in a TOML document (``tomllib``
#: recurses once per level).
MAX_NESTING = 32

_TOP_KEYS = (
    "schema_version",
    "name",
    "description",
    "k",
    "k_partial",
    "coverage",
    "workspace",
    "sensors",
    "targets",
    "game",
)
_TOP_REQUIRED = ("schema_version", "k", "workspace", "sensors")
_COVERAGE_KEYS = ("boundary_step", "model", "geometry")
_WORKSPACE_KEYS = ("side", "obstacles")
_OBSTACLE_KEYS = ("name", "vertices")
_SENSOR_KEYS = ("name", "position", "heading", "radius", "platform", "v_max", "omega_max")
_SENSOR_REQUIRED = ("position", "radius")
_PLATFORM_KEYS = ("square", "vertices")
_TARGET_KEYS = ("name", "entry_point", "start", "heading", "speed", "t0", "motion")
_TARGET_REQUIRED = ("heading", "speed")  # and one of entry_point / start (Target checks it)

# Valid stand-ins for missing required keys, so that an object with a missing
# key still has its other keys checked (the object itself is then discarded).
_PLACEHOLDERS: dict[str, Any] = {
    "vertices": ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0)),
    "position": (0.0, 0.0),
    "radius": 1.0,
    "entry_point": (0.0, 0.0),
    "heading": 0.0,
    "speed": 1.0,
}


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


class _Parser:
    """Walks a TOML document, collecting problems in ``self.chk``."""

    def __init__(self) -> None:
        self.chk = Checker()

    # -- structure ---------------------------------------------------------

    def table(self, path: str, value: Any, hint: str = "") -> Mapping[str, Any] | None:
        if not isinstance(value, Mapping):
            self.chk.add(path, value, "must be a table" + (f" ({hint})" if hint else ""))
            return None
        return value

    def array_of_tables(self, path: str, value: Any) -> list[Any] | None:
        if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Sequence):
            self.chk.add(path, value, f"must be an array of tables ([[{path}]])")
            return None
        return list(value)

    def keys(
        self,
        path: str,
        table: Mapping[str, Any],
        allowed: Sequence[str],
        required: Sequence[str] = (),
    ) -> list[str]:
        """Report unknown and missing keys; return the missing ones."""
        for key, value in table.items():
            if key not in allowed:
                rule = f"unknown key (allowed: {', '.join(allowed)})"
                self.chk.add(_join(path, str(key)), value, rule)
        missing = [key for key in required if key not in table]
        for key in missing:
            self.chk.add(_join(path, key), MISSING, "required key is missing")
        return missing

    def build(
        self,
        path: str,
        cls: Callable[..., Any],
        table: Mapping[str, Any],
        allowed: Sequence[str],
        required: Sequence[str],
        **overrides: Any,
    ) -> Any:
        """Construct ``cls`` from a table; None (problems recorded) on failure."""
        missing = self.keys(path, table, allowed, required)
        kwargs = {key: table[key] for key in allowed if key in table}
        kwargs.update({key: _PLACEHOLDERS[key] for key in missing})
        kwargs.update(overrides)
        try:
            obj = cls(**kwargs)
        except InvalidArgumentError as exc:
            self.chk.extend(exc.problems, path)
            return None
        return None if missing else obj

    # -- sections ----------------------------------------------------------

    def coverage(self, data: Mapping[str, Any]) -> CoverageSettings | None:
        if "coverage" not in data:
            return CoverageSettings()
        table = self.table("coverage", data["coverage"])
        if table is None:
            return None
        return self.build("coverage", CoverageSettings, table, _COVERAGE_KEYS, ())

    def game(self, data: Mapping[str, Any]) -> GameConfig | None:
        if "game" not in data:
            return GameConfig()
        table = self.table("game", data["game"])
        if table is None:
            return None
        return self.build("game", GameConfig, table, GAME_KEYS, ())

    def workspace(
        self, data: Mapping[str, Any]
    ) -> tuple[float | None, list[Obstacle | None], Workspace | None]:
        table = self.table("workspace", data["workspace"]) if "workspace" in data else None
        if table is None:
            return None, [], None
        n_before = len(self.chk.problems)
        self.keys("workspace", table, _WORKSPACE_KEYS, ("side",))
        side = self.chk.number("workspace.side", table["side"], gt=0) if "side" in table else None
        obstacles: list[Obstacle | None] = []
        if "obstacles" in table:
            items = self.array_of_tables("workspace.obstacles", table["obstacles"]) or []
            if not obstacle_counts(self.chk, "workspace.obstacles", items):
                items = []
            for i, item in enumerate(items):
                path = f"workspace.obstacles[{i}]"
                t = self.table(path, item)
                obst = None
                if t is not None:
                    obst = self.build(path, Obstacle, t, _OBSTACLE_KEYS, ("vertices",))
                obstacles.append(obst)
        self.chk.extend(workspace_problems(side, obstacles), "workspace")
        workspace = None
        if len(self.chk.problems) == n_before and side is not None:
            workspace = Workspace(side, tuple(o for o in obstacles if o is not None))
        return side, obstacles, workspace

    def platform(self, path: str, value: Any) -> tuple[Platform | None, bool]:
        """Parse a platform table; return (platform, ok)."""
        hint = "{ square = side } or { vertices = [[x, y], ...] }"
        table = self.table(path, value, hint)
        if table is None:
            return None, False
        self.keys(path, table, _PLATFORM_KEYS)
        present = [key for key in _PLATFORM_KEYS if key in table]
        if len(present) != 1:
            rule = f"must have exactly one of the keys square, vertices ({hint})"
            self.chk.add(path, dict(table), rule)
            return None, False
        try:
            if present[0] == "square":
                return Platform.square(table["square"]), True
            return Platform(table["vertices"]), True
        except ScenarioError as exc:
            self.chk.extend(exc.problems, path)
            return None, False

    def sensors(self, data: Mapping[str, Any]) -> list[Sensor | None] | None:
        if "sensors" not in data:
            return None
        items = self.array_of_tables("sensors", data["sensors"])
        if items is None or not count_at_most(self.chk, "sensors", items, MAX_SENSORS, "sensors"):
            return None
        sensors: list[Sensor | None] = []
        for i, item in enumerate(items):
            path = f"sensors[{i}]"
            table = self.table(path, item)
            if table is None:
                sensors.append(None)
                continue
            platform, ok = None, True
            if "platform" in table:
                platform, ok = self.platform(f"{path}.platform", table["platform"])
            sensor = self.build(
                path, Sensor, table, _SENSOR_KEYS, _SENSOR_REQUIRED, platform=platform
            )
            sensors.append(sensor if ok else None)
        return sensors

    def targets(self, data: Mapping[str, Any]) -> list[Target | None] | None:
        if "targets" not in data:
            return []
        items = self.array_of_tables("targets", data["targets"])
        if items is None or not count_at_most(self.chk, "targets", items, MAX_TARGETS, "targets"):
            return None
        targets: list[Target | None] = []
        for i, item in enumerate(items):
            path = f"targets[{i}]"
            table = self.table(path, item)
            if table is None:
                targets.append(None)
                continue
            extra = {} if "entry_point" in table else {"entry_point": None}
            targets.append(self.build(path, Target, table, _TARGET_KEYS, _TARGET_REQUIRED, **extra))
        return targets


def _with_source(exc: ScenarioError, source: str) -> ScenarioError:
    exc.source = source  # type: ignore[attr-defined]
    if source:
        exc.add_note(f"(while reading {source})")
    return exc


def parse_scenario(data: Mapping[str, Any], *, source: str = "") -> Scenario:
    """Build a :class:`~mpsensor.scenario.Scenario` from a parsed TOML document.

    Parameters
    ----------
    data : Mapping
        The document, as returned by :func:`tomllib.load` (schema in
        ``problems/README.md``).
    source : str, optional
        Where the data came from (a file name); attached to the error as its
        ``source`` attribute and as an exception note.

    Returns
    -------
    Scenario

    Raises
    ------
    mpsensor.errors.ScenarioError
        Listing every problem found, with full key paths.
    """
    p = _Parser()
    chk = p.chk
    if not isinstance(data, Mapping):
        chk.add("", data, "must be a table (a TOML document)")
        raise _with_source(ScenarioError(chk.problems), source)

    p.keys("", data, _TOP_KEYS, _TOP_REQUIRED)
    if "schema_version" in data:
        version = chk.integer("schema_version", data["schema_version"])
        if version is not None and version != SCHEMA_VERSION:
            rule = f"must be {SCHEMA_VERSION} (the schema version this mpsensor reads)"
            chk.add("schema_version", version, rule)
    k, k_partial = check_counts(chk, data.get("k", MISSING), data.get("k_partial"))
    name = chk.string("name", data["name"]) if "name" in data else ""
    description = chk.string("description", data["description"]) if "description" in data else ""
    coverage = p.coverage(data)
    game = p.game(data)
    side, obstacles, workspace = p.workspace(data)
    sensors = p.sensors(data)
    targets = p.targets(data)

    if not chk.problems:
        assert workspace is not None and sensors is not None and coverage is not None
        assert game is not None
        try:
            return Scenario(
                workspace=workspace,
                sensors=tuple(s for s in sensors if s is not None),
                targets=tuple(t for t in targets or () if t is not None),
                k=k,  # type: ignore[arg-type]
                name=name or "",
                k_partial=k_partial,
                coverage=coverage,
                description=description or "",
                game=game,
            )
        except ScenarioError as exc:
            raise _with_source(exc, source) from None

    sensors = with_default_names(sensors, "sensor")
    targets = with_default_names(targets, "target")
    chk.extend(scenario_problems(side, obstacles, sensors, targets, coverage))
    raise _with_source(ScenarioError(chk.problems), source)


def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Read a scenario file (TOML, schema in ``problems/README.md``).

    Parameters
    ----------
    path : str or path-like
        The file.

    Returns
    -------
    Scenario

    Raises
    ------
    mpsensor.errors.ScenarioError
        If the file cannot be read or parsed (one problem with an empty path
        naming the file), or lists every problem of its content.
    """
    p = _path("path", path)
    try:
        data = read_toml(p, what="scenario file")
    except InvalidArgumentError as exc:
        raise ScenarioError(Problem("", MISSING, exc.problems[0].rule)) from None
    return parse_scenario(data, source=str(p))


def _path(name: str, value: Any) -> Path:
    """A file path argument: a str or path-like (not bytes, not a number)."""
    if not isinstance(value, (str, os.PathLike)) or isinstance(value, bytes):
        raise InvalidArgumentError(Problem(name, value, "must be a file path (str or path-like)"))
    return Path(value)


def read_toml(path: str | os.PathLike[str], *, what: str = "TOML file") -> dict[str, Any]:
    """Read a TOML file: the one TOML reader of mpsensor.

    Parameters
    ----------
    path : str or path-like
        The file.
    what : str
        What the file is, for the message (``"scenario file"``).

    Returns
    -------
    dict
        The document, as :func:`tomllib.load` returns it.

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        Naming ``path`` if the file cannot be read (missing, a folder,
        unreadable), is larger than :data:`MAX_FILE_BYTES`, is not valid
        UTF-8, not valid TOML, or nests arrays and tables deeper than
        :data:`MAX_NESTING` levels.

    Examples
    --------
    >>> read_toml("nope.toml")
    Traceback (most recent call last):
    ...
    mpsensor.errors.InvalidArgumentError: path: cannot read TOML file 'nope.toml': no such file
    """
    p = _path("path", path)
    deep = f"arrays and tables nested deeper than {MAX_NESTING} levels"
    try:
        with p.open("rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)  # never more (a device, a huge file)
        if len(raw) > MAX_FILE_BYTES:
            rule = f"cannot read {what} {str(p)!r}: larger than {MAX_FILE_BYTES:,} bytes"
        else:
            data = tomllib.loads(raw.decode("utf-8"))
            if _nesting(data) <= MAX_NESTING:
                return data
            rule = f"cannot parse TOML file {str(p)!r}: {deep}"
    except FileNotFoundError:
        rule = f"cannot read {what} {str(p)!r}: no such file"
    except OSError as exc:
        rule = f"cannot read {what} {str(p)!r}: {exc.strerror or exc}"
    except tomllib.TOMLDecodeError as exc:
        rule = f"cannot parse TOML file {str(p)!r}: {exc}"
    except UnicodeDecodeError as exc:
        rule = f"cannot parse TOML file {str(p)!r}: not valid UTF-8 ({exc.reason})"
    except RecursionError:  # tomllib recurses once per level of nesting
        rule = f"cannot parse TOML file {str(p)!r}: {deep}"
    raise InvalidArgumentError(Problem("path", MISSING, rule))


def _nesting(data: Any) -> int:
    """Depth of nested arrays and tables of a parsed document (iterative)."""
    deepest = 0
    stack = [(data, 0)]
    while stack:
        node, depth = stack.pop()
        deepest = max(deepest, depth)
        if depth > MAX_NESTING:
            break
        if isinstance(node, dict):
            stack.extend((v, depth + 1) for v in node.values())
        elif isinstance(node, list):
            stack.extend((v, depth + 1) for v in node)
    return deepest


# --------------------------------------------------------------------------
# JSON out


def _float(x: float) -> float | None:
    return x if math.isfinite(x) else None


def to_jsonable(obj: Any) -> Any:
    """Convert an object to plain JSON-compatible Python data.

    Handles, recursively: dataclass instances (a dict of their fields),
    mappings (keys turned into strings), lists, tuples and sets, numpy
    arrays and scalars, :class:`enum.Enum` (its value), paths (``str``),
    dates and times (ISO 8601), objects with a ``__geo_interface__`` (shapely
    geometry, as GeoJSON) and floats, non-finite floats becoming ``None``
    (JSON ``null``).

    Parameters
    ----------
    obj : Any
        The object.

    Returns
    -------
    Any
        ``None``, bool, int, float, str, list or dict, nested.

    Raises
    ------
    TypeError
        For objects of any other type.
    """
    if isinstance(obj, enum.Enum):
        return to_jsonable(obj.value)
    if obj is None or isinstance(obj, (bool, int)):
        return obj
    if isinstance(obj, float):
        return _float(obj)
    if isinstance(obj, str):
        return str(obj)
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind == "f":
            out = obj.astype(object)
            out[~np.isfinite(obj)] = None
            return out.tolist()
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return to_jsonable(obj.item())
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, Mapping):
        return {_key(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(x) for x in obj]
    if isinstance(obj, (set, frozenset)):
        items = [to_jsonable(x) for x in obj]
        try:
            return sorted(items)
        except TypeError:
            return items
    if isinstance(obj, PurePath):
        return str(obj)
    if isinstance(obj, (_dt.datetime, _dt.date, _dt.time)):
        return obj.isoformat()
    if hasattr(obj, "__geo_interface__"):
        return to_jsonable(obj.__geo_interface__)
    raise TypeError(f"cannot convert an object of type {type(obj).__name__} to JSON")


def _key(k: Any) -> str:
    k = to_jsonable(k)
    return k if isinstance(k, str) else json.dumps(k)


def dumps_json(obj: Any) -> str:
    """Serialise ``obj`` (through :func:`to_jsonable`) as indented JSON.

    Parameters
    ----------
    obj : Any
        Anything :func:`to_jsonable` accepts.

    Returns
    -------
    str
        JSON text with ``indent=2``, no trailing newline; never ``NaN``.
    """
    return json.dumps(to_jsonable(obj), indent=2, allow_nan=False)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write bytes to a file atomically: the one file writer of mpsensor.

    The data is written to a temporary file in the same folder, flushed to
    disk and moved over ``path`` with :func:`os.replace`, so a reader never
    sees a partial file.  The parent folder is created if needed; the file
    keeps the mode of the file it replaces (``0o644`` for a new file).

    Parameters
    ----------
    path : str or path-like
        Destination file.
    data : bytes

    Returns
    -------
    pathlib.Path
        The destination.
    """
    dest = Path(path)
    dest.parent.mkdir(parents=True, exist_ok=True)
    mode = dest.stat().st_mode & 0o777 if dest.exists() else 0o644
    fd, tmp = tempfile.mkstemp(dir=dest.parent, prefix=f".{dest.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, dest)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return dest


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write text (UTF-8, newlines as given) to a file atomically.

    :func:`atomic_write_bytes` of the encoded text.

    Parameters
    ----------
    path : str or path-like
        Destination file.
    text : str

    Returns
    -------
    pathlib.Path
        The destination.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = atomic_write_text(pathlib.Path(tempfile.mkdtemp()) / "a.txt", "one\\n")
    >>> path.read_text()
    'one\\n'
    """
    return atomic_write_bytes(path, text.encode("utf-8"))


def write_json(path: str | os.PathLike[str], obj: Any) -> Path:
    """Write ``obj`` as JSON (:func:`dumps_json` and a newline), atomically.

    Parameters
    ----------
    path : str or path-like
        Destination file (see :func:`atomic_write_bytes`).
    obj : Any
        Anything :func:`to_jsonable` accepts.

    Returns
    -------
    pathlib.Path
        The destination.
    """
    return atomic_write_text(path, dumps_json(obj) + "\n")  # fails before any file is touched


# --------------------------------------------------------------------------
# Scenario files out (TOML)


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
        lines += [f"{k} = {_toml_value(v)}" for k, v in _record_keys(target, ("name",))]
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
