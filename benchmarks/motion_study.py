r"""The motion study of issue 22: where does Theorem 4.1's :math:`T_u` stop holding
when the targets stop moving in straight lines, and how many extra sensors buy it back?

Plays the spec ``problems/sweeps/motion_study.toml`` (or ``--spec``) with the
sweep runner (``--workers`` local processes, ``--resume`` continues the records
file): by default ``"manoeuvre"`` targets at the manoeuvre rates
``--values`` (``--param rate``, turns per s) and every :math:`N` from
:math:`N_{\min}` (eq. 4.1) to :math:`N_{\min} +` ``--extra`` (default 4), on
``--seeds`` paired seeds per cell (default: the spec's 300).  Any registered
motion model with parameters works the same way (``--motion evade --param
<its reactivity parameter> --values ...``): the axis is the sweep's
``motion_options``.

Per cell (one parameter value, one :math:`N`; one game per seed):

- **capture rate**: games that ended (every target captured before
  ``t_max``) with the 95 % Wilson interval;
- **share with** :math:`t_f > T_u`: :math:`T_u` is the corrected bound of
  Theorem 4.1 the record carries (:func:`mpsensor.bounds.t_u`, as
  ``benchmarks/bounds.py`` reads it); a game that did not end counts as
  exceeding it (it was censored at ``t_max = c T_u``, :math:`c` the spec's
  ``t_max_factor``), Wilson interval;
- **median** :math:`t_f` and :math:`t_f / T_u` with their distribution-free
  95 % intervals (a censored game counts as :math:`+\infty`, so the median is
  exact while fewer than half are censored);
- **paired against the baseline value** (the first of ``--values``, rate 0:
  straight tracks) at the same :math:`N` and seeds: the difference of the
  within-:math:`T_u` rates (exact McNemar, its exact interval) and the median
  paired difference of :math:`t_f` over the seeds where both games ended
  (95 % percentile bootstrap, 2000 resamples, seed 0).

``esc.``: games in which a target left S uncaptured (the rest of the games
that did not end were still running at ``t_max``).

Effective sample sizes: the games are unweighted, one per seed, every seed a
distinct target draw, so a cell's ESS for rates is its number of games (Kish's
ESS of equal weights); for :math:`t_f` statistics it is the games that ended
(``ended``; the others are censored at ``t_max``) and for the paired
:math:`t_f` difference the seeds where both ended (``both_ended``).

Answers, per parameter value: ``holds_from`` -- the smallest :math:`N` of the
grid at which no game exceeded :math:`T_u` (Theorem 4.1 as stated: a bound
for every game), with the Wilson upper end of the exceedance share there;
``matches_from`` -- the smallest :math:`N` whose within-:math:`T_u` rate is
at least the baseline's at :math:`N_{\min}` (point estimates);
``not_worse_from`` -- the smallest :math:`N` whose within-:math:`T_u` rate
is not shown lower than the baseline's at :math:`N_{\min}` on the same
seeds (exact McNemar, :data:`mpsensor.sweep.claims.ALPHA`; a weak criterion
with few seeds); ``extra = N - N_min``.  ``None``: not within the grid.

Writes the records (``benchmarks/results/motion_study_records[_seedsN].jsonl``,
readable by ``mpsensor report``), ``motion_study[_seedsN].json`` (cells,
answers, wall time, provenance: ``_bench.provenance``) and the figure
``benchmarks/figures/motion_study[_seedsN].png``; ``--out DIR`` puts all
three in ``DIR``.

Run: ``python benchmarks/motion_study.py`` (full: 7 500 games);
pilot: ``python benchmarks/motion_study.py --seeds 20``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
# _bench, also when the tests import this file as a module
sys.path.insert(0, str(ROOT / "benchmarks"))

from _bench import finish, provenance  # noqa: E402

from mpsensor.bounds import n_min  # noqa: E402
from mpsensor.io import write_json  # noqa: E402
from mpsensor.stats import quantile_interval  # noqa: E402
from mpsensor.sweep import load_sweep_spec, run_sweep  # noqa: E402
from mpsensor.sweep.claims import ALPHA, count, game_within, paired_difference  # noqa: E402
from mpsensor.sweep.motion_options import options_label  # noqa: E402
from mpsensor.sweep.records import GameRecord  # noqa: E402

SPEC = ROOT / "problems" / "sweeps" / "motion_study.toml"
BOOTSTRAP = 2000


def _rel(path: Path) -> str:
    """``path`` relative to the repository when inside it."""
    try:
        return str(path.resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


def _spec(args: argparse.Namespace):
    """The study's spec: the file, with the axis, N range and seeds of the flags."""
    spec = load_sweep_spec(args.spec)
    side, radius, k = spec.side[0], spec.radius[0], spec.k[0]
    low = n_min(side, radius, k)
    axes: dict = {"n_sensors": tuple(range(low, low + args.extra + 1))}
    if args.motion:
        axes["target_motion"] = (args.motion,)
    if args.values:
        axes["motion_options"] = tuple({args.param: _number(v)} for v in args.values.split(","))
    if args.seeds is not None:
        axes["seeds"] = spec.seeds[: args.seeds]
    if args.layout:
        axes["layout"] = (args.layout,)
    return spec.subset(**axes), low


