"""Hostile input to the scenario loader and records (issue 13's audit), and the
stated limits (mpsensor.scenario.checks, mpsensor.io): every input is
rejected with one line per problem naming the field and the rule, in bounded
time and memory, or accepted."""

from __future__ import annotations

import math
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

from mpsensor import coverage
from mpsensor.errors import ScenarioError
from mpsensor.io import MAX_FILE_BYTES, MAX_NESTING, load_scenario
from mpsensor.scenario import Obstacle, Platform, Scenario, Sensor, Target, Workspace, checks

GOOD = (ROOT / "tests" / "data" / "good_minimal.toml").read_text()
OBSTACLE = "vertices = [[6.0, 6.0], [6.0, 7.0], [7.0, 7.0], [7.0, 6.0]]"


def _load(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(text)
    return load_scenario(path)


def _problems(tmp_path, text):
    with pytest.raises(ScenarioError) as err:
        _load(tmp_path, text)
    lines = str(err.value).splitlines()
    assert lines[0].endswith("in scenario:")
    # one line per problem: "  path: rule, got value"
    assert len(lines) == 1 + len(err.value.problems)
    for line, p in zip(lines[1:], err.value.problems, strict=True):
        assert line.startswith(f"  {p.path or '<scenario>'}: ") and p.rule in line
    return err.value.problems


def test_good_file_still_loads(tmp_path):
    assert _load(tmp_path, GOOD).n_sensors == 3


def test_obstacle_vertex_1e300(tmp_path):
    text = GOOD.replace("[6.0, 6.0], [6.0, 7.0]", "[6.0, 6.0], [1e300, 7.0]")
    (p,) = _problems(tmp_path, text)
    assert p.path == "workspace.obstacles[0].vertices" and "magnitude <= 1e+100" in p.rule


def test_platform_square_1e300(tmp_path):
    (p,) = _problems(tmp_path, GOOD.replace("square = 0.5", "square = 1e300"))
    assert p.path == "sensors[1].platform.square" and "magnitude" in p.rule


@pytest.mark.parametrize("depth", [MAX_NESTING + 8, 1000, 100_000])
def test_deeply_nested_array(tmp_path, depth):
    text = GOOD.replace("k = 2", "k = 2\nextra = " + "[" * depth + "]" * depth)
    (p,) = _problems(tmp_path, text)
    assert p.path == "" and f"nested deeper than {MAX_NESTING} levels" in p.rule


def test_nesting_within_the_limit_is_only_an_unknown_key(tmp_path):
    text = GOOD.replace("k = 2", "k = 2\nextra = " + "[" * 20 + "]" * 20)
    (p,) = _problems(tmp_path, text)
    assert p.path == "extra" and "unknown key" in p.rule


def _circle(n, c=(5.0, 5.0), r=0.5):
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return ", ".join(f"[{c[0] + r * math.cos(t):.9f}, {c[1] + r * math.sin(t):.9f}]" for t in a)


def test_20000_vertex_obstacle_is_rejected_before_allocating(tmp_path):
    text = GOOD.replace(OBSTACLE, f"vertices = [{_circle(20_000)}]")
    tracemalloc.start()
    t0 = time.process_time()
    try:
        (p,) = _problems(tmp_path, text)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert p.path == "workspace.obstacles[0].vertices"
    assert "at most 1,000 vertices" in p.rule and p.value == 20_000
    # the TOML document itself is ~1 MB; the old O(n^2) check needed ~6 GB.  The
    # memory bound is the test; the time bound is loose (0.5 s quiet, 9-11 s of wall
    # time at load 12 under tracemalloc, on the code before and after issue 25's
    # campaign) and in CPU time, which a busy machine does not stretch
    assert peak < 100e6 and time.process_time() - t0 < 60.0


def test_1000_vertex_obstacle_is_accepted(tmp_path):
    text = GOOD.replace(OBSTACLE, f"vertices = [{_circle(checks.MAX_POLYGON_VERTICES)}]")
    sc = _load(tmp_path, text)
    assert len(sc.workspace.obstacles[0].vertices) == checks.MAX_POLYGON_VERTICES


def test_total_obstacle_vertices(tmp_path):
    # 11 disjoint 1,000-gons: 11,000 > 10,000 vertices in all
    blocks = "".join(
        f"\n[[workspace.obstacles]]\nvertices = [{_circle(1000, (1.0 + 0.8 * i, 1.0), 0.3)}]\n"
        for i in range(11)
    )
    text = GOOD.replace(f"[[workspace.obstacles]]\n{OBSTACLE}", blocks)
    (p,) = _problems(tmp_path, text)
    assert p.path == "workspace.obstacles" and "10,000 vertices in all" in p.rule


def test_counts_of_obstacles_sensors_targets(tmp_path):
    many = "\n".join(
        "[[workspace.obstacles]]\nvertices = [[1, 1], [1.001, 1], [1, 1.001]]" for _ in range(2001)
    )
    (p,) = _problems(tmp_path, GOOD + "\n" + many)
    assert p.path == "workspace.obstacles" and p.value == 2002  # the file's own one too
    sensors = "\n".join("[[sensors]]\nposition = [1, 1]\nradius = 1" for _ in range(1001))
    ps = _problems(tmp_path, GOOD + "\n" + sensors)
    assert [(q.path, q.value) for q in ps] == [("sensors", 1004)]
    targets = "\n".join(
        "[[targets]]\nentry_point = [0, 5]\nheading = 0\nspeed = 0.1" for _ in range(1001)
    )
    ps = _problems(tmp_path, GOOD + "\n" + targets)
    assert [(q.path, q.value) for q in ps] == [("targets", 1002)]


def test_boundary_steps(tmp_path):
    assert checks.MAX_BOUNDARY_STEPS == coverage.MAX_STEPS_PER_SIDE
    (p,) = _problems(tmp_path, _with_step(1e-9))
    assert p.path == "coverage.boundary_step" and "2,500,000 steps" in p.rule
    assert _load(tmp_path, _with_step(10.0 / 2_500_000)).boundary_step == pytest.approx(4e-6)


def _with_step(step):
    head, rest = GOOD.split("[workspace]", 1)
    return f"{head}[coverage]\nboundary_step = {step!r}\n\n[workspace]{rest}"


def test_radius_and_platform_relative_to_the_side(tmp_path):
    ps = _problems(tmp_path, GOOD.replace("radius = 2.0", "radius = 1e6"))
    assert [(q.path, q.value) for q in ps] == [("sensors[2].radius", 1e6)]
    assert "100 * side" in ps[0].rule
    ps = _problems(tmp_path, GOOD.replace("square = 0.5", "square = 30.0"))
    assert [q.path for q in ps] == ["sensors[1].platform"] and "fit in the workspace" in ps[0].rule


def test_file_size_limit(tmp_path):
    path = tmp_path / "huge.toml"
    with path.open("w") as f:
        f.write(GOOD)
        f.write("#" * (MAX_FILE_BYTES + 10) + "\n")
    with pytest.raises(ScenarioError, match="larger than 16,777,216 bytes"):
        load_scenario(path)


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="no /dev/zero on this system")
def test_endless_file_is_not_read_to_its_end():
    t0 = time.process_time()  # CPU time, the same at any load (reading to the end never ends)
    with pytest.raises(ScenarioError, match="larger than"):
        load_scenario("/dev/zero")
    assert time.process_time() - t0 < 5.0


