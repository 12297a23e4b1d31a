"""API meta-test of argument errors (python-control's ``kwargs_test`` spirit).

Every main verb and record of the public API is called once with valid
arguments, then once per (argument, hostile value) with that one argument
replaced.  Each call must either succeed (the value is acceptable, e.g.
``None`` meaning "default") or raise :class:`~mpsensor.errors.InvalidArgumentError`
whose first problem names that argument (``"radius: must be > 0, got -1"``);
any other exception is a bug.
"""

from __future__ import annotations

import decimal
import fractions
import json
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT
from fuzzing import Hang, time_bound

from mpsensor import association, bounds, control, coverage, decomposition, stats, sweep, tracks
from mpsensor.channel import plan_detection, plan_interception, plan_pursuit_path
from mpsensor.coverage import CoverageProblem
from mpsensor.envs import parallel_env
from mpsensor.errors import InvalidArgumentError, MpsensorError
from mpsensor.interception import intercept, intercept_holonomic, turn_straight_path
from mpsensor.io import dumps_scenario, load_scenario
from mpsensor.placement import NLPSettings, PlacementProblem, refine_exact, solve_placement
from mpsensor.scenario import (
    CoverageSettings,
    GameConfig,
    Obstacle,
    Platform,
    Scenario,
    Sensor,
    Target,
    Workspace,
)
from mpsensor.sim import PAPER_TABLE_5_1, compare_events, policy_from_name, simulate
from mpsensor.tracks import track_state

#: Values no argument of the API accepts everywhere.
HOSTILE = (
    object(),
    math.nan,
    math.inf,
    -1,
    0,
    "nope",
    [[1.0, 2.0, 3.0]],
    1e300,
    True,
)

_WS = Workspace(10.0, (Obstacle([[6, 6], [8, 6], [7, 8]]),))
_DEC = decomposition.decompose(_WS, None, 1.0)
_PROBLEM = PlacementProblem(_WS, (1.5, 1.5, 1.5), 2, boundary_step=0.5)
_SMALL = Scenario(
    _WS,
    (
        Sensor((2.0, 2.0), 1.5, v_max=1.0, omega_max=2.0),
        Sensor((2.0, 8.0), 1.5, v_max=1.0, omega_max=2.0),
        Sensor((5.0, 5.0), 1.5, v_max=1.0, omega_max=2.0),
    ),
    (Target((0.0, 5.0), 0.1, 0.3),),
    k=3,
)
_POS = np.array([[2.0, 2.0], [5.0, 5.0], [8.0, 3.0]])
_TMP = Path(tempfile.mkdtemp(prefix="mpsensor_api_args_"))
#: one short game of a sweep (a coarse step, one target) and its record
_GAME = sweep.SweepSpec(n_sensors=(8,), dt=(1.0,), t_max=(30.0,), seeds=(0,)).games()[0]
_RECORDS = _TMP / "records.jsonl"
_RECORDS.write_text(json.dumps(sweep.play_game(_GAME)) + "\n")
_ASSOC = association.AssociationSettings(k=3, speed_min=0.2, speed_max=1.0, side=10.0)
_DETS = [tracks.Detection(t, (0.5 * t, 5.0), 0, target=0) for t in (2.0, 4.0, 6.0)]

