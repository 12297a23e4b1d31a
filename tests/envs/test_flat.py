"""The flat environment (``parallel_env(..., flatten=True)``) and the waypoint rule.

PettingZoo's API and seed tests, bare and after SuperSuit's ``dtype_v0`` and
``flatten_v0`` (the route to Stable-Baselines3); the flat observation holds
the Dict observation's values at the documented slices; a flat action plays
the game of the same Dict action; out-of-range waypoints are clipped and
reported in ``infos``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from conftest import ROOT  # noqa: E402
from pettingzoo.test import parallel_api_test, parallel_seed_test  # noqa: E402

import mpsensor  # noqa: E402
from mpsensor.envs import (  # noqa: E402
    EVADER_KEYS,
    SENSOR_KEYS,
    PaperPolicyAgent,
    parallel_env,
    rollout,
)
from mpsensor.errors import InvalidArgumentError  # noqa: E402
from mpsensor.io import load_scenario  # noqa: E402
from mpsensor.scenario import GameConfig  # noqa: E402

SCENARIO2 = ROOT / "problems" / "scenario2.toml"


@pytest.fixture(scope="module")
def sc2():
    return load_scenario(SCENARIO2)


@pytest.fixture(scope="module")
def noisy(sc2):
    return GameConfig.from_scenario(
        sc2, false_alarm_rate=0.05, measurement_noise=0.02, p_detect=0.9, t_max=20.0
    )


def _supersuit():
    # in the `test` extra (through `rl`), so CI runs these; a bare `envs` install skips
    return pytest.importorskip("supersuit", reason="needs the 'rl' extra (SuperSuit)")


@pytest.mark.parametrize("team", [{}, {"evaders": "agents"}], ids=["sensors", "two teams"])
def test_flat_env_passes_the_api_test(sc2, noisy, team):
    env = parallel_env(sc2, config=noisy, flatten=True, **team)
    for a in env.possible_agents:
        assert env.observation_space(a).shape == (env.flat_layout(a).size,)
        assert env.observation_space(a).dtype == np.float32
        assert env.action_space(a).dtype == np.float32
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        parallel_api_test(env, num_cycles=60)
    parallel_seed_test(lambda: parallel_env(sc2, config=noisy, flatten=True, **team), 15)


@pytest.mark.parametrize("team", [{}, {"evaders": "agents"}], ids=["sensors", "two teams"])
def test_supersuit_wrappers_pass_the_api_test(sc2, noisy, team):
    ss = _supersuit()

    def make():
        env = parallel_env(sc2, config=noisy, flatten=True, **team)
        return ss.flatten_v0(ss.dtype_v0(env, np.float32))

    parallel_api_test(make(), num_cycles=60)
    parallel_seed_test(make, 15)


def test_supersuit_refuses_the_dict_env(sc2):
    """Why flatten=True exists: SuperSuit's wrappers need Box observations."""
    ss = _supersuit()
    with pytest.raises(AttributeError):
        ss.flatten_v0(ss.dtype_v0(parallel_env(sc2), np.float32)).reset(seed=0)


