"""The evader team of the environment (mpsensor.envs.evaders, ``evaders="agents"``).

PettingZoo's API and seed tests with both teams; without evader actions the
game is the sensors' game; the spaces' bounds are the game's speed bounds;
what an evader sees (a sensor inside / outside its radius, the closed-form
distance); an action is a straight leg (the next position in closed form),
clipped by the stated rule; zero-sum rewards; an evader whose target is
gone leaves; determinism by seed; bad options and actions.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from conftest import ROOT
from pettingzoo.test import parallel_api_test, parallel_seed_test  # noqa: E402

import mpsensor  # noqa: E402
from mpsensor.envs import (  # noqa: E402
    EvaderControl,
    FleeingEvader,
    PaperPolicyAgent,
    RewardWeights,
    parallel_env,
    rollout,
)
from mpsensor.errors import InvalidArgumentError  # noqa: E402
from mpsensor.io import load_scenario  # noqa: E402
from mpsensor.scenario import GameConfig, Scenario, Sensor, Target, Workspace  # noqa: E402

SCENARIO2 = ROOT / "problems" / "scenario2.toml"
SENSORS = [f"sensor_{i}" for i in range(1, 6)]


@pytest.fixture(scope="module")
def sc2() -> Scenario:
    return load_scenario(SCENARIO2)


def _noisy(sc: Scenario) -> GameConfig:
    return GameConfig.from_scenario(
        sc, false_alarm_rate=0.05, measurement_noise=0.02, p_detect=0.9, t_max=20.0
    )


def _two_teams(sc: Scenario, **options):
    return parallel_env(sc, config=_noisy(sc), evaders="agents", **options)


def _random_game(env, seed: int, steps: int, *, pursuers: bool = True):
    """Random actions (seeded spaces); per step: (rewards, events so far)."""
    obs, _ = env.reset(seed=seed)
    for k, a in enumerate(env.possible_agents):
        env.action_space(a).seed(seed + k)
    out = []
    while env.agents and len(out) < steps:
        acts = {
            a: env.action_space(a).sample()
            for a in env.agents
            if pursuers or a.startswith("evader")
        }
        obs, rew, term, trunc, infos = env.step(acts)
        out.append((rew, term, obs))
    return out


def test_parallel_api_test_with_both_teams(sc2):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(_two_teams(sc2), num_cycles=80)


def test_parallel_seed_test_with_both_teams(sc2):
    parallel_seed_test(lambda: _two_teams(sc2), num_cycles=20)


def test_names_and_spaces(sc2):
    env = parallel_env(sc2, evaders="agents")
    assert env.possible_agents == [*SENSORS, "evader_1", "evader_2"]
    assert env.evaders is EvaderControl.AGENTS
    # the default and "motion": the sensors alone
    assert parallel_env(sc2).possible_agents == SENSORS
    assert parallel_env(sc2, evaders="motion").possible_agents == SENSORS
    box = env.action_space("evader_2")
    # V_tau,min / V_tau,max: the least and greatest target speed of Scenario 2
    np.testing.assert_allclose(box.low, [-math.pi, 0.40298], rtol=1e-6)
    np.testing.assert_allclose(box.high, [math.pi, 0.49977], rtol=1e-6)
    assert env.action_space("evader_1") is not box  # separate spaces (seeded apart)
    # the game's own bounds, when the scenario gives them
    cfg = GameConfig.from_scenario(sc2, target_speed_min=0.1, target_speed_max=0.3)
    box = parallel_env(sc2, config=cfg, evaders="agents").action_space("evader_1")
    np.testing.assert_allclose([box.low[1], box.high[1]], [0.1, 0.3], rtol=1e-6)
    # the default radius: the farthest-seeing sensor's (1.5 m in Scenario 2)
    assert env.evader_settings.radius == 1.5
    space = env.observation_space("evader_1")
    assert space["sensors"].shape == (5, 4) and space["sensors_mask"].n == 5


def test_observations_lie_in_their_spaces(sc2):
    env = _two_teams(sc2)
    obs, _ = env.reset(seed=2)
    seen = 0
    for _, _, obs in _random_game(env, 2, 200):
        for a, o in obs.items():
            assert env.observation_space(a).contains(o), a
            if a.startswith("evader"):
                seen += int(o["sensors_mask"].sum())
    assert seen > 0  # rows were filled, not only padding


def test_without_evader_actions_the_game_is_simulate(sc2):
    """Evaders that never act (or ask for the leg they are on) keep the
    scenario's motion: the events of simulate, event for event."""
    expected = mpsensor.simulate(sc2).events
    env = parallel_env(sc2, evaders="agents")
    got = rollout(
        env,
        {a: PaperPolicyAgent() for a in SENSORS}
        | {"evader_1": lambda o: None, "evader_2": lambda o: None},
    )
    assert got.result.events == expected
    # the scripted evader with nothing in sight asks for its own velocity: kept
    far = parallel_env(sc2, evaders="agents", evader_radius=1e-3)
    flee = FleeingEvader(sc2.side, 0.49977)
    got = rollout(
        far,
        {a: PaperPolicyAgent() for a in SENSORS} | dict.fromkeys(("evader_1", "evader_2"), flee),
    )
    assert got.result.events == expected