#: name -> (callable, valid keyword arguments)
CALLS = {
    "track_coverage": (
        coverage.track_coverage,
        dict(positions=_POS, radii=1.5, side=10.0, k=2, coverage=CoverageSettings(0.5)),
    ),
    "coverage_gain": (
        coverage.coverage_gain,
        dict(
            positions=_POS,
            radii=1.5,
            side=10.0,
            k=2,
            sensor=0,
            candidates=[[3.0, 3.0]],
            coverage=CoverageSettings(0.5),
        ),
    ),
    "track_coverage_montecarlo": (
        coverage.track_coverage_montecarlo,
        dict(positions=_POS, radii=1.5, side=10.0, k=2, n_tracks=200, rng=0),
    ),
    "n_min": (bounds.n_min, dict(side=10.0, radius=1.0, k=3, integer_exception=True)),
    "concentric_configuration": (
        bounds.concentric_configuration,
        dict(side=10.0, radius=1.25, n_sensors=24),
    ),
    "detection_time_bound": (
        bounds.detection_time_bound,
        dict(side=10.0, radius=1.25, ell=2, v_target_min=0.1),
    ),
    "proportion": (stats.proportion, dict(successes=3, trials=10, confidence=0.95)),
    "mcnemar_exact": (stats.mcnemar_exact, dict(a=[True, False], b=[True, True])),
    "quantile_interval": (stats.quantile_interval, dict(values=[1.0, 2.0, 3.0], q=0.5)),
    "SweepSpec": (
        sweep.SweepSpec,
        dict(
            radius=(2.5,),
            n_sensors="theorem",
            target_motion="cross",
            layout="theorem",
            seeds=(0, 1),
            blocks=({"k": 3},),
        ),
    ),
    "load_records": (sweep.load_records, dict(path=_RECORDS)),
    "target_table": (sweep.target_table, dict(records=_RECORDS)),
    "report": (sweep.report, dict(records_or_path=_RECORDS, out_dir=_TMP / "report")),
    "run_sweep": (
        sweep.run_sweep,
        dict(
            spec=sweep.SweepSpec(n_sensors=(8,), dt=(1.0,), t_max=(30.0,)),
            executor="serial",
            out=_TMP / "run.jsonl",
            progress=False,
        ),
    ),
    "worst_case_search": (
        sweep.worst_case_search,
        dict(params=_GAME, maxiter=0, popsize=2, seeds=(0,), workers=1),
    ),
    "n_ell": (bounds.n_ell, dict(side=10.0, radius=1.0, k=3, n_targets=2, ell=1)),
    "t_u": (
        bounds.t_u,
        dict(
            side=10.0,
            radius=1.0,
            k=3,
            n_targets=2,
            n_sensors=21,
            speeds=bounds.Speeds(0.3, 0.4, 0.8, 1.0),
        ),
    ),
    "t_ell": (
        bounds.t_ell,
        dict(
            side=10.0,
            radius=1.0,
            ell=1,
            speeds=bounds.Speeds(0.3, 0.4, 0.8, 1.0),
        ),
    ),
    "boundary_configuration": (bounds.boundary_configuration, dict(side=10.0, radius=1.0)),
    "fit_track": (
        tracks.fit_track,
        dict(times=[0.0, 1.0, 2.0], positions=[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]),
    ),
    "distinct_times": (tracks.distinct_times, dict(times=[0.0, 1.0])),
    "track_state": (tracks.track_state, dict(n_detections_at_distinct_times=2, k=3)),
    "intercept": (
        intercept,
        dict(
            pursuer_pose=[0.0, 0.0, 0.0],
            v_max=1.0,
            omega_max=2.0,
            target_position=[3.0, 0.0],
            target_velocity=[0.0, 0.5],
        ),
    ),
    "intercept_holonomic": (
        intercept_holonomic,
        dict(
            pursuer_position=[0.0, 0.0],
            v_max=1.0,
            target_position=[3.0, 0.0],
            target_velocity=[0.0, 0.5],
        ),
    ),
    "turn_straight_path": (
        turn_straight_path,
        dict(pursuer_pose=[0.0, 0.0, 0.0], turn_radius=0.5, point=[3.0, 1.0]),
    ),
    "decompose": (decomposition.decompose, dict(workspace=_WS, platform=None, radius=1.0)),
    "plan_detection": (
        plan_detection,
        dict(
            dec=_DEC,
            problem=CoverageProblem(10.0, 1.5, 2, CoverageSettings(0.5)),
            positions=_POS,
            sensor=0,
        ),
    ),
    "CoverageProblem": (
        CoverageProblem,
        dict(side=10.0, radii=(1.5, 1.5, 1.5), k=2, settings=CoverageSettings(0.5)),
    ),
    "plan_pursuit_path": (
        plan_pursuit_path,
        dict(dec=_DEC, start=[1.0, 1.0], goal=[9.0, 1.0]),
    ),
    "plan_interception": (
        plan_interception,
        dict(
            dec=_DEC,
            pursuer_pose=[1.0, 1.0, 0.0],
            v_max=1.0,
            omega_max=2.0,
            target_position=[4.0, 1.0],
            target_velocity=[0.0, 0.3],
        ),
    ),
    "solve_placement": (solve_placement, dict(problem=_PROBLEM, method="greedy")),
    "NLPSettings": (
        NLPSettings,
        dict(constructive=True, n_headings=8, max_tracks=200, smoothing=(1.0,), parallel=False),
    ),
    "solve_placement_settings": (  # the NLP settings are checked for every method
        solve_placement,
        dict(
            problem=_PROBLEM,
            method="boundary",
            initial=None,
            n_starts=1,
            options=None,
            nlp=NLPSettings(True, 8, 200, (1.0,)),
            progress=None,
        ),
    ),
    "track_coverage_gradient": (
        coverage.track_coverage_gradient,
        dict(positions=_POS, radii=1.5, side=10.0, k=2, coverage=CoverageSettings(0.5)),
    ),
    "refine_exact": (
        refine_exact,
        dict(problem=_PROBLEM, positions=_POS, time_limit=1.0, progress=None),
    ),
    "dumps_scenario": (dumps_scenario, dict(scenario=_SMALL)),
    "PlacementProblem": (
        PlacementProblem,
        dict(workspace=_WS, radii=(1.5, 1.5), k=2, boundary_step=0.5),
    ),
    "trajectory_from_waypoints": (
        control.trajectory_from_waypoints,
        dict(waypoints=[[0.0, 0.0], [1.0, 0.0]], v_max=1.0, omega_max=2.0, dt=0.1),
    ),
    "unicycle_step": (
        control.unicycle_step,
        dict(state=[0.0, 0.0, 0.0], control=[1.0, 0.0], dt=0.1),
    ),
    "simulate": (simulate, dict(scenario=_SMALL, config=GameConfig(dt=0.25, t_max=2.0))),
    "GameConfig": (
        GameConfig,
        dict(
            dt=0.1,
            t_max=5.0,
            p_detect=0.9,
            seed=1,
            policy="reward",
            controller="mpc",
            mpc_horizon=8,
            mpc_period=0.2,
            map_cell=0.5,
            coverage_update_interval=2.0,
            coverage_objective="area",
            final_rearrangement=True,
            seen_sweeps=1,
        ),
    ),
    "compare_events": (
        compare_events,
        dict(events=PAPER_TABLE_5_1, time_tol=0.1, position_tol=0.05, position_kinds=("detect",)),
    ),
    "policy_from_name": (policy_from_name, dict(name="faithful")),
    "map_cell_centre": (
        decomposition.map_cell_centre,
        dict(points=[[2.6, 5.0]], cell=0.5, side=10.0),
    ),
    "CoverageSettings": (CoverageSettings, dict(boundary_step=0.5, model="paper")),
    "Workspace": (Workspace, dict(side=10.0)),
    "Obstacle": (Obstacle, dict(vertices=[[1.0, 1.0], [2.0, 1.0], [1.0, 2.0]])),
    "Platform": (Platform, dict(vertices=[[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]])),
    "Sensor": (Sensor, dict(position=(1.0, 1.0), radius=1.0, v_max=1.0, omega_max=2.0)),
    "Target": (Target, dict(entry_point=(0.0, 5.0), heading=0.0, speed=0.5, motion="reflect")),
    "Target(start)": (
        Target,
        dict(entry_point=None, heading=1.0, speed=0.5, start=(2.0, 3.0), motion="cross"),
    ),
    "Scenario": (
        Scenario,
        dict(workspace=Workspace(10.0), sensors=(Sensor((1.0, 1.0), 1.0),), k=1),
    ),
    "load_scenario": (load_scenario, dict(path=ROOT / "problems" / "scenario2.toml")),
    "parallel_env": (
        parallel_env,
        dict(
            scenario=_SMALL,
            config=GameConfig(dt=0.25, t_max=2.0),
            steps_per_action=2,
            max_tracks=4,
            max_detections=2,
            rewards={"capture": 5.0},
            render_pixels=64,
        ),
    ),
    "AssociationSettings": (
        association.AssociationSettings,
        dict(
            k=3,
            speed_min=0.2,
            speed_max=1.0,
            side=10.0,
            noise=0.01,
            t_start=0.0,
            newer_wins_ties=False,
        ),
    ),
    "Associator": (association.Associator, dict(settings=_ASSOC)),
    "consistent": (association.consistent, dict(detections=_DETS, settings=_ASSOC)),
    "associate_stream": (
        association.associate_stream,
        dict(detections=_DETS, settings=_ASSOC, ground_truth=False),
    ),
    "association_metrics": (
        association.association_metrics,
        dict(tracks=[], detections=_DETS, k=3, time_tol=1e-9),
    ),
    "Detection": (tracks.Detection, dict(time=1.0, position=(1.0, 2.0), sensor=0)),
    "DiskEntry": (tracks.DiskEntry, dict(centre=(1.0, 2.0), velocity=(0.0, 0.5))),
}


