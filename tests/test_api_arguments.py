"""API meta-test of argument errors (python-control's ``kwargs_test`` spirit).

Every main verb and record of the public API is called once with valid
arguments, then once per (argument, hostile value) with that one argument
replaced.  Each call must either succeed (the value is acceptable, e.g.
``None`` meaning "default") or raise :class:`~mpsensor.errors.InvalidArgumentError`
whose first problem names that argument (``"radius: must be > 0, got -1"``);
any other exception is a bug.
"""

from __future__ import annotations

import json
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

from mpsensor import association, bounds, control, coverage, decomposition, stats, sweep, tracks
from mpsensor.channel import plan_detection, plan_interception, plan_pursuit_path
from mpsensor.coverage import CoverageProblem
from mpsensor.envs import parallel_env
from mpsensor.errors import InvalidArgumentError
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
        dict(constructive=True, n_headings=8, max_tracks=200, smoothing=(1.0,)),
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
    "refine_exact": (refine_exact, dict(problem=_PROBLEM, positions=_POS, time_limit=1.0)),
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
        dict(k=3, speed_min=0.2, speed_max=1.0, side=10.0, noise=0.01, t_start=0.0),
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
