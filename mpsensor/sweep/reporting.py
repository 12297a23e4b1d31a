r"""Tables, figures and verdicts of a sweep: :func:`report`.

The report checks each claim of Theorem 4.1 (termination with
:math:`N \ge N_{\min}` on the in-scope games (targets stay in S, layout
totally covers), :math:`t_f \le T_u` in its
variants, each phase per target, :math:`N < N_{\min}` not guaranteed,
:math:`t_f \le T_\ell`, and where termination steps up: the verdicts of
:mod:`mpsensor.sweep.claims`) on the records of
:func:`mpsensor.sweep.run_sweep`, with a 95 % Wilson interval on every rate.
"""

from __future__ import annotations

import dataclasses
import math
import os
import warnings
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mpsensor._validation import fail
from mpsensor.bounds import Speeds, ell_max, n_ell, t_ell
from mpsensor.errors import require_extra
from mpsensor.io import atomic_write_text, write_json
from mpsensor.io.files import atomic_path
from mpsensor.scenario.motion import motion_class
from mpsensor.sim.outcomes import TargetFate, TargetStage
from mpsensor.stats import mcnemar_exact, proportion, quantile_interval
from mpsensor.sweep.arms import arm_rows
from mpsensor.sweep.claims import (
    ALPHA,
    PHASES,
    censor_factor,
    censored_ratio,
    count,
    draws,
    game_within,
    largest,
    phase_outcome,
    ratio,
    verdicts,
    worst_verdicts,
)
from mpsensor.sweep.figures import sweep_figures
from mpsensor.sweep.files import read_record_dicts, records_frame, target_table
from mpsensor.sweep.markdown import markdown
from mpsensor.sweep.motion_options import normalise_options, options_label
from mpsensor.sweep.params import PARAM_KEYS
from mpsensor.sweep.records import GameRecord
from mpsensor.sweep.results import (
    CellRow,
    EscapeRow,
    GameError,
    PhaseRow,
    StepRow,
    SweepReport,
    SweepSummary,
    TEllRow,
)

__all__ = ["report"]

#: The parameters of a study group: every parameter of a game (the spec's
#: :data:`~mpsensor.sweep.params.PARAM_KEYS`) but N and the seed.
_GROUP_KEYS = tuple(key for key in PARAM_KEYS if key not in ("n_sensors", "seed"))
#: Always in a group's label, with their short names.
_LABEL_KEYS = {"side": "L", "radius": "r", "k": "k", "n_targets": "M"}
#: A parameter's value in a record written before the key existed.
_OLD_DEFAULTS = {
    "target_motion": "cross",
    "layout": "ring",
    "policy": "reward",
    "target_prior": "restricted",
    "detection_model": "entry",
    "reuse": False,
}


def _motion(r: GameRecord) -> str:
    return r.target_motion or "cross"


def _layout(r: GameRecord) -> str:
    return r.layout or "ring"


def _group_key(r: GameRecord) -> tuple:
    values = []
    for key in _GROUP_KEYS:
        value = getattr(r, key)
        if key == "motion_options":  # a table in the record; None: the defaults
            value = normalise_options(value)
        values.append(_OLD_DEFAULTS[key] if value is None and key in _OLD_DEFAULTS else value)
    return tuple(values)


def _value_label(name: str, value: Any) -> str:
    if name == "motion_options":
        return options_label(value, sep="=") or "motion_options=defaults"
    return f"{name}={value}"


def _labels(keys: Iterable[tuple]) -> dict[tuple, str]:
    """A short label per group: L, r, k, M, the motion, the layout, and
    every other parameter that differs between groups."""
    keys = list(keys)
    varying = [
        i
        for i, name in enumerate(_GROUP_KEYS)
        if name not in _LABEL_KEYS
        and name not in ("target_motion", "layout")
        and len({k[i] for k in keys}) > 1
    ]
    out = {}
    for key in keys:
        parts = [f"{short}={key[_GROUP_KEYS.index(name)]:g}" for name, short in _LABEL_KEYS.items()]
        parts += [key[_GROUP_KEYS.index("target_motion")], key[_GROUP_KEYS.index("layout")]]
        parts += [_value_label(_GROUP_KEYS[i], key[i]) for i in varying]
        out[key] = " ".join(parts)
    return out


