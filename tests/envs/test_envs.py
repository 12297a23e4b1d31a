"""The PettingZoo environment of the game (mpsensor.envs).

PettingZoo's own API and seed tests; the paper-policy agents replay
``simulate`` (and so ``mpsensor run``) event for event; waypoint actions move
a sensor at v_max (lower bound: the straight-line distance over v_max);
every observation lies in its space; render; bad options.
"""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
import warnings

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from conftest import ROOT
from pettingzoo.test import parallel_api_test  # noqa: E402

import mpsensor  # noqa: E402
from mpsensor.envs import (  # noqa: E402
    PaperPolicyAgent,
    RandomWaypointAgent,
    RewardWeights,
    parallel_env,
    rollout,
)
from mpsensor.errors import InvalidArgumentError  # noqa: E402
from mpsensor.io import load_scenario  # noqa: E402
from mpsensor.scenario import GameConfig, Scenario, Sensor, Target, Workspace  # noqa: E402

SCENARIO2 = ROOT / "problems" / "scenario2.toml"


@pytest.fixture(scope="module")
def sc2() -> Scenario:
    return load_scenario(SCENARIO2)


def _noisy(sc: Scenario) -> GameConfig:
    """Scenario 2 with randomness: false alarms, noise, missed detections."""
    return GameConfig.from_scenario(
        sc, false_alarm_rate=0.05, measurement_noise=0.02, p_detect=0.9, t_max=20.0
    )


def _key(events):
    return [(str(e.kind), round(e.time, 12), e.sensor, e.target) for e in events]


def test_parallel_api_test(sc2):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the API test warns about what it finds wrong
        parallel_api_test(parallel_env(sc2, config=_noisy(sc2)), num_cycles=80)


def test_parallel_seed_test(sc2):
    from pettingzoo.test import parallel_seed_test

    parallel_seed_test(lambda: parallel_env(sc2, config=_noisy(sc2)), num_cycles=20)


def test_paper_policy_agents_replay_simulate(sc2):
    """Scenario 2: the events (times, sensors, targets, tracks, details) and the
    recorded states of simulate, which `mpsensor run` prints."""
    expected = mpsensor.simulate(sc2)
    for steps in (1, 7):
        env = parallel_env(SCENARIO2, steps_per_action=steps)
        ro = rollout(env, PaperPolicyAgent())
        got = ro.result
        assert got.events == expected.events, steps
        assert _key(got.events) == _key(expected.events)
        np.testing.assert_array_equal(got.sensor_states, expected.sensor_states)
        assert got.end_time == expected.end_time and got.terminated == expected.terminated
        assert ro.terminated and not ro.truncated
        assert ro.times[-1] == pytest.approx(expected.times[-1])
    # the table of the run has 16 rows with 2 captures, as `mpsensor run` prints it
    assert [str(e.kind) for e in got.events].count("capture") == 2


def test_run_command_events_match(sc2, tmp_path):
    """`mpsensor run problems/scenario2.toml` writes the same events as the env
    (its CSV numbers sensors and targets from 1)."""
    import csv

    from mpsensor.cli import main

    out = tmp_path / "run"
    assert main(["run", str(SCENARIO2), "--out", str(out), "--quiet", "--no-figures"]) in (0, None)
    with open(out / "events.csv", encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))
    env_events = rollout(parallel_env(sc2), PaperPolicyAgent()).result.events
    assert len(rows) == len(env_events) == 16

    def one_based(i):
        return "" if i is None else str(i + 1)

    for row, e in zip(rows, env_events, strict=True):
        assert row["kind"] == str(e.kind)
        assert float(row["time"]) == pytest.approx(e.time, rel=1e-12, abs=1e-12)
        assert (row["sensor"], row["target"]) == (one_based(e.sensor), one_based(e.target))


