"""The work budget: the work that values imply is estimated and bounded before it starts.

The loader's limits bound what a file says; they do not bound the work its
values imply (a ``map_cell`` of 1e-12 m asks for 1e26 cells).  So before
allocating or looping, the package estimates that work -- cells of the
area map, boundary intercepts, agent-steps, scans, crossings of S, the
re-planning of partially observed tracks, the games of a worst-case search -- and
refuses an estimate above its limit with one
:class:`~mpsensor.errors.InvalidArgumentError` line naming the value, the
estimate and the limit (the CLI turns it into exit 2).

Each limit is a constant of this module times the *budget factor*, 1 by
default.  A user who means it raises every limit at once with the
environment variable :data:`ENV_VAR` (``MPSENSOR_WORK_BUDGET=10`` allows
ten times the work; a positive finite number, read at every check).  The
time-bound limits (:data:`MAX_STEP_WORK` for a game, :data:`MAX_DE_WORK` for
differential evolution) are set so that what they allow takes at most about
30 s of CPU on the reference machine (2 cores; a fit, stated at each); the
files in ``problems/`` sit 19-29 times under the game limit except
``problems/large.toml``, 1.46 times (it is a 16.6 s game), and the placement
of ``problems/scenario2.toml`` by differential evolution with scipy's default
generations 1.02 times (``problems/README.md``, "Work budget").
"""

from __future__ import annotations

import math
import os
from typing import Any

from mpsensor._validation import fail

__all__ = [
    "ENV_VAR",
    "MAX_CROSSINGS",
    "MAX_CTARGET_PAIRS",
    "MAX_DE_WORK",
    "MAX_INTERCEPTS",
    "MAX_MAP_CELLS",
    "MAX_PLACEMENT_PAIRS",
    "MAX_SCAN_PAIRS",
    "MAX_SEARCH_WORK",
    "MAX_STEP_WORK",
    "DISK_CROSSING_WORK",
    "PARTIAL_EVENT_WORK",
    "SENSOR_PAIRS_PER_UNIT",
    "SENSOR_WEIGHT",
    "STEP_OVERHEAD",
    "TARGET_PAIR_WEIGHT",
    "TARGET_WEIGHT",
    "budget_factor",
    "check_differential_evolution",
    "check_search",
    "check_work",
    "de_work",
    "disk_crossings",
    "partial_events",
    "step_work",
]

#: Environment variable holding the budget factor (a positive number; default 1).
ENV_VAR = "MPSENSOR_WORK_BUDGET"

#: Most cells of a game's map, ``ceil(side / map_cell)^2``.  Measured
#: (``problems/scenario2.toml``, whose coverage objective is ``"area"``; the same
#: with ``"track"``): 10,000 cells 1.3 s and 412 MB, 40,000 4.1 s and 1.3 GB,
#: 1,000,000 cells no answer in 60 s and 13 GB; the files in ``problems/``: 400.
MAX_MAP_CELLS = 10_000

#: Most intercepts of the discretized boundary, ``4 side / boundary_step``.
#: Measured (``mpsensor coverage``, 3 sensors): 400,000 intercepts 0.9 s and 167 MB,
#: 2,000,000 3.3 s and 597 MB; the largest of the tests 40,000 (5x below).
MAX_INTERCEPTS = 200_000

#: Work of a game step besides its agents, in units of :data:`MAX_STEP_WORK`
#: (about 1 us of CPU each, :func:`step_work`).
STEP_OVERHEAD = 700

#: Work of a sensor in a step (its move, its plan), units.
SENSOR_WEIGHT = 24

#: Sensor pairs per unit of step work (the network's pairwise checks).
SENSOR_PAIRS_PER_UNIT = 9

#: Work of a target in a step (its track, gating), units.
TARGET_WEIGHT = 43

#: Units of step work per target pair (association is quadratic in targets).
TARGET_PAIR_WEIGHT = 1

#: Units of work of one crossing of a sensing disk's rim by a target (a
#: detection event: the tracker's update and the replanning it starts).
DISK_CROSSING_WORK = 20_000

