r"""Where the game's sensors were: :class:`SensorTrail`, the silence model of a game.

The tracker of :mod:`mpsensor.sim.network` is given it as its
:class:`~mpsensor.association.SilenceModel`: it counts the disk entries (entry
model) or scans (scan model) that a line implies and that produced no
detection, from the sensors' recorded trajectories and the game's detections.
One concept, the counting, and the ways to make it cheap without changing a
count: a box filter, a cut of each path to the records around the times a line
is near the sensor, the batch of many lines (:meth:`SensorTrail.counts`) and
the counts kept for lines that have left a sensor.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence

import numpy as np

from mpsensor.association import AssociationSettings
from mpsensor.association.gates import Gates, Line, depth
from mpsensor.scenario import DetectionModel, GameConfig, Scenario
from mpsensor.tracks import Detection

__all__ = ["SensorTrail"]


class SensorTrail:
    """Where the game's sensors were: the :class:`~mpsensor.association.SilenceModel`
    the associator is given.

    Each sensor's positions are recorded whenever the game advances it
    (:meth:`record`; linear between records, as the game's chords are).  A
    call counts the silent disk entries (entry model) or scans (scan model)
    of a line in ``(t0, t1]`` (up to the last record): the line enters a
    disk (or is inside it at a scan) by more than ``TOL_DEPTH * r`` plus
    its uncertainty :math:`z\\,\\sigma_p(t)`, inside S, and the sensor
    reported no detection within ``TOL_TIME`` (plus the time the line
    takes to cross its uncertainty) of then.

    Parameters
    ----------
    scenario : Scenario
    config : GameConfig
    settings : AssociationSettings
    reports : list of Detection
        The game's detections (the book's list, read as it grows).
    """

    TOL_DEPTH = 1e-3  #: of the radius
    TOL_TIME = 0.05  #: s
    #: m: a path is cut only where a line is this much farther out than the box
    #: grown by the radius (:meth:`_in_box`; covers the rounding of the cut times)
    CUT_MARGIN = 1e-6
    #: :meth:`counts`' kept pairs, at most (then forgotten at once)
    KEPT_MAX = 500_000

    def __init__(
        self,
        scenario: Scenario,
        config: GameConfig,
        settings: AssociationSettings,
        reports: list[Detection],
    ) -> None:
        self.radii = np.array([s.radius for s in scenario.sensors], dtype=float)
        self.side = scenario.side
        self.scan = config.scan_interval if config.detection_model is DetectionModel.SCAN else None
        self._gate = Gates(settings)
        n = len(scenario.sensors)
        self._t = np.zeros((n, 64))  # per sensor: record times, s (grown by doubling)
        self._p = np.zeros((n, 64, 2))  # and positions, m
        self._p[:, 0] = [s.position for s in scenario.sensors]
        self._n = np.ones(n, dtype=int)  # records per sensor
        self._box = np.concatenate([self._p[:, 0], self._p[:, 0]], axis=1)  # (n, 4) x0 y0 x1 y1
        self._reports = reports
        self._seen = 0
        self._by_sensor: dict[int, list[float]] = {}
        self._version = np.zeros(n, dtype=int)  # per sensor: changes of its records
        #: (line, t0, sensor) -> (records' version, end, reports, count): a
        #: hypothesis' line is weighed at every update; a sensor whose records and
        #: reports have not changed since gives the same count
        self.cache: dict[tuple, tuple[int, float, int, int]] | None = {}
        #: (line, t0, sensor) -> (reports, final record time, count) of :meth:`counts`
        #: (used only while ``cache`` is not None)
        self._kept: dict[tuple, tuple[int, float, int]] = {}

    def record(self, sensor: int, t: float, position: np.ndarray) -> None:
        """The position (2,) of ``sensor`` at ``t`` (s, not decreasing)."""
        m = int(self._n[sensor])
        last = self._t[sensor, m - 1]
        if t < last:
            return
        self._version[sensor] += 1
        if t == last:
            self._p[sensor, m - 1] = position[:2]
            self._grow_box(sensor, position)
            return
        p = self._p[sensor]
        if (
            m >= 2
            and p[m - 1, 0] == p[m - 2, 0] == position[0]
            and (p[m - 1, 1] == p[m - 2, 1] == position[1])
        ):  # still: the last record's time moves on (the same positions between)
            self._t[sensor, m - 1] = t
            return
        if m == self._t.shape[1]:
            self._t = np.concatenate([self._t, np.zeros_like(self._t)], axis=1)
            self._p = np.concatenate([self._p, np.zeros_like(self._p)], axis=1)
        self._t[sensor, m] = t
        self._p[sensor, m] = position[:2]
        self._n[sensor] = m + 1
        self._grow_box(sensor, position)

    def _grow_box(self, sensor: int, position: np.ndarray) -> None:
        """The bounding box of every recorded position of ``sensor`` (the
        sensors a line can meet, :meth:`_near`)."""
        b = self._box[sensor]
        x, y = float(position[0]), float(position[1])
        b[0], b[1], b[2], b[3] = min(b[0], x), min(b[1], y), max(b[2], x), max(b[3], y)

    def _near(self, p0: np.ndarray, v: np.ndarray, tc: np.ndarray, t0: float, t1: float):
        """Which sensors each line ``p0 + v (t - tc)`` ((L, 2), (L, 2), (L,)) may
        meet on ``[t0, t1]``, shape (L, n): those whose recorded positions' box,
        grown by the radius, meets the box of the line's segment (only their
        disks can it enter: the others are farther than ``r`` from it at every time)."""
        a, b = p0 + v * (t0 - tc)[:, None], p0 + v * (t1 - tc)[:, None]
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        box, r = self._box, self.radii
        far = (
            (box[None, :, 0] - r > hi[:, None, 0])
            | (box[None, :, 1] - r > hi[:, None, 1])
            | (box[None, :, 2] + r < lo[:, None, 0])
            | (box[None, :, 3] + r < lo[:, None, 1])
        )
        return ~far

    def _in_box(
        self,
        p0: np.ndarray,
        v: np.ndarray,
        tc: np.ndarray,
        t0: float | np.ndarray,
        t1: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """When the lines ((L, 2), (L, 2), (L,)) are inside each sensor's box grown
        by its radius, within ``[t0, t1]`` (t1 (n,), per sensor; t0 a number or
        (L, n), per pair): from ``ta`` to
        ``tb`` (each (L, n); empty where ``ta > tb``).  Outside that box a line
        is farther than the radius from the sensor (its recorded positions are
        all in the box), so no entry happens there; the box is grown by
        :attr:`CUT_MARGIN` more, for the rounding of these times."""
        r = self.radii + self.CUT_MARGIN
        ta = np.broadcast_to(np.asarray(t0, dtype=float), (len(tc), len(r))).copy()
        tb = np.broadcast_to(np.asarray(t1, dtype=float), ta.shape).copy()
        with np.errstate(divide="ignore", invalid="ignore"):
            for ax in (0, 1):
                lo, hi = self._box[:, ax] - r, self._box[:, ax + 2] + r  # (n,)
                u, x = v[:, ax, None], p0[:, ax, None]  # (L, 1)
                x0 = x - u * tc[:, None]  # x(t) = x0 + u t
                s1, s2 = (lo - x0) / u, (hi - x0) / u
                in_slab = (lo <= x) & (x <= hi)
                always = np.where(in_slab, -np.inf, np.inf)  # u = 0: always or never
                np.maximum(ta, np.where(u == 0, always, np.minimum(s1, s2)), out=ta)
                np.minimum(tb, np.where(u == 0, -always, np.maximum(s1, s2)), out=tb)
        return ta, tb

    def _times_of(self, sensor: int) -> list[float]:
        for d in self._reports[self._seen :]:
            self._by_sensor.setdefault(int(d.sensor), []).append(float(d.time))
        self._seen = len(self._reports)
        return self._by_sensor.get(sensor, [])

    def _reported(self, sensor: int, t: float, tol: float) -> bool:
        ts = self._times_of(sensor)
        k = bisect.bisect_left(ts, t - tol)
        return k < len(ts) and ts[k] <= t + tol

    def __call__(self, line: Line, t0: float, t1: float) -> int:
        """Silent entries or scans of ``line`` in ``(t0, t1]`` (:class:`SensorTrail`)."""
        n = 0
        key = (line.tc, *line.p0.tolist(), *line.v.tolist(), line.n, line.s_tt, t0)
        cache = self.cache
        if cache is not None and len(cache) > 100_000:
            cache.clear()
        p0, v, tc = line.p0[None], line.v[None], np.array([line.tc])
        for i in np.flatnonzero(self._near(p0, v, tc, t0, t1)[0]).tolist():
            r = float(self.radii[i])
            ts = self._t[i, : self._n[i]]
            hi = min(t1, float(ts[-1]))
            if hi <= t0:
                continue
            state = (int(self._version[i]), hi, len(self._times_of(i)))
            if cache is not None:
                got = cache.get((key, i))
                if got is not None and got[:3] == state:
                    n += got[3]
                    continue
            n0 = n
            ta, tb = self._in_box(p0, v, tc, t0, np.array([hi]))
            a, b = float(ta[0, i]), float(tb[0, i])
            if a <= b:
                tt, c = self._window(i, t0, hi, a, b)
                if self.scan:
                    n += self._silent_scans(line, i, r, tt, c)
                else:
                    d = line.p0 + np.outer(tt - line.tc, line.v) - c
                    n += self._count_entries(line, i, r, tt, *_entry_geometry(d, r))
            if cache is not None:
                cache[(key, i)] = (*state, n - n0)
        return n

    def counts(self, lines: Sequence[Line], t0: float, t1: float) -> np.ndarray:
        """:meth:`__call__` of each of ``lines`` on the same interval, shape (L,) int.

        The same counts by the same arithmetic, element by element, batched:
        the relative paths of every (line, sensor) pair whose sensor's path
        has the same knots at once (entry model; the scan model counts line
        by line).  For many lines asked at every update
        (:class:`~mpsensor.association.likelihood.Survival`'s grid), so a
        pair's count is kept once the line has left the sensor's grown box
        before a record that can no longer change (every record but a
        sensor's last is final): later it is reused as long as the sensor
        has reported nothing new and the line has not come into its (grown)
        box again since that record; the count splits exactly there (a
        record, with the line out of the disk).
        """
        out = np.zeros(len(lines), dtype=int)
        if not len(lines):
            return out
        tc = np.array([ln.tc for ln in lines], dtype=float)
        p0 = np.array([ln.p0 for ln in lines], dtype=float).reshape(-1, 2)
        v = np.array([ln.v for ln in lines], dtype=float).reshape(-1, 2)
        n_sensors = len(self.radii)
        his = np.minimum(t1, self._t[np.arange(n_sensors), self._n - 1])
        ta, tb = self._in_box(p0, v, tc, t0, his)
        near = self._near(p0, v, tc, t0, t1) & (ta <= tb) & (his > t0)
        kept = self._kept if self.cache is not None else None
        keys: list[tuple] = []
        self._times_of(0)  # the reports read so far, per sensor
        reports = [len(self._by_sensor.get(i, ())) for i in range(n_sensors)]
        if kept is not None:
            if len(kept) > self.KEPT_MAX:
                kept.clear()
            keys = [(ln.tc, *ln.p0.tolist(), *ln.v.tolist(), ln.n, ln.s_tt, t0) for ln in lines]
            since = np.full(near.shape, np.nan)
            held = np.zeros(near.shape, dtype=int)
            for q, i in zip(*np.nonzero(near), strict=True):
                got = kept.get((keys[q], int(i)))
                if got is not None and got[0] == reports[i] and got[1] <= his[i]:
                    since[q, i], held[q, i] = got[1], got[2]
            again = np.isfinite(since)
            if again.any():
                ta2, tb2 = self._in_box(p0, v, tc, np.where(again, since, t0), his)
                done = again & (ta2 > tb2)  # nothing in the box since the kept record
                out += (held * done).sum(axis=1)
                near &= ~done
        counted: list[tuple[int, np.ndarray, np.ndarray]] = []  # (sensor, rows, counts)
        groups: dict[bytes, list[tuple[int, np.ndarray, np.ndarray, np.ndarray]]] = {}
        for i in np.flatnonzero(near.any(axis=0)).tolist():
            rows = np.flatnonzero(near[:, i])
            a, b = float(ta[rows, i].min()), float(tb[rows, i].max())
            tt, c = self._window(i, t0, float(his[i]), a, b)
            if self.scan:
                r = float(self.radii[i])
                got = [self._silent_scans(lines[q], i, r, tt, c) for q in rows.tolist()]
                counted.append((i, rows, np.array(got, dtype=int)))
            else:
                groups.setdefault(tt.tobytes(), []).append((i, rows, tt, c))
        for members in groups.values():
            tt = members[0][2]
            # line.p0 + np.outer(tt - line.tc, line.v) - c, for every pair at once
            d = np.concatenate(
                [
                    p0[rows, None, :]
                    + (tt[None, :] - tc[rows, None])[:, :, None] * v[rows, None, :]
                    - c
                    for _, rows, _, c in members
                ]
            )
            sensor = np.concatenate([np.full(len(rows), i) for i, rows, _, _ in members])
            row = np.concatenate([rows for _, rows, _, _ in members])
            radii = self.radii[sensor]
            geometry = _entry_geometry(d, radii[:, None])
            n = np.zeros(len(row), dtype=int)
            for q in np.flatnonzero(geometry[-1].any(axis=1)).tolist():
                i, r = int(sensor[q]), float(radii[q])
                pair = tuple(g[q] for g in geometry)
                n[q] = self._count_entries(lines[row[q]], i, r, tt, *pair)
            start = 0
            for i, rows, _, _ in members:
                counted.append((i, rows, n[start : start + len(rows)]))
                start += len(rows)
        for i, rows, n in counted:
            out[rows] += n
            if kept is None or self._n[i] < 2:
                continue
            ts = self._t[i, : self._n[i]]  # a final record (not the last) at or before hi
            k = int(np.searchsorted(ts[:-1], his[i], side="right")) - 1
            if k < 0 or ts[k] <= t0:
                continue
            final = float(ts[k])
            for q, nq in zip(rows.tolist(), n.tolist(), strict=True):
                if tb[q, i] < final:  # out of the box from before that record on
                    kept[(keys[q], i)] = (reports[i], final, nq)
        return out

    def _window(
        self, i: int, t0: float, hi: float, a: float, b: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Sensor ``i``'s path on ``[t0, hi]`` (``t0 < hi`` <= its last record),
        cut to the records around ``[a, b]`` (:meth:`_in_box`): the times (m,)
        ``t0`` (or the last record before ``a``), its record times between and
        ``hi`` (or the first record after ``b``); its positions there (m, 2).

        The cut leaves out only segments on which every line is out of the
        grown box, so out of the disk; the segments kept are the uncut
        path's own (the same knots, the records' own positions: ``np.interp``
        at a record returns it), so the counts are the uncut ones exactly.
        """
        ts = self._t[i, : self._n[i]]
        k0 = max(0, int(np.searchsorted(ts, t0, side="right")) - 1)
        k1 = int(np.searchsorted(ts, hi, side="left"))
        start, end = t0, hi
        j0 = int(np.searchsorted(ts, a, side="right")) - 1  # the last record <= a
        if k0 < j0 < k1:
            k0, start = j0, float(ts[j0])
        j1 = int(np.searchsorted(ts, b, side="left"))  # the first record >= b
        if k0 < j1 < k1:
            k1, end = j1, float(ts[j1])
        tt = np.concatenate(([start], ts[k0 + 1 : k1], [end]))
        pp = self._p[i, k0 : k1 + 1]
        tk = ts[k0 : k1 + 1]
        return tt, np.column_stack([np.interp(tt, tk, pp[:, 0]), np.interp(tt, tk, pp[:, 1])])

    def _margin(self, line: Line, t: float) -> float:
        return self._gate.g1 * self._gate.sd_at(line, t)

    def _in_s(self, q: np.ndarray) -> bool:
        return depth(q, self.side) >= -self._gate.tol

    def _count_entries(
        self,
        line: Line,
        i: int,
        r: float,
        tt: np.ndarray,
        a: np.ndarray,
        lo: np.ndarray,
        d_seg: np.ndarray,
        out_after: np.ndarray,
        entering: np.ndarray,
    ) -> int:
        """Silent entries of ``line`` into disk ``i`` among the segments of its
        relative path at ``tt`` (m,) that enter it (:func:`_entry_geometry`)."""
        n = 0
        for j in np.flatnonzero(entering):
            m = j + int(np.argmax(out_after[j:])) if out_after[j:].any() else len(out_after) - 1
            ti = float(tt[j] + lo[j] * (tt[j + 1] - tt[j]))
            margin = self._margin(line, ti)
            if r - float(np.min(d_seg[j : m + 1])) <= self.TOL_DEPTH * r + margin:
                continue  # grazing, within the tolerance and the line's uncertainty
            if not self._in_s(line.at(ti)):
                continue
            rel = math.sqrt(a[j]) / max(tt[j + 1] - tt[j], 1e-12)
            if not self._reported(i, ti, self.TOL_TIME + 3.0 * margin / max(rel, 1e-9)):
                n += 1
        return n

    def _silent_scans(self, line: Line, i: int, r: float, tt: np.ndarray, c: np.ndarray) -> int:
        """Scans in ``(tt[0], tt[-1]]`` with the line inside disk ``i``, unreported."""
        dt = float(self.scan)
        k = np.arange(math.floor(tt[0] / dt) + 1, math.floor(tt[-1] / dt + 1e-9) + 1)
        n = 0
        # the disk's centre and the line at every scan at once (the values of
        # np.interp and Line.at per scan, element by element); math.hypot per scan
        scans = k * dt
        cx, cy = np.interp(scans, tt, c[:, 0]), np.interp(scans, tt, c[:, 1])
        qs = line.p0 + np.outer(scans - line.tc, line.v)
        dx, dy = (qs[:, 0] - cx).tolist(), (qs[:, 1] - cy).tolist()
        for j, ts in enumerate(scans.tolist()):
            if r - math.hypot(dx[j], dy[j]) <= self.TOL_DEPTH * r + self._margin(line, ts):
                continue
            if self._in_s(qs[j]) and not self._reported(i, ts, self.TOL_TIME):
                n += 1
        return n


def _entry_geometry(d: np.ndarray, r: float | np.ndarray) -> tuple[np.ndarray, ...]:
    """Per segment of relative paths ``d`` (..., m, 2) to a disk of radius ``r``
    (a number, or (..., 1): each path's own):
    squared length, entry parameter, least distance, whether the path is out of
    the disk at the segment's end, and whether the segment enters the disk
    (each (..., m - 1))."""
    d0, e = d[..., :-1, :], np.diff(d, axis=-2)
    a = np.einsum("...ij,...ij->...i", e, e)
    b = np.einsum("...ij,...ij->...i", d0, e)
    c = np.einsum("...ij,...ij->...i", d0, d0) - r * r
    disc = b * b - a * c
    safe = np.where(a > 0, a, 1.0)
    lo = np.where(a > 0, (-b - np.sqrt(np.maximum(disc, 0.0))) / safe, np.inf)
    s_min = np.clip(np.where(a > 0, -b / safe, 0.0), 0.0, 1.0)
    closest = d0 + s_min[..., None] * e
    d_seg = np.hypot(closest[..., 0], closest[..., 1])
    out_after = np.hypot(d[..., 1:, 0], d[..., 1:, 1]) >= r
    entering = (c >= 0) & (disc > 0) & (lo >= 0) & (lo < 1)
    return a, lo, d_seg, out_after, entering
