"""Records of data association: settings, tracks, changes, updates, results (layer 2)."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from mpsensor._validation import Checker, fail
from mpsensor.errors import InvalidArgumentError
from mpsensor.status import SolverResult
from mpsensor.tracks import Detection, TrackEstimate, TrackState

__all__ = [
    "LENGTH_RTOL",
    "MAX_BATCH",
    "AssociationResult",
    "AssociationSettings",
    "AssociationUpdate",
    "Leg",
    "Track",
    "TrackChange",
    "TrackEvent",
]

#: Lengths below ``LENGTH_RTOL * side`` are zero (the noise-free gates).
LENGTH_RTOL = 1e-9

#: Most detections in one :meth:`Associator.update` (a batch is assigned in O(n^3)).
MAX_BATCH = 10_000


class TrackEvent(StrEnum):
    """What an update did to a track (:class:`TrackChange`)."""

    CREATED = "created"
    """A new track (a new id), from a detection no track explained."""
    EXTENDED = "extended"
    """The track took a detection."""
    OVERTURNED = "overturned"
    """Detections left the track: a robust re-fit rejected them, or a better
    explanation of its detections replaced it."""
    CONFIRMED = "confirmed"
    """The track reached ``k`` detection times: positively detected (Def. 2.4)."""
    DELETED = "deleted"
    """The track is gone (left S, went stale, explained by another track, or
    deleted on request); its id is not reused."""
    MANOEUVRED = "manoeuvred"
    """The track's target changed course: a new straight leg began
    (:mod:`~mpsensor.association.legs`); its estimate is the new leg's."""
    PROVISIONAL = "provisional"
    """One detection no track took suggests the track's target turned: its
    estimate is provisional until its detections change
    (``AssociationSettings.provisional_legs``,
    :mod:`~mpsensor.association.provisional`)."""


