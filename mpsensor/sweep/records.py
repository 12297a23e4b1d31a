r"""The records of a sweep and their files.

- :class:`GameRecord`: one game, one line of the JSON Lines file of
  :func:`mpsensor.sweep.run_sweep` (:data:`GAME_RECORD_FIELDS` is the one
  list of its fields); :func:`load_records` reads such a file,
  :func:`write_records` rewrites one atomically, :func:`append_record` adds
  one line.
- :class:`SweepReport` and its rows (:class:`SweepAnswers`,
  :class:`TerminationRow`, :class:`RatioRow`, :class:`RatioStats`,
  :class:`TEllRow`, :class:`GameError`): what
  :func:`mpsensor.sweep.report` computes; ``to_dict()`` is the content of
  its ``report.json``.

The records of a file stay plain dicts (``GameRecord.to_dict()``) where
they cross a process boundary or are returned by :func:`load_records` and
:func:`~mpsensor.sweep.run_sweep`.
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from mpsensor._validation import fail
from mpsensor.io import atomic_write_text, to_jsonable

__all__ = [
    "GAME_RECORD_FIELDS",
    "RESULT_FIELDS",
    "GameError",
    "GameRecord",
    "RatioRow",
    "RatioStats",
    "SweepAnswers",
    "SweepReport",
    "TEllRow",
    "TerminationRow",
    "append_record",
    "dumps_record",
    "load_records",
    "write_records",
]


def _from_dict(cls: type, data: Mapping[str, Any], name: str) -> dict[str, Any]:
    """The keyword arguments of ``cls`` in ``data``; an unknown key is an error."""
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    for key in data:
        if key not in names:
            fail(f"{name}.{key}", f"unknown field of {cls.__name__}", data[key])
    return dict(data)


# --------------------------------------------------------------------------
# one game


@dataclass(frozen=True, kw_only=True)
class GameRecord:
    r"""The record of one game of a sweep (a line of its JSON Lines file).

    The parameters are those of :meth:`mpsensor.sweep.SweepSpec.games`;
    the bounds are those of :mod:`mpsensor.bounds` with the speeds of the
    spec: ``v_target_min``, ``v_target_mean = (v_target_min +
    v_target_max) / 2`` (not the drawn speeds) and ``v_pursuer_mean =
    v_pursuer_max`` (sensors drive their references at full speed).  A
    field missing from a line reads as ``None``.

    Parameters
    ----------
    game_id : str
        :func:`mpsensor.sweep.game_id`.
    side, radius : float
        :math:`L` and :math:`r`, m.
    k, n_sensors, n_targets : int
        Required detections, :math:`N`, :math:`M`.
    v_target_min, v_target_max : float
        Target speed range, m/s.
    v_pursuer_max, omega_max : float
        Sensor limits, m/s and rad/s.
    dt : float
        Game time step, s.
    t_max, t_max_factor : float or None
        The spec's time limit (s), or the factor of the corrected
        :math:`T_u` used when ``t_max`` is None.
    target_interval, heading_spread : float
        s and rad (:func:`mpsensor.sweep.make_game`).
    capture_radius : float or None
        m (None: ``0.02 L``).
    capture_timeframe, replan_interval : float
        s.
    seed : int
    n_min : int or None
        :func:`mpsensor.bounds.n_min`.
    t_u_printed, t_u_corrected : float or None
        :func:`mpsensor.bounds.t_u` as printed and corrected, s.
    t_max_used : float or None
        The time limit the game ran with, s; absent from the line (None)
        when the game did not run.
    terminated : bool or None
        Every target captured before ``t_max_used``.
    t_f : float or None
        End time of a terminated game, s.
    end_time : float or None
        When the game stopped, s.
    captures, detections, escapes : int or None
        Counts of the game's summary.
    wall_time : float or None
        s (None for an executor failure).
    error : str or None
        ``"ExceptionType: message"`` of a game that failed (its outcome
        fields are then None).
    versions : dict or None
        Distribution name -> version (``mpsensor``, ``casadi``,
        ``shapely``, ``numpy``).

    Examples
    --------
    >>> rec = GameRecord.from_dict({"game_id": "g1", "n_sensors": 9, "terminated": True})
    >>> rec.n_sensors, rec.t_f
    (9, None)
    >>> GameRecord.from_dict(rec.to_dict()) == rec
    True
    """

    game_id: str
    side: float | None = None
    radius: float | None = None
    k: int | None = None
    n_sensors: int | None = None
    n_targets: int | None = None
    v_target_min: float | None = None
    v_target_max: float | None = None
    v_pursuer_max: float | None = None
    omega_max: float | None = None
    dt: float | None = None
    t_max: float | None = None
    t_max_factor: float | None = None
    target_interval: float | None = None
    heading_spread: float | None = None
    capture_radius: float | None = None
    capture_timeframe: float | None = None
    replan_interval: float | None = None
    seed: int | None = None
    n_min: int | None = None
    t_u_printed: float | None = None
    t_u_corrected: float | None = None
    t_max_used: float | None = None
    terminated: bool | None = None
    t_f: float | None = None
    end_time: float | None = None
    captures: int | None = None
    detections: int | None = None
    escapes: int | None = None
    wall_time: float | None = None
    error: str | None = None
    versions: dict[str, str | None] | None = None

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> GameRecord:
        """The record of a dict (a parsed JSON line); unknown keys are errors."""
        return cls(**_from_dict(cls, data, "record"))

    @classmethod
    def failed(
        cls, params: Mapping[str, Any], error: BaseException, *, versions: dict | None = None
    ) -> GameRecord:
        """The record of a game that did not run (``error``), without a wall time."""
        return cls.from_dict(
            {**params, "error": f"{type(error).__name__}: {error}", "versions": versions}
        )

    def to_dict(self) -> dict[str, Any]:
        """The JSON line's dict: every field, ``t_max_used`` only when set."""
        out = {name: getattr(self, name) for name in GAME_RECORD_FIELDS}
        if self.t_max_used is None:
            del out["t_max_used"]
        return out


