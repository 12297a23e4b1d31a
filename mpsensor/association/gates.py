r"""The gates of data association: could one target have made these detections? (layer 2)

:class:`Gates` holds the tests of :mod:`mpsensor.association` for one
:class:`~mpsensor.association.records.AssociationSettings`, on arrays of
detection times ``t`` (n,) and positions ``z`` (n, 2):

- **one time** (all within ``time_tol``): the detections are one point, every
  one within :math:`z_{1-(1-P)/2}\,\sigma\sqrt 2` of their mean (noise-free:
  ``1e-9 L``);
- **fit**: the least-squares line
  :math:`p(t) = p_0 + v\,(t - \bar t)` has
  :math:`\sum_i \lVert r_i\rVert^2 \le \chi^2_{2n-4}(P)\,\sigma^2`
  (noise-free: residual RMS ``<= 1e-9 L``);
- **speed**: :math:`\lVert v\rVert \in [V_{\min}, V_{\max}]` within
  :math:`z\,\sigma_v`, :math:`\sigma_v = \sigma / \sqrt{\sum (t_i - \bar t)^2}`;
- **entry into S** (``t_start`` set): the line is outside S, or on its
  boundary within :math:`z\,\sigma_p(t_\mathrm{start})`, at ``t_start``;
- **through S** (every line): between its first and last detection the line
  is somewhere inside S by more than ``1e-9 L`` minus
  :math:`z\,\sigma_p(t)`, so that no line slides along a wall (two
  detections on one wall, e.g. two targets entering there, are not one
  target: a target moves into S);
- **disk entry** (a detection with
  :attr:`~mpsensor.tracks.Detection.entry`): the velocity relative to the
  disk points into it, :math:`(v - u)\cdot(c - z) \ge -\mathrm{slack}`;
  and, when the entry knows the disk's radius, the detection is on its rim
  within :math:`z\,\sigma` (:meth:`Gates.on_rim`).

With known noise :math:`\sigma` the line's position at ``t`` has standard
deviation :math:`\sigma\sqrt{1/n + (t - \bar t)^2 / \sum (t_i - \bar t)^2}`
per coordinate (least-squares theory), which sizes the prediction gate of
:meth:`Gates.mahalanobis2` (:math:`\chi^2_2(P)`) and the "has left S" test.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from mpsensor._validation import check_instance, fail
from mpsensor.association.records import LENGTH_RTOL, AssociationSettings, check_records
from mpsensor.tracks import Detection, DiskEntry, detection_arrays, distinct_times

__all__ = ["Gates", "Line", "consistent", "fit_line"]


class Line(NamedTuple):
    """Least-squares line ``p(t) = p0 + v (t - tc)`` through ``n`` detections.

    Attributes
    ----------
    tc : float
        Mean detection time, s.
    p0 : ndarray, shape (2,)
        Position at ``tc``, m.
    v : ndarray, shape (2,)
        Velocity, m/s.
    n : int
        Detections.
    s_tt : float
        :math:`\\sum (t_i - t_c)^2`, s^2 (> 0).
    ssr : float
        Sum of squared residual norms, m^2.
    """

    tc: float
    p0: np.ndarray
    v: np.ndarray
    n: int
    s_tt: float
    ssr: float

    def at(self, t: float) -> np.ndarray:
        """Position at time ``t``, shape (2,)."""
        return self.p0 + self.v * (t - self.tc)


def fit_line(t: np.ndarray, z: np.ndarray) -> Line:
    """Least-squares constant-velocity line through times ``t`` (n,) and points ``z`` (n, 2).

    The times must not all be equal (closed form, no checks: the associator's
    inner loop; :func:`mpsensor.tracks.fit_track` is the checked fit).
    """
    tc = float(np.mean(t))
    dt = t - tc
    s_tt = float(dt @ dt)
    zc = np.mean(z, axis=0)
    v = (dt @ (z - zc)) / s_tt
    r = z - zc - dt[:, None] * v
    return Line(tc, zc, v, len(t), s_tt, float(np.sum(r * r)))


@functools.lru_cache(maxsize=512)
def _chi2(p: float, dof: int) -> float:
    # scipy.stats.chi2.ppf's own formula for 0 < p < 1, dof > 0 (the same
    # float), without importing scipy.stats (a second at start-up)
    if dof > 0 and 0.0 < p < 1.0:
        from scipy.special import gammaincinv

        return float(2 * gammaincinv(dof / 2, p))
    from scipy.stats import chi2

    return float(chi2.ppf(p, dof))


def _norm_ppf(q: float) -> float:
    # scipy.stats.norm.ppf's own formula for 0 < q < 1 (the same float)
    if 0.0 < q < 1.0:
        from scipy.special import ndtri

        return float(ndtri(q))
    from scipy.stats import norm

    return float(norm.ppf(q))


def depth(q: np.ndarray, side: float) -> float:
    """How far ``q`` is inside S = [0, side]^2, m (negative outside)."""
    return float(min(q[0], q[1], side - q[0], side - q[1]))


class Gates:
    """The tests of one association problem (see the module docstring).

    Parameters
    ----------
    settings : AssociationSettings
    """

    def __init__(self, settings: AssociationSettings) -> None:
        self.settings = check_instance("settings", settings, AssociationSettings)
        self.tol = LENGTH_RTOL * settings.side
        self.g2 = _chi2(settings.gate_probability, 2)  # squared 2-D gate
        self.g1 = _norm_ppf(0.5 + 0.5 * settings.gate_probability)  # 1-D gate

    def n_times(self, t: np.ndarray) -> int:
        """Distinct detection times (closer than ``time_tol``: one), by
        :func:`mpsensor.tracks.distinct_times`."""
        return int(distinct_times(t, self.settings.time_tol).size)

    def line(self, t: np.ndarray, z: np.ndarray) -> tuple[int, Line | None]:
        """(distinct times, the least-squares line, or None with one time)."""
        n_times = self.n_times(t)
        return n_times, (fit_line(t, z) if n_times >= 2 else None)

    def entered(self, line: Line) -> bool:
        """Whether the line passes the entry gate (always, without ``t_start``):
        at ``t_start`` it is outside S or on its boundary within the noise."""
        s = self.settings
        if s.t_start is None:
            return True
        inside = depth(line.at(s.t_start), s.side)
        return inside <= self.g1 * self.sd_at(line, s.t_start) + self.tol

    def sd_at(self, line: Line, t: float) -> float:
        """Standard deviation per coordinate of ``line.at(t)``, m (known noise)."""
        dt = t - line.tc
        return self.settings.noise * math.sqrt(1.0 / line.n + dt * dt / line.s_tt)

    def consistent(
        self,
        t: np.ndarray,
        z: np.ndarray,
        entries: Sequence[DiskEntry | None] = (),
        *,
        enter_s: bool = True,
    ) -> bool:
        """Whether one target could have made detections at ``t`` (n,), ``z`` (n, 2),
        with ``entries`` (n, or empty: no disk entries); ``enter_s=False``
        leaves out the entry gate (a leg after a change of course need not
        have entered S at ``t_start``)."""
        s = self.settings
        sigma = s.noise
        n_times, line = self.line(t, z)
        if line is None:  # one time: one point within the noise
            spread = float(np.max(np.hypot(*(z - z.mean(axis=0)).T)))
            if spread > self.g1 * sigma * math.sqrt(2.0) + self.tol:
                return False
            return all(e is None or self.on_rim(e, zi) for e, zi in zip(entries, z, strict=False))
        if line.n > 2:
            if sigma > 0:
                if line.ssr > _chi2(s.gate_probability, 2 * line.n - 4) * sigma**2:
                    return False
            elif math.sqrt(line.ssr / line.n) > self.tol:
                return False
        speed = math.hypot(*line.v)
        sd_v = sigma / math.sqrt(line.s_tt)
        slack_v = self.g1 * sd_v + LENGTH_RTOL * s.speed_max
        if not s.speed_min - slack_v <= speed <= s.speed_max + slack_v:
            return False
        if enter_s and s.t_start is not None:
            inside = depth(line.at(s.t_start), s.side)
            if inside > self.g1 * self.sd_at(line, s.t_start) + self.tol:
                return False
        if not self.through_s(line, float(np.min(t)), float(np.max(t))):
            return False
        for entry, zi in zip(entries, z, strict=False):
            if entry is None:
                continue
            rel = line.v - np.asarray(entry.velocity)
            inward = np.asarray(entry.centre) - zi
            slack = self.g1 * (sd_v * math.hypot(*inward) + sigma * math.hypot(*rel))
            if float(rel @ inward) < -(slack + LENGTH_RTOL * s.speed_max * s.side):
                return False
            if not self.on_rim(entry, zi):
                return False
        return True

    def on_rim(self, entry: DiskEntry, z: np.ndarray) -> bool:
        """The rim gate: a detection ``z`` (2,) at a disk entry is on the disk's
        rim: ``abs(|z - c| - r) <= g1 sigma + 1e-9 (L + r)`` (a false alarm
        inside the disk is not an entry); True when the entry's radius is
        unknown."""
        if entry.radius is None:
            return True
        off = abs(math.hypot(z[0] - entry.centre[0], z[1] - entry.centre[1]) - entry.radius)
        return off <= self.g1 * self.settings.noise + self.tol + LENGTH_RTOL * entry.radius

    def through_s(self, line: Line, t0: float, t1: float) -> bool:
        """Whether the line is inside S by more than ``1e-9 L - g1 sd_at(t)``
        somewhere in ``[t0, t1]`` (the "through S" gate).

        The depth in S is concave and piecewise linear along a line, so its
        maximum is at an end of the interval or where two of the four
        distances to the walls are equal.
        """
        side = self.settings.side
        p, v = line.at(t0), line.v
        # the four distances to the walls, each a + b (t - t0)
        a = np.array([p[0], p[1], side - p[0], side - p[1]])
        b = np.array([v[0], v[1], -v[0], -v[1]])
        cand = [t0, t1]
        for i in range(4):
            for k in range(i + 1, 4):
                if b[i] != b[k]:
                    tk = t0 + (a[k] - a[i]) / (b[i] - b[k])
                    if t0 < tk < t1:
                        cand.append(float(tk))
        return any(
            depth(line.at(tk), side) > self.tol - self.g1 * self.sd_at(line, tk) for tk in cand
        )

    def mahalanobis2(self, line: Line, t: float, z: np.ndarray) -> float:
        """Squared normalised distance of a point ``z`` (2,) from ``line.at(t)``.

        The gate is ``<= g2`` (:math:`\\chi^2_2(P)`); noise-free, it is scaled so
        that the gate is a distance of ``2e-9 L``.
        """
        d = z - line.at(t)
        sigma = self.settings.noise
        if sigma > 0:
            return float(d @ d) / (sigma**2 + self.sd_at(line, t) ** 2)
        return float(d @ d) / (2 * self.tol) ** 2 * self.g2

    def gate_radius(self, line: Line, t: float) -> float:
        """Radius of the disk about ``line.at(t)`` that holds a target's true
        position with probability ``P``, m: :math:`\\sqrt{\\chi^2_2(P)}` times
        the standard deviation :meth:`sd_at`, plus ``2e-9 L`` (noise-free:
        that alone)."""
        return math.sqrt(self.g2) * self.sd_at(line, t) + 2 * self.tol

    def expiry(
        self, line: Line | None, t_from: float, t_to: float, first: np.ndarray, last: float
    ) -> float | None:
        """The first time in ``(t_from, t_to]`` at which :meth:`has_left` holds, or None.

        With a line the test is checked at ``t_to`` and the crossing found by
        bisection to the float resolution (the position leaves S at a
        constant rate once outside, and its uncertainty grows at most
        linearly, so after the line's exit the test holds for good); with
        one detection time it is ``last + age`` (just after it).
        """
        if not self.has_left(line, t_to, first, last):
            return None
        if line is None:
            # the first float after last + age at which the test holds: the
            # sum rounds, and ``t - last`` can round back to ``age`` (a caller
            # that advances to this time must see the track go)
            te = float(np.nextafter(last + self.age(first), math.inf))
            for _ in range(64):
                if self.has_left(None, te, first, last):
                    return te
                te = float(np.nextafter(te, math.inf))
            return t_to
        lo, hi = t_from, t_to
        if self.has_left(line, lo, first, last):
            return lo
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if not lo < mid < hi:
                break
            if self.has_left(line, mid, first, last):
                hi = mid
            else:
                lo = mid
        return hi

    def age(self, first: np.ndarray) -> float:
        """How long a single detection at ``first`` stays credible, s: ``max_age``
        or the longest a target at ``speed_min`` can stay in S from ``first``
        (infinite when ``speed_min = 0``)."""
        s = self.settings
        if s.max_age is not None:
            return float(s.max_age)
        if s.speed_min <= 0:
            return math.inf
        x, y = float(first[0]), float(first[1])
        far = max(math.hypot(x - cx, y - cy) for cx in (0, s.side) for cy in (0, s.side))
        return far / s.speed_min

    def has_left(self, line: Line | None, t: float, first: np.ndarray, last: float) -> bool:
        """Whether a track's target has left S by time ``t``.

        With a line: its position is outside S by more than
        ``g1 * sd_at(line, t)``.  With one detection time (``first``, (2,), at
        time ``last``): ``t - last`` exceeds ``max_age`` or, by default, the
        longest a target at ``speed_min`` can stay in S from ``first``.
        """
        s = self.settings
        if line is not None:
            return depth(line.at(t), s.side) < -(self.g1 * self.sd_at(line, t) + self.tol)
        return t - last > self.age(first)


def consistent(detections: Sequence[Detection], settings: AssociationSettings) -> bool:
    """Whether one target could have made these detections (the associator's gates).

    Parameters
    ----------
    detections : sequence of Detection
        At least one.
    settings : AssociationSettings

    Returns
    -------
    bool
        Whether they pass the tests of :mod:`mpsensor.association.gates`.

    Examples
    --------
    >>> from mpsensor.tracks import Detection
    >>> s = AssociationSettings(k=3, speed_min=0.2, speed_max=1.0, side=10.0)
    >>> line = [Detection(t, (0.5 * t, 5.0), 0) for t in (2.0, 4.0, 6.0)]
    >>> consistent(line, s), consistent([*line[:2], Detection(6.0, (3.0, 6.0), 0)], s)
    (True, False)
    """
    gates = Gates(settings)
    detections = check_records("detections", detections, Detection)
    if not detections:
        fail("detections", "must hold at least one Detection", detections)
    t, z = detection_arrays(detections)
    return gates.consistent(t, z, [d.entry for d in detections])
