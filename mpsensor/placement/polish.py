r"""The multistart's last step (layer 3): the best outcomes refined on the
exact objective (:func:`mpsensor.placement.refine.refine_exact`), and the
result's status and message.

Split from :mod:`mpsensor.placement.multistart` (which runs the starts and
calls :func:`_refine_best` and :func:`_final_message`) to keep each module
one step of the solve.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from mpsensor.placement.parallel import current
from mpsensor.placement.problem import PlacementProblem
from mpsensor.placement.refine import GLOBAL_MAX, Refinement, refine_exact
from mpsensor.scenario import PlacementMethod
from mpsensor.status import Status

if TYPE_CHECKING:  # (the outcome record lives with the starts that make it)
    from mpsensor.placement.multistart import _StartOutcome

__all__ = ["REFINE_STARTS"]

#: Best distinct outcomes of the multistart refined on the exact objective.
REFINE_STARTS = 2


def _distinct(outcomes: list[_StartOutcome]) -> list[_StartOutcome]:
    """The outcomes :func:`_refine_outcomes` may refine, in its order: the
    feasible ones (a prefix: sorted best first), an outcome with the value of
    the one before it dropped (the same point, likely)."""
    out: list[_StartOutcome] = []
    for o in outcomes:
        if o.violation > 0:
            break
        if not out or o.key[1] != out[-1].key[1]:
            out.append(o)
    return out


def _refine_outcomes(
    problem: PlacementProblem,
    outcomes: list[_StartOutcome],
    progress: Callable[[int], Any] | None = None,
) -> tuple[_StartOutcome, Refinement]:
    """Refine the best distinct outcomes (sorted best first), the next one
    only if it could win: its gap to the best refined value is less than
    twice what the refinement gained on the first; stop at the global
    maximum.  The outcome whose refinement is best, and that refinement.

    With the solve's helper process, the second outcome is refined there
    while the first is refined here (serially: the helper is then busy) as
    soon as the first refinement's value shows that the second will be
    needed: the second is refined if the first gains more than the gap
    between the two (the rule above), and every value the climb reports
    (``on_value``) is a lower bound of its result.  (In floating point the
    rule's own test can still skip it, when the two values lie in different
    binades, or the first can reach the global maximum: then the helper's
    work is dropped.)  The same decisions and results as the serial order;
    ``progress(0)`` is called every 0.2 s while this process waits for the
    helper."""
    todo = _distinct(outcomes)[:REFINE_STARTS]
    pairs: list[tuple[_StartOutcome, Refinement]] = []
    ahead: list[Any] = []  # the helper refining todo[1], once sent

    def watch(value: float) -> None:
        """Send the second refinement to the helper once it is sure to be needed."""
        if ahead or value - todo[0].key[1] <= todo[0].key[1] - todo[1].key[1]:
            return
        helper = current(problem)
        if helper is not None:
            helper.submit("refine", todo[1].positions)
            ahead.append(helper)

    for j, out in enumerate(todo):
        if pairs:
            top = max(r.objective for _, r in pairs)
            gained = pairs[0][1].objective - pairs[0][1].initial_objective
            if top >= GLOBAL_MAX or top - out.key[1] >= 2.0 * gained:
                break  # the global maximum, or the next one cannot win
        if ahead and j == 1:
            helper = ahead.pop()
            while progress is not None and not helper.ready(0.2):
                progress(0)  # (a bar keeps moving while the helper refines)
            refined = helper.result("refine", out.positions)
        else:
            on_value = watch if j == 0 and len(todo) > 1 else None
            refined = refine_exact(problem, out.positions, progress=progress, on_value=on_value)
        pairs.append((out, refined))
    if ahead:  # not refined after all (the global maximum, or the rule's rounding)
        ahead.pop().abandon()
    return max(pairs, key=lambda p: p[1].objective)


def _refine_best(
    problem: PlacementProblem,
    outcomes: list[_StartOutcome],
    progress: Callable[[int], Any] | None = None,
) -> tuple[_StartOutcome, Refinement, Status, str]:
    """The refined best outcome, its refinement, status and message text
    (``progress`` passed to :func:`refine_exact`)."""
    best, refined = _refine_outcomes(problem, outcomes, progress)
    status, text = best.status, best.text
    if status is None:  # a warm start refined without an NLP stage
        status, text = Status.OPTIMAL, "no NLP stage run on it"
    text += (
        f"; refined on the exact objective: {refined.initial_objective:.6f} -> "
        f"{refined.objective:.6f} ({refined.gradient_steps} gradient steps, "
        f"{refined.pattern_moves} pattern moves, {refined.global_moves} relocations/swaps)"
    )
    if refined.certified:
        text += ", a certified local maximum"
    else:
        text += ", stopped by its limits before certifying a local maximum"
        if status is Status.OPTIMAL:
            status = Status.OPTIMAL_INACCURATE
    return best, refined, status, text


def _usable_at_limit(
    method: PlacementMethod,
    best: _StartOutcome,
    refined: Refinement | None,
    status: Status,
    violation: float,
) -> str:
    """The message of a feasible placement whose best start stopped at the
    solver's limit (status ``LIMIT_REACHED``, kept) and that the exact
    refinement then climbed: what it means first, the solver's details after.
    ``""`` for any other result (its message is the solver's text)."""
    if refined is None or status is not Status.LIMIT_REACHED or violation > 0:
        return ""
    limit = "time" if "time" in best.text.split(";")[0].lower() else "iteration"
    climb = f"{refined.initial_objective:.6f} -> {refined.objective:.6f}"
    if refined.certified:
        verdict = (
            f"the exact refinement then reached a certified local maximum ({climb}): "
            "the placement is usable"
        )
    else:
        verdict = (
            f"the exact refinement then stopped by its limits ({climb}) before certifying "
            "a local maximum: the placement is feasible and usable, perhaps not a local maximum"
        )
    return (
        f"{method}: start {best.label} stopped at its {limit} limit; {verdict} "
        f"(solver: {best.text}; refinement: {refined.gradient_steps} gradient steps, "
        f"{refined.pattern_moves} pattern moves, {refined.global_moves} relocations/swaps)"
    )


def _final_message(
    method: PlacementMethod,
    best: _StartOutcome,
    refined: Refinement | None,
    status: Status,
    text: str,
    violation: float,
    outcomes: list[_StartOutcome],
) -> tuple[str, Status]:
    """The result's message and final status."""
    message = _usable_at_limit(method, best, refined, status, violation)
    message = message or f"{method}: start {best.label}: {text}"
    if violation > 0:
        message += f"; no feasible placement found (violation {violation:.3g} m)"
        status = Status.INFEASIBLE
    failed = [o.label for o in outcomes if o.status is Status.SOLVER_ERROR]
    if failed:
        message += f"; {method} failed on {len(failed)} of {len(outcomes)} starts"
    return message, status