def _lone(target: Target, sensor_at=(2.0, 2.0), **game) -> Scenario:
    sensor = Sensor(sensor_at, 1.0, v_max=1.0, omega_max=2.0, heading=0.0)
    cfg = GameConfig(dt=0.05, t_max=40.0, capture_timeframe=0.1, **game)
    return Scenario(Workspace(10.0), (sensor,), (target,), k=3, game=cfg)


def test_what_an_evader_sees():
    # the target at (5, 5) at t = 0, flying +x at 0.2 m/s; the sensor 3 m away
    sc = _lone(Target(None, 0.0, 0.2, t0=0.0, start=(5.0, 5.0)), sensor_at=(5.0, 2.0))
    obs, _ = parallel_env(sc, evaders="agents", evader_radius=2.9).reset(seed=0)
    o = obs["evader_1"]
    np.testing.assert_allclose(o["own"], [5.0, 5.0, 0.2, 0.0], rtol=1e-6)
    assert o["in_game"] == 1 and not o["sensors_mask"].any()  # 3 m > 2.9 m
    assert not o["sensors"].any()
    obs, _ = parallel_env(sc, evaders="agents", evader_radius=3.1).reset(seed=0)
    o = obs["evader_1"]
    assert o["sensors_mask"].tolist() == [1]
    np.testing.assert_allclose(o["sensors"][0], [5.0, 2.0, 0.0, 3.0], rtol=1e-6)
    # a target that has not entered yet: out of the game, nothing seen
    late = _lone(Target((0.0, 5.0), 0.0, 0.2, t0=5.0), sensor_at=(0.5, 5.0))
    o = parallel_env(late, evaders="agents").reset(seed=0)[0]["evader_1"]
    assert o["in_game"] == 0 and not o["sensors_mask"].any() and not o["own"].any()


def test_an_action_is_a_straight_leg_clipped_by_the_rule():
    sc = _lone(
        Target(None, 0.0, 0.2, t0=0.0, start=(5.0, 5.0)), target_speed_min=0.1, target_speed_max=0.3
    )
    env = parallel_env(sc, evaders="agents")
    env.reset(seed=0)
    # heading 3 pi is pi (wrapped); speed 0.2 is inside [0.1, 0.3]
    obs, _, _, _, infos = env.step({"evader_1": np.array([3 * math.pi, 0.2])})
    assert infos["evader_1"]["steered"] and not infos["evader_1"]["clipped"]
    assert abs(infos["evader_1"]["heading"]) == pytest.approx(math.pi)  # in [-pi, pi]
    np.testing.assert_allclose(
        obs["evader_1"]["own"], [5.0 - 0.2 * 0.05, 5.0, -0.2, 0.0], atol=1e-6
    )
    # too fast: clipped to 0.3 m/s, and said so
    obs, _, _, _, infos = env.step({"evader_1": [math.pi / 2, 5.0]})
    assert infos["evader_1"]["clipped"] and infos["evader_1"]["speed"] == 0.3
    np.testing.assert_allclose(
        obs["evader_1"]["own"], [4.99, 5.0 + 0.3 * 0.05, 0.0, 0.3], atol=1e-6
    )
    # too slow: clipped to 0.1
    _, _, _, _, infos = env.step({"evader_1": [0.0, 0.0]})
    assert infos["evader_1"]["clipped"] and infos["evader_1"]["speed"] == 0.1
    # the same velocity again keeps the leg: no new course change
    _, _, _, _, infos = env.step({"evader_1": [0.0, 0.1]})
    assert not infos["evader_1"]["steered"]
    assert len(env.game.state.targets[0].motion.times) == 3