def test_seeding_determinism(sc2):
    env = parallel_env(sc2, config=_noisy(sc2))
    agent = PaperPolicyAgent()
    a, b, c = (rollout(env, agent, seed=s) for s in (11, 11, 12))
    assert a.result.events == b.result.events
    np.testing.assert_array_equal(a.positions, b.positions)
    assert a.returns == b.returns
    # different seeds, different false alarms
    fa = [[e.time for e in r.result.events if str(e.kind) == "false_alarm"] for r in (a, c)]
    assert fa[0] and fa[1] and fa[0] != fa[1]
    # the first reset without a seed plays the scenario's own seed
    first = parallel_env(sc2, config=_noisy(sc2))
    first.reset()
    assert first.game.config.seed == _noisy(sc2).seed
    # seedless resets after a seeded one are reproducible and differ
    seeds = []
    for _ in range(2):
        env.reset(seed=5)
        _, infos = env.reset()
        seeds.append(infos["sensor_1"]["seed"])
    assert seeds[0] == seeds[1] != 5


def _lone_sensor(target: Target, **game) -> Scenario:
    sensor = Sensor((2.0, 2.0), 1.0, v_max=1.0, omega_max=2.0, heading=0.0)
    cfg = GameConfig(dt=0.05, t_max=40.0, capture_timeframe=0.1, **game)
    return Scenario(Workspace(10.0), (sensor,), (target,), k=3, game=cfg)


def test_waypoint_reached_at_v_max():
    # a target that enters late and far away: the sensor is alone for 30 s
    sc = _lone_sensor(Target((10.0, 9.5), math.pi, 0.2, t0=30.0))
    env = parallel_env(sc)
    obs, _ = env.reset(seed=0)
    goal = np.array([8.0, 6.0])
    d = float(np.hypot(*(goal - [2.0, 2.0])))
    turn = math.atan2(4.0, 6.0) / 2.0  # initial heading 0, omega_max = 2
    arrived = None
    while env.agents and obs["sensor_1"]["time"][0] < 20.0:
        obs, _, _, _, infos = env.step({"sensor_1": {"mode": 1, "waypoint": goal}})
        assert infos["sensor_1"]["command"] == "waypoint"
        t = float(obs["sensor_1"]["time"][0])
        if arrived is None and np.hypot(*(obs["sensor_1"]["pose"][:2] - goal)) < 1e-4:
            arrived = t
    assert arrived is not None
    # no faster than the straight line at v_max; no slower than turning first
    assert d / 1.0 - 1e-9 <= arrived <= d / 1.0 + turn + 0.05 + 1e-9
    # it stays there, in pursuit mode (held by its agent)
    assert np.hypot(*(obs["sensor_1"]["pose"][:2] - goal)) < 1e-4
    assert obs["sensor_1"]["mode"] == 1
    # handed back to the policy it is a detection-mode sensor again, standing still
    obs, *_ = env.step({"sensor_1": {"mode": 0, "waypoint": goal}})
    assert obs["sensor_1"]["mode"] == 0
    before = obs["sensor_1"]["pose"].copy()
    obs, *_ = env.step({})
    np.testing.assert_array_equal(obs["sensor_1"]["pose"], before)


def test_held_sensor_captures_and_is_rewarded():
    """A sensor parked on a target's track captures it (any target, like a
    pursuer); the capture reward goes to it and its track is dropped."""
    # the target crosses (5, 5) at t = 25 s, at 0.2 m/s
    sc = _lone_sensor(Target((0.0, 5.0), 0.0, 0.2, t0=0.0))
    rewards = RewardWeights(capture=7.0, detection=0.5, escape=0.0, time=0.0)
    env = parallel_env(sc, rewards=rewards)
    ro = rollout(env, lambda obs: {"mode": 1, "waypoint": np.array([5.0, 5.0])})
    kinds = [(str(e.kind), e.sensor, e.target) for e in ro.result.events]
    assert ("capture", 0, 0) in kinds
    n_det = sum(k == ("detect", 0, 0) for k in kinds)
    assert ro.returns["sensor_1"] == pytest.approx(7.0 + 0.5 * n_det)
    assert ro.terminated and not ro.truncated
    assert not env.game.state.live_tracks  # the captured target's track is gone


