r"""The random game of one parameter set of a sweep (:func:`make_game`).

Here, not in :mod:`mpsensor.scenario`: :mod:`mpsensor.bounds` (a layer
above) lays the sensors out.  Common random numbers: the targets of a game
depend only on its ``seed`` (and ``M``, ``L``, speeds), not on ``N``, so
games that differ only in ``N`` face the same targets (the pairs of the
McNemar test of the report).

- **Sensors** (:func:`sensor_layout`; stream ``default_rng([seed, 2])``):
  by the :class:`~mpsensor.sweep.SensorLayout`; every sensor is a mobile
  point robot with ``v_max = v_pursuer_max``, ``omega_max``, heading towards
  the centre of S.
- **Targets** (:func:`random_targets`; stream ``default_rng([seed, 1])``):
  target ``j`` enters at ``t0 = j * target_interval``, speed uniform in
  ``[v_target_min, v_target_max]``, moving by the game's ``target_motion``
  (any registered model; its parameters the game's ``motion_options`` over
  the model's defaults, e.g. ``"manoeuvre"``'s
  :class:`~mpsensor.scenario.manoeuvre.ManoeuvreParams`; a model with a
  ``seed`` field gets the path seed ``SeedSequence([seed, 3, j])``:
  :func:`mpsensor.sweep.motion_options.target_params`).
  With ``target_prior = "full"`` (the paper's prior) its entry point is
  uniform on the whole perimeter (arc length uniform in ``[0, 4L)``,
  counter-clockwise from the origin; corners included) and its heading the
  inward normal of that side plus a uniform offset in ``(-pi/2, pi/2)``;
  with ``"restricted"`` (the earlier studies) a uniform side, a uniform
  point within ``[0.05 L, 0.95 L]`` along it, and an offset in
  ``(-heading_spread, heading_spread)``.  The targets do not depend on the
  layout, the motion or its options, the detection model or reuse: the arms
  of a study meet the same targets.
- **Total coverage** (:func:`layout_coverage`): :math:`P_S^2` of the sensors'
  initial layout, App. C's total-coverage configuration :math:`\mathcal
  X_0^*` having :math:`P_S^2 = 1`; with targets that stay in S it makes a
  game in scope (the record's ``premise``: App. C's setting approximated,
  not its premise).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from mpsensor._validation import check_choice, check_instance, fail
from mpsensor.bounds import (
    boundary_configuration,
    concentric_configuration,
    total_coverage_count,
)
from mpsensor.coverage import LIMIT, CoverageSettings, track_coverage
from mpsensor.geometry import INWARD_HEADINGS, SQUARE_SIDES
from mpsensor.scenario import Scenario, Sensor, Target, Workspace
from mpsensor.scenario.motion import motion_class, motion_key
from mpsensor.sweep.motion_options import target_params
from mpsensor.sweep.params import GameParams
from mpsensor.sweep.spec import SensorLayout, TargetPrior

__all__ = [
    "LayoutCoverage",
    "TargetSpec",
    "draw_key",
    "layout_coverage",
    "make_game",
    "random_targets",
    "sensor_layout",
    "spread_configuration",
]

#: The sides of S as a target's side is drawn (0..3, counter-clockwise from
#: the origin).  Part of every game's random stream: changing it changes
#: the games.
_DRAWN_SIDES = ("bottom", "right", "top", "left")

#: Discretisation of the perimeter used to screen a layout's P_S^2, as a
#: fraction of L (the value is exact for that discretisation of eq. 3.10).
_SCREEN_STEP = 1e-3
#: P_S^2 within this of 1 counts as total coverage.
COVERAGE_TOL = 1e-9


class TargetSpec(NamedTuple):
    """One target of a game before it becomes a :class:`~mpsensor.scenario.Target`.

    Attributes
    ----------
    entry_point : tuple of float
        On the boundary of S, m.
    heading : float
        rad.
    speed : float
        m/s.
    t0 : float
        s.
    """

    entry_point: tuple[float, float]
    heading: float
    speed: float
    t0: float


def _entry_point(side: str, along: float, length: float) -> tuple[float, float]:
    """The point at ``along`` m from the start of ``side`` (counter-clockwise)."""
    return {
        "bottom": (along, 0.0),
        "right": (length, along),
        "top": (length - along, length),
        "left": (0.0, length - along),
    }[side]


def _target(spec: TargetSpec, motion: str, params: GameParams, j: int) -> Target:
    """Target ``j`` of a game: its draw, the game's motion and options (the path
    seed of a model with one from ``SeedSequence([seed, 3, j])``)."""
    return Target(
        entry_point=(float(spec.entry_point[0]), float(spec.entry_point[1])),
        heading=float(spec.heading),
        speed=float(spec.speed),
        t0=float(spec.t0),
        motion=motion,
        motion_params=target_params(motion, params.motion_options, int(params.seed), j),
    )


def random_targets(params: GameParams) -> list[TargetSpec]:
    """The seeded random targets of a game (module docstring).

    Parameters
    ----------
    params : GameParams
        One element of :meth:`mpsensor.sweep.SweepSpec.games`.

    Returns
    -------
    list of TargetSpec
        ``M`` targets; they depend on ``seed``, ``M``, ``L``, the speeds,
        ``target_prior``, ``heading_spread`` and ``target_interval`` only
        (:func:`draw_key`).
    """
    side = float(params.side)
    m, seed = int(params.n_targets), int(params.seed)
    v_lo, v_hi = float(params.v_target_min), float(params.v_target_max)
    t_rng = np.random.default_rng([seed, 1])
    if params.target_prior == TargetPrior.FULL:
        arc = t_rng.uniform(0.0, 4.0 * side, size=m)
        sides = np.minimum(arc // side, 3).astype(int)
        along = arc - sides * side
        offsets = t_rng.uniform(-1.0, 1.0, size=m) * (math.pi / 2)
    else:
        sides = t_rng.integers(0, 4, size=m)
        along = t_rng.uniform(0.05 * side, 0.95 * side, size=m)
        offsets = t_rng.uniform(-1.0, 1.0, size=m) * float(params.heading_spread)
    speeds = t_rng.uniform(v_lo, v_hi, size=m)
    out = []
    for j in range(m):
        name = _DRAWN_SIDES[int(sides[j])]
        out.append(
            TargetSpec(
                entry_point=_entry_point(name, float(along[j]), side),
                heading=INWARD_HEADINGS[SQUARE_SIDES.index(name)] + float(offsets[j]),
                speed=float(speeds[j]),
                t0=j * float(params.target_interval),
            )
        )
    return out


def sensor_layout(params: GameParams) -> tuple[np.ndarray, np.ndarray]:
    """Where the sensors of a game start (module docstring).

    Parameters
    ----------
    params : GameParams
        One element of :meth:`mpsensor.sweep.SweepSpec.games`.

    Returns
    -------
    positions : ndarray, shape (N, 2)
        m.
    deterministic : ndarray of bool, shape (N,)
        Which sensors do not depend on the seed (the boundary ring, the
        rings of the concentric packing); :func:`layout_coverage` screens
        these (adding sensors never lowers :math:`P_S^2`).
    """
    side, radius = float(params.side), float(params.radius)
    n, seed = int(params.n_sensors), int(params.seed)
    layout = check_choice("layout", params.layout, SensorLayout)
    tcc = total_coverage_count(side, radius)
    if n < tcc:
        pos = boundary_configuration(side, radius, n, layout="paper")
        return pos, np.ones(n, dtype=bool)
    if layout is SensorLayout.THEOREM:
        return concentric_configuration(side, radius, n), np.ones(n, dtype=bool)
    if layout is SensorLayout.SPREAD:
        return spread_configuration(side, radius, n), np.ones(n, dtype=bool)
    ring = boundary_configuration(side, radius, layout="sides")
    s_rng = np.random.default_rng([seed, 2])
    pos = np.vstack([ring, s_rng.uniform(0.0, side, size=(n - tcc, 2))])
    return pos, np.arange(n) < tcc


def spread_configuration(side: float, radius: float, n_sensors: int) -> np.ndarray:
    r"""App. C's concentric packing with no two sensors on one spot
    (``layout = "spread"``, :class:`~mpsensor.sweep.SensorLayout`).

    :func:`mpsensor.bounds.concentric_configuration`, except that the
    :math:`e` sensors it stacks on the centre of S (where no further ring
    fits) lie equally spaced on the circle of radius :math:`\min(r, L/4)`
    about the centre, sensor :math:`j` at angle :math:`\pi/4 + 2\pi j/e`
    (:math:`e = 1`: the centre itself).

    Parameters
    ----------
    side, radius : float
        m.
    n_sensors : int
        ``>= total_coverage_count(side, radius)``.

    Returns
    -------
    ndarray, shape (n_sensors, 2)
        m.

    Examples
    --------
    >>> p = spread_configuration(10.0, 5.0, 8)
    >>> len({(round(x, 9), round(y, 9)) for x, y in p}) == len(p)
    True
    """
    pos = concentric_configuration(side, radius, n_sensors)
    centre = np.array([side / 2.0, side / 2.0])
    stacked = np.flatnonzero(np.all(np.abs(pos - centre) <= 1e-12 * side, axis=1))
    if len(stacked) > 1:
        rho = min(radius, side / 4.0)
        angles = math.pi / 4 + 2.0 * math.pi * np.arange(len(stacked)) / len(stacked)
        pos = pos.copy()
        pos[stacked] = centre + rho * np.column_stack([np.cos(angles), np.sin(angles)])
    return pos


def draw_key(params: GameParams) -> tuple:
    """What the targets of a game depend on (:func:`random_targets`): games
    with one key meet the same targets (one draw, for the effective sample
    size of the report)."""
    spread = None if params.target_prior == TargetPrior.FULL else params.heading_spread
    return (
        int(params.seed),
        int(params.n_targets),
        float(params.side),
        float(params.v_target_min),
        float(params.v_target_max),
        str(params.target_prior),
        spread,
        float(params.target_interval),
    )


class LayoutCoverage(NamedTuple):
    """:math:`P_S^2` of a layout (App. C's total coverage :math:`P_S^2(\\mathcal X_0^*) = 1`).

    Attributes
    ----------
    p_s2 : float
        :math:`P_S^2` of the deterministic part of the layout (a lower bound
        of the whole layout's): the :math:`\\delta b \\to 0` limit when that
        is 1 within :data:`COVERAGE_TOL`, else the value at
        :math:`\\delta b = 10^{-3} L` (exact for that discretisation of
        3.10); track model ``"paper"``, geometry ``"chord"`` (a disk
        counts only where the chord inside S meets it).
    total : bool
        Whether the layout is totally 2-covering (``p_s2 >= 1 - COVERAGE_TOL``).
    """

    p_s2: float
    total: bool


@functools.lru_cache(maxsize=256)
def _coverage(
    side: float, radius: float, points: tuple[tuple[float, float], ...]
) -> LayoutCoverage:
    pos = np.array(points, dtype=float).reshape(-1, 2)
    if len(pos) < 2:
        return LayoutCoverage(0.0, False)
    step = side * _SCREEN_STEP
    value = track_coverage(pos, radius, side, 2, coverage=CoverageSettings(step, geometry="chord"))
    if value >= 1.0 - COVERAGE_TOL:
        value = track_coverage(
            pos, radius, side, 2, coverage=CoverageSettings(LIMIT, geometry="chord")
        )
    return LayoutCoverage(float(value), bool(value >= 1.0 - COVERAGE_TOL))


def layout_coverage(params: GameParams) -> LayoutCoverage:
    """:math:`P_S^2` of a game's initial layout: is it App. C's total-coverage
    configuration?  Cached per layout (a sweep has few distinct layouts).

    Parameters
    ----------
    params : GameParams
        One element of :meth:`mpsensor.sweep.SweepSpec.games`.

    Returns
    -------
    LayoutCoverage

    Examples
    --------
    >>> from mpsensor.sweep import SweepSpec
    >>> [layout_coverage(g).total for g in SweepSpec(n_sensors=(7, 8)).games()]
    [False, True]
    """
    pos, fixed = sensor_layout(params)
    points = tuple((float(x), float(y)) for x, y in pos[fixed])
    return _coverage(float(params.side), float(params.radius), points)


def make_game(params: GameParams, targets: Sequence[TargetSpec] | None = None) -> Scenario:
    """Build the game of one parameter set (see the module docstring).

    Parameters
    ----------
    params : GameParams
        One element of :meth:`mpsensor.sweep.SweepSpec.games` (a missing
        ``target_motion`` is ``"cross"``, a missing ``layout`` ``"ring"``).
    targets : sequence of TargetSpec, optional
        The targets (default: :func:`random_targets`); the worst-case
        search (:func:`mpsensor.sweep.worst_case_search`) chooses them.

    Returns
    -------
    mpsensor.scenario.Scenario
        Named after ``params.game_id``.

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
    check_instance("params", params, GameParams)
    side, radius = float(params.side), float(params.radius)
    v_hi = float(params.v_target_max)
    v_p = float(params.v_pursuer_max)
    if not v_p > v_hi:
        fail("v_pursuer_max", f"must be > v_target_max ({v_hi!r}) (V_p,max > V_tau,max)", v_p)
    motion_class(params.target_motion, "target_motion")
    motion = motion_key(params.target_motion)
    pos, _ = sensor_layout(params)
    centre = np.array([side / 2, side / 2])
    sensors = [
        Sensor(
            position=(float(p[0]), float(p[1])),
            radius=radius,
            heading=float(math.atan2(centre[1] - p[1], centre[0] - p[0])),
            v_max=v_p,
            omega_max=float(params.omega_max),
        )
        for p in pos
    ]
    chosen = random_targets(params) if targets is None else list(targets)
    return Scenario(
        workspace=Workspace(side),
        sensors=tuple(sensors),
        targets=tuple(_target(t, motion, params, j) for j, t in enumerate(chosen)),
        k=int(params.k),
        name=str(params.game_id),
    )
