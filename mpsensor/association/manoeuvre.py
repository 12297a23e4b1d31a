"""The associator's legs: new legs of confirmed tracks (layer 2).

:class:`LegSteps` is the part of :class:`~mpsensor.association.Associator`
that keeps each confirmed track's closed legs and, at every update, tries
the detections no confirmed track took as the start of a new leg of one
(the change-point test of :mod:`~mpsensor.association.legs`, or its bridge
when the target turned more than once between two detections).  A reported
tentative track with a line gets the same test: a new leg that passes it is
one more hypothesis (the track's detections so far as closed legs, the new
ones as its current leg), which the hypotheses' ranking weighs against the
others and which is confirmed with its legs at ``k`` distinct times.  Legs
exist only with ``AssociationSettings.manoeuvres``.
"""

from __future__ import annotations

import bisect
import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpsensor.association.legs import ChangePoint, bridge, continuity, odds
from mpsensor.association.overlap import overlaps
from mpsensor.association.records import Leg, TrackChange, TrackEvent
from mpsensor.association.silence import silence_likelihood
from mpsensor.tracks import TrackState

__all__ = ["LegSteps"]

#: Most candidate legs kept per track (those that pass the continuity test
#: but fall short of the odds, waiting for one more detection).
MAX_PENDING = 32

#: Most tracks kept after their line left S (a target may have turned
#: before: a bounce at a wall), the oldest forgotten first.
MAX_EXITED = 64

#: Why a track whose line left S is deleted (the associator's words).
LEFT_S = "left S by its estimate"

#: Why a confirmed track is deleted (legs on) when the silence refutes its
#: current leg after its last detection: its target turned (or left S).
TURNED = "its line refuted by silence since its last detection"

#: Reasons of deletion after which a confirmed track is kept to come back.
KEPT = (LEFT_S, TURNED)


@dataclass
class _Exited:
    """A confirmed track deleted because its line left S: what restores it."""

    hyp: Any
    members: tuple[int, ...]
    legs: list[tuple[tuple[int, ...], float, float]]
    leg_start: float | None
    until: float  # s: forgotten after
    reason: str = LEFT_S


def h_legs(h: Any) -> tuple:
    """The closed legs, current start and their times of hypothesis ``h`` (its
    extensions keep them)."""
    return h.legs, h.start, h.prior_n


def h_members(h: Any) -> tuple[int, ...]:
    """All detections of hypothesis ``h``: its closed legs', then its current leg's."""
    return tuple(i for d, _, _ in h.legs for i in d) + h.dets


