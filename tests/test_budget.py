"""The work budget (issue 25, first bullet): values that imply too much work are
refused at once, with one line naming the value, the estimate and the limit;
MPSENSOR_WORK_BUDGET raises every limit; every file in problems/ sits well below."""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import pytest
from conftest import ROOT

from mpsensor import budget
from mpsensor.cli import main
from mpsensor.coverage import CoverageProblem
from mpsensor.coverage.intercepts import boundary_intercepts
from mpsensor.errors import InvalidArgumentError
from mpsensor.io import load_scenario
from mpsensor.placement.problem import PlacementProblem
from mpsensor.scenario import CoverageSettings, GameConfig, Workspace
from mpsensor.sim.engine import simulate
from mpsensor.sim.limits import check_limits, estimate_work

GOOD = (ROOT / "tests" / "data" / "good_minimal.toml").read_text()
SC2 = ROOT / "problems" / "scenario2.toml"


@pytest.fixture(autouse=True)
def _factor_one(monkeypatch):
    monkeypatch.delenv(budget.ENV_VAR, raising=False)


def _refused(call, name: str, what: str) -> str:
    """The one-line refusal of ``call``, in < 2 s of CPU time (this process's:
    the work refused would take minutes of it; a wall-clock bound failed on a
    busy machine, where 0.6 s of CPU took 14 s of wall time at load 13)."""
    t0 = time.process_time()
    with pytest.raises(InvalidArgumentError) as err:
        call()
    assert time.process_time() - t0 < 2.0
    text = str(err.value)
    assert "\n" not in text and text.startswith(f"{name}: implies ")
    assert what in text and budget.ENV_VAR in text and "must be <=" in text
    return text


def _game(**changes):
    sc = load_scenario(SC2)
    return sc, dataclasses.replace(GameConfig.from_scenario(sc), **changes)


def _copies(agent, n: int, what: str) -> tuple:
    return tuple(dataclasses.replace(agent, name=f"{what}{i}") for i in range(n))


def _minimal(tmp_path: Path, text: str = GOOD):
    path = tmp_path / "s.toml"
    path.write_text(text)
    return load_scenario(path)


def test_map_cell_1e_12_is_refused_before_allocating():
    sc, cfg = _game(map_cell=1e-12)
    text = _refused(lambda: simulate(sc, cfg), "game.map_cell", "map cells")
    assert "1e+26 map cells" in text and "<= 1e+04" in text and text.endswith("got 1e-12")


@pytest.mark.parametrize("cell", [5e-324, 1e-310])
def test_a_subnormal_map_cell_is_refused_not_an_overflow(cell):
    """side / map_cell overflows to inf (fuzz campaign 10000, case 946: an
    ``OverflowError`` traceback); the budget refuses it in one line."""
    sc, cfg = _game(map_cell=cell)
    text = _refused(lambda: simulate(sc, cfg), "game.map_cell", "map cells")
    assert "implies inf map cells" in text and text.endswith(f"got {cell!r}")


def test_map_cell_1e_4_with_the_area_objective():
    sc, cfg = _game(map_cell=1e-4, coverage_objective="area")
    _refused(lambda: simulate(sc, cfg), "game.map_cell", "1e+10 map cells")


def test_map_cell_at_the_limit_is_allowed():
    sc, cfg = _game(map_cell=0.1)  # 100^2 = 10,000 cells (1.3 s, 412 MB measured)
    check_limits(sc, cfg)
    _refused(
        lambda: check_limits(sc, dataclasses.replace(cfg, map_cell=0.099)),
        "game.map_cell",
        "1.04e+04 map cells",
    )


def test_boundary_step_4e_6():
    with pytest.raises(InvalidArgumentError) as err:
        boundary_intercepts(10.0, 4e-6)
    assert "1e+07 boundary intercepts" in str(err.value)
    settings = CoverageSettings(boundary_step=4e-6)
    _refused(lambda: CoverageProblem(10.0, [1.5], 1, settings), "boundary_step", "intercepts")
    # the limit itself is allowed: 4 x 10 / 2e-4 = 200,000 intercepts
    assert len(boundary_intercepts(10.0, 2e-4).points) == budget.MAX_INTERCEPTS


def test_tiny_dt_with_scans_and_false_alarms(tmp_path):
    # 3 sensors + 1 target: 4,000,004 recorded states and 9,900 false alarms are
    # within the older limits; the 1e6 steps are not (the hang)
    sc = _minimal(tmp_path)
    cfg = dataclasses.replace(
        GameConfig.from_scenario(sc),
        dt=1e-4,
        t_max=100.0,
        detection_model="scan",
        scan_interval=1e-4,
        false_alarm_rate=33.0,
    )
    text = _refused(lambda: simulate(sc, cfg), "game.dt", "units of game work")
    assert f"implies {estimate_work(sc, cfg).game_work:.3g} units" in text
    assert estimate_work(sc, cfg).step_work == 1_000_000 * budget.step_work(3, 1)