#: (call, argument) whose hostile value is a valid value that makes another
#: argument wrong, and the error rightly names that one.
RELATED = {
    ("PlacementProblem", "radii"): "a scalar radius is one sensor: then k > N",
    ("proportion", "trials"): "a valid trials below successes makes successes wrong",
}


def _names(err: InvalidArgumentError) -> set[str]:
    """The root names of the arguments an error's problems name."""
    out = set()
    for p in err.problems:
        out.add(p.path.split(".")[0].split("[")[0])
    return out


CASES = [
    (name, param, i)
    for name, (_, kwargs) in CALLS.items()
    for param in kwargs
    for i in range(len(HOSTILE))
]


@pytest.mark.parametrize("name", sorted(CALLS))
def test_valid_call(name):
    fn, kwargs = CALLS[name]
    fn(**kwargs)


@pytest.fixture(autouse=True)
def _in_a_temporary_folder(tmp_path, monkeypatch):
    """Hostile values used as relative output folders ("nope") land in tmp_path."""
    monkeypatch.chdir(tmp_path)


@pytest.mark.parametrize("name, param, i", CASES)
def test_hostile_argument(name, param, i):
    fn, kwargs = CALLS[name]
    bad = HOSTILE[i]
    try:
        fn(**{**kwargs, param: bad})
    except InvalidArgumentError as err:
        named = _names(err)
        # the error names the argument, or states a rule relating it to the
        # argument it names ("v_target_mean: must be >= v_target_min ...")
        ok = param in named or param in str(err) or (name, param) in RELATED
        ok = ok or (param == "path" and "" in named)  # the file itself (not found, bad TOML)
        assert ok, f"{name}({param}={bad!r}) raised an error naming {sorted(named)}: {err}"
    # any other exception propagates and fails the test: a raw traceback


