"""Game figures, the GIF and ``mpsensor run`` (issues 6 and 12).

The plotting and CLI code is tested on a small hand-made result with the
fields of :class:`mpsensor.sim.SimulationResult` (2 sensors, 1 target).
"""

from __future__ import annotations

import dataclasses
import io
import json
import re
import subprocess
import sys
import types
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import ROOT
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from PIL import Image

from mpsensor.cli import main
from mpsensor.cli.run import paper_table_5_1, side_by_side
from mpsensor.plotting import (
    MODE_COLOURS,
    PATH_COLOURS,
    animate_game,
    game_figures,
    game_legend_handles,
    game_snapshot,
)
from mpsensor.scenario import Obstacle, Platform, Scenario, Sensor, Target, Workspace
from mpsensor.sim import Event, GameSummary, PathKind, PlannedPath, compare_events, event_table
from mpsensor.sim.records import PAPER_TABLE_5_1
from mpsensor.tracks import fit_track

SC2 = str(ROOT / "problems" / "scenario2.toml")


@dataclasses.dataclass
class FakeResult:
    """The fields of SimulationResult used by plotting and the CLI."""

    scenario: Scenario
    config: Any
    events: tuple[Event, ...]
    times: np.ndarray
    sensor_states: np.ndarray
    sensor_modes: np.ndarray
    target_positions: np.ndarray
    target_states: np.ndarray
    tracks: dict
    paths: tuple[PlannedPath, ...]
    terminated: bool
    end_time: float
    summary: GameSummary

    def event_table(self) -> str:
        return event_table(self.events)

    def to_csv(self, path) -> None:
        lines = ["kind,time"] + [f"{e.kind},{e.time}" for e in self.events]
        Path(path).write_text("\n".join(lines) + "\n")

    def to_json(self, path) -> None:
        Path(path).write_text(json.dumps(self.summary.to_dict()))


def _scenario() -> Scenario:
    ws = Workspace(10.0, [Obstacle([[7.0, 1.0], [8.5, 1.0], [8.5, 2.5], [7.0, 2.5]])])
    plat = Platform.square(0.25)
    sensors = (
        Sensor((3.0, 5.0), 1.5, platform=plat, v_max=2.0, omega_max=4.0),
        Sensor((6.0, 8.0), 1.0, platform=plat, v_max=2.0, omega_max=4.0),
    )
    target = Target((0.0, 5.0), 0.0, 1.0)
    return Scenario(ws, sensors, (target,), k=3, k_partial=2, name="fake")