# --------------------------------------------------------------------------
# cells


def _cell(label: str, games: Sequence[GameRecord]) -> CellRow:
    r = games[0]
    t_f = [g.t_f if g.terminated and g.t_f is not None else math.inf for g in games]
    ps = [g.p_s2 for g in games if g.p_s2 is not None]
    censored = [censored_ratio(g) for g in games]
    top = max((c for c in censored if c[0] is not None), default=(None, False))
    cs = [c for c in (censor_factor(g) for g in games) if c is not None]
    return CellRow(
        group=label,
        side=r.side,
        radius=r.radius,
        k=r.k,
        n_targets=r.n_targets,
        target_motion=_motion(r),
        layout=_layout(r),
        n_sensors=r.n_sensors,
        n_min=r.n_min,
        n_min_exception=r.n_min_exception if r.n_min_exception is not None else r.n_min,
        p_s2=min(ps) if ps else None,
        total_coverage=all(bool(g.total_coverage) for g in games),
        premise=all(bool(g.premise) for g in games),
        games=len(games),
        terminated=count(games, lambda g: bool(g.terminated)),
        within_t_u=count(games, lambda g: game_within(g, g.t_u_corrected)),
        within_t_u_printed=count(games, lambda g: game_within(g, g.t_u_printed)),
        within_t_u_from_last_entry=count(
            games, lambda g: game_within(g, g.t_u_corrected, from_last_entry=True)
        ),
        within_t_u_realised=count(games, lambda g: game_within(g, g.t_u_realised)),
        t_u_corrected=r.t_u_corrected,
        t_u_printed=r.t_u_printed,
        t_f=quantile_interval(t_f, 0.5),
        t_f_max=largest(g.t_f for g in games if g.terminated),
        ratio_max=top[0],
        ratio_realised_max=largest(ratio(g, g.t_u_realised) for g in games),
        ell=r.ell,
        t_ell=r.t_ell,
        draws=draws(games),
        not_ended=sum(not g.terminated for g in games),
        censor_factor=max(cs) if cs else None,
        ratio_max_censored=bool(top[1]),
    )


# --------------------------------------------------------------------------
# phases


def _phase_rows(label: str, games: Sequence[GameRecord]) -> list[PhaseRow]:
    rows = []
    for name, start, end, b_corr, b_print in PHASES:
        ok, ok_p, ratios = [], [], []
        for r in games:
            bound, printed = getattr(r, b_corr), getattr(r, b_print)
            for o in r.target_records():
                within, value = phase_outcome(r, o, start, end, bound)
                if within is None:
                    continue
                ok.append(within)
                ok_p.append(phase_outcome(r, o, start, end, printed)[0] is not False)
                if value is not None and bound:
                    ratios.append(value / bound)
        r0 = games[0]
        rows.append(
            PhaseRow(
                group=label,
                n_sensors=r0.n_sensors,
                phase=name,
                bound=getattr(r0, b_corr),
                bound_printed=getattr(r0, b_print),
                targets=len(ok),
                within=proportion(sum(ok), len(ok)),
                within_printed=proportion(sum(ok_p), len(ok_p)),
                ratio_median=float(np.median(ratios)) if ratios else None,
                ratio_max=max(ratios) if ratios else None,
                draws=draws(games),
            )
        )
    return rows