def test_rewards_count_the_events(sc2):
    only_captures = {"capture": 1.0, "detection": 0.0, "escape": 0.0, "time": 0.0}
    ro = rollout(parallel_env(sc2, rewards=only_captures), PaperPolicyAgent())
    capturers = [e.sensor for e in ro.result.events if str(e.kind) == "capture"]
    for i in range(sc2.n_sensors):
        assert ro.returns[f"sensor_{i + 1}"] == capturers.count(i)
    team = rollout(parallel_env(sc2, rewards={**only_captures, "team": True}), PaperPolicyAgent())
    assert set(team.returns.values()) == {float(len(capturers))}
    timed = rollout(
        parallel_env(sc2, rewards={**only_captures, "capture": 0.0, "time": -1.0}),
        PaperPolicyAgent(),
    )
    assert timed.returns["sensor_5"] == pytest.approx(-timed.times[-1])


def test_observations_lie_in_their_spaces(sc2):
    env = parallel_env(sc2, config=_noisy(sc2), max_tracks=3, max_detections=5)
    agents = {a: RandomWaypointAgent(sc2.side, rng=k) for k, a in enumerate(env.possible_agents)}
    agents["sensor_2"] = PaperPolicyAgent()
    obs, _ = env.reset(seed=3)
    seen_tracks = seen_pursuit = 0
    steps = 0
    while env.agents and steps < 300:
        for a, o in obs.items():
            assert env.observation_space(a).contains(o), a
        assert env.state_space.contains(env.state())
        seen_tracks += int(obs["sensor_2"]["tracks_mask"].sum())
        seen_pursuit += obs["sensor_1"]["mode"]
        obs, *_ = env.step({a: agents[a](obs[a]) for a in env.agents})
        steps += 1
    assert seen_tracks > 0 and seen_pursuit > 0  # the rows were filled, not only padding


def test_no_truth_in_observations(sc2):
    """Two scenarios whose targets differ only in their order give the same
    observations: no observation carries a target's index."""
    swapped = sc2.replace(targets=tuple(reversed(sc2.targets)))
    a, b = parallel_env(sc2), parallel_env(swapped)
    oa, _ = a.reset(seed=0)
    ob, _ = b.reset(seed=0)
    for _ in range(150):
        for agent in oa:
            for key in oa[agent]:
                np.testing.assert_array_equal(oa[agent][key], ob[agent][key])
        act = {g: PaperPolicyAgent()(None) for g in a.agents}
        oa, *_ = a.step(act)
        ob, *_ = b.step(act)


def test_end_without_targets_and_at_t_max(sc2):
    empty = sc2.replace(targets=())
    env = parallel_env(empty)
    with pytest.warns(UserWarning, match="no targets"):
        env.reset(seed=0)
    _, _, term, trunc, infos = env.step({})
    assert all(term.values()) and not any(trunc.values()) and env.agents == []
    assert infos["sensor_1"]["end_reason"] == "no_targets"
    # a game cut short by t_max is truncated, not terminated
    short = parallel_env(sc2, config=GameConfig.from_scenario(sc2, t_max=1.0), steps_per_action=8)
    ro = rollout(short, PaperPolicyAgent())
    assert ro.truncated and not ro.terminated and ro.times[-1] == pytest.approx(1.0)
    assert len(ro.times) == 1 + math.ceil(20 / 8)


def test_render(sc2):
    env = parallel_env(sc2, render_mode="rgb_array", render_pixels=120)
    env.reset(seed=0)
    env.step({})
    img = env.render()
    assert img.dtype == np.uint8 and img.shape == (120, 120, 3)
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 5  # a picture, not a blank
    none = parallel_env(sc2)
    none.reset(seed=0)
    assert none.render() is None
    env.close()