def make_result(*, drop: tuple[str, ...] = ()) -> FakeResult:
    """A 3 s game: sensor 2 deploys at 1 s, pursues at 2 s, captures at 3 s."""
    times = np.linspace(0.0, 3.0, 31)
    n = len(times)
    states = np.zeros((n, 2, 3))
    states[:, 0, :2] = (3.0, 5.0)
    a, b, c = np.array([6.0, 8.0]), np.array([5.0, 6.0]), np.array([3.0, 5.2])
    for i, t in enumerate(times):
        if t <= 1.0:
            p = a
        elif t <= 2.0:
            p = a + (t - 1.0) * (b - a)
        else:
            p = b + (t - 2.0) * (c - b)
        states[i, 1, :2] = p
        states[i, 1, 2] = -2.0 if t > 1.0 else 0.0
    modes = np.full((n, 2), "detection", dtype=object)
    modes[(times >= 2.0) & (times < 3.0), 1] = "pursuit"
    tpos = np.stack([times, np.full(n, 5.0)], axis=1)[:, None, :].copy()
    tstate = np.full((n, 1), "fully_observed", dtype=object)
    tstate[times < 2.0, 0] = "partially_observed"
    tstate[times < 1.0, 0] = "seen"
    tstate[times < 0.5, 0] = "unobserved"
    tstate[times >= 3.0, 0] = "captured"
    events = (
        Event("detect", 0.5, (0.5, 5.0), 0, 0),
        Event("detect", 1.0, (1.0, 5.02), 0, 0),
        Event("deploy", 1.0, (5.0, 6.0), 1, 0),
        Event("false_alarm", 1.2, (7.0, 4.0), 0, None),
        Event("detect", 2.0, (2.0, 4.99), 1, 0),
        Event("pursue", 2.0, None, 1, 0),
        Event("capture", 3.0, (3.0, 5.0), 1, 0, "", (3.0, 5.2)),
    )
    events = tuple(e for e in events if e.kind not in drop)
    det = [e for e in events if e.kind == "detect"]
    tracks = {
        0: [
            (
                det[i].time,
                fit_track([e.time for e in det[: i + 1]], [e.position for e in det[: i + 1]]),
            )
            for i in range(1, len(det))
        ]
    }
    paths = [PlannedPath(1.0, 1, PathKind.DEPLOY, np.array([a, (a + b) / 2, b]), 2.0)]
    if "pursue" not in drop:
        paths.append(PlannedPath(2.0, 1, PathKind.PURSUE, np.array([b, c]), 3.0))
    captured = "capture" in {e.kind for e in events}
    if not captured:
        tstate[times >= 3.0, 0] = "fully_observed"
    else:
        tpos[times > 3.0 + 1e-9] = np.nan
    config = types.SimpleNamespace(t_max=3.0, dt=0.1, seed=0)
    return FakeResult(
        scenario=_scenario(),
        config=config,
        events=events,
        times=times,
        sensor_states=states,
        sensor_modes=modes,
        target_positions=tpos,
        target_states=tstate,
        tracks=tracks,
        paths=tuple(paths),
        terminated=captured,
        end_time=3.0,
        summary=GameSummary(
            end_time=3.0,
            terminated=captured,
            captures=int(captured),
            detections=len(det),
            false_alarms=sum(e.kind == "false_alarm" for e in events),
            escapes=0,
            distance_travelled=(0.0, 5.0),
            wall_time=0.1,
            module_time={},
            module_share={},
            steps=n - 1,
            policy="faithful",
            simulated_time=3.0,
        ),
    )


def _by_gid(ax, gid: str) -> list:
    return [a for a in (*ax.lines, *ax.patches) if a.get_gid() == gid]


def _snapshot(result, t):
    ax = Figure().subplots()
    game_snapshot(ax, result, t)
    return ax


def _n_points(lines) -> int:
    return sum(len(ln.get_xydata()) for ln in lines)


# --------------------------------------------------------------------------
# game_snapshot


def test_snapshot_at_start_draws_sensors_only():
    ax = _snapshot(make_result(), 0.0)
    disks = [p for p in ax.patches if isinstance(p, Circle)]
    assert sorted(d.radius for d in disks) == [1.0, 1.5]
    assert len(_by_gid(ax, "sensor_disk")) == 2 and len(_by_gid(ax, "platform")) == 2
    detection_face = to_rgba(MODE_COLOURS["detection"][0])
    assert all(d.get_facecolor() == pytest.approx(detection_face) for d in disks)
    for gid in ("detections", "hypothesized_track", "path", "capture", "false_alarms"):
        assert _by_gid(ax, gid) == []
    assert [t.get_text() for t in ax.texts] == ["1", "2"]
    # the target is at the boundary at t = 0
    assert len(_by_gid(ax, "target")) == 1