def _escape_row(label: str, games: Sequence[GameRecord]) -> EscapeRow:
    escaped: dict[str, int] = dict.fromkeys((str(s) for s in TargetStage), 0)
    in_game: dict[str, int] = dict.fromkeys((str(s) for s in TargetStage), 0)
    total = 0
    for r in games:
        for o in r.target_records():
            total += 1
            if o.fate is TargetFate.ESCAPED:
                escaped[str(o.stage)] += 1
            elif o.fate is TargetFate.INSIDE:
                in_game[str(o.stage)] += 1
    return EscapeRow(
        group=label,
        n_sensors=games[0].n_sensors,
        targets=total,
        escaped=sum(escaped.values()),
        in_game=sum(in_game.values()),
        escaped_by_stage=escaped,
        in_game_by_stage=in_game,
    )


# --------------------------------------------------------------------------
# the step


def _paired(a: Sequence[GameRecord], b: Sequence[GameRecord]) -> tuple[list[bool], list[bool]]:
    """Termination of the same seeds at two N (seeds present in both)."""
    by_seed = {r.seed: bool(r.terminated) for r in b}
    seeds = [r.seed for r in a if r.seed in by_seed]
    ta = {r.seed: bool(r.terminated) for r in a}
    return [ta[s] for s in seeds], [by_seed[s] for s in seeds]


def _step(label: str, per_n: Mapping[int, Sequence[GameRecord]]) -> StepRow:
    ns = sorted(per_n)
    r0 = per_n[ns[0]][0]
    nmin = r0.n_min
    nmin_x = r0.n_min_exception if r0.n_min_exception is not None else nmin
    rate = {n: sum(bool(r.terminated) for r in per_n[n]) / len(per_n[n]) for n in ns}
    all_from = None
    for i, n in enumerate(ns):
        if all(rate[m] == 1.0 for m in ns[i:]):
            all_from = n
            break
    plateau = None
    for i, n in enumerate(ns):
        better = False
        for m in ns[i + 1 :]:
            a, b = _paired(per_n[n], per_n[m])
            if rate[m] > rate[n] and a and mcnemar_exact(a, b).p_value < ALPHA:
                better = True
                break
        if not better:
            plateau = n
            break

    def at(n: int):
        if n in per_n and n - 1 in per_n:
            a, b = _paired(per_n[n - 1], per_n[n])
            return mcnemar_exact(a, b) if a else None
        return None

    step = all_from if all_from is not None else plateau
    at_step = None
    if step is not None and step != ns[0]:
        below = ns[ns.index(step) - 1]
        a, b = _paired(per_n[below], per_n[step])
        at_step = mcnemar_exact(a, b) if a else None
    if max(rate.values()) == 0.0:
        supported = "undetermined: no game of the grid terminated"
    elif step is None:
        supported = "undetermined"
    elif step == ns[0]:
        supported = f"no significant step within the grid (N >= {step} alike)"
    elif step == nmin == nmin_x:
        supported = "both (they agree)"
    elif step == nmin_x:
        supported = "App. C exception"
    elif step == nmin:
        supported = "eq. 4.1"
    else:
        supported = f"neither (step at N = {step})"
    if step is not None and step != ns[0] and (at_step is None or at_step.p_value >= ALPHA):
        p = "no pairs" if at_step is None else f"p = {at_step.p_value:.3g}"
        supported = (
            f"not significant at alpha = {ALPHA:g} ({p} >= alpha at N = {step}): "
            f"not supported (the point estimate would say: {supported})"
        )
    return StepRow(
        group=label,
        n_min=nmin,
        n_min_exception=nmin_x,
        all_terminate_from=all_from,
        plateau_from=plateau,
        at_n_min=at(nmin),
        at_n_min_exception=at(nmin_x) if nmin_x != nmin else None,
        supported=supported,
        at_step=at_step,
    )


# --------------------------------------------------------------------------
# T_l