@dataclass(frozen=True)
class AssociationSettings:
    r"""The association problem: what targets and detections are like.

    Parameters
    ----------
    k : int
        Detections at distinct times that confirm a track (``>= 1``).
    speed_min, speed_max : float
        Bounds of the targets' speeds, m/s (``0 <= speed_min <= speed_max``,
        ``speed_max > 0``; equal bounds: every target has that speed).
    side : float
        Side ``L`` of S = [0, L]^2, metres.
    noise : float, optional
        Standard deviation of the detection noise per coordinate, m (>= 0).
    gate_probability : float, optional
        Probability ``P`` that a true detection passes a gate
        (``0 < P < 1``); gates are the :math:`\chi^2` and normal quantiles of
        ``P``.
    t_start : float or None, optional
        Targets enter S through its boundary at or after this time, s (the
        game: 0).  ``None``: no such gate.
    time_tol : float, optional
        Detection times closer than this are one time, s (>= 0).
    max_hypotheses : int, optional
        Most hypotheses kept (>= 1).
    robust : bool or None, optional
        Re-fit confirmed tracks robustly; ``None``: when ``noise > 0``.
    max_age : float or None, optional
        Longest a hypothesis with one detection time is kept, s (> 0);
        ``None``: the longest a target at ``speed_min`` can stay in S from
        that detection (infinite when ``speed_min = 0``).
    p_detect : float, optional
        Probability that a disk entry (entry model) or a scan (scan model)
        of a target detects it, in (0, 1]: weighs the silent entries or scans
        a :class:`SilenceModel` finds (1: one refutes a hypothesis).
    min_silence_likelihood : float, optional
        A hypothesis with :math:`(1 - p_\mathrm{detect})^n < ` this, for
        ``n`` silent entries or scans, is dropped, in [0, 1).
    silence_hits : bool, optional
        True (the default): a tentative hypothesis with more than two
        detection times counts its detections after the first two among its
        looks, and is dropped when a true line would have this many silent
        ones with probability below ``min_silence_likelihood``
        (:func:`~mpsensor.association.silence.silence_tail`); False: by
        :math:`(1 - p_\mathrm{detect})^n` alone (before session 31).  The
        same with ``p_detect = 1`` or two detection times.
    manoeuvres : bool, optional
        A confirmed track is a sequence of straight legs: detections that
        fail its leg and pass the change-point test of
        :mod:`~mpsensor.association.legs` start a new leg of the same track
        (``MANOEUVRED``).  False (the default, the paper's straight targets):
        one straight line per track.  The game sets it when a target's motion
        model is not ``"cross"`` (:func:`mpsensor.sim.network.association_settings`).
    manoeuvre_odds : float, optional
        Least likelihood ratio of "the track's target changed course" to
        "an unrelated new target" that starts a new leg (> 1).  The default
        30 is a fit (one value of 1e1, 3e1, 1e2, 1e3, 1e5, by identity
        switches on the manoeuvring settings of ``benchmarks/tracking.py``,
        seeds 1000-1059; checked on seeds 2000-2059; 1e3 before).
    bridge_single : bool, optional
        With ``manoeuvres``: a lone earlier detection may be the first leg of
        a two-time hypothesis (one turn at the new leg's speed between them;
        :meth:`~mpsensor.association.manoeuvre.LegSteps._bridge_singles`), so
        that a target that turned between its first and second detection
        times is confirmed at ``k`` times.  False (the default): such a
        target waits for ``k`` times on one leg.  Off by default because it
        changed 3 of the 121 games of the CI replay archive, two of them for
        the worse (a wrong join: 3 -> 1 and 2 -> 1 captures).
    provisional_legs : bool, optional
        With ``manoeuvres``: one free detection that a confirmed track's
        target could have reached by one turn at its leg's speed becomes the
        track's provisional estimate until its detections change or the
        silence refutes it (:mod:`~mpsensor.association.provisional`).
        False (the default here).  The game turns it on with ``manoeuvres``
        under the scan model only
        (:func:`mpsensor.sim.network.association_settings`): there the next
        scan, one scan interval later, extends the new leg or is silent and
        refutes the estimate; under the entry model a detection is the next
        disk entry, so a wrong provisional estimate (another target's first
        detection) stands for seconds and shows as an identity switch
        (``benchmarks/tracking.py``, entry model, report seeds 0-199: on, the
        switches per target miss Stone Soup's best in 3 of the 6 manoeuvring
        settings, e.g. 0.093 vs 0.085; off, 0 of 6).
    newer_wins_ties : bool, optional
        Between hypotheses equal on every other ranking criterion (detection
        times, detections, silent entries, fit, reported already), the one
        created last wins; in practice: a new detection that two one-time
        tracks could both have made joins the more recent one.  False (the
        default): the one created first, the older one-time track.  Off
        because on fresh seeds it did not help: in the random games of
        ``benchmarks/negative_evidence.py`` (seeds 2000-2099) 91 of 100 play
        like ground truth with it, 92 without (4 games gained, 5 lost,
        McNemar p = 1.0; ``results/negative_evidence_s32_paired.json``).
    likelihood_ties : bool, optional
        Two-time hypotheses that share a detection (a new detection that two
        one-time tracks could both have made) are ranked, after detection
        times, by their likelihood under the paper's target model
        (:mod:`~mpsensor.association.likelihood`: the density of the line's
        disk entry and, with a silence model, the probability that its
        one-time track would have stayed unseen), before the count of
        detections and the tie rules.  Not with ``manoeuvres`` (the model is
        the straight track's).  True (the default, since session 35); False:
        by the count of detections, then the tie rules.  On because it does
        no worse, fits nothing and is now cheap: in the random games of
        ``benchmarks/negative_evidence.py`` 574 of 600 play like ground truth
        with it and 567 without (six sets of 100: five hold-outs, three of
        them never used to build it, the last, 2400-2499, run once with the
        code of the change before the default was changed: 96 vs 95; 20
        gained, 13 lost, McNemar p = 0.30, **not significant**;
        ``results/negative_evidence_s35_paired.json``); the associator's
        update 1.2-1.3x slower on those games, and ``problems/large.toml``
        1.05x in wall time (6.4 s of association instead of 0.6 s; its game
        also ends earlier; ``benchmarks/likelihood_cost.py``: the survival's
        batched and kept silence counts,
        :meth:`mpsensor.sim.trail.SensorTrail.counts`).

    Raises
    ------
    mpsensor.errors.InvalidArgumentError
        Naming every bad field.
    """

    k: int
    speed_min: float
    speed_max: float
    side: float
    noise: float = 0.0
    gate_probability: float = 0.9999
    t_start: float | None = None
    time_tol: float = 1e-9
    max_hypotheses: int = 1000
    robust: bool | None = None
    max_age: float | None = None
    p_detect: float = 1.0
    min_silence_likelihood: float = 1e-3
    silence_hits: bool = True
    manoeuvres: bool = False
    manoeuvre_odds: float = 30.0
    bridge_single: bool = False
    provisional_legs: bool = False
    newer_wins_ties: bool = False
    likelihood_ties: bool = True

    def __post_init__(self) -> None:
        chk = Checker()
        values = {
            "k": chk.integer("k", self.k, ge=1),
            "speed_min": chk.number("speed_min", self.speed_min, ge=0),
            "speed_max": chk.number("speed_max", self.speed_max, gt=0),
            "side": chk.number("side", self.side, gt=0),
            "noise": chk.number("noise", self.noise, ge=0),
            "gate_probability": chk.number("gate_probability", self.gate_probability, gt=0),
            "time_tol": chk.number("time_tol", self.time_tol, ge=0),
            "max_hypotheses": chk.integer("max_hypotheses", self.max_hypotheses, ge=1),
            "p_detect": chk.number("p_detect", self.p_detect, gt=0, le=1),
            "min_silence_likelihood": chk.number(
                "min_silence_likelihood", self.min_silence_likelihood, ge=0
            ),
            "manoeuvre_odds": chk.number("manoeuvre_odds", self.manoeuvre_odds, gt=1),
        }
        m = values["min_silence_likelihood"]
        if m is not None and not m < 1:
            chk.add("min_silence_likelihood", m, "must be < 1")
        p = values["gate_probability"]
        if p is not None and not p < 1:
            chk.add("gate_probability", p, "must be < 1")
        lo, hi = values["speed_min"], values["speed_max"]
        if lo is not None and hi is not None and not lo <= hi:
            chk.add("speed_max", hi, f"must be >= speed_min ({lo!r})")
        if self.t_start is not None:
            values["t_start"] = chk.number("t_start", self.t_start)
        if self.max_age is not None:
            values["max_age"] = chk.number("max_age", self.max_age, gt=0)
        if self.robust is not None and not isinstance(self.robust, bool):
            chk.add("robust", self.robust, "must be True, False or None")
        bools = (
            "silence_hits",
            "manoeuvres",
            "bridge_single",
            "provisional_legs",
            "newer_wins_ties",
            "likelihood_ties",
        )
        for name in bools:
            if not isinstance(getattr(self, name), bool):
                chk.add(name, getattr(self, name), "must be True or False")
        chk.raise_if_any(InvalidArgumentError)
        for key, value in values.items():
            object.__setattr__(self, key, value)

    @property
    def robust_fit(self) -> bool:
        """Whether confirmed tracks are re-fitted robustly."""
        return self.noise > 0 if self.robust is None else self.robust