# ---------------------------------------------------------------- typed hostility (issue 25)

#: Values of the wrong *type* that numpy would silently convert: a complex or a
#: boolean array (``np.asarray(x, float)`` drops the imaginary part, makes
#: True 1.0), a number written as a string, bytes, a Decimal, an object array,
#: an int beyond 64 bits, a set; and values that are valid somewhere (5, a
#: Fraction, -0.0, None, an empty array, a numpy bool, a callable, ``{}``).
TYPED = {
    "complex_array": np.array([[1 + 1j, 2.0], [3.0, 4.0]]),
    "complex": 1.5 + 0j,
    "bool_array": np.array([[True, False], [True, True]]),
    "numpy_bool": np.bool_(True),
    "str_number": "1.5",
    "bytes": b"1",
    "decimal": decimal.Decimal("1.5"),
    "fraction": fractions.Fraction(3, 2),
    "none": None,
    "dict": {},
    "object_array": np.array([1.0, "x"], dtype=object),
    "empty_array": np.zeros((0, 2)),
    "int5": 5,
    "neg_zero": -0.0,
    "huge_int": 10**400,
    "callable": lambda *a, **k: 3,
    "set": {1.0, 2.0},
}

#: Kinds of value that are valid wherever a call accepts them: real numbers
#: (5, 3/2, -0.0) where a number of that range is asked for.
VALID_KINDS = {"int5", "fraction", "neg_zero"}