class LegSteps:
    """Legs of confirmed tracks (a mixin of the associator; its state is the
    associator's ``_legs``, ``_leg_start`` and ``_pending``)."""

    _legs: dict[int, list[tuple[tuple[int, ...], float, float]]]
    _leg_start: dict[int, float]
    _pending: dict[int, list[tuple[int, ...]]]
    _exited: dict[int, _Exited]
    _snap: dict[int, Any]
    _history: dict[int, Any]
    _confirmed: dict[int, Any]
    _members: dict[int, tuple[int, ...]]
    _retired: set[int]
    _pool: list[Any]
    _times: list[float]
    _pos: list[tuple[float, float]]
    _dets: list[Any]
    _gate: Any
    _silence: Any
    _born: list[Any]
    _tcur: dict[int, tuple[int, ...]]
    settings: Any

    def _heir_ties(self, old: list[int], chosen: list[Any], overlap: np.ndarray) -> np.ndarray:
        """Id ties broken (legs on): a hypothesis with a line, then one holding
        the old track's latest detection."""
        latest = [max(self._members[tid], key=self._times.__getitem__) for tid in old]
        held = overlaps([h.key for h in chosen], [(i,) for i in latest])
        lined = np.array([float(h.line is not None) for h in chosen])[:, None]
        return (0.5 * lined + 0.25 * held) * (overlap > 0)

    def _note_current(self, tid: int, h: Any) -> None:
        """Remember the current leg of tentative track ``tid`` (reported as ``h``)."""
        if h.legs:
            self._tcur[tid] = h.dets
        else:
            self._tcur.pop(tid, None)

    def _current(self, tid: int, members: tuple[int, ...], *, confirmed: bool) -> tuple[int, ...]:
        """The detections of a track's current leg (its estimate's)."""
        if confirmed:
            return self._confirmed[tid].dets if tid in self._legs else members
        return self._tcur.get(tid, members)

    def _confirm_legs(self, tid: int, h: Any) -> Any:
        """A promoted hypothesis as a confirmed track: its closed legs (a turning
        tentative track's) become the track's."""
        if not h.legs:
            return h
        self._legs[tid] = list(h.legs)
        self._leg_start[tid] = h.start
        return dataclasses.replace(h, legs=(), start=None, prior_n=0, n_times=h.n_times - h.prior_n)

    def _tentative_heads(self) -> list[tuple[int, Any]]:
        """The reported tentative tracks with a line, as (id, hypothesis)."""
        ids = {frozenset(m): tid for tid, m in self._members.items() if tid not in self._confirmed}
        return sorted(
            ((ids[h.key], h) for h in self._pool if h.line is not None and h.key in ids),
            key=lambda x: x[0],
        )

    def _tentative_leg(
        self, h: Any, dets: tuple[int, ...], tau: float, start: float | None
    ) -> None:
        """A new leg of a tentative track's hypothesis ``h``: a new hypothesis
        (added to the pool after this update's extensions)."""
        n_times, line = self._line_of(dets)
        began = h.start if h.legs else min(self._times[i] for i in h.dets)
        legs = (*h.legs, (h.dets, began, tau))
        t = max(self._times[i] for i in dets)
        self._born.append(
            dataclasses.replace(
                h,
                dets=tuple(dets),
                n_times=n_times + h.n_times,
                line=line,
                last=t,
                seq=self._new_seq(),
                silent=0,
                legs=legs,
                start=tau if start is None else start,
                prior_n=h.n_times,
            )
        )

    def _prior(self, tid: int) -> tuple[int, ...]:
        """The detections of a track's closed legs, oldest first."""
        return tuple(i for dets, _, _ in self._legs.get(tid, ()) for i in dets)

    def _leg_records(self, tid: int) -> tuple[Leg, ...]:
        """The legs of a track with more than one (empty otherwise)."""
        if tid not in self._legs:
            return ()
        out = [
            Leg(start, end, self._detections(dets), self._estimate(dets, confirmed=True))
            for dets, start, end in self._legs[tid]
        ]
        cur = self._confirmed[tid].dets
        cur_est = self._estimate(cur, confirmed=True)
        out.append(Leg(self._leg_start[tid], None, self._detections(cur), cur_est))
        return tuple(out)

    def _detections(self, idx: tuple[int, ...]) -> tuple[Any, ...]:
        return tuple(self._dets[i] for i in idx)

    def _new_legs(self, free: list[list[int]], t: float, changes: list[TrackChange]) -> list[Any]:
        """Each free group, with earlier unclaimed detections (or a pending
        candidate), tried as the start of a new leg of every confirmed track;
        the groups left for the hypotheses are returned."""
        self._exited = {tid: x for tid, x in self._exited.items() if x.until >= t}
        for tid in [k for k in self._pending if k not in self._confirmed and k not in self._exited]:
            del self._pending[tid]
        tents = self._tentative_heads()
        if not (self._confirmed or self._exited or tents) or not free:
            return free
        out = []
        for g in free:
            best = None
            claimed = self._retired.union(*(self._members[tid] for tid in self._confirmed))
            heads = [(tid, self._confirmed[tid]) for tid in sorted(self._confirmed)]
            heads += [(tid, self._exited[tid].hyp) for tid in sorted(self._exited)]
            for tid, h in heads:
                found = self._try_leg(tid, h, g, t, claimed)
                if found is not None and (best is None or found[0] > best[0]):
                    best = (*found, tid)
            if best is None:
                for tid, h in tents:  # a turning tentative track: one more hypothesis
                    found = self._try_leg(tid, h, g, t, claimed)
                    if found is not None:
                        self._tentative_leg(h, found[1], found[2], found[3])
                out.append(g)
                continue
            tid, restored = best[4], best[4] in self._exited
            if restored:
                self._restore(tid)
            self._apply_leg(tid, best[1], best[2], t, changes, restored=restored, start=best[3])
        return out

    def _bridge_singles(self, t: float) -> None:
        r"""A lone earlier detection as the first leg of a two-time hypothesis born
        now (legs on), so that a target that turned between its first and second
        detection times is confirmed at ``k`` times, like one that did not.

        A target at one speed :math:`v` (the new line's) that turned once after
        its detection :math:`z_1` at :math:`t_1` meets the new line by
        :math:`t_2` (its first time) iff :math:`\lVert p_\mathrm{new}(t_2) -
        z_1\rVert \le R = v (t_2 - t_1)` (plus the noise): the path is longer
        than the chord.  The same target turning after :math:`t_2` instead fails
        it (its chord to the next detection is shorter than its path), so the
        test does not join the first two of a leg to a third after a turn.  The
        odds are the bridge's (:func:`~mpsensor.association.legs.bridge`):
        :math:`L^2 / (\pi R^2)` times the silence of the new line from
        :math:`t_2`, against ``manoeuvre_odds``.  The first leg ends at
        :math:`t_1`, the new one starts at :math:`t_2`; the hypothesis is ranked
        against the others.  Only with ``AssociationSettings.bridge_single``."""
        s = self.settings
        if not (s.manoeuvres and s.bridge_single):
            return
        need = math.log(s.manoeuvre_odds)
        singles = [h for h in self._pool if h.line is None and not h.legs]
        for h in [h for h in self._pool if h.last >= t and h.n_times == 2 and not h.legs]:
            if h.line is None or not singles:
                continue
            t2 = min(self._times[i] for i in h.dets)
            q, v = h.line.at(t2), float(np.hypot(*h.line.v))
            for h1 in singles:
                gap = t2 - h1.last
                if gap <= s.time_tol or h1.key & h.key:
                    continue
                reach = v * gap
                sd = math.hypot(s.noise, self._gate.sd_at(h.line, t2))
                sd = math.hypot(sd, s.noise * gap / math.sqrt(h.line.s_tt))  # of v
                z1 = np.mean([self._pos[i] for i in h1.dets], axis=0)
                if (
                    float(np.hypot(*(q - z1)))
                    > reach * (1 + 1e-9) + self._gate.g1 * sd + 2 * self._gate.tol
                ):
                    continue
                if self._gates([*h1.dets, *h.dets]):
                    continue  # one line explains them: an ordinary extension
                cp = ChangePoint(h1.last, 0.0, 0.5 * reach * reach, True, True, start=t2)
                n_change = int(self._silence(h.line, t2, t)) if self._silence is not None else 0
                if odds(cp, s.side, s.p_detect, n_change, 0, self._gate.entered(h.line)) < need:
                    continue
                legs = ((h1.dets, min(self._times[i] for i in h1.dets), h1.last),)
                self._born.append(
                    dataclasses.replace(
                        h,
                        n_times=h.n_times + 1,
                        seq=self._new_seq(),
                        silent=0,
                        legs=legs,
                        start=t2,
                        prior_n=1,
                    )
                )

    def _turned(self, t: float, gone: list[tuple[int, str, bool]]) -> None:
        """Add to ``gone`` the confirmed tracks (legs on, with a silence model)
        not in it whose current leg's line implies, from its latest detection
        to ``t``, silent entries or scans of likelihood below
        ``min_silence_likelihood`` (TURNED: the target is not on that line; it
        turned, or left S).  They are kept like a track whose line left S: the
        next detections their line explains (:meth:`_revive`), or a new leg,
        bring them back on their id."""
        s = self.settings
        if not s.manoeuvres or self._silence is None:
            return
        done = {tid for tid, _, _ in gone}
        for tid in sorted(set(self._confirmed) - done):
            h = self._confirmed[tid]
            if h.line is not None:
                n = int(self._silence(h.line, h.last, t))
                if silence_likelihood(n, s.p_detect) < s.min_silence_likelihood:
                    gone.append((tid, TURNED, True))

    def _revive(self, groups: list[list[int]], t: float) -> list[list[int]]:
        """Restore the refuted tracks (TURNED) whose current leg's line explains
        one of this update's ``groups`` (the associator then extends them);
        returns ``groups``."""
        for tid in sorted(self._exited):
            x = self._exited[tid]
            if x.reason != LEFT_S and x.until >= t and x.hyp.line is not None:
                if any(self._gates([*x.hyp.dets, *g]) for g in groups):
                    self._restore(tid)
        return groups

    def _keep_exited(self, tid: int, t: float, reason: str = LEFT_S) -> None:
        """Remember a confirmed track whose line left S or was refuted (deleted now)."""
        h = self._confirmed[tid]
        first = np.asarray(self._pos[h.dets[-1]])
        until = t + self._gate.age(first)
        legs = list(self._legs.get(tid, ()))
        x = _Exited(h, self._members[tid], legs, self._leg_start.get(tid), until, reason)
        self._exited[tid] = x
        while len(self._exited) > MAX_EXITED:
            del self._exited[min(self._exited)]

    def _restore(self, tid: int) -> None:
        """Bring back a track deleted because its line left S (same id)."""
        x = self._exited.pop(tid)
        self._confirmed[tid] = x.hyp
        self._members[tid] = x.members
        if x.legs:
            self._legs[tid] = x.legs
            self._leg_start[tid] = x.leg_start
        self._snap[tid] = dataclasses.replace(self._history[tid], deleted=None, reason="")

    def _candidates(
        self, tid: int, h: Any, g: list[int], t: float, claimed: set[int]
    ) -> list[tuple]:
        """Candidate new legs of track ``tid`` ending with group ``g``: an earlier
        unclaimed detection after the leg's last one, within reach of the old
        line (speed_max plus the noise), and ``g``; or a pending candidate and ``g``."""
        s = self.settings
        t_last = max(self._times[i] for i in h.dets)
        lo = bisect.bisect_right(self._times, t_last + s.time_tol)
        hi = bisect.bisect_left(self._times, t - s.time_tol)
        js = [j for j in range(lo, hi) if j not in claimed]
        cands: list[tuple] = []
        if js:
            z = np.array([self._pos[j] for j in js])
            tj = np.array([self._times[j] for j in js])
            q = h.line.at(t_last)
            slack = 4 * self._gate.g1 * s.noise + 2 * self._gate.tol
            slack += self._gate.g1 * self._gate.sd_at(h.line, t_last)
            reach = np.hypot(*(z - q).T) <= s.speed_max * (tj - t_last) * (1 + 1e-9) + slack
            # the speed gate of test (2) on the pair (j, g), as loose as its
            # loosest case (one detection in g: s_tt = dt^2 / 2)
            dt = t - tj
            speed = np.hypot(*(np.mean([self._pos[i] for i in g], axis=0) - z).T) / dt
            slack_v = self._gate.g1 * s.noise * math.sqrt(2.0) / dt + 1e-9 * s.speed_max
            fast = (speed <= s.speed_max + slack_v) & (speed >= s.speed_min - slack_v)
            cands += [(j, *g) for j, ok in zip(js, reach & fast, strict=True) if ok]
        for p in self._pending.get(tid, ()):
            if not (set(p) & claimed) and max(self._times[i] for i in p) < t - s.time_tol:
                cands.append((*p, *g))
        return cands

    def _try_leg(self, tid: int, h: Any, g: list[int], t: float, claimed: set[int]) -> tuple | None:
        """The best new leg of ``tid`` ending with ``g``: (log odds, detections,
        change time), or None; candidates short of the odds become pending."""
        s = self.settings
        if h.line is None:
            return None
        t_last = max(self._times[i] for i in h.dets)
        best = None
        need = math.log(s.manoeuvre_odds)
        for cand in self._candidates(tid, h, g, t, claimed):
            n_times, line = self._line_of(cand)
            if line is None or n_times < 2:
                continue
            t_first = min(self._times[i] for i in cand)
            cp = continuity(self._gate, h.line, line, t_last, t_first)
            if not cp.ok:  # more than one turn in the gap?
                cp = bridge(self._gate, h.line, line, t_last, t_first)
                if not cp.ok:
                    continue
            if n_times > 2:  # the fit gate tests the direction
                cp = dataclasses.replace(cp, informative=True)
            tc, zc = self._arrays(cand)
            entries = [self._dets[i].entry for i in cand]
            if not self._gate.consistent(tc, zc, entries, enter_s=False):
                continue
            if self._gates([*h.dets, *cand]):
                continue  # one line explains them
            n_change = n_stay = 0
            if self._silence is not None:
                n_stay = int(self._silence(h.line, t_last, t))
                if cp.start is None:
                    n_change = int(self._silence(h.line, t_last, cp.tau))
                n_change += int(self._silence(line, cp.tau if cp.start is None else cp.start, t))
            lo = odds(cp, s.side, s.p_detect, n_change, n_stay, self._gate.entered(line))
            if lo >= need:
                if best is None or (lo, len(cand)) > (best[0], len(best[1])):
                    best = (lo, cand, cp.tau, cp.start)
            elif lo > -math.inf or not cp.informative:
                pend = self._pending.setdefault(tid, [])
                if cand not in pend:
                    pend.append(cand)
                    del pend[:-MAX_PENDING]
        return best

    def _apply_leg(
        self,
        tid: int,
        dets: tuple[int, ...],
        tau: float,
        t: float,
        changes: list[TrackChange],
        *,
        restored: bool = False,
        start: float | None = None,
    ) -> None:
        """Close the current leg of ``tid`` at ``tau``; ``dets`` are its new
        leg, from ``start`` (None: ``tau``; a bridge: its first detection)."""
        h = self._confirmed[tid]
        began = self._leg_start.get(tid, min(self._times[i] for i in h.dets))
        self._legs.setdefault(tid, []).append((h.dets, began, tau))
        self._leg_start[tid] = tau if start is None else start
        n_times, line = self._line_of(dets)
        self._confirmed[tid] = dataclasses.replace(
            h, dets=tuple(dets), n_times=n_times, line=line, last=t, silent=0
        )
        self._members[tid] = self._prior(tid) + tuple(dets)
        taken = set(dets)
        self._pool = [p for p in self._pool if not (p.key & taken)]
        self._pending.pop(tid, None)
        for other, pend in self._pending.items():
            self._pending[other] = [p for p in pend if not (set(p) & taken)]
        words = f"new leg from t = {self._leg_start[tid]:.6g} s ({len(dets)} detections)"
        if start is not None:
            words += f"; unobserved since t = {tau:.6g} s"
        if restored:
            words += "; back after its line left S"
        changes.append(TrackChange(tid, TrackEvent.EXTENDED, TrackState.FULLY_OBSERVED))
        changes.append(TrackChange(tid, TrackEvent.MANOEUVRED, TrackState.FULLY_OBSERVED, words))
