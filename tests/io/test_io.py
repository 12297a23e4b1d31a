"""Tests of mpsensor.io: scenario files in, JSON out."""

from __future__ import annotations

import enum
import json
import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest
from conftest import DATA

from mpsensor.errors import InvalidArgumentError, ScenarioError
from mpsensor.io import (
    atomic_write_bytes,
    atomic_write_text,
    dumps_json,
    load_scenario,
    parse_scenario,
    read_toml,
    to_jsonable,
    write_json,
)
from mpsensor.scenario import CoverageSettings, Platform, Scenario
from mpsensor.status import SolverStats, Status

BAD = sorted((DATA / "bad").glob("*.toml"))
from conftest import PROBLEMS  # noqa: E402

README = PROBLEMS / "README.md"


def read_expectations(path: Path) -> tuple[str, str, int]:
    """Parse ``# expect: <path> | <rule substring>`` and optional ``# problems: N``."""
    lines = path.read_text(encoding="utf-8").splitlines()
    m = re.fullmatch(r"# expect:\s*(.*?)\s*\|\s*(.+?)\s*", lines[0])
    assert m, f"{path.name}: first line must be '# expect: <path> | <rule>'"
    count = 1
    if len(lines) > 1 and (c := re.fullmatch(r"# problems:\s*(\d+)\s*", lines[1])):
        count = int(c.group(1))
    return m.group(1), m.group(2), count


def loads(text: str) -> Scenario:
    return parse_scenario(tomllib.loads(text))


def test_enough_bad_files():
    assert len(BAD) >= 30


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_file(path):
    key, rule, count = read_expectations(path)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    problems = info.value.problems
    assert any(p.path == key and rule in p.rule for p in problems), str(info.value)
    # each file has exactly one defect: no spurious follow-up problems
    assert len(problems) == count, str(info.value)


def test_empty_file_lists_every_required_key(tmp_path):
    f = tmp_path / "empty.toml"
    f.write_text("")
    with pytest.raises(ScenarioError) as info:
        load_scenario(f)
    assert [(p.path, p.rule) for p in info.value.problems] == [
        (key, "required key is missing") for key in ("schema_version", "k", "workspace", "sensors")
    ]


MULTI = """
schema_version = 2                     # 1: wrong version
k = 0                                  # 2: k < 1
colour = "red"                         # 3: unknown top-level key

[coverage]
model = "uniform"                      # 4: bad model

[workspace]
side = 10.0

[[workspace.obstacles]]
vertices = [[2.0, 2.0], [4.0, 2.0], [3.0, 3.0], [4.0, 4.0], [2.0, 4.0]]   # 5: non-convex

[[workspace.obstacles]]
vertices = [[6.0, 6.0], [7.0, 6.0], [7.0, 7.0], [6.0, 7.0]]

[[workspace.obstacles]]
vertices = [[6.5, 6.5], [8.0, 6.5], [8.0, 8.0]]                           # 6: overlaps [1]

[[sensors]]
position = [6.5, 6.2]                  # 7: inside obstacle [1] (but not [2])
radius = 1.0

[[sensors]]
position = [11.0, 5.0]                 # 8: outside S
radius = 1.0
v_max = 1.0
omega_max = 1.0

[[sensors]]
name = "sensor2"                       # 9: the default name of sensors[1]
position = [1.0, 1.0]
radius = 1.0

[[sensors]]                            # failed objects are left out of the cross checks
position = [20.0, 20.0]                #    (so this is not reported)
radius = -1.0                          # 10: radius <= 0
range = 3                              # 11: unknown key
v_max = 1.0                            # 12: omega_max missing

[[sensors]]
position = [1.0, 9.0]
radius = "big"                         # 13: not a number
platform = { square = 0.2, circle = 1 } # 14: unknown platform key

[[targets]]
entry_point = [5.0, 5.0]               # 15: not on the boundary
heading = 0.0
speed = 0.5

[[targets]]
entry_point = [0.0, 5.0]
heading = 3.0                          # 16: pointing out of S
speed = 0.5

[[targets]]
entry_point = [0.0, 5.0]
heading = 0.0
speed = nan                            # 17: not finite

[[targets]]
entry_point = [0.0, 5.0]
heading = 0.0
                                       # 18: speed missing
"""