#: Every other (call, argument, kind) that returns, reviewed one by one: a
#: documented meaning, so it is valid (the reason after the colon).
REVIEWED = {
    **dict.fromkeys(
        [
            ("track_coverage", "coverage", "none"),
            ("coverage_gain", "coverage", "none"),
            ("track_coverage_gradient", "coverage", "none"),
            ("CoverageProblem", "settings", "none"),
            ("decompose", "platform", "none"),
            ("solve_placement_settings", "initial", "none"),
            ("solve_placement_settings", "n_starts", "none"),
            ("solve_placement_settings", "options", "none"),
            ("solve_placement_settings", "nlp", "none"),
            ("solve_placement_settings", "progress", "none"),
            ("refine_exact", "progress", "none"),
            ("simulate", "config", "none"),
            ("GameConfig", "map_cell", "none"),
            ("CoverageSettings", "boundary_step", "none"),
            ("Target(start)", "entry_point", "none"),
            ("parallel_env", "config", "none"),
            ("parallel_env", "rewards", "none"),
            ("AssociationSettings", "t_start", "none"),
            ("track_coverage_montecarlo", "rng", "none"),
        ],
        "None is the documented default",
    ),
    **dict.fromkeys(
        [
            ("track_coverage", "positions", "empty_array"),
            ("coverage_gain", "candidates", "empty_array"),
            ("track_coverage_montecarlo", "positions", "empty_array"),
            ("track_coverage_gradient", "positions", "empty_array"),
            ("intercept", "target_position", "empty_array"),
            ("intercept", "target_velocity", "empty_array"),
            ("intercept_holonomic", "pursuer_position", "empty_array"),
            ("intercept_holonomic", "target_position", "empty_array"),
            ("intercept_holonomic", "target_velocity", "empty_array"),
            ("turn_straight_path", "point", "empty_array"),
            ("unicycle_step", "control", "empty_array"),
            ("unicycle_step", "dt", "empty_array"),
            ("map_cell_centre", "points", "empty_array"),
            ("quantile_interval", "values", "empty_array"),
            ("compare_events", "events", "empty_array"),
            ("compare_events", "position_kinds", "empty_array"),
            ("associate_stream", "detections", "empty_array"),
            ("association_metrics", "tracks", "empty_array"),
            ("association_metrics", "detections", "empty_array"),
            ("target_table", "records", "empty_array"),
            ("report", "records_or_path", "empty_array"),
        ],
        "zero rows (no sensors, no points, no records): an empty, documented result",
    ),
    **dict.fromkeys(
        [
            ("compare_events", "events", "dict"),
            ("compare_events", "position_kinds", "dict"),
            ("associate_stream", "detections", "dict"),
            ("association_metrics", "tracks", "dict"),
            ("association_metrics", "detections", "dict"),
            ("solve_placement_settings", "options", "dict"),
            ("parallel_env", "rewards", "dict"),
        ],
        "an empty collection: nothing to compare, no options, default rewards",
    ),
    **dict.fromkeys(
        [
            ("n_min", "integer_exception", "numpy_bool"),
            ("NLPSettings", "constructive", "numpy_bool"),
            ("NLPSettings", "parallel", "numpy_bool"),
            ("run_sweep", "progress", "numpy_bool"),
        ],
        "a numpy bool is a bool",
    ),
    ("solve_placement_settings", "progress", "callable"): "a progress callback",
    ("refine_exact", "progress", "callable"): "a progress callback",
    ("report", "out_dir", "str_number"): "a folder named 1.5",
    ("Detection", "sensor", "str_number"): "a sensor id may be a name (int or str)",
    ("Detection", "sensor", "huge_int"): "an id, never used as a number",
    ("track_coverage_montecarlo", "rng", "huge_int"): "any int >= 0 seeds numpy",
    ("run_sweep", "executor", "none"): "None: the default local process pool",
    ("GameConfig", "seed", "huge_int"): "any int >= 0 seeds numpy",
    ("Scenario", "k", "huge_int"): "k > N is a scenario; require_k_sensors refuses it where used",
    ("AssociationSettings", "k", "huge_int"): "a count of detections no track reaches",
}

