r"""The drivers of the placement: :func:`solve_placement` and :func:`place_scenario` (layer 3).

:func:`solve_placement` checks its arguments and dispatches on the
:class:`~mpsensor.scenario.PlacementMethod`: the NLP methods to
:func:`mpsensor.placement.nlp.solve_nlp`, the others through the table
:data:`mpsensor.placement.baselines.BASELINES`; every placement is re-scored
exactly and checked against the constraints.  :func:`place_scenario` places
a scenario's sensors and moves them there (what
:func:`mpsensor.sim.simulate` runs before a game).

These drivers sit in a module of their own, not in ``problem.py``, because
they import the NLP and the baselines, which import the problem.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpsensor._validation import check_choice, check_instance, check_int, check_rng, fail
from mpsensor.errors import ScenarioError
from mpsensor.placement.baselines import BASELINES
from mpsensor.placement.nlp import NLP_METHODS, SMOOTHING_SCHEDULE, solve_nlp
from mpsensor.placement.problem import PlacementProblem, PlacementResult, feasibility
from mpsensor.scenario import PLACEMENT_METHODS, PlacementMethod, Scenario
from mpsensor.status import SolverStats, Status

__all__ = ["METHODS", "PlacedScenario", "place_scenario", "solve_placement"]

#: Values of :class:`~mpsensor.scenario.PlacementMethod`.
METHODS: tuple[str, ...] = PLACEMENT_METHODS


def solve_placement(
    problem: PlacementProblem,
    *,
    method: PlacementMethod | str = PlacementMethod.IPOPT,
    initial: np.ndarray | None = None,
    n_starts: int = 4,
    options: dict[str, Any] | None = None,
    rng: np.random.Generator | int | None = None,
    n_headings: int = 24,
    max_tracks: int = 2000,
    smoothing: Sequence[float] = SMOOTHING_SCHEDULE,
) -> PlacementResult:
    """Solve the placement problem (3.2).

    Nine parameters: the last three tune the surrogate of the NLP methods
    and have defaults that rarely need changing.

    Parameters
    ----------
    problem : PlacementProblem
    method : PlacementMethod or str
        ``"ipopt"`` (default) or ``"sqp"`` (CasADi ``sqpmethod``): the
        smoothed NLP with continuation and multistart.  Baselines in the same
        API: ``"boundary"`` (App. B/C perimeter layout), ``"lattice"`` (best
        regular grid), ``"lloyd"`` (area-coverage centroidal Voronoi),
        ``"greedy"`` (sensor by sensor over a candidate grid with
        :func:`mpsensor.coverage.coverage_gain`), ``"differential_evolution"``
        (scipy, on the exact objective; slow, strong global reference).
    initial : array_like, shape (N, 2), optional
        First start (NLP methods) / initial population member (DE).
    n_starts : int
        NLP starts: ``initial`` if given, then the App. B/C boundary layout,
        then uniform random placements (seeded by ``rng``).  A feasible start
        with :math:`P_S^k = 1` (the global maximum) ends the search at once.
    options : dict, optional
        Solver options (IPOPT options without the ``ipopt.`` prefix, e.g.
        ``{"max_iter": 50}``; sqpmethod options; for DE the keyword arguments
        of :func:`scipy.optimize.differential_evolution`).
    rng : numpy.random.Generator, int or None
        Random source.
    n_headings, max_tracks : int
        Sample tracks of the surrogate (see
        :func:`mpsensor.placement.smoothed_coverage`).
    smoothing : sequence of float
        Continuation schedule, coarse to sharp.

    Returns
    -------
    PlacementResult
        Always returned for routine solver failures (status and message);
        only invalid arguments raise.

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
    n_starts = check_int("n_starts", n_starts, minimum=1)
    rng = check_rng("rng", rng)
    options = dict(options or {})
    n = problem.n_sensors
    if initial is not None:
        initial = np.asarray(initial, dtype=float)
        if initial.shape != (n, 2) or not np.all(np.isfinite(initial)):
            fail("initial", f"must be a finite array of shape ({n}, 2)", initial)

    if method in NLP_METHODS:
        return solve_nlp(
            problem,
            method,
            initial=initial,
            n_starts=n_starts,
            options=options,
            rng=rng,
            n_headings=n_headings,
            max_tracks=max_tracks,
            smoothing=smoothing,
        )

    t0 = time.perf_counter()
    layout = BASELINES[method](problem, initial=initial, options=options, rng=rng)
    pos = np.asarray(layout.positions, dtype=float)
    viol = feasibility(problem, pos)
    message = layout.message
    if viol > 0:
        status = Status.INFEASIBLE
        message = (message + "; " if message else "") + f"constraints violated by {viol:.3g} m"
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
    problem = PlacementProblem.from_scenario(scenario)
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