def test_1000_targets(tmp_path):
    sc = _minimal(tmp_path)
    sc = dataclasses.replace(sc, targets=_copies(sc.targets[0], 1000, "t"))
    cfg = GameConfig.from_scenario(sc)
    _refused(lambda: simulate(sc, cfg), "game.dt", "for 3 sensors and 1000 targets")


def test_1000_mobile_sensors_one_target_is_refused_100_allowed(tmp_path):
    """500-1,000 mobile sensors: no answer in 60 s (the issue); 100 with 2 targets
    took 2.4 s of CPU for 20 s of game (session 30)."""
    sc = _minimal(tmp_path)
    cfg = GameConfig.from_scenario(sc)
    steps = math.ceil(cfg.t_max / cfg.dt)
    many = dataclasses.replace(sc, sensors=_copies(sc.sensors[1], 1000, "s"))
    # independent count: overhead 700, 24 x 1000 sensors, 1000^2 / 9 pairs (rounded up),
    # 43 for the target, 1 target pair; the events: speed x t_max x 4 sum(r) / side^2
    work = estimate_work(many, cfg)
    assert work.step_work == steps * (700 + 24_000 + 111_112 + 43 + 1)
    r = many.sensors[0].radius
    assert work.disk_crossings == pytest.approx(0.4 * cfg.t_max * 4 * 1000 * r / 100)
    _refused(lambda: check_limits(many, cfg), "game.dt", "for 1000 sensors and 1 targets")
    check_limits(dataclasses.replace(sc, sensors=_copies(sc.sensors[1], 100, "s")), cfg)


@pytest.mark.parametrize("speed", [1e4, 1e6, 1e8])
def test_reflecting_targets_at_extreme_speeds(tmp_path, speed):
    text = GOOD.replace("speed = 0.4", f'speed = {speed}\nmotion = "reflect"')
    sc = _minimal(tmp_path, text.replace("v_max = 1.0", f"v_max = {2 * speed}"))
    cfg = GameConfig.from_scenario(sc)
    crossings = speed * cfg.t_max / sc.side
    text = _refused(lambda: simulate(sc, cfg), "targets[0].speed", "crossings of S")
    assert f"{crossings:.3g} crossings" in text


def _placement(n: int, sep: float) -> PlacementProblem:
    return PlacementProblem(Workspace(10.0), [0.5] * n, 1, 0.5, min_separation=sep)


def test_min_separation_1e100_is_infeasible_at_once():
    t0 = time.process_time()  # CPU time: the same at any load
    with pytest.raises(InvalidArgumentError, match=r"^min_separation: is infeasible"):
        _placement(3, 1e100)
    assert time.process_time() - t0 < 2.0


def test_min_separation_bounds():
    side = 10.0
    _placement(2, side * math.sqrt(2))  # the two opposite corners
    with pytest.raises(InvalidArgumentError, match="infeasible"):
        _placement(2, side * math.sqrt(2) * (1 + 1e-9))
    # 100 points: a 10 x 10 grid at spacing 1 m exists; the packing bound
    # 100 pi d^2 / 4 <= (10 + d)^2 fails at d = 1.3
    _placement(100, 1.0)
    with pytest.raises(InvalidArgumentError, match="infeasible"):
        _placement(100, 1.3)
    _placement(1, 1e100)  # one point has no pair


def test_game_with_infeasible_separation_is_refused_before_solving():
    sc, cfg = _game(placement="ipopt", placement_min_separation=1e100)
    t0 = time.process_time()  # CPU time: the same at any load
    with pytest.raises(InvalidArgumentError, match="infeasible"):
        simulate(sc, cfg)
    assert time.process_time() - t0 < 2.0


def test_the_environment_variable_raises_every_limit(monkeypatch):
    sc, cfg = _game(map_cell=1e-2)  # 1e6 cells
    _refused(lambda: check_limits(sc, cfg), "game.map_cell", "map cells")
    monkeypatch.setenv(budget.ENV_VAR, "100")
    assert budget.budget_factor() == 100.0
    check_limits(sc, cfg)  # checked only: the game is not played
    with pytest.raises(InvalidArgumentError, match=r"<= 1e\+06 \(work budget of mpsensor x 100"):
        check_limits(sc, dataclasses.replace(cfg, map_cell=1e-3))