@pytest.mark.parametrize(
    "options, name",
    [
        ({"max_tracks": 0}, "max_tracks"),
        ({"max_detections": -1}, "max_detections"),
        ({"steps_per_action": 1.5}, "steps_per_action"),
        ({"render_mode": "human"}, "render_mode"),
        ({"render_pixels": 10}, "render_pixels"),
        ({"rewards": {"capture": math.nan}}, "rewards.capture"),
        ({"rewards": {"bonus": 1.0}}, "rewards"),
        ({"rewards": 3}, "rewards"),
        ({"config": "fast"}, "config"),
        ({"colour": "red"}, "options"),
    ],
)
def test_bad_options(sc2, options, name):
    with pytest.raises(InvalidArgumentError) as err:
        parallel_env(sc2, **options)
    assert str(err.value).startswith(f"{name}:"), str(err.value)


def test_bad_actions_and_calls(sc2):
    with pytest.raises(InvalidArgumentError, match="scenario:"):
        parallel_env(3)
    env = parallel_env(sc2)
    with pytest.raises(InvalidArgumentError, match="env: must be reset"):
        env.step({})
    env.reset(seed=0)
    for action, rule in (
        ({"mode": 2}, r"\['mode'\]: must be <= 1"),
        ({"mode": 1, "waypoint": [math.nan, 1.0]}, r"\['waypoint'\]: must be 2 finite"),
        ({"mode": 1}, 'must have a "waypoint"'),
        ("go", 'must be a dict with "mode"'),
    ):
        with pytest.raises(InvalidArgumentError, match=rule):
            env.step({"sensor_1": action})
    with pytest.raises(InvalidArgumentError, match="unknown agent"):
        env.step({"sensor_9": {"mode": 0}})


def test_mpsensor_imports_without_pettingzoo():
    code = (
        "import sys, mpsensor; mpsensor.simulate; import mpsensor.sim.stepping; "
        "assert 'pettingzoo' not in sys.modules and 'gymnasium' not in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


def test_envs_import_defers_the_heavy_modules():
    """``import mpsensor.envs`` leaves scipy.optimize (0.3-0.5 s; the tracker's
    assignment imports it at its first use), CasADi, matplotlib and pandas
    to the code that uses them (issue 23's start-up)."""
    heavy = ("scipy.optimize", "casadi", "matplotlib", "pandas")
    code = f"import sys, mpsensor.envs; print([m for m in {heavy!r} if m in sys.modules])"
    out = subprocess.run(
        [sys.executable, "-c", code], check=True, cwd=ROOT, capture_output=True, text=True
    )
    assert out.stdout.strip() == "[]"


def test_game_run_steps_are_simulate(sc2):
    """sim.stepping.GameRun, stepped to the end, is simulate (a second scenario:
    the faithful policy with noise and false alarms)."""
    from mpsensor.sim.stepping import GameRun

    cfg = dataclasses.replace(_noisy(sc2), seed=4)
    run = GameRun(sc2, cfg)
    n = 0
    while not run.step():
        n += 1
    assert run.done and run.steps == n + 1
    assert run.result().events == mpsensor.simulate(sc2, cfg).events


def test_the_env_drives_its_sensors_through_a_hook_of_the_game(sc2):
    """The held sensors are a SensorDriver hook of a plain GameState, not a subclass."""
    from mpsensor.envs import HeldSensors
    from mpsensor.sim import GameState, SensorDriver

    env = parallel_env(sc2)
    env.reset(seed=1)
    run = env.game
    assert type(run.state) is GameState and isinstance(run.hooks, HeldSensors)
    assert isinstance(run.hooks, SensorDriver) and run.state.hooks is run.hooks
    env.step({"sensor_2": {"mode": 1, "waypoint": np.array([5.0, 5.0])}})
    assert run.hooks.held == {1} and not run.state.may_move(1) and run.state.may_move(0)
    path = np.array([run.state.pose(1)[:2], [1.0, 1.0]])
    assert not run.state.follow(1, path, "deploy")  # the game may not move it
    env.step({"sensor_2": {"mode": 0}})  # handed back to the policy
    assert run.hooks.held == set() and run.state.may_move(1)
