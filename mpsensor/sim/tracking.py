r"""The tracking MPC in the game loop (``[game] controller = "mpc"``).

With ``"mpc"`` every sensor that follows a reference is driven by a
:class:`mpsensor.control.UnicycleMPC` of its own limits: the MPC is solved
every ``control_steps`` game steps (its step ``dt_mpc = control_steps *
dt``) and whenever the sensor's plan changes, from the sensor's true state,
and its first control is held until the next solve; the game integrates the
unicycle (2.1) exactly with the held control
(:func:`mpsensor.control.unicycle_step`).

Corridor
    Every predicted position ``k`` must stay in a convex cell of the
    sensor's obstacle-only decomposition (:math:`\mathcal C_{free}` of its
    rotation-safe footprint): the cell holding the reference point ``k``;
    when the sensor itself is in another cell and the convex hull of the
    two cells lies in :math:`\mathcal C_{free}`, that hull (so that a sensor
    lagging behind its reference may cross the portal).  A polygon with more
    than :data:`MAX_HALFPLANES` edges loses its flattest vertices first,
    which keeps it inside the cell.  A reference point outside every cell
    leaves that step unconstrained.

Failures
    An MPC step whose solution is not used (solver failure, infeasible
    corridor, iteration limit) falls back to the controller's own fallback
    (the rest of the last good plan, then stop) and is counted in
    :class:`~mpsensor.sim.outcomes.ControlSummary`; it never ends the game.

Arrival
    Once its reference has ended, a sensor keeps tracking the final point
    until it is within :data:`ARRIVAL_TOL` times ``L`` of it (or
    :data:`SETTLE_STEPS` MPC steps have passed), then stops.
"""

from __future__ import annotations

import math
import time as _time
from collections import Counter
from typing import Any

import numpy as np
import shapely

from mpsensor.control import Reference, UnicycleMPC
from mpsensor.decomposition import CellDecomposition
from mpsensor.geometry import halfplanes
from mpsensor.scenario import GameConfig, Sensor
from mpsensor.sim.outcomes import ControlSummary

__all__ = ["ARRIVAL_TOL", "MAX_HALFPLANES", "SETTLE_STEPS", "MPCDriver"]

#: Largest number of half-planes of one corridor polygon.
MAX_HALFPLANES = 12
#: A sensor past the end of its reference stops within this fraction of L of its end.
ARRIVAL_TOL = 2e-3
#: MPC steps a sensor may take past the end of its reference to settle.
SETTLE_STEPS = 20


def _cap_vertices(vertices: np.ndarray, m: int) -> np.ndarray:
    """Drop the vertices whose triangle with their neighbours is smallest until
    at most ``m`` remain (the result lies inside the convex polygon)."""
    v = np.asarray(vertices, dtype=float)
    while len(v) > m:
        prev, nxt = np.roll(v, 1, axis=0), np.roll(v, -1, axis=0)
        a, b = v - prev, nxt - prev
        area = np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
        v = np.delete(v, int(np.argmin(area)), axis=0)
    return v


def _polygon_halfplanes(poly: Any) -> tuple[np.ndarray, np.ndarray]:
    """Outward normals (m, 2) and offsets (m,) of a convex shapely polygon, capped."""
    coords = np.asarray(poly.exterior.coords)[:-1]
    return halfplanes(_cap_vertices(coords, MAX_HALFPLANES))