@pytest.mark.parametrize("text", ["abc", "0", "-1", "inf", "nan"])
def test_a_bad_budget_factor_is_one_line(monkeypatch, text):
    monkeypatch.setenv(budget.ENV_VAR, text)
    with pytest.raises(InvalidArgumentError, match=rf"^{budget.ENV_VAR}: must be a positive"):
        budget.budget_factor()


def test_cli_exit_2_with_one_line(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(GOOD.replace("k = 2", "k = 2\n\n[game]\nmap_cell = 1e-12"))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "game.map_cell: implies 1e+26 map cells" in err[0]


def test_cli_coverage_boundary_step(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(GOOD.replace("k = 2", "k = 2\n\n[coverage]\nboundary_step = 4e-6"))
    assert main(["coverage", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "1e+07 boundary intercepts" in err[0]


@pytest.mark.parametrize("path", sorted((ROOT / "problems").glob("*.toml")), ids=lambda p: p.name)
def test_every_problem_file_sits_well_below_the_budget(path):
    sc = load_scenario(path)
    work = estimate_work(sc, GameConfig.from_scenario(sc))
    assert work.map_cells * 25 <= budget.MAX_MAP_CELLS
    # large.toml: 2.06e7 of 3e7, 1.46x (its game takes 16.6 s of CPU); the others >= 19x
    assert work.game_work * (1.4 if path.name == "large.toml" else 10) <= budget.MAX_STEP_WORK
    assert work.scan_pairs * 100 <= budget.MAX_SCAN_PAIRS
    assert work.crossings * 100 <= budget.MAX_CROSSINGS
    assert 4 * sc.side / sc.boundary_step * 100 <= budget.MAX_INTERCEPTS
    # large.toml: 400 x 50 = 20,000 pairs (5x); scenario1.toml 5,600 (17.9x)
    assert 4 * sc.side / sc.boundary_step * sc.n_sensors * 5 <= budget.MAX_PLACEMENT_PAIRS


def test_placement_intercept_sensor_pairs():
    # 3 sensors x 4 x 10 / 1e-3 intercepts = 120,000 pairs (no answer in 60 s measured)
    with pytest.raises(InvalidArgumentError) as err:
        PlacementProblem(Workspace(10.0), [0.5] * 3, 1, 1e-3)
    text = str(err.value)
    assert text.startswith("boundary_step: implies 1.2e+05 (intercept, sensor) pairs")
    assert "<= 1e+05" in text
    PlacementProblem(Workspace(10.0), [0.5] * 3, 1, 0.04)  # 3,000 pairs


def test_scan_looks(tmp_path):
    sc = _minimal(tmp_path)
    cfg = dataclasses.replace(
        GameConfig.from_scenario(sc), detection_model="scan", scan_interval=1e-3
    )
    # 60,000 scans x 3 sensors x 1 target (45 s of wall time measured)
    _refused(lambda: simulate(sc, cfg), "game.scan_interval", "1.8e+05 looks")
    check_limits(sc, dataclasses.replace(cfg, scan_interval=1e-2))  # 18,000 looks


def test_an_estimate_beyond_a_float_is_one_line():
    """``map_cell = 1e-300`` implies ~1e601 cells, an int no float holds (campaign case)."""
    from mpsensor.budget import MAX_MAP_CELLS, check_work

    with pytest.raises(InvalidArgumentError) as info:
        check_work("game.map_cell", 1e-300, (10**301) ** 2, MAX_MAP_CELLS, "map cells")
    text = str(info.value)
    assert "implies ~1e602 map cells" in text and len(text.splitlines()) == 1


def test_a_key_with_control_characters_is_printed_on_one_line():
    """An unknown key ``"\\n"`` or ``"\\u202e"`` is escaped in the message (campaign case)."""
    from mpsensor.errors import Problem

    assert str(Problem("\n", 1, "unknown key")) == "\\n: unknown key, got 1"
    assert str(Problem("a\u202eb", 1, "r")).startswith("a\\u202eb: r")
    assert str(Problem("名前", 1, "r")).startswith("名前: r")  # printable text is kept


def _de_problem(path: Path = SC2) -> PlacementProblem:
    sc = load_scenario(path)
    return PlacementProblem.from_scenario(sc, k=sc.k_partial)


def test_differential_evolution_work_is_counted_independently():
    # scenario2: 5 sensors, 4 x 10 / 0.05 = 800 intercepts; scipy's population 15 x 2 x 5
    assert budget.de_work(5, 800, 200, 150) == pytest.approx(201 * 150 * 800 * 5**0.5)
    budget.check_differential_evolution(5, 800, {})  # the defaults: 5.39e7 <= 5.5e7
    text = _refused(
        lambda: budget.check_differential_evolution(5, 800, {"maxiter": 250}),
        "maxiter",
        "units of differential-evolution work",
    )
    assert "(maxiter + 1) x 150 members x 800 intercepts x sqrt(5)" in text
    assert "--maxiter" in text and "6.74e+07" in text  # 251 x 150 x 800 x sqrt 5
    # an array of members counts its rows; popsize its multiple of 2 N (scipy's rule)
    rows = [[0.0] * 10] * 1000
    _refused(
        lambda: budget.check_differential_evolution(5, 800, {"init": rows}), "maxiter", "1,000 m"
    )
    _refused(
        lambda: budget.check_differential_evolution(5, 800, {"popsize": 20}), "maxiter", "200 m"
    )


def test_differential_evolution_of_large_toml_is_refused_before_any_member():
    """N = 50 at scipy's defaults: no answer in 60 s in the campaign of session 29."""
    from mpsensor.placement import solve_placement

    problem = _de_problem(ROOT / "problems" / "large.toml")
    run = lambda: solve_placement(problem, method="differential_evolution", rng=0)  # noqa: E731
    text = _refused(run, "maxiter", "1,500 members x 400 intercepts x sqrt(50)")
    assert "8.53e+08" in text


def test_differential_evolution_with_a_raised_budget(monkeypatch):
    monkeypatch.setenv(budget.ENV_VAR, "20")
    budget.check_differential_evolution(50, 400, {})  # 8.5e8 <= 20 x 5.5e7
    monkeypatch.setenv(budget.ENV_VAR, "10")
    with pytest.raises(InvalidArgumentError, match=r"must be <= 5.5e\+08 .* x 10;"):
        budget.check_differential_evolution(50, 400, {})


def test_differential_evolution_options_that_are_not_numbers_are_left_to_scipy():
    budget.check_differential_evolution(5, 800, {"maxiter": "x", "popsize": None})


def test_the_campaign_crowd_of_1000_targets_is_refused():
    """Session 29's campaign: 5 sensors and 1,000 targets for 20 s, allowed by the
    budget then (6.8e7 of 1e8 units), no answer in 60 s; now 400 x 1,043,823 units."""
    sc, cfg = _game(t_max=20.0)
    crowd = dataclasses.replace(sc, targets=_copies(sc.targets[0], 1000, "t"))
    text = _refused(lambda: simulate(crowd, cfg), "game.dt", "5 sensors and 1000 targets")
    assert estimate_work(crowd, cfg).step_work == 400 * (700 + 120 + 3 + 43_000 + 1_000_000)
    assert "expected detection events x 20,000" in text
    ten = dataclasses.replace(sc, targets=_copies(sc.targets[0], 10, "t"))
    check_limits(ten, cfg)  # 400 x 1,353 units + events


def test_partial_events_are_counted_independently():
    # k = k_partial + 1 (every file in problems/): the first partial event is in a step's cost
    assert budget.partial_events(217.5, 10, 3, 2) == 0.0
    assert budget.partial_events(217.5, 10, 10, 2) == 10 * 7
    assert budget.partial_events(217.5, 10, 51, 2) == 217.5  # at most the detection events
    assert budget.partial_events(5.0, 3, 10**400, 2) == 5.0  # k beyond a float


def test_k_far_above_k_partial_is_refused_naming_k():
    """Session 31's campaign, case 371: ``problems/large.toml`` with ``k = 51`` ran
    80.6 s of CPU (``k = 5``: 46.0 s, ``k = 10``: 66.2 s; its own ``k = 3``: 13.0 s),
    allowed then."""
    sc = load_scenario(ROOT / "problems" / "large.toml")
    cfg = GameConfig.from_scenario(sc)
    base = estimate_work(sc, cfg)
    assert base.partial_work == 0.0  # k = 3: the estimate of every file is unchanged
    for k, events in ((51, base.disk_crossings), (10, 10 * 7), (5, 10 * 2)):
        wide = dataclasses.replace(sc, k=k)
        work = estimate_work(wide, cfg)
        assert work.partial_work == pytest.approx(budget.PARTIAL_EVENT_WORK * 50 * events)
        assert work.game_work == pytest.approx(base.game_work + work.partial_work)
        text = _refused(lambda w=wide: check_limits(w, cfg), "k", "partially observed tracks")
        assert f"got {k}" in text
    # k = 4: 2.06e7 + 33,000 x 50 x 10 = 3.7e7 units, refused (26.8 s measured: the
    # term is an upper bound); k = 3 allowed
    check_limits(sc, cfg)
    with pytest.raises(InvalidArgumentError):
        check_limits(dataclasses.replace(sc, k=4), cfg)