def _number(text: str) -> float | int:
    value = float(text)
    return int(value) if value.is_integer() and "." not in text else value


def _ratio(r: GameRecord) -> float:
    if not r.terminated or r.t_f is None or not r.t_u_corrected:
        return math.inf
    return r.t_f / r.t_u_corrected


def _bootstrap_median(diffs: np.ndarray) -> tuple[float | None, float | None, float | None]:
    if len(diffs) == 0:
        return None, None, None
    rng = np.random.default_rng(0)
    idx = rng.integers(0, len(diffs), size=(BOOTSTRAP, len(diffs)))
    meds = np.median(diffs[idx], axis=1)
    return float(np.median(diffs)), float(np.quantile(meds, 0.025)), float(np.quantile(meds, 0.975))


def _cell(games: list[GameRecord], base: list[GameRecord] | None) -> dict:
    """The statistics of one cell (module docstring); ``base``: the baseline
    cell at the same N (None for the baseline itself)."""
    t_f = [g.t_f if g.terminated and g.t_f is not None else math.inf for g in games]
    ratios = [_ratio(g) for g in games]
    ended = count(games, lambda g: bool(g.terminated))
    exceed = count(games, lambda g: not game_within(g, g.t_u_corrected))
    finite = [x for x in ratios if math.isfinite(x)]
    out = {
        "games": len(games),
        "ess": len({g.seed for g in games}),
        "ended": ended.successes,
        "censored": len(games) - ended.successes,
        "escaped": sum(bool(g.escapes) for g in games),
        "capture": ended.to_dict(),
        "exceed_t_u": exceed.to_dict(),
        "t_u": games[0].t_u_corrected,
        "t_f_median": quantile_interval(t_f, 0.5).to_dict(),
        "ratio_median": quantile_interval(ratios, 0.5).to_dict(),
        "ratio_max_ended": max(finite) if finite else None,
        "paired": None,
    }
    if base is not None:
        by_seed = {g.seed: g for g in base}
        pairs = [(by_seed[g.seed], g) for g in games if g.seed in by_seed]
        test, diff, low, high = paired_difference(
            [game_within(a, a.t_u_corrected) for a, _ in pairs],
            [game_within(b, b.t_u_corrected) for _, b in pairs],
        )
        both = np.array(
            [b.t_f - a.t_f for a, b in pairs if a.terminated and b.terminated], dtype=float
        )
        med, lo, hi = _bootstrap_median(both)
        out["paired"] = {
            "pairs": len(pairs),
            "within_difference": diff,
            "within_low": low,
            "within_high": high,
            "mcnemar_p": test.p_value,
            "both_ended": int(len(both)),
            "t_f_difference_median": med,
            "t_f_difference_low": lo,
            "t_f_difference_high": hi,
        }
    return out


