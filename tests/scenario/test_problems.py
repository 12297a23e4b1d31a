"""The scenario files in problems/: they load, match their documentation, and
scenario2.toml reproduces the detections of the paper's Table 5.1."""

from __future__ import annotations

import importlib.util
import math
import re

import numpy as np
import pytest
from conftest import PROBLEMS

from mpsensor.coverage import CoverageSettings, track_coverage
from mpsensor.io import load_scenario

FILES = sorted(PROBLEMS.glob("*.toml"))


def test_the_three_problem_files_exist():
    assert {"scenario1.toml", "scenario2.toml", "large.toml"} <= {f.name for f in FILES}


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_problem_file_loads(path):
    sc = load_scenario(path)
    assert sc.n_sensors >= sc.k
    sc.require_k_sensors()


def test_reference_values_in_problems_readme():
    text = (PROBLEMS / "README.md").read_text()
    rows = re.findall(r"\| `(\w+\.toml)` \| P_S\^(\d) = ([0-9.]+) \|", text)
    assert len(rows) == 3
    for name, k, value in rows:
        sc = load_scenario(PROBLEMS / name)
        got = track_coverage(
            sc.positions,
            sc.radii,
            sc.workspace.side,
            int(k),
            coverage=CoverageSettings(sc.boundary_step),
        )
        assert got == pytest.approx(float(value), abs=1e-6)


def _entry_time(target, centre, radius):
    """First time t >= t0 at which the target's straight track enters the disk
    (closed form: the smaller root of |origin + (t - t0) v - c| = r)."""
    p0 = np.asarray(target.origin)
    v = target.speed * np.array([math.cos(target.heading), math.sin(target.heading)])
    w = p0 - centre
    a, b, c = v @ v, 2 * (w @ v), w @ w - radius**2
    disc = b * b - 4 * a * c
    if disc < 0:
        return None
    t1, t2 = (-b - math.sqrt(disc)) / (2 * a), (-b + math.sqrt(disc)) / (2 * a)
    if t2 < 0:
        return None
    return target.t0 + max(t1, 0.0)


def test_scenario2_reproduces_the_static_detections_of_table_5_1():
    sc = load_scenario(PROBLEMS / "scenario2.toml")
    assert sorted(sc.radii) == [1.0, 1.0, 1.0, 1.25, 1.5]
    assert sc.k == 3 and sc.k_partial == 2 and sc.workspace.side == 10.0
    assert all(s.platform is not None and s.platform.circumradius > 0 for s in sc.sensors)
    # both targets are inside S at the table's t = 0
    for t in sc.targets:
        assert t.entry_point is None and t.t0 == 0.0
        assert 0 < t.start[0] < 10 and 0 < t.start[1] < 10
    # (time, sensor, target) of Table 5.1 while the detecting sensors are static
    table = [(0.40, 1, 2), (1.70, 4, 1), (5.45, 3, 1), (6.35, 4, 2)]
    for t, s, j in table:
        got = _entry_time(sc.targets[j - 1], sc.positions[s - 1], sc.radii[s - 1])
        assert got == pytest.approx(t, abs=0.02)
    # no other sensor's initial disk is entered before the first deployment (5.45 s)
    first = {}
    for j, target in enumerate(sc.targets, start=1):
        for s in range(1, 6):
            t = _entry_time(target, sc.positions[s - 1], sc.radii[s - 1])
            if t is not None and t < 5.45 - 0.05:
                first[(s, j)] = t
    assert set(first) == {(1, 2), (4, 1)}


def test_scenario2_tracks_fit_the_table_positions():
    sc = load_scenario(PROBLEMS / "scenario2.toml")
    detections = {
        1: [(1.70, 0.49, 6.99), (5.45, 1.56, 8.06), (6.30, 1.80, 8.30)],
        2: [(0.40, 3.46, 9.78), (6.35, 2.94, 6.85), (8.55, 2.75, 5.77)],
    }
    for j, rows in detections.items():
        target = sc.targets[j - 1]
        for t, x, y in rows:
            assert np.allclose(target.position(t), (x, y), atol=0.01)


