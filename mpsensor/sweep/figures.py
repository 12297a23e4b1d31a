"""The figures of a sweep report (Theorem 4.1 benchmark): termination rate,
T_f against N, T_f / T_u, the phases' ratios and the escapes."""

from __future__ import annotations

import io
import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from mpsensor.io import atomic_write_bytes
from mpsensor.sweep.results import CellRow, EscapeRow

__all__ = [
    "escapes_figure",
    "phase_ratios_figure",
    "sweep_figures",
    "t_f_vs_n_figure",
    "termination_rate_figure",
    "tf_over_tu_figure",
]


def _families(cells: Sequence[CellRow]) -> dict[tuple, list[CellRow]]:
    """Cells per panel (L, r, k, layout); a panel's lines are (M, motion)."""
    out: dict[tuple, list[CellRow]] = {}
    for c in cells:
        out.setdefault((c.side, c.radius, c.k, c.layout), []).append(c)
    return out


def _panels(n: int, width: float = 4.2, height: float = 3.2) -> tuple[Figure, list[Axes]]:
    cols = min(3, max(1, n))
    rows = -(-n // cols)
    fig = Figure(figsize=(width * cols, height * rows + 0.4))
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel().tolist()
    for ax in axes[n:]:
        ax.set_visible(False)
    return fig, axes[:n]


def _suptitle(fig: Figure, title: str) -> None:
    """A 10 pt figure title, broken into lines where it is wider than the figure."""
    per_line = int(fig.get_figwidth() * 12)  # 10 pt DejaVu Sans: < 1/12 in a character
    fig.suptitle(textwrap.fill(title, width=per_line), fontsize=10)


def _lines(cells: Sequence[CellRow]) -> dict[tuple[int, str], list[CellRow]]:
    out: dict[tuple[int, str], list[CellRow]] = {}
    for c in sorted(cells, key=lambda c: (c.n_targets, c.target_motion, c.n_sensors)):
        out.setdefault((c.n_targets, c.target_motion), []).append(c)
    return out


def _panel_axes(ax: Axes, cells: Sequence[CellRow], ylabel: str) -> None:
    """A panel of cells against N: the N_min lines, the labels and the title."""
    c = cells[0]
    ax.axvline(c.n_min, color="0.3", lw=0.9, ls="--", label=f"N_min (4.1) = {c.n_min}")
    if c.n_min_exception != c.n_min:
        ax.axvline(
            c.n_min_exception, color="0.5", lw=0.9, ls=":", label=f"App. C: {c.n_min_exception}"
        )
    ax.set_xlabel("N")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # N is a count: no N = 6.5
    ax.set_ylabel(ylabel)
    ax.set_title(f"L={c.side:g} r={c.radius:g} k={c.k} ({c.layout})", fontsize=9)


def termination_rate_figure(cells: Sequence[CellRow]) -> Figure:
    """Termination rate against N with 95 % Wilson intervals and the N_min lines.

    One panel per (L, r, k, layout), one line per (M, target motion).

    Parameters
    ----------
    cells : sequence of mpsensor.sweep.results.CellRow
        :attr:`SweepReport.cells <mpsensor.sweep.results.SweepReport>`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fams = _families(cells)
    fig, axes = _panels(len(fams))
    for ax, (_, cs) in zip(axes, sorted(fams.items()), strict=True):
        for (m, motion), line in _lines(cs).items():
            n = [c.n_sensors for c in line]
            rate = np.array([c.terminated.rate for c in line], dtype=float)
            lo = rate - np.array([c.terminated.low for c in line], dtype=float)
            hi = np.array([c.terminated.high for c in line], dtype=float) - rate
            ax.errorbar(
                n,
                rate,
                yerr=[lo, hi],
                marker="o",
                ms=3,
                capsize=2,
                ls="-" if motion == "reflect" else "--",
                label=f"M={m}, {motion}",
            )
        _panel_axes(ax, cs, "termination rate")
        ax.set_ylim(-0.03, 1.03)
        ax.legend(fontsize=6)
    _suptitle(fig, "Games that end (every target captured), 95 % Wilson intervals")
    fig.tight_layout()
    return fig


def t_f_vs_n_figure(cells: Sequence[CellRow]) -> Figure:
    """Median t_f (95 % distribution-free interval) and T_u against N.

    Parameters
    ----------
    cells : sequence of mpsensor.sweep.results.CellRow

    Returns
    -------
    matplotlib.figure.Figure
        One panel per (L, r, k, layout); per (M, motion) the median
        :math:`t_f` (a game that did not end counts as infinite; an
        unbounded interval end is drawn at the top of the panel, an
        infinite median as an open triangle there), the
        corrected :math:`T_u` (solid) and the printed one (dotted).
    """
    fams = _families(cells)
    fig, axes = _panels(len(fams))
    for ax, (_, cs) in zip(axes, sorted(fams.items()), strict=True):
        top = 1.15 * max(max(c.t_u_corrected, c.t_u_printed) for c in cs)
        for i, ((m, motion), line) in enumerate(_lines(cs).items()):
            colour = f"C{i % 10}"
            n = np.array([c.n_sensors for c in line], dtype=float)

            def clip(x: float | None, top: float = top) -> float:
                return top if x is None or not np.isfinite(x) else min(float(x), top)

            med = np.array([clip(c.t_f.estimate) for c in line])
            lo = med - np.array([clip(c.t_f.low) if c.t_f.low else 0.0 for c in line])
            hi = np.array([clip(c.t_f.high) for c in line]) - med
            ended = np.array(
                [c.t_f.estimate is not None and np.isfinite(c.t_f.estimate) for c in line]
            )
            if (~ended).any():  # the median game never ended: a triangle at the top
                ax.plot(n[~ended], med[~ended], "^", color=colour, ms=5, mfc="none")
            ax.errorbar(
                n[ended],
                med[ended],
                yerr=[np.maximum(lo, 0)[ended], np.maximum(hi, 0)[ended]],
                marker="o",
                ms=3,
                capsize=2,
                color=colour,
                ls="none",
                label=f"t_f median, M={m} {motion}",
            )
            ax.plot(  # one legend entry per line: its M and motion named (not "T_u corr." twice)
                n,
                [c.t_u_corrected for c in line],
                color=colour,
                lw=1.0,
                label=f"T_u corr., M={m} {motion}",
            )
            ax.plot(n, [c.t_u_printed for c in line], color=colour, lw=0.8, ls=":")
        _panel_axes(ax, cs, "time, s")
        ax.set_ylim(0.0, top * 1.02)
        ax.legend(fontsize=5.5, ncol=2)
    _suptitle(fig, "t_f (median, 95 % interval) and T_u (solid: corrected, dotted: printed)")
    fig.tight_layout()
    return fig


def _boxes(ax: Axes, values: Mapping[int, Sequence[float]]) -> None:
    keep = [(x, list(v)) for x, v in sorted(values.items()) if len(v)]
    if keep:
        ax.boxplot([v for _, v in keep], tick_labels=[str(x) for x, _ in keep], showfliers=True)
    ax.axhline(1.0, color="red", lw=0.8, ls="--")


def tf_over_tu_figure(ratios: Mapping[str, Mapping[int, Sequence[float]]]) -> Figure:
    """Box plots of t_f / T_u per N - N_min, corrected and as printed.

    Parameters
    ----------
    ratios : mapping
        ``{"corrected": {N - N_min: ratios}, "printed": {...}}``: corrected
        over every game, one that did not end at :math:`c` (censored: its
        ratio is at least that); printed over the games that ended.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = Figure(figsize=(8.5, 3.8))
    axes = fig.subplots(1, 2, sharey=True)
    for ax, which in zip(axes, ("corrected", "printed"), strict=True):
        _boxes(ax, ratios.get(which, {}))
        ax.set_xlabel("N - N_min")
        ax.set_title(f"t_f / T_u ({which})")
    axes[0].set_ylabel("t_f / T_u (not ended: at c, censored)")
    axes[1].set_ylabel("t_f / T_u (games that ended)")
    fig.tight_layout()
    return fig


def phase_ratios_figure(phases: Mapping[str, Mapping[int, Sequence[float]]]) -> Figure:
    """Box plots of each phase's time over its bound, per N - N_min.

    Parameters
    ----------
    phases : mapping
        ``{"detect" | "observe" | "capture": {N - N_min: ratios}}``: phase
        time / corrected bound of every target whose phase finished (drawn
        on a log scale; zero times, e.g. no observation phase with
        ``k = 2``, are left out).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = Figure(figsize=(12.0, 3.6))
    axes = fig.subplots(1, 3)
    titles = {
        "detect": "detection / dT_d",
        "observe": "observation / dT_o",
        "capture": "capture / dT_c",
    }
    for ax, name in zip(axes, ("detect", "observe", "capture"), strict=True):
        positive = {x: [v for v in vs if v > 0] for x, vs in phases.get(name, {}).items()}
        _boxes(ax, positive)
        ax.set_yscale("log")  # the outliers are tens of times the bound
        ax.set_xlabel("N - N_min")
        ax.set_title(titles[name], fontsize=9)
    axes[0].set_ylabel("phase time / bound (corrected, log scale)")
    fig.tight_layout()
    return fig


#: Colours of the stages a target had reached (escape breakdown).
_STAGE_COLOURS = ("0.75", "tab:orange", "tab:blue", "tab:purple", "tab:red")


def escapes_figure(rows: Sequence[EscapeRow]) -> Figure:
    """Targets not captured per N, by the stage they had reached.

    Parameters
    ----------
    rows : sequence of mpsensor.sweep.results.EscapeRow

    Returns
    -------
    matplotlib.figure.Figure
        One panel per group; stacked bars of the fraction of targets that
        escaped (solid) or were still in S at the end (hatched), per stage.
    """
    groups: dict[str, list[EscapeRow]] = {}
    for r in rows:
        groups.setdefault(r.group, []).append(r)
    fig, axes = _panels(len(groups), 4.2, 3.0)
    for ax, (label, rs) in zip(axes, sorted(groups.items()), strict=True):
        rs = sorted(rs, key=lambda r: r.n_sensors)
        n = np.array([r.n_sensors for r in rs], dtype=float)
        total = np.array([max(r.targets, 1) for r in rs], dtype=float)
        bottom = np.zeros(len(rs))
        stages = list(rs[0].escaped_by_stage)
        for which, hatch in (("escaped_by_stage", None), ("in_game_by_stage", "//")):
            for stage, colour in zip(stages, _STAGE_COLOURS, strict=False):
                h = np.array([getattr(r, which).get(stage, 0) for r in rs]) / total
                if not h.any():
                    continue
                ax.bar(
                    n,
                    h,
                    bottom=bottom,
                    color=colour,
                    hatch=hatch,
                    width=0.8,
                    label=f"{'escaped' if hatch is None else 'in S'}: {stage}",
                )
                bottom += h
        ax.set_xlabel("N")
        ax.set_ylabel("fraction of targets")
        ax.set_title(label, fontsize=8)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=5.5)
    _suptitle(fig, "Targets not captured, by the stage they had reached")
    fig.tight_layout()
    return fig


def _save_png(fig: Figure, path: str | Path, *, dpi: int = 120) -> Path:
    """Save a figure as a PNG, atomically (:func:`mpsensor.io.atomic_write_bytes`)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return atomic_write_bytes(path, buf.getvalue())


def sweep_figures(
    cells: Sequence[CellRow],
    ratios: Mapping[str, Mapping[int, Sequence[float]]],
    phases: Mapping[str, Mapping[int, Sequence[float]]],
    escapes: Sequence[EscapeRow],
    out_dir: str | Path,
    *,
    dpi: int = 110,
) -> list[Path]:
    """The figures of a sweep report.

    ``termination_rate.png`` (:func:`termination_rate_figure`),
    ``t_f_vs_n.png`` (:func:`t_f_vs_n_figure`), ``tf_over_tu.png``
    (:func:`tf_over_tu_figure`), ``phase_ratios.png``
    (:func:`phase_ratios_figure`), ``escapes.png`` (:func:`escapes_figure`).

    Parameters
    ----------
    cells : sequence of CellRow
    ratios, phases : mapping
        As :func:`tf_over_tu_figure` and :func:`phase_ratios_figure` take them.
    escapes : sequence of EscapeRow
    out_dir : str or Path
        Directory (created if missing).
    dpi : int

    Returns
    -------
    list of Path
        The files written.
    """
    out = Path(out_dir)
    return [
        _save_png(termination_rate_figure(cells), out / "termination_rate.png", dpi=dpi),
        _save_png(t_f_vs_n_figure(cells), out / "t_f_vs_n.png", dpi=dpi),
        _save_png(tf_over_tu_figure(ratios), out / "tf_over_tu.png", dpi=dpi),
        _save_png(phase_ratios_figure(phases), out / "phase_ratios.png", dpi=dpi),
        _save_png(escapes_figure(escapes), out / "escapes.png", dpi=dpi),
    ]
