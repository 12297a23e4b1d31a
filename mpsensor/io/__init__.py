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

A package of four modules, re-exported here: :mod:`~mpsensor.io.toml` (the
reader and its limits), :mod:`~mpsensor.io.loader` (the scenario parser),
:mod:`~mpsensor.io.writer` (the scenario writer) and
:mod:`~mpsensor.io.files` (JSON and the atomic writer).
"""

from __future__ import annotations

from mpsensor.io.files import (
    atomic_write_bytes,
    atomic_write_text,
    dumps_json,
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