def test_large_matches_the_paper_timing_example_and_regenerates(tmp_path):
    sc = load_scenario(PROBLEMS / "large.toml")
    assert sc.workspace.side == 100_000.0 and sc.n_sensors == 50 and sc.k == 3
    assert np.all(sc.radii == 5000.0) and sc.n_targets == 10
    assert len(sc.workspace.obstacles) >= 1
    spec = importlib.util.spec_from_file_location("make_large", PROBLEMS / "make_large.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = mod.main(tmp_path / "large.toml")
    assert out.read_text() == (PROBLEMS / "large.toml").read_text()


def test_scenario1_has_static_sensors_and_one_pursuer():
    sc = load_scenario(PROBLEMS / "scenario1.toml")
    mobile = [s for s in sc.sensors if s.v_max > 0]
    assert len(mobile) == 1 and sc.n_sensors - 1 >= sc.k
    assert len(sc.workspace.obstacles) >= 1 and sc.n_targets == 1
    assert sc.game.policy == "reward"  # sec. 5.1: "the use of the reward function (3.1)"
    # the static detectors: P_S^2 as the file's header states, disjoint disks
    static = [s for s in sc.sensors if s.v_max == 0]
    pos = np.array([s.position for s in static])
    radii = np.array([s.radius for s in static])
    stated = float(re.search(r"P_S\^2 = ([0-9.]+)", (PROBLEMS / "scenario1.toml").read_text())[1])
    p2 = track_coverage(pos, radii, 10.0, 2, coverage=CoverageSettings(0.05))
    assert p2 == pytest.approx(stated, abs=1e-4)
    d = np.linalg.norm(pos[:, None] - pos[None], axis=-1) + np.eye(len(pos)) * 99
    assert np.all(d >= radii[:, None] + radii[None] - 1e-6)


@pytest.mark.slow
def test_scenario1_regenerates(tmp_path):
    """problems/make_scenario1.py rewrites problems/scenario1.toml byte for byte.

    The placement is compared first (exact P_S^2, no tolerance beyond rounding):
    a worse value is a regression of ``solve_placement``, a better one means the
    archive is stale and must be regenerated with the reason.
    """
    spec = importlib.util.spec_from_file_location("make_scenario1", PROBLEMS / "make_scenario1.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = mod.main(tmp_path / "scenario1.toml")
    # first the placement's quality: the exact P_S^2 (step 0.05) of both files'
    # static detectors, so that a failure says whether the script's placement
    # got worse (a regression of solve_placement) or better (the archive is stale)
    archived, regenerated = (_static_coverage(f) for f in (PROBLEMS / "scenario1.toml", out))
    assert regenerated >= archived - 1e-9, (
        f"make_scenario1.py now places the detectors worse: P_S^2 {regenerated:.6f} < archived "
        f"{archived:.6f} (a regression of solve_placement, not of the archive)"
    )
    assert regenerated <= archived + 1e-9, (
        f"make_scenario1.py now places the detectors better: P_S^2 {regenerated:.6f} > archived "
        f"{archived:.6f}: regenerate problems/scenario1.toml (and its event logs) with the reason"
    )
    assert out.read_text() == (PROBLEMS / "scenario1.toml").read_text()


def _static_coverage(path):
    """Exact P_S^2 (eq. 3.2, step 0.05, no obstacles) of a scenario file's static detectors."""
    static = [s for s in load_scenario(path).sensors if s.v_max == 0]
    pos = np.array([s.position for s in static])
    radii = np.array([s.radius for s in static])
    return track_coverage(pos, radii, 10.0, 2, coverage=CoverageSettings(0.05))


def _calibration():
    spec = importlib.util.spec_from_file_location(
        "calibrate_scenario2", PROBLEMS / "calibrate_scenario2.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_calibration_script_checks_every_row_of_the_file(capsys):
    mod = _calibration()
    assert mod.main([]) == 0  # every row of Table 5.1 matches
    out = capsys.readouterr().out
    assert "12/12 rows match" in out and "largest time error" in out
    # its closed forms are the file's values (to the digits written)
    sc = load_scenario(PROBLEMS / "scenario2.toml")
    assert np.allclose(mod.sensor4_centre(mod.fit_targets()), sc.sensors[3].position, atol=1e-4)
    for fitted, stored in zip(mod.fit_targets(), sc.targets, strict=True):
        assert np.allclose(fitted.start, stored.start, atol=1e-5)
        assert fitted.heading == pytest.approx(stored.heading, abs=1e-6)
        assert fitted.speed == pytest.approx(stored.speed, abs=1e-5)
    assert [s.radius for s in sc.sensors] == [mod.RADII[i] for i in range(1, 6)]