def test_bad_options_and_actions(sc2):
    for options, name in (
        ({"evaders": "humans"}, "evaders"),
        ({"evaders": "agents", "evader_radius": 0.0}, "evader_radius"),
        ({"evaders": "agents", "evader_radius": math.inf}, "evader_radius"),
        ({"evader_radius": 1.0}, "evader_radius"),
    ):
        with pytest.raises(InvalidArgumentError) as err:
            parallel_env(sc2, **options)
        assert str(err.value).startswith(f"{name}:"), str(err.value)
    env = parallel_env(sc2, evaders="agents")
    env.reset(seed=0)
    for action in ([math.nan, 0.4], [0.0], "north", [[0.0, 0.4]]):
        with pytest.raises(InvalidArgumentError, match=r"actions\['evader_1'\]: must be 2 finite"):
            env.step({"evader_1": action})
    with pytest.raises(InvalidArgumentError, match="unknown agent"):
        env.step({"evader_3": [0.0, 0.4]})


@pytest.mark.parametrize("team", [False, True])
def test_rewards_are_zero_sum(sc2, team):
    rewards = RewardWeights(false_alarm=-0.5, team=team)
    env = _two_teams(sc2, rewards=rewards)
    steps = _random_game(env, 5, 400, pursuers=False)
    events = {str(e.kind) for e in env.result().events}
    assert {"detect", "false_alarm"} <= events  # every kind of reward was played
    for rew, _, _ in steps:
        if any(a.startswith("evader") for a in rew):
            assert sum(rew.values()) == pytest.approx(0.0, abs=1e-9)


def test_reward_attribution_and_the_end_of_an_evader():
    """A held sensor parked on target 1's line captures it; target 2 is
    steered out of S.  Each evader gets minus the pursuers' rewards for its
    own target, plus its share of minus the time reward."""
    sensor = Sensor((5.0, 3.0), 1.0, v_max=1.0, omega_max=2.0, heading=0.0)
    targets = (
        Target((0.0, 5.0), 0.0, 0.2, t0=0.0),
        Target(None, 0.0, 0.2, t0=0.0, start=(9.0, 9.0)),
    )
    cfg = GameConfig(dt=0.05, t_max=40.0, capture_timeframe=0.1)
    sc = Scenario(Workspace(10.0), (sensor,), targets, k=3, game=cfg)
    w = RewardWeights(capture=7.0, detection=0.5, escape=-3.0, time=-0.2)
    env = parallel_env(sc, evaders="agents", rewards=w)
    env.reset(seed=0)
    totals = dict.fromkeys(env.possible_agents, 0.0)
    gone = {}
    steps = 0
    while env.agents:
        acts = {"sensor_1": {"mode": 1, "waypoint": np.array([5.0, 5.0])}}
        if "evader_2" in env.agents:
            acts["evader_2"] = [math.pi / 4, 0.2]  # out through the corner
        _, rew, term, trunc, _ = env.step(acts)
        steps += 1
        for a, r in rew.items():
            totals[a] += r
        for a, t in term.items():
            if t and a not in gone:
                gone[a] = env.game.time
                assert a not in env.agents and not trunc[a]
    events = env.result().events
    kinds = [(str(e.kind), e.target) for e in events]
    assert ("capture", 0) in kinds and ("escape", 1) in kinds
    t_cap = next(e.time for e in events if str(e.kind) == "capture")
    t_esc = next(e.time for e in events if str(e.kind) == "escape")
    assert t_esc < t_cap  # evader 2 left first, evader 1 alone afterwards
    assert gone["evader_2"] == pytest.approx(math.ceil(t_esc / 0.05) * 0.05)
    det = [sum(k == ("detect", j) for k in kinds) for j in (0, 1)]
    both = gone["evader_2"]  # time with two evaders live, then evader 1 alone
    t_end_1 = gone["evader_1"]
    expected_1 = -(7.0 + 0.5 * det[0]) - (-0.2) * (both / 2 + (t_end_1 - both))
    expected_2 = -(-3.0 + 0.5 * det[1]) - (-0.2) * both / 2
    assert totals["evader_1"] == pytest.approx(expected_1, abs=1e-9)
    assert totals["evader_2"] == pytest.approx(expected_2, abs=1e-9)
    assert sum(totals.values()) == pytest.approx(0.0, abs=1e-9)


