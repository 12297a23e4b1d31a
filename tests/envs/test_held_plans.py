"""A held sensor re-sent to the same waypoint keeps its plan (issue 23: plans cached per goal)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from conftest import ROOT  # noqa: E402

import mpsensor.sim.state as state_module  # noqa: E402
from mpsensor.envs import parallel_env  # noqa: E402


def test_same_waypoint_is_not_replanned(monkeypatch):
    calls = []
    real = state_module.collision_safe_reference

    def counting(*args, **kwargs):
        calls.append(args[1])
        return real(*args, **kwargs)

    monkeypatch.setattr(state_module, "collision_safe_reference", counting)
    env = parallel_env(ROOT / "problems" / "scenario2.toml")
    env.reset(seed=0)
    go = {"sensor_2": {"mode": 1, "waypoint": np.array([5.0, 5.0])}}
    env.step(go)
    assert len(calls) == 1
    ref = env.game.state.sensors[1].ref
    assert ref is not None
    for _ in range(3):
        env.step(go)  # the same goal: no new plan, the same reference
    assert len(calls) == 1 and env.game.state.sensors[1].ref is ref
    env.step({"sensor_2": {"mode": 1, "waypoint": np.array([6.0, 5.0])}})
    assert len(calls) == 2 and env.game.state.sensors[1].ref is not ref
