r"""Random targets for the environment: ``parallel_env(..., random_targets=True)``.

With random targets every ``reset`` plays the scenario with its ``M``
targets drawn anew, from ``numpy.random.default_rng([seed, 24])`` where
``seed`` is the game's seed (``reset(seed=s)``'s ``s``, or the one the
environment drew; ``infos[agent]["seed"]``): the same seed, the same
targets, whatever was played before.  Target ``j`` keeps its ``t0``, name,
motion model and motion parameters; it gets

- an entry point on the boundary of S, uniform along the perimeter
  (:math:`4L`), entered at ``t0``;
- a heading uniform within :data:`HEADING_SPREAD` of the inward normal of
  its side, so that it crosses S, along a straight chord of at least
  :data:`MIN_CHORD` times ``L`` (a draw that would only clip a corner is
  drawn again);
- a speed uniform in the game's :math:`[V_{\tau,\min}, V_{\tau,\max}]`
  (:func:`mpsensor.sim.network.association_settings`: ``[game]
  target_speed_min`` / ``target_speed_max``, by default the least and
  greatest speed of the scenario's own targets), within the motion model's
  own speed range when it has one (an error if the two do not meet).

The drawn scenario is validated like a file (:class:`~mpsensor.scenario.Scenario`);
a draw it refuses (an entry point in an obstacle, say) is drawn again, up to
:data:`MAX_DRAWS` times.  The network keeps the scenario's speed bounds
(the game's ``target_speed_min`` / ``target_speed_max`` are set to them),
so that a draw does not tell the tracker its targets' speeds.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from mpsensor._validation import fail
from mpsensor.errors import ScenarioError
from mpsensor.geometry import INWARD_HEADINGS, SQUARE_SIDES
from mpsensor.scenario import GameConfig, Scenario, Target
from mpsensor.sim.network import association_settings

__all__ = [
    "HEADING_SPREAD",
    "MAX_DRAWS",
    "MIN_CHORD",
    "chord",
    "draw_targets",
    "pinned_config",
    "targets_rng",
]

#: Largest angle between a drawn heading and the inward normal of its side, rad.
HEADING_SPREAD = 0.95 * math.pi / 2
#: Shortest straight crossing of S a drawn target may have, as a fraction of ``L``.
MIN_CHORD = 0.1
#: Most draws of one target before :func:`draw_targets` gives up.
MAX_DRAWS = 100
#: The second word of the targets' seed (``default_rng([seed, 24])``).
_STREAM = 24
#: The sides in perimeter order (counter-clockwise from (0, 0)).
_SIDES = ("bottom", "right", "top", "left")


def targets_rng(seed: int) -> np.random.Generator:
    """The generator of the targets of the game of seed ``seed`` (module docstring)."""
    return np.random.default_rng([int(seed), _STREAM])


def pinned_config(scenario: Scenario, config: GameConfig) -> GameConfig:
    """``config`` with the target speed bounds of ``scenario`` written in (module docstring)."""
    s = association_settings(scenario, config)
    return dataclasses.replace(config, target_speed_min=s.speed_min, target_speed_max=s.speed_max)


def _point(side_name: str, along: float, side: float) -> tuple[float, float]:
    return {
        "bottom": (along, 0.0),
        "right": (side, along),
        "top": (side - along, side),
        "left": (0.0, side - along),
    }[side_name]


def _speeds(target: Target, j: int, lo: float, hi: float) -> tuple[float, float]:
    """The speed range of target ``j``'s draw: the game's, within its motion's."""
    params = target.motion_params
    own_lo, own_hi = getattr(params, "speed_min", None), getattr(params, "speed_max", None)
    if own_lo is None or own_hi is None:
        return lo, hi
    if own_hi < lo or own_lo > hi:
        fail(
            "random_targets",
            f"needs target {j + 1}'s motion speed range [{own_lo!r}, {own_hi!r}] m/s "
            f"to meet the game's [{lo!r}, {hi!r}] m/s",
            target.name,
        )
    return max(lo, own_lo), min(hi, own_hi)


def chord(point: tuple[float, float], heading: float, side: float) -> float:
    """The length of the straight crossing of ``[0, side]^2`` from ``point`` at
    ``heading`` (m; 0 when it points out at once)."""
    out = math.inf
    for x, d in zip(point, (math.cos(heading), math.sin(heading)), strict=True):
        if d > 1e-15:
            out = min(out, (side - x) / d)
        elif d < -1e-15:
            out = min(out, -x / d)
    return max(out, 0.0)


def _draw_one(target: Target, side: float, speeds: tuple[float, float], rng) -> Target:
    lo, hi = speeds
    arc = rng.uniform(0.0, 4.0 * side)
    k = min(int(arc // side), 3)
    name = _SIDES[k]
    heading = INWARD_HEADINGS[SQUARE_SIDES.index(name)] + rng.uniform(
        -HEADING_SPREAD, HEADING_SPREAD
    )
    speed = rng.uniform(lo, hi) if hi > lo else lo
    return dataclasses.replace(
        target,
        entry_point=_point(name, arc - k * side, side),
        start=None,
        heading=math.remainder(heading, 2 * math.pi),
        speed=float(speed),
    )


def draw_targets(scenario: Scenario, config: GameConfig, rng: np.random.Generator) -> Scenario:
    """``scenario`` with its targets drawn anew (module docstring).

    Parameters
    ----------
    scenario : Scenario
        Its targets give ``M``, the ``t0`` s and the motion models.
    config : GameConfig
        The game's settings (the speed bounds).
    rng : numpy.random.Generator
        The draw's generator (:func:`targets_rng`).

    Returns
    -------
    Scenario
        Validated; the same workspace, sensors and settings.

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        When a target's motion speed range misses the game's, or
        :data:`MAX_DRAWS` draws of a target are all refused.
    """
    s = association_settings(scenario, config)
    side = scenario.side
    drawn: list[Target] = []
    for j, target in enumerate(scenario.targets):
        speeds = _speeds(target, j, s.speed_min, s.speed_max)
        for _ in range(MAX_DRAWS):
            new = _draw_one(target, side, speeds, rng)
            if chord(new.entry_point, new.heading, side) < MIN_CHORD * side:
                continue
            try:
                dataclasses.replace(scenario, targets=(*drawn, new))
            except ScenarioError:
                continue
            drawn.append(new)
            break
        else:
            fail(
                "random_targets",
                f"found no valid draw of target {j + 1} in {MAX_DRAWS} tries",
                scenario.name,
            )
    return dataclasses.replace(scenario, targets=tuple(drawn))
