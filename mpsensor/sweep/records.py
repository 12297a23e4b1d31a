r"""The records of a sweep's games: :class:`GameRecord` (one line of the JSON
Lines file; it crosses process boundaries as its plain dict) with one
:class:`TargetRecord` per target.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from mpsensor._validation import fail
from mpsensor.errors import InvalidArgumentError, Problem
from mpsensor.sim.outcomes import STAGE_RENAMES, TargetFate, TargetOutcome, TargetStage
from mpsensor.sweep.params import GameParams

__all__ = [
    "DURATION_FIELDS",
    "GAME_RECORD_FIELDS",
    "RESULT_FIELDS",
    "TARGET_FIELDS",
    "GameRecord",
    "TargetRecord",
]


def _from_dict(cls: type, data: Mapping[str, Any], name: str) -> dict[str, Any]:
    """The keyword arguments of ``cls`` in ``data``; an unknown key is an error."""
    if not isinstance(data, Mapping):
        fail(name, f"must be a mapping of the fields of {cls.__name__}", data)
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    for key in data:
        if key not in names:
            fail(f"{name}.{key}", f"unknown field of {cls.__name__}", data[key])
    return dict(data)


def _type_problems(obj: Any, name: str) -> list[Problem]:
    """Fields of a record whose value is not of the annotated type (None allowed
    where the annotation says so)."""
    out = []
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        ann = str(f.type)
        if value is None:
            if "None" not in ann:
                out.append(Problem(f"{name}.{f.name}", value, "must not be null"))
            continue
        head = ann.split("|")[0].strip().split("[")[0]
        ok = {
            "float": isinstance(value, numbers.Real) and not isinstance(value, bool),
            "int": isinstance(value, numbers.Integral) and not isinstance(value, bool),
            "bool": isinstance(value, bool),
            "str": isinstance(value, str),
            "dict": isinstance(value, Mapping),
            "tuple": isinstance(value, (list, tuple)),
        }.get(head, True)
        if not ok:
            out.append(Problem(f"{name}.{f.name}", value, f"must be {head} or null"))
    return out


# --------------------------------------------------------------------------
# one target


@dataclass(frozen=True, kw_only=True)
class TargetRecord:
    r"""What happened to one target of a sweep's game: the phases of App. C.

    The sweep's (JSON) record of the simulator's
    :class:`mpsensor.sim.outcomes.TargetOutcome`, plus the target's speed
    and the phase durations: the ``t_*`` fields are absolute game times, s,
    None where the event did not happen; detection times are *distinct*
    moments (sec. 2).

    Parameters
    ----------
    target : int
        0-based index.
    fate : TargetFate
        What became of it.
    stage : TargetStage
        The stage it had reached when it left the game.
    speed : float
        The target's speed, m/s.
    t_entry : float
        When it entered the game (its ``t0``).
    t_detect_1, t_detect_2, t_detect_k : float or None
        First, second and ``k``-th distinct detection times over the game.
    t_fully_observed : float or None
        When one of its tracks first became fully observed (its ``k``-th
        distinct detection; a reflection restarts the track, so with
        ``"reflect"`` it may come after ``t_detect_k``).
    t_pursuit : float or None
        When a pursuer was first assigned.
    t_capture : float or None
    t_end : float or None
        When it left the game (capture, exit from S, or the end of the
        game).
    n_detection_times : int
        Distinct detection times.
    track_restarts : int
        Reflections that restarted its track.
    """

    target: int
    fate: TargetFate
    stage: TargetStage
    speed: float
    t_entry: float
    t_detect_1: float | None = None
    t_detect_2: float | None = None
    t_detect_k: float | None = None
    t_fully_observed: float | None = None
    t_pursuit: float | None = None
    t_capture: float | None = None
    t_end: float | None = None
    n_detection_times: int = 0
    track_restarts: int = 0

    def __post_init__(self) -> None:
        for name, enum in (("fate", TargetFate), ("stage", TargetStage)):
            value = getattr(self, name)
            if not isinstance(value, enum):
                try:
                    object.__setattr__(self, name, enum(value))
                except ValueError:
                    fail(f"target.{name}", f"must be one of {[str(m) for m in enum]}", value)
        problems = _type_problems(self, "target")
        if problems:
            raise InvalidArgumentError(problems)

    @classmethod
    def of_simulation(cls, outcome: TargetOutcome, speed: float) -> TargetRecord:
        """The sweep's record of the simulator's :class:`~mpsensor.sim.outcomes.TargetOutcome`."""

        def t(x: float) -> float | None:
            return None if x is None or not math.isfinite(x) else float(x)

        return cls(
            target=int(outcome.target),
            fate=outcome.fate,
            stage=outcome.stage,
            speed=float(speed),
            t_entry=float(outcome.entry_time),
            t_detect_1=t(outcome.first_detection),
            t_detect_2=t(outcome.second_detection),
            t_detect_k=t(outcome.kth_detection),
            t_fully_observed=t(outcome.fully_observed_time),
            t_pursuit=t(outcome.pursuit_time),
            t_capture=t(outcome.capture_time),
            t_end=t(outcome.end_time),
            n_detection_times=len(outcome.detection_times),
            track_restarts=int(outcome.track_restarts),
        )

    @property
    def detect_duration(self) -> float | None:
        r"""Entry to the second distinct detection, s (against :math:`\Delta T_d`)."""
        return None if self.t_detect_2 is None else self.t_detect_2 - self.t_entry

    @property
    def observe_duration(self) -> float | None:
        r"""Second distinct detection to fully observed, s (against :math:`\Delta T_o`)."""
        if self.t_fully_observed is None or self.t_detect_2 is None:
            return None
        return self.t_fully_observed - self.t_detect_2

    @property
    def capture_duration(self) -> float | None:
        r"""Fully observed to captured, s (against :math:`\Delta T_c`)."""
        if self.t_capture is None or self.t_fully_observed is None:
            return None
        return self.t_capture - self.t_fully_observed

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> TargetRecord:
        """The record of its :meth:`to_dict` (the derived durations are ignored).

        Records written before the vocabulary was unified read too: their
        durations ``detect_time``, ``observe_time``, ``capture_time`` are
        ignored like the new ones, and their stage ``"never_detected"`` is
        ``"unobserved"`` (:data:`~mpsensor.sim.outcomes.STAGE_RENAMES`).
        """
        data = {k: v for k, v in dict(data).items() if k not in (*DURATION_FIELDS, *_OLD_DERIVED)}
        if isinstance(data.get("stage"), str):
            data["stage"] = STAGE_RENAMES.get(data["stage"], data["stage"])
        return cls(**_from_dict(cls, data, "target"))

    def to_dict(self) -> dict[str, Any]:
        """Field name -> value, then the derived phase times."""
        out: dict[str, Any] = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["fate"], out["stage"] = str(self.fate), str(self.stage)
        for name in DURATION_FIELDS:
            out[name] = getattr(self, name)
        return out


#: The phase durations of a :class:`TargetRecord`: derived, in its dict, not fields.
DURATION_FIELDS = ("detect_duration", "observe_duration", "capture_duration")
#: Their names in the records written before the vocabulary was unified.
_OLD_DERIVED = ("detect_time", "observe_time", "capture_time")

#: The keys of :meth:`TargetRecord.to_dict`.
TARGET_FIELDS: tuple[str, ...] = (
    *(f.name for f in dataclasses.fields(TargetRecord)),
    *DURATION_FIELDS,
)


# --------------------------------------------------------------------------
# one game


@dataclass(frozen=True, kw_only=True)
class GameRecord:
    r"""The record of one game of a sweep (a line of its JSON Lines file).

    The bounds are those of :mod:`mpsensor.bounds` with the spec's speeds
    (``v_target_min``, the mean of the target speed range, ``v_pursuer_max``)
    and, for ``t_u_realised``, the game's.  A field missing from a line
    reads as ``None``.

    The first fields, ``game_id`` to ``seed``, are those of
    :class:`~mpsensor.sweep.params.GameParams` (meaning and units there;
    None in records written before a key existed: ``target_motion``
    ``"cross"``, ``layout`` ``"ring"``, ``policy`` ``"reward"``,
    ``target_prior`` ``"restricted"``, ``detection_model`` ``"entry"``,
    ``reuse`` false, ``motion_options`` the model's defaults); a record's
    ``motion_options`` is a table (parameter -> value) or None (none given).

    Parameters
    ----------
    n_min : int or None
        :func:`mpsensor.bounds.n_min`, eq. (4.1).
    n_min_exception : int or None
        The same with App. C's integer exception.
    t_u_printed, t_u_corrected : float or None
        :func:`mpsensor.bounds.t_u` as printed and corrected, s.
    t_u_realised : float or None
        The corrected :math:`T_u` with the game's realised speeds: the
        slowest and the mean target speed drawn, the sensors' mean speed
        while following a plan (``v_pursuer_realised``), s.
    t_d_bound, t_o_bound, t_c_bound : float or None
        The corrected phase bounds :math:`\Delta T_d`, :math:`\Delta T_o`,
        :math:`\Delta T_c` (:func:`mpsensor.bounds.t_u_terms`: detect,
        observe, capture_first + capture_rest), s.
    t_d_bound_printed, t_o_bound_printed, t_c_bound_printed : float or None
        As printed.
    ell : int or None
        The largest :math:`\ell` with :math:`N \ge N_\ell` (eq. 4.4), None
        if none.
    t_ell, t_d_ell : float or None
        :math:`T_\ell` (eq. 4.5, corrected) and :math:`\Delta T_d(N)` of
        (C.3) for that :math:`\ell`, s.
    p_s2 : float or None
        :math:`P_S^2` of the initial layout
        (:func:`mpsensor.sweep.games.layout_coverage`).
    total_coverage : bool or None
        Whether the initial layout is totally 2-covering (:math:`P_S^2 = 1`).
    premise : bool or None
        In scope: the targets stay in S (a reflecting or other stays-inside
        motion) and the initial layout totally covers (:math:`P_S^2 = 1`) --
        App. C's setting approximated, not its premise (App. C assumes a
        straight track that is maintained; each reflection restarts the
        track).  The key keeps its old name so that the stored archives
        still load.
    t_max_used : float or None
        The time limit the game ran with, s; absent from the line (None)
        when the game did not run.
    terminated : bool or None
        Every target captured before ``t_max_used``.
    t_f : float or None
        End time of a terminated game, s.
    t_last_entry : float or None
        When the last target entered S, s.
    t_f_from_last_entry : float or None
        ``t_f - t_last_entry`` (App. C counts from "after all targets are in
        S").
    end_time : float or None
        When the game stopped, s.
    captures, detections, escapes : int or None
        Counts of the game's summary.
    v_pursuer_realised : float or None
        Distance travelled by the sensors over the time they followed plans,
        m/s (None if no sensor moved).
    targets : tuple of dict or None
        :meth:`TargetRecord.to_dict` of each target.
    wall_time : float or None
        s (None for an executor failure).
    error : str or None
        ``"ExceptionType: message"`` of a game that failed (its outcome
        fields are then None).
    versions : dict or None
        Distribution name -> version (``mpsensor``, ``casadi``,
        ``shapely``, ``numpy``, ``scipy``; records written before scipy was
        added lack it).
    mpsensor_version : str or None
        ``mpsensor.__version__`` of the code that played the game.
    commit : str or None
        The git commit (40 hex digits) of that code; None outside a git
        checkout (an installed wheel) and in records written before the
        field existed (:mod:`mpsensor.sweep.provenance`).
    dirty : bool or None
        Whether tracked files of that checkout differed from ``commit``.
    spec_hash : str or None
        :func:`mpsensor.sweep.provenance.spec_hash` of the spec the sweep
        ran (None for a game played outside :func:`~mpsensor.sweep.run_sweep`).
    ospa, gospa : float or None
        Mean OSPA and GOSPA (cut-off ``c = 1`` m, order ``p = 2``, GOSPA's
        ``alpha = 2``) over the game's recorded times between the targets in
        S and the tracks' estimates, m
        (:attr:`mpsensor.sim.AssociationSummary.mot`,
        :func:`mpsensor.association.mot_metrics`).
    gospa_localisation, gospa_missed, gospa_false : float or None
        Means of the parts of ``gospa ** 2``, m^2.
    track_purity : float or None
        Mean fraction of a track's detections made by its dominant target.
    track_completeness : float or None
        Mean fraction of a target's detection times covered by the tracks
        it dominates.
    id_switches, fragmentations : int or None
        Identity switches (CLEAR MOT) and fragmentations of the game.

        These nine are None in records written before they existed and for
        a game that did not run.

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        For a value of the wrong type (``"record.n_sensors: must be int or
        null, got 'a'"``) or an unknown field (:meth:`from_dict`).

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
    target_motion: str | None = None
    layout: str | None = None
    policy: str | None = None
    target_prior: str | None = None
    detection_model: str | None = None
    reuse: bool | None = None
    motion_options: dict[str, Any] | None = None
    target_interval: float | None = None
    heading_spread: float | None = None
    capture_radius: float | None = None
    capture_timeframe: float | None = None
    replan_interval: float | None = None
    seed: int | None = None
    n_min: int | None = None
    n_min_exception: int | None = None
    t_u_printed: float | None = None
    t_u_corrected: float | None = None
    t_u_realised: float | None = None
    t_d_bound: float | None = None
    t_o_bound: float | None = None
    t_c_bound: float | None = None
    t_d_bound_printed: float | None = None
    t_o_bound_printed: float | None = None
    t_c_bound_printed: float | None = None
    ell: int | None = None
    t_ell: float | None = None
    t_d_ell: float | None = None
    p_s2: float | None = None
    total_coverage: bool | None = None
    premise: bool | None = None
    t_max_used: float | None = None
    terminated: bool | None = None
    t_f: float | None = None
    t_last_entry: float | None = None
    t_f_from_last_entry: float | None = None
    end_time: float | None = None
    captures: int | None = None
    detections: int | None = None
    escapes: int | None = None
    v_pursuer_realised: float | None = None
    targets: tuple[dict[str, Any], ...] | None = None
    wall_time: float | None = None
    error: str | None = None
    versions: dict[str, str | None] | None = None
    mpsensor_version: str | None = None
    commit: str | None = None
    dirty: bool | None = None
    spec_hash: str | None = None
    ospa: float | None = None
    gospa: float | None = None
    gospa_localisation: float | None = None
    gospa_missed: float | None = None
    gospa_false: float | None = None
    track_purity: float | None = None
    track_completeness: float | None = None
    id_switches: int | None = None
    fragmentations: int | None = None

    def __post_init__(self) -> None:
        problems = _type_problems(self, "record")
        if problems:
            raise InvalidArgumentError(problems)
        if self.targets is not None:
            object.__setattr__(self, "targets", tuple(dict(t) for t in self.targets))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> GameRecord:
        """The record of a dict (a parsed JSON line); unknown keys are errors."""
        return cls(**_from_dict(cls, data, "record"))

    @classmethod
    def failed(
        cls, params: GameParams, error: BaseException, *, provenance: Mapping | None = None
    ) -> GameRecord:
        """The record of a game that did not run (``error``), without a wall
        time; ``provenance``: the fields of
        :func:`mpsensor.sweep.provenance.provenance`."""
        error_text = f"{type(error).__name__}: {error}"
        return cls.from_dict({**params.to_dict(), "error": error_text, **(provenance or {})})

    def target_records(self) -> tuple[TargetRecord, ...]:
        """The :class:`TargetRecord` of each target (empty for a game that did
        not run); parsed once and kept (the record is frozen)."""
        cached = self.__dict__.get("_target_records")
        if cached is None:
            cached = tuple(TargetRecord.from_dict(t) for t in self.targets or ())
            object.__setattr__(self, "_target_records", cached)
        return cached

    def to_dict(self) -> dict[str, Any]:
        """The JSON line's dict: every field, ``t_max_used`` only when set."""
        out = {name: getattr(self, name) for name in GAME_RECORD_FIELDS}
        if self.targets is not None:
            out["targets"] = [dict(t) for t in self.targets]
        if self.t_max_used is None:
            del out["t_max_used"]
        return out


#: The fields of :class:`GameRecord`, in order: the keys of a JSON line.
GAME_RECORD_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(GameRecord))

#: The fields a game fills in (None until it does): the bounds and the outcome.
RESULT_FIELDS: tuple[str, ...] = tuple(
    GAME_RECORD_FIELDS[GAME_RECORD_FIELDS.index("n_min") : GAME_RECORD_FIELDS.index("wall_time")]
)