def _t_ell_rows(label: str, per_n: Mapping[int, Sequence[GameRecord]]) -> list[TEllRow]:
    r0 = next(iter(per_n.values()))[0]
    side, radius, k, m = r0.side, r0.radius, r0.k, r0.n_targets
    speeds = {
        "v_target_min": r0.v_target_min,
        "v_target_mean": 0.5 * (r0.v_target_min + r0.v_target_max),
        "v_pursuer_mean": r0.v_pursuer_max,
        "v_pursuer_max": r0.v_pursuer_max,
    }
    rows = []
    for ell in range(1, ell_max(side, radius) + 1):
        n_l = n_ell(side, radius, k, m, ell)
        tl = t_ell(side, radius, ell, Speeds(**speeds), k=k)
        tl_p = t_ell(side, radius, ell, Speeds(**speeds), k=k, as_printed=True)
        for n in sorted(per_n):
            sel = per_n[n]
            rows.append(
                TEllRow(
                    group=label,
                    ell=ell,
                    n_ell=n_l,
                    t_ell_corrected=tl,
                    t_ell_printed=tl_p,
                    n_sensors=n,
                    n_at_least_n_ell=n >= n_l,
                    games=len(sel),
                    terminated=sum(bool(r.terminated) for r in sel),
                    t_f_max=largest(r.t_f for r in sel if r.terminated),
                    within_t_ell=count(sel, lambda r, b=tl: game_within(r, b)),
                )
            )
    return rows


# --------------------------------------------------------------------------
# --------------------------------------------------------------------------
def _figure_values(games: Sequence[GameRecord]) -> tuple[dict, dict]:
    """The ratios of the box plots: t_f / T_u and phase / bound, per N - N_min
    (t_f / T_u corrected: a game that did not end at c, censored; printed:
    the games that ended)."""
    ratios: dict[str, dict[int, list[float]]] = {"corrected": {}, "printed": {}}
    phases: dict[str, dict[int, list[float]]] = {name: {} for name, *_ in PHASES}
    for r in games:
        x = r.n_sensors - r.n_min
        value = censored_ratio(r)[0]  # a game that did not end: at c (censored)
        if value is not None:
            ratios["corrected"].setdefault(x, []).append(value)
        value = ratio(r, r.t_u_printed)
        if value is not None:
            ratios["printed"].setdefault(x, []).append(value)
        for name, start, end, b_corr, _ in PHASES:
            bound = getattr(r, b_corr)
            for o in r.target_records():
                t0, t1 = getattr(o, start), getattr(o, end)
                if t0 is not None and t1 is not None and bound:
                    phases[name].setdefault(x, []).append((t1 - t0) / bound)
    return ratios, phases


# --------------------------------------------------------------------------
# the verb


def _records(records_or_path: Any) -> list[dict[str, Any]]:
    if isinstance(records_or_path, (str, os.PathLike)):
        return read_record_dicts(records_or_path, name="records_or_path")
    if isinstance(records_or_path, (bytes, Mapping)) or not isinstance(records_or_path, Iterable):
        fail(
            "records_or_path",
            "must be a records file, a DataFrame of load_records or an iterable of records",
            records_or_path,
        )
    if hasattr(records_or_path, "to_dict") and hasattr(records_or_path, "columns"):
        rows = records_or_path.to_dict("records")
        out = []
        for row in rows:
            rec = {k: (None if _missing(v) else v) for k, v in row.items()}
            if isinstance(rec.get("versions"), str):
                import json

                rec["versions"] = json.loads(rec["versions"])
            out.append(rec)
        return out
    out = []
    for i, r in enumerate(records_or_path):
        if not isinstance(r, Mapping):
            fail(f"records_or_path[{i}]", "must be a record (a mapping)", r)
        out.append(dict(r))
    return out


def _missing(value: Any) -> bool:
    try:
        import pandas as pd

        return value is pd.NA or (isinstance(value, float) and math.isnan(value))
    except ImportError:  # pragma: no cover
        return False