#: Units of work of one more partially observed detection event
#: (:func:`partial_events`) per sensor: the network re-plans its free sensors
#: (detection plans over the boundary, the cell decomposition) and re-weighs
#: the silence of every open hypothesis (profile of ``k = 51``: 81 and 50 of
#: 163 s).  A fit (session 31, CPU of ``mpsensor run --no-figures`` at load
#: 3-9): 1 weight from 4 games, ``problems/large.toml`` with ``k`` = 4, 5, 10,
#: 51 (26.8, 46.0, 66.2, 80.6 s; 10, 20, 70, 217.5 events x 50 sensors) less
#: the 13.0 s of its own ``k = 3``: 27,600, 33,000, 15,200 and 6,200 units an
#: event and sensor; the largest.  The cost saturates in ``k`` (a target is
#: detected about 7 times in that game), so the term is an upper bound several
#: times over for large ``k``, and it refuses ``k = 4`` (3.7e7 units; 26.8 s).
#: Held out (``benchmarks/results/work_budget_s31.jsonl``): measured /
#: estimated 0.40-0.44 on ``scenario2.toml`` and ``avoid.toml`` with ``k = 6``,
#: 0.73 on ``large.toml``'s first 5 targets with ``k = 8``, but **1.30** on
#: ``large.toml`` with ``k = 6`` and ``t_max = 15000`` s (77.7 s of CPU at load
#: 12-13, which inflates CPU time: ``large.toml`` itself took 13.0-20.4 s).
PARTIAL_EVENT_WORK = 33_000