def _within_test(base: list[GameRecord] | None, games: list[GameRecord]) -> dict | None:
    """The within-T_u rate of ``games`` against the baseline cell at N_min, paired
    by seed (exact McNemar; the difference B - A with its exact interval)."""
    if not base:
        return None
    by_seed = {g.seed: g for g in base}
    pairs = [(by_seed[g.seed], g) for g in games if g.seed in by_seed]
    test, diff, low, high = paired_difference(
        [game_within(a, a.t_u_corrected) for a, _ in pairs],
        [game_within(b, b.t_u_corrected) for _, b in pairs],
    )
    return {"pairs": len(pairs), "difference": diff, "low": low, "high": high, "p": test.p_value}


def analyse(records: list[dict], n_low: int) -> tuple[list[dict], list[dict]]:
    """The cells (one per parameter value and N) and the answers per value.

    Parameters
    ----------
    records : list of dict
        The sweep's records (games that failed are left out and counted).
    n_low : int
        :math:`N_{\\min}`.

    Returns
    -------
    cells, answers : list of dict
    """
    groups: dict[tuple, list[GameRecord]] = defaultdict(list)
    order: list[tuple] = []
    for rec in records:
        r = GameRecord.from_dict(rec)
        if r.error:
            continue
        key = (r.target_motion, tuple(sorted((r.motion_options or {}).items())))
        if key not in order:
            order.append(key)
        groups[(*key, r.n_sensors)].append(r)
    ns = sorted({key[2] for key in groups})
    cells = []
    for key in order:
        for n in ns:
            games = groups.get((*key, n))
            if not games:
                continue
            base = groups.get((*order[0], n)) if key != order[0] else None
            cell = _cell(games, base)
            cell["vs_baseline_at_n_min"] = _within_test(groups.get((*order[0], n_low)), games)
            cell.update(motion=key[0], options=dict(key[1]), label=_label(key), n_sensors=n)
            cells.append(cell)
    return cells, _answers(cells, order, n_low)


def _label(key: tuple) -> str:
    return f"{key[0]} {options_label(key[1], sep='=') or 'defaults'}"


def _answers(cells: list[dict], order: list[tuple], n_low: int) -> list[dict]:
    base = next(
        (c for c in cells if c["label"] == _label(order[0]) and c["n_sensors"] == n_low), None
    )
    target = None if base is None else 1.0 - base["exceed_t_u"]["rate"]
    out = []
    for key in order:
        mine = sorted((c for c in cells if c["label"] == _label(key)), key=lambda c: c["n_sensors"])
        holds = next((c for c in mine if c["exceed_t_u"]["successes"] == 0), None)
        match = next(
            (c for c in mine if target is not None and 1.0 - c["exceed_t_u"]["rate"] >= target),
            None,
        )
        at_min = next((c for c in mine if c["n_sensors"] == n_low), None)
        not_worse = next(
            (
                c
                for c in mine
                if c["vs_baseline_at_n_min"] is not None
                and (
                    c["vs_baseline_at_n_min"]["p"] >= ALPHA
                    or (c["vs_baseline_at_n_min"]["difference"] or 0.0) >= 0.0
                )
            ),
            None,
        )
        out.append(
            {
                "label": _label(key),
                "options": dict(key[1]),
                "exceed_at_n_min": None if at_min is None else at_min["exceed_t_u"],
                "holds_from": None if holds is None else holds["n_sensors"],
                "holds_exceed_high": None if holds is None else holds["exceed_t_u"]["high"],
                "holds_extra": None if holds is None else holds["n_sensors"] - n_low,
                "matches_from": None if match is None else match["n_sensors"],
                "matches_extra": None if match is None else match["n_sensors"] - n_low,
                "not_worse_from": None if not_worse is None else not_worse["n_sensors"],
                "not_worse_extra": None if not_worse is None else not_worse["n_sensors"] - n_low,
                "baseline_within_at_n_min": target,
            }
        )
    return out


