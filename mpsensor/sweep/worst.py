r"""A worst-case search for Theorem 4.1's bound: :func:`worst_case_search`.

Random targets sample the bound; this attacks it.  For one game's
parameters :math:`(L, r, k, M, N, \dots)` every target enters at
:math:`t = 0` (simultaneous entry) at :math:`V_{\tau,\min}`, and
:func:`scipy.optimize.differential_evolution` chooses the entry points and
headings that maximise :math:`t_f / T_u` (corrected :math:`T_u`, the spec's
speeds); each evaluation is one game (:func:`mpsensor.sweep.play_game`).

Decision variables, two per target: the arc length :math:`s \in [0, 4L)`
of the entry point along the perimeter (counter-clockwise from the origin:
bottom, right, top, left side) and the heading offset from the inward
normal of that side, in :math:`[-(\pi/2 - 10^{-3}), \pi/2 - 10^{-3}]`.

Objective of one game: :math:`t_f / T_u` if it ended; if it did not,
:math:`t_{\max} / T_u` (the game outlasted its limit: a termination
failure, at least as bad as any game that ended) unless a target left S
(``target_motion = "cross"``: outside the theorem's premise, scored 0).
The budget is DE's: ``max(5, popsize * 2M)`` games per generation (scipy's
population has at least 5 members), ``maxiter + 1`` generations (no early
stop: ``tol = 0``); seeded.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import functools
import math
import multiprocessing
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import optimize

from mpsensor._validation import check_instance, check_int, check_rng
from mpsensor.geometry import INWARD_HEADINGS, SQUARE_SIDES
from mpsensor.status import SolverResult, SolverStats, from_scipy
from mpsensor.sweep.games import TargetSpec, _entry_point
from mpsensor.sweep.params import GameParams
from mpsensor.sweep.run import play_game

__all__ = ["WorstCaseResult", "targets_of", "worst_case_search"]

#: The heading offsets stay this far (rad) inside the inward half-circle.
_EDGE = 1e-3
#: Perimeter sides in the order of the arc length s.
_ARC_SIDES = ("bottom", "right", "top", "left")


def _entry(s: float, side: float) -> tuple[tuple[float, float], str]:
    s = float(s) % (4.0 * side)
    q = min(int(s // side), 3)
    name = _ARC_SIDES[q]
    return _entry_point(name, s - q * side, side), name


def targets_of(x: np.ndarray, params: GameParams) -> list[TargetSpec]:
    """The targets of a decision vector (module docstring): all at
    ``v_target_min``, entering at ``t = 0``.

    Parameters
    ----------
    x : ndarray, shape (2 M,)
        ``[s_1, offset_1, s_2, offset_2, ...]``.
    params : GameParams
        The game's parameters (``side``, ``v_target_min``).

    Returns
    -------
    list of TargetSpec
    """
    side = float(params.side)
    out = []
    for s, offset in np.asarray(x, dtype=float).reshape(-1, 2):
        point, name = _entry(s, side)
        heading = INWARD_HEADINGS[SQUARE_SIDES.index(name)] + float(offset)
        out.append(TargetSpec(point, heading, float(params.v_target_min), 0.0))
    return out


def _score(record: Mapping[str, Any]) -> float:
    """t_f / T_u of a game's record (module docstring for the games that did not end)."""
    t_u = record.get("t_u_corrected")
    if record.get("error") is not None or not t_u:
        return 0.0
    if record.get("terminated"):
        return float(record["t_f"]) / t_u
    if record.get("escapes"):
        return 0.0  # a target left S: outside the premise
    return float(record["end_time"]) / t_u


def _objective(x: np.ndarray, params: GameParams) -> float:
    """-(t_f / T_u) of the game with the targets of ``x`` (DE minimises)."""
    return -_score(play_game(params, targets_of(x, params)))


@dataclass(frozen=True, kw_only=True)
class WorstCaseResult(SolverResult):
    r"""The worst game a search found.

    Attributes
    ----------
    label : str
        ``"L=10 r=2.5 k=3 M=1 N=9 reflect theorem"``.
    params : GameParams
        The game's parameters (``target_interval`` 0).
    seed : int
    budget : int
        Games DE may play: ``max(5, popsize * 2M) * (maxiter + 1)``.
    evaluations : int
        Games it played.
    ratio : float
        The largest :math:`t_f / T_u` found (the objective).
    best : dict
        Its game: ``ratio``, ``terminated``, ``t_f``, ``end_time``,
        ``t_u_corrected``, ``t_u_realised``, ``ratio_realised``, ``escapes``,
        ``entry_points``, ``headings`` (rad), ``speed``, ``x``.
    history : tuple of float
        The best ratio after each generation.
    status, message, stats
        From :func:`mpsensor.status.from_scipy` (a search that used its
        whole budget is ``LIMIT_REACHED``).
    """

    label: str
    params: GameParams
    seed: int
    budget: int
    evaluations: int
    ratio: float
    best: dict[str, Any]
    history: tuple[float, ...] = field(default=())

    def to_dict(self) -> dict[str, Any]:
        """Plain data (the worst-case JSON that :func:`mpsensor.sweep.report` reads)."""
        return {
            "label": self.label,
            "params": self.params.to_dict(),
            "seed": self.seed,
            "budget": self.budget,
            "evaluations": self.evaluations,
            "ratio": self.ratio,
            "best": dict(self.best),
            "history": list(self.history),
            "status": str(self.status),
            "message": self.message,
        }