@dataclass(frozen=True, eq=False)
class Leg:
    """One straight leg of a track (a snapshot).

    Attributes
    ----------
    start : float
        When the leg began, s: its first detection (the first leg), or the
        estimated change time :math:`\tau` (:mod:`~mpsensor.association.legs`).
    end : float or None
        The change time that ended it, s; None for the current leg.
    detections : tuple of Detection
        The leg's detections, in the order they arrived.
    estimate : TrackEstimate or None
        :func:`mpsensor.tracks.fit_track` of them (None with fewer than 2 times).
    """

    start: float
    end: float | None
    detections: tuple[Detection, ...]
    estimate: TrackEstimate | None


@dataclass(frozen=True, eq=False)
class Track:
    """A track as the associator reports it (a snapshot; compares by identity).

    Attributes
    ----------
    id : int
        Stable id (1, 2, ... in order of creation; never reused).
    state : TrackState
        ``SEEN``, ``PARTIALLY_OBSERVED`` or ``FULLY_OBSERVED`` (confirmed).
    detections : tuple of Detection
        In the order they arrived.
    n_times : int
        Distinct detection times (what counts toward ``k``).
    estimate : TrackEstimate or None
        :func:`mpsensor.tracks.fit_track` of the detections of its current
        leg (robust for a confirmed track when
        :attr:`AssociationSettings.robust_fit`); None with fewer than 2 times.
    created, updated : float
        Time of creation and of the last change, s.
    confirmed : float or None
        When it was (last) confirmed, s.
    deleted : float or None
        When it was deleted, s; ``reason`` says why.
    reason : str
    legs : tuple of Leg
        Its straight legs, oldest first, when its target changed course
        (``MANOEUVRED``); empty: one leg, whose detections and estimate are
        the track's.
    """

    id: int
    state: TrackState
    detections: tuple[Detection, ...]
    n_times: int
    estimate: TrackEstimate | None
    created: float
    updated: float
    confirmed: float | None = None
    deleted: float | None = None
    reason: str = ""
    legs: tuple[Leg, ...] = ()

    @property
    def alive(self) -> bool:
        """Whether the track has not been deleted."""
        return self.deleted is None

    @property
    def current_detections(self) -> tuple[Detection, ...]:
        """The detections of its current leg (all of them with one leg)."""
        return self.legs[-1].detections if self.legs else self.detections


