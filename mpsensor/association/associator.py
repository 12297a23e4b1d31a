"""The online associator of :mod:`mpsensor.association` (layer 2).

One algorithm (expire, assign to confirmed tracks, extend the hypotheses,
promote, select) on one set of detection arrays and one hypothesis pool.
(About 600 lines: the five steps share that state; the legs of turning
targets, provisional legs and the likelihood ranking are their own modules,
:mod:`~mpsensor.association.manoeuvre`, :mod:`~mpsensor.association.provisional`,
:mod:`~mpsensor.association.likelihood`.)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np

from mpsensor._validation import check_instance, fail
from mpsensor.association.base import TrackerBase
from mpsensor.association.gates import Line
from mpsensor.association.likelihood import Survival, competing_terms
from mpsensor.association.manoeuvre import KEPT, LegSteps, h_legs, h_members
from mpsensor.association.mot import _linear_sum_assignment as linear_sum_assignment
from mpsensor.association.overlap import matching, overlap_counts, to_matrix
from mpsensor.association.provisional import ProvisionalLegs
from mpsensor.association.records import (
    AssociationSettings,
    AssociationUpdate,
    Track,
    TrackChange,
    TrackEvent,
    check_batch,
    ordered_changes,
)
from mpsensor.association.silence import SilenceModel, silence_tail
from mpsensor.tracks import Detection, Loss, TrackEstimate, TrackState, fit_track

__all__ = ["Associator"]


@dataclass(eq=False)
class _Hyp:
    """A hypothesis: detections one target could have made (indices, arrival order)."""

    dets: tuple[int, ...]
    n_times: int
    line: Line | None  # None with one detection time
    last: float  # latest detection time, s
    seq: int  # creation order (the older wins ties; newer_wins_ties: the newer)
    silent: int = 0  # silent disk entries or scans its line implies (SilenceModel)
    legs: tuple = ()  # closed legs ((dets, start, end), ...): a turning tentative track
    start: float | None = None  # its current leg's start, s (with legs)
    prior_n: int = 0  # distinct times of its closed legs (counted in n_times)
    key: frozenset[int] = field(init=False)

    def __post_init__(self) -> None:
        self.key = frozenset(self.dets).union(*(d for d, _, _ in self.legs))


class Associator(TrackerBase, LegSteps, ProvisionalLegs):
    r"""Online data association: detections in, tracks out (see :mod:`mpsensor.association`).

    Parameters
    ----------
    settings : AssociationSettings
    silence : SilenceModel or None, optional
        Counts the disk entries or scans a hypothesis' line implies in which
        the sensor reported nothing (a game injects it: it knows where its
        sensors were); each tentative hypothesis is weighed by
        :math:`(1 - p_\mathrm{detect})^n` and dropped below
        ``min_silence_likelihood`` (:mod:`~mpsensor.association.silence`).
        None: positive evidence only.

    Examples
    --------
    One target at 0.5 m/s along y = 5, and a detection too far away to be
    it; ``k = 3``:

    >>> from mpsensor.tracks import Detection
    >>> a = Associator(AssociationSettings(k=3, speed_min=0.2, speed_max=1.0, side=10.0))
    >>> [(c.track, str(c.event)) for c in a.update(Detection(2.0, (1.0, 5.0), 0)).changes]
    [(1, 'created')]
    >>> [(c.track, str(c.event)) for c in a.update(Detection(3.0, (8.0, 1.0), 1)).changes]
    [(2, 'created')]
    >>> u = a.update(Detection(6.0, (3.0, 5.0), 2))
    >>> [(c.track, str(c.event), str(c.state)) for c in u.changes]
    [(1, 'extended', 'partially_observed')]
    >>> u = a.update(Detection(10.0, (5.0, 5.0), 3))
    >>> [(c.track, str(c.event)) for c in u.changes]
    [(1, 'extended'), (1, 'confirmed')]
    >>> t = a.track(1)
    >>> str(t.state), t.n_times, round(t.estimate.speed, 6)
    ('fully_observed', 3, 0.5)
    """

    def __init__(self, settings: AssociationSettings, silence: SilenceModel | None = None) -> None:
        super().__init__(settings)
        if silence is not None and not callable(silence):
            fail("silence", "must be a SilenceModel (line, t0, t1) -> int, or None", silence)
        self._silence = silence
        self._survival = None if silence is None else Survival.of(silence, self.settings)
        self._dets: list[Detection] = []
        self._times: list[float] = []
        self._pos: list[tuple[float, float]] = []
        self._retired: set[int] = set()  # detections of deleted tracks
        self._pool: list[_Hyp] = []  # tentative hypotheses
        self._seq = 0
        self._members: dict[int, tuple[int, ...]] = {}  # live track -> detections
        self._confirmed: dict[int, _Hyp] = {}  # the confirmed ones
        self._snap_key: dict[int, tuple[tuple[int, ...], bool]] = {}
        self._estimates: dict[tuple[tuple[int, ...], bool], TrackEstimate | None] = {}
        self._legs: dict[int, list[tuple[tuple[int, ...], float, float]]] = {}  # closed legs
        self._leg_start: dict[int, float] = {}  # of the current leg (tracks with legs)
        self._pending: dict[int, list[tuple[int, ...]]] = {}  # candidate legs, short of odds
        self._exited: dict = {}  # confirmed tracks whose line left S (LegSteps)
        self._born: list[_Hyp] = []  # new legs of tentative tracks (LegSteps)
        self._tcur: dict[int, tuple[int, ...]] = {}  # a tentative track's current leg

    # -- queries ---------------------------------------------------------------

    @property
    def n_hypotheses(self) -> int:
        """Tentative hypotheses held now."""
        return len(self._pool)

    def _timed_lines(self) -> Iterator[tuple[Line | None, np.ndarray, float]]:
        """The live tracks' hypotheses: the confirmed ones, by id, then the
        tentative ones reported, as (line, first position, latest time)."""
        tentative = {
            frozenset(m): tid for tid, m in self._members.items() if tid not in self._confirmed
        }
        hyps = [self._confirmed[tid] for tid in sorted(self._confirmed)]
        hyps += [h for h in self._pool if h.key in tentative]
        for h in hyps:
            yield h.line, np.asarray(self._pos[h.dets[0]]), h.last

    # -- the gates, on detections by index -----------------------------------------

    def _arrays(self, idx: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
        t = np.array([self._times[i] for i in idx])
        return t, np.array([self._pos[i] for i in idx]).reshape(-1, 2)

    def _line_of(self, idx: Sequence[int]) -> tuple[int, Line | None]:
        """(distinct times, least-squares line or None with one time)."""
        return self._gate.line(*self._arrays(idx))

    def _gates(self, idx: Sequence[int], enter_s: bool = True) -> bool:
        """Whether one target could have made the detections ``idx``."""
        t, z = self._arrays(idx)
        return self._gate.consistent(t, z, [self._dets[i].entry for i in idx], enter_s=enter_s)

    def _left_s(self, hyp: _Hyp, t: float) -> bool:
        first = np.asarray(self._pos[hyp.dets[0]])
        return self._gate.has_left(hyp.line, t, first, hyp.last)

    # -- public verbs ------------------------------------------------------------

    def update(self, detections: Detection | Sequence[Detection]) -> AssociationUpdate:
        """Associate one detection, or several made at one time.

        Parameters
        ----------
        detections : Detection or sequence of Detection
            At one time (within ``time_tol``), not earlier than the previous
            update; at most :data:`MAX_BATCH`.

        Returns
        -------
        AssociationUpdate

        Raises
        ------
        mpsensor.errors.InvalidArgumentError
            For detections out of time order, at several times, or that are
            not :class:`~mpsensor.tracks.Detection` records.
        """
        dets = check_batch(detections, self._now, self.settings.time_tol)
        t = max(self._now, max(d.time for d in dets))
        changes: list[TrackChange] = []
        self._expire(t, changes)
        self._now = t
        first = len(self._dets)
        for d in dets:
            self._dets.append(d)
            self._times.append(d.time)
            self._pos.append(d.position)
        new = list(range(first, len(self._dets)))
        free = self._assign_confirmed(self._revive(self._groups(new), t), t, changes)
        if self.settings.manoeuvres:
            self._provisional(free := self._new_legs(free, t, changes), t, changes)
        self._extend_pool(free, t)
        self._bridge_singles(t)
        self._pool, self._born = self._pool + self._born, []
        self._weigh_silence(t)
        self._promote(t, changes)
        pruned = self._select(t, set(new), changes)
        return self._result(t, dets, new, changes, pruned)

    def advance(self, time: float) -> AssociationUpdate:
        """Move the clock to ``time`` without a detection: delete what has left S.

        Parameters
        ----------
        time : float
            s, not earlier than the last update.

        Returns
        -------
        AssociationUpdate
        """
        t = self._clock(time)
        changes: list[TrackChange] = []
        self._expire(t, changes)
        self._now = t
        self._refute_provisional(t, changes)
        pruned = self._select(t, set(), changes)
        return self._result(t, (), [], changes, pruned)

    def delete(self, track_id: int, reason: str = "deleted on request") -> AssociationUpdate:
        """Delete a live track (a captured target, a pursuit given up).

        Its detections are retired: no later hypothesis uses them.

        Parameters
        ----------
        track_id : int
        reason : str, optional
            Recorded in the track's ``reason`` and the change's ``detail``.

        Returns
        -------
        AssociationUpdate
        """
        self.track(track_id)
        check_instance("reason", reason, str)
        t = self._now
        changes: list[TrackChange] = []
        self._drop(track_id, t, reason, changes, retire=True)
        pruned = self._select(t, set(), changes)
        return self._result(t, (), [], changes, pruned)

    # -- steps of an update ------------------------------------------------------

    def _expire(self, t: float, changes: list[TrackChange]) -> None:
        """Delete the tracks and hypotheses that have left S (or went stale); a
        confirmed track's detections are retired with it."""
        gone = [
            (tid, "left S by its estimate", True)
            for tid in sorted(self._confirmed)
            if self._left_s(self._confirmed[tid], t)
        ]
        self._turned(t, gone)
        tentative = {
            frozenset(m): tid for tid, m in self._members.items() if tid not in self._confirmed
        }
        stale = {id(h) for h in self._pool if self._left_s(h, t)}
        for h in self._pool:
            if id(h) in stale and h.key in tentative:
                why = "left S by its estimate" if h.line is not None else "stale: one time, too old"
                # a tentative track may have been a wrong grouping: its
                # detections stay in the other hypotheses, but not in its parts
                gone.append((tentative[h.key], why, False))
                stale |= {id(p) for p in self._pool if p.key <= h.key}
        self._pool = [h for h in self._pool if id(h) not in stale]
        for tid, why, retire in gone:
            self._drop(tid, t, why, changes, retire=retire)

    def _drop(
        self, tid: int, t: float, reason: str, changes: list[TrackChange], *, retire: bool
    ) -> None:
        """Delete a live track; ``retire``: its detections with it."""
        members = self._members[tid]
        self._refresh_one(tid, t, members)
        exited = self.settings.manoeuvres and tid in self._confirmed and reason in KEPT
        if exited:
            self._keep_exited(tid, t, reason)  # its pending candidate legs stay
        del self._members[tid]
        self._confirmed.pop(tid, None)
        self._tcur.pop(tid, None)
        for book in (self._legs, self._leg_start) + (() if exited else (self._pending,)):
            book.pop(tid, None)
        if retire:
            self._retired.update(members)
            self._pool = [h for h in self._pool if not (h.key & self._retired)]
        snap = dataclasses.replace(self._snap.pop(tid), deleted=t, reason=reason, updated=t)
        self._snap_key.pop(tid, None)
        self._history[tid] = snap
        changes.append(TrackChange(tid, TrackEvent.DELETED, snap.state, reason))

    def _groups(self, new: list[int]) -> list[list[int]]:
        """Simultaneous detections of one point (several sensors) as groups."""
        groups: list[list[int]] = []
        for i in new:
            for g in groups:
                if self._gates([*g, i]):
                    g.append(i)
                    break
            else:
                groups.append([i])
        return groups

    def _assign_confirmed(
        self, groups: list[list[int]], t: float, changes: list[TrackChange]
    ) -> list[list[int]]:
        """Assign groups to the confirmed tracks (gated, linear_sum_assignment);
        return the groups left for the hypotheses."""
        ids = sorted(self._confirmed)
        if not ids or not groups:
            return groups
        big = 1e300
        cost = np.full((len(groups), len(ids)), big)
        for a, g in enumerate(groups):
            z = np.mean([self._pos[i] for i in g], axis=0)
            for b, tid in enumerate(ids):
                h = self._confirmed[tid]
                m2 = 0.0 if h.line is None else self._gate.mahalanobis2(h.line, t, z)
                if m2 <= self._gate.g2 and self._gates([*h.dets, *g]):
                    cost[a, b] = m2
        rows, cols = linear_sum_assignment(cost)
        used = {int(a) for a, b in zip(rows, cols, strict=True) if cost[a, b] < big}
        free = [g for a, g in enumerate(groups) if a not in used]
        for a, b in zip(rows, cols, strict=True):
            if cost[a, b] >= big:
                continue
            tid, h = ids[b], self._confirmed[ids[b]]
            dets = (*h.dets, *groups[a])
            n_times, line = self._line_of(dets)
            self._confirmed[tid] = _Hyp(dets, n_times, line, t, h.seq)
            self._members[tid] = self._prior(tid) + dets
            self._pending.pop(tid, None)
            changes.append(TrackChange(tid, TrackEvent.EXTENDED, TrackState.FULLY_OBSERVED))
            back = self._refit(tid, t, changes)
            if back:
                free.append(sorted(back))
        return free

    def _refit(self, tid: int, t: float, changes: list[TrackChange]) -> set[int]:
        """Robust re-fit of a confirmed track; the detections it rejects leave.

        Rejected detections of earlier times are retired (false alarms);
        those of this update are returned, for the hypotheses."""
        s = self.settings
        h = self._confirmed[tid]
        if not s.robust_fit or h.line is None:
            return set()
        est = self._estimate(h.dets, confirmed=True)
        if est is None or bool(np.all(est.inliers)):
            return set()
        out = {i for i, keep in zip(h.dets, est.inliers, strict=True) if not keep}
        dets = tuple(i for i in h.dets if i not in out)
        if tid in self._legs and self._line_of(dets)[0] < 2:
            return set()  # a new leg keeps its two times
        old = {i for i in out if self._times[i] < t - s.time_tol}
        self._retired.update(old)
        self._pool = [p for p in self._pool if not (p.key & self._retired)]
        n_times, line = self._line_of(dets)
        hyp = _Hyp(dets, n_times, line, max(self._times[i] for i in dets), h.seq)
        self._members[tid] = self._prior(tid) + dets
        words = f"robust re-fit rejected {len(out)} detection(s)"
        if n_times >= s.k or tid in self._legs:
            self._confirmed[tid] = hyp
        else:  # tentative again: back among the hypotheses, with its id
            del self._confirmed[tid]
            self._pool.append(hyp)
            words += "; no longer confirmed"
        changes.append(TrackChange(tid, TrackEvent.OVERTURNED, self._state(n_times), words))
        return out - old

    def _extend_pool(self, free: list[list[int]], t: float) -> None:
        """Each free group starts a hypothesis and extends every consistent one."""
        s = self.settings
        born: list[_Hyp] = []
        if self._pool:
            last = np.array([self._pos[h.dets[-1]] for h in self._pool])
            gap = t - np.array([self._times[h.dets[-1]] for h in self._pool])
            slack = 4 * self._gate.g1 * s.noise + 2 * self._gate.tol
        for g in free:
            cand: list[_Hyp] = []
            if self._pool:
                dist = np.hypot(*(last - np.asarray(self._pos[g[0]])).T)
                near = (dist <= s.speed_max * gap * (1 + 1e-9) + slack) & (
                    dist >= s.speed_min * gap * (1 - 1e-9) - slack
                )
                cand = [h for h, ok in zip(self._pool, near, strict=True) if ok]
            for h in cand:
                dets = (*h.dets, *g)
                if self._gates(dets, enter_s=not h.legs):
                    n_times, line = self._line_of(dets)
                    seq = self._new_seq()
                    born.append(_Hyp(dets, n_times + h.prior_n, line, t, seq, 0, *h_legs(h)))
            if not self._gates(g):
                continue  # no target could have made it (off its disk's rim): no hypothesis
            n_times, line = self._line_of(g)
            born.append(_Hyp(tuple(g), n_times, line, t, self._new_seq()))
        self._pool.extend(born)

    def _weigh_silence(self, t: float) -> None:
        """Drop the hypotheses whose silence up to ``t`` is too unlikely (:func:`silence_tail`)."""
        if self._silence is None:
            return
        s = self.settings
        keep: list[_Hyp] = []
        for h in self._pool:
            if h.line is not None:
                t0 = min(self._times[i] for i in h.dets)
                h.silent = int(self._silence(h.line, t0, t))
                hits = h.n_times - h.prior_n - 2 if s.silence_hits else 0  # looks, detected
                if silence_tail(h.silent, hits, s.p_detect) < s.min_silence_likelihood:
                    continue
            keep.append(h)
        self._pool = keep

    def _new_seq(self) -> int:
        self._seq += 1
        return self._seq

    def _score(
        self, h: _Hyp, reported: set[frozenset[int]], new: set[int], ll: dict | None = None
    ) -> tuple:
        """Larger is better: detection times, the likelihood term ``ll`` of a
        two-time hypothesis competing for a detection (by ``id``,
        :func:`~mpsensor.association.likelihood.competing_terms`; 0 for the
        others), detections, fewer silent entries or scans, fit (chi^2; 0
        without residual freedom), reported already (or extending a reported
        track by new detections), older (newer_wins_ties: newer)."""
        s = self.settings  # a 2-point line's ssr is round-off, not a fit:
        fit = -h.line.ssr / s.noise**2 if h.line is not None and h.line.n > 2 and s.noise else 0.0
        kept = int(h.key in reported or (h.key - new) in reported)
        age = h.seq if s.newer_wins_ties else -h.seq
        term = ll.get(id(h), 0.0) if ll else 0.0
        return (h.n_times, term, len(h.dets), -h.silent, fit, kept, age)

    def _tentative(self) -> list[int]:
        return sorted(tid for tid in self._members if tid not in self._confirmed)

    def _promote(self, t: float, changes: list[TrackChange]) -> None:
        """Hypotheses with k times become confirmed tracks (greedy, best first)."""
        s = self.settings
        ready = [h for h in self._pool if h.n_times >= s.k]
        if not ready:
            return
        reported = {frozenset(self._members[tid]) for tid in self._tentative()}
        ready.sort(key=lambda h: self._score(h, reported, set()), reverse=True)
        taken: set[int] = set()
        back: list[int] = []
        for h in ready:
            if h.key & taken:
                continue
            taken |= h.key
            tid = self._heir(h.key)
            if tid is None:
                tid = self._new_track(t, changes)
            else:
                before = frozenset(self._members[tid])
                if h.key - before:
                    changes.append(TrackChange(tid, TrackEvent.EXTENDED, TrackState.FULLY_OBSERVED))
                if before - h.key:
                    words = f"{len(before - h.key)} detection(s) now explained otherwise"
                    changes.append(
                        TrackChange(tid, TrackEvent.OVERTURNED, TrackState.FULLY_OBSERVED, words)
                    )
            self._members[tid] = h_members(h)
            self._confirmed[tid] = self._confirm_legs(tid, h)
            changes.append(TrackChange(tid, TrackEvent.CONFIRMED, TrackState.FULLY_OBSERVED))
            back += sorted(self._refit(tid, t, changes))
        self._pool = [h for h in self._pool if not (h.key & taken)]
        for i in back:  # rejected at once by the robust re-fit: a hypothesis of its own
            self._pool.append(_Hyp((i,), 1, None, t, self._new_seq()))

    def _heir(self, key: frozenset[int]) -> int | None:
        """The tentative track holding most of ``key`` (the oldest on ties), if any."""
        best, best_n = None, 0
        for tid in self._tentative():
            n = len(key & frozenset(self._members[tid]))
            if n > best_n:
                best, best_n = tid, n
        return best

    def _new_track(self, t: float, changes: list[TrackChange]) -> int:
        tid = self._next_id
        self._next_id += 1
        changes.append(TrackChange(tid, TrackEvent.CREATED, TrackState.SEEN))
        self._snap[tid] = Track(tid, TrackState.SEEN, (), 0, None, t, t)
        return tid

    def _select(self, t: float, new: set[int], changes: list[TrackChange]) -> int:
        """Report a best set of disjoint hypotheses as the tentative tracks;
        prune the pool to ``max_hypotheses``.  Returns the number pruned."""
        s = self.settings
        old = self._tentative()
        reported = {frozenset(self._members[tid]) for tid in old}
        ll = {}
        if s.likelihood_ties and not s.manoeuvres:  # the straight-track model's term
            dets = (self._times, self._pos, self._dets)
            ll = competing_terms(self._pool, *dets, s, self._survival, t)
        ranked = sorted(self._pool, key=lambda h: self._score(h, reported, new, ll), reverse=True)
        chosen: list[_Hyp] = []
        taken: set[int] = set()
        for h in ranked:
            if not (h.key & taken):
                chosen.append(h)
                taken |= h.key
        pruned = 0
        if len(self._pool) > s.max_hypotheses:
            keep = {id(h) for h in chosen}
            room = max(0, s.max_hypotheses - len(keep))
            keep |= {id(h) for h in [h for h in ranked if id(h) not in keep][:room]}
            pruned = len(self._pool) - len(keep)
            self._pool = [h for h in self._pool if id(h) in keep]
        # ids: a chosen hypothesis takes the id of the old tentative track it
        # overlaps most (linear_sum_assignment on the overlaps), else a new one
        chosen.sort(key=lambda h: min(h.dets))
        heirs: dict[int, int] = {}
        counts = overlap_counts([h.key for h in chosen], [self._members[tid] for tid in old])
        pairs = matching(counts) if len(old) < 10**5 else None
        if pairs is not None:  # one overlap per row and column: the heirs (matching())
            heirs = {a: old[b] for a, b in pairs.items()}
        elif chosen and old:
            overlap = to_matrix(counts, (len(chosen), len(old)))
            ties = 1e-6 * np.arange(len(old))[None, :]  # the older id wins a tie
            if s.manoeuvres:
                overlap += self._heir_ties(old, chosen, overlap)
            rows, cols = linear_sum_assignment(-overlap + ties)
            heirs = {
                int(a): old[int(b)] for a, b in zip(rows, cols, strict=True) if overlap[a, b] > 0
            }
        kept = set(heirs.values())
        for tid in old:
            if tid not in kept:
                self._drop(tid, t, "its detections are explained otherwise", changes, retire=False)
                self._superseded.add(tid)
        for a, h in enumerate(chosen):
            tid = heirs.get(a)
            if tid is None:
                tid = self._new_track(t, changes)
            else:
                before = frozenset(self._members[tid])
                state = self._state(h.n_times)
                if h.key - before:
                    changes.append(TrackChange(tid, TrackEvent.EXTENDED, state))
                if before - h.key:
                    words = f"{len(before - h.key)} detection(s) now explained otherwise"
                    changes.append(TrackChange(tid, TrackEvent.OVERTURNED, state, words))
            self._members[tid] = h_members(h)
            self._note_current(tid, h)
        return pruned

    # -- snapshots -----------------------------------------------------------------

    def _result(
        self,
        t: float,
        dets: tuple[Detection, ...],
        new: list[int],
        changes: list[TrackChange],
        pruned: int,
    ) -> AssociationUpdate:
        for tid in list(self._members):
            self._refresh_one(tid, t, self._members[tid])
        holder = {i: tid for tid, m in self._members.items() for i in m}
        assigned = tuple(holder.get(i) for i in new)
        final = {tid: snap.state for tid, snap in self._history.items()}
        return AssociationUpdate(t, dets, assigned, ordered_changes(changes, final), pruned)

    def _refresh_one(self, tid: int, t: float, members: tuple[int, ...]) -> None:
        """Re-build the snapshot of a track whose detections or state changed."""
        confirmed = tid in self._confirmed
        key = (members, confirmed, self._prov_estimate(tid))
        if self._snap_key.get(tid) == key:
            return
        self._snap_key[tid] = key
        old = self._snap[tid]
        n_times = self._line_of(members)[0]
        if confirmed:
            when = old.confirmed if old.state is TrackState.FULLY_OBSERVED else t
        else:
            when = None
        current = self._current(tid, members, confirmed=confirmed)
        snap = Track(
            tid,
            self._state(n_times) if not confirmed else TrackState.FULLY_OBSERVED,
            tuple(self._dets[i] for i in members),
            n_times,
            key[2] or self._estimate(current, confirmed=confirmed),
            old.created,
            t,
            when,
            legs=self._leg_records(tid),
        )
        self._snap[tid] = snap
        self._history[tid] = snap

    def _estimate(self, dets: tuple[int, ...], *, confirmed: bool) -> TrackEstimate | None:
        """:func:`fit_track` of detections (robust for a confirmed track), cached."""
        s = self.settings
        robust = confirmed and s.robust_fit
        key = (dets, robust)
        if key in self._estimates:
            return self._estimates[key]
        est = None
        if self._line_of(dets)[0] >= 2:
            times = np.array([self._times[i] for i in dets])
            pos = np.array([self._pos[i] for i in dets])
            if robust and s.noise > 0:
                # L1 (sum of residual norms): with few detections a Huber fit
                # still leans towards a false alarm that an L1 fit ignores
                gate = math.sqrt(self._gate.g2) * s.noise
                est = fit_track(times, pos, robust=True, loss=Loss.L1, gate=gate)
            else:
                est = fit_track(times, pos, robust=robust)
        if len(self._estimates) > 4096:
            self._estimates.clear()
        self._estimates[key] = est
        return est
