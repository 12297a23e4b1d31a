"""Planning and control together: an A* channel tracked by the unicycle MPC
inside the convex cells of the channel (safe corridor) never leaves C_free."""

from __future__ import annotations

import numpy as np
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