@dataclass(frozen=True)
class TrackChange:
    """One thing an update did to one track.

    Attributes
    ----------
    track : int
        Track id.
    event : TrackEvent
    state : TrackState
        The track's state after the update.
    detail : str
        In words (why it was deleted or overturned).
    """

    track: int
    event: TrackEvent
    state: TrackState
    detail: str = ""


@dataclass(frozen=True)
class AssociationUpdate:
    """What one :meth:`Associator.update` (or ``advance``, ``delete``) did.

    Attributes
    ----------
    time : float
        s.
    detections : tuple of Detection
        The detections given (empty for ``advance`` and ``delete``).
    assigned : tuple of (int or None)
        Per detection, the id of the track that holds it after the update
        (None: no reported track does; it may still be in a hypothesis).
    changes : tuple of TrackChange
        Grouped by kind: deletions, creations, extensions, overturns,
        confirmations, new legs, provisional estimates; by track id within a kind.
    pruned : int
        Hypotheses dropped by the ``max_hypotheses`` bound.
    """

    time: float
    detections: tuple[Detection, ...] = ()
    assigned: tuple[int | None, ...] = ()
    changes: tuple[TrackChange, ...] = ()
    pruned: int = 0


@dataclass(frozen=True, eq=False)
class AssociationResult(SolverResult):
    """The association of a whole detection stream (:func:`associate_stream`).

    Attributes
    ----------
    tracks : tuple of Track
        The final tracks (:attr:`Associator.final_tracks`), by id.
    updates : tuple of AssociationUpdate
        One per batch of simultaneous detections, in time order.
    status : Status
        ``OPTIMAL``, or ``LIMIT_REACHED`` when the ``max_hypotheses`` bound
        pruned hypotheses (the association is then one of the best kept).
    message : str
    stats : SolverStats
        ``iterations``: updates; ``extra``: ``pruned``, ``most_hypotheses``.
    """

    tracks: tuple[Track, ...]
    updates: tuple[AssociationUpdate, ...]


def check_records(name: str, value: Any, cls: type) -> list[Any]:
    """``value`` as a list of ``cls`` records (any iterable but a string)."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
        fail(name, f"must be a sequence of {cls.__name__}", value)
    out = list(value)
    for i, item in enumerate(out):
        if not isinstance(item, cls):
            fail(f"{name}[{i}]", f"must be a {cls.__name__}", item)
    return out


def check_batch(detections: Any, now: float, time_tol: float) -> tuple[Detection, ...]:
    """The detections of one update: Detection records at one time, not before ``now``."""
    if isinstance(detections, Detection):
        dets: tuple[Any, ...] = (detections,)
    elif isinstance(detections, (list, tuple)):
        dets = tuple(detections)
    else:
        fail("detections", "must be a Detection or a sequence of Detection", detections)
    if not dets:
        fail("detections", "must hold at least one Detection", detections)
    if len(dets) > MAX_BATCH:
        fail("detections", f"must hold at most {MAX_BATCH:,} detections", len(dets))
    for i, d in enumerate(dets):
        if not isinstance(d, Detection):
            fail(f"detections[{i}]", "must be a Detection", d)
    times = [d.time for d in dets]
    if max(times) - min(times) > time_tol:
        fail("detections", "must all be at one time (within time_tol)", times)
    if min(times) < now - time_tol:
        fail("detections", f"must not be earlier than the last update ({now!r} s)", min(times))
    return dets


_ORDER = {
    TrackEvent.DELETED: 0,
    TrackEvent.CREATED: 1,
    TrackEvent.EXTENDED: 2,
    TrackEvent.OVERTURNED: 3,
    TrackEvent.CONFIRMED: 4,
    TrackEvent.MANOEUVRED: 5,
    TrackEvent.PROVISIONAL: 6,
}


def ordered_changes(
    changes: list[TrackChange], final: dict[int, TrackState]
) -> tuple[TrackChange, ...]:
    """Changes grouped by kind (deleted, created, extended, overturned,
    confirmed, manoeuvred, provisional), by track within a kind, one per
    (track, kind), each with the track's state after the update; a track created and deleted in one
    update is left out."""
    seen: dict[tuple[int, TrackEvent], TrackChange] = {}
    for c in changes:
        seen[(c.track, c.event)] = dataclasses.replace(c, state=final.get(c.track, c.state))
    born = {c.track for c in changes if c.event is TrackEvent.CREATED}
    died = {c.track for c in changes if c.event is TrackEvent.DELETED}
    out = [c for c in seen.values() if not (c.track in born and c.track in died)]
    return tuple(sorted(out, key=lambda c: (_ORDER[c.event], c.track)))