def test_flat_observation_is_the_dict_observation(sc2, noisy):
    flat = parallel_env(sc2, config=noisy, flatten=True, evaders="agents", steps_per_action=4)
    rich = parallel_env(sc2, config=noisy, evaders="agents", steps_per_action=4)
    (fo, _), (do, _) = flat.reset(seed=4), rich.reset(seed=4)
    rng = np.random.default_rng(0)
    n, t, d = sc2.n_sensors, flat.max_tracks, flat.max_detections
    tracked = 0
    for _ in range(60):
        for a in fo:
            lay = flat.flat_layout(a)
            keys = SENSOR_KEYS if a.startswith("sensor") else EVADER_KEYS
            assert [f.key for f in lay.fields] == list(keys)
            back = lay.unflatten(fo[a])
            for key in keys:
                np.testing.assert_array_equal(back[key], do[a][key], err_msg=f"{a} {key}")
            if a.startswith("sensor"):  # the documented slices
                np.testing.assert_array_equal(fo[a][0:3], do[a]["pose"])
                assert fo[a][3] == do[a]["mode"] and fo[a][4] == do[a]["time"][0]
                others = fo[a][5 : 5 + 4 * (n - 1)].reshape(n - 1, 4)
                np.testing.assert_array_equal(others, do[a]["others"])
                start = 5 + 4 * (n - 1)
                tracks = fo[a][start : start + 7 * t].reshape(t, 7)
                np.testing.assert_array_equal(tracks, do[a]["tracks"])
                assert lay.size == start + 8 * t + 5 * d
                tracked += int(do[a]["tracks_mask"].sum())
        if not flat.agents:
            break
        waypoints = {a: rng.uniform(-2.0, 12.0, size=2) for a in rich.agents}
        modes = {a: int(rng.integers(0, 2)) for a in rich.agents}
        d_act, f_act = {}, {}
        for a in rich.agents:
            if a.startswith("sensor"):
                d_act[a] = {"mode": modes[a], "waypoint": waypoints[a]}
                f_act[a] = np.array([0.2 + 0.6 * modes[a], *waypoints[a]], dtype=np.float32)
                d_act[a]["waypoint"] = f_act[a][1:]  # the same float32 numbers
            elif rng.uniform() < 0.1:  # now and then a turn, inward
                turn = np.array([rng.uniform(-3, 3), 0.45], dtype=np.float32)
                d_act[a] = f_act[a] = turn
        fo, fr, ft, fu, fi = flat.step(f_act)
        do, dr, dt, du, di = rich.step(d_act)
        assert (fr, ft, fu, fi) == (dr, dt, du, di)
    assert flat.result().events == rich.result().events
    assert any(e.kind == "detect" for e in flat.result().events) and tracked > 0


def test_paper_policy_replays_simulate_on_the_flat_env(sc2):
    """Dict actions are accepted by the flat env, and mode 0 in flat form too."""
    expected = mpsensor.simulate(sc2).events
    assert rollout(parallel_env(sc2, flatten=True), PaperPolicyAgent()).result.events == expected
    env = parallel_env(sc2, flatten=True)
    env.reset()
    while env.agents:  # mode 0.49: below the threshold, the game's policy
        env.step({a: np.array([0.49, 99.0, -99.0]) for a in env.agents})
    assert env.result().events == expected


def test_out_of_range_waypoints_are_clipped_and_reported(sc2):
    """The rule: each coordinate clipped into [0, L]; infos say so; the sensor
    plays exactly the game of the clipped waypoint."""
    far = parallel_env(sc2, steps_per_action=10)
    near = parallel_env(sc2, steps_per_action=10)
    far.reset(seed=1)
    near.reset(seed=1)
    side = sc2.side
    asked = {"sensor_1": [-3.0, 4.0], "sensor_2": [5.0, side + 1e-3], "sensor_3": [2.0, 8.0]}
    inside = {a: np.clip(w, 0.0, side) for a, w in asked.items()}
    for _ in range(30):
        _, _, _, _, fi = far.step({a: {"mode": 1, "waypoint": w} for a, w in asked.items()})
        _, _, _, _, ni = near.step({a: {"mode": 1, "waypoint": w} for a, w in inside.items()})
        assert fi["sensor_1"]["clipped"] and fi["sensor_2"]["clipped"]
        assert not fi["sensor_3"]["clipped"] and not fi["sensor_4"]["clipped"]
        assert fi["sensor_4"]["command"] == "policy"
        assert not any(info["clipped"] for info in ni.values())
    np.testing.assert_array_equal(far.result().sensor_states, near.result().sensor_states)
    end = far.result().sensor_states[-1, 0, :2]  # went to (0, 4), on the left wall
    assert np.hypot(*(end - [0.0, 4.0])) < 0.5, end


def test_bad_flat_actions_and_layouts(sc2):
    env = parallel_env(sc2, flatten=True)
    env.reset(seed=0)
    for bad in ([1.0, np.nan, 2.0], [1.0, 2.0], "go"):
        with pytest.raises(InvalidArgumentError, match=r"actions\['sensor_1'\]"):
            env.step({"sensor_1": bad})
    with pytest.raises(InvalidArgumentError, match="agent"):
        env.flat_layout("sensor_9")
    with pytest.raises(InvalidArgumentError, match="needs flatten=True"):
        parallel_env(sc2).flat_layout("sensor_1")
    with pytest.raises(InvalidArgumentError, match="flatten: must be True or False"):
        parallel_env(sc2, flatten=1)
    with pytest.raises(InvalidArgumentError, match="vector: must have shape"):
        env.flat_layout("sensor_1").unflatten(np.zeros(3))