def test_snapshot_during_pursuit():
    ax = _snapshot(make_result(), 2.5)
    disks = _by_gid(ax, "sensor_disk")
    pursuit_face = to_rgba(MODE_COLOURS["pursuit"][0])
    detection_face = to_rgba(MODE_COLOURS["detection"][0])
    assert disks[0].get_facecolor() == pytest.approx(detection_face)
    assert disks[1].get_facecolor() == pytest.approx(pursuit_face)
    assert _n_points(_by_gid(ax, "detections")) == 3
    assert _n_points(_by_gid(ax, "false_alarms")) == 1
    (chord,) = _by_gid(ax, "hypothesized_track")
    assert chord.get_linestyle() == "--"
    xy = chord.get_xydata()
    assert xy[:, 0] == pytest.approx([0.0, 10.0], abs=1e-6)  # the chord spans S
    paths = _by_gid(ax, "path")
    assert paths and all(np.allclose(p.get_xydata()[-1], [3.0, 5.2]) for p in paths)
    assert _by_gid(ax, "capture") == []
    # the target's true track so far ends at its current position
    (track,) = _by_gid(ax, "target_track")
    assert track.get_xydata()[-1] == pytest.approx([2.5, 5.0])


def test_snapshot_deployment_path_and_first_estimate():
    ax = _snapshot(make_result(), 1.5)
    paths = _by_gid(ax, "path")
    assert paths and np.allclose(paths[0].get_xydata()[-1], [5.0, 6.0])
    assert len(_by_gid(ax, "hypothesized_track")) == 1
    assert _n_points(_by_gid(ax, "detections")) == 2


def test_paths_are_drawn_while_they_are_followed():
    """A path is drawn from its time until its end_time, wherever the sensor is."""
    result = make_result()
    stopped = dataclasses.replace(result.paths[0], end_time=1.2)
    result = dataclasses.replace(result, paths=(stopped, *result.paths[1:]))
    assert _by_gid(_snapshot(result, 1.1), "path")
    assert _by_gid(_snapshot(result, 1.5), "path") == []  # stopped at 1.2, not arrived


def test_path_colours_cover_every_path_kind():
    assert set(PATH_COLOURS) == set(PathKind)
    assert PATH_COLOURS[PathKind.PURSUE] == PATH_COLOURS[PathKind.REPLAN] != PATH_COLOURS["deploy"]


def test_snapshot_after_capture_marks_the_capture():
    ax = _snapshot(make_result(), 3.0)
    (star,) = _by_gid(ax, "capture")
    assert star.get_xydata()[0] == pytest.approx([3.0, 5.0])
    assert _by_gid(ax, "path") == []  # the pursuit ended with the capture
    assert any("captured" in t.get_text() for t in ax.texts)
    disks = _by_gid(ax, "sensor_disk")
    assert disks[1].get_facecolor() == pytest.approx(to_rgba(MODE_COLOURS["detection"][0]))


# --------------------------------------------------------------------------
# game_figures and animate_game


def test_game_figures_writes_every_snapshot(tmp_path):
    paths = game_figures(make_result(), tmp_path / "figs")
    assert [p.name for p in paths] == [
        "game_1_placement.png",
        "game_2_first_detection.png",
        "game_3_first_deploy.png",
        "game_4_first_pursuit.png",
        "game_5_first_capture.png",
        "game_6_final.png",
    ]
    for p in paths:
        assert p.read_bytes()[:4] == b"\x89PNG" and p.stat().st_size > 10_000


def test_game_figures_skips_events_that_never_happened(tmp_path):
    result = make_result(drop=("pursue", "capture"))
    paths = game_figures(result, tmp_path)
    names = [p.name for p in paths]
    assert names == [
        "game_1_placement.png",
        "game_2_first_detection.png",
        "game_3_first_deploy.png",
        "game_6_final.png",
    ]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(names)


def test_animate_game_writes_a_gif(tmp_path):
    out = animate_game(make_result(), tmp_path / "g" / "game.gif", fps=5, stride=5)
    assert out.read_bytes()[:6] == b"GIF89a"
    with Image.open(out) as im:
        assert im.n_frames > 1