def _label(p: GameParams) -> str:
    return (
        f"L={p.side:g} r={p.radius:g} k={p.k} M={p.n_targets} N={p.n_sensors} "
        f"{p.target_motion} {p.layout}"
    )


def worst_case_search(
    params: GameParams,
    *,
    maxiter: int = 10,
    popsize: int = 8,
    seed: int = 0,
    workers: int = 1,
) -> WorstCaseResult:
    r"""Search the entry points and headings that maximise :math:`t_f / T_u`.

    Parameters
    ----------
    params : GameParams
        One element of :meth:`mpsensor.sweep.SweepSpec.games` (its targets
        are replaced; ``target_interval`` is set to 0).
    maxiter : int
        DE generations after the initial population (>= 0).
    popsize : int
        DE's population multiplier (>= 2): ``max(5, popsize * 2M)`` games
        per generation.
    seed : int
        DE's seed (>= 0): the search is deterministic.
    workers : int
        Processes that play a generation's games (1: in this process).

    Returns
    -------
    WorstCaseResult

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        For a bad budget, seed or parameter set.
    """
    maxiter = check_int("maxiter", maxiter, minimum=0, maximum=10_000)
    popsize = check_int("popsize", popsize, minimum=2, maximum=1_000)
    seed = check_int("seed", seed, minimum=0)
    workers = check_int("workers", workers, minimum=1, maximum=1_024)
    check_instance("params", params, GameParams, "the parameters of one game (SweepSpec.games())")
    p = dataclasses.replace(params, target_interval=0.0)
    side, m = float(p.side), int(p.n_targets)
    dim = 2 * m
    budget = max(5, popsize * dim) * (maxiter + 1)  # scipy's population has >= 5 members
    bounds = [(0.0, 4.0 * side), (-(math.pi / 2 - _EDGE), math.pi / 2 - _EDGE)] * m
    history: list[float] = []

    def record(intermediate_result: optimize.OptimizeResult) -> None:
        history.append(-float(intermediate_result.fun))

    t0 = time.perf_counter()
    res = _evolve(
        functools.partial(_objective, params=p), bounds, maxiter, popsize, seed, workers, record
    )
    best = _best(p, res)
    return WorstCaseResult(
        label=_label(p),
        params=p,
        seed=seed,
        budget=budget,
        evaluations=int(res.nfev),
        ratio=-float(res.fun),
        best=best,
        history=tuple(history),
        status=from_scipy(res),
        message=f"differential_evolution: {res.message}",
        stats=SolverStats(
            "differential_evolution", iterations=int(res.nit), wall_time=time.perf_counter() - t0
        ),
    )


def _evolve(
    func: Any,
    bounds: list[tuple[float, float]],
    maxiter: int,
    popsize: int,
    seed: int,
    workers: int,
    callback: Any,
) -> optimize.OptimizeResult:
    """Run scipy's differential evolution (no early stop, no polish), in a
    spawned process pool if ``workers > 1``."""
    pool = None
    kw: dict[str, Any] = {}
    if workers > 1:
        pool = cf.ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
        kw = {"workers": pool.map, "updating": "deferred"}
    try:
        return optimize.differential_evolution(
            func,
            bounds,
            maxiter=maxiter,
            popsize=popsize,
            tol=0.0,
            atol=0.0,
            polish=False,
            init="latinhypercube",
            seed=check_rng("seed", seed),
            callback=callback,
            **kw,
        )
    finally:
        if pool is not None:
            pool.shutdown()


def _best(p: GameParams, res: optimize.OptimizeResult) -> dict[str, Any]:
    """The game at DE's best decision vector, replayed, as the result's ``best``."""
    rec = play_game(p, targets_of(res.x, p))
    targets = targets_of(res.x, p)
    t_u_real = rec.get("t_u_realised")
    return {
        "ratio": _score(rec),
        "terminated": rec.get("terminated"),
        "t_f": rec.get("t_f"),
        "end_time": rec.get("end_time"),
        "t_u_corrected": rec.get("t_u_corrected"),
        "t_u_realised": t_u_real,
        "ratio_realised": (rec["t_f"] / t_u_real if rec.get("terminated") and t_u_real else None),
        "escapes": rec.get("escapes"),
        "entry_points": [list(t.entry_point) for t in targets],
        "headings": [t.heading for t in targets],
        "speed": float(p.v_target_min),
        "x": [float(v) for v in res.x],
        "error": rec.get("error"),
    }
