r"""Tables and figures of a sweep: :func:`report`.

The report answers "does :math:`N \ge N_{\min}` end the game, within
:math:`T_u`?" (Theorem 4.1) from the records of
:func:`mpsensor.sweep.run_sweep`; it computes the rows
(:class:`~mpsensor.sweep.records.SweepReport`), :mod:`mpsensor.plotting`
draws them.
"""

from __future__ import annotations

import os
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mpsensor.bounds import ell_max, n_ell, t_ell
from mpsensor.io import atomic_write_text, write_json
from mpsensor.plotting import sweep_figures
from mpsensor.sweep.records import (
    GameError,
    GameRecord,
    RatioRow,
    RatioStats,
    SweepAnswers,
    SweepReport,
    TEllRow,
    TerminationRow,
    load_records,
)

__all__ = ["report"]

#: The keys of a T_l group (with k and M).
_GROUP = ("side", "radius", "v_target_min", "v_target_max", "v_pursuer_max")


def _frac(num: int, den: int) -> float | None:
    return num / den if den else None


def _ratios(records: Sequence[GameRecord], bound: str) -> list[float]:
    """``t_f / T_u`` of the terminated games (``bound``: ``"t_u_corrected"`` or ``_printed``)."""
    return [r.t_f / getattr(r, bound) for r in records if r.terminated and getattr(r, bound)]


def _stats(values: Sequence[float]) -> RatioStats:
    if not values:
        return RatioStats(count=0, median=None, p90=None, max=None)
    a = np.asarray(values, dtype=float)
    return RatioStats(
        count=len(values),
        median=float(np.median(a)),
        p90=float(np.quantile(a, 0.9)),
        max=float(a.max()),
        values=tuple(values),
    )


def _escaped(r: GameRecord) -> bool:
    """A game that did not terminate because a target left S."""
    return not r.terminated and bool(r.escapes)


def _termination(ok: Sequence[GameRecord]) -> list[TerminationRow]:
    cells: dict[tuple, list[GameRecord]] = defaultdict(list)
    for r in ok:
        cells[(r.k, r.n_targets, r.n_sensors, r.n_min)].append(r)
    rows = []
    for (k, m, n, nmin), rs in sorted(cells.items()):
        t = sum(bool(r.terminated) for r in rs)
        rows.append(
            TerminationRow(
                k=k,
                n_targets=m,
                n_sensors=n,
                n_min=nmin,
                n_minus_n_min=n - nmin,
                games=len(rs),
                terminated=t,
                rate=_frac(t, len(rs)),
                not_terminated_escaped=sum(_escaped(r) for r in rs),
            )
        )
    return rows


def _by_k_n(rows: Sequence[TerminationRow]) -> list[TerminationRow]:
    agg: dict[tuple, list[int]] = defaultdict(lambda: [0, 0, 0])
    for row in rows:
        a = agg[(row.k, row.n_sensors, row.n_min)]
        a[0] += row.games
        a[1] += row.terminated
        a[2] += row.not_terminated_escaped
    return [
        TerminationRow(
            k=k,
            n_sensors=n,
            n_min=nmin,
            n_minus_n_min=n - nmin,
            games=g,
            terminated=t,
            rate=_frac(t, g),
            not_terminated_escaped=e,
        )
        for (k, n, nmin), (g, t, e) in sorted(agg.items())
    ]


def _ratio_rows(ok: Sequence[GameRecord]) -> list[RatioRow]:
    per_n: dict[int, list[GameRecord]] = defaultdict(list)
    for r in ok:
        per_n[r.n_sensors].append(r)
    return [
        RatioRow(
            n_sensors=n,
            games=len(rs),
            terminated=sum(bool(r.terminated) for r in rs),
            corrected=_stats(_ratios(rs, "t_u_corrected")),
            printed=_stats(_ratios(rs, "t_u_printed")),
        )
        for n, rs in sorted(per_n.items())
    ]