def test_animate_game_bad_stride(tmp_path):
    with pytest.raises(ValueError, match="stride"):
        animate_game(make_result(), tmp_path / "g.gif", stride=0)
    for kw, name in (({"fps": 0}, "fps"), ({"dpi": 5}, "dpi"), ({"fps": 2.5}, "fps")):
        with pytest.raises(ValueError, match=name):
            animate_game(make_result(), tmp_path / "g.gif", **kw)


def test_animate_game_has_a_legend_and_takes_fps_and_dpi(tmp_path):
    small = animate_game(make_result(), tmp_path / "a.gif", fps=4, dpi=40, stride=10)
    large = animate_game(make_result(), tmp_path / "b.gif", fps=4, dpi=80, stride=10)
    with Image.open(small) as a, Image.open(large) as b:
        assert b.size[0] == pytest.approx(2 * a.size[0], rel=0.05)
        assert a.info["duration"] == 250  # 4 frames per second


def test_legend_has_one_entry_per_target_and_every_path_kind():
    result = make_result()
    labels = [h.get_label() for h in game_legend_handles(result)]
    assert [lb for lb in labels if lb.startswith("target")] == ["target 1, its track"]
    t = result.scenario.targets[0]
    second = dataclasses.replace(t, name="other")
    two = dataclasses.replace(result, scenario=result.scenario.replace(targets=(t, second)))
    labels2 = [h.get_label() for h in game_legend_handles(two)]
    assert [lb for lb in labels2 if lb.startswith("target ")] == [
        "target 1, its track",
        "target 2, its track",
    ]
    for text in ("deployment path, goal +", "pursuit path, interception +", "capture"):
        assert text in labels
    assert any("its path" in lb for lb in labels)  # the sensors' paths