#: The fields of :class:`GameRecord`, in order: the keys of a JSON line.
GAME_RECORD_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(GameRecord))

#: The fields a game fills in (None until it does): the bounds and the outcome.
RESULT_FIELDS: tuple[str, ...] = (
    "terminated",
    "t_f",
    "end_time",
    "captures",
    "detections",
    "escapes",
    "n_min",
    "t_u_printed",
    "t_u_corrected",
)


# --------------------------------------------------------------------------
# the JSON Lines file


def dumps_record(record: Mapping[str, Any]) -> str:
    """One JSON line (without its newline): sorted keys, never ``NaN``."""
    return json.dumps(to_jsonable(record), sort_keys=True, allow_nan=False)


def load_records(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The records of a JSON Lines file (:meth:`GameRecord.to_dict` dicts).

    Lines that do not parse (a truncated last line after a crash) are
    skipped, duplicates of a ``game_id`` keep the first; a missing file has
    no records.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    list of dict
    """
    out: list[dict[str, Any]] = []
    seen: set[str] = set()
    p = Path(path)
    if not p.exists():
        return out
    for line in p.read_text(encoding="utf-8").splitlines():
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            continue
        if not isinstance(rec, dict) or "game_id" not in rec or rec["game_id"] in seen:
            continue
        seen.add(rec["game_id"])
        out.append(rec)
    return out


def write_records(path: str | os.PathLike[str], records: Sequence[Mapping[str, Any]]) -> Path:
    """Replace ``path`` atomically by exactly these records (keeping its mode)."""
    return atomic_write_text(path, "".join(dumps_record(r) + "\n" for r in records))


def append_record(f: IO[str], record: Mapping[str, Any]) -> None:
    """Append one record to an open JSON Lines file, durably.

    The one file write of mpsensor that is not atomic, by design: the full
    line in one ``write``, then ``flush`` and ``os.fsync``, so that a crash
    loses at most this line (:func:`load_records` skips a truncated one).
    """
    f.write(dumps_record(record) + "\n")
    f.flush()
    os.fsync(f.fileno())


# --------------------------------------------------------------------------
# the report


@dataclass(frozen=True, kw_only=True)
class SweepAnswers:
    r"""Does :math:`N \ge N_{\min}` end the game, within :math:`T_u`?

    Over the games without an error; "ratio" is :math:`t_f / T_u` of a
    terminated game, corrected or as printed.

    Parameters
    ----------
    games, errors : int
        Every game, and those with an error (left out of the rest).
    games_n_ge_n_min, terminated_n_ge_n_min : int
        Games with :math:`N \ge N_{\min}`, and those that terminated.
    fraction_terminated_n_ge_n_min : float or None
        Their ratio (None without such games).
    not_terminated_n_ge_n_min_escaped : int
        Games with :math:`N \ge N_{\min}` that did not terminate and lost a
        target (it left S).
    games_n_lt_n_min, not_terminated_n_lt_n_min : int
        Games with :math:`N < N_{\min}`, and those that did not terminate.
    fraction_not_terminated_n_lt_n_min : float or None
    max_t_f_over_t_u_corrected, max_t_f_over_t_u_printed : float or None
        Largest ratio over every terminated game.
    max_t_f_over_t_u_corrected_n_ge_n_min, max_t_f_over_t_u_printed_n_ge_n_min : float or None
        Largest ratio over the terminated games with :math:`N \ge N_{\min}`.
    t_f_above_t_u_corrected_n_ge_n_min, t_f_above_t_u_printed_n_ge_n_min : int
        Games with :math:`N \ge N_{\min}` and :math:`t_f > T_u`.
    """

    games: int
    errors: int
    games_n_ge_n_min: int
    terminated_n_ge_n_min: int
    fraction_terminated_n_ge_n_min: float | None
    not_terminated_n_ge_n_min_escaped: int
    games_n_lt_n_min: int
    not_terminated_n_lt_n_min: int
    fraction_not_terminated_n_lt_n_min: float | None
    max_t_f_over_t_u_corrected: float | None
    max_t_f_over_t_u_printed: float | None
    max_t_f_over_t_u_corrected_n_ge_n_min: float | None
    max_t_f_over_t_u_printed_n_ge_n_min: float | None
    t_f_above_t_u_corrected_n_ge_n_min: int
    t_f_above_t_u_printed_n_ge_n_min: int

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SweepAnswers:
        """The record of its :meth:`to_dict`."""
        return cls(**_from_dict(cls, data, "answers"))

    def to_dict(self) -> dict[str, Any]:
        """Field name -> value, in field order."""
        return dataclasses.asdict(self)


@dataclass(frozen=True, kw_only=True)
class TerminationRow:
    r"""How many games of one cell terminated.

    A cell is ``(k, M, N)``, or ``(k, N)`` over every ``M`` when
    ``n_targets`` is None (that key is then left out of :meth:`to_dict`).

    Parameters
    ----------
    k, n_sensors, n_min, n_minus_n_min : int
        The cell's :math:`k`, :math:`N`, :math:`N_{\min}` and
        :math:`N - N_{\min}`.
    games, terminated : int
    rate : float or None
        ``terminated / games``.
    not_terminated_escaped : int
        Games that did not terminate and lost a target.
    n_targets : int or None
        The cell's :math:`M`.
    """

    k: int
    n_sensors: int
    n_min: int
    n_minus_n_min: int
    games: int
    terminated: int
    rate: float | None
    not_terminated_escaped: int
    n_targets: int | None = None

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> TerminationRow:
        """The record of its :meth:`to_dict`."""
        return cls(**_from_dict(cls, data, "row"))

    def to_dict(self) -> dict[str, Any]:
        """The JSON row (``k``, ``n_targets``, ``n_sensors``, ... in that order)."""
        out: dict[str, Any] = {"k": self.k}
        if self.n_targets is not None:
            out["n_targets"] = self.n_targets
        out.update(
            (name, getattr(self, name))
            for name in (
                "n_sensors",
                "n_min",
                "n_minus_n_min",
                "games",
                "terminated",
                "rate",
                "not_terminated_escaped",
            )
        )
        return out


@dataclass(frozen=True, kw_only=True)
class RatioStats:
    r"""Statistics of :math:`t_f / T_u` over the terminated games of a group.

    Parameters
    ----------
    count : int
    median, p90, max : float or None
        None without terminated games.
    values : tuple of float
        The ratios themselves (for the box plot); not in :meth:`to_dict`
        nor compared.
    """

    count: int
    median: float | None
    p90: float | None
    max: float | None
    values: tuple[float, ...] = field(default=(), compare=False, repr=False)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RatioStats:
        """The record of its :meth:`to_dict` (no ``values``)."""
        return cls(**_from_dict(cls, data, "stats"))

    def to_dict(self) -> dict[str, Any]:
        """``count``, ``median``, ``p90``, ``max``."""
        return {"count": self.count, "median": self.median, "p90": self.p90, "max": self.max}


@dataclass(frozen=True, kw_only=True)
class RatioRow:
    r""":math:`t_f / T_u` of the games with one :math:`N`.

    Parameters
    ----------
    n_sensors, games, terminated : int
    corrected, printed : RatioStats
        Against the corrected and the printed :math:`T_u`.
    """

    n_sensors: int
    games: int
    terminated: int
    corrected: RatioStats
    printed: RatioStats

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RatioRow:
        """The record of its :meth:`to_dict`."""
        kw = _from_dict(cls, data, "row")
        kw["corrected"] = RatioStats.from_dict(kw["corrected"])
        kw["printed"] = RatioStats.from_dict(kw["printed"])
        return cls(**kw)

    def to_dict(self) -> dict[str, Any]:
        """Field name -> value (the statistics as dicts)."""
        return {
            "n_sensors": self.n_sensors,
            "games": self.games,
            "terminated": self.terminated,
            "corrected": self.corrected.to_dict(),
            "printed": self.printed.to_dict(),
        }


@dataclass(frozen=True, kw_only=True)
class TEllRow:
    r""":math:`T_\ell` (eq. 4.5) of one group and :math:`\ell` against the observed :math:`t_f`.

    A group is one ``(L, r, v_target_min, v_target_max, v_pursuer_max, k,
    M)``; the row is the games of the group with one :math:`N`.

    Parameters
    ----------
    side, radius, v_target_min, v_target_max, v_pursuer_max : float
    k, n_targets : int
    ell : int
        :math:`\ell = 1 .. \ell_{\max}`.
    n_ell : int
        :func:`mpsensor.bounds.n_ell`.
    t_ell_corrected, t_ell_printed : float
        :func:`mpsensor.bounds.t_ell`, s.
    n_sensors : int
    n_at_least_n_ell : bool
    games, terminated : int
    t_f_median, t_f_max : float or None
        Over the terminated games, s.
    fraction_t_f_le_t_ell : float or None
        Of the terminated games, those with :math:`t_f \le T_\ell`
        (corrected).
    """

    side: float
    radius: float
    v_target_min: float
    v_target_max: float
    v_pursuer_max: float
    k: int
    n_targets: int
    ell: int
    n_ell: int
    t_ell_corrected: float
    t_ell_printed: float
    n_sensors: int
    n_at_least_n_ell: bool
    games: int
    terminated: int
    t_f_median: float | None
    t_f_max: float | None
    fraction_t_f_le_t_ell: float | None

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> TEllRow:
        """The record of its :meth:`to_dict`."""
        return cls(**_from_dict(cls, data, "row"))

    def to_dict(self) -> dict[str, Any]:
        """Field name -> value, in field order."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class GameError:
    """A game left out of the report: its id and ``"ExceptionType: message"``."""

    game_id: str
    error: str

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> GameError:
        """The record of its :meth:`to_dict`."""
        return cls(**_from_dict(cls, data, "error"))

    def to_dict(self) -> dict[str, Any]:
        """``game_id`` and ``error``."""
        return {"game_id": self.game_id, "error": self.error}


@dataclass(frozen=True, kw_only=True)
class SweepReport:
    r"""What :func:`mpsensor.sweep.report` found and wrote.

    Parameters
    ----------
    answers : SweepAnswers
    termination_by_k_n : tuple of TerminationRow
        Per ``(k, N)`` (``n_targets`` None).
    termination : tuple of TerminationRow
        Per ``(k, M, N)``.
    t_f_over_t_u : tuple of RatioRow
        Per ``N``.
    t_ell : tuple of TEllRow
        Per group, :math:`\ell` and ``N``.
    errors : tuple of GameError
    files : tuple of str
        The files written: the figures (``termination_rate.png``,
        ``tf_over_tu.png``, when there are games without an error),
        ``report.md`` and ``report.json``.
    """

    answers: SweepAnswers
    termination_by_k_n: tuple[TerminationRow, ...]
    termination: tuple[TerminationRow, ...]
    t_f_over_t_u: tuple[RatioRow, ...]
    t_ell: tuple[TEllRow, ...]
    errors: tuple[GameError, ...]
    files: tuple[str, ...]

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SweepReport:
        """The record of its :meth:`to_dict` (a parsed ``report.json``)."""
        kw = _from_dict(cls, data, "report")
        return cls(
            answers=SweepAnswers.from_dict(kw["answers"]),
            termination_by_k_n=tuple(TerminationRow.from_dict(r) for r in kw["termination_by_k_n"]),
            termination=tuple(TerminationRow.from_dict(r) for r in kw["termination"]),
            t_f_over_t_u=tuple(RatioRow.from_dict(r) for r in kw["t_f_over_t_u"]),
            t_ell=tuple(TEllRow.from_dict(r) for r in kw["t_ell"]),
            errors=tuple(GameError.from_dict(r) for r in kw["errors"]),
            files=tuple(kw["files"]),
        )

    def to_dict(self) -> dict[str, Any]:
        """The content of ``report.json``."""
        return {
            "answers": self.answers.to_dict(),
            "termination_by_k_n": [r.to_dict() for r in self.termination_by_k_n],
            "termination": [r.to_dict() for r in self.termination],
            "t_f_over_t_u": [r.to_dict() for r in self.t_f_over_t_u],
            "t_ell": [r.to_dict() for r in self.t_ell],
            "errors": [e.to_dict() for e in self.errors],
            "files": list(self.files),
        }