class MPCDriver:
    """The tracking MPCs of one game and their statistics.

    Parameters
    ----------
    sensors : sequence of Sensor
    config : GameConfig
    side : float
        L, m.
    """

    def __init__(self, sensors: tuple[Sensor, ...], config: GameConfig, side: float) -> None:
        self.period = config.control_steps() * config.dt
        self.horizon = int(config.mpc_horizon)
        self.side = side
        self._mpc: dict[int, UnicycleMPC] = {}
        self._sensors = sensors
        self._cells: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
        self._hulls: dict[tuple[int, int, int], tuple[np.ndarray, np.ndarray] | None] = {}
        self.statuses: Counter[str] = Counter()
        self.fallbacks = 0
        self.steps = 0
        self.solve_time = 0.0
        self._err2 = 0.0
        self._err_max = 0.0
        self._n_err = 0

    def mpc(self, sensor: int) -> UnicycleMPC:
        """The MPC of a sensor (built on first use; the NLP is shared by shape)."""
        mpc = self._mpc.get(sensor)
        if mpc is None:
            spec = self._sensors[sensor]
            assert spec.omega_max is not None
            mpc = UnicycleMPC(
                spec.v_max,
                spec.omega_max,
                horizon=self.horizon,
                dt=self.period,
                corridor_halfplanes=MAX_HALFPLANES,
            )
            self._mpc[sensor] = mpc
        return mpc

    def reset(self, sensor: int) -> None:
        """A new reference: forget the warm start."""
        if sensor in self._mpc:
            self._mpc[sensor].reset()

    def _cell(self, sensor: int, dec: CellDecomposition, cell: int):
        key = (sensor, cell)
        hp = self._cells.get(key)
        if hp is None:
            hp = _polygon_halfplanes(dec.graph.nodes[cell]["polygon"])
            self._cells[key] = hp
        return hp

    def _hull(self, sensor: int, dec: CellDecomposition, a: int, b: int):
        key = (sensor, min(a, b), max(a, b))
        if key not in self._hulls:
            pa, pb = dec.graph.nodes[a]["polygon"], dec.graph.nodes[b]["polygon"]
            hull = shapely.union_all([pa, pb]).convex_hull
            excess = hull.difference(dec.free_space).area
            ok = hull.geom_type == "Polygon" and excess <= 1e-9 * self.side**2
            self._hulls[key] = _polygon_halfplanes(hull) if ok else None
        return self._hulls[key]

    def corridor(self, sensor: int, dec: CellDecomposition, state: np.ndarray, window: np.ndarray):
        """One ``(A, b)`` pair per predicted step (module docstring)."""
        cells = dec.locate(np.vstack([state[None, :2], window[1:, :2]]))
        here = int(cells[0])
        inactive = (np.zeros((1, 2)), np.array([np.inf]))
        out = []
        for c in cells[1:]:
            c = int(c)
            if c < 0:
                out.append(inactive)
            elif here >= 0 and here != c:
                hull = self._hull(sensor, dec, here, c)
                out.append(hull if hull is not None else self._cell(sensor, dec, c))
            else:
                out.append(self._cell(sensor, dec, c))
        return out

    def control(
        self,
        sensor: int,
        state: np.ndarray,
        ref: Reference,
        t_local: float,
        dec: CellDecomposition | None,
    ) -> np.ndarray:
        """Solve one MPC step for a sensor at ``state``, ``t_local`` seconds into
        its reference; returns the control ``[v, omega]`` to hold."""
        mpc = self.mpc(sensor)
        window = ref.window(t_local, self.horizon, self.period)
        corridor = None if dec is None else self.corridor(sensor, dec, state, window)
        t0 = _time.perf_counter()
        step = mpc.step(state, window, corridor)
        self.solve_time += _time.perf_counter() - t0
        self.steps += 1
        self.statuses[str(step.status)] += 1
        if not step.status.ok:
            self.fallbacks += 1
        err = float(np.hypot(*(state[:2] - ref.sample(t_local)[:2])))
        self._err2 += err * err
        self._err_max = max(self._err_max, err)
        self._n_err += 1
        return np.asarray(step.control, dtype=float)

    def arrived(self, state: np.ndarray, ref: Reference, t_local: float) -> bool:
        """Past the end of its reference: close enough to its end, or settled too long."""
        if t_local < ref.t_end:
            return False
        close = np.hypot(*(state[:2] - ref.states[-1, :2])) <= ARRIVAL_TOL * self.side
        return bool(close or t_local > ref.t_end + SETTLE_STEPS * self.period)

    def summary(self) -> ControlSummary:
        """The figures of the game so far."""
        rms = math.sqrt(self._err2 / self._n_err) if self._n_err else 0.0
        return ControlSummary(
            controller="mpc",
            steps=self.steps,
            status_counts=dict(self.statuses),
            fallbacks=self.fallbacks,
            tracking_rms=rms,
            tracking_max=self._err_max,
            solve_time=self.solve_time,
            period=self.period,
        )
