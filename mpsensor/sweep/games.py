r"""The random game of one parameter set of a sweep (:func:`make_game`).

It lives in :mod:`mpsensor.sweep`, not in :mod:`mpsensor.scenario`: the
sensors are laid out by :func:`mpsensor.bounds.boundary_configuration` and
:func:`mpsensor.bounds.total_coverage_count`, a layer above the scenario
records.

Common random numbers: the targets of a game depend only on its ``seed``
(and ``M``, ``L``, speeds), not on ``N``, so games that differ only in ``N``
face the same targets.

- **Sensors** (stream ``default_rng([seed, 2])``): with ``N`` smaller than
  :func:`~mpsensor.bounds.total_coverage_count` the ``"paper"`` boundary ring
  of :func:`~mpsensor.bounds.boundary_configuration` (``N`` centres equally
  spaced along the perimeter, deterministic); otherwise the provable
  ``"sides"`` ring (total 2-coverage, erratum B2) plus ``N -
  total_coverage_count`` sensors uniform in S.  Every sensor is a mobile
  point robot with ``v_max = v_pursuer_max``, ``omega_max``, heading towards
  the centre of S.
- **Targets** (stream ``default_rng([seed, 1])``): target ``j`` enters at
  ``t0 = j * target_interval`` at a uniform point of a uniform side (within
  ``[0.05 L, 0.95 L]`` along it, away from the corners), heading the inward
  normal plus a uniform offset in ``(-heading_spread, heading_spread)``,
  speed uniform in ``[v_target_min, v_target_max]``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from mpsensor._validation import fail
from mpsensor.bounds import boundary_configuration, total_coverage_count
from mpsensor.geometry import INWARD_HEADINGS, SQUARE_SIDES
from mpsensor.scenario import Scenario, Sensor, Target, Workspace

__all__ = ["make_game"]

#: The sides of S as a target's side is drawn (0..3, counter-clockwise from
#: the origin).  Part of every game's random stream: changing it changes
#: the games.
_DRAWN_SIDES = ("bottom", "right", "top", "left")


def _entry_point(side: str, along: float, length: float) -> tuple[float, float]:
    """The point at ``along`` m from the start of ``side`` (counter-clockwise)."""
    return {
        "bottom": (along, 0.0),
        "right": (length, along),
        "top": (length - along, length),
        "left": (0.0, length - along),
    }[side]


def make_game(params: Mapping[str, Any]) -> Scenario:
    """Build the random game of one parameter set (see the module docstring).

    Parameters
    ----------
    params : mapping
        One element of :meth:`mpsensor.sweep.SweepSpec.games`.

    Returns
    -------
    mpsensor.scenario.Scenario
        Named after ``params["game_id"]``.

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        For impossible parameters (``v_pursuer_max <= v_target_max``; a
        :class:`~mpsensor.errors.ScenarioError` for a bad scenario).

    Examples
    --------
    >>> from mpsensor.sweep import SweepSpec
    >>> game = make_game(SweepSpec(n_sensors=(4,), n_targets=(2,)).games()[0])
    >>> game.n_sensors, len(game.targets), [t.t0 for t in game.targets]
    (4, 2, [0.0, 5.0])
    """
    side, radius = float(params["side"]), float(params["radius"])
    n, m, seed = int(params["n_sensors"]), int(params["n_targets"]), int(params["seed"])
    v_lo, v_hi = float(params["v_target_min"]), float(params["v_target_max"])
    v_p = float(params["v_pursuer_max"])
    if not v_p > v_hi:
        fail("v_pursuer_max", f"must be > v_target_max ({v_hi!r}) (V_p,max > V_tau,max)", v_p)
    t_rng = np.random.default_rng([seed, 1])
    s_rng = np.random.default_rng([seed, 2])
    tcc = total_coverage_count(side, radius)
    if n < tcc:
        pos = boundary_configuration(side, radius, n, layout="paper")
    else:
        ring = boundary_configuration(side, radius, layout="sides")
        pos = np.vstack([ring, s_rng.uniform(0.0, side, size=(n - tcc, 2))])
    centre = np.array([side / 2, side / 2])
    sensors = [
        Sensor(
            position=(float(p[0]), float(p[1])),
            radius=radius,
            heading=float(math.atan2(centre[1] - p[1], centre[0] - p[0])),
            v_max=v_p,
            omega_max=float(params["omega_max"]),
        )
        for p in pos
    ]
    sides = t_rng.integers(0, 4, size=m)
    along = t_rng.uniform(0.05 * side, 0.95 * side, size=m)
    offsets = t_rng.uniform(-1.0, 1.0, size=m) * float(params["heading_spread"])
    speeds = t_rng.uniform(v_lo, v_hi, size=m)
    targets = []
    for j in range(m):
        name = _DRAWN_SIDES[int(sides[j])]
        targets.append(
            Target(
                entry_point=_entry_point(name, float(along[j]), side),
                heading=INWARD_HEADINGS[SQUARE_SIDES.index(name)] + float(offsets[j]),
                speed=float(speeds[j]),
                t0=j * float(params["target_interval"]),
            )
        )
    return Scenario(
        workspace=Workspace(side),
        sensors=tuple(sensors),
        targets=tuple(targets),
        k=int(params["k"]),
        name=str(params.get("game_id", "")),
    )