def _out_dir(out_dir: Any, parquet: Any, worst_cases: Any) -> Path:
    """Check the arguments of :func:`report`; the output directory, created."""
    if not isinstance(out_dir, (str, os.PathLike)):
        fail("out_dir", "must be a path", out_dir)
    if not isinstance(parquet, bool):
        fail("parquet", "must be a bool", parquet)
    if parquet:  # before any work: a missing extra is one line, not a late ImportError
        require_extra("pyarrow", "parquet", "Parquet tables (report --parquet)")
    if not isinstance(worst_cases, (list, tuple)) or not all(
        isinstance(w, Mapping) for w in worst_cases
    ):
        fail("worst_cases", "must be a sequence of WorstCaseResult.to_dict() dicts", worst_cases)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        fail("out_dir", "is a file; give a directory", os.fspath(out_dir))
    out.mkdir(parents=True, exist_ok=True)
    return out


def _mixed_specs(records: Sequence[Mapping[str, Any]]) -> str:
    """One line when the records come from more than one sweep spec (several
    ``spec_hash`` values: a file resumed with another spec), warned; else ``""``."""
    hashes = sorted({str(r["spec_hash"]) for r in records if r.get("spec_hash") is not None})
    if len(hashes) < 2:
        return ""
    note = (
        f"the records come from {len(hashes)} sweep specs (spec_hash {', '.join(hashes)});"
        " every statistic pools them"
    )
    warnings.warn(note, RuntimeWarning, stacklevel=3)
    return note


def _with_note(text: str, note: str) -> str:
    """``report.md`` with the warning ``note`` (if any) after its title."""
    title, _, rest = text.partition("\n")
    return f"{title}\n\n**Warning:** {note}.\n{rest}" if note else text


def _verdicts_per_k(
    ok: Sequence[GameRecord],
    premise: Sequence[GameRecord],
    steps: Sequence[StepRow],
    steps_premise: Sequence[StepRow],
    k_of: Mapping[str, int],
) -> tuple[list, list]:
    """The verdicts on the in-scope games and on every game, one set per k
    (never pooled across k; each verdict carries its k, an empty scope too)."""
    on_premise: list = []
    extra: list = []
    for k in sorted({r.k for r in ok}) or [None]:
        of_k = [s for s in steps_premise if k_of[s.group] == k]
        everyone = [s for s in steps if k_of[s.group] == k]
        scope = "" if k is None else f", k = {k}"
        mine = verdicts([r for r in premise if r.k == k], f"in-scope games{scope}", "", of_k)
        on_premise += [dataclasses.replace(v, k=k) for v in mine]
        mine = verdicts([r for r in ok if r.k == k], f"all games{scope}", "all: ", everyone)
        extra += [dataclasses.replace(v, k=k) for v in mine]
    return on_premise, extra