def _t_ell_rows(ok: Sequence[GameRecord]) -> list[TEllRow]:
    groups: dict[tuple, list[GameRecord]] = defaultdict(list)
    for r in ok:
        groups[(*(getattr(r, g) for g in _GROUP), r.k, r.n_targets)].append(r)
    rows = []
    for key, rs in sorted(groups.items()):
        side, radius, v_lo, v_hi, v_p, k, m = key
        speeds = {
            "v_target_min": v_lo,
            "v_target_mean": 0.5 * (v_lo + v_hi),
            "v_pursuer_mean": v_p,
            "v_pursuer_max": v_p,
        }
        for ell in range(1, ell_max(side, radius) + 1):
            n_l = n_ell(side, radius, k, m, ell)
            tl = t_ell(side, radius, ell, **speeds, k=k)
            tl_p = t_ell(side, radius, ell, **speeds, k=k, as_printed=True)
            for n in sorted({r.n_sensors for r in rs}):
                sel = [r for r in rs if r.n_sensors == n]
                tf = [r.t_f for r in sel if r.terminated]
                rows.append(
                    TEllRow(
                        side=side,
                        radius=radius,
                        v_target_min=v_lo,
                        v_target_max=v_hi,
                        v_pursuer_max=v_p,
                        k=k,
                        n_targets=m,
                        ell=ell,
                        n_ell=n_l,
                        t_ell_corrected=tl,
                        t_ell_printed=tl_p,
                        n_sensors=n,
                        n_at_least_n_ell=n >= n_l,
                        games=len(sel),
                        terminated=len(tf),
                        t_f_median=float(np.median(tf)) if tf else None,
                        t_f_max=max(tf) if tf else None,
                        fraction_t_f_le_t_ell=_frac(sum(t <= tl for t in tf), len(tf)),
                    )
                )
    return rows


def _answers(ok: Sequence[GameRecord], n_errors: int) -> SweepAnswers:
    above = [r for r in ok if r.n_sensors >= r.n_min]
    below = [r for r in ok if r.n_sensors < r.n_min]
    t_above = sum(bool(r.terminated) for r in above)
    t_below = sum(bool(r.terminated) for r in below)

    def _max(rs: Sequence[GameRecord], bound: str) -> float | None:
        vals = _ratios(rs, bound)
        return max(vals) if vals else None

    def _exceed(rs: Sequence[GameRecord], bound: str) -> int:
        return sum(1 for x in _ratios(rs, bound) if x > 1.0)

    return SweepAnswers(
        games=len(ok) + n_errors,
        errors=n_errors,
        games_n_ge_n_min=len(above),
        terminated_n_ge_n_min=t_above,
        fraction_terminated_n_ge_n_min=_frac(t_above, len(above)),
        not_terminated_n_ge_n_min_escaped=sum(_escaped(r) for r in above),
        games_n_lt_n_min=len(below),
        not_terminated_n_lt_n_min=len(below) - t_below,
        fraction_not_terminated_n_lt_n_min=_frac(len(below) - t_below, len(below)),
        max_t_f_over_t_u_corrected=_max(ok, "t_u_corrected"),
        max_t_f_over_t_u_printed=_max(ok, "t_u_printed"),
        max_t_f_over_t_u_corrected_n_ge_n_min=_max(above, "t_u_corrected"),
        max_t_f_over_t_u_printed_n_ge_n_min=_max(above, "t_u_printed"),
        t_f_above_t_u_corrected_n_ge_n_min=_exceed(above, "t_u_corrected"),
        t_f_above_t_u_printed_n_ge_n_min=_exceed(above, "t_u_printed"),
    )


# --------------------------------------------------------------------------
# report.md


def _fmt(x: Any, digits: int = 3) -> str:
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.{digits}g}"
    return str(x)


