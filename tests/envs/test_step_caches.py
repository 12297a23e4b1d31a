"""The exact caches of the environment step (issue 22): the same numbers as without them.

The caches of the agents' waypoint paths (the padded free space of a
decomposition, the cells' centroid lists, the integrated reference step, the
unwrap of a reference's headings) are keyed
on their exact inputs; each is checked against the computation it replaces,
and a seeded two-team rollout with random actions is replayed with all of
them switched off.
"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest
import shapely

import mpsensor.channel.waypoints as waypoints_module
import mpsensor.sim.agents as agents_module
from mpsensor.control import trajectory_from_waypoints
from mpsensor.control.unicycle import _unwrap
from mpsensor.decomposition import decompose
from mpsensor.scenario import Obstacle, Platform, Workspace


def test_unwrap_is_numpy_unwrap_bit_for_bit():
    rng = np.random.default_rng(3)
    specials = (-0.0, 0.0, np.pi, -np.pi, 2 * np.pi, np.nan, np.pi - 1e-15)
    for _ in range(3000):
        n = int(rng.integers(0, 7))
        x = rng.normal(0.0, float(rng.choice([0.1, 1.0, 3.0, 10.0])), n)
        for k in range(n):
            if rng.random() < 0.2:
                x[k] = specials[int(rng.integers(len(specials)))]
        assert _unwrap(x).tobytes() == np.unwrap(x).tobytes(), x
    # the fast path does not touch its input
    x = np.array([0.5, -0.0, 0.25])
    _unwrap(x)
    assert np.signbit(x[1])


def _decomposition():
    ws = Workspace(10.0, [Obstacle([[4, 4], [6, 4], [6, 6], [4, 6]])])
    return decompose(ws, Platform.square(0.5), 0.5)


def test_padded_free_space_is_the_buffer_once():
    dec = _decomposition()
    free = waypoints_module._padded_free_space(dec)
    fresh = dec.free_space.buffer(1e-9 * max(1.0, dec.configuration_space.length))
    assert shapely.equals_exact(free, fresh, tolerance=0.0)
    assert waypoints_module._padded_free_space(dec) is free


def test_centroid_lists_are_the_plain_values():
    import mpsensor.channel.pursuit as pursuit_module

    dec = _decomposition()
    assert pursuit_module._centroid_lists(dec) == tuple(dec.centroids.T.tolist())
    assert pursuit_module._centroid_lists(dec) is pursuit_module._centroid_lists(dec)


def test_integrated_step_is_cached_exactly():
    ref = trajectory_from_waypoints([[1.0, 1.0], [5.0, 1.0], [5.0, 4.0]], 1.0, 2.0, dt=0.05)
    other = trajectory_from_waypoints([[1.0, 1.0], [1.0, 5.0]], 1.0, 2.0, dt=0.05)
    s = np.array([1.0, 1.0, 0.0])
    want, dist = ref.integrate(s, 0.0, 1.234)
    agents_module._INTEGRATED.clear()
    for _ in range(2):
        got, d = agents_module.integrate_reference(s, ref, 0.0, 1.234)
        assert got.tobytes() == want.tobytes() and d == dist
        got[0] = -99.0  # the caller's copy: the cache keeps its own
    # the same state and times on another reference: its own answer
    got, _ = agents_module.integrate_reference(s, other, 0.0, 1.234)
    assert got.tobytes() == other.integrate(s, 0.0, 1.234)[0].tobytes()
    # nothing moves: the state itself, not cached
    same, d = agents_module.integrate_reference(s, ref, 2.0, 1.0)
    assert same is s and d == 0.0


def _rollout(seed: int, steps: int) -> str:
    from conftest import ROOT

    from mpsensor.envs import parallel_env

    env = parallel_env(ROOT / "problems" / "scenario2.toml", evaders="agents")
    env.reset(seed=seed)
    for k, a in enumerate(env.possible_agents):
        env.action_space(a).seed(seed + k)
    digest = hashlib.sha256()
    for _ in range(steps):
        if not env.agents:
            env.reset(seed=seed + 1)
        obs, rew, term, trunc, _ = env.step({a: env.action_space(a).sample() for a in env.agents})
        for a in sorted(obs):
            o = obs[a]
            for k in sorted(o) if isinstance(o, dict) else [None]:
                digest.update(np.asarray(o if k is None else o[k]).tobytes())
        digest.update(repr(sorted(rew.items())).encode())
        digest.update(repr(sorted(term.items()) + sorted(trunc.items())).encode())
    events = [(e.kind, e.time, e.sensor, e.target, e.position) for e in env.game.state.events]
    digest.update(repr(events).encode())
    return digest.hexdigest()


class _NoStore(dict):
    def __setitem__(self, key, value):
        pass


def test_two_team_rollout_is_the_same_without_the_caches(monkeypatch):
    pytest.importorskip("pettingzoo")
    with_caches = _rollout(5, 60)
    monkeypatch.setattr(agents_module, "_INTEGRATED", _NoStore())

    def padded(dec):
        free = dec.free_space.buffer(1e-9 * max(1.0, dec.configuration_space.length))
        shapely.prepare(free)
        return free

    monkeypatch.setattr(waypoints_module, "_padded_free_space", padded)
    import mpsensor.control.unicycle as unicycle_module

    monkeypatch.setattr(unicycle_module, "_unwrap", np.unwrap)
    import mpsensor.channel.pursuit as pursuit_module

    monkeypatch.setattr(pursuit_module, "_centroid_lists", lambda dec: dec.centroids.T.tolist())
    assert _rollout(5, 60) == with_caches