def test_capture_label_is_set_off_from_the_marker():
    """The capture's label box does not cover the capture star, and the
    sensors' numbers sit away from their centres (where captures happen)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = Figure(figsize=(5, 5), dpi=100)
    canvas = FigureCanvasAgg(fig)
    ax = fig.subplots()
    game_snapshot(ax, make_result(), 3.0)
    canvas.draw()
    renderer = canvas.get_renderer()
    (star,) = _by_gid(ax, "capture")
    sx, sy = ax.transData.transform(star.get_xydata()[0])
    (label,) = [t for t in ax.texts if t.get_gid() == "capture_label"]
    box = label.get_bbox_patch().get_window_extent(renderer)  # the box, not the leader line
    star_radius = 13 / 2 * fig.dpi / 72  # marker size 13 pt
    assert box.x0 > sx + star_radius or box.y1 < sy - star_radius
    for t in (t for t in ax.texts if t.get_gid() == "sensor_label"):
        tb = t.get_window_extent(renderer)
        assert not (tb.x0 <= sx <= tb.x1 and tb.y0 <= sy <= tb.y1)


# --------------------------------------------------------------------------
# the command line


def test_run_help_states_the_figures_default_resolutions(capsys):
    # the defaults --dpi leaves in place, as the plotting functions define them
    import inspect

    from mpsensor.plotting import animate_game, game_figures

    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    figures = inspect.signature(game_figures).parameters["dpi"].default
    gif = inspect.signature(animate_game).parameters["dpi"].default
    assert f"(default: {figures} for the figures, {gif} for the GIF)" in text


def test_help_lists_run_with_an_example(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for sub in ("coverage", "bounds", "place", "decompose", "run"):
        (line,) = [ln for ln in out.splitlines() if ln.strip().startswith(sub + " ")]
        assert len(line.split()) > 2  # name and a one-line help
        with pytest.raises(SystemExit):
            main([sub, "--help"])
        assert "example: mpsensor " + sub in capsys.readouterr().out


def test_paper_table_and_side_by_side():
    lines = paper_table_5_1()
    assert len(PAPER_TABLE_5_1) == 12 and len(lines) == 3 + 12
    assert lines[3].split() == ["Detect", "0.40", "(3.46,9.78)", "1", "2"]
    assert lines[8].split() == ["Pursue", "6.30", "-", "3", "1"]
    assert lines[-1].split() == ["Capture", "9.40", "(2.75,5.55)", "2", "2"]
    text = side_by_side(["a", "bbb"], ["x", "y", "z"], gap=" | ")
    assert text.splitlines() == ["a   | x", "bbb | y", "    | z"]


def test_paper_table_is_the_one_event_table():
    from mpsensor.sim import PAPER_TABLE_5_1 as events
    from mpsensor.sim import event_table

    assert PAPER_TABLE_5_1 is events
    assert paper_table_5_1()[1:] == event_table(events).splitlines()


def test_decompose_json_is_the_decomposition_record(tmp_path, capsys):
    from mpsensor.decomposition import decompose
    from mpsensor.io import load_scenario, to_jsonable

    js = tmp_path / "d.json"
    assert main(["decompose", SC2, "--sensor", "2", "--json", str(js)]) == 0
    sc = load_scenario(SC2)
    s = sc.sensors[1]
    tracks = [t.chord(sc.side) for t in sc.targets]
    dec = decompose(sc.workspace, s.platform, s.radius, tracks)
    assert json.loads(js.read_text()) == to_jsonable(dec.to_dict())
    assert "tracks       2" in capsys.readouterr().out


def test_run_bad_scenario_file_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("schema_version = 1\n[workspace]\nside = -1.0\n")
    assert main(["run", str(bad), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("mpsensor run: error:") and "Traceback" not in err
    # the first line names the file (a new-user review: it was only in the exception's note)
    assert err.startswith(f"mpsensor run: error: {bad}: 3 problems in scenario:\n")
    assert not (tmp_path / "out").exists()


def test_a_bad_sweep_spec_is_named_in_the_error(tmp_path, capsys):
    bad = tmp_path / "spec.toml"
    bad.write_text("n_sensors = 0\n")
    assert main(["sweep", str(bad), "--out", str(tmp_path / "r.jsonl")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"mpsensor sweep: error: {bad}: n_sensors: must be >= 1")


def test_run_missing_file_exits_2(tmp_path, capsys):
    assert main(["run", str(tmp_path / "nope.toml")]) == 2
    assert "no such file" in capsys.readouterr().err


@pytest.fixture
def fake_sim(monkeypatch):
    """Replace mpsensor.sim by a module whose simulate() returns make_result()."""
    calls = {}

    @dataclasses.dataclass(frozen=True)
    class GameConfig:
        dt: float = 0.05
        t_max: float = 30.0
        seed: int = 0
        policy: str = "faithful"
        controller: str = "exact"
        final_rearrangement: bool = False

        @classmethod
        def from_scenario(cls, scenario):
            return cls()

    def simulate(scenario, config=None, *, policy=None, progress=None):
        calls["config"] = config
        calls["scenario"] = scenario
        if progress is not None:
            for t in (0.0, 1.5, 3.0):
                progress(t, config.t_max)
        return make_result()

    module = types.ModuleType("mpsensor.sim")
    module.GameConfig = GameConfig
    module.simulate = simulate
    module.compare_events = compare_events
    monkeypatch.setitem(sys.modules, "mpsensor.sim", module)
    # `mpsensor run` imports the game's engine before its clock: the fake stands
    # in for it too (else the test passed only where another test had imported it)
    monkeypatch.setitem(sys.modules, "mpsensor.sim.engine", module)
    import mpsensor

    monkeypatch.setattr(mpsensor, "sim", module, raising=False)
    return calls


def test_run_with_a_fake_simulator(fake_sim, tmp_path, capsys):
    out = tmp_path / "run"
    args = ["run", SC2, "--out", str(out), "--seed", "7", "--t-max", "3", "--dt", "0.1"]
    assert main([*args, "--animate"]) == 0
    assert fake_sim["config"].seed == 7 and fake_sim["config"].t_max == 3.0
    assert fake_sim["config"].dt == 0.1
    text = capsys.readouterr().out
    lines = text.splitlines()
    # the run's events next to Table 5.1, row by row, with a verdict per row
    assert "this run (seed 7, policy faithful)" in lines[0] and "Table 5.1" in lines[0]
    rows = [ln for ln in lines if ln.count(" | ") == 2][2:]  # after the header and the rule
    assert len(rows) == 12  # one per row of the table (the fake game has 7 events)
    assert "Capture  9.40      (2.75,5.55)   2       2" in text
    assert "Capture  3.00      (3.00,5.20)   2       1" in text  # the pursuer's position
    assert "NO: " in text and "rows match" in text
    summary = next(ln for ln in lines if ln.startswith("game "))
    assert "game terminated at t = 3.00 s" in summary
    assert "captures 1/2" in summary and "detections 3" in summary and "wall time" in summary
    names = {p.name for p in out.iterdir()}
    assert {"events.csv", "summary.json", "game.gif", "game_6_final.png"} <= names
    assert len([n for n in names if n.endswith(".png")]) == 6


def test_run_no_figures_and_not_terminated(fake_sim, monkeypatch, tmp_path, capsys):
    def not_terminated(scenario, config=None, *, policy=None, progress=None):
        return make_result(drop=("capture",))

    monkeypatch.setattr(sys.modules["mpsensor.sim"], "simulate", not_terminated)
    out = tmp_path / "run"
    assert main(["run", SC2, "--out", str(out), "--no-figures", "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "game NOT terminated at t_max = 30 s" in text and "captures 0/2" in text
    assert sorted(p.name for p in out.iterdir()) == ["events.csv", "summary.json"]


def test_run_bad_overrides_exit_2(fake_sim, capsys):
    assert main(["run", SC2, "--t-max", "-1"]) == 2
    assert "--t-max: must be > 0" in capsys.readouterr().err
    assert "config" not in fake_sim
    assert main(["run", SC2, "--fps", "0"]) == 2
    assert "--fps: must be >= 1" in capsys.readouterr().err
    assert main(["run", SC2, "--dpi", "3"]) == 2
    assert "--dpi: must be >= 10" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["run", SC2, "--policy", "greedy"])
    assert "invalid choice" in capsys.readouterr().err


def test_run_policy_controller_fps_and_dpi_flags(fake_sim, monkeypatch, tmp_path, capsys):
    seen = {}

    def animate(result, path, **kw):
        seen["animate"] = kw
        Path(path).write_bytes(b"GIF89a")
        return Path(path)

    def figures(result, out, **kw):
        seen["figures"] = kw
        return []

    monkeypatch.setattr("mpsensor.plotting.animate_game", animate)
    monkeypatch.setattr("mpsensor.plotting.game_figures", figures)
    args = ["run", SC2, "--out", str(tmp_path), "--policy", "reward", "--controller", "mpc"]
    assert main([*args, "--animate", "--fps", "4", "--dpi", "60"]) == 0
    assert (fake_sim["config"].policy, fake_sim["config"].controller) == ("reward", "mpc")
    assert callable(seen["animate"].pop("progress"))  # the GIF's progress bar
    assert seen == {"animate": {"fps": 4, "dpi": 60}, "figures": {"dpi": 60}}


def test_run_default_out_dir_is_runs_scenario_name(fake_sim, monkeypatch, tmp_path, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", SC2, "--no-figures"]) == 0
    assert (tmp_path / "runs" / "scenario2" / "events.csv").is_file()


# --------------------------------------------------------------------------
# end to end, with the simulator


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "mpsensor.cli", *args],
        capture_output=True,
        text=True,
        check=False,
        cwd=ROOT,
    )


def test_run_scenario2_end_to_end(tmp_path):
    out = tmp_path / "sc2"
    proc = _cli("run", SC2, "--out", str(out), "--t-max", "15")
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    assert "simulating" not in proc.stderr  # no progress bar when stderr is not a TTY
    lines = proc.stdout.splitlines()
    assert "this run (seed 0, policy faithful)" in lines[0] and "Table 5.1" in lines[0]
    assert lines[1].split("|")[0].split()[0] == "Event"
    # the paper's rows are next to the run's (same line), each with its verdict
    (row,) = [ln for ln in lines if ln.startswith("Detect   0.40      (3.46,9.78)   1       2")]
    assert row.split("|")[1].split() == ["Detect", "0.40", "(3.46,9.78)", "1", "2"]
    assert row.rstrip().endswith("match")
    assert "12/12 rows match" in proc.stdout
    summary = next(ln for ln in lines if ln.startswith("game "))
    assert "terminated at t = 9.40 s" in summary and "wall time" in summary
    # the recording runs on after the last capture (Fig. 5.7's rearrangement): said so
    assert "simulated 12.65 s" in summary and "including the final rearrangement" in summary
    rows = (out / "events.csv").read_text().splitlines()
    assert rows[0] == "kind,time,x,y,sensor,target,sensor_x,sensor_y,detail,track"

    # every detection went to a track of the network (its id, from 1)
    tracks = [r.split(",")[-1] for r in rows[1:] if r.startswith("detect,")]
    assert len(tracks) == 6 and all(t.isdigit() and int(t) >= 1 for t in tracks)
    assert isinstance(json.loads((out / "summary.json").read_text()), dict)
    assert (out / "game_1_placement.png").is_file() and (out / "game_6_final.png").is_file()


def test_a_game_cleared_by_an_escape_says_the_rearrangement_played_on(tmp_path):
    """problems/manoeuvre.toml: a target escapes, the other is captured at 11.96 s and the
    recording runs on to 22 s for the final rearrangement (noticed at the last stop)."""
    proc = _cli("run", str(ROOT / "problems" / "manoeuvre.toml"), "--out", str(tmp_path / "m"))
    assert proc.returncode == 0, proc.stderr
    summary = next(ln for ln in proc.stdout.splitlines() if ln.startswith("game "))
    assert "targets escaped; no target left in S at t = 11.96 s" in summary
    assert "simulated 22.00 s" in summary and "including the final rearrangement" in summary


def test_run_bad_scenario_file_end_to_end(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        "schema_version = 1\n[workspace]\nside = 10.0\n"
        "[[sensors]]\nposition = [1.0, 1.0]\nradius = -1.0\n"
    )
    proc = _cli("run", str(bad), "--out", str(tmp_path / "out"))
    assert proc.returncode == 2
    assert "mpsensor run: error:" in proc.stderr and "sensors[0].radius: must be > 0" in proc.stderr
    assert "Traceback" not in proc.stderr and proc.stdout == ""


class _TTY(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.mark.parametrize("quiet", [False, True])
def test_run_progress_bar_on_a_tty(fake_sim, monkeypatch, tmp_path, quiet):
    err = _TTY()
    monkeypatch.setattr(sys, "stderr", err)
    args = ["run", SC2, "--out", str(tmp_path), "--no-figures", "--t-max", "3"]
    assert main([*args, "--quiet"] if quiet else args) == 0
    if quiet:
        assert err.getvalue() == ""
    else:
        assert "simulating scenario2" in err.getvalue() and "t = 3.00/3 s" in err.getvalue()


def test_run_says_when_a_target_escaped_before_t_max(tmp_path, capsys):
    """problems/manoeuvre.toml: target 1 escapes, target 2 is captured; the game
    ends before t_max and the summary line says why (not "at t_max")."""
    out = tmp_path / "run"
    scenario = str(ROOT / "problems" / "manoeuvre.toml")
    assert main(["run", scenario, "--out", str(out), "--no-figures", "--quiet"]) == 0
    summary = next(ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("game "))
    assert re.match(
        r"game NOT terminated: \d+ of \d+ targets escaped; no target left in S at t = ", summary
    )
    assert "t_max" not in summary and "captures 1/2" in summary
    assert json.loads((out / "summary.json").read_text())["summary"]["end_reason"] == "cleared"


def test_the_table_says_whose_position_a_capture_shows(tmp_path, capsys):
    """The printed capture position is the pursuer's; events.csv's x, y is the
    target's: one line under the table says so (new-user review)."""
    from mpsensor.cli import main

    argv = ["run", "--example", "scenario2", "--no-figures", "--out", str(tmp_path)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "the pursuer at a capture (events.csv: x, y the target; sensor_x, sensor_y" in out


def _scenario2_with(tmp_path: Path, extra: str, name: str = "s.toml") -> Path:
    """Scenario 2's file with ``extra`` lines added to its [game] table."""
    text = Path(SC2).read_text().replace("[game]\n", f"[game]\n{extra}\n", 1)
    path = tmp_path / name
    path.write_text(text)
    return path


def test_run_says_where_a_game_placement_moved_the_sensors(tmp_path, capsys):
    # a new-user review: [game] placement moved the sensors and nothing said so
    path = _scenario2_with(tmp_path, 'placement = "greedy"')
    assert main(["run", str(path), "--out", str(tmp_path / "o"), "--no-figures", "-q"]) == 0
    out = capsys.readouterr().out
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())["summary"]
    (line,) = [ln for ln in out.splitlines() if ln.startswith("placement:")]
    assert summary["placement"]["used"] is True
    assert line.startswith("placement: the sensors were moved before the game by greedy (P_S^2 = ")
    assert f"= {summary['placement']['objective']:.4f})" in line
    # the positions printed are the placement's (greedy: deterministic)
    from mpsensor.io import load_scenario
    from mpsensor.placement import place_scenario

    placed = place_scenario(load_scenario(path), "greedy")
    assert placed.used
    at = ", ".join(
        f"{i + 1} ({x:.2f}, {y:.2f})" for i, (x, y) in enumerate(placed.result.positions)
    )
    assert line.endswith(f" to: {at}")