def test_determinism_by_seed(sc2):
    def play(seed):
        env = _two_teams(sc2)
        steps = _random_game(env, seed, 50)
        return env.result().events, [sorted(r.items()) for r, _, _ in steps]

    a, b, c = play(3), play(3), play(4)
    assert a == b and a != c


def test_fleeing_evader_rule():
    flee = FleeingEvader(10.0, 0.5, exit_weight=1.0)
    obs = {
        "own": np.array([2.0, 5.0, 0.3, 0.0], dtype=np.float32),
        "in_game": 1,
        "time": np.zeros(1, dtype=np.float32),
        "sensors": np.array([[2.0, 4.0, 0.0, 1.0]], dtype=np.float32),
        "sensors_mask": np.array([1], dtype=np.int8),
    }
    # away from the sensor: +y; the nearest exit ahead (moving +x): the right side
    heading, speed = flee(obs)
    assert heading == pytest.approx(math.pi / 4) and speed == pytest.approx(0.5)
    # nothing seen: keep the velocity
    none = dict(obs, sensors_mask=np.array([0], dtype=np.int8))
    heading, speed = flee(none)
    assert heading == pytest.approx(0.0) and speed == pytest.approx(0.3)
    # moving -x it is the left side, 2 m away
    np.testing.assert_array_equal(
        flee.exit_direction(np.array([2.0, 5.0]), [-1.0, 0.0]), [-1.0, 0.0]
    )
    np.testing.assert_array_equal(
        flee.exit_direction(np.array([2.0, 5.0]), [0.0, 0.0]), [-1.0, 0.0]
    )


def test_a_steer_every_step_keeps_the_motion_exact():
    """Steered caches its legs (an evader steers every step): its exit time and
    positions after many steers equal a direct computation over every leg."""
    from mpsensor import geometry
    from mpsensor.scenario.motion import Straight
    from mpsensor.scenario.steered import Steered

    rng = np.random.default_rng(1)
    m = Steered(Straight((5.0, 5.0), 0.0, 0.3, 0.0))
    t, legs = 0.0, []
    for _ in range(300):
        h, v = float(rng.uniform(-math.pi, math.pi)), float(rng.uniform(0.05, 0.4))
        m.steer(t, h, v, 10.0)
        if legs and legs[-1][0] == t:
            legs.pop()
        legs.append((t, m.points[-1], v * np.array([math.cos(h), math.sin(h)])))
        assert m.exit_time(10.0) == _direct_exit(legs, 10.0, geometry)
        t += 0.05 * int(rng.integers(0, 3))  # repeated times replace the last leg
    ts = np.sort(rng.uniform(0.0, t + 1.0, 50))
    k = np.searchsorted([leg[0] for leg in legs], ts, side="right") - 1
    want = np.array(
        [legs[i][1] + (s - legs[i][0]) * legs[i][2] for i, s in zip(k, ts, strict=True)]
    )
    np.testing.assert_array_equal(m.position(ts, 10.0), want)
    assert m.exit_time(12.0) == _direct_exit(legs, 12.0, geometry)  # another side


def _direct_exit(legs, side, geometry):
    ends = [leg[0] for leg in legs[1:]] + [math.inf]
    for (t_k, p, v), t_next in zip(legs, ends, strict=True):
        t_out = t_k + float(geometry.ray_exit(p, v, side))
        if t_out < t_next:
            return t_out
    return math.inf
