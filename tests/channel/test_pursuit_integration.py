"""Planning and control together: an A* channel tracked by the unicycle MPC
inside the convex cells of the channel (safe corridor) never leaves C_free."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from mpsensor.channel import plan_pursuit_path
from mpsensor.control import UnicycleMPC, simulate_tracking, trajectory_from_waypoints
from mpsensor.decomposition import decompose
from mpsensor.geometry import halfplanes
from mpsensor.scenario import Obstacle, Workspace
from mpsensor.status import Status


def test_channel_tracked_inside_its_cells_stays_in_free_space():
    ws = Workspace(
        10.0,
        [
            Obstacle([[3.0, 0.0], [5.0, 0.0], [5.0, 6.0], [3.0, 6.0]]),
            Obstacle([[6.5, 4.0], [8.5, 4.0], [8.5, 10.0], [6.5, 10.0]]),
        ],
    )
    dec = decompose(ws, None, 1.0)
    path = plan_pursuit_path(dec, [1.0, 1.0], [9.0, 1.5])
    assert path.status is Status.OPTIMAL and len(path.waypoints) >= 3
    ref = trajectory_from_waypoints(path.waypoints, 1.0, 2.0, dt=0.1, v_ref=0.8)
    planes = {
        i: halfplanes(np.asarray(d["polygon"].exterior.coords)[:-1])
        for i, d in dec.graph.nodes(data=True)
    }
    rows = max(len(b) for _, b in planes.values())
    mpc = UnicycleMPC(1.0, 2.0, horizon=20, dt=0.1, corridor_halfplanes=rows)

    def corridor(t, window, state):
        # each predicted step must stay in the cell of its reference point; a
        # reference point on a portal takes the cell the robot is still in
        here = int(dec.locate(state[None, :2])[0])
        cells = dec.locate(window[1:, :2])
        out = []
        for c in cells:
            c = here if c < 0 else int(c)
            out.append(planes[c])
        return out

    res = simulate_tracking(mpc, ref, ref.states[0], corridor=corridor)
    free = dec.free_space.buffer(1e-6)
    assert all(free.covers(shapely.Point(p)) for p in res.states[:, :2])
    assert np.linalg.norm(res.states[-1, :2] - [9.0, 1.5]) < 0.2
    assert res.rms_position_error < 0.15


def test_plan_interception_takes_its_iteration_limits_as_a_record():
    from mpsensor.channel import PlanIteration, plan_interception
    from mpsensor.errors import InvalidArgumentError

    ws = Workspace(10.0, [Obstacle([[4, 4], [6, 4], [6, 6], [4, 6]])])
    dec = decompose(ws, None, 1.5)
    args = (dec, [5.0, 8.0, 0.0], 1.0, 2.0, [1.0, 3.0], [0.3, 0.0])
    full = plan_interception(*args)
    assert full.status is Status.OPTIMAL and full.iterations > 0
    assert plan_interception(*args, iteration=PlanIteration()).time == full.time
    none = plan_interception(*args, iteration=PlanIteration(max_iter=0))
    assert none.status is Status.LIMIT_REACHED and none.iterations == 0
    for kwargs, name in (({"max_iter": -1}, "max_iter"), ({"tol": 0.0}, "tol")):
        with pytest.raises(InvalidArgumentError) as info:
            PlanIteration(**kwargs)
        assert info.value.argument == name
    with pytest.raises(InvalidArgumentError) as info:
        plan_interception(*args, iteration={"max_iter": 3})
    assert info.value.argument == "iteration"