def test_run_final_rearrangement_note_only_when_it_played(tmp_path, capsys):
    # the note followed any fraction of a step past the end (a new-user review)
    path = _scenario2_with(tmp_path, "", "plain.toml")
    path.write_text(
        path.read_text().replace("final_rearrangement = true", "final_rearrangement = false")
    )
    assert main(["run", str(path), "--out", str(tmp_path / "o"), "--no-figures", "-q"]) == 0
    (line,) = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("game ")]
    assert "terminated" in line and "including the final rearrangement" not in line


@pytest.mark.parametrize(
    "flags, message",
    [
        (["--seed", "-1"], "mpsensor run: error: --seed: must be >= 0, got -1"),
        (["--t-max", "0.01"], "mpsensor run: error: [game] dt: must be <= t_max (0.01), got 0.05"),
        (["--dt", "-1"], "mpsensor run: error: --dt: must be > 0, got -1"),
    ],
)
def test_run_flag_errors_name_the_flag(tmp_path, capsys, flags, message):
    assert main(["run", SC2, "--out", str(tmp_path / "o"), *flags]) == 2
    err = capsys.readouterr().err
    assert err.startswith(message) and "in scenario" not in err


def test_placement_line_when_the_placement_was_not_used():
    from mpsensor.cli.run import _placement_line
    from mpsensor.io import load_scenario
    from mpsensor.sim.records import PlacementSummary

    sc = load_scenario(SC2)
    kept = PlacementSummary("ipopt", "infeasible", 0.25, False, "placement infeasible")
    assert _placement_line(kept, sc) == (
        "placement: ipopt (P_S^2 = 0.2500) not used, the sensors start where the file puts "
        "them: placement infeasible"
    )
