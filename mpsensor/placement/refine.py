r"""Local refinement of a placement on the exact objective (layer 3).

The NLP of :mod:`mpsensor.placement.nlp` maximizes a smoothed surrogate;
its maximizer is close to, but not, a maximizer of the exact discretized
:math:`P_S^k` that every result is scored with (measured: the refinement
raises NLP results by 0.1-2 %).  :func:`refine_exact` climbs the exact
objective from a placement; every accepted move raises it.

Gradient ascent
    The exact :math:`P_S^k` is piecewise smooth: a sum over entry points of
    sorted cone endpoints, each smooth in one sensor position away from ties
    (:func:`mpsensor.coverage.track_coverage_gradient`, analytic).  Each
    step tries the points ``x + t d`` (``d`` the gradient scaled so that
    the sensor that moves most moves ``t``; ``t`` over :data:`RAY_STEPS`
    times ``L``), projected on the box, and takes the best feasible one if
    it raises the exact value; trying several lengths steps over the
    objective's downward jumps.  A sensor whose move would break an
    obstacle or separation constraint is held for that step.
Compass search
    The exact objective also *jumps* (an entry point that enters a disk
    sees the whole half-circle: at N = 50 a jump every few centimetres of
    motion) and has kinks at ties (stacked sensors), where a gradient says
    nothing.  So each sensor in turn tries every move in the 8 compass
    directions by the steps :data:`PATTERN_STEPS` (times ``L``, from
    ``1e-3 L`` to ``1e-1 L``), all evaluated in one vectorized call of
    :func:`mpsensor.coverage.coverage_gain` (exact, the others fixed), and
    takes the best feasible one if it gains more than :data:`MOVE_GAIN`.
    Sweeps with the :data:`COARSE_STEPS` visit the sensors near the last
    moves; then a sweep with every step visits every sensor; the local
    search ends when such a sweep moves no sensor.  This is a
    generating-set (compass) search: the 8 directions positively span the
    plane.
Global moves (variable-neighbourhood search)
    At a local maximum, the best relocation of one sensor to a point of a
    :data:`RELOCATION_GRID` x :data:`RELOCATION_GRID` grid or onto another
    sensor (eq. 3.2 without a separation has stacked optima), or swap of two
    sensors of different radii, is taken if it gains more than
    :data:`GLOBAL_GAIN` (exact gains for every candidate at once,
    :class:`mpsensor.placement.baselines.CandidateGains`), and the local
    search runs again, until no such move gains.

Inside :func:`~mpsensor.placement.solve_placement` with a helper process
(:mod:`mpsensor.placement.parallel`), the next sensor's compass gains, every
second sensor's relocations and half of each batch of exact values are
computed there, on the same placement, and used in the serial order (a
speculative gain is dropped when the sensor before it moved): the same
moves as the serial refinement.

A refinement whose last sweep moved no sensor is *certified*: no move of
one sensor in any of the 8 directions by any of the steps raises the exact
:math:`P_S^k` by more than :data:`MOVE_GAIN` (``1e-7``).

One algorithm in one file (about 600 lines): the gradient phases, compass
sweeps, global moves and deep swaps all run through :func:`_local` and one
evaluation budget, so they are not split (the relocations' scoring, which
needs neither, lives in :mod:`mpsensor.placement.relocate`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpsensor._validation import (
    check_instance,
    check_int,
    check_points,
    check_positive,
    fail,
    is_number,
)
from mpsensor.placement.memo import GainMemo
from mpsensor.placement.parallel import current
from mpsensor.placement.problem import (
    FEASIBILITY_TOL,
    PlacementProblem,
    move_violation,
    sensor_violations,
    sensor_violations_many,
)
from mpsensor.placement.relocate import (
    GLOBAL_GAIN,
    RELOCATION_GRID,
    _relocations,
)

__all__ = [
    "COARSE_STEPS",
    "DIRECTIONS",
    "GLOBAL_GAIN",
    "GLOBAL_MAX",
    "MOVE_GAIN",
    "PATTERN_STEPS",
    "RAY_STEPS",
    "RELOCATION_GRID",
    "Refinement",
    "refine_exact",
]

#: Steps of the pattern search, as fractions of the side L (1e-3 .. 1e-1:
#: 21 geometric steps and the round values between).
PATTERN_STEPS: tuple[float, ...] = tuple(
    sorted(
        {
            float(f"{s:.6g}")
            for s in (
                *np.geomspace(1e-3, 1e-1, 21),
                *(m * 10.0**e for e in (-3, -2) for m in (1, 2, 3, 5, 7)),
            )
        }
    )
)

#: The 8 compass directions of the pattern search, shape (8, 2).
DIRECTIONS: np.ndarray = np.array(
    [(math.cos(j * math.pi / 4), math.sin(j * math.pi / 4)) for j in range(8)]
)

#: Coarse subset of :data:`PATTERN_STEPS` for the sweeps before the
#: certifying one (fewer candidates per sensor).
COARSE_STEPS: tuple[float, ...] = (1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 5e-2, 1e-1)

#: A pattern move is taken only if it raises the exact P_S^k by more than this.
MOVE_GAIN = 1e-7

#: A placement with P_S^k >= GLOBAL_MAX is at the global maximum to within
#: MOVE_GAIN (P_S^k <= 1): no move can raise it by more, so the refinement
#: stops there, certified.
GLOBAL_MAX = 1.0 - MOVE_GAIN

#: Pattern-search sweeps, at most (a sweep visits the active sensors).
MAX_SWEEPS = 200


#: Relocations and swaps per refinement, at most.
MAX_GLOBAL_MOVES = 50

#: Swaps (highest immediate value first) searched locally when no global
#: move gains, and how many times per refinement.
DEEP_SWAPS = 2
MAX_DEEP_ROUNDS = 1

#: Gradient steps per gradient phase, at most.
MAX_GRADIENT_STEPS = 30

#: Step lengths tried along the gradient ray (times L): the best is taken,
#: so a downward jump of the objective close to the point does not stop it.
RAY_STEPS: tuple[float, ...] = tuple(float(f"{s:.6g}") for s in np.geomspace(1e-4, 5e-2, 10))


@dataclass(frozen=True)
class Refinement:
    """Outcome of :func:`refine_exact`.

    Attributes
    ----------
    positions : ndarray, shape (N, 2)
        The refined placement (feasible if the start was).
    objective : float
        Its exact :math:`P_S^k`.
    initial_objective : float
        The exact :math:`P_S^k` of the start.
    gradient_steps : int
        Accepted gradient steps.
    pattern_moves : int
        Accepted one-sensor pattern moves.
    certified : bool
        The last pattern sweep moved no sensor: a local maximum for every
        one-sensor move of :data:`PATTERN_STEPS` in :data:`DIRECTIONS`.
    global_moves : int
        Accepted relocations and swaps.
    evaluations : int
        Work done, in evaluations: one per gradient step
        tried, one per sensor visited by a compass sweep.
    """

    positions: np.ndarray
    objective: float
    initial_objective: float
    gradient_steps: int
    pattern_moves: int
    certified: bool
    global_moves: int = 0
    evaluations: int = 0


class _Budget:
    """The limits of one refinement: a deadline (``time.perf_counter``, s) and
    a number of evaluations (one per gradient step tried, one per sensor
    visited by a compass sweep: each one batched exact evaluation).  The
    evaluation count, unlike the clock, is the same at any machine load."""

    def __init__(
        self, deadline: float, evaluations: float, progress: Callable[[int], Any] | None = None
    ) -> None:
        self.deadline = deadline
        self.limit = evaluations
        self.used = 0
        self.progress = progress

    def spend(self, n: int = 1) -> None:
        """Count ``n`` evaluations done (and report the count so far)."""
        self.used += n
        if self.progress is not None:
            self.progress(self.used)

    def exhausted(self) -> bool:
        """Either limit passed (the clock read only if a deadline is set)."""
        if self.used >= self.limit:
            return True
        return self.deadline < math.inf and time.perf_counter() > self.deadline


def _violation(problem: PlacementProblem, positions: np.ndarray) -> np.ndarray:
    """Per-sensor constraint violation (N,) beyond the tolerance
    ``FEASIBILITY_TOL * L``, metres (0 where satisfied)."""
    tol = FEASIBILITY_TOL * problem.side
    return np.maximum(sensor_violations(problem, positions) - tol, 0.0)


def _violations(problem: PlacementProblem, placements: np.ndarray) -> np.ndarray:
    """:func:`_violation` of many placements (S, N, 2): (S, N)."""
    tol = FEASIBILITY_TOL * problem.side
    return np.maximum(sensor_violations_many(problem, placements) - tol, 0.0)


def _gradient_phase(
    problem: PlacementProblem, x: np.ndarray, value: float, budget: _Budget
) -> tuple[np.ndarray, float, int]:
    """Projected gradient ascent on the exact objective (module docstring)."""
    cover = problem.coverage_problem
    lo, hi = problem.position_bounds()
    constrained = problem.min_separation is not None or bool(problem.workspace.obstacles)
    steps = np.asarray(RAY_STEPS) * problem.side
    accepted = 0
    for _ in range(MAX_GRADIENT_STEPS):
        if budget.exhausted():
            break
        budget.spend()
        _, g = cover.gradient(x)
        norm = np.linalg.norm(g, axis=1)
        if not np.any(norm > 0):
            break
        d = g / norm.max()
        ys = np.clip(x[None] + steps[:, None, None] * d[None], lo, hi)  # (S, N, 2)
        if constrained:  # hold the sensors that would break a constraint
            bad = _violations(problem, ys) > 0
            if bad.any():
                ys = np.where(bad[:, :, None], x[None], ys)
                redo = bad.any(axis=1)
                ok = ~redo
                ok[redo] = ~np.any(_violations(problem, ys[redo]) > 0, axis=1)
                ys = ys[ok]
        if not len(ys):
            break
        values = _objectives(problem, ys)  # one batch for the whole ray
        j = int(np.argmax(values))  # the first of the best, as a scan with ">" keeps
        if not values[j] > value + 1e-12:
            break
        x, value = ys[j], float(values[j])
        accepted += 1
    return x, value, accepted


def _offsets(side: float, steps: tuple[float, ...]) -> np.ndarray:
    """Pattern moves, shape (8 * len(steps), 2), metres."""
    lengths = np.asarray(steps) * side
    return (lengths[:, None, None] * DIRECTIONS[None]).reshape(-1, 2)


def _objectives(problem: PlacementProblem, ys: np.ndarray) -> np.ndarray:
    """``problem.objectives(ys)`` (S,), the second half in the solve's helper
    process if there is one (each value is computed alone: bit-identical)."""
    helper = current(problem) if len(ys) > 1 else None
    if helper is None:
        return problem.objectives(ys)
    h = len(ys) // 2
    helper.submit("objectives", ys[h:])
    first = problem.objectives(ys[:h])
    return np.concatenate([first, helper.result("objectives", ys[h:])])


def _sweep(
    problem: PlacementProblem,
    x: np.ndarray,
    offsets: np.ndarray,
    sensors,
    budget: _Budget,
    memo: GainMemo,
) -> tuple[np.ndarray, list[int]]:
    """One compass sweep over ``sensors``: each takes its best feasible move if
    it gains more than :data:`MOVE_GAIN`.  Returns the placement and the
    sensors that moved.

    With the solve's helper process, the next sensor's gains (on the same
    placement) are computed there while this one's are computed here, and
    used only if this sensor does not move (else dropped): the serial sweep.
    Gains already computed on the same placement are taken from ``memo``
    (bit-identical, :mod:`mpsensor.placement.memo`)."""
    tol = FEASIBILITY_TOL * problem.side
    helper = current(problem)
    seq = list(sensors)
    moved = []
    budget.spend(len(seq))

    def candidates(i: int) -> np.ndarray:
        cand = x[i] + offsets
        return cand[move_violation(problem, x, i, cand) <= tol]

    p = 0
    while p < len(seq):
        i, cand = seq[p], candidates(seq[p])
        if not len(cand):
            p += 1
            continue
        q, c2, todo = p + 1, None, None
        while helper is not None and q < len(seq):  # the next sensor with candidates
            c2 = candidates(seq[q])
            if len(c2):
                todo = memo.plan(x, seq[q], c2)
                if len(todo):
                    helper.submit("gain", x, seq[q], c2[todo])
                break
            q += 1
        gain = memo.gain(x, i, cand)
        j = int(np.argmax(gain))
        if gain[j] > MOVE_GAIN:
            x = x.copy()
            x[i] = cand[j]
            moved.append(i)
            if q < len(seq) and c2 is not None and len(c2) and len(todo):
                helper.abandon()  # computed on the placement before this move
            p += 1
            continue
        if q >= len(seq) or c2 is None or not len(c2):
            p = q if helper is not None else p + 1
            continue
        part = helper.result("gain", x, seq[q], c2[todo]) if len(todo) else np.empty(0)
        gain = memo.merge(seq[q], c2, todo, part)
        j = int(np.argmax(gain))
        if gain[j] > MOVE_GAIN:
            x = x.copy()
            x[seq[q]] = c2[j]
            moved.append(seq[q])
        p = q + 1
    return x, moved


def _neighbours(problem: PlacementProblem, x: np.ndarray, moved: list[int]) -> list[int]:
    """Sensors whose best move a move of ``moved`` most likely changed: within
    ``2 (r_i + r_j) + 0.1 L`` of one of them (a heuristic: the certifying
    sweep visits every sensor)."""
    r = np.asarray(problem.radii)
    d = np.linalg.norm(x[:, None, :] - x[None, moved, :], axis=2)
    near = d <= 2.0 * (r[:, None] + r[None, moved]) + 0.1 * problem.side
    return [int(i) for i in np.flatnonzero(near.any(axis=1))]


def _local(
    problem: PlacementProblem,
    x: np.ndarray,
    value: float,
    budget: _Budget,
    certify: bool = True,
    on_value: Callable[[float], Any] | None = None,
) -> tuple[np.ndarray, float, int, int, bool]:
    """Gradient phases and compass sweeps until a certifying sweep moves no
    sensor: ``(x, value, gradient steps, pattern moves, certified)``.
    ``certify=False``: stop when a coarse sweep moves no sensor (a cheaper
    screen of a start; ``certified`` False).  ``on_value(value)`` after each
    gradient phase (see :func:`refine_exact`)."""
    coarse = _offsets(problem.side, COARSE_STEPS)
    full = _offsets(problem.side, PATTERN_STEPS)
    everyone = list(range(problem.n_sensors))
    memo = GainMemo(problem.coverage_problem)
    steps = moves = 0
    active = everyone
    for _ in range(MAX_SWEEPS):
        if budget.exhausted():
            break
        x, value, n = _gradient_phase(problem, x, value, budget)
        steps += n
        if on_value is not None:
            on_value(value)
        if value >= GLOBAL_MAX:  # the global maximum: no move can raise it
            return x, value, steps, moves, True
        x, moved = _sweep(problem, x, coarse, active, budget, memo)
        if moved and (v := problem.objective(x)) >= GLOBAL_MAX:
            return x, v, steps, moves + len(moved), True
        if not moved and not certify:
            return x, problem.objective(x), steps, moves, False
        if not moved:  # the certifying sweep: every sensor, every step
            x, moved = _sweep(problem, x, full, everyone, budget, memo)
            if not moved:
                return x, problem.objective(x), steps, moves, True
        moves += len(moved)
        active = _neighbours(problem, x, moved)
    return x, problem.objective(x), steps, moves, False


def _global_move(
    problem: PlacementProblem, x: np.ndarray, value: float
) -> tuple[np.ndarray, float, str] | None:
    """The best relocation of one sensor to a grid point, or swap of two
    sensors of different radii, if it raises the exact objective by more
    than :data:`GLOBAL_GAIN`: ``(placement, value, what)``; else ``None``.
    Every second sensor is scored in the solve's helper process, if any
    (:func:`_relocations`: the same decisions)."""
    radii = np.asarray(problem.radii)
    best: tuple[np.ndarray, float, str] | None = None
    best_value = value + GLOBAL_GAIN
    n = problem.n_sensors
    helper = current(problem) if n > 1 else None
    items = [(x, value, i) for i in range(n)]
    scored = (
        helper.map("relocations", items) if helper else [_relocations(problem, *a) for a in items]
    )
    for moves in scored:  # compared in the order of the serial scan
        for gain, y, v, what in moves:
            if gain > best_value and v > best_value:
                best, best_value = (y, v, what), v
    swaps, labels = [], []
    for i in range(n):
        for j in range(i + 1, n):
            if radii[i] == radii[j]:
                continue
            y = x.copy()
            y[[i, j]] = x[[j, i]]
            if np.any(_violation(problem, y) > 0):
                continue
            swaps.append(y)
            labels.append(f"sensors {i + 1} and {j + 1} swapped")
    if swaps:  # one batch for every swap, compared in the order of the scan
        for y, v, what in zip(swaps, _objectives(problem, np.stack(swaps)), labels, strict=True):
            if v > best_value:
                best, best_value = (y, float(v), what), float(v)
    return best


def refine_exact(
    problem: PlacementProblem,
    positions: np.ndarray,
    *,
    global_moves: bool = True,
    time_limit: float = math.inf,
    max_evaluations: int | None = None,
    progress: Callable[[int], Any] | None = None,
    on_value: Callable[[float], Any] | None = None,
) -> Refinement:
    """Climb the exact :math:`P_S^k` from ``positions`` to a certified local maximum.

    Gradient phases and compass sweeps alternate (module docstring): sweeps
    with the :data:`COARSE_STEPS` over the sensors near the last moves,
    until none moves, then a certifying sweep with every step of
    :data:`PATTERN_STEPS` over every sensor; the local search ends when a
    certifying sweep moves no sensor.  With ``global_moves``, the best
    relocation of one sensor to a point of a :data:`RELOCATION_GRID` grid
    (exact gains, the others fixed) or swap of two sensors of different
    radii is then taken if it gains more than :data:`GLOBAL_GAIN`, and the
    local search runs again (a variable-neighbourhood search), until no
    such move gains.

    Parameters
    ----------
    problem : PlacementProblem
    positions : array_like, shape (N, 2)
        A feasible placement (an infeasible one is returned unchanged).
    global_moves : bool
        Also try relocations and swaps.
    time_limit : float
        Seconds; the refinement stops after the phase that passes it
        (``certified`` False).  The result then depends on the machine's
        speed and load: for a reproducible limit use ``max_evaluations``.
    max_evaluations : int or None
        Evaluations (one per gradient step tried, one per sensor visited by
        a compass sweep; :attr:`Refinement.evaluations`); the refinement
        stops after the phase that reaches it (``certified`` False).  The
        same start and limit give the same placement at any machine load.
    progress : callable, optional
        ``progress(evaluations)`` with the count so far, before each batch
        of exact evaluations (a gradient step tried, a compass sweep) and
        each search for a relocation or swap; it only reports: the result
        does not depend on it.
    on_value : callable, optional
        ``on_value(value)`` with the exact :math:`P_S^k` of the placement
        so far after each gradient phase of the climb (not of the swaps it
        only tries): a lower bound of the returned ``objective``.  It only
        reports.

    Returns
    -------
    Refinement
        Never worse than the start: every accepted step raises the exact value.
    """
    check_instance("problem", problem, PlacementProblem)
    x = check_points("positions", positions, n=problem.n_sensors)
    if not isinstance(global_moves, (bool, np.bool_)):
        fail("global_moves", "must be True or False", global_moves)
    if not (is_number(time_limit) and time_limit == math.inf):
        time_limit = check_positive("time_limit", time_limit)
    limit = math.inf
    if max_evaluations is not None:
        limit = check_int("max_evaluations", max_evaluations, minimum=1)
    if progress is not None and not callable(progress):
        fail("progress", "must be a callable progress(evaluations) or None", progress)
    if on_value is not None and not callable(on_value):
        fail("on_value", "must be a callable on_value(objective) or None", on_value)
    budget = _Budget(time.perf_counter() + time_limit, limit, progress)
    value = start = problem.objective(x)
    if np.any(_violation(problem, x) > 0):
        return Refinement(x, start, start, 0, 0, False)
    x, value, steps, moves, certified = _local(problem, x, value, budget, on_value=on_value)
    jumps = deep = 0
    if global_moves and certified and value < GLOBAL_MAX:  # (else the global maximum)
        for _ in range(MAX_GLOBAL_MOVES):
            if budget.exhausted():
                break
            if progress is not None:  # a relocation scan evaluates no budget
                progress(budget.used)
            move = _global_move(problem, x, value)
            if move is None and deep < MAX_DEEP_ROUNDS:
                deep += 1
                move = _deep_swap(problem, x, value, budget)
                if move is not None:  # already a certified local maximum
                    jumps += 1
                    x, value, n, m = move
                    steps, moves = steps + n, moves + m
                    continue
            if move is None:
                break
            jumps += 1
            x, value, _ = move
            x, value, n, m, certified = _local(problem, x, value, budget, on_value=on_value)
            steps, moves = steps + n, moves + m
            if not certified:
                break
    return Refinement(x, value, start, steps, moves, certified, jumps, budget.used)


def _deep_swap(
    problem: PlacementProblem, x: np.ndarray, value: float, budget: _Budget
) -> tuple[np.ndarray, float, int, int] | None:
    """Swaps of two sensors of different radii followed by the local search.

    A swap rarely gains at once (each cluster's arrangement suits its
    radii), but after the local search it can (measured on Scenario 2:
    0.3944 -> 0.3975 by exchanging a 1.25 m and a 1 m sensor between two
    clusters).  The :data:`DEEP_SWAPS` feasible swaps of highest immediate
    value are searched locally; the best is returned if it beats ``value``
    by :data:`GLOBAL_GAIN`: ``(placement, value, gradient steps, pattern
    moves)``.
    """
    radii = np.asarray(problem.radii)
    ys = []
    for i in range(problem.n_sensors):
        for j in range(i + 1, problem.n_sensors):
            if radii[i] != radii[j]:
                y = x.copy()
                y[[i, j]] = x[[j, i]]
                if not np.any(_violation(problem, y) > 0):
                    ys.append(y)
    values = _objectives(problem, np.stack(ys)) if ys else []  # one batch for every swap
    swaps = [(float(v), y) for v, y in zip(values, ys, strict=True)]
    swaps.sort(key=lambda t: -t[0])
    # screen each swap with the coarse local search (no certifying sweep),
    # then certify only the best one, if it could win (measured: the
    # certifying sweeps were half the time of this search, and change a
    # screened value by < 1e-4)
    # (with the solve's helper process and no limit, the second screen runs
    # there: the screens are independent, their order and count the serial ones)
    best, steps, moves = None, 0, 0
    todo = swaps[:DEEP_SWAPS]
    unlimited = budget.limit == math.inf and budget.deadline == math.inf
    helper = current(problem) if unlimited and len(todo) > 1 else None
    if helper is not None:
        helper.submit("screen", todo[1][1], todo[1][0])
    for k, (v, y) in enumerate(todo):
        if helper is not None and k == 1:
            y, v, n, m, used = helper.result("screen", y, v)
            budget.spend(used)
        else:
            y, v, n, m, _ = _local(problem, y, v, budget, certify=False)
        steps, moves = steps + n, moves + m
        if best is None or v > best[1]:
            best = (y, v)
    if best is None or best[1] <= value:
        return None
    y, v, n, m, ok = _local(problem, best[0], best[1], budget)
    steps, moves = steps + n, moves + m
    if ok and v > value + GLOBAL_GAIN:
        return y, v, steps, moves
    return None


def _screen(
    problem: PlacementProblem, y: np.ndarray, value: float
) -> tuple[np.ndarray, float, int, int, int]:
    """A swap's coarse local search (no certifying sweep) without limits, as
    :func:`_deep_swap` runs it: ``(placement, value, gradient steps, pattern
    moves, evaluations)`` (a task of the solve's helper process)."""
    budget = _Budget(math.inf, math.inf)
    y, value, n, m, _ = _local(problem, y, value, budget, certify=False)
    return y, value, n, m, budget.used