def test_multiple_defects_reported_together():
    with pytest.raises(ScenarioError) as info:
        loads(MULTI)
    got = {(p.path, p.rule.split(" (")[0]) for p in info.value.problems}
    expected = {
        ("schema_version", "must be 1"),
        ("k", "must be >= 1"),
        ("colour", "unknown key"),
        ("coverage.model", 'must be one of "paper", "isotropic"'),
        ("workspace.obstacles[0].vertices", "must be convex"),
        ("workspace.obstacles[2].vertices", "must not overlap obstacles[1]"),
        ("sensors[0].position", "must not lie inside or on workspace.obstacles[1]"),
        ("sensors[1].position", "must lie in the workspace [0, 10]^2"),
        ("sensors[2].name", "must be unique"),
        ("sensors[3].radius", "must be > 0"),
        ("sensors[3].range", "unknown key"),
        ("sensors[3].omega_max", "is required when v_max > 0"),
        ("sensors[4].radius", "must be a number"),
        ("sensors[4].platform.circle", "unknown key"),
        ("targets[0].entry_point", "must lie on the boundary of the workspace [0, 10]^2"),
        ("targets[1].heading", "must point strictly into the workspace"),
        ("targets[2].speed", "must be finite"),
        ("targets[3].speed", "required key is missing"),
    }
    assert got == expected
    assert len(info.value.problems) == 18
    assert str(info.value).startswith("18 problems in scenario:\n")


def test_error_names_the_source(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text((DATA / "bad" / "negative_radius.toml").read_text())
    with pytest.raises(ScenarioError) as info:
        load_scenario(f)
    assert info.value.source == str(f)
    assert any(str(f) in note for note in info.value.__notes__)


def test_good_minimal():
    sc = load_scenario(DATA / "good_minimal.toml")
    assert sc.name == "" and sc.description == ""
    assert sc.k == 2 and sc.k_partial == 2
    assert sc.coverage == CoverageSettings(boundary_step=0.1, model="paper", geometry="ray")
    assert sc.workspace.side == 10.0 and len(sc.workspace.obstacles) == 1
    # the clockwise obstacle is stored counter-clockwise
    assert sc.workspace.obstacles[0].polygon.exterior.is_ccw
    assert sc.positions.shape == (3, 2) and sc.radii.shape == (3,)
    np.testing.assert_array_equal(sc.positions, [[2, 2], [8, 2], [5, 9]])
    np.testing.assert_array_equal(sc.radii, [1.5, 1.5, 2.0])
    assert [s.name for s in sc.sensors] == ["sensor1", "sensor2", "north"]
    s1, s2, s3 = sc.sensors
    assert (s1.heading, s1.v_max, s1.omega_max, s1.platform) == (0.0, 0.0, None, None)
    assert s2.platform == Platform.square(0.5) and s2.turn_radius == pytest.approx(0.5)
    assert s3.heading == pytest.approx(math.pi / 2)
    (t,) = sc.targets
    assert (t.name, t.t0, t.speed, t.entry_point) == ("target1", 0.0, 0.4, (0.0, 6.5))
    assert load_scenario(str(DATA / "good_minimal.toml")) == sc


def test_readme_example_loads():
    text = README.read_text(encoding="utf-8")
    m = re.search(r"```toml\n(.*?)```", text, re.S)
    assert m, "problems/README.md must contain an annotated ```toml example"
    sc = loads(m.group(1))
    assert sc.k == 3 and sc.k_partial == 2
    assert [s.name for s in sc.sensors] == ["s1", "s2", "s3", "sensor4"]
    assert [t.name for t in sc.targets] == ["t1", "target2"]
    assert all(isinstance(s.platform, Platform) for s in sc.sensors[:2])


def test_readme_documents_every_key():
    text = README.read_text(encoding="utf-8")
    table_keys = set(re.findall(r"^\| `([^`]+)` \|", text, re.M))
    for key in [
        "schema_version",
        "k",
        "k_partial",
        "coverage.boundary_step",
        "coverage.model",
        "coverage.geometry",
        "workspace.side",
        "workspace.obstacles[i].vertices",
        "sensors[i].radius",
        "sensors[i].platform.square",
        "sensors[i].omega_max",
        "targets[i].t0",
    ]:
        assert key in table_keys


def test_missing_file(tmp_path):
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path / "nope.toml")
    (p,) = info.value.problems
    assert p.path == "" and "nope.toml" in p.rule and "no such file" in p.rule


