"""Scenario files in (TOML), results out (JSON), one atomic file writer (layer 1).

:func:`load_scenario` / :func:`parse_scenario` raise one
:class:`~mpsensor.errors.ScenarioError` listing every problem found, with
full key paths (schema: ``problems/README.md``); :func:`dumps_scenario` /
:func:`write_scenario` write a scenario that loads as an equal one;
:func:`read_toml` is the one TOML reader; :func:`atomic_write_bytes` (and
:func:`atomic_path`, :func:`open_append`) the one file writer, which never
follows a symbolic link.
"""

from __future__ import annotations

from mpsensor.io.files import (
    atomic_path,
    atomic_write_bytes,
    atomic_write_text,
    dumps_json,
    open_append,
    to_jsonable,
    write_json,
)
from mpsensor.io.loader import SCHEMA_VERSION, load_scenario, parse_scenario
from mpsensor.io.toml import MAX_FILE_BYTES, MAX_NESTING, read_toml
from mpsensor.io.writer import dumps_scenario, write_scenario

__all__ = [
    "MAX_FILE_BYTES",
    "MAX_NESTING",
    "SCHEMA_VERSION",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_text",
    "dumps_json",
    "dumps_scenario",
    "load_scenario",
    "open_append",
    "parse_scenario",
    "read_toml",
    "to_jsonable",
    "write_json",
    "write_scenario",
]
