r"""A worst-case search for Theorem 4.1's bound: :func:`worst_case_search`.

Random targets sample the bound; this attacks it.  For one cell's
parameters :math:`(L, r, k, M, N, \dots)` (its timing: target ``j`` enters
at ``j * target_interval``), :func:`scipy.optimize.differential_evolution`
chooses the targets that maximise :math:`t_f / T_u` (corrected :math:`T_u`,
the spec's speeds) over the paper's full prior; each evaluation is one game
(:func:`mpsensor.sweep.play_game`).

Decision variables per target: the arc length :math:`s \in [0, 4L)` of the
entry point along the perimeter (counter-clockwise from the origin:
bottom, right, top, left side; corners included), the heading offset from
the inward normal of that side in :math:`[-(\pi/2 - 10^{-9}), \pi/2 -
10^{-9}]`, and the speed in :math:`[V_{\tau,\min}, V_{\tau,\max}]` (no
variable when the two are equal).  Every game of the random sample of the
cell (either prior) is a point of this space.

**Started from the sample.**  Given the records of the cell's random games
(``sample``), the search plays at the seed of the worst of them and puts
the ``starts`` worst games' targets, exactly, in the initial population of
every optimiser seed (the rest: a seeded Latin hypercube); DE keeps the best
member, so the result is at least the sample's worst :math:`t_f / T_u`
(the first start replays the worst game itself).

Objective of one game: :math:`t_f / T_u` if it ended; otherwise (a target
still in S at :math:`c\,T_u`, or one that left S: not captured before
leaving) :math:`c = t_{\max} / T_u`, *censored*: the game's true ratio is at
least that.  The budget is DE's: ``max(5, popsize * D)`` games per
generation (``D`` decision variables; scipy's population has at least 5
members), ``maxiter + 1`` generations (no early stop: ``tol = 0``), per
optimiser seed.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import functools
import math
import multiprocessing
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import optimize
from scipy.stats import qmc

from mpsensor import budget
from mpsensor._validation import check_instance, check_int, fail
from mpsensor.errors import InvalidArgumentError
from mpsensor.geometry import INWARD_HEADINGS, SQUARE_SIDES
from mpsensor.sim.limits import check_work, estimate_work
from mpsensor.status import SolverResult, SolverStats, Status
from mpsensor.sweep.games import TargetSpec, _entry_point, make_game, random_targets
from mpsensor.sweep.motion_options import options_label
from mpsensor.sweep.params import PARAM_KEYS, GameParams
from mpsensor.sweep.run import _bounds, play_game

__all__ = ["WorstCaseResult", "score", "targets_of", "vector_of", "worst_case_search"]

#: The heading offsets stay this far (rad) inside the inward half-circle.
_EDGE = 1e-9
#: Perimeter sides in the order of the arc length s.
_ARC_SIDES = ("bottom", "right", "top", "left")
#: A decision vector within this of a start's is that start (its exact targets).
_SAME = 1e-9


def _entry(s: float, side: float) -> tuple[tuple[float, float], str]:
    s = float(s) % (4.0 * side)
    q = min(int(s // side), 3)
    name = _ARC_SIDES[q]
    return _entry_point(name, s - q * side, side), name


def _free_speed(params: GameParams) -> bool:
    return float(params.v_target_max) > float(params.v_target_min)


def _width(params: GameParams) -> int:
    """Decision variables per target."""
    return 3 if _free_speed(params) else 2


def targets_of(x: np.ndarray | Sequence[float], params: GameParams) -> list[TargetSpec]:
    """The targets of a decision vector (module docstring); target ``j``
    enters at ``j * target_interval``.

    Parameters
    ----------
    x : array_like, shape (D M,)
        ``[s_1, offset_1, (speed_1,) s_2, ...]``; the speed only when
        ``v_target_min < v_target_max`` (else every target at that speed).
    params : GameParams
        The game's parameters (``side``, the speeds, ``target_interval``).

    Returns
    -------
    list of TargetSpec
    """
    side, w = float(params.side), _width(params)
    out = []
    for j, row in enumerate(np.asarray(x, dtype=float).reshape(-1, w)):
        point, name = _entry(row[0], side)
        heading = INWARD_HEADINGS[SQUARE_SIDES.index(name)] + float(row[1])
        speed = float(row[2]) if w == 3 else float(params.v_target_min)
        out.append(TargetSpec(point, heading, speed, j * float(params.target_interval)))
    return out


def vector_of(targets: Sequence[TargetSpec], params: GameParams) -> np.ndarray:
    """The decision vector of some targets (the inverse of :func:`targets_of`,
    up to rounding).

    Parameters
    ----------
    targets : sequence of TargetSpec
        On the boundary of S.
    params : GameParams

    Returns
    -------
    ndarray, shape (D M,)
    """
    side, w = float(params.side), _width(params)
    out = []
    for t in targets:
        x, y = t.entry_point
        if y == 0.0 and x < side:
            q, along = 0, x
        elif x == side and y < side:
            q, along = 1, y
        elif y == side and x > 0.0:
            q, along = 2, side - x
        else:
            q, along = 3, side - y
        normal = INWARD_HEADINGS[SQUARE_SIDES.index(_ARC_SIDES[q])]
        offset = math.remainder(float(t.heading) - normal, 2.0 * math.pi)
        row = [q * side + along, offset] + ([float(t.speed)] if w == 3 else [])
        out += row
    return np.array(out, dtype=float)


def score(record: Mapping[str, Any]) -> tuple[float, bool]:
    """(:math:`t_f / T_u`, censored?) of a game's record (module docstring)."""
    t_u = record.get("t_u_corrected")
    if record.get("error") is not None or not t_u:
        return 0.0, False
    if record.get("terminated"):
        return float(record["t_f"]) / t_u, False
    limit = record.get("t_max_used") or record.get("end_time") or 0.0
    return float(limit) / t_u, True


