"""Random targets (``parallel_env(..., random_targets=True)``, mpsensor.envs.drawn).

Reproducible per seed, different across seeds, valid by the scenario's rules
(entry on the boundary, heading into S within the stated spread, speeds in the
game's range, t0 and motion kept), the network's speed bounds pinned, the
per-reset option, and the default env untouched.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from conftest import ROOT  # noqa: E402
from pettingzoo.test import parallel_seed_test  # noqa: E402

import mpsensor  # noqa: E402
from mpsensor.envs import PaperPolicyAgent, draw_targets, parallel_env, rollout  # noqa: E402
from mpsensor.envs.drawn import HEADING_SPREAD, MIN_CHORD, chord, targets_rng  # noqa: E402
from mpsensor.errors import InvalidArgumentError  # noqa: E402
from mpsensor.io import load_scenario  # noqa: E402
from mpsensor.scenario import GameConfig  # noqa: E402
from mpsensor.scenario.manoeuvre import ManoeuvreParams  # noqa: E402
from mpsensor.sim.network import association_settings  # noqa: E402

SCENARIO2 = ROOT / "problems" / "scenario2.toml"


@pytest.fixture(scope="module")
def sc2():
    return load_scenario(SCENARIO2)


def _targets(env):
    return [(t.entry_point, t.heading, t.speed, t.t0) for t in env.game.scenario.targets]


def test_same_seed_same_targets_and_game(sc2):
    a, b = parallel_env(sc2, random_targets=True), parallel_env(sc2, random_targets=True)
    a.reset(seed=11)
    a.reset(seed=3)  # what was played before does not matter
    b.reset(seed=11)
    b.reset(seed=3)
    first = _targets(a)
    assert first == _targets(b)
    ra = rollout(a, PaperPolicyAgent(), seed=3)
    rb = rollout(b, PaperPolicyAgent(), seed=3)
    assert ra.result.events == rb.result.events and _targets(a) == first
    parallel_seed_test(lambda: parallel_env(sc2, random_targets=True), num_cycles=20)


def test_seeds_draw_different_targets(sc2):
    env = parallel_env(sc2, random_targets=True)
    draws = []
    for seed in range(20):
        env.reset(seed=seed)
        draws.append(_targets(env))
    assert len({repr(d) for d in draws}) == 20
    # a seedless reset plays the seed it reports, and so its draw
    _, infos = env.reset()
    again = parallel_env(sc2, random_targets=True)
    again.reset(seed=infos["sensor_1"]["seed"])
    assert _targets(env) == _targets(again)


def test_draws_follow_the_scenario_rules(sc2):
    config = GameConfig.from_scenario(sc2)
    s = association_settings(sc2, config)
    side, inward = sc2.side, {"bottom": 0.5 * math.pi, "right": math.pi, "top": -0.5 * math.pi}
    inward["left"] = 0.0
    speeds, offsets = [], []
    for seed in range(300):
        drawn = draw_targets(sc2, config, targets_rng(seed))
        assert drawn.n_targets == sc2.n_targets and drawn.sensors == sc2.sensors
        for old, new in zip(sc2.targets, drawn.targets, strict=True):
            assert new.start is None and (new.t0, new.name, new.motion) == (
                old.t0,
                old.name,
                old.motion,
            )
            x, y = new.entry_point
            on = [n for n, hit in [("left", x == 0), ("bottom", y == 0)] if hit]
            on += [n for n, hit in [("right", x == side), ("top", y == side)] if hit]
            assert len(on) >= 1 and 0 <= x <= side and 0 <= y <= side
            off = min(abs(math.remainder(new.heading - inward[n], 2 * math.pi)) for n in on)
            assert off <= HEADING_SPREAD + 1e-12
            offsets.append(off)
            speeds.append(new.speed)
            # it crosses S: strictly inside along a chord of >= MIN_CHORD * L
            for f in (0.001, 0.5, 0.999):
                p = new.position(new.t0 + f * MIN_CHORD * side / new.speed)
                assert 0 < p[0] < side and 0 < p[1] < side, (seed, f)
    assert s.speed_min <= min(speeds) and max(speeds) <= s.speed_max
    # uniform in the range and in the spread (a loose check of the spread used)
    assert np.ptp(speeds) > 0.9 * (s.speed_max - s.speed_min)
    assert max(offsets) > 0.9 * HEADING_SPREAD


def test_chord():
    """Closed forms: across the middle, a diagonal, out at once."""
    assert chord((0.0, 5.0), 0.0, 10.0) == 10.0
    assert chord((0.0, 0.0), math.pi / 4, 10.0) == pytest.approx(10.0 * math.sqrt(2))
    assert chord((0.0, 2.0), -math.pi / 2, 10.0) == pytest.approx(2.0)
    assert chord((10.0, 3.0), 0.0, 10.0) == 0.0


def test_the_network_keeps_the_scenario_speed_bounds(sc2):
    env = parallel_env(sc2, random_targets=True)
    env.reset(seed=5)
    own = association_settings(sc2, GameConfig.from_scenario(sc2))
    game = env.game
    got = association_settings(game.scenario, game.state.config)
    assert (got.speed_min, got.speed_max) == (own.speed_min, own.speed_max)
    drawn = [t.speed for t in game.scenario.targets]
    assert (min(drawn), max(drawn)) != (own.speed_min, own.speed_max)


def test_reset_option_and_default(sc2):
    plain = parallel_env(sc2)
    plain.reset(seed=2)
    assert plain.game.scenario.targets == sc2.targets
    plain.reset(seed=2, options={"random_targets": True})
    assert plain.game.scenario.targets != sc2.targets
    drawn = parallel_env(sc2, random_targets=True)
    drawn.reset(seed=2, options={"random_targets": False})
    assert drawn.game.scenario.targets == sc2.targets
    # the default env is the scenario's game: the paper policy replays simulate
    assert rollout(parallel_env(sc2), PaperPolicyAgent()).result.events == (
        mpsensor.simulate(sc2).events
    )
    with pytest.raises(InvalidArgumentError, match="random_targets: must be True or False"):
        parallel_env(sc2, random_targets="yes")
    with pytest.raises(InvalidArgumentError, match="random_targets"):
        plain.reset(seed=0, options={"random_targets": 1})


def test_motion_models_keep_their_parameters_and_speed_ranges(sc2):
    """A manoeuvring target keeps its model; its speed is drawn where the game's
    range and its own meet; ranges that do not meet are an error."""
    own = ManoeuvreParams(rate=0.1, seed=3, speed_min=0.3, speed_max=0.45)
    man = dataclasses.replace(sc2.targets[0], motion="manoeuvre", motion_params=own, speed=0.41)
    sc = dataclasses.replace(sc2, targets=(man, sc2.targets[1]))
    config = GameConfig.from_scenario(sc)  # the game's range: [0.41, 0.4998]
    game = association_settings(sc, config)
    lo, hi = game.speed_min, game.speed_max
    for seed in range(50):
        t = draw_targets(sc, config, targets_rng(seed)).targets[0]
        assert t.motion == "manoeuvre" and t.motion_params == own
        assert lo <= t.speed <= 0.45 < hi and lo > 0.3
    slow = dataclasses.replace(config, target_speed_min=0.1, target_speed_max=0.2)
    with pytest.raises(InvalidArgumentError, match="target 1's motion speed range"):
        draw_targets(sc, slow, targets_rng(0))
