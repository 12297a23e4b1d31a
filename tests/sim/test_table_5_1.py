"""Table 5.1 reproduced row by row, and the MPC in the game loop (issue 12).

Reference: the paper's Table 5.1 (``PAPER_TABLE_5_1``, typed in from the
paper).  The README's main command ``mpsensor run problems/scenario2.toml``
must print every row next to ours with a verdict, and every row must match:
event, sensor, target, time within 0.1 s, detect and deploy positions within
0.05 m.  The comparison itself is checked on hand-made mismatches.
"""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest
from conftest import ROOT

from mpsensor.cli import main
from mpsensor.control import UnicycleMPC
from mpsensor.io import load_scenario
from mpsensor.sim import PAPER_TABLE_5_1, Event, GameConfig, compare_events, simulate
from mpsensor.status import Status

SC2 = ROOT / "problems" / "scenario2.toml"
README = (ROOT / "README.md").read_text()


@pytest.fixture(scope="module")
def scenario2():
    return load_scenario(SC2)


@pytest.fixture(scope="module")
def game2(scenario2):
    return simulate(scenario2)  # the file's [game] table, as the README command runs it


def test_readme_main_command_prints_every_row_matching(tmp_path, monkeypatch, capsys):
    cmd = re.findall(r"```bash\n(.*?)```", README, flags=re.S)[0].split("&&", 1)[1].split()
    assert cmd == ["mpsensor", "run", "problems/scenario2.toml"]
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(SC2), "--quiet", "--no-figures"]) == 0
    out = capsys.readouterr().out
    rows = [ln for ln in out.splitlines() if ln.count(" | ") == 2][2:]
    assert len(rows) == len(PAPER_TABLE_5_1) == 12
    for line, ref in zip(rows, PAPER_TABLE_5_1, strict=True):
        ours, paper, verdict = (part.strip() for part in line.split(" | "))
        assert verdict.endswith("match") and "NO" not in verdict, line
        # the paper's row, as the table prints it (numbered from 1)
        assert paper.split()[:2] == [ref.kind.title, f"{ref.time:.2f}"]
        assert paper.split()[-2:] == [str(ref.sensor + 1), str(ref.target + 1)]
        assert ours.split()[0] == paper.split()[0] and ours.split()[-2:] == paper.split()[-2:]
    assert "12/12 rows match" in out


def test_every_row_of_table_5_1_within_the_tolerances(game2):
    """Checked here without the comparison's own verdict."""
    kinds = {e.kind for e in PAPER_TABLE_5_1}
    ours = [e for e in game2.events if e.kind in kinds and e.time <= 9.5]
    assert len(ours) == 12
    for e, ref in zip(ours, PAPER_TABLE_5_1, strict=True):
        assert (e.kind, e.sensor, e.target) == (ref.kind, ref.sensor, ref.target)
        assert abs(e.time - ref.time) <= 0.1
        if ref.kind in ("detect", "deploy"):
            assert math.dist(e.position, ref.position) <= 0.05
    assert game2.terminated and game2.end_time == pytest.approx(9.40, abs=0.1)
    # nothing else of these kinds happens before the last capture
    assert not [e for e in game2.events if e.kind in kinds and e.time > 9.5]


def test_capture_rows_log_the_pursuers_position(game2, scenario2):
    for e in game2.events_of("capture"):
        truth = scenario2.targets[e.target].position(e.time)
        assert np.allclose(e.position, truth)  # the target's position
        gap = math.dist(e.sensor_position, truth)  # the pursuer's, within epsilon
        assert gap <= scenario2.game.capture_radius + 1e-9
    first = game2.events_of("capture")[0]
    # target 1's pursuer is near where the table says (0.22 m off the track)
    assert math.dist(first.sensor_position, PAPER_TABLE_5_1[8].sensor_position) < 0.1


def test_outcomes_give_the_table_milestones(game2):
    o1, o2 = game2.summary.outcomes
    assert (o1.fate, o1.stage, o1.capturing_sensor) == ("captured", "pursued", 2)
    assert (o2.fate, o2.stage, o2.capturing_sensor) == ("captured", "pursued", 1)
    for o, times in ((o1, (1.70, 5.45, 6.30, 6.60)), (o2, (0.40, 6.35, 8.55, 9.40))):
        first, second, kth, capture = times
        assert o.detection_times == pytest.approx((first, second, kth), abs=0.01)
        assert o.first_detection == pytest.approx(first, abs=0.01)
        assert o.second_detection == pytest.approx(second, abs=0.01)
        assert o.fully_observed_time == pytest.approx(kth, abs=0.01) == o.pursuit_time
        assert o.capture_time == pytest.approx(capture, abs=0.01)


def test_final_rearrangement_after_the_captures(game2, scenario2):
    """Fig. 5.7: after the captures the network is rearranged for area coverage
    at the next recalculation interval (10 s); the game's end time stays the
    last capture."""
    import shapely

    updates = game2.events_of("update")
    assert updates and all(e.time == pytest.approx(10.0) for e in updates)
    assert game2.summary.simulated_time > 10.0 > game2.end_time
    assert "area" in updates[0].detail

    def covered(xy):
        disks = [
            shapely.Point(p).buffer(r, quad_segs=64)
            for p, r in zip(xy, scenario2.radii, strict=True)
        ]
        s = shapely.box(0, 0, 10, 10).difference(
            shapely.union_all(scenario2.workspace.obstacle_polygons)
        )
        return shapely.union_all(disks).intersection(s).area

    k = int(np.searchsorted(game2.times, 10.0 - 1e-9))
    before = covered(game2.sensor_states[k, :, :2])
    after = covered(game2.sensor_states[-1, :, :2])
    assert after > before + 1.0  # m^2, an independent (shapely) measure