def _objective(x: np.ndarray, params: GameParams, starts: tuple) -> float:
    """-(t_f / T_u) of the game with the targets of ``x`` (DE minimises)."""
    return -score(play_game(params, _targets(x, params, starts)))[0]


def _targets(x: np.ndarray, params: GameParams, starts: tuple) -> list[TargetSpec]:
    """The targets of ``x``: a start's own (exact) targets when ``x`` is that start."""
    tol = _SAME * max(1.0, float(params.side))
    for xs, targets in starts:
        if len(xs) == len(x) and np.max(np.abs(np.asarray(x) - xs)) <= tol:
            return list(targets)
    return targets_of(x, params)


@dataclass(frozen=True, kw_only=True)
class WorstCaseResult(SolverResult):
    r"""The worst game a search found.

    Attributes
    ----------
    label : str
        ``"L=10 r=2.5 k=3 M=1 N=9 reflect theorem full"``.
    params : GameParams
        The game's parameters (the seed of the sample's worst game).
    seeds : tuple of int
        The optimiser seeds.
    budget : int
        Games DE may play, over every seed.
    evaluations : int
        Games it played (the replay of the best aside).
    ratio : float
        The largest :math:`t_f / T_u` found (censored at :math:`c` when the
        game did not end: ``best["censored"]``).
    sample_worst : float or None
        The largest :math:`t_f / T_u` of the random sample it started from
        (censored at :math:`c` likewise); ``ratio >= sample_worst``.
    per_seed : tuple of float
        The best ratio of each optimiser seed.
    best : dict
        Its game: ``ratio``, ``censored``, ``terminated``, ``t_f``,
        ``end_time``, ``t_u_corrected``, ``t_u_realised``,
        ``ratio_realised``, ``escapes``, ``entry_points``, ``headings``
        (rad), ``speeds``, ``x``.
    history : tuple of float
        The best ratio after each generation, seed after seed.
    status, message, stats
        ``LIMIT_REACHED`` (the whole budget is used).
    """

    label: str
    params: GameParams
    seeds: tuple[int, ...]
    budget: int
    evaluations: int
    ratio: float
    sample_worst: float | None = None
    per_seed: tuple[float, ...] = ()
    best: dict[str, Any]
    history: tuple[float, ...] = field(default=())

    def to_dict(self) -> dict[str, Any]:
        """Plain data (the worst-case JSON that :func:`mpsensor.sweep.report` reads)."""
        return {
            "label": self.label,
            "params": self.params.to_dict(),
            "seeds": list(self.seeds),
            "budget": self.budget,
            "evaluations": self.evaluations,
            "ratio": self.ratio,
            "sample_worst": self.sample_worst,
            "per_seed": list(self.per_seed),
            "best": dict(self.best),
            "history": list(self.history),
            "status": str(self.status),
            "message": self.message,
        }


def _label(p: GameParams) -> str:
    return (
        f"L={p.side:g} r={p.radius:g} k={p.k} M={p.n_targets} N={p.n_sensors} "
        f"{p.target_motion} {p.layout} {p.target_prior}"
        + (f" {options_label(p.motion_options, sep='=')}" if p.motion_options else "")
    )