def report(
    records_or_path: Iterable[Mapping[str, Any]] | str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    worst_cases: Sequence[Mapping[str, Any]] = (),
    parquet: bool = False,
) -> SweepReport:
    r"""Verdicts, tables and figures of a sweep: ``report.md``, PNGs, ``report.json``.

    Records with an ``error`` are listed but left out of every statistic.
    Records of several sweep specs (several ``spec_hash`` values) are pooled
    with one ``RuntimeWarning``, also stated at the top of ``report.md``.

    Parameters
    ----------
    records_or_path : iterable of dict, DataFrame or path
        Records of :func:`mpsensor.sweep.run_sweep` (dicts with the fields
        of :class:`~mpsensor.sweep.records.GameRecord`), the frame of
        :func:`~mpsensor.sweep.load_records`, or a records file.
    out_dir : path
        Created if needed.
    worst_cases : sequence of dict
        :meth:`mpsensor.sweep.WorstCaseResult.to_dict` of worst-case
        searches to state in the report.
    parquet : bool
        Also write ``games.parquet`` (:func:`~mpsensor.sweep.load_records`'s
        frame) and ``targets.parquet`` (:func:`~mpsensor.sweep.target_table`).

    Returns
    -------
    SweepReport
        The verdicts on the in-scope games (targets stay in S, layout
        totally covers: ``verdicts``) and on every game
        (``all_games_verdicts``), the rows of every
        table and the files written (``termination_rate.png``,
        ``t_f_vs_n.png``, ``tf_over_tu.png``, ``phase_ratios.png``,
        ``escapes.png``, ``report.md``, ``report.json``);
        ``report.json`` holds its :meth:`~SweepReport.to_dict`.

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        For a missing or malformed records file or record (naming the line
        and the field), or an ``out_dir`` that is a file.
    """
    records = _records(records_or_path)
    mixed = _mixed_specs(records)
    games = [GameRecord.from_dict(r) for r in records]
    out = _out_dir(out_dir, parquet, worst_cases)
    ok = [r for r in games if r.error is None]
    for r in ok:
        for name in ("side", "radius", "k", "n_sensors", "n_targets", "n_min", "terminated"):
            if getattr(r, name) is None:
                fail(f"record {r.game_id}.{name}", "must be set in a game without an error")
    errors = tuple(GameError(r.game_id, r.error) for r in games if r.error is not None)
    groups: dict[tuple, dict[int, list[GameRecord]]] = defaultdict(lambda: defaultdict(list))
    for r in ok:
        groups[_group_key(r)][r.n_sensors].append(r)
    labels = _labels(groups)
    cells, phases, escapes, steps, steps_premise, tl = [], [], [], [], [], []
    k_of: dict[str, int] = {}
    for key in sorted(groups, key=lambda k: tuple(str(x) for x in k)):
        per_n = groups[key]
        for n in sorted(per_n):
            cells.append(_cell(labels[key], per_n[n]))
            phases += _phase_rows(labels[key], per_n[n])
            escapes.append(_escape_row(labels[key], per_n[n]))
        step = _step(labels[key], per_n)
        k_of[step.group] = key[_GROUP_KEYS.index("k")]
        steps.append(step)
        if motion_class(key[_GROUP_KEYS.index("target_motion")], "target_motion").stays_inside:
            steps_premise.append(step)  # targets stay in S: the in-scope groups
        tl += _t_ell_rows(labels[key], per_n)
    premise = [r for r in ok if r.premise]
    ks = sorted({r.k for r in ok})
    on_premise, extra = _verdicts_per_k(ok, premise, steps, steps_premise, k_of)
    on_premise += worst_verdicts(worst_cases)
    summary = SweepSummary(
        games=len(games),
        errors=len(errors),
        premise_games=len(premise),
        motions=tuple(sorted({_motion(r) for r in ok})),
        layouts=tuple(sorted({_layout(r) for r in ok})),
        groups=len(groups),
        min_games_per_cell=min((c.games for c in cells), default=0),
        draws=draws(ok),
        ks=tuple(ks),
        censor_factors=tuple(
            sorted({round(c, 6) for c in (censor_factor(r) for r in ok) if c is not None})
        ),
        alpha=ALPHA,
    )
    shown = premise or ok  # the box plots pool the in-scope games when there are any
    figures = sweep_figures(cells, *_figure_values(shown), escapes, out) if ok else []
    files = [*figures, out / "report.md", out / "report.json"]
    if parquet:
        for name, frame in (("games", records_frame), ("targets", target_table)):
            with atomic_path(out / f"{name}.parquet") as tmp:  # never through a symlink
                frame(records).to_parquet(tmp)
        files += [out / "games.parquet", out / "targets.parquet"]
    rep = SweepReport(
        summary=summary,
        verdicts=tuple(on_premise),
        cells=tuple(cells),
        steps=tuple(steps),
        phases=tuple(phases),
        escapes=tuple(escapes),
        t_ell=tuple(tl),
        arms=tuple(arm_rows(groups, _GROUP_KEYS)),
        errors=errors,
        all_games_verdicts=tuple(extra),
        worst_cases=tuple(dict(w) for w in worst_cases),
        files=tuple(str(p) for p in files),
    )
    atomic_write_text(out / "report.md", _with_note(markdown(rep, figures), mixed))
    write_json(out / "report.json", rep.to_dict())
    return rep