def _p(d: dict) -> str:
    if d["rate"] is None:
        return "-"
    return f"{d['rate']:.2f} [{d['low']:.2f},{d['high']:.2f}]"


def _q(d: dict, digits: int = 2) -> str:
    def f(x):
        if x is None:
            return "-"
        return "inf" if not math.isfinite(x) else f"{x:.{digits}f}"

    return f"{f(d['estimate'])} [{f(d['low'])},{f(d['high'])}]"


def print_table(cells: list[dict], answers: list[dict], n_low: int) -> None:
    """The cells and the answers, as text."""
    head = (
        f"{'cell':<22}{'N':>3}{'games':>6}{'ended':>6}{'esc.':>5}  {'capture':<18}"
        f"{'share t_f>T_u':<18}{'median t_f (s)':<24}{'median t_f/T_u':<20}"
        f"{'paired d(within)':<20}{'d t_f (both ended)':<26}"
    )
    print(head)
    for c in cells:
        p = c["paired"]
        if p is None:
            pw = pt = "(baseline)"
        else:
            pw = (
                "-"
                if p["within_difference"] is None
                else f"{p['within_difference']:+.2f} p={p['mcnemar_p']:.2g}"
            )
            pt = (
                "-"
                if p["t_f_difference_median"] is None
                else f"{p['t_f_difference_median']:+.1f} [{p['t_f_difference_low']:+.1f},"
                f"{p['t_f_difference_high']:+.1f}] n={p['both_ended']}"
            )
        print(
            f"{c['label']:<22}{c['n_sensors']:>3}{c['games']:>6}{c['ended']:>6}{c['escaped']:>5}  "
            f"{_p(c['capture']):<18}{_p(c['exceed_t_u']):<18}{_q(c['t_f_median'], 1):<24}"
            f"{_q(c['ratio_median']):<20}{pw:<20}{pt:<26}"
        )
    print()
    print(f"N_min = {n_low}; T_u holds = no game with t_f > T_u (Wilson upper end of the share)")
    print(
        f"{'cell':<22}{'share t_f>T_u at N_min':<26}{'holds from N':<22}"
        f"{'matches baseline from N':<25}not shown worse from N"
    )
    for a in answers:
        e = a["exceed_at_n_min"]
        holds = (
            "not in grid"
            if a["holds_from"] is None
            else f"{a['holds_from']} (+{a['holds_extra']}, <= {a['holds_exceed_high']:.2f})"
        )
        match = (
            "not in grid"
            if a["matches_from"] is None
            else f"{a['matches_from']} (+{a['matches_extra']})"
        )
        worse = "not in grid"
        if a["not_worse_from"] is not None:
            worse = f"{a['not_worse_from']} (+{a['not_worse_extra']})"
        print(f"{a['label']:<22}{'-' if e is None else _p(e):<26}{holds:<22}{match:<25}{worse}")


