r"""The drivers of the placement: :func:`solve_placement` and :func:`place_scenario` (layer 3).

:func:`solve_placement` checks its arguments and dispatches on the
:class:`~mpsensor.scenario.PlacementMethod`: the NLP methods to
:func:`mpsensor.placement.multistart.solve_nlp`, the others through the table
:data:`mpsensor.placement.baselines.BASELINES`; every placement is re-scored
exactly and checked against the constraints.  :func:`place_scenario` places
a scenario's sensors and moves them there (what
:func:`mpsensor.sim.simulate` runs before a game).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpsensor._casadi import check_solver_options
from mpsensor._validation import (
    as_float_array,
    check_choice,
    check_instance,
    check_int,
    check_rng,
    fail,
)
from mpsensor.errors import MISSING, ScenarioError
from mpsensor.placement.baselines import BASELINES
from mpsensor.placement.multistart import solve_nlp
from mpsensor.placement.nlp import NLP_METHODS, NLPSettings, check_surrogate
from mpsensor.placement.problem import (
    VIOLATION_NAMES,
    PlacementProblem,
    PlacementResult,
    Progress,
    feasibility,
    stacked_pairs,
    stacking_note,
    violation_parts,
)
from mpsensor.scenario import PlacementMethod, Scenario
from mpsensor.status import SolverStats, Status

__all__ = ["METHODS", "PlacedScenario", "default_starts", "place_scenario", "solve_placement"]

#: Values of :class:`~mpsensor.scenario.PlacementMethod`.
METHODS: tuple[str, ...] = tuple(m.value for m in PlacementMethod)


#: Largest number of random starts of the NLP methods.
MAX_STARTS = 1000


def default_starts(problem: PlacementProblem) -> int:
    """The default number of random starts: ``clip(60 // N, 4, 12)`` for N < 8, else 4.

    A choice on data (issue 23; 1 value fitted on 20 runs): on the
    benchmark suite (``benchmarks/placement.py``, seeds 0-4), 4 random
    starts instead of ``clip(60 // N, 4, 12)`` gave the same value on 18 of
    20 runs, one higher and one 3.5e-5 lower, and a median value at least
    as high on each of the problems with N = 8 (``iso_chord``, 7 starts
    before), N = 10 (``hetero_k3``, 6) and N = 12 (``field12`` and
    ``field12_sep``, 5), in about 0.8-0.9 of the time.  For N = 5
    (Scenario 2 with disjoint disks) the median with 4 or 8 starts was
    1.3e-4 below the one with 12, so N < 8 (N = 6, 7 not measured) keeps
    the earlier rule; N >= 15 had 4 already.
    """
    n = problem.n_sensors
    return int(np.clip(60 // n, 4, 12)) if n < 8 else 4


def solve_placement(
    problem: PlacementProblem,
    *,
    method: PlacementMethod | str = PlacementMethod.IPOPT,
    initial: np.ndarray | None = None,
    n_starts: int | None = None,
    options: dict[str, Any] | None = None,
    rng: np.random.Generator | int | None = None,
    nlp: NLPSettings | None = None,
    progress: Progress | None = None,
) -> PlacementResult:
    """Solve the placement problem (3.2).

    Parameters
    ----------
    problem : PlacementProblem
    method : PlacementMethod or str
        ``"ipopt"`` (default) or ``"sqp"`` (CasADi ``sqpmethod``): the
        smoothed NLP with continuation and multistart, then a refinement on
        the exact objective (:func:`mpsensor.placement.refine_exact`) to a
        certified local maximum.  Baselines in the same API: ``"boundary"``
        (App. B/C perimeter layout), ``"lattice"`` (best regular grid),
        ``"lloyd"`` (area-coverage centroidal Voronoi), ``"greedy"`` (sensor
        by sensor over a candidate grid with
        :func:`mpsensor.coverage.coverage_gain`),
        ``"differential_evolution"`` (scipy, on the exact objective; slow).
    initial : array_like, shape (N, 2), optional
        First start (NLP methods, entering the schedule at its sharpest
        stage) / initial population member (DE).
    n_starts : int or None
        Random starts of the NLP methods (seeded by ``rng``; two of every
        three with each sensor within its radius of the perimeter, one
        uniform), besides ``initial`` and the constructive starts.
        ``None`` (default): :func:`default_starts` (12 starts for N <= 5,
        4 for N >= 8).  A feasible
        start with :math:`P_S^k = 1` (the global maximum) ends the search at
        once.  More starts: better placements, more time.
    options : dict, optional
        Solver options (IPOPT options without the ``ipopt.`` prefix, e.g.
        ``{"max_iter": 50}``, per continuation stage; sqpmethod options; JIT
        keys restricted by :func:`mpsensor._casadi.check_solver_options`;
        for DE the keyword arguments of
        :func:`scipy.optimize.differential_evolution`).
    rng : numpy.random.Generator, int or None
        Random source.
    nlp : NLPSettings, optional
        The NLP methods' constructive starts, surrogate sample and
        continuation schedule (default ``NLPSettings()``).
    progress : callable, optional
        ``progress(done, total)`` after each start of the NLP methods (and
        the refinement, their last step: ``progress(total - 1, total)``
        before each of its batches of exact evaluations, then
        ``progress(total, total)``), each sensor of ``"greedy"`` and each
        generation of DE.  It only reports: the result does not depend on it.

    Returns
    -------
    PlacementResult
        Always returned for routine solver failures (status and message);
        only invalid arguments raise.  Near-coincident sensors are listed in
        ``stacked`` and noted in the message, with the suggestion of
        ``min_separation``.

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        Naming the bad argument (``options`` when the solver rejects one).

    Examples
    --------
    >>> from mpsensor.placement import PlacementProblem, solve_placement
    >>> from mpsensor.scenario import Workspace
    >>> problem = PlacementProblem(Workspace(10.0), (2.5,) * 4, 2, boundary_step=0.5)
    >>> res = solve_placement(problem, method="greedy")
    >>> res.status, res.positions.shape, round(res.objective, 4)
    (<Status.OPTIMAL: 'optimal'>, (4, 2), 0.6849)
    """
    check_instance("problem", problem, PlacementProblem)
    method = check_choice("method", method, PlacementMethod)
    if n_starts is None:
        n_starts = default_starts(problem)
    n_starts = check_int("n_starts", n_starts, minimum=1, maximum=MAX_STARTS)
    if nlp is None:
        nlp = NLPSettings()
    check_instance("nlp", nlp, NLPSettings, "NLPSettings or None")
    rng = check_rng("rng", rng)
    if progress is not None and not callable(progress):
        fail("progress", "must be a callable progress(done, total) or None", progress)
    check_surrogate(problem, nlp.n_headings, nlp.max_tracks)
    if nlp.coarse_tracks is not None:
        check_surrogate(problem, nlp.n_headings, nlp.coarse_tracks)
    n = problem.n_sensors
    if initial is not None:
        initial = as_float_array("initial", initial, finite=False)
        if initial.shape != (n, 2) or not np.all(np.isfinite(initial)):
            fail("initial", f"must be a finite array of shape ({n}, 2)", initial)

    if method in NLP_METHODS:
        res = solve_nlp(
            problem,
            method,
            initial=initial,
            n_starts=n_starts,
            options=check_solver_options("options", options),
            rng=rng,
            settings=nlp,
            progress=progress,
        )
    else:
        if options is not None and not isinstance(options, dict):
            fail("options", "must be a dict or None", options)
        res = _solve_baseline(problem, method, initial, dict(options or {}), rng, progress)
    pairs = stacked_pairs(problem, res.positions)
    if not pairs:
        return res
    return dataclasses.replace(res, stacked=pairs, message=f"{res.message}; {stacking_note(pairs)}")


def _solve_baseline(
    problem: PlacementProblem,
    method: PlacementMethod,
    initial: np.ndarray | None,
    options: dict[str, Any],
    rng: np.random.Generator,
    progress: Progress | None,
) -> PlacementResult:
    """A baseline of :data:`BASELINES`, re-scored exactly and checked."""
    t0 = time.perf_counter()
    kw: dict[str, Any] = {} if progress is None else {"progress": progress}
    layout = BASELINES[method](problem, initial=initial, options=options, rng=rng, **kw)
    pos = np.asarray(layout.positions, dtype=float)
    viol = feasibility(problem, pos)
    message = layout.message
    if viol > 0:
        status = Status.INFEASIBLE
        parts = violation_parts(problem, pos)
        kind = max(parts, key=parts.__getitem__)
        broken = f"constraints violated by {viol:.3g} m: {VIOLATION_NAMES[kind]}"
        message = (message + "; " if message else "") + broken
    else:
        status = Status.OPTIMAL if layout.status is None else layout.status
    return PlacementResult(
        positions=pos,
        objective=problem.objective(pos),
        surrogate_objective=float("nan"),
        method=method,
        max_violation=viol,
        status=status,
        message=message or f"{method} layout",
        stats=SolverStats(str(method), layout.iterations, time.perf_counter() - t0, {"starts": 1}),
    )


@dataclass(frozen=True)
class PlacedScenario:
    """Outcome of :func:`place_scenario`.

    Attributes
    ----------
    scenario : Scenario
        The scenario with its sensors at the placement (unchanged when the
        placement was not used).
    result : PlacementResult
    used : bool
        Whether the sensors were moved (the placement is feasible and the
        moved scenario validates).
    message : str
        Why the placement was not used (empty when it was).
    wall_time : float
        Seconds spent, validation included.
    """

    scenario: Scenario
    result: PlacementResult
    used: bool
    message: str = ""
    wall_time: float = 0.0


def place_scenario(
    scenario: Scenario,
    method: PlacementMethod | str = PlacementMethod.IPOPT,
    *,
    rng: np.random.Generator | int | None = None,
    min_separation: float | str | None = MISSING,
    **options: Any,
) -> PlacedScenario:
    """Place a scenario's sensors (eq. 3.2 with ``k = k_partial``) and move them there.

    Parameters
    ----------
    scenario : Scenario
    method : PlacementMethod or str
        A method of :func:`solve_placement`.
    rng : numpy.random.Generator, int or None
        Seed of the random starts.
    min_separation : float, "disjoint" or None
        Minimum distance between the sensors (metres, or ``"disjoint"``);
        default: the scenario's ``[game] placement`` ``min_separation``
        (:attr:`~mpsensor.scenario.GameConfig.placement_min_separation`).
    **options
        Passed to :func:`solve_placement`.

    Returns
    -------
    PlacedScenario
        The placement is used only if it is feasible and the moved scenario
        validates (a sensor's platform may not overlap an obstacle at its
        heading); otherwise the scenario is returned unchanged, with the
        reason.
    """
    t0 = time.perf_counter()
    check_instance("scenario", scenario, Scenario)
    if min_separation is MISSING:
        min_separation = scenario.game.placement_min_separation
    problem = PlacementProblem.from_scenario(scenario, min_separation=min_separation)
    res = solve_placement(problem, method=method, rng=rng, **options)
    placed, used, message = scenario, False, ""
    if res.feasible:
        sensors = tuple(
            dataclasses.replace(s, position=(float(p[0]), float(p[1])))
            for s, p in zip(scenario.sensors, res.positions, strict=True)
        )
        try:
            placed, used = scenario.replace(sensors=sensors), True
        except ScenarioError as exc:
            message = str(exc)
    else:
        message = f"placement infeasible (max violation {res.max_violation:.3g} m)"
    return PlacedScenario(placed, res, used, message, time.perf_counter() - t0)
