r"""The records of a sweep's report (:func:`mpsensor.sweep.report`):
:class:`SweepReport` and its rows, every rate a
:class:`mpsensor.stats.Proportion` with its 95 % Wilson interval.
``SweepReport.to_dict()`` is the content of ``report.json`` (JSON has no
infinity: an unbounded interval end or an infinite median is ``null`` there).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from mpsensor._validation import fail
from mpsensor.stats import IntervalMethod, McNemarResult, Proportion, QuantileInterval

__all__ = [
    "ArmRow",
    "CellRow",
    "ClaimVerdict",
    "EscapeRow",
    "GameError",
    "PhaseRow",
    "StepRow",
    "SweepReport",
    "SweepSummary",
    "TEllRow",
]


def _kwargs(cls: type, data: Mapping[str, Any], name: str) -> dict[str, Any]:
    if not isinstance(data, Mapping):
        fail(name, f"must be a mapping of the fields of {cls.__name__}", data)
    names = {f.name for f in dataclasses.fields(cls)}
    for key in data:
        if key not in names:
            fail(f"{name}.{key}", f"unknown field of {cls.__name__}", data[key])
    return dict(data)


def _prop(data: Mapping[str, Any] | Proportion | None) -> Proportion | None:
    if data is None or isinstance(data, Proportion):
        return data
    kw = dict(data)
    kw["method"] = IntervalMethod(kw["method"])
    return Proportion(**kw)


def _plain(value: Any) -> Any:
    """A row value as JSON data: records as their dicts, an infinite or NaN
    float as None (JSON has no infinity: e.g. the median time of a cell whose
    games mostly never ended)."""
    if hasattr(value, "to_dict"):
        return _plain(value.to_dict())
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


class _Row:
    """``to_dict`` (records as dicts) and ``from_dict`` (Proportions and the
    other records rebuilt) for the frozen row dataclasses."""

    _PROPORTIONS: tuple[str, ...] = ()
    _RECORDS: Mapping[str, type] = {}

    def to_dict(self) -> dict[str, Any]:
        """Field name -> value (nested records as dicts)."""
        return {f.name: _plain(getattr(self, f.name)) for f in dataclasses.fields(self)}  # type: ignore[arg-type]

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]):  # noqa: ANN206 - returns cls
        """The record of its :meth:`to_dict`."""
        kw = _kwargs(cls, data, "row")
        for name in cls._PROPORTIONS:
            if name in kw:
                kw[name] = _prop(kw[name])
        for name, rec in cls._RECORDS.items():
            if kw.get(name) is not None:
                kw[name] = rec(**kw[name])
        for f in dataclasses.fields(cls):  # type: ignore[arg-type]
            if isinstance(kw.get(f.name), list):
                kw[f.name] = tuple(kw[f.name])
        return cls(**kw)


@dataclass(frozen=True, kw_only=True)
class SweepSummary(_Row):
    r"""What the records hold.

    Attributes
    ----------
    games, errors : int
        Every game, and those with an error (left out of everything else).
    premise_games : int
        In-scope games (targets stay in S, layout totally covers): a
        stays-inside motion such as ``reflect`` and :math:`P_S^2 = 1` of the
        initial layout -- App. C's setting approximated, not its premise
        (the name is kept as a ``report.json`` key).
    motions, layouts : tuple of str
        The target motions and sensor layouts played.
    groups : int
        Study groups (games that differ only in :math:`N` and the seed).
    min_games_per_cell : int
        The fewest games of a cell (the referee's ">= 300 per cell").
    draws : int
        Distinct target draws over every game (the effective sample size of
        a statistic pooled over every game).
    ks : tuple of int
        The values of :math:`k` played; no verdict pools games across them.
    censor_factors : tuple of float
        The :math:`c` of the games: each ran until :math:`c\,T_u`
        (corrected); "not ended by :math:`c\,T_u`" is a game still running then.
    alpha : float
        The significance level of every test of the report.
    """

    games: int
    errors: int
    premise_games: int
    motions: tuple[str, ...]
    layouts: tuple[str, ...]
    groups: int
    min_games_per_cell: int
    draws: int = 0
    ks: tuple[int, ...] = ()
    censor_factors: tuple[float, ...] = ()
    alpha: float = 0.05


@dataclass(frozen=True, kw_only=True)
class ClaimVerdict(_Row):
    """The data's verdict on one claim of Theorem 4.1.

    Attributes
    ----------
    claim : str
        A short id (``"termination"``, ``"t_f <= T_u"``, ...).
    statement : str
        The claim, in words, with the paper's equation.
    scope : str
        The games (or targets) it is checked on.
    holds : Proportion or None
        The games (targets) where it holds, with the 95 % interval of that
        rate; None for a claim without a rate (the step).
    verdict : str
        ``"holds in every game ..."``, ``"fails in ..."``, ``"no games in
        scope"``, or the step's finding.
    counterexamples : tuple of str
        Up to five game ids where it fails.
    k : int or None
        The :math:`k` of every game in scope (verdicts are per :math:`k`).
    effective_n : int or None
        Distinct target draws in scope (of targets: distinct draws times
        target indices); the games of one draw at several :math:`N` are not
        independent, so when this is smaller than ``holds.trials`` the
        interval of ``holds`` counts the draws
        (:func:`mpsensor.sweep.claims.by_draw`).
    """

    _PROPORTIONS = ("holds",)

    claim: str
    statement: str
    scope: str
    holds: Proportion | None
    verdict: str
    counterexamples: tuple[str, ...] = ()
    k: int | None = None
    effective_n: int | None = None


@dataclass(frozen=True, kw_only=True)
class CellRow(_Row):
    r"""One study cell: the games of a group at one :math:`N` (one per seed).

    Attributes
    ----------
    group : str
        The group's label (``"L=10 r=2.5 k=3 M=1 reflect theorem"``).
    side, radius : float
    k, n_targets, n_sensors : int
    target_motion, layout : str
    n_min, n_min_exception : int
        Eq. (4.1), and with App. C's integer exception.
    p_s2 : float or None
        :math:`P_S^2` of the initial layout (the smallest of the cell).
    total_coverage, premise : bool
        Every game of the cell has a totally covering layout / is in scope
        (targets stay in S, layout totally covers; the record's ``premise``).
    games : int
    terminated : Proportion
        Games that ended (every target captured).
    within_t_u, within_t_u_printed : Proportion
        Games with :math:`t_f \le T_u` (corrected / as printed); a game
        that did not end counts as not within.
    within_t_u_from_last_entry : Proportion
        :math:`t_f - t_{\text{last entry}} \le T_u` (corrected).
    within_t_u_realised : Proportion
        :math:`t_f \le T_u` with the game's realised speeds.
    t_u_corrected, t_u_printed : float
        s (the same for every game of the cell).
    t_f : QuantileInterval
        Median of :math:`t_f` over every game (a game that did not end
        counts as :math:`+\infty`), with its distribution-free 95 % interval.
    t_f_max : float or None
        Over the games that ended, s.
    ratio_max : float or None
        Largest :math:`t_f / T_u` (corrected), a game that did not end
        counted as censored at :math:`c` (``ratio_max_censored``: the
        largest is such a game, so the true value is at least this).
    ratio_realised_max : float or None
        Largest :math:`t_f / T_u` with realised speeds, over the games that
        ended.
    ell : int or None
        Largest :math:`\ell` with :math:`N \ge N_\ell`.
    t_ell : float or None
        :math:`T_\ell` for it, s.
    draws : int
        Distinct target draws of the cell (its effective sample size).
    not_ended : int
        Games not ended by :math:`c\,T_u` (a target still in S, or one that
        left S).
    censor_factor : float or None
        :math:`c` (the largest of the cell's games).
    ratio_max_censored : bool
    """

    _PROPORTIONS = (
        "terminated",
        "within_t_u",
        "within_t_u_printed",
        "within_t_u_from_last_entry",
        "within_t_u_realised",
    )
    _RECORDS = {"t_f": QuantileInterval}

    group: str
    side: float
    radius: float
    k: int
    n_targets: int
    target_motion: str
    layout: str
    n_sensors: int
    n_min: int
    n_min_exception: int
    p_s2: float | None
    total_coverage: bool
    premise: bool
    games: int
    terminated: Proportion
    within_t_u: Proportion
    within_t_u_printed: Proportion
    within_t_u_from_last_entry: Proportion
    within_t_u_realised: Proportion
    t_u_corrected: float
    t_u_printed: float
    t_f: QuantileInterval
    t_f_max: float | None
    ratio_max: float | None
    ratio_realised_max: float | None
    ell: int | None
    t_ell: float | None
    draws: int = 0
    not_ended: int = 0
    censor_factor: float | None = None
    ratio_max_censored: bool = False


@dataclass(frozen=True, kw_only=True)
class ArmRow(_Row):
    r"""Two arms compared on the same target draws, at one :math:`N`.

    Two groups that differ in one arm key only (``target_motion``,
    ``detection_model``, ``reuse``, ``layout``) play the same draws; each
    draw's outcome under both is a pair (exact McNemar test).

    Attributes
    ----------
    group : str
        The groups' common label (the arm key left out).
    arm : str
        The key that differs.
    a, b : str
        Its value in arm A and arm B.
    n_sensors : int
    outcome : str
        ``"terminated"`` (every target captured before :math:`c\,T_u`; with
        ``"cross"`` targets, before any left S) or ``"t_f <= T_u"``.
    pairs : int
        Draws played under both arms (the effective sample size).
    rate_a, rate_b : Proportion
        The outcome's rate under each arm (95 % Wilson).
    difference, low, high : float or None
        :math:`\hat p_B - \hat p_A` and its 95 % interval
        (:func:`mpsensor.sweep.claims.paired_difference`).
    test : McNemarResult
    verdict : str
        At :attr:`SweepSummary.alpha`: ``"B higher (p = ... < alpha = 0.05)"``,
        ``"B lower ..."`` or ``"no difference shown at alpha = 0.05 (p = ...)"``.
    """

    _PROPORTIONS = ("rate_a", "rate_b")
    _RECORDS = {"test": McNemarResult}

    group: str
    arm: str
    a: str
    b: str
    n_sensors: int
    outcome: str
    pairs: int
    rate_a: Proportion
    rate_b: Proportion
    difference: float | None
    low: float | None
    high: float | None
    test: McNemarResult
    verdict: str


@dataclass(frozen=True, kw_only=True)
class StepRow(_Row):
    r"""Where termination steps up in one group, and which :math:`N_{\min}` that supports.

    Attributes
    ----------
    group : str
    n_min, n_min_exception : int
    all_terminate_from : int or None
        The smallest :math:`N` of the grid from which every game (every
        larger :math:`N` too) terminated; None if there is none.
    plateau_from : int or None
        The smallest :math:`N` after which no larger :math:`N` of the grid
        terminates significantly more often (paired exact McNemar test,
        two-sided, 5 %, the same seeds at both :math:`N`).
    at_n_min : McNemarResult or None
        :math:`N_{\min} - 1` against :math:`N_{\min}` (same seeds), when
        both are in the grid.
    at_n_min_exception : McNemarResult or None
        The same at App. C's :math:`N_{\min}`.
    supported : str
        Which :math:`N_{\min}` the step supports: ``"eq. 4.1"``, ``"App. C
        exception"``, ``"both (they agree)"``, ``"neither (step at N = n)"``,
        ``"no significant step within the grid ..."``, ``"undetermined:
        ..."`` (e.g. no game terminated), or ``"not significant at alpha =
        0.05 ..."`` when the paired test at the step (the N below it against
        it) has :math:`p \ge \alpha`.  The step is ``all_terminate_from``
        when there is one, else ``plateau_from``.
    at_step : McNemarResult or None
        The N of the grid below the step against the step.
    """

    _RECORDS = {
        "at_n_min": McNemarResult,
        "at_n_min_exception": McNemarResult,
        "at_step": McNemarResult,
    }

    group: str
    n_min: int
    n_min_exception: int
    all_terminate_from: int | None
    plateau_from: int | None
    at_n_min: McNemarResult | None
    at_n_min_exception: McNemarResult | None
    supported: str
    at_step: McNemarResult | None = None


@dataclass(frozen=True, kw_only=True)
class PhaseRow(_Row):
    r"""One phase of App. C's bound, per target, in one cell.

    Attributes
    ----------
    group : str
    n_sensors : int
    draws : int or None
        Distinct target draws of the cell.
    phase : str
        ``"detect"`` (entry to the second distinct detection, against
        :math:`\Delta T_d`), ``"observe"`` (second to ``k``-th, against
        :math:`\Delta T_o`), ``"capture"`` (fully observed to captured,
        against :math:`\Delta T_c`).
    bound, bound_printed : float
        The phase bound, corrected and as printed, s.
    targets : int
        Targets whose phase finished, or did not finish although the game
        ran longer than the bound after the phase began (those count as
        beyond the bound); targets that left the game earlier are not
        counted.
    within, within_printed : Proportion
        Targets whose phase took at most the bound.
    ratio_median, ratio_max : float or None
        Phase time / corrected bound over the targets whose phase finished.
    """

    _PROPORTIONS = ("within", "within_printed")

    group: str
    n_sensors: int
    phase: str
    bound: float
    bound_printed: float
    targets: int
    within: Proportion
    within_printed: Proportion
    ratio_median: float | None
    ratio_max: float | None
    draws: int | None = None


@dataclass(frozen=True, kw_only=True)
class EscapeRow(_Row):
    """The targets of one cell that were not captured, by fate and stage.

    Attributes
    ----------
    group : str
    n_sensors, targets, escaped, in_game : int
        Targets of the cell; of them escaped (left S) and still in S at the
        end (not captured).
    escaped_by_stage, in_game_by_stage : dict
        :class:`~mpsensor.sim.outcomes.TargetStage` value -> count.
    """

    group: str
    n_sensors: int
    targets: int
    escaped: int
    in_game: int
    escaped_by_stage: dict[str, int]
    in_game_by_stage: dict[str, int]


@dataclass(frozen=True, kw_only=True)
class TEllRow(_Row):
    r""":math:`T_\ell` (eq. 4.5) of one group and :math:`\ell` against the observed :math:`t_f`.

    Attributes
    ----------
    group : str
    ell, n_ell : int
        :math:`\ell = 1 .. \ell_{\max}` and :func:`mpsensor.bounds.n_ell`.
    t_ell_corrected, t_ell_printed : float
        s.
    n_sensors : int
    n_at_least_n_ell : bool
    games, terminated : int
    t_f_max : float or None
        Over the terminated games, s.
    within_t_ell : Proportion
        Games with :math:`t_f \le T_\ell` (corrected; not ended: not within).
    """

    _PROPORTIONS = ("within_t_ell",)

    group: str
    ell: int
    n_ell: int
    t_ell_corrected: float
    t_ell_printed: float
    n_sensors: int
    n_at_least_n_ell: bool
    games: int
    terminated: int
    t_f_max: float | None
    within_t_ell: Proportion


@dataclass(frozen=True)
class GameError:
    """A game left out of the report: its id and ``"ExceptionType: message"``."""

    game_id: str
    error: str

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> GameError:
        """The record of its :meth:`to_dict`."""
        return cls(**_kwargs(cls, data, "error"))

    def to_dict(self) -> dict[str, Any]:
        """``game_id`` and ``error``."""
        return {"game_id": self.game_id, "error": self.error}


#: The sections of report.json, in order (the :class:`SweepReport` fields).
_SECTIONS: dict[str, type] = {
    "verdicts": ClaimVerdict,
    "all_games_verdicts": ClaimVerdict,
    "cells": CellRow,
    "steps": StepRow,
    "phases": PhaseRow,
    "escapes": EscapeRow,
    "t_ell": TEllRow,
    "arms": ArmRow,
    "errors": GameError,
}


@dataclass(frozen=True, kw_only=True)
class SweepReport:
    r"""What :func:`mpsensor.sweep.report` found and wrote.

    Attributes
    ----------
    summary : SweepSummary
    verdicts : tuple of ClaimVerdict
        One per claim of Theorem 4.1 (and per variant of its bound), on the
        in-scope games (targets stay in S, layout totally covers), then one
        per worst-case search.
    all_games_verdicts : tuple of ClaimVerdict
        The same claims on every game (in scope or not).
    cells : tuple of CellRow
    steps : tuple of StepRow
    phases : tuple of PhaseRow
    escapes : tuple of EscapeRow
    t_ell : tuple of TEllRow
    arms : tuple of ArmRow
        The paired comparisons of the arms.
    errors : tuple of GameError
    worst_cases : tuple of dict
        The worst-case searches given to the report
        (:meth:`mpsensor.sweep.WorstCaseResult.to_dict`).
    files : tuple of str
        The files written: the figures, ``report.md``, ``report.json``
        (and the Parquet tables when asked for).
    """

    summary: SweepSummary
    verdicts: tuple[ClaimVerdict, ...]
    all_games_verdicts: tuple[ClaimVerdict, ...]
    cells: tuple[CellRow, ...]
    steps: tuple[StepRow, ...]
    phases: tuple[PhaseRow, ...]
    escapes: tuple[EscapeRow, ...]
    t_ell: tuple[TEllRow, ...]
    errors: tuple[GameError, ...]
    arms: tuple[ArmRow, ...] = ()
    worst_cases: tuple[dict[str, Any], ...] = ()
    files: tuple[str, ...] = ()

    def verdict(self, claim: str, k: int | None = None) -> ClaimVerdict:
        """The verdict on one claim, by its id (and :math:`k`, needed when
        the report has several)."""
        found = [v for v in self.verdicts if v.claim == claim and (k is None or v.k == k)]
        if len(found) == 1:
            return found[0]
        if len(found) > 1:
            fail("k", f"must be given: claim {claim!r} has a verdict per k", k)
        fail("claim", f"must be one of {sorted({v.claim for v in self.verdicts})}", claim)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SweepReport:
        """The record of its :meth:`to_dict` (a parsed ``report.json``)."""
        kw = _kwargs(cls, data, "report")
        out: dict[str, Any] = {"summary": SweepSummary.from_dict(kw["summary"])}
        for name, row in _SECTIONS.items():
            out[name] = tuple(row.from_dict(r) for r in kw.get(name, ()))
        out["worst_cases"] = tuple(dict(w) for w in kw.get("worst_cases", ()))
        out["files"] = tuple(kw.get("files", ()))
        return cls(**out)

    def to_dict(self) -> dict[str, Any]:
        """The content of ``report.json``."""
        out: dict[str, Any] = {"summary": self.summary.to_dict()}
        for name in _SECTIONS:
            out[name] = [r.to_dict() for r in getattr(self, name)]
        out["worst_cases"] = [_plain(dict(w)) for w in self.worst_cases]
        out["files"] = list(self.files)
        return out
