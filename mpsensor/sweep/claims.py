r"""The claims of Theorem 4.1 and the data's verdict on each (:func:`verdicts`).

A claim is checked on a scope of games (or of their targets); its verdict
is the rate at which it holds with a 95 % interval and up to five
counterexamples.  Games of one target draw (:func:`draw_of`: the same seed
at several :math:`N`, or in several arms) are not independent, so the
interval counts draws, not games (:func:`by_draw`: Clopper-Pearson at the
design effect's effective sample size,
:func:`mpsensor.stats.clustered_proportion`); when every game is its own
draw it is the Wilson interval of :func:`mpsensor.stats.proportion`, exactly.  The
helpers here (:func:`game_within`, :func:`phase_outcome`, :data:`PHASES`)
are the one definition of "within a bound" the report's tables share.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

from mpsensor.sim.outcomes import TargetFate
from mpsensor.stats import (
    IntervalMethod,
    McNemarResult,
    Proportion,
    clustered_proportion,
    mcnemar_exact,
    proportion,
)
from mpsensor.sweep.records import GameRecord, TargetRecord
from mpsensor.sweep.results import ClaimVerdict, StepRow

__all__ = [
    "ALPHA",
    "CLUSTERED_METHOD",
    "PHASES",
    "SLACK",
    "by_draw",
    "censor_factor",
    "censored_ratio",
    "count",
    "draw_of",
    "draws",
    "factor_text",
    "game_within",
    "largest",
    "paired_difference",
    "phase_outcome",
    "rate_text",
    "ratio",
    "verdicts",
    "within_bound",
    "worst_verdicts",
]

#: Below this many draws a clustered interval is flagged as saying little: the
#: degrees-of-freedom factor (z / t_{C-1})^2 of Korn & Graubard is 0.024 at 2
#: draws (an effective sample of 0.048 games), 0.38 at 4, 0.50 at 5
#: (:func:`mpsensor.stats.clustered_proportion`).
FEW_CLUSTERS = 5

#: Relative slack of "t <= bound" (rounding of the recorded times).
SLACK = 1e-9

#: The interval of a rate whose games share draws (:func:`by_draw`):
#: Clopper-Pearson at Korn & Graubard's effective sample size.  Chosen on
#: ``benchmarks/cluster_coverage.py`` (36 cells of clustered Bernoulli data,
#: 1,000 replicates each): coverage at 95 % >= 0.933 in every cell (Wilson
#: at the same n_eff: down to 0.904, at 300 clusters of 11 with p = 0.998,
#: the arms study's shape; a cluster bootstrap: down to 0.086).  Not
#: nominal for rare failures concentrated in few draws: 0.86-0.93 on the
#: hold-out cells with p >= 0.99 (``--holdout``), where too few failing
#: draws estimate the design effect (at the true one: 0.98-0.99).
CLUSTERED_METHOD = IntervalMethod.CLOPPER_PEARSON

#: Significance level of every test of the report (the step's and the arms'
#: McNemar tests): a p-value below it is "significant", any other (0.0525
#: too) is not.
ALPHA = 0.05

#: The phases of App. C: (name, start field, end field, bound, printed bound).
PHASES = (
    ("detect", "t_entry", "t_detect_2", "t_d_bound", "t_d_bound_printed"),
    ("observe", "t_detect_2", "t_fully_observed", "t_o_bound", "t_o_bound_printed"),
    ("capture", "t_fully_observed", "t_capture", "t_c_bound", "t_c_bound_printed"),
)


def within_bound(value: float | None, bound: float | None) -> bool:
    """Whether ``value <= bound`` (within :data:`SLACK`, relative and absolute); False for None."""
    return value is not None and bound is not None and value <= bound * (1 + SLACK) + SLACK


def game_within(r: GameRecord, bound: float | None, *, from_last_entry: bool = False) -> bool:
    """Whether a game ended with :math:`t_f` (or :math:`t_f - t_{last entry}`) within ``bound``."""
    if not r.terminated:
        return False
    value = r.t_f_from_last_entry if from_last_entry else r.t_f
    return within_bound(value, bound)


def count(games: Sequence[GameRecord], test: Callable[[GameRecord], bool]) -> Proportion:
    """The games for which ``test`` holds, as a :class:`~mpsensor.stats.Proportion`."""
    return proportion(sum(bool(test(r)) for r in games), len(games))


def draw_of(r: GameRecord) -> tuple:
    """The target draw of a game (what :func:`mpsensor.sweep.games.random_targets`
    depends on): games with one draw met the same targets, whatever their
    :math:`N`, layout, motion, detection model or reuse."""
    prior = r.target_prior or "restricted"
    spread = None if prior == "full" else r.heading_spread
    return (
        r.seed,
        r.n_targets,
        r.side,
        r.v_target_min,
        r.v_target_max,
        prior,
        spread,
        r.target_interval,
    )


def by_draw(units: Iterable[tuple[Any, bool]]) -> Proportion:
    """The rate of ``(cluster, holds)`` pairs with its interval clustered by cluster.

    Parameters
    ----------
    units : iterable of (hashable, bool)
        Per game (or target): its draw (:func:`draw_of`; of a target, the
        draw and the target's index) and whether the claim holds.

    Returns
    -------
    Proportion
        :func:`mpsensor.stats.clustered_proportion` over the draws
        (:data:`CLUSTERED_METHOD` at the design effect's effective sample
        size), with ``clusters`` the number of draws; when every draw holds
        one unit, :func:`mpsensor.stats.proportion` (Wilson), exactly.
    """
    hits: dict[Any, int] = {}
    sizes: dict[Any, int] = {}
    for key, ok in units:
        hits[key] = hits.get(key, 0) + bool(ok)
        sizes[key] = sizes.get(key, 0) + 1
    if all(m == 1 for m in sizes.values()):  # independent: Wilson, as ever
        return proportion(sum(hits.values()), len(sizes))
    return clustered_proportion(
        list(hits.values()), [sizes[k] for k in hits], method=CLUSTERED_METHOD
    )


def rate_text(p: Proportion, what: str = "games", clusters: str = "draws") -> str:
    """``"0.998 [0.99, 1] by 300 draws (3294/3300 games)"`` of a clustered
    rate, ``p.text()`` of one on independent games."""
    if p.clusters is None:
        return p.text()
    text = f"{p.interval_text()} by {p.clusters} {clusters} ({p.successes}/{p.trials} {what})"
    if p.clusters < FEW_CLUSTERS:  # Korn & Graubard's t factor leaves almost [0, 1]
        text += f"; {p.clusters} {clusters} bound it hardly at all"
    return text


def draws(games: Iterable[GameRecord]) -> int:
    """The effective sample size of a set of games: its distinct target draws
    (:func:`draw_of`; the games of one seed at several N count once)."""
    return len({draw_of(r) for r in games})


def censor_factor(r: GameRecord) -> float | None:
    r""":math:`c` of a game: it ran until :math:`c\,T_u` (corrected): the spec's
    ``t_max_factor``, else ``t_max_used / t_u_corrected``; None if unknown."""
    if r.t_max_factor:
        return float(r.t_max_factor)
    if r.t_max_used and r.t_u_corrected:
        return float(r.t_max_used) / float(r.t_u_corrected)
    return None


def factor_text(games: Iterable[GameRecord]) -> str:
    """``"1.25"`` (or ``"1.25, 2"``) -- the :math:`c` of a set of games."""
    cs = sorted({round(c, 6) for c in (censor_factor(r) for r in games) if c is not None})
    return ", ".join(f"{c:g}" for c in cs) or "c"


def censored_ratio(r: GameRecord) -> tuple[float | None, bool]:
    r"""(:math:`t_f / T_u`, censored?) of a game: a game that did not end (a
    target still in S at :math:`c\,T_u`, or one that left S) counts as
    censored at :math:`c` (its :math:`t_f / T_u` is at least that)."""
    if r.terminated and r.t_f is not None and r.t_u_corrected:
        return r.t_f / r.t_u_corrected, False
    return censor_factor(r), True


def paired_difference(
    a: Sequence[bool], b: Sequence[bool], *, confidence: float = 0.95
) -> tuple[McNemarResult, float | None, float | None, float | None]:
    r"""The paired comparison of two arms on the same draws.

    Parameters
    ----------
    a, b : sequence of bool
        The outcome of each draw under arm A and arm B.
    confidence : float

    Returns
    -------
    test : McNemarResult
        The exact McNemar test (:func:`mpsensor.stats.mcnemar_exact`).
    difference : float or None
        :math:`\hat p_B - \hat p_A = (n_{B\,only} - n_{A\,only}) / n`.
    low, high : float or None
        Its interval, exact conditional on the :math:`d` discordant pairs:
        :math:`(2	heta - 1)\,d / n` at the ends of the Clopper-Pearson
        interval of :math:`	heta = n_{B\,only} / d`; with :math:`d = 0`,
        :math:`\pm` the Clopper-Pearson upper end of the discordance rate
        :math:`0/n`.  None without pairs.
    """
    test = mcnemar_exact(a, b)
    n, d = test.pairs, test.a_only + test.b_only
    if n == 0:
        return test, None, None, None
    diff = (test.b_only - test.a_only) / n
    if d == 0:
        up = proportion(0, n, confidence=confidence, method=IntervalMethod.CLOPPER_PEARSON).high
        return test, diff, -float(up), float(up)
    theta = proportion(test.b_only, d, confidence=confidence, method=IntervalMethod.CLOPPER_PEARSON)
    return test, diff, (2 * theta.low - 1) * d / n, (2 * theta.high - 1) * d / n


def ratio(r: GameRecord, bound: float | None) -> float | None:
    """:math:`t_f / \\text{bound}` of a game that ended, else None."""
    if not r.terminated or r.t_f is None or not bound:
        return None
    return r.t_f / bound


def largest(values: Iterable[float | None]) -> float | None:
    """The largest value that is not None (None if there is none)."""
    vals = [v for v in values if v is not None]
    return max(vals) if vals else None


def phase_outcome(
    r: GameRecord, o: TargetRecord, start: str, end: str, bound: float | None
) -> tuple[bool | None, float | None]:
    """(within the bound?, phase time) of one target's phase of :data:`PHASES`.

    ``start``/``end`` name the :class:`~mpsensor.sweep.records.TargetRecord`
    times of the phase.  A phase that did not finish counts as beyond the
    bound when the target stayed in the game longer than the bound after it
    began; (None, None) when it left the game before that (or the phase
    never began).
    """
    t0, t1 = getattr(o, start), getattr(o, end)
    if t0 is None or bound is None:
        return None, None
    if t1 is not None:
        return within_bound(t1 - t0, bound), t1 - t0
    if o.fate is TargetFate.NOT_ENTERED:
        return None, None
    left = o.t_end if o.t_end is not None else r.end_time
    if left is not None and left - t0 > bound * (1 + SLACK) + SLACK:
        return False, None  # still unfinished when the bound ran out
    return None, None


def _verdict_text(p: Proportion, what: str, detail: str = "") -> str:
    if p.trials == 0:
        return f"no {what} in scope"
    clusters = "draws" if what == "games" else "drawn targets"
    rate = rate_text(p, what, clusters)
    if p.successes == p.trials:
        return f"holds in every {what[:-1]} ({rate})"
    return f"fails in {p.trials - p.successes} of {p.trials} {what}{detail} (holds: {rate})"


def _claim(
    claim: str,
    statement: str,
    scope: str,
    games: Sequence[GameRecord],
    test: Callable[[GameRecord], bool],
) -> ClaimVerdict:
    p = by_draw((draw_of(r), test(r)) for r in games)
    failed = [r for r in games if not test(r)]
    bad = [r.game_id for r in failed][:5]
    unended = sum(not r.terminated for r in failed)
    c = factor_text(games)
    detail = f": not ended by {c} T_u" if failed and "termination" in claim else ""
    if failed and "termination" not in claim:
        detail = f": {unended} not ended by {c} T_u, {len(failed) - unended} ended late"
    return ClaimVerdict(
        claim=claim,
        statement=statement,
        scope=scope,
        holds=p,
        verdict=_verdict_text(p, "games", detail),
        counterexamples=tuple(bad),
        k=_k_of(games),
        effective_n=draws(games),
    )


def _k_of(games: Sequence[GameRecord]) -> int | None:
    """The k of a scope when it is one."""
    ks = {r.k for r in games}
    return ks.pop() if len(ks) == 1 else None


def _phase_claim(
    claim: str, statement: str, scope: str, games: Sequence[GameRecord], phase: int, printed: bool
) -> ClaimVerdict:
    _, start, end, b_corr, b_print = PHASES[phase]
    ok, bad = [], []
    for r in games:
        bound = getattr(r, b_print if printed else b_corr)
        for o in r.target_records():
            within, _ = phase_outcome(r, o, start, end, bound)
            if within is None:
                continue
            ok.append(((draw_of(r), o.target), within))
            if not within and r.game_id not in bad:
                bad.append(r.game_id)
    p = by_draw(ok)
    seen = {key for key, _ in ok}
    return ClaimVerdict(
        claim=claim,
        statement=statement,
        scope=scope,
        holds=p,
        verdict=_verdict_text(p, "targets"),
        counterexamples=tuple(bad[:5]),
        k=_k_of(games),
        effective_n=len(seen),
    )


def verdicts(
    games: Sequence[GameRecord], scope_name: str, prefix: str, steps: Sequence[StepRow]
) -> list[ClaimVerdict]:
    """The verdict on every claim of Theorem 4.1 for one scope of games.

    Parameters
    ----------
    games : sequence of GameRecord
        The scope (e.g. the in-scope games, of one :math:`k`: the
        report never pools across :math:`k`), errors excluded.
    scope_name : str
        Its name in the verdicts' ``scope``.
    prefix : str
        Put before every claim id (``"all: "``).
    steps : sequence of StepRow
        The step rows of the scope's groups.

    Returns
    -------
    list of ClaimVerdict
    """
    ge = [r for r in games if r.n_sensors >= r.n_min]
    lt = [r for r in games if r.n_sensors < r.n_min]
    scope = f"{scope_name}, N >= N_min (eq. 4.1)"
    return [
        *_game_claims(games, ge, scope_name, prefix),
        *_phase_claims(ge, scope, prefix),
        _claim(
            prefix + "t_f <= T_l",
            "eq. (4.5): with N >= N_l the game ends within T_l (largest such ell, corrected)",
            f"{scope_name}, N >= N_l",
            [r for r in ge if r.ell is not None],
            lambda r: game_within(r, r.t_ell),
        ),
        _below_n_min(lt, scope_name, prefix),
        _step_verdict(steps, scope_name, prefix, _k_of(games)),
    ]


def _game_claims(
    games: Sequence[GameRecord], ge: Sequence[GameRecord], scope_name: str, prefix: str
) -> list[ClaimVerdict]:
    """The claims on whole games with N >= N_min: termination and t_f <= T_u."""
    ge_x = [
        r for r in games if r.n_sensors >= (r.n_min_exception if r.n_min_exception else r.n_min)
    ]
    scope = f"{scope_name}, N >= N_min (eq. 4.1)"
    return [
        _claim(
            prefix + "termination",
            "Thm 4.1: with N >= N_min (4.1) the game terminates (every target captured)",
            scope,
            ge,
            lambda r: bool(r.terminated),
        ),
        _claim(
            prefix + "termination (App. C N_min)",
            "the same with N >= N_min decreased by one when 2L/r is an integer (App. C)",
            f"{scope_name}, N >= N_min with App. C's exception",
            ge_x,
            lambda r: bool(r.terminated),
        ),
        _claim(
            prefix + "t_f <= T_u",
            "eq. (4.2)-(4.3), corrected (errata B3, B4, B7, B8): t_f <= T_u",
            scope,
            ge,
            lambda r: game_within(r, r.t_u_corrected),
        ),
        _claim(
            prefix + "t_f <= T_u printed",
            "eq. (4.2)-(4.3) as printed: t_f <= T_u",
            scope,
            ge,
            lambda r: game_within(r, r.t_u_printed),
        ),
        _claim(
            prefix + "t_f <= T_u after last entry",
            "App. C counts from 'after all targets are in S': t_f - t_last_entry <= T_u",
            scope,
            ge,
            lambda r: game_within(r, r.t_u_corrected, from_last_entry=True),
        ),
        _claim(
            prefix + "t_f <= T_u realised speeds",
            "T_u (corrected) with the game's realised target and pursuer speeds",
            scope,
            ge,
            lambda r: game_within(r, r.t_u_realised),
        ),
    ]


def _phase_claims(ge: Sequence[GameRecord], scope: str, prefix: str) -> list[ClaimVerdict]:
    """The claims on each target's phases (detect, observe, capture)."""
    return [
        _phase_claim(
            prefix + "detect <= dT_d",
            "App. C: two distinct detections within dT_d = (sqrt2 L - 2r) / V_tau,min of entry",
            f"targets of {scope}",
            ge,
            0,
            False,
        ),
        _phase_claim(
            prefix + "observe <= dT_o",
            "(C.4) corrected: the k-th detection within dT_o = ceil((k-2)M/N)(sqrt2 L - r)/V_p "
            "of the second",
            f"targets of {scope}",
            ge,
            1,
            False,
        ),
        _phase_claim(
            prefix + "observe <= dT_o printed",
            "(C.4) as printed: [floor((k-2)M/N) + 1] (sqrt2 L - r) / V_p",
            f"targets of {scope}",
            ge,
            1,
            True,
        ),
        _phase_claim(
            prefix + "capture <= dT_c",
            "(C.6)-(C.7) corrected: capture within dT_c of the k-th detection",
            f"targets of {scope}",
            ge,
            2,
            False,
        ),
        _phase_claim(
            prefix + "capture <= dT_c printed",
            "(4.3) as printed: r/(V_p,max^2 - V_tau^2) + floor(M/N) (...) L",
            f"targets of {scope}",
            ge,
            2,
            True,
        ),
    ]


def _below_n_min(lt: Sequence[GameRecord], scope_name: str, prefix: str) -> ClaimVerdict:
    """App. C: with N < N_min termination is not guaranteed (shown if a game did not end)."""
    not_ended = sum(not r.terminated for r in lt)
    p = by_draw((draw_of(r), not r.terminated) for r in lt)
    c = factor_text(lt)
    return ClaimVerdict(
        claim=prefix + "N < N_min not guaranteed",
        statement="App. C: with N < N_min the game cannot be guaranteed to terminate",
        scope=f"{scope_name}, N < N_min",
        holds=p,
        verdict=(
            "no games in scope"
            if not lt
            else (
                f"shown: {not_ended} of {len(lt)} games not ended by {c} T_u ({rate_text(p)})"
                if not_ended
                else f"not shown: every one of {len(lt)} games terminated "
                "(a worst case may still not)"
            )
        ),
        counterexamples=tuple(r.game_id for r in lt if not r.terminated)[:5],
        k=_k_of(lt),
        effective_n=draws(lt),
    )


def _step_verdict(
    steps: Sequence[StepRow], scope_name: str, prefix: str, k: int | None
) -> ClaimVerdict:
    """Where termination steps up, per group."""
    found = "; ".join(f"{s.group}: {s.supported}" for s in steps) or "no groups in scope"
    return ClaimVerdict(
        claim=prefix + "step",
        statement="where termination steps up, and which N_min (4.1 or App. C) it supports "
        f"(paired exact McNemar, two-sided, alpha = {ALPHA:g})",
        scope=scope_name,
        holds=None,
        verdict=found,
        k=k,
    )


def worst_verdicts(worst: Sequence[Mapping[str, Any]]) -> list[ClaimVerdict]:
    """One verdict per worst-case search (:meth:`WorstCaseResult.to_dict` dicts)."""
    out = []
    for w in worst:
        best = w.get("best") or {}
        ratio = best.get("ratio")
        ended = (
            "ended"
            if best.get("terminated")
            else "not ended by c T_u: censored at c, the true value is at least this"
        )
        sample = w.get("sample_worst")
        beside = "" if sample is None else f"; the random sample's worst {sample:.4g}"
        text = (
            "no evaluation"
            if ratio is None
            else f"max t_f / T_u >= {ratio:.4g} ({ended}; {w.get('evaluations')} games, "
            f"seeds {w.get('seeds', w.get('seed'))}{beside})"
        )
        out.append(
            ClaimVerdict(
                claim="worst case " + str(w.get("label", "")),
                statement="the largest t_f / T_u (corrected) an optimiser finds over the full "
                "prior (entry points, headings, speeds), started from the sample's worst games",
                scope=str(w.get("label", "")),
                holds=None,
                verdict=text,
            )
        )
    return out