def figure(cells: list[dict], path: Path, param: str) -> None:
    """Capture rate, share with t_f > T_u and median t_f / T_u against the
    parameter, one line per N, 95 % intervals as error bars."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    for n in sorted({c["n_sensors"] for c in cells}):
        mine = [c for c in cells if c["n_sensors"] == n and param in c["options"]]
        if not mine:
            continue
        x = np.array([c["options"][param] for c in mine], dtype=float)
        for ax, name in zip(axes[:2], ("capture", "exceed_t_u"), strict=True):
            y = np.array([c[name]["rate"] for c in mine], dtype=float)
            lo = np.array([c[name]["low"] for c in mine], dtype=float)
            hi = np.array([c[name]["high"] for c in mine], dtype=float)
            ax.errorbar(x, y, yerr=[y - lo, hi - y], marker="o", capsize=3, label=f"N={n}")
        med = np.array(
            [
                c["ratio_median"]["estimate"]
                if c["ratio_median"]["estimate"] is not None
                else np.nan
                for c in mine
            ],
            dtype=float,
        )
        axes[2].plot(x, np.where(np.isfinite(med), med, np.nan), marker="o", label=f"N={n}")
    axes[0].set(ylabel="capture rate (every target, before t_max)", ylim=(-0.02, 1.02))
    axes[1].set(ylabel="share of games with t_f > T_u", ylim=(-0.02, 1.02))
    axes[2].axhline(1.0, color="k", lw=0.8, ls="--")
    axes[2].set(ylabel="median t_f / T_u (censored = inf)")
    for ax in axes:
        ax.set_xlabel(param)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(
        f"Issue 22 motion study: {cells[0]['motion']} ({cells[0]['games']} seeds per cell)"
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default=str(SPEC))
    ap.add_argument("--seeds", type=int, help="keep only the first N seeds (a pilot)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--motion", default=None, help="target_motion (default: the spec's)")
    ap.add_argument("--param", default="rate", help="the motion parameter of the axis")
    ap.add_argument("--values", default=None, help="comma-separated values (default: the spec's)")
    ap.add_argument("--layout", default=None, help="sensor layout (default: the spec's)")
    ap.add_argument("--extra", type=int, default=4, help="N from N_min to N_min + extra")
    ap.add_argument("--resume", action="store_true", help="continue the records file")
    ap.add_argument("--out", default=None, help="directory of every output (default benchmarks/)")
    args = ap.parse_args(argv)
    prov = provenance(None if argv is None else [__file__, *argv])
    spec, n_low = _spec(args)
    suffix = f"_seeds{args.seeds}" if args.seeds is not None else ""
    results = Path(args.out) if args.out else ROOT / "benchmarks" / "results"
    figures = Path(args.out) if args.out else ROOT / "benchmarks" / "figures"
    results.mkdir(parents=True, exist_ok=True)
    records_path = results / f"motion_study_records{suffix}.jsonl"
    print(
        f"spec {_rel(Path(args.spec))}: {spec.n_games} games ({len(spec.seeds)} seeds per cell, "
        f"N = {n_low}..{n_low + args.extra}, {args.workers} workers)"
    )
    t0 = time.perf_counter()
    records = run_sweep(
        spec, out=records_path, resume=args.resume, workers=args.workers, progress=True
    )
    wall = time.perf_counter() - t0
    failed = [r for r in records if r.get("error")]
    cells, answers = analyse(records, n_low)
    print_table(cells, answers, n_low)
    game_seconds = sum(r["wall_time"] or 0.0 for r in records)
    print(
        f"\n{len(records)} games ({len(failed)} failed) in {wall:.0f} s wall, "
        f"{game_seconds:.0f} s of game time ({game_seconds / max(len(records), 1):.2f} s a game)"
    )
    fig_path = figures / f"motion_study{suffix}.png"
    figure(cells, fig_path, args.param)
    out_json = results / f"motion_study{suffix}.json"
    write_json(
        out_json,
        {
            "provenance": finish(prov),
            "spec": _rel(Path(args.spec)),
            "games": len(records),
            "failed": len(failed),
            "failed_errors": sorted({r["error"] for r in failed})[:5],
            "seeds_per_cell": len(spec.seeds),
            "n_min": n_low,
            "wall_time": wall,
            "workers": args.workers,
            "game_seconds": game_seconds,
            "records": _rel(records_path),
            "figure": _rel(fig_path),
            "cells": cells,
            "answers": answers,
        },
    )
    print(f"wrote {_rel(out_json)}, {_rel(fig_path)}, {_rel(records_path)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