# ---------------------------------------------------------------- the comparison


def test_the_paper_table_matches_itself():
    cmp = compare_events(PAPER_TABLE_5_1)
    assert cmp.all_match and cmp.n_matching == 12 and not cmp.extra


def test_comparison_names_each_mismatch():
    ev = list(PAPER_TABLE_5_1)
    ev[0] = dataclasses.replace(ev[0], time=0.55)  # 0.15 s late
    ev[1] = dataclasses.replace(ev[1], position=(0.49, 7.06))  # 0.07 m off
    ev[3] = dataclasses.replace(ev[3], sensor=2)  # deployed sensor 3, not 1
    ev[8] = dataclasses.replace(ev[8], sensor_position=(2.76, 8.57))  # capture: not checked
    cmp = compare_events(ev)
    bad = {i: r.problems for i, r in enumerate(cmp.rows) if not r.matches}
    assert set(bad) == {0, 1, 3}
    assert bad[0] == ("time +0.15 s",)
    assert bad[1] == ("position 0.070 m off",)
    assert bad[3] == ("sensor 3 instead of 1",)
    assert cmp.rows[8].matches and cmp.rows[8].position_error == pytest.approx(1.0)
    assert cmp.n_matching == 9 and not cmp.all_match
    # the capture's position error is shown in parentheses, and the table says why
    text = cmp.format()
    assert "(1.000)" in text.splitlines()[3 + 8]
    assert text.endswith("dp in parentheses: a position that is shown, not compared")
    only_checked = compare_events(PAPER_TABLE_5_1[:8])  # no capture row: no note
    assert "parentheses" not in only_checked.format()
    # a missing event shifts the rest; an extra one before the end is reported
    short = compare_events(PAPER_TABLE_5_1[:-1])
    assert short.rows[-1].problems == ("no event",)
    extra = Event("detect", 9.0, (1.0, 1.0), 4, 0)
    more = compare_events([*PAPER_TABLE_5_1[:11], extra, PAPER_TABLE_5_1[11]])
    assert not more.all_match and "extra" in more.verdict()
    later = Event("detect", 20.0, (1.0, 1.0), 4, 0)  # after the table's end: ignored
    assert compare_events([*PAPER_TABLE_5_1, later]).all_match


def test_comparison_tolerances_are_arguments():
    ev = [dataclasses.replace(e, time=e.time + 0.2) for e in PAPER_TABLE_5_1]
    assert compare_events(ev).n_matching == 0
    assert compare_events(ev, time_tol=0.25).all_match
    with pytest.raises(ValueError, match="time_tol"):
        compare_events(ev, time_tol=0.0)


# ---------------------------------------------------------------- the MPC in the loop


@pytest.fixture(scope="module")
def mpc_game(scenario2):
    return simulate(scenario2, GameConfig.from_scenario(scenario2, controller="mpc"))


def test_mpc_game_captures_both_targets(mpc_game):
    s = mpc_game.summary
    assert mpc_game.terminated and s.captures == 2
    c = s.control
    assert c.controller == "mpc" and c.steps > 50 and c.period == pytest.approx(0.1)
    assert sum(c.status_counts.values()) == c.steps
    assert c.fallbacks == sum(v for k, v in c.status_counts.items() if not Status(k).ok)
    assert 0 < c.tracking_rms <= c.tracking_max < 0.25  # m
    assert s.module_time["mpc"] > 0
    # the MPC tracks well enough to keep the table's events and times
    assert compare_events(mpc_game.events).all_match


def test_mpc_sensors_respect_their_limits_and_obstacles(mpc_game, scenario2):
    import shapely

    dt = np.diff(mpc_game.times)
    obstacles = np.array([o.polygon for o in scenario2.workspace.obstacles])
    for i, sensor in enumerate(scenario2.sensors):
        xy = mpc_game.sensor_states[:, i, :2]
        th = mpc_game.sensor_states[:, i, 2]
        assert np.all(np.linalg.norm(np.diff(xy, axis=0), axis=1) <= sensor.v_max * dt + 1e-9)
        assert np.all(np.abs(np.diff(th)) <= sensor.omega_max * dt + 1e-9)
        verts = sensor.platform.placed(xy, th)
        area = shapely.area(shapely.intersection(shapely.polygons(verts)[:, None], obstacles))
        assert area.max() <= 1e-12 * 100


class _FlakyMPC(UnicycleMPC):
    """Every third step fails (the controller's own test hook)."""

    calls = 0

    def step(self, *args, **kwargs):
        _FlakyMPC.calls += 1
        if _FlakyMPC.calls % 3 == 0:
            self.force_failure = 1
        return super().step(*args, **kwargs)


def test_failed_mpc_steps_fall_back_are_counted_and_never_end_the_game(scenario2, monkeypatch):
    monkeypatch.setattr("mpsensor.sim.tracking.UnicycleMPC", _FlakyMPC)
    _FlakyMPC.calls = 0
    cfg = GameConfig.from_scenario(scenario2, controller="mpc", final_rearrangement=False)
    res = simulate(scenario2, cfg)
    c = res.summary.control
    assert c.fallbacks == c.status_counts["solver_error"] == _FlakyMPC.calls // 3
    assert c.fallbacks > 10 and c.steps == _FlakyMPC.calls
    assert res.terminated and res.summary.captures == 2  # the shifted plan carries on