def step_work(n_sensors: int, n_targets: int) -> int:
    """Units of work of one game step (:data:`MAX_STEP_WORK`), about 1 us each.

    ``STEP_OVERHEAD + SENSOR_WEIGHT n + n^2 / SENSOR_PAIRS_PER_UNIT +
    TARGET_WEIGHT m + TARGET_PAIR_WEIGHT m^2`` for ``n`` sensors and ``m``
    targets; the detection events are counted apart (:func:`disk_crossings`).

    Examples
    --------
    >>> step_work(5, 2), step_work(50, 10), step_work(5, 1000)
    (913, 2708, 1043823)
    """
    n, m = n_sensors, n_targets
    pairs = -(-(n * n) // SENSOR_PAIRS_PER_UNIT)
    return (
        STEP_OVERHEAD + SENSOR_WEIGHT * n + pairs + TARGET_WEIGHT * m + TARGET_PAIR_WEIGHT * m * m
    )


def disk_crossings(speeds: Any, radii: Any, t_max: float, side: float) -> float:
    """Expected crossings of the sensing disks' rims by the targets in a game.

    A straight path of length ``l`` in a square of area ``A`` crosses a circle
    of radius ``r`` inside it ``4 l r / A`` times on average (Cauchy-Crofton),
    so ``sum(speeds) x t_max x 4 sum(radii) / side^2``.

    Examples
    --------
    >>> disk_crossings([0.5, 0.5], [1.0] * 5, 10.0, 10.0)
    2.0
    """
    return float(sum(speeds)) * t_max * 4.0 * float(sum(radii)) / side**2


def partial_events(crossings: float, n_targets: int, k: int, k_partial: int) -> float:
    """Expected detection events that leave a track partially observed a second time or more.

    A target's detections from its ``k_partial``-th to its ``(k - 1)``-th
    each leave its track partially observed; the first of them is in the
    cost of a step (the fit of :func:`step_work` had ``k = k_partial + 1``),
    the others are counted here, and a game has at most ``crossings``
    detection events (:func:`disk_crossings`):
    ``min(crossings, m x max(0, k - k_partial - 1))``.

    Examples
    --------
    >>> partial_events(217.5, 10, 3, 2), partial_events(217.5, 10, 10, 2)
    (0.0, 70.0)
    >>> partial_events(217.5, 10, 51, 2)
    217.5
    """
    most = n_targets * max(0, int(k) - int(k_partial) - 1)  # an int: k may be beyond a float
    return float(crossings) if most > crossings else float(most)


#: Most (intercept, sensor) pairs of a placement, ``4 side / boundary_step x N``:
#: its objective and gradient are evaluated at every pair, many times.  Measured
#: (``mpsensor place``, 3 sensors in a 10 m square): 800 intercepts 2.5 s, 8,000
#: 27-39 s and 279 MB, 40,000 no answer in 60 s and 950 MB.  The limit is 10
#: times the largest of the tests (10,000), 5 times ``problems/large.toml`` (20,000).
MAX_PLACEMENT_PAIRS = 100_000

#: Most work of a game: steps x :func:`step_work` + :data:`DISK_CROSSING_WORK`
#: x :func:`disk_crossings`, in units of about 1 us of CPU: 30 s, half of 60.
#: A fit (session 30; CPU seconds of ``mpsensor run --no-figures`` on crowds in
#: Scenario 2's square without obstacles, the cost of a step from two horizons
#: of the same game, 5 and 10 or 20 s): the 5 weights of :func:`step_work` from 5
#: games (5 sensors and 2, 30 or 300 targets; 100 or 300 mobile sensors and 2
#: targets), the crossing weight the largest residual per event of 13 games; an
#: upper bound on all 13 (measured / estimated 0.27-1.0) and on 4 held-out
#: games of another seed and sizes (70 sensors and 40 targets, 150 and 20, 10
#: and 150, ``problems/large.toml``: 0.24-0.77).  ``problems/large.toml``
#: (2.06e7 units; 16.6 s of CPU measured) is the largest game of the package,
#: 1.46 times under the limit; the other files in problems/ 19-29 times.  The
#: crowd of 5 sensors and 1,000 targets for 20 s of session 29's campaign (no
#: answer in 60 s): 4.5e8 units, refused.
MAX_STEP_WORK = 30_000_000

#: Most (scan, sensor, target) looks of the scan model: scans x sensors x targets.
#: Measured (``tests/data/good_minimal.toml``, 3 sensors and 1 target, ``t_max =
#: 60`` s, ``dt = 0.05`` s): ``scan_interval = 0.01`` s (18,000 looks) 1.0 s of
#: wall time, ``0.001`` s (180,000 looks) 45 s.  The largest of the tests: 1,330.
MAX_SCAN_PAIRS = 100_000

#: Most crossings of S by the targets in a game, sum of ``speed x t_max / side``
#: (each reflection or re-entry is an event and a new track).
MAX_CROSSINGS = 10_000


#: Most pairs of hypothesized tracks in one cell decomposition, ``tracks^2``
#: (their C-targets are overlaid with each other).  Measured (``mpsensor decompose
#: problems/scenario1.toml`` with 25 / 50 / 100 targets' tracks, load ~12): 2.4 /
#: 4.7 / 17.9 s wall, 1,000 tracks no answer in 60 s.  A game decomposes only its
#: partially observed tracks (a few); the files in problems/ at most 10 targets.
MAX_CTARGET_PAIRS = 10_000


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
        try:
            shown = f"{estimate:.3g}"
        except OverflowError:  # an int beyond a float (k = 10**400 squared)
            shown = f"~1e{len(str(abs(int(estimate)))) - 1}"
        fail(
            name,
            f"implies {shown} {what}; must be <= {most:.3g} (work budget of mpsensor "
            f"x {factor:g}; raise it with {ENV_VAR}=<factor>)",
            value,
        )


#: Most work of a differential-evolution placement, in units of :func:`de_work`
#: (a member evaluation of the exact objective and its constraint costs about
#: ``intercepts x sqrt(N)`` units).  A fit (session 30, in-process wall time of
#: :func:`~mpsensor.placement.solve_placement` with a few generations): 0.28-0.61 us
#: a unit over 12 problems (N = 3-50, 400-1,600 intercepts, with obstacles); the
#: constant is the largest of 6 of them (0.613 us, N = 50 and 400 intercepts), the
#: other 6 all below it.  So the limit allows about 34 s at most: at its edge,
#: ``mpsensor place problems/large.toml --method differential_evolution
#: --maxiter 11`` (5.1e7 units) took 14.2 s of CPU, and ``--maxiter 12`` is
#: refused; ``mpsensor place problems/scenario2.toml --method
#: differential_evolution`` (scipy's 200 generations x 150 members, 5.4e7 units)
#: took 16.7 s and is allowed, 1.02 times under the limit.
MAX_DE_WORK = 55_000_000


def de_work(n_sensors: int, intercepts: int, maxiter: int, population: int) -> float:
    """Units of work of a differential evolution (:data:`MAX_DE_WORK`).

    ``(maxiter + 1) x population x intercepts x sqrt(n_sensors)``: scipy
    evaluates the initial population and then every member in each of at most
    ``maxiter`` generations; one evaluation of the exact objective sweeps the
    ``intercepts`` boundary points over the sensors (``sqrt(N)``: measured,
    the cost grows more slowly than N).

    Examples
    --------
    >>> de_work(5, 800, 200, 150) == 201 * 150 * 800 * math.sqrt(5)
    True
    """
    return (maxiter + 1) * population * intercepts * math.sqrt(n_sensors)


def check_differential_evolution(n_sensors: int, intercepts: int, options: dict[str, Any]) -> None:
    """Refuse a differential evolution whose :func:`de_work` exceeds the budget.

    Parameters
    ----------
    n_sensors : int
        Sensors placed (2 N parameters).
    intercepts : int
        Boundary intercepts of the exact objective, ``4 side / boundary_step``.
    options : dict
        The keyword arguments of :func:`scipy.optimize.differential_evolution`
        (``maxiter``, ``popsize``, ``init``; the defaults of mpsensor: 200, 15).

    Raises
    ------
    InvalidArgumentError
        One line naming ``maxiter``, the estimate, the limit and the ways out.
    """
    maxiter, popsize = options.get("maxiter", 200), options.get("popsize", 15)
    init = options.get("init")
    try:
        if init is not None and not isinstance(init, str):
            population = len(init)  # an array of members
        else:
            population = max(5, int(popsize) * 2 * n_sensors)  # scipy's rule
        estimate = de_work(n_sensors, intercepts, int(maxiter), population)
    except (TypeError, ValueError, OverflowError):
        return  # not numbers: scipy says why
    check_work(
        "maxiter",
        maxiter,
        estimate,
        MAX_DE_WORK,
        f"units of differential-evolution work ((maxiter + 1) x {population:,} members x "
        f"{intercepts:,} intercepts x sqrt({n_sensors}) sensors); ask for fewer generations "
        "(place --maxiter, options maxiter), a smaller popsize, a coarser boundary_step "
        "or another method",
    )


#: Most work of a worst-case search (:func:`mpsensor.sweep.worst_case_search`):
#: its games (``(maxiter + 1) x max(5, popsize x D) x seeds``, and the replay of
#: the best) x the work of one of its games, the game estimate of
#: :data:`MAX_STEP_WORK` (units of about 1 us; its targets at the top speed).
#: A search is a batch job, so the limit is not 30 s: 1e10 units is 2.8 h by
#: the nominal 1 us, but the game estimate is an upper bound 5-12 times over
#: the short games of a search (``benchmarks/work_budget.py search``, one
#: seed, 1 generation of popsize 8, load 10-13: two cells of
#: ``problems/sweeps/arms.toml``, 49 games, 0.094 and 0.084 us of CPU a unit;
#: the 3-target cell of ``default.toml``, 145 games, 0.189 us), so about
#: 14-32 min of CPU.  The default search (``maxiter`` 14, ``popsize`` 8, 3
#: seeds) of every cell of ``problems/sweeps/*.toml`` is allowed: the arms benchmark's 4 cells
#: 7.3e8-1.6e9 units (6.4-13.7x under), the largest cell of ``arms.toml``
#: 2.6e9 (3.9x), ``smoke.toml``'s 2-target cells 5.2e9 (1.9x),
#: ``default.toml``'s 3-target cells 6.6e9 (3,241 games, 1.5x).
MAX_SEARCH_WORK = 10_000_000_000


def check_search(games: int, game_work: float, maxiter: int) -> None:
    """Refuse a worst-case search of ``games x game_work`` above :data:`MAX_SEARCH_WORK`.

    Parameters
    ----------
    games : int
        Games the search plays (every generation of every optimiser seed).
    game_work : float
        Units of work of one of its games (:data:`MAX_STEP_WORK`).
    maxiter : int
        The search's generations (the value named).

    Raises
    ------
    InvalidArgumentError
        One line naming ``maxiter``, the estimate, the limit, ``popsize`` and
        :data:`ENV_VAR`.

    Examples
    --------
    >>> check_search(1081, 8.6e5, 14)
    >>> check_search(10**6, 8.6e5, 10_000)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    mpsensor.errors.InvalidArgumentError: maxiter: implies 8.6e+11 units of search work ...
    """
    check_work(
        "maxiter",
        maxiter,
        games * game_work,
        MAX_SEARCH_WORK,
        f"units of search work ({games:,} games x {game_work:.3g} units of one game, ~1 us "
        "each); ask for fewer generations (maxiter), a smaller popsize or fewer seeds",
    )