def test_directory_and_bad_utf8(tmp_path):
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path)
    assert "cannot read scenario file" in info.value.problems[0].rule
    f = tmp_path / "latin1.toml"
    f.write_bytes(b'name = "caf\xe9"\n')
    with pytest.raises(ScenarioError) as info:
        load_scenario(f)
    assert "UTF-8" in info.value.problems[0].rule


def test_syntax_error_message(tmp_path):
    f = tmp_path / "broken.toml"
    f.write_text("schema_version = 1\nk = = 2\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(f)
    (p,) = info.value.problems
    assert p.path == "" and "broken.toml" in p.rule and "line" in p.rule
    assert str(p).startswith("<scenario>: cannot parse TOML file")


def test_parse_rejects_non_mapping():
    with pytest.raises(ScenarioError) as info:
        parse_scenario([1, 2])  # type: ignore[arg-type]
    assert info.value.problems[0].path == ""


def test_targets_and_coverage_must_be_tables():
    base = "schema_version = 1\nk = 1\nworkspace = { side = 4 }\n"
    base += "sensors = [{ position = [1, 1], radius = 1 }]\n"
    assert loads(base).n_sensors == 1
    with pytest.raises(ScenarioError) as info:
        loads(base + "targets = 3\ncoverage = 1\n")
    assert sorted(p.path for p in info.value.problems) == ["coverage", "targets"]
    with pytest.raises(ScenarioError) as info:
        loads(base + "targets = [1]\n")
    assert [p.path for p in info.value.problems] == ["targets[0]"]


# ---------------------------------------------------------------- JSON


class Colour(enum.Enum):
    RED = "red"


def test_to_jsonable_scenario_round_trip():
    sc = load_scenario(DATA / "good_minimal.toml")
    data = to_jsonable(sc)
    text = json.dumps(data, allow_nan=False)
    back = json.loads(text)
    assert back == data
    assert back["k"] == 2
    assert back["sensors"][1]["platform"]["vertices"][0] == [-0.25, -0.25]
    assert back["sensors"][0]["platform"] is None
    assert back["coverage"] == {"boundary_step": 0.1, "model": "paper", "geometry": "ray"}
    assert back["workspace"]["obstacles"][0]["vertices"][0] == [7.0, 6.0]


def test_to_jsonable_types():
    obj = {
        "nan": math.nan,
        "inf": -math.inf,
        "arr": np.array([1.0, np.nan, np.inf]),
        "iarr": np.arange(3, dtype=np.int32),
        "np": (np.float64(2.5), np.int64(3), np.bool_(True), np.float32("nan")),
        "status": Status.OPTIMAL,
        "colour": Colour.RED,
        "path": Path("a") / "b.json",
        "stats": SolverStats("ipopt", 5, 0.5, {"starts": 3}),
        "set": {3, 1, 2},
        1: "int key",
    }
    out = to_jsonable(obj)
    assert out == {
        "nan": None,
        "inf": None,
        "arr": [1.0, None, None],
        "iarr": [0, 1, 2],
        "np": [2.5, 3, True, None],
        "status": "optimal",
        "colour": "red",
        "path": str(Path("a") / "b.json"),
        "stats": {"solver": "ipopt", "iterations": 5, "wall_time": 0.5, "extra": {"starts": 3}},
        "set": [1, 2, 3],
        "1": "int key",
    }
    assert type(out["np"][1]) is int and type(out["status"]) is str
    assert json.loads(dumps_json(obj))["nan"] is None
    assert "NaN" not in dumps_json(obj)


def test_to_jsonable_shapely_and_errors():
    import shapely

    assert to_jsonable(shapely.Point(1.0, 2.0)) == {"type": "Point", "coordinates": [1.0, 2.0]}
    with pytest.raises(TypeError, match="object"):
        to_jsonable(object())


def test_write_json_atomic(tmp_path):
    dest = tmp_path / "out" / "result.json"
    assert write_json(dest, {"a": [1, np.nan]}) == dest
    assert dest.read_text().endswith("\n")
    assert json.loads(dest.read_text()) == {"a": [1, None]}
    assert '\n  "a": [' in dest.read_text()  # indent=2
    write_json(dest, {"b": 2})
    assert json.loads(dest.read_text()) == {"b": 2}
    # a failure leaves the old file alone and no temporary file behind
    with pytest.raises(TypeError):
        write_json(dest, {"c": object()})
    assert json.loads(dest.read_text()) == {"b": 2}
    assert [p.name for p in dest.parent.iterdir()] == ["result.json"]


def test_atomic_writers_keep_the_mode(tmp_path):
    dest = tmp_path / "new" / "a.bin"
    assert atomic_write_bytes(dest, b"\x00\x01") == dest and dest.read_bytes() == b"\x00\x01"
    assert dest.stat().st_mode & 0o777 == 0o644
    dest.chmod(0o600)
    atomic_write_text(dest, "caf\u00e9\r\n")  # UTF-8, newlines as given
    assert dest.read_bytes() == "caf\u00e9\r\n".encode() and dest.stat().st_mode & 0o777 == 0o600
    assert [p.name for p in dest.parent.iterdir()] == ["a.bin"]


def test_read_toml_names_the_path(tmp_path):
    f = tmp_path / "a.toml"
    f.write_text("x = 1\n")
    assert read_toml(f) == {"x": 1}
    for bad, words in (
        (tmp_path / "nope.toml", "cannot read sweep spec"),
        (tmp_path, "cannot read sweep spec"),
    ):
        with pytest.raises(InvalidArgumentError, match=words) as info:
            read_toml(bad, what="sweep spec")
        assert info.value.argument == "path" and str(bad) in str(info.value)
    f.write_text("x = [\n")
    with pytest.raises(InvalidArgumentError, match="cannot parse TOML file") as info:
        read_toml(f)
    assert not isinstance(info.value, ScenarioError)


# ---------------------------------------------------------------- [game]

GAME_BASE = (
    "schema_version = 1\nk = 2\nworkspace = { side = 10 }\n"
    "sensors = [{ position = [1, 1], radius = 1 }, { position = [5, 5], radius = 1 }]\n"
)


def test_game_table_round_trip(tmp_path):
    from mpsensor.sim import GameConfig

    assert loads(GAME_BASE).game == GameConfig()
    text = GAME_BASE + (
        "[game]\ndt = 0.1\nt_max = 30\ncapture_radius = 0.25\ncapture_timeframe = 0.2\n"
        "coverage_update_interval = 5.0\np_detect = 0.9\nfalse_alarm_rate = 0.01\n"
        'measurement_noise = 0.02\nplacement = "greedy"\nreplan_interval = 1.0\nseed = 7\n'
    )
    f = tmp_path / "game.toml"
    f.write_text(text)
    sc = load_scenario(f)
    cfg = GameConfig.from_scenario(sc)
    assert cfg == GameConfig(
        dt=0.1,
        t_max=30.0,
        capture_radius=0.25,
        capture_timeframe=0.2,
        coverage_update_interval=5.0,
        p_detect=0.9,
        false_alarm_rate=0.01,
        measurement_noise=0.02,
        placement="greedy",
        replan_interval=1.0,
        seed=7,
    )
    assert sc.game.given()["t_max"] == 30.0 and isinstance(sc.game.t_max, float)
    assert to_jsonable(sc)["game"]["seed"] == 7
    partial = GameConfig.from_scenario(loads(GAME_BASE + "[game]\nt_max = 5\n"))
    assert partial == GameConfig(t_max=5.0)


def test_game_table_errors():
    with pytest.raises(ScenarioError) as info:
        loads(
            GAME_BASE + '[game]\ndt = -1\np_detect = 2\nplacement = "magic"\nseed = 1.5\nfoo = 1\n'
        )
    paths = sorted(p.path for p in info.value.problems)
    assert paths == ["game.dt", "game.foo", "game.p_detect", "game.placement", "game.seed"]
    text = str(info.value)
    assert "game.dt: must be > 0, got -1" in text
    assert "game.p_detect: must be <= 1, got 2.0" in text
    with pytest.raises(ScenarioError) as info:
        loads(GAME_BASE + "game = 3\n")
    assert [p.path for p in info.value.problems] == ["game"]
    with pytest.raises(ScenarioError) as info:
        loads(GAME_BASE + "[game]\ndt = 2\nt_max = 1\n")
    assert [str(p) for p in info.value.problems] == ["game.dt: must be <= t_max (1.0), got 2.0"]


def test_the_io_package_reexports_its_modules_names():
    """mpsensor.io is a package of four modules; every public name is at mpsensor.io."""
    import importlib

    import mpsensor.io as io_package

    for name in ("toml", "loader", "writer", "files"):
        module = importlib.import_module(f"mpsensor.io.{name}")
        for public in module.__all__:
            if public != "as_path":  # the path check the loader shares
                assert getattr(io_package, public) is getattr(module, public), public
