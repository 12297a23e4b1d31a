"""The ``report.md`` of a sweep report (:func:`markdown`)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from mpsensor.sim.outcomes import TargetStage
from mpsensor.stats import Proportion, proportion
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
        ["claim", "scope", "verdict", "e.g."],
        [(v.claim, v.scope, v.verdict, ", ".join(v.counterexamples[:2])) for v in verdicts],
    )


def markdown(rep: SweepReport, figures: Sequence[Path]) -> str:
    r"""The text of ``report.md``: verdicts, step, cells, phases, escapes,
    :math:`T_\ell`, worst cases, figures and errors."""
    md = [
        *_intro(rep),
        "## Verdicts under the premise",
        "",
        _verdict_table(rep.verdicts),
        "",
        "## The same claims on every game (premise or not)",
        "",
        _verdict_table(rep.all_games_verdicts),
        "",
        "## Per group, N >= N_min under the premise",
        "",
        _md_table(
            ["group", "N", "games", "terminated", "t_f <= T_u", "t_f <= T_u printed"],
            _group_rows(rep),
        ),
        "",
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
    return [
        "# Sweep report: Theorem 4.1 against simulated games",
        "",
        f"{s.games} games ({s.errors} errors, not counted below) in {s.groups} groups; "
        f"{s.premise_games} under the theorem's premise (targets stay in S: "
        '`target_motion = "reflect"`, and the initial layout totally covering, P_S^2 = 1). '
        f"Fewest games in a cell: {s.min_games_per_cell}. Motions: {', '.join(s.motions)}; "
        f"layouts: {', '.join(s.layouts)}.",
        "",
        "Rates are given with their 95 % Wilson score interval and (successes/trials). "
        "Detections count once per distinct time (sec. 2: detections 'obtained at "
        "different moments in time'). A game that did not end "
        "counts as t_f = inf.",
        "",
    ]


def _step_section(rep: SweepReport) -> list[str]:
    return [
        "## The step in termination",
        "",
        "Same seeds at every N (common random numbers): the McNemar tests are paired, exact, "
        "two-sided.",
        "",
        _md_table(
            ["group", "N_min (4.1)", "N_min (App. C)", "all end from N", "plateau from N"]
            + ["McNemar N_min-1 -> N_min: p (b/c)", "at App. C's N_min", "supports"],
            [
                (
                    r.group,
                    r.n_min,
                    r.n_min_exception,
                    r.all_terminate_from,
                    r.plateau_from,
                    _mcnemar(r.at_n_min),
                    _mcnemar(r.at_n_min_exception),
                    r.supported,
                )
                for r in rep.steps
            ],
        ),
        "",
    ]


def _cell_section(rep: SweepReport) -> list[str]:
    return [
        "## Cells",
        "",
        _md_table(
            ["group", "N", "N_min", "P_S^2", "premise", "games", "terminated"]
            + ["t_f <= T_u", "T_u", "t_f median [95 %]", "max t_f/T_u"],
            [
                (
                    r.group,
                    r.n_sensors,
                    r.n_min,
                    r.p_s2,
                    r.premise,
                    r.games,
                    r.terminated,
                    r.within_t_u,
                    r.t_u_corrected,
                    f"{_fmt(r.t_f.estimate)} [{_fmt(r.t_f.low)}, {_fmt(r.t_f.high)}]",
                    r.ratio_max,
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
            ["group", "N", "phase", "bound", "targets", "within (corr.)", "within (printed)"]
            + ["median ratio", "max ratio"],
            [
                (
                    r.group,
                    r.n_sensors,
                    r.phase,
                    r.bound,
                    r.targets,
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
        md += [
            f"- {w.get('label')}: max t_f / T_u = {_fmt(best.get('ratio'), 4)} "
            f"({w.get('evaluations')} games, budget {w.get('budget')}, seed {w.get('seed')});"
            f" entries {best.get('entry_points')}, headings {best.get('headings')}",
        ]
    return [*md, ""]


def _group_rows(rep: SweepReport) -> list[tuple]:
    """The cells with N >= N_min under the premise, summed per group."""
    groups: dict[str, list] = {}
    for c in rep.cells:
        if c.premise and c.n_sensors >= c.n_min:
            groups.setdefault(c.group, []).append(c)
    rows = []
    for group, cells in groups.items():
        games = sum(c.games for c in cells)

        def total(name: str, cells: list = cells, games: int = games) -> Proportion:
            return proportion(sum(getattr(c, name).successes for c in cells), games)

        ns = f"{min(c.n_sensors for c in cells)}..{max(c.n_sensors for c in cells)}"
        rows.append(
            (
                group,
                ns,
                games,
                total("terminated"),
                total("within_t_u"),
                total("within_t_u_printed"),
            )
        )
    return rows


def _mcnemar(m: Any) -> str:
    if m is None:
        return "-"
    return f"{m.p_value:.3g} ({m.b_only}/{m.a_only})"
