r"""Which of two-time hypotheses that compete for a detection is more likely (layer 2).

A new detection :math:`D_1` (time :math:`t_1`, position :math:`z_1`) that
two one-time tracks :math:`D_0, D_0'` could both have made gives two
two-point lines that fit exactly and pass every gate: the positive evidence
cannot tell them apart.  Their likelihoods can.  Under the paper's target
model (sec. 3.1: a straight track, the heading uniform about the inward
normal, the speed uniform in ``[speed_min, speed_max]``) a target seen at
:math:`z_0` at :math:`t_0` is at :math:`z_0 + v\,s\,u(\theta)` at
:math:`t_0 + s`; its position density there is
:math:`f_v f_\theta / (s^2 v)` (polar coordinates), and its density of
*entering* a disk at :math:`z_1` (per unit time and unit rim length) is that
times the normal component of its velocity relative to the disk, the flux
:math:`\lvert (v\,u - w) \cdot n \rvert` (``w`` the sensor's velocity,
``n`` the rim's outward normal at :math:`z_1`, both in the detection's
:class:`~mpsensor.tracks.DiskEntry`).  The constant densities cancel, so the
line's term is

.. math::

    \log \frac{\lvert (v - w) \cdot n\rvert}{\lVert v\rVert} - 2 \log s

(without a ``DiskEntry`` the position density alone, :math:`-\log v - 2\log s`).
The partition that pairs :math:`D_1` with :math:`D_0` also says that the
other one-time track stayed silent until now, and the other way round; so
each pairing is divided by the probability that *its own* one-time track
would have stayed unseen until now, :math:`S(D_0, t)`
(:class:`Survival`): the share of a fixed grid of lines from :math:`z_0`
(:data:`SPEEDS` speeds times :data:`HEADINGS` headings, uniform in the
inward half-plane on the boundary of S, the whole circle inside it) whose
silent entries, counted by the game's
:class:`~mpsensor.association.SilenceModel`, have likelihood
:math:`(1 - p)^n`.  The log-ratio of the two partitions is the difference of

.. math::

    \ell(h) = \log \frac{\lvert (v - w) \cdot n\rvert}{\lVert v\rVert}
              - 2 \log s - \log S(D_0, t) + n_h \log (1 - p)

(``n_h`` the hypothesis' own silent entries, 0 with :math:`p = 1`), which
:class:`~mpsensor.association.Associator` ranks two-time hypotheses that
share a detection by (``AssociationSettings.likelihood_ties``).  No value is
fitted: the grid is a quadrature of the prior, not a parameter.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from mpsensor.association.gates import LENGTH_RTOL, Line
from mpsensor.association.records import AssociationSettings
from mpsensor.association.silence import SilenceModel, silent_counts
from mpsensor.geometry import INWARD_HEADINGS, side_distances
from mpsensor.tracks import Detection

__all__ = ["HEADINGS", "SPEEDS", "Survival", "competing_terms", "line_term"]

#: Speeds of the survival grid (midpoints of equal parts of the speed range).
SPEEDS = 5
#: Headings of the survival grid (midpoints of equal parts of the half-plane or circle).
HEADINGS = 36
#: A line of the grid whose silence likelihood falls below this is dropped
#: from the later updates' counts (with ``p = 1``: at its first silent entry).
DEAD = 1e-12
#: Log-likelihoods are compared to this many decimals (a tie within it falls
#: to the next criterion, not to the last bits of a float).
DECIMALS = 6


def line_term(
    z0: np.ndarray, t0: float, z1: np.ndarray, t1: float, ends: Sequence[Detection]
) -> float:
    r"""The line's part of :math:`\ell(h)`: flux (or position) density of the
    two-point line from ``z0`` at ``t0`` to ``z1`` at ``t1`` (``t1 > t0``);
    ``ends`` are the detections at ``t1`` (their ``DiskEntry``, if any,
    give the rim normal and the sensor's velocity; the mean flux of those)."""
    s = t1 - t0
    v = (np.asarray(z1, float) - np.asarray(z0, float)) / s
    speed = max(math.hypot(*v), 1e-300)
    fluxes = []
    for d in ends:
        e = d.entry
        if e is None:
            continue
        n = np.asarray(d.position, float) - np.asarray(e.centre, float)
        norm = math.hypot(*n)
        if norm > 0:
            fluxes.append(max(-float((v - np.asarray(e.velocity, float)) @ n) / norm, 0.0))
    density = float(np.mean(fluxes)) / speed if fluxes else 1.0 / speed
    return math.log(max(density, 1e-300)) - 2.0 * math.log(s)


class Survival:
    r"""The probability that a one-time track stays unseen, :math:`S(D_0, t)`, cached.

    Parameters
    ----------
    silence : SilenceModel
    speed_min, speed_max : float
        The prior's speed range, m/s.
    side : float
        Side of S, m.
    p_detect : float
    tol : float
        A first detection within this of a side is on the boundary, m.

    Notes
    -----
    Per one-time track (its detections' indices) the grid's lines and their
    likelihoods are kept; a later call counts only the lines still above
    :data:`DEAD`, over the whole interval from the track's time (so the
    value equals a count from scratch except for a line once dropped).
    Cost: the silent entries of every live grid line (at most
    ``SPEEDS * HEADINGS``, 180, for a new track) over the track's whole
    interval at each update, in one batched call where the model has one
    (:func:`~mpsensor.association.silence.silent_counts`).
    """

    def __init__(
        self,
        silence: SilenceModel,
        speed_min: float,
        speed_max: float,
        side: float,
        p_detect: float,
        tol: float,
    ) -> None:
        self.silence = silence
        self.side, self.p, self.tol = side, p_detect, tol
        self.speeds = speed_min + (speed_max - speed_min) * (np.arange(SPEEDS) + 0.5) / SPEEDS
        self._cache: dict[tuple[int, ...], tuple[list[Line], np.ndarray, float]] = {}
        self.calls = 0  # silence calls made (the cost)

    @classmethod
    def of(cls, silence: SilenceModel, settings: AssociationSettings) -> Survival:
        """The survival of an associator's one-time tracks under ``settings`` (its
        speed range, side and ``p_detect``; on a side within the gates' length
        tolerance, ``LENGTH_RTOL * side``)."""
        return cls(
            silence,
            settings.speed_min,
            settings.speed_max,
            settings.side,
            settings.p_detect,
            LENGTH_RTOL * settings.side,
        )

    def _headings(self, z0: np.ndarray) -> np.ndarray:
        dists = side_distances(z0, self.side)
        j = int(np.argmin(dists))
        if dists[j] <= self.tol:  # on a side: the inward half-plane
            c = INWARD_HEADINGS[j]
            return c - math.pi / 2 + math.pi * (np.arange(HEADINGS) + 0.5) / HEADINGS
        return 2.0 * math.pi * (np.arange(HEADINGS) + 0.5) / HEADINGS

    def __call__(self, key: tuple[int, ...], z0: np.ndarray, t0: float, now: float) -> float:
        """:math:`S` of the one-time track ``key`` seen at ``z0`` (2,) at ``t0``, until ``now``."""
        got = self._cache.get(key)
        if got is not None and got[2] == now:
            return float(got[1].sum()) / (SPEEDS * HEADINGS)
        if got is None:
            z0 = np.asarray(z0, float)
            lines = [
                Line(t0, z0, np.array([v * math.cos(a), v * math.sin(a)]), 2, 1e12, 0.0)
                for v in self.speeds
                for a in self._headings(z0)
            ]
            weights = np.ones(len(lines))
        else:
            lines, weights, _ = got
        keep = weights > DEAD
        live = [line for line, k in zip(lines, keep, strict=True) if k]
        counts = silent_counts(self.silence, live, t0, now).tolist()
        w = np.array([(1.0 - self.p) ** n if n else 1.0 for n in counts], dtype=float)
        self.calls += len(live)
        weights = w
        lines = live
        if len(self._cache) > 4096:
            self._cache.clear()
        self._cache[key] = (lines, weights, now)
        return float(weights.sum()) / (SPEEDS * HEADINGS)


def competing_terms(
    hyps: Sequence,
    times: Sequence[float],
    positions: Sequence[tuple[float, float]],
    detections: Sequence[Detection],
    settings: AssociationSettings,
    survival: Survival | None,
    now: float,
) -> dict[int, float]:
    r""":math:`\ell(h)` of every straight two-time hypothesis that shares a
    detection with another one, by ``id``, rounded to :data:`DECIMALS` (the
    others rank as if 0: no competitor of theirs is ranked by it).

    Parameters
    ----------
    hyps : sequence
        The associator's hypotheses (``dets``, ``n_times``, ``legs``,
        ``line``, ``silent``).
    times, positions, detections : sequence
        Its detections' times (s), positions (m) and records, by index.
    settings : AssociationSettings
    survival : Survival or None
        None: the line's term alone (no silence model).
    now : float
        The update's time, s.
    """
    two = [h for h in hyps if h.n_times == 2 and not h.legs and h.line is not None]
    out: dict[int, float] = {}
    owner: dict[int, object] = {}  # detection -> the first two-time hypothesis holding it
    for h in two:
        for i in h.dets:
            first = owner.setdefault(i, h)
            if first is h:
                continue
            for g in (first, h):
                if id(g) not in out:
                    ll = _term(g, times, positions, detections, settings, survival, now)
                    out[id(g)] = round(ll, DECIMALS)
    return out


def _term(h, times, positions, detections, settings, survival, now) -> float:
    r""":math:`\ell(h)` of one straight two-time hypothesis at ``now``."""
    ts = [times[i] for i in h.dets]
    t0, t1 = min(ts), max(ts)
    tol = settings.time_tol
    d0 = tuple(i for i, ti in zip(h.dets, ts, strict=True) if ti - t0 <= tol)
    d1 = [i for i, ti in zip(h.dets, ts, strict=True) if t1 - ti <= tol]
    z0 = np.mean([positions[i] for i in d0], axis=0)
    z1 = np.mean([positions[i] for i in d1], axis=0)
    ll = line_term(z0, t0, z1, t1, [detections[i] for i in d1])
    if h.silent and settings.p_detect < 1.0:  # its own missed entries
        ll += h.silent * math.log1p(-settings.p_detect)
    if survival is not None:
        ll -= math.log(max(survival(d0, z0, t0, now), 1e-300))
    return ll
