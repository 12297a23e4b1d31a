"""The ``report.md`` of a sweep report (:func:`markdown`)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from mpsensor.sim.outcomes import TargetStage
from mpsensor.stats import Proportion
from mpsensor.sweep.results import ClaimVerdict, SweepReport

__all__ = ["markdown"]


def _fmt(x: Any, digits: int = 3) -> str:
    if x is None:
        return "-"
    if isinstance(x, Proportion):
        return x.text(digits)
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return f"{x:.{digits}g}"
    return str(x)


def _md_table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_fmt(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def _verdict_table(verdicts: Sequence[ClaimVerdict]) -> str:
    return _md_table(
        ["claim", "k", "scope", "verdict", "effective n (draws)", "e.g."],
        [
            (v.claim, v.k, v.scope, v.verdict, v.effective_n, ", ".join(v.counterexamples[:2]))
            for v in verdicts
        ],
    )


def markdown(rep: SweepReport, figures: Sequence[Path]) -> str:
    r"""The text of ``report.md``: verdicts, step, cells, phases, escapes,
    :math:`T_\ell`, worst cases, figures and errors."""
    md = [
        *_intro(rep),
        "## Verdicts on the in-scope games (targets stay in S, layout totally covers), per k",
        "",
        _verdict_table(rep.verdicts),
        "",
        "## The same claims on every game, per k",
        "",
        _verdict_table(rep.all_games_verdicts),
        "",
        *_arm_section(rep),
        *_step_section(rep),
        *_cell_section(rep),
        *_phase_section(rep),
        *_escape_section(rep),
        *_t_ell_section(rep),
        *_worst_section(rep),
    ]
    md += ["## Figures", "", *[f"![{p.stem}]({p.name})" for p in figures], ""]
    if rep.errors:
        md += ["## Errors", "", *[f"- `{e.game_id}`: {e.error}" for e in rep.errors], ""]
    return "\n".join(md)


def _intro(rep: SweepReport) -> list[str]:
    s = rep.summary
    c = ", ".join(f"{x:g}" for x in s.censor_factors) or "c"
    return [
        "# Sweep report: Theorem 4.1 against simulated games",
        "",
        f"{s.games} games ({s.errors} errors, not counted below) in {s.groups} groups, "
        f"{s.draws} distinct target draws; k = {', '.join(map(str, s.ks)) or '-'} "
        "(no verdict pools games across k). "
        f"{s.premise_games} in-scope games (targets stay in S, layout totally covers): "
        '`target_motion = "reflect"` (or another motion that keeps targets in S) and '
        "P_S^2 = 1 of the initial layout. That is App. C's setting approximated, not the "
        "theorem's premise: App. C assumes a straight track that is maintained, and each "
        "reflection restarts the track; the cross arm scores straight targets by capture "
        "before they leave S. "
        f"Fewest games in a cell: {s.min_games_per_cell}. Motions: {', '.join(s.motions)}; "
        f"layouts: {', '.join(s.layouts)}.",
        "",
        "Rates are given with their 95 % Wilson score interval and (successes/trials), and "
        "beside each its effective sample size: the distinct target draws (games of one seed "
        "at several N, or in several arms, met the same targets and are not independent). "
        "A verdict whose games come from fewer draws than games gives its interval 'by D "
        "draws' instead: clustered by draw, Clopper-Pearson at the effective sample size "
        "n / deff, the design effect deff from the spread of the draws' rates (Korn & "
        "Graubard 1998; with no failure, or no success, each draw counts once), times "
        "their degrees-of-freedom factor (z / t_{C-1})^2 for C draws (0.024 at 2 draws, "
        "0.50 at 5: an interval from fewer than 5 draws is nearly [0, 1] and is flagged); the "
        "targets' verdicts cluster by drawn target (draw and target index). "
        f"Every test is two-sided at alpha = {s.alpha:g}: p >= alpha is 'not significant', "
        "whatever its distance to alpha. "
        f"Each game ran until c T_u (corrected), c = {c}: 'not ended by c T_u' is a game "
        "with a target still in S then, or one that left S (it counts as t_f = inf, and in "
        "max t_f / T_u as censored at c: '>=' marks a maximum that is such a game). "
        "Detections count once per distinct time (sec. 2: detections 'obtained at "
        "different moments in time').",
        "",
    ]


def _arm_section(rep: SweepReport) -> list[str]:
    if not rep.arms:
        return []
    return [
        "## Arms, paired on the same target draws",
        "",
        "Two groups that differ in one key only, compared on the draws both played: "
        "exact McNemar test (b/c: the draws where only B / only A has the outcome) and "
        "the difference B - A with its 95 % interval (exact, conditional on the discordant "
        f"pairs). Verdicts at alpha = {rep.summary.alpha:g}.",
        "",
        _md_table(
            ["groups", "arm: A vs B", "N", "outcome", "pairs (draws)", "A", "B"]
            + ["B - A [95 %]", "McNemar p (b/c)", "verdict"],
            [
                (
                    r.group,
                    f"{r.arm}: {r.a} vs {r.b}",
                    r.n_sensors,
                    r.outcome,
                    r.pairs,
                    r.rate_a,
                    r.rate_b,
                    f"{_fmt(r.difference)} [{_fmt(r.low)}, {_fmt(r.high)}]",
                    _mcnemar(r.test),
                    r.verdict,
                )
                for r in rep.arms
            ],
        ),
        "",
    ]


def _step_section(rep: SweepReport) -> list[str]:
    return [
        "## The step in termination",
        "",
        "Same seeds at every N (common random numbers): the McNemar tests are paired, exact, "
        f"two-sided; a step is supported only if the test at it has p < alpha = "
        f"{rep.summary.alpha:g}.",
        "",
        _md_table(
            ["group", "N_min (4.1)", "N_min (App. C)", "all end from N", "plateau from N"]
            + ["McNemar N_min-1 -> N_min: p (b/c)", "at App. C's N_min", "at the step"]
            + ["supports"],
            [
                (
                    r.group,
                    r.n_min,
                    r.n_min_exception,
                    r.all_terminate_from,
                    r.plateau_from,
                    _mcnemar(r.at_n_min),
                    _mcnemar(r.at_n_min_exception),
                    _mcnemar(r.at_step),
                    r.supported,
                )
                for r in rep.steps
            ],
        ),
        "",
    ]


def _median_cell(m) -> str:
    """A median with its interval; a lower end of -inf (t_f >= 0) only says that
    too few games give one."""
    if math.isinf(m.low) and m.low < 0:
        return f"{_fmt(m.estimate)} [too few games for an interval]"
    return f"{_fmt(m.estimate)} [{_fmt(m.low)}, {_fmt(m.high)}]"


def _cell_section(rep: SweepReport) -> list[str]:
    return [
        "## Cells",
        "",
        _md_table(
            ["group", "N", "N_min", "P_S^2", "in scope", "games", "effective n (draws)"]
            + ["terminated", "not ended by c T_u", "t_f <= T_u", "T_u"]
            + ["t_f median [95 %]", "max t_f/T_u"],
            [
                (
                    r.group,
                    r.n_sensors,
                    r.n_min,
                    r.p_s2,
                    r.premise,
                    r.games,
                    r.draws,
                    r.terminated,
                    f"{r.not_ended} (c = {_fmt(r.censor_factor)})",
                    r.within_t_u,
                    r.t_u_corrected,
                    _median_cell(r.t_f),
                    (">= " if r.ratio_max_censored else "") + _fmt(r.ratio_max),
                )
                for r in rep.cells
            ],
        ),
        "",
    ]


def _phase_section(rep: SweepReport) -> list[str]:
    return [
        "## Phases per target",
        "",
        "A target whose phase had not finished when the bound ran out counts as beyond it.",
        "",
        _md_table(
            ["group", "N", "phase", "bound", "targets", "effective n (draws)", "within (corr.)"]
            + ["within (printed)", "median ratio", "max ratio"],
            [
                (
                    r.group,
                    r.n_sensors,
                    r.phase,
                    r.bound,
                    r.targets,
                    r.draws,
                    r.within,
                    r.within_printed,
                    r.ratio_median,
                    r.ratio_max,
                )
                for r in rep.phases
            ],
        ),
        "",
    ]


def _escape_section(rep: SweepReport) -> list[str]:
    return [
        "## Targets not captured, by the stage they had reached",
        "",
        _md_table(
            ["group", "N", "targets", "escaped", *(f"esc. {s}" for s in TargetStage)]
            + ["in S at t_max"],
            [
                (
                    r.group,
                    r.n_sensors,
                    r.targets,
                    r.escaped,
                    *(r.escaped_by_stage.get(str(s), 0) for s in TargetStage),
                    r.in_game,
                )
                for r in rep.escapes
            ],
        ),
        "",
    ]


def _t_ell_section(rep: SweepReport) -> list[str]:
    if not rep.t_ell:
        return []
    return [
        "## T_l (ell = 1..ell_max) vs the observed t_f",
        "",
        _md_table(
            ["group", "ell", "N_l", "T_l corr.", "T_l printed", "N", "N >= N_l"]
            + ["terminated/games", "t_f max", "t_f <= T_l"],
            [
                (
                    r.group,
                    r.ell,
                    r.n_ell,
                    r.t_ell_corrected,
                    r.t_ell_printed,
                    r.n_sensors,
                    r.n_at_least_n_ell,
                    f"{r.terminated}/{r.games}",
                    r.t_f_max,
                    r.within_t_ell,
                )
                for r in rep.t_ell
            ],
        ),
        "",
    ]


def _worst_section(rep: SweepReport) -> list[str]:
    if not rep.worst_cases:
        return []
    md = ["## Worst-case searches", ""]
    for w in rep.worst_cases:
        best = w.get("best") or {}
        censored = "" if best.get("terminated") else ">= "
        sample = w.get("sample_worst")
        md += [
            f"- {w.get('label')}: max t_f / T_u = {censored}{_fmt(best.get('ratio'), 4)} "
            f"({w.get('evaluations')} games, budget {w.get('budget')}, "
            f"seeds {w.get('seeds', w.get('seed'))}; the random sample's worst "
            f"{_fmt(sample, 4)}); entries {best.get('entry_points')}, "
            f"headings {best.get('headings')}",
        ]
    return [*md, ""]


def _mcnemar(m: Any) -> str:
    if m is None:
        return "-"
    return f"{m.p_value:.3g} ({m.b_only}/{m.a_only})"