# ---------------------------------------------------------------- the records


@pytest.mark.parametrize(
    "make, path",
    [
        (lambda: Obstacle([[0, 0], [1e300, 0], [0, 1]]), "vertices"),
        (lambda: Obstacle([[0, 0], [1, 0], [0, 1]] * 400), "vertices"),
        (lambda: Platform.square(1e300), "square"),
        (lambda: Platform.square(1e-300), "square"),
        (lambda: Platform([[-1e200, -1], [1, -1], [0, 1]]), "vertices"),
        (lambda: Sensor((1, 1), 1e-300), "radius"),
        (lambda: Sensor((1, 1), 1e300), "radius"),
        (lambda: Sensor((1e300, 1), 1.0), "position"),
        (lambda: Sensor((1, 1), 1.0, heading=1e300), "heading"),
        (lambda: Sensor((1, 1), 1.0, v_max=1e300, omega_max=1.0), "v_max"),
        (lambda: Sensor((1, 1), 1.0, v_max=1.0, omega_max=1e-300), "omega_max"),
        (lambda: Workspace(1e300), "side"),
        (lambda: Workspace(1e-300), "side"),
        (lambda: Workspace(10.0, [[[1, 1], [2, 1], [1, 2]]] * 2001), "obstacles"),
    ],
)
def test_records_reject_values_beyond_the_limits(make, path):
    with pytest.raises(ScenarioError) as err:
        make()
    assert err.value.problems[0].path == path
    assert "limit of mpsensor" in err.value.problems[0].rule


def test_records_accept_values_at_the_limits():
    Workspace(1e100)
    Sensor((1, 1), 1e-100, v_max=1e100, omega_max=1e-100)
    Platform.square(1e-3)  # polygons smaller than ~1e-6 m fail the vertex tolerance


def test_target_magnitudes():
    ws = Workspace(10.0)
    sensor = Sensor((5, 5), 1.0, v_max=1.0, omega_max=1.0)
    with pytest.raises(ScenarioError) as err:
        Scenario(ws, (sensor,), (Target((0, 5), 0.0, 0.5, t0=1e300),))
    assert [p.path for p in err.value.problems] == ["targets[0].t0"]
    with pytest.raises(ScenarioError) as err:
        Scenario(ws, (sensor,), (Target((0, 5), 0.0, 1e-300),))
    assert [p.path for p in err.value.problems] == ["targets[0].speed"]


@pytest.mark.parametrize(
    ("side", "rule"),
    [
        ("5e-324", ">= 1e-100"),  # side / 100 underflowed: ZeroDivisionError (numeric sweep)
        ("2e-322", ">= 1e-100"),
        ("1e300", "magnitude <= 1e+100"),  # side**2 overflowed: OverflowError (fuzz 10100)
    ],
)
def test_a_side_beyond_mpsensors_magnitudes_is_a_problem_not_an_exception(tmp_path, side, rule):
    """The file's side is held to the magnitudes a Workspace accepts (it was
    not: 5e-324 divided by zero in coverage, run and place; 1e300 overflowed
    an area), named among the file's problems."""
    problems = _problems(tmp_path, GOOD.replace("side = 10.0", f"side = {side}"))
    (p,) = [p for p in problems if p.path == "workspace.side"]
    assert rule in p.rule and p.value == float(side)


def test_a_heading_that_nearly_grazes_a_wall_plays_without_a_warning():
    """A target entering along the wall's normal up to 1e-310 rad: the ray's
    exit time divided by a component of ~1e-310 and overflowed, with a numpy
    RuntimeWarning (numeric_extremes.py, session 39); the exit is the other
    wall's, the same as at heading 0."""
    import warnings

    from mpsensor.geometry import ray_exit

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s = float(ray_exit([0.0, 6.5], [1.0, 1e-310], 10.0))
    assert s == float(ray_exit([0.0, 6.5], [1.0, 0.0], 10.0)) == 10.0
