"""The work budget: the work that values imply is estimated and bounded before it starts.

The loader's limits bound what a file says; they do not bound the work its
values imply (a ``map_cell`` of 1e-12 m asks for 1e26 cells).  So before
allocating or looping, the package estimates that work -- cells of the
area map, boundary intercepts, agent-steps, scans, crossings of S -- and
refuses an estimate above its limit with one
:class:`~mpsensor.errors.InvalidArgumentError` line naming the value, the
estimate and the limit (the CLI turns it into exit 2).

Each limit is a constant of this module times the *budget factor*, 1 by
default.  A user who means it raises every limit at once with the
environment variable :data:`ENV_VAR` (``MPSENSOR_WORK_BUDGET=10`` allows
ten times the work; a positive finite number, read at every check).  The
limits sit at least 100 times above every file in ``problems/`` and every
game of the tests (``problems/README.md``, "Work budget").
"""

from __future__ import annotations

import math
import os
from typing import Any

from mpsensor._validation import fail

__all__ = [
    "ENV_VAR",
    "MAX_AREA_PAIRS",
    "MAX_CROSSINGS",
    "MAX_INTERCEPTS",
    "MAX_MAP_CELLS",
    "MAX_SCAN_PAIRS",
    "MAX_STEP_WORK",
    "STEP_OVERHEAD",
    "budget_factor",
    "check_work",
]

#: Environment variable holding the budget factor (a positive number; default 1).
ENV_VAR = "MPSENSOR_WORK_BUDGET"

#: Most cells of a game's area map, ``ceil(side / map_cell)^2`` (16 MB of centres).
MAX_MAP_CELLS = 1_000_000

#: Most (map cell, area grid point) pairs of the ``"area"`` coverage objective:
#: its coverage matrix is cells x 2,500 booleans (100 MB).
MAX_AREA_PAIRS = 100_000_000

#: Most intercepts of the discretized boundary, ``4 side / boundary_step``
#: (about 0.5 kB of work arrays each in a placement).
MAX_INTERCEPTS = 200_000

#: Work a step costs besides its agents, in agent-steps (:data:`MAX_STEP_WORK`).
STEP_OVERHEAD = 100

#: Most work of a game's steps: steps x (:data:`STEP_OVERHEAD` + sensors +
#: targets + sensors x targets), a move of each agent and a look of each sensor
#: at each target per step.  Measured (``benchmarks/results/game.json`` and
#: ``problems/scenario2.toml`` at ``dt = 1e-3``): 0.39 ms a step of 5 sensors and
#: 2 targets, 2.3 ms a step of 50 and 10, about 3.5 us a unit; the limit is
#: about a minute of wall time, 4 times ``problems/large.toml`` (3.96e6).
MAX_STEP_WORK = 16_000_000

#: Most (scan, sensor, target) looks of the scan model: scans x sensors x targets.
MAX_SCAN_PAIRS = 16_000_000

#: Most crossings of S by the targets in a game, sum of ``speed x t_max / side``
#: (each reflection or re-entry is an event and a new track).
MAX_CROSSINGS = 10_000


def budget_factor() -> float:
    """The budget factor: :data:`ENV_VAR` if set, else 1.

    Returns
    -------
    float
        A positive finite number.

    Raises
    ------
    InvalidArgumentError
        When the variable is set to anything but a positive finite number.
    """
    text = os.environ.get(ENV_VAR)
    if text is None or not text.strip():
        return 1.0
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        fail(ENV_VAR, "must be a positive finite number (the work budget factor)", text)
    return value


def check_work(name: str, value: Any, estimate: float, limit: float, what: str) -> None:
    """Refuse ``estimate`` above ``limit`` times :func:`budget_factor`.

    Parameters
    ----------
    name : str
        The value responsible, as the user wrote it (``"game.map_cell"``).
    value : Any
        Its value (printed as ``got value``).
    estimate : float
        The work it implies, in the unit of ``what``; NaN or inf is refused.
    limit : float
        The limit at factor 1 (a constant of this module).
    what : str
        The unit, plural (``"map cells"``).

    Raises
    ------
    InvalidArgumentError
        One line: ``name: implies <estimate> <what>; must be <= <limit> ...``.

    Examples
    --------
    >>> check_work("game.map_cell", 0.5, 400, MAX_MAP_CELLS, "map cells")
    >>> check_work("game.map_cell", 1e-12, 1e26, MAX_MAP_CELLS, "map cells")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    mpsensor.errors.InvalidArgumentError: game.map_cell: implies 1e+26 map cells; must be <= ...
    """
    factor = budget_factor()
    most = limit * factor
    if not estimate <= most:  # NaN and inf are refused
        fail(
            name,
            f"implies {estimate:.3g} {what}; must be <= {most:.3g} (work budget of mpsensor "
            f"x {factor:g}; raise it with {ENV_VAR}=<factor>)",
            value,
        )
