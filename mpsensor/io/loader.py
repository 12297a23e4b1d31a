"""Scenario files in: the parser of the scenario schema (``schema_version = 1``).

The schema is documented, key by key, in ``problems/README.md``.
:func:`load_scenario` and :func:`parse_scenario` never let bad input escape
as a raw traceback: they raise one :class:`~mpsensor.errors.ScenarioError`
listing every problem found, with full key paths (``sensors[2].radius``,
``workspace.obstacles[0].vertices``): unknown and missing keys, wrong types,
non-finite numbers, the checks of the dataclasses of :mod:`mpsensor.scenario`
and the cross-object checks of :func:`mpsensor.scenario.scenario_problems`.
An object that fails its own checks (a sensor with a bad radius, say) is left
out of the cross-object checks, which still run on the others.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from mpsensor._validation import Checker, unknown_key_rule
from mpsensor.errors import MISSING, InvalidArgumentError, Problem, ScenarioError
from mpsensor.io.toml import as_path, read_toml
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
    magnitude,
    obstacle_counts,
    with_default_names,
)
from mpsensor.scenario.motion import MOTIONS

__all__ = ["SCHEMA_VERSION", "load_scenario", "parse_scenario"]

#: The only scenario-file schema version this version of mpsensor reads.
SCHEMA_VERSION = 1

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


def _params_tables() -> dict[str, type]:
    """Motion name -> its parameter record, for the models that have parameters
    (the inline table named after the model: ``manoeuvre = { rate = 0.1 }``)."""
    return {name: cls.Params for name, cls in MOTIONS.items() if cls.Params is not None}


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
                self.chk.add(_join(path, str(key)), value, unknown_key_rule(key, allowed))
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
        side = None
        if "side" in table:  # within mpsensor's magnitudes, as Workspace checks it
            side = self.chk.number("workspace.side", table["side"], gt=0)
            side = magnitude(self.chk, "workspace.side", side, positive=True)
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
            extra: dict[str, Any] = {} if "entry_point" in table else {"entry_point": None}
            params = self.motion_params(path, table)
            if params is not None:
                extra["motion_params"] = params
            named = tuple(_params_tables())  # checked by motion_params, not passed on
            rest = {k: v for k, v in table.items() if k not in named}
            allowed = _TARGET_KEYS + named
            targets.append(self.build(path, Target, rest, allowed, _TARGET_REQUIRED, **extra))
        return targets

    def motion_params(self, path: str, table: Mapping[str, Any]) -> Any:
        """The parameter record of a target's motion, from the table named after
        it (None: absent, or problems recorded)."""
        motion = table.get("motion", "cross")
        out = None
        for name, cls in _params_tables().items():
            if name not in table:
                continue
            where = f"{path}.{name}"
            if motion != name:
                rule = f'is the parameter table of motion = "{name}", not of "{motion}"'
                self.chk.add(where, table[name], rule)
                continue
            sub = self.table(where, table[name], f"{name} = {{ key = value, ... }}")
            if sub is not None:
                keys = tuple(f.name for f in dataclasses.fields(cls))
                out = self.build(where, cls, sub, keys, ())
        return out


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
    p = as_path("path", path)
    try:
        data = read_toml(p, what="scenario file")
    except InvalidArgumentError as exc:
        raise ScenarioError(Problem("", MISSING, exc.problems[0].rule)) from None
    return parse_scenario(data, source=str(p))
