"""Tables and figures of a sweep (private; the API is :func:`mpsensor.sweep.report`)."""

from __future__ import annotations

import os
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

_MC = "max_t_f_over_t_u_corrected_n_ge_n_min"
_EC = "t_f_above_t_u_corrected_n_ge_n_min"
_GROUP = ("side", "radius", "v_target_min", "v_target_max", "v_pursuer_max")


def _frac(num: int, den: int) -> float | None:
    return num / den if den else None


def _stats(values: Sequence[float]) -> dict[str, Any]:
    if not values:
        return {"count": 0, "median": None, "p90": None, "max": None}
    a = np.asarray(values, dtype=float)
    return {
        "count": len(values),
        "median": float(np.median(a)),
        "p90": float(np.quantile(a, 0.9)),
        "max": float(a.max()),
    }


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


def _ratios(records: Sequence[Mapping[str, Any]], key: str) -> list[float]:
    return [r["t_f"] / r[key] for r in records if r["terminated"] and r[key]]


def _termination(ok: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    cells: dict[tuple, list] = defaultdict(list)
    for r in ok:
        cells[(r["k"], r["n_targets"], r["n_sensors"], r["n_min"])].append(r)
    rows = []
    for (k, m, n, nmin), rs in sorted(cells.items()):
        t = sum(bool(r["terminated"]) for r in rs)
        esc = sum(not r["terminated"] and bool(r.get("escapes")) for r in rs)
        rows.append(
            {
                "k": k,
                "n_targets": m,
                "n_sensors": n,
                "n_min": nmin,
                "n_minus_n_min": n - nmin,
                "games": len(rs),
                "terminated": t,
                "rate": _frac(t, len(rs)),
                "not_terminated_escaped": esc,
            }
        )
    return rows


def _by_k_n(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    agg: dict[tuple, list[int]] = defaultdict(lambda: [0, 0, 0])
    for row in rows:
        a = agg[(row["k"], row["n_sensors"], row["n_min"])]
        a[0] += row["games"]
        a[1] += row["terminated"]
        a[2] += row["not_terminated_escaped"]
    return [
        {
            "k": k,
            "n_sensors": n,
            "n_min": nmin,
            "n_minus_n_min": n - nmin,
            "games": g,
            "terminated": t,
            "rate": _frac(t, g),
            "not_terminated_escaped": e,
        }
        for (k, n, nmin), (g, t, e) in sorted(agg.items())
    ]


def _ratio_rows(ok: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    per_n: dict[int, list] = defaultdict(list)
    for r in ok:
        per_n[r["n_sensors"]].append(r)
    rows = []
    for n, rs in sorted(per_n.items()):
        rows.append(
            {
                "n_sensors": n,
                "games": len(rs),
                "terminated": sum(bool(r["terminated"]) for r in rs),
                "corrected": _stats(_ratios(rs, "t_u_corrected")),
                "printed": _stats(_ratios(rs, "t_u_printed")),
            }
        )
    return rows


def _t_ell_rows(ok: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    from mpsensor.bounds import ell_max, n_ell, t_ell

    groups: dict[tuple, list] = defaultdict(list)
    for r in ok:
        groups[(*(r[g] for g in _GROUP), r["k"], r["n_targets"])].append(r)
    rows = []
    for key, rs in sorted(groups.items()):
        side, radius, v_lo, v_hi, v_p, k, m = key
        speeds = (v_lo, 0.5 * (v_lo + v_hi), v_p, v_p)
        for ell in range(1, ell_max(side, radius) + 1):
            n_l = n_ell(side, radius, k, m, ell)
            tl = t_ell(side, radius, ell, *speeds, k=k)
            tl_p = t_ell(side, radius, ell, *speeds, k=k, as_printed=True)
            for n in sorted({r["n_sensors"] for r in rs}):
                sel = [r for r in rs if r["n_sensors"] == n]
                tf = [r["t_f"] for r in sel if r["terminated"]]
                rows.append(
                    {
                        "side": side,
                        "radius": radius,
                        "v_target_min": v_lo,
                        "v_target_max": v_hi,
                        "v_pursuer_max": v_p,
                        "k": k,
                        "n_targets": m,
                        "ell": ell,
                        "n_ell": n_l,
                        "t_ell_corrected": tl,
                        "t_ell_printed": tl_p,
                        "n_sensors": n,
                        "n_at_least_n_ell": n >= n_l,
                        "games": len(sel),
                        "terminated": len(tf),
                        "t_f_median": float(np.median(tf)) if tf else None,
                        "t_f_max": max(tf) if tf else None,
                        "fraction_t_f_le_t_ell": _frac(sum(t <= tl for t in tf), len(tf)),
                    }
                )
    return rows


def _answers(ok: Sequence[Mapping[str, Any]], n_errors: int) -> dict[str, Any]:
    above = [r for r in ok if r["n_sensors"] >= r["n_min"]]
    below = [r for r in ok if r["n_sensors"] < r["n_min"]]
    t_above = sum(bool(r["terminated"]) for r in above)
    t_below = sum(bool(r["terminated"]) for r in below)

    def _max(rs, key):
        vals = _ratios(rs, key)
        return max(vals) if vals else None

    def _exceed(rs, key):
        return sum(1 for x in _ratios(rs, key) if x > 1.0)

    return {
        "games": len(ok) + n_errors,
        "errors": n_errors,
        "games_n_ge_n_min": len(above),
        "terminated_n_ge_n_min": t_above,
        "fraction_terminated_n_ge_n_min": _frac(t_above, len(above)),
        "not_terminated_n_ge_n_min_escaped": sum(
            not r["terminated"] and bool(r.get("escapes")) for r in above
        ),
        "games_n_lt_n_min": len(below),
        "not_terminated_n_lt_n_min": len(below) - t_below,
        "fraction_not_terminated_n_lt_n_min": _frac(len(below) - t_below, len(below)),
        "max_t_f_over_t_u_corrected": _max(ok, "t_u_corrected"),
        "max_t_f_over_t_u_printed": _max(ok, "t_u_printed"),
        "max_t_f_over_t_u_corrected_n_ge_n_min": _max(above, "t_u_corrected"),
        "max_t_f_over_t_u_printed_n_ge_n_min": _max(above, "t_u_printed"),
        "t_f_above_t_u_corrected_n_ge_n_min": _exceed(above, "t_u_corrected"),
        "t_f_above_t_u_printed_n_ge_n_min": _exceed(above, "t_u_printed"),
    }


def _figures(ok, term_rows, ratio_rows, out: Path) -> list[Path]:
    from matplotlib.figure import Figure

    files = []
    fig = Figure(figsize=(6.5, 4.2))
    ax = fig.subplots()
    combos = sorted({(r["k"], r["n_targets"]) for r in term_rows})
    for k, m in combos:
        rows = [r for r in term_rows if r["k"] == k and r["n_targets"] == m]
        ax.plot(
            [r["n_minus_n_min"] for r in rows],
            [r["rate"] for r in rows],
            marker="o",
            ls="-" if k == min(c[0] for c in combos) else "--",
            label=f"k={k}, M={m}",
        )
    ax.axvline(0.0, color="0.4", lw=0.8, ls=":")
    ax.set_xlabel("N - N_min")
    ax.set_ylabel("termination rate")
    ax.set_ylim(-0.03, 1.03)
    ax.set_title("Games that end (every target captured) vs N")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    files.append(out / "termination_rate.png")
    fig.savefig(files[-1], dpi=120)

    fig = Figure(figsize=(8.5, 3.8))
    axes = fig.subplots(1, 2, sharey=True)
    for ax, key, label in zip(
        axes, ("t_u_corrected", "t_u_printed"), ("corrected", "as printed"), strict=True
    ):
        ns = [row["n_sensors"] for row in ratio_rows]
        data = [_ratios([r for r in ok if r["n_sensors"] == n], key) for n in ns]
        keep = [(n, d) for n, d in zip(ns, data, strict=True) if d]
        if keep:
            ax.boxplot([d for _, d in keep], tick_labels=[str(n) for n, _ in keep])
        ax.axhline(1.0, color="red", lw=0.8, ls="--")
        ax.set_xlabel("N")
        ax.set_title(f"t_f / T_u ({label})")
    axes[0].set_ylabel("t_f / T_u (terminated games)")
    fig.tight_layout()
    files.append(out / "tf_over_tu.png")
    fig.savefig(files[-1], dpi=120)
    return files


def report(records_or_path: Any, out_dir: str | os.PathLike[str]) -> dict[str, Any]:
    from mpsensor.io import write_json
    from mpsensor.sweep import load_records

    if isinstance(records_or_path, (str, os.PathLike)):
        records = load_records(records_or_path)
    else:
        records = [dict(r) for r in records_or_path]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ok = [r for r in records if r.get("error") is None]
    errors = [r for r in records if r.get("error") is not None]
    term = _termination(ok)
    by_k_n = _by_k_n(term)
    ratios = _ratio_rows(ok)
    tl_rows = _t_ell_rows(ok)
    answers = _answers(ok, len(errors))
    files = _figures(ok, term, ratios, out) if ok else []

    a = answers
    md = [
        "# Sweep report: Theorem 4.1 against simulated games",
        "",
        f"{a['games']} games, {a['errors']} errors (not counted below).",
        "",
        "## Answers",
        "",
        _md_table(
            ["question", "value"],
            [
                (
                    "fraction of games with N >= N_min that terminate",
                    f"{_fmt(a['fraction_terminated_n_ge_n_min'])} "
                    f"({a['terminated_n_ge_n_min']}/{a['games_n_ge_n_min']})",
                ),
                (
                    "of those that do not: a target escaped S",
                    a["not_terminated_n_ge_n_min_escaped"],
                ),
                (
                    "fraction of games with N < N_min that do not terminate",
                    f"{_fmt(a['fraction_not_terminated_n_lt_n_min'])} "
                    f"({a['not_terminated_n_lt_n_min']}/{a['games_n_lt_n_min']})",
                ),
                ("largest t_f / T_u, corrected", a["max_t_f_over_t_u_corrected"]),
                ("largest t_f / T_u, printed", a["max_t_f_over_t_u_printed"]),
                (
                    "largest t_f / T_u corrected, N >= N_min",
                    a["max_t_f_over_t_u_corrected_n_ge_n_min"],
                ),
                ("largest t_f / T_u printed, N >= N_min", a["max_t_f_over_t_u_printed_n_ge_n_min"]),
                (
                    "games N >= N_min with t_f > T_u corrected",
                    a["t_f_above_t_u_corrected_n_ge_n_min"],
                ),
                ("games N >= N_min with t_f > T_u printed", a["t_f_above_t_u_printed_n_ge_n_min"]),
            ],
        ),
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
                    r["k"],
                    r["n_sensors"],
                    r["n_minus_n_min"],
                    r["games"],
                    r["terminated"],
                    r["rate"],
                    r["not_terminated_escaped"],
                )
                for r in by_k_n
            ],
        ),
        "",
        "## Termination rate per (k, M, N)",
        "",
        _md_table(
            ["k", "M", "N", "N - N_min", "games", "terminated", "rate"],
            [
                (
                    r["k"],
                    r["n_targets"],
                    r["n_sensors"],
                    r["n_minus_n_min"],
                    r["games"],
                    r["terminated"],
                    r["rate"],
                )
                for r in term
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
                    r["n_sensors"],
                    r["games"],
                    r["terminated"],
                    r["corrected"]["median"],
                    r["corrected"]["p90"],
                    r["corrected"]["max"],
                    r["printed"]["median"],
                    r["printed"]["p90"],
                    r["printed"]["max"],
                )
                for r in ratios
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
                    r["k"],
                    r["n_targets"],
                    r["ell"],
                    r["n_ell"],
                    r["t_ell_corrected"],
                    r["t_ell_printed"],
                    r["n_sensors"],
                    "yes" if r["n_at_least_n_ell"] else "no",
                    f"{r['terminated']}/{r['games']}",
                    r["t_f_median"],
                    r["t_f_max"],
                    r["fraction_t_f_le_t_ell"],
                )
                for r in tl_rows
            ],
        ),
        "",
        "## Figures",
        "",
        *[f"![{p.stem}]({p.name})" for p in files],
        "",
    ]
    if errors:
        md += ["## Errors", "", *[f"- `{r['game_id']}`: {r['error']}" for r in errors], ""]
    (out / "report.md").write_text("\n".join(md), encoding="utf-8")
    files.append(out / "report.md")
    result = {
        "answers": answers,
        "termination_by_k_n": by_k_n,
        "termination": term,
        "t_f_over_t_u": ratios,
        "t_ell": tl_rows,
        "errors": [{"game_id": r["game_id"], "error": r["error"]} for r in errors],
        "files": [str(p) for p in files] + [str(out / "report.json")],
    }
    write_json(out / "report.json", result)
    return result
