r"""The multistart driver of the placement NLP (layer 3).

:func:`solve_nlp` runs the NLP of :mod:`mpsensor.placement.nlp` from many
starts and polishes the best points on the exact objective
(:func:`mpsensor.placement.refine.refine_exact`).

Starts
    ``initial`` if given; the constructive baselines
    (:data:`CONSTRUCTIVE_STARTS`: the App. B/C boundary layout, the best
    lattice, Lloyd's area coverage, the greedy), so that the answer is
    never below a baseline it could have started from; then ``n_starts``
    random placements, two of every three with each sensor within its
    radius of the perimeter (where every track enters) and one uniform.
    A feasible start with :math:`P_S^k = 1` (the global maximum, to
    :data:`~mpsensor.placement.refine.GLOBAL_MAX`) ends the search at once;
    so does an outcome of :data:`EARLY_REFINE` or more, best so far, that
    the local refinement takes to 1 within a budget of evaluations about the
    time of a start (:data:`EARLY_REFINE_EVALUATIONS`; counted, not timed).
Continuation that keeps a good start
    A random start runs the whole smoothing schedule; a given or
    constructive ("warm") start is only scored, and then every warm start
    enters at the sharpest stage only (a coarse surrogate flattens a good
    placement: measured on N = 50, P_S^2 1.0 -> 0.44 at s = 1).  Every warm
    start, not the best few: a warm start's rank before that stage says
    little about its rank after it (Scenario 1: the greedy start ranked
    below the best two outcomes when scored and was the best once sharpened;
    a sharp stage costs ~25 ms CPU on Scenario 2).  Every stage starts
    from the best point so far and is kept only if it raises the *exact*
    objective.
Refinement
    The best :data:`~mpsensor.placement.polish.REFINE_STARTS` distinct
    outcomes are refined on the exact objective (gradient ascent, compass
    search to a certified local maximum, relocations and swaps) and the best
    is returned (:mod:`mpsensor.placement.polish`, with the result's message).

Two cores
    With :attr:`~mpsensor.placement.NLPSettings.parallel` (default) a forked
    helper process (:mod:`mpsensor.placement.parallel`) runs the next
    random start while this process runs the current one, every second
    warm start's sharp stage, half of the refinement's exact gains and
    values, and the second outcome's refinement once the first's shows it
    is needed; the outcomes are taken in the serial order and the serial
    decisions replayed, so the placement is bit-identical to the serial one.

Why the constructive greedy start matters (sensors stacked in pairs, issue 11):
``docs/DESIGN.md``, section 3.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpsensor.placement.baselines import BASELINES, free_grid
from mpsensor.placement.nlp import _NLP, NLPSettings, _get_nlp, _Stage
from mpsensor.placement.parallel import current, helping
from mpsensor.placement.polish import REFINE_STARTS, _final_message, _refine_best
from mpsensor.placement.problem import PlacementProblem, PlacementResult, Progress, feasibility
from mpsensor.placement.refine import GLOBAL_MAX, _screen, refine_exact
from mpsensor.placement.relocate import _relocation_grid, _relocations
from mpsensor.scenario import PlacementMethod
from mpsensor.status import SolverStats, Status

__all__ = [
    "CONSTRUCTIVE_STARTS",
    "EARLY_REFINE",
    "EARLY_REFINE_EVALUATIONS",
    "REFINE_STARTS",
    "solve_nlp",
]

#: The constructive baselines that are starts of the NLP (``constructive=True``),
#: in this order (cheapest first).
CONSTRUCTIVE_STARTS: tuple[PlacementMethod, ...] = (
    PlacementMethod.BOUNDARY,
    PlacementMethod.LATTICE,
    PlacementMethod.LLOYD,
    PlacementMethod.GREEDY,
)

#: An NLP outcome with at least this exact P_S^k that is the best so far is
#: refined at once (local search only, within
#: :data:`EARLY_REFINE_EVALUATIONS`); if that reaches P_S^k = 1, the global
#: maximum, the search ends.  Measured on the paper's N = 50 case (seeds
#: 0-2, 12 random starts): the local refinement took every outcome >= 0.9948
#: to 1 (0.3-1.6 s) and none below 0.9935 within 2 s.
EARLY_REFINE = 0.995

#: The early refinement's budget: this many refinement evaluations
#: (:attr:`~mpsensor.placement.refine.Refinement.evaluations`) per NLP
#: iteration of the mean start so far, so about the time of a start (the
#: budget was "the mean time of a start so far", which made a placement
#: depend on the machine's load).  Counted, not timed: the same seed gives
#: the same placement at any load.  Measured (CPU time as the quiet wall
#: time) on the paper's N = 50 case from random starts, the 7 early
#: refinements of seeds 0 and 2-7: a start took 0.42-0.58 s CPU for 119-120
#: NLP iterations, an evaluation 4.0-6.3 ms (11 ms in a refinement of 8),
#: so the old budget allowed 0.60-1.01 evaluations per iteration (0.35 in
#: that short one); median 0.75 (one value fitted to 7 observations).
EARLY_REFINE_EVALUATIONS = 0.75


@dataclass(frozen=True)
class _Start:
    """A start of the multistart: where it comes from and where it enters the schedule."""

    label: str  # "initial", a baseline's name, "random 3"
    positions: np.ndarray  # (N, 2)
    warm: bool  # a given or constructive start: enters at the sharpest stage


@dataclass(frozen=True)
class _StartOutcome:
    """The point kept on one start, its verdict and the work done."""

    label: str
    key: tuple[bool, float]  # (feasible, objective if feasible else -violation): max is best
    positions: np.ndarray  # (N, 2)
    status: Status | None  # None: no NLP stage run yet
    text: str
    violation: float
    start_value: float  # exact objective of the start (NaN if infeasible)
    iterations: int = 0
    global_max: bool = False  # the start itself is feasible with P_S^k = 1

    @property
    def objective(self) -> float:
        """Exact objective of the point kept (NaN if infeasible)."""
        return self.key[1] if self.key[0] else float("nan")


def _random_start(
    problem: PlacementProblem, rng: np.random.Generator, band: bool = False
) -> np.ndarray:
    """A random placement (N, 2) on a jittered grid of obstacle-free points:
    uniform in S, or (``band``) each sensor within its radius of the
    perimeter, where the entry points of every track lie (measured on five
    suite problems: the refined median is 1-9 % higher from such starts)."""
    free = free_grid(problem, 60)
    side = problem.side
    jitter = rng.uniform(-0.5, 0.5, (problem.n_sensors, 2)) * side / 60
    if band:
        depth = np.minimum(
            np.minimum(free[:, 0], side - free[:, 0]), np.minimum(free[:, 1], side - free[:, 1])
        )
        pts = np.empty((problem.n_sensors, 2))
        for i, r in enumerate(problem.radii):
            pool = free[depth <= r] if np.any(depth <= r) else free
            pts[i] = pool[rng.integers(len(pool))]
    else:
        pts = free[rng.choice(len(free), problem.n_sensors, replace=len(free) < problem.n_sensors)]
    lo, hi = problem.position_bounds()
    return np.clip(pts + jitter, lo, hi)


#: The constructive baselines that draw no random numbers: their layouts are
#: computed once per problem (:func:`_layout`) and reused by later solves
#: (measured on Scenario 2: the greedy is 0.6-0.8 s of a 3.6-6 s solve).
_SEEDLESS_STARTS = (PlacementMethod.BOUNDARY, PlacementMethod.LATTICE, PlacementMethod.GREEDY)


@functools.lru_cache(maxsize=8)
def _layout(problem: PlacementProblem, method: PlacementMethod) -> np.ndarray:
    """The layout (N, 2) of a baseline of :data:`_SEEDLESS_STARTS`, read-only,
    kept for the last problems (bit-identical to a fresh computation: these
    baselines are deterministic functions of the problem)."""
    pos = np.array(BASELINES[method](problem, initial=None, options={}, rng=None).positions, float)
    pos.setflags(write=False)
    return pos


def _starts(
    problem: PlacementProblem,
    initial: np.ndarray | None,
    n_starts: int,
    constructive: bool,
    rng: np.random.Generator,
) -> Iterator[_Start]:
    """``initial`` (if given), the constructive baselines (if asked, cheapest
    first, built one by one so that a start at the global maximum spares
    the others), then ``n_starts`` random placements (seeded by ``rng``).

    Lloyd's start draws from a copy of ``rng`` taken before anything else
    uses it, so it is the placement ``solve_placement(problem,
    method="lloyd", rng=rng)`` returns.
    """
    lloyd_rng = copy.deepcopy(rng)
    if initial is not None:
        yield _Start("initial", np.asarray(initial, float), True)
    if constructive:
        for m in CONSTRUCTIVE_STARTS:
            if m in _SEEDLESS_STARTS:
                yield _Start(str(m), _layout(problem, m).copy(), True)
                continue
            layout = BASELINES[m](problem, initial=None, options={}, rng=lloyd_rng)
            yield _Start(str(m), np.asarray(layout.positions, float), True)
    for i in range(n_starts):  # two near the perimeter, then one uniform, ...
        band = i % 3 != 2
        yield _Start(f"random {i + 1}", _random_start(problem, rng, band), False)


def _score(problem: PlacementProblem, positions: np.ndarray) -> tuple[tuple[bool, float], float]:
    """``(key, violation)`` of a placement, by the exact objective."""
    viol = feasibility(problem, positions)
    if viol <= 0:
        return (True, problem.objective(positions)), viol
    return (False, -viol), viol


def _solve_start(
    problem: PlacementProblem,
    start: _Start,
    stages: tuple[float, ...],
    get_nlp: Callable[[float], _NLP],
) -> _StartOutcome:
    """The continuation ``stages`` (smoothings) from one start (``get_nlp(s)``:
    the NLP of stage ``s``).

    Every stage starts from the best point so far and is kept only if it
    raises the exact objective (feasible points before infeasible ones).
    None is run if the start is already at the global maximum (feasible
    with P_S^k = 1).  No stage (``stages = ()``): the start is only scored.
    """
    lo, hi = problem.position_bounds()
    key, viol = _score(problem, start.positions)
    start_value = key[1] if key[0] else float("nan")
    if key[0] and key[1] >= GLOBAL_MAX:
        text = "the start already has P_S^k = 1 (the global maximum, to 1e-7)"
        return _StartOutcome(
            start.label, key, start.positions, Status.OPTIMAL, text, viol, start_value, 0, True
        )
    best_x, best_key, best_viol = start.positions, key, viol
    status: Status | None = None
    texts: list[str] = []
    last: _Stage | None = None
    iterations = 0
    x = np.clip(start.positions, lo, hi).ravel()
    for s in stages:
        stage = get_nlp(s).solve(x, s)
        iterations += stage.iterations
        last = stage
        if stage.status is Status.SOLVER_ERROR:
            texts.append(f"s = {s:g}: {stage.text or 'solver failed'}")
            continue
        pos = stage.x.reshape(-1, 2)
        key, viol = _score(problem, pos)
        if key > best_key:
            best_x, best_key, best_viol = pos, key, viol
            status, text = stage.status, stage.text
            x = stage.x
            if key[0] and key[1] >= GLOBAL_MAX:  # the global maximum: no stage can raise it
                break
        else:
            texts.append(f"s = {s:g} not kept ({stage.text}; exact objective not raised)")
    if status is None and last is not None:  # no stage was kept: the solver's last verdict
        status = last.status
        text = "kept the start (no stage raised the exact objective)"
    elif status is None:  # no stage run (a warm start, only scored)
        text = "scored"
    if texts:
        text = f"{text}; " + "; ".join(texts)
    if best_viol > 0 and status is not None:
        status = Status.INFEASIBLE
    return _StartOutcome(
        start.label,
        best_key,
        best_x,
        status,
        text,
        best_viol,
        start_value,
        iterations,
        best_key[0] and best_key[1] >= GLOBAL_MAX,
    )


def _refine_to_global(
    problem: PlacementProblem, out: _StartOutcome, max_evaluations: int
) -> _StartOutcome:
    """The outcome refined on the exact objective (local search, at most
    ``max_evaluations`` evaluations) if that reaches the global maximum
    P_S^k = 1, else ``out`` unchanged (see :data:`EARLY_REFINE`)."""
    ref = refine_exact(problem, out.positions, global_moves=False, max_evaluations=max_evaluations)
    if ref.objective < GLOBAL_MAX or feasibility(problem, ref.positions) > 0:
        return out
    text = (
        f"{out.text}; refined on the exact objective: "
        f"{ref.initial_objective:.6f} -> {ref.objective:.6f} (the global maximum)"
    )
    return dataclasses.replace(
        out, key=(True, ref.objective), positions=ref.positions, text=text, global_max=True
    )


def _explore(
    problem: PlacementProblem,
    starts: Iterator[_Start],
    total: int,
    schedule: tuple[float, ...],
    get_nlp: Callable[[float], _NLP],
    progress: Progress | None,
    rng: np.random.Generator | None = None,
) -> tuple[list[_StartOutcome], int, float]:
    """Explore: random starts run the coarse stages; warm starts are only
    scored.  ``(outcomes, iterations, time building the starts)``.

    With a helper process (:func:`mpsensor.placement.parallel.current`),
    the next random start runs there while this one runs here; the outcomes
    are taken in the serial order, so the decisions are the serial ones (a
    start drawn ahead and not used is given back to ``rng``)."""
    outcomes: list[_StartOutcome] = []
    iterations = 0
    t_starts = 0.0  # time building the constructive starts
    stage_iterations: list[int] = []  # NLP iterations of each start that ran stages
    ahead: _Start | None = None  # the next start, running in the helper
    state = None  # the state of rng before ``ahead`` was drawn
    helper = None
    for done in range(1, total):
        if ahead is not None:
            start, ahead = ahead, None
            out = helper.result("start", start, schedule)  # (computed here if it died)
        else:
            t = time.perf_counter()
            start = next(starts)
            if not start.warm and done + 1 < total and rng is not None:
                helper = current(problem)  # forked at the first random start
            if helper is not None and not start.warm and done + 1 < total:
                state = copy.deepcopy(rng.bit_generator.state)
                ahead = next(starts)  # (every start after a random one is random)
                helper.submit("start", ahead, schedule)
            t_starts += time.perf_counter() - t
            out = _solve_start(problem, start, () if start.warm else schedule, get_nlp)
        if out.status is not None:
            stage_iterations.append(out.iterations)
        iterations += out.iterations
        if (
            out.status is not None
            and out.key[0]
            and EARLY_REFINE <= out.key[1] < GLOBAL_MAX
            and all(out.key >= o.key for o in outcomes)
        ):
            budget = math.ceil(EARLY_REFINE_EVALUATIONS * max(np.mean(stage_iterations), 1.0))
            out = _refine_to_global(problem, out, budget)
        outcomes.append(out)
        if progress is not None:
            progress(done, total)
        if out.global_max:  # nothing to improve, and no later start can do better
            if ahead is not None:  # drawn ahead, not used: as if never drawn
                if helper is not None:
                    helper.abandon()
                rng.bit_generator.state = state
            break
    return outcomes, iterations, t_starts


def _exploit(
    problem: PlacementProblem,
    outcomes: list[_StartOutcome],
    schedule: tuple[float, ...],
    get_nlp: Callable[[float], _NLP],
) -> int:
    """Exploit: the sharpest stage for every warm start, best scored first
    (``outcomes`` sorted best first and updated in place; none if the best
    is at the global maximum); returns the iterations."""
    iterations = 0
    outcomes.sort(key=lambda o: o.key, reverse=True)
    if not outcomes[0].global_max:
        todo = [i for i, out in enumerate(outcomes) if out.status is None]  # warm, only scored
        items = [
            (_Start(outcomes[i].label, outcomes[i].positions, True), schedule[-1:]) for i in todo
        ]
        helper = current(problem) if len(items) > 1 else None
        if helper is not None:  # every second one in the helper (the same results)
            done = helper.map("start", items)
        else:
            done = [_solve_start(problem, w, stages, get_nlp) for w, stages in items]
        for i, out in zip(todo, done, strict=True):
            outcomes[i] = out
            iterations += out.iterations
    return iterations


def _helper_tasks(
    problem: PlacementProblem, settings: NLPSettings, get_nlp: Callable[..., _NLP]
) -> dict[str, Callable[..., Any]]:
    """What the helper process (:mod:`mpsensor.placement.parallel`) runs; the
    NLPs are built first, so that it inherits them."""
    get_nlp()
    if settings.coarse_tracks is not None:
        get_nlp(tuple(settings.smoothing)[0])
    _relocation_grid(problem)  # (kept for the problem: built once, shared)
    return {
        "start": lambda start, stages: _solve_start(problem, start, stages, get_nlp),
        "gain": problem.coverage_problem.gain,
        "objectives": problem.objectives,
        "relocations": functools.partial(_relocations, problem),
        "screen": functools.partial(_screen, problem),
        "refine": functools.partial(refine_exact, problem),
    }


def solve_nlp(
    problem: PlacementProblem,
    method: PlacementMethod,
    *,
    initial: np.ndarray | None,
    n_starts: int,
    options: dict[str, Any],
    rng: np.random.Generator,
    settings: NLPSettings,
    progress: Progress | None = None,
) -> PlacementResult:
    """The smoothed NLP with continuation, multistart and the exact refinement
    (arguments checked by :func:`mpsensor.placement.solve_placement`, which
    documents them)."""
    t0 = time.perf_counter()
    schedule, constructive = tuple(settings.smoothing), settings.constructive
    nlp: _NLP | None = None  # built on first use (a start at the global maximum needs none)
    coarse: _NLP | None = None  # the coarse stages' NLP, if lighter (built on first use)
    build = functools.partial(_get_nlp, problem, method, options, settings.n_headings)

    def get_nlp(smoothing: float | None = None) -> _NLP:
        """The NLP of a stage: the coarse stages' (``settings.coarse_tracks``)
        for every smoothing but the sharpest, if set; else the problem's."""
        nonlocal nlp, coarse
        light = settings.coarse_tracks
        if light is not None and smoothing is not None and smoothing != schedule[-1]:
            coarse = coarse or build(light, not settings.far_pairs)
            return coarse
        nlp = nlp or build(settings.max_tracks, not settings.far_pairs)
        return nlp

    total = (initial is not None) + len(CONSTRUCTIVE_STARTS) * constructive + n_starts + 1
    starts = _starts(problem, initial, n_starts, constructive, rng)
    tasks = functools.partial(_helper_tasks, problem, settings, get_nlp)
    with helping(problem, tasks, settings.parallel) as session:
        outcomes, iterations, t_starts = _explore(
            problem, starts, total, schedule, get_nlp, progress, rng
        )
        iterations += _exploit(problem, outcomes, schedule, get_nlp)
        t_nlp = time.perf_counter()
        outcomes.sort(key=lambda o: o.key, reverse=True)
        best = outcomes[0]
        positions, violation = best.positions, best.violation
        status, text = best.status or Status.OPTIMAL, best.text  # (the top ones ran a stage)
        certified = best.global_max
        refined = None
        if best.violation <= 0 and not best.global_max:
            # the refinement's own progress: progress(total - 1, total) at each of its steps
            tick = None if progress is None else lambda _: progress(total - 1, total)
            best, refined, status, text = _refine_best(problem, outcomes, tick)
            positions, certified = refined.positions, refined.certified
            violation = feasibility(problem, positions)
        helped = 0 if session is None or session.helper is None else session.helper.tasks_run
    if progress is not None:
        progress(total, total)
    message, status = _final_message(method, best, refined, status, text, violation, outcomes)
    return PlacementResult(
        positions=positions,
        objective=problem.objective(positions),
        surrogate_objective=float("nan") if nlp is None else nlp.surrogate(positions, schedule[-1]),
        method=method,
        max_violation=max(violation, 0.0),
        status=status,
        message=message,
        stats=SolverStats(
            str(method),
            iterations,
            time.perf_counter() - t0,
            {
                "starts": len(outcomes),
                "start_labels": [o.label for o in outcomes],
                "start_objectives": [o.start_value for o in outcomes],
                "objectives": [o.objective for o in outcomes],
                "best_start": best.label,
                "refined_from": None if refined is None else refined.initial_objective,
                "certified": bool(certified),
                "n_tracks": 0 if nlp is None else nlp.surrogate.n_tracks,
                "time_starts_s": t_starts,
                "time_nlp_s": t_nlp - t0 - t_starts,
                "time_refine_s": time.perf_counter() - t_nlp,
                "helper_tasks": helped,
            },
        ),
    )