def _cell_of(p: GameParams) -> dict[str, Any]:
    """The parameters that make a cell (all but the seed and the prior)."""
    return {k: getattr(p, k) for k in PARAM_KEYS if k not in ("seed", "target_prior")}


def _starts(
    params: GameParams, sample: Sequence[Mapping[str, Any]], count: int
) -> tuple[GameParams, float | None, list[tuple[np.ndarray, list[TargetSpec]]]]:
    """The search's parameters (the worst game's seed), the sample's worst
    ratio and the ``count`` worst games as (vector, exact targets)."""
    if not sample:
        return params, None, []
    games = []
    for i, rec in enumerate(sample):
        if not isinstance(rec, Mapping):
            fail(f"sample[{i}]", "must be a game's record (a mapping)", rec)
        p = GameParams.from_dict(rec)
        if _cell_of(p) != _cell_of(params):
            fail(f"sample[{i}]", "must be a game of the cell of params (all but the seed)", p)
        if rec.get("error") is None and rec.get("t_u_corrected"):
            games.append((score(rec)[0], -int(p.seed), p))
    if not games:
        return params, None, []
    games.sort(key=lambda g: (g[0], g[1]), reverse=True)
    worst = games[0][2]
    out = []
    for _, _, p in games[:count]:
        targets = random_targets(p)
        out.append((vector_of(targets, params), targets))
    return dataclasses.replace(params, seed=worst.seed, game_id=""), games[0][0], out


def worst_case_search(
    params: GameParams,
    *,
    sample: Sequence[Mapping[str, Any]] = (),
    starts: int = 5,
    maxiter: int = 14,
    popsize: int = 8,
    seeds: Sequence[int] = (0, 1, 2),
    workers: int = 1,
) -> WorstCaseResult:
    r"""Search the targets that maximise :math:`t_f / T_u` (module docstring).

    Parameters
    ----------
    params : GameParams
        One game of the cell (:meth:`mpsensor.sweep.SweepSpec.games`; its
        targets are replaced, its seed too when ``sample`` is given).
    sample : sequence of dict
        Records of the cell's random games (:func:`mpsensor.sweep.play_game`);
        the search starts from the worst and finds at least its ratio.
    starts : int
        How many of the sample's worst games seed each initial population (>= 1).
    maxiter : int
        DE generations after the initial population (>= 0).  The defaults
        play ``24 * 15 * 3 = 1080`` games for one target with a speed range
        (the issue's ">= 1,000 games per cell").
    popsize : int
        DE's population multiplier (>= 2): ``max(5, popsize * D)`` games per
        generation.
    seeds : sequence of int
        Optimiser seeds (>= 0, at least one; default three): the search is
        deterministic.
    workers : int
        Processes that play a generation's games (1: in this process).

    Returns
    -------
    WorstCaseResult

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        For a bad budget, seed, sample or parameter set; for a search above
        the work budget (:data:`mpsensor.budget.MAX_SEARCH_WORK`: its games x
        the work of one, :data:`mpsensor.budget.MAX_STEP_WORK` units; lower
        ``maxiter``, ``popsize`` or ``seeds``, or raise
        ``MPSENSOR_WORK_BUDGET``) or one of its games above the game budget.
    """
    maxiter = check_int("maxiter", maxiter, minimum=0, maximum=10_000)
    popsize = check_int("popsize", popsize, minimum=2, maximum=1_000)
    starts = check_int("starts", starts, minimum=1, maximum=1_000)
    workers = check_int("workers", workers, minimum=1, maximum=1_024)
    if isinstance(seeds, (str, bytes)) or not isinstance(seeds, Sequence) or not seeds:
        fail("seeds", "must be a non-empty sequence of seeds", seeds)
    seeds = tuple(check_int("seeds", s, minimum=0) for s in seeds)
    check_instance("params", params, GameParams, "the parameters of one game (SweepSpec.games())")
    if isinstance(sample, Mapping) or not isinstance(sample, Sequence):
        fail("sample", "must be a sequence of game records", sample)
    p, sample_worst, begun = _starts(params, sample, starts)
    side, m = float(p.side), int(p.n_targets)
    w = _width(p)
    speed = [(float(p.v_target_min), float(p.v_target_max))] if w == 3 else []
    bounds = [(0.0, 4.0 * side), (-(math.pi / 2 - _EDGE), math.pi / 2 - _EDGE), *speed] * m
    lo, hi = np.array(bounds).T
    size = max(5, popsize * w * m)
    games = size * (maxiter + 1) * len(seeds) + 1  # and the replay of the best
    work = _game_work(p)
    if work is not None:
        budget.check_search(games, work, maxiter)
    frozen = tuple((np.clip(x, lo, hi), t) for x, t in begun)
    func = functools.partial(_objective, params=p, starts=frozen)
    history: list[float] = []
    per_seed, results, evaluations = [], [], 0
    t0 = time.perf_counter()
    for seed in seeds:
        init = qmc.LatinHypercube(d=len(bounds), seed=seed).random(size)
        init = lo + init * (hi - lo)
        for i, (x, _) in enumerate(frozen[:size]):
            init[i] = x
        res = _evolve(func, bounds, maxiter, init, seed, workers, history)
        per_seed.append(-float(res.fun))
        results.append(res)
        evaluations += int(res.nfev)
    best_res = results[int(np.argmax(per_seed))]
    best = _best(p, best_res.x, frozen)
    return WorstCaseResult(
        label=_label(p),
        params=p,
        seeds=seeds,
        budget=size * (maxiter + 1) * len(seeds),
        evaluations=evaluations,
        ratio=max(per_seed),
        sample_worst=sample_worst,
        per_seed=tuple(per_seed),
        best=best,
        history=tuple(history),
        status=Status.LIMIT_REACHED,
        message=f"differential_evolution, seeds {list(seeds)}: {best_res.message}",
        stats=SolverStats(
            "differential_evolution",
            iterations=sum(int(r.nit) for r in results),
            wall_time=time.perf_counter() - t0,
        ),
    )