#: Calls whose hostile value starts a process pool (slow, not a hang); skipped.
POOLS = {("run_sweep", "executor", "none"), ("worst_case_search", "workers", "int5")}

TYPED_CASES = [
    (name, param, kind)
    for name, (_, kwargs) in CALLS.items()
    for param in kwargs
    for kind in TYPED
    if (name, param, kind) not in POOLS
]


def _typed_call(name, param, kind):
    fn, kwargs = CALLS[name]
    try:
        with time_bound(20.0):
            fn(**{**kwargs, param: TYPED[kind]})
    except InvalidArgumentError:
        return "refused"
    except MpsensorError as err:  # a documented subclass, named in the message
        return f"refused ({type(err).__name__})"
    except Hang:
        pytest.fail(f"{name}({param}={kind}) ran past 20 s")
    return "returned"


def _check_typed(cases):
    for name, param, kind in cases:
        outcome = _typed_call(name, param, kind)
        if outcome == "returned":
            assert kind in VALID_KINDS or (name, param, kind) in REVIEWED, (
                f"{name}({param}=<{kind}>) returned: reject it or review it in REVIEWED"
            )


def test_typed_hostile_arguments_sample():
    rng = np.random.default_rng(25)
    picks = rng.choice(len(TYPED_CASES), size=300, replace=False)
    _check_typed([TYPED_CASES[i] for i in sorted(picks)])


@pytest.mark.slow
def test_typed_hostile_arguments_all():
    assert len(TYPED_CASES) >= 700
    _check_typed(TYPED_CASES)


@pytest.mark.parametrize(
    "call",
    [
        lambda: sweep.make_game({}),
        lambda: sweep.play_game({}),
        lambda: sweep.make_game(None),
        lambda: sweep.play_game(3),
        lambda: plan_detection(**CALLS["plan_detection"][1], p_reward=3),
        lambda: plan_detection(**CALLS["plan_detection"][1], p_reward="uniform"),
        lambda: sweep.run_sweep(**{**CALLS["run_sweep"][1], "progress": 5}),
        lambda: sweep.run_sweep(**{**CALLS["run_sweep"][1], "progress": "yes"}),
        lambda: track_state(2, 10**400),
    ],
    ids=[
        "make_game-dict",
        "play_game-dict",
        "make_game-None",
        "play_game-int",
        "p_reward-3",
        "p_reward-str",
        "progress-5",
        "progress-str",
        "k-beyond-int64",
    ],
)
def test_issue_25_api_cases_are_one_line_errors(call):
    with pytest.raises(InvalidArgumentError) as info:
        call()
    # one line, or a record's "1 problem in ...:" header and its problem line
    assert len(str(info.value).splitlines()) in (1, 1 + len(info.value.problems))


def test_complex_and_boolean_arrays_are_not_numbers():
    for bad in (np.array([1 + 1j, 2.0]), np.array([True, False]), "1.5", b"1"):
        with pytest.raises(InvalidArgumentError, match="radii"):
            coverage.track_coverage(_POS[:2], bad, 10.0, 1)
    # the same values as real numbers are accepted, and give the same result
    a = coverage.track_coverage(_POS[:2], np.array([1.5, 1.0]), 10.0, 1)
    b = coverage.track_coverage(_POS[:2], [fractions.Fraction(3, 2), 1], 10.0, 1)
    assert a == b