def _md_table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_fmt(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def _answers_md(a: SweepAnswers) -> str:
    return _md_table(
        ["question", "value"],
        [
            (
                "fraction of games with N >= N_min that terminate",
                f"{_fmt(a.fraction_terminated_n_ge_n_min)} "
                f"({a.terminated_n_ge_n_min}/{a.games_n_ge_n_min})",
            ),
            ("of those that do not: a target escaped S", a.not_terminated_n_ge_n_min_escaped),
            (
                "fraction of games with N < N_min that do not terminate",
                f"{_fmt(a.fraction_not_terminated_n_lt_n_min)} "
                f"({a.not_terminated_n_lt_n_min}/{a.games_n_lt_n_min})",
            ),
            ("largest t_f / T_u, corrected", a.max_t_f_over_t_u_corrected),
            ("largest t_f / T_u, printed", a.max_t_f_over_t_u_printed),
            ("largest t_f / T_u corrected, N >= N_min", a.max_t_f_over_t_u_corrected_n_ge_n_min),
            ("largest t_f / T_u printed, N >= N_min", a.max_t_f_over_t_u_printed_n_ge_n_min),
            ("games N >= N_min with t_f > T_u corrected", a.t_f_above_t_u_corrected_n_ge_n_min),
            ("games N >= N_min with t_f > T_u printed", a.t_f_above_t_u_printed_n_ge_n_min),
        ],
    )


def _markdown(rep: SweepReport, figures: Sequence[Path]) -> str:
    a = rep.answers
    md = [
        "# Sweep report: Theorem 4.1 against simulated games",
        "",
        f"{a.games} games, {a.errors} errors (not counted below).",
        "",
        "## Answers",
        "",
        _answers_md(a),
        "",
        "## Termination rate vs N (per k)",
        "",
        "A game terminates when every target is captured; one that does not either "
        "lost a target (it left S: escape) or reached t_max.",
        "",
        _md_table(
            ["k", "N", "N - N_min", "games", "terminated", "rate", "not terminated: escape"],
            [
                (
                    r.k,
                    r.n_sensors,
                    r.n_minus_n_min,
                    r.games,
                    r.terminated,
                    r.rate,
                    r.not_terminated_escaped,
                )
                for r in rep.termination_by_k_n
            ],
        ),
        "",
        "## Termination rate per (k, M, N)",
        "",
        _md_table(
            ["k", "M", "N", "N - N_min", "games", "terminated", "rate"],
            [
                (r.k, r.n_targets, r.n_sensors, r.n_minus_n_min, r.games, r.terminated, r.rate)
                for r in rep.termination
            ],
        ),
        "",
        "## t_f / T_u per N (terminated games)",
        "",
        _md_table(
            ["N", "games", "terminated", "corr. median", "corr. p90", "corr. max"]
            + ["printed median", "printed p90", "printed max"],
            [
                (
                    r.n_sensors,
                    r.games,
                    r.terminated,
                    r.corrected.median,
                    r.corrected.p90,
                    r.corrected.max,
                    r.printed.median,
                    r.printed.p90,
                    r.printed.max,
                )
                for r in rep.t_f_over_t_u
            ],
        ),
        "",
        "## T_l (ell = 1..ell_max) vs the observed t_f",
        "",
        "T_l (eq. 4.5, corrected and printed) is a bound for N >= N_l sensors; "
        "the columns on the right are the terminated games with that N.",
        "",
        _md_table(
            ["k", "M", "ell", "N_l", "T_l corr.", "T_l printed", "N", "N >= N_l"]
            + ["terminated/games", "t_f median", "t_f max", "frac t_f <= T_l"],
            [
                (
                    r.k,
                    r.n_targets,
                    r.ell,
                    r.n_ell,
                    r.t_ell_corrected,
                    r.t_ell_printed,
                    r.n_sensors,
                    "yes" if r.n_at_least_n_ell else "no",
                    f"{r.terminated}/{r.games}",
                    r.t_f_median,
                    r.t_f_max,
                    r.fraction_t_f_le_t_ell,
                )
                for r in rep.t_ell
            ],
        ),
        "",
        "## Figures",
        "",
        *[f"![{p.stem}]({p.name})" for p in figures],
        "",
    ]
    if rep.errors:
        md += ["## Errors", "", *[f"- `{e.game_id}`: {e.error}" for e in rep.errors], ""]
    return "\n".join(md)


# --------------------------------------------------------------------------
# the verb


def report(
    records_or_path: Iterable[Mapping[str, Any]] | str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
) -> SweepReport:
    r"""Tables and figures of a sweep: ``report.md``, PNG figures, ``report.json``.

    Records with an ``error`` are listed but left out of every statistic.

    Parameters
    ----------
    records_or_path : iterable of dict or path
        Records of :func:`mpsensor.sweep.run_sweep` (dicts with the fields
        of :class:`~mpsensor.sweep.records.GameRecord`; only the fields the
        report reads are needed), or its JSON Lines file.
    out_dir : path
        Created if needed.

    Returns
    -------
    SweepReport
        The answers (fractions terminated for :math:`N \ge N_{\min}` and
        not terminated for :math:`N < N_{\min}`, largest :math:`t_f /
        T_u`), the rows of every table, the errors and the files written
        (``termination_rate.png``, ``tf_over_tu.png``, ``report.md``,
        ``report.json``); ``report.json`` holds its :meth:`~SweepReport.to_dict`.
    """
    if isinstance(records_or_path, (str, os.PathLike)):
        records = load_records(records_or_path)
    else:
        records = [dict(r) for r in records_or_path]
    games = [GameRecord.from_dict(r) for r in records]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ok = [r for r in games if r.error is None]
    errors = tuple(GameError(r.game_id, r.error) for r in games if r.error is not None)
    term = _termination(ok)
    ratios = _ratio_rows(ok)
    figures = sweep_figures(term, ratios, out) if ok else []
    files = (*figures, out / "report.md", out / "report.json")
    rep = SweepReport(
        answers=_answers(ok, len(errors)),
        termination_by_k_n=tuple(_by_k_n(term)),
        termination=tuple(term),
        t_f_over_t_u=tuple(ratios),
        t_ell=tuple(_t_ell_rows(ok)),
        errors=errors,
        files=tuple(str(p) for p in files),
    )
    atomic_write_text(out / "report.md", _markdown(rep, figures))
    write_json(out / "report.json", rep.to_dict())
    return rep