def _game_work(params: GameParams) -> float | None:
    """Units of work of one game of a search (:func:`mpsensor.sim.limits.estimate_work`).

    Its targets at the top speed ``v_target_max`` (the most detection
    events); ``t_max`` as :func:`mpsensor.sweep.play_game` sets it.

    Parameters
    ----------
    params : GameParams

    Returns
    -------
    float or None
        None when the game cannot be built for another reason than an
        argument (every game of the search then fails as a record, as before).

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        When one game is above the game budget (:data:`mpsensor.budget.MAX_STEP_WORK`)
        or its parameters break a rule of the game.
    """
    try:
        top = float(params.v_target_max)
        scenario = make_game(params, [t._replace(speed=top) for t in random_targets(params)])
        t_max = params.t_max
        if t_max is None:
            t_max = float(params.t_max_factor) * _bounds(params)["t_u_corrected"]
        config = params.game_config(t_max)
    except InvalidArgumentError:
        raise  # one line naming the value: every game of the search would fail with it
    except (ValueError, TypeError, ArithmeticError):
        return None
    check_work(scenario, config)
    return estimate_work(scenario, config).game_work


def _evolve(
    func: Any,
    bounds: list[tuple[float, float]],
    maxiter: int,
    init: np.ndarray,
    seed: int,
    workers: int,
    history: list[float],
) -> optimize.OptimizeResult:
    """Run scipy's differential evolution from ``init`` (no early stop, no
    polish), in a spawned process pool if ``workers > 1``."""
    pool = None
    kw: dict[str, Any] = {}
    if workers > 1:
        pool = cf.ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
        kw = {"workers": pool.map, "updating": "deferred"}

    def record(intermediate_result: optimize.OptimizeResult) -> None:
        history.append(-float(intermediate_result.fun))

    try:
        return optimize.differential_evolution(
            func,
            bounds,
            maxiter=maxiter,
            tol=0.0,
            atol=0.0,
            polish=False,
            init=init,
            rng=np.random.default_rng(seed),
            callback=record,
            **kw,
        )
    finally:
        if pool is not None:
            pool.shutdown()


def _best(p: GameParams, x: np.ndarray, starts: tuple) -> dict[str, Any]:
    """The game at DE's best decision vector, replayed, as the result's ``best``."""
    targets = _targets(x, p, starts)
    rec = play_game(p, targets)
    t_u_real = rec.get("t_u_realised")
    ratio, censored = score(rec)
    return {
        "ratio": ratio,
        "censored": censored,
        "terminated": rec.get("terminated"),
        "t_f": rec.get("t_f"),
        "end_time": rec.get("end_time"),
        "t_u_corrected": rec.get("t_u_corrected"),
        "t_u_realised": t_u_real,
        "ratio_realised": (rec["t_f"] / t_u_real if rec.get("terminated") and t_u_real else None),
        "escapes": rec.get("escapes"),
        "entry_points": [list(t.entry_point) for t in targets],
        "headings": [t.heading for t in targets],
        "speeds": [t.speed for t in targets],
        "x": [float(v) for v in x],
        "error": rec.get("error"),
    }
