"""The structural types the cross-object checks annotate with
(mpsensor.scenario.protocols): the scenario's records satisfy them, and the
checks no longer import the records (the type-checking-only cycle is gone)."""

from __future__ import annotations

import ast
from pathlib import Path

from conftest import ROOT

from mpsensor.io import load_scenario
from mpsensor.scenario import checks
from mpsensor.scenario.protocols import ObstacleLike, PlatformLike, SensorLike, TargetLike


def test_the_records_satisfy_the_protocols():
    sc = load_scenario(ROOT / "problems" / "scenario2.toml")
    assert sc.workspace.obstacles and sc.targets
    assert all(isinstance(o, ObstacleLike) for o in sc.workspace.obstacles)
    assert all(isinstance(s, SensorLike) for s in sc.sensors)
    assert all(isinstance(t, TargetLike) for t in sc.targets)
    platforms = [s.platform for s in sc.sensors if s.platform is not None]
    assert platforms and all(isinstance(p, PlatformLike) for p in platforms)
    assert not isinstance(object(), SensorLike)


def test_the_checks_do_not_import_the_records():
    tree = ast.parse(Path(checks.__file__).read_text(encoding="utf-8"))
    imported = {
        node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) and node.module
    }
    assert "mpsensor.scenario.records" not in imported
    assert "mpsensor.scenario.target" not in imported
