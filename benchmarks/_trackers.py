"""The trackers of ``benchmarks/tracking.py`` run on one stream, scored by one code path.

Every tracker is stepped at the same times: each detection batch of the
stream (timed: ms per batch) and every ``STEP_DT`` s (an empty step:
deletions by time); the metrics sample every ``FRAME_DT`` s.  Every
tracker's output becomes the inputs of
:func:`mpsensor.association.mot_metrics`: per track, its estimates over
time (the estimate at a frame time is the latest one made at or before it,
extrapolated at constant velocity to the frame time; none once the track is
deleted) and its detections, carrying their true ``target``.  An estimate
outside S is not reported (for every tracker: the network knows S).  The
tracks scored (purity, completeness) are those that reported a position
estimate, for every tracker: the associator's with >= 2 detection times
(its final tracks, :attr:`~mpsensor.association.Associator.final_tracks`),
Stone Soup's once released by its initiator (its holding tracks are not
output).  The game's own ``TrackBook.mot`` also counts the associator's
one-detection tracks toward completeness.

``assoc`` / ``assoc_noneg``
    :class:`mpsensor.association.Associator` as the game builds it
    (:class:`mpsensor.sim.network.TrackBook`: ``association_settings`` of
    the scenario, the sensors' :class:`~mpsensor.sim.trail.SensorTrail` as
    the silence model); ``assoc_noneg`` the same without the silence model.
``assoc_conf``
    ``assoc`` with only its confirmed tracks output (``k`` distinct
    detection times), from their confirmation on: the output rule of Stone
    Soup's ``MultiMeasurementInitiator`` (a track is released at
    ``min_points``; the tuned value is 3 = the scenario's ``k``), where
    ``assoc`` also outputs its tentative tracks with 2 detection times.
    Same tracker, same run: only the output differs.
``assoc_bridge`` / ``assoc_conf_bridge``
    ``assoc`` / ``assoc_conf`` with ``AssociationSettings.bridge_single``
    (a lone earlier detection as a turning track's first leg; off in the game).
``assoc_prov`` / ``assoc_conf_prov``
    ``assoc`` / ``assoc_conf`` with ``AssociationSettings.provisional_legs``
    (a detection after a turn as the track's provisional estimate) whatever
    the detection model (the game: on with manoeuvres under the scan model).
``assoc_noprov`` / ``assoc_conf_noprov``
    ``assoc`` / ``assoc_conf`` with ``provisional_legs`` off whatever the
    model (the game's rule before it was on under the scan model).
``gnn`` / ``jpda``
    Stone Soup (optional: imported on first use), :func:`stonesoup_tracker`.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass
from datetime import datetime, timedelta

import numpy as np

from mpsensor.association import Associator, MotFrame, Track, mot_metrics
from mpsensor.sim.network import TrackBook
from mpsensor.tracks import Detection, TrackState

FRAME_DT = 0.5  # s: the metrics' sampled times
STEP_DT = 1.0  # s: empty steps of every tracker (deletions by time) between batches
START = datetime(2000, 1, 1)


@dataclass(frozen=True)
class SSParams:
    """The Stone Soup tuning (stated in the JSON).

    q : process noise of each ConstantVelocity model, m^2/s^3.
    gate : DistanceHypothesiser missed_distance (Mahalanobis), GNN and initiator.
    min_points : MultiMeasurementInitiator min_points.
    hold : UpdateTimeDeleter time_since_update, s (tracker and initiator).
    prob_detect : PDAHypothesiser prob_detect (JPDA).
    r_floor : measurement sd floor, m (R = max(noise, r_floor)^2 I; R must be > 0).
    """

    q: float = 0.01
    gate: float = 3.0
    min_points: int = 3
    hold: float = 10.0
    prob_detect: float = 0.5
    r_floor: float = 0.01


def record_sensors(trail, fld, turns: list[float], t: float) -> None:
    """Record every sensor of field ``fld`` in ``trail`` at its turns before
    ``t`` (popped from ``turns``, ascending) and at ``t``: the positions the
    game's track book knows by time ``t``."""
    n_s = len(fld.centres())
    while turns and turns[0] < t:
        tau = turns.pop(0)
        for i in range(n_s):
            trail.record(i, tau, fld.sensor_position(i, tau))
    for i in range(n_s):
        trail.record(i, t, fld.sensor_position(i, t))


def _steps(stream) -> list[tuple[float, list[Detection]]]:
    """Batches and empty steps (every ``STEP_DT``) merged in time order (an empty
    step at a batch's time is that batch)."""
    batches = stream.batches()
    frames = np.arange(0.0, stream.fld.t_max + 1e-9, STEP_DT)
    out, k = [], 0
    for t in frames:
        while k < len(batches) and batches[k][0] <= t + 1e-9:
            out.append(batches[k])
            k += 1
        if not out or abs(out[-1][0] - t) > 1e-9:
            out.append((float(t), []))
    out.extend(batches[k:])
    return out


def frame_times(stream) -> np.ndarray:
    """The sampled times of the metrics, s."""
    return np.arange(0.0, stream.fld.t_max + 1e-9, FRAME_DT)


@dataclass
class _Hist:
    """One track's output: estimates (time, p (2,), v (2,)) or (time, None) deleted."""

    tid: int
    entries: list


def _frames(stream, hists: list[_Hist]) -> list[MotFrame]:
    side = stream.fld.side
    out = []
    for t in frame_times(stream):
        truth = stream.truth_at(t)
        here = np.flatnonzero(~np.isnan(truth[:, 0]))
        ids, est = [], []
        for h in hists:
            last = None
            for e in h.entries:
                if e[0] > t + 1e-9:
                    break
                last = e
            if last is None or last[1] is None:
                continue
            p = last[1] + (t - last[0]) * last[2]
            if np.all(p >= 0.0) and np.all(p <= side):
                ids.append(h.tid)
                est.append(p)
        out.append(
            MotFrame(
                float(t),
                tuple(here.tolist()),
                truth[here],
                tuple(ids),
                np.array(est).reshape(-1, 2),
            )
        )
    return out


def _key(d: Detection) -> tuple:
    return (d.time, d.position, d.sensor)


@dataclass(frozen=True)
class RunResult:
    """One tracker on one stream: the metrics and the time per batch."""

    metrics: object  # MotMetrics
    ms_per_batch: float
    n_batches: int


def run_associator(
    stream,
    *,
    silence: bool = True,
    confirmed: bool = False,
    bridge: bool = False,
    provisional: bool | None = None,
) -> RunResult:
    """This project's associator as the game builds it (module docstring);
    ``confirmed``: only its confirmed tracks, from their confirmation on;
    ``bridge``: with ``AssociationSettings.bridge_single``; ``provisional``:
    ``AssociationSettings.provisional_legs`` forced on or off (None: the game's)."""
    import dataclasses

    sc, fld = stream.scenario, stream.fld
    book = TrackBook(sc, sc.game)
    if bridge or provisional is not None:
        prov = book.settings.provisional_legs if provisional is None else provisional
        book.settings = dataclasses.replace(
            book.settings, bridge_single=bridge, provisional_legs=prov
        )
        book.tracker = Associator(book.settings, silence=book.trail)
    if not silence:
        book.tracker = Associator(book.settings)
    turns = list(fld.sensor_turns(0.0, fld.t_max + 1.0))
    spent, n_b = 0.0, 0
    for t, batch in _steps(stream):
        record_sensors(book.trail, fld, turns, t)
        if batch:
            t0 = _time.perf_counter()
            book.update(batch, t)
            spent += _time.perf_counter() - t0
            n_b += 1
        else:
            book.advance(t)
    hists = []
    for tid, entries in book.history.items():
        rows = []
        for now, est in entries:
            if est is None:
                rows.append((now, None, None))
            else:
                rows.append((now, est.position_at(now), np.asarray(est.velocity, dtype=float)))
        hists.append(_Hist(tid, rows))
    if confirmed:  # as Stone Soup's initiator releases a track at min_points
        when = {tr.id: tr.confirmed for tr in book.tracker.final_tracks}
        hists = [
            _Hist(h.tid, [e for e in h.entries if e[0] >= when[h.tid]])
            for h in hists
            if when.get(h.tid) is not None
        ]
    truth = {_key(d): d for d in stream.detections}
    reported = {h.tid for h in hists if any(e[1] is not None for e in h.entries)}
    tracks = [_relabel(tr, truth) for tr in book.tracker.final_tracks if tr.id in reported]
    m = mot_metrics(_frames(stream, hists), tracks, stream.detections, time_tol=1e-6)
    return RunResult(m, 1e3 * spent / max(n_b, 1), n_b)


def _relabel(tr: Track, truth: dict) -> Track:
    import dataclasses

    return dataclasses.replace(tr, detections=tuple(truth[_key(d)] for d in tr.detections))


# -- Stone Soup ---------------------------------------------------------------------


def stonesoup_tracker(kind: str, stream, p: SSParams):
    """A Stone Soup tracker for a stream: ``"gnn"`` or ``"jpda"`` (module docstring
    of ``benchmarks/tracking.py`` for the components); returns (tracker, measurement model)."""
    from stonesoup.dataassociator.neighbour import GNNWith2DAssignment
    from stonesoup.dataassociator.probability import JPDA
    from stonesoup.deleter.time import UpdateTimeDeleter
    from stonesoup.hypothesiser.distance import DistanceHypothesiser
    from stonesoup.hypothesiser.probability import PDAHypothesiser
    from stonesoup.initiator.simple import MultiMeasurementInitiator
    from stonesoup.measures import Mahalanobis
    from stonesoup.models.measurement.linear import LinearGaussian
    from stonesoup.models.transition.linear import (
        CombinedLinearGaussianTransitionModel,
        ConstantVelocity,
    )
    from stonesoup.predictor.kalman import KalmanPredictor
    from stonesoup.tracker.simple import MultiTargetMixtureTracker, MultiTargetTracker
    from stonesoup.types.state import GaussianState
    from stonesoup.updater.kalman import KalmanUpdater

    fld, spec = stream.fld, stream.spec
    sd = max(spec.noise, p.r_floor)
    tm = CombinedLinearGaussianTransitionModel([ConstantVelocity(p.q), ConstantVelocity(p.q)])
    mm = LinearGaussian(ndim_state=4, mapping=(0, 2), noise_covar=np.eye(2) * sd**2)
    predictor, updater = KalmanPredictor(tm), KalmanUpdater(mm)
    L, v = fld.side, fld.speed_max
    prior = GaussianState(
        [[L / 2], [0.0], [L / 2], [0.0]], np.diag([L**2, v**2, L**2, v**2]), timestamp=START
    )
    hold = timedelta(seconds=p.hold)

    def gnn():
        hyp = DistanceHypothesiser(predictor, updater, Mahalanobis(), missed_distance=p.gate)
        return GNNWith2DAssignment(hyp)

    initiator = MultiMeasurementInitiator(
        prior_state=prior,
        deleter=UpdateTimeDeleter(hold),
        data_associator=gnn(),
        updater=updater,
        measurement_model=mm,
        min_points=p.min_points,
    )
    if kind == "gnn":
        return MultiTargetTracker(initiator, UpdateTimeDeleter(hold), None, gnn(), updater), mm
    n_s = len(fld.centres())
    step = spec.scan_interval if spec.model == "scan" else STEP_DT
    density = max(n_s * spec.fa_rate * step, 1e-3) / L**2
    hyp = PDAHypothesiser(
        predictor, updater, clutter_spatial_density=density, prob_detect=p.prob_detect
    )
    return MultiTargetMixtureTracker(
        initiator, UpdateTimeDeleter(hold), None, JPDA(hyp), updater
    ), mm


def _measurement(state) -> object | None:
    """The detection a Stone Soup state was updated with (the heaviest for JPDA)."""
    h = getattr(state, "hypothesis", None)
    if h is None:
        return None
    if hasattr(h, "single_hypotheses") or hasattr(h, "__iter__"):
        try:
            best = max((x for x in h if x), key=lambda x: float(x.weight), default=None)
        except TypeError:
            best = None
        miss = next((x for x in h if not x), None)
        if best is None or (miss is not None and float(best.weight) <= float(miss.weight)):
            return None
        return best.measurement
    return h.measurement if h else None


def stonesoup_result(tracks_seen: dict, released: dict, deleted: dict, truth_of: dict, k: int):
    """Stone Soup tracks -> (_Hist list, Track list) for the metrics.

    Parameters
    ----------
    tracks_seen : dict
        Stone Soup track id -> Track object (every track ever output).
    released, deleted : dict
        Track id -> first / first-absent output time, s.
    truth_of : dict
        id(Stone Soup detection) -> the stream's Detection.
    k : int
        Detection times for ``FULLY_OBSERVED`` (the state is informational).
    """
    hists, out = [], []
    for n, (sid, trk) in enumerate(sorted(tracks_seen.items(), key=lambda kv: released[kv[0]])):
        tid = n + 1
        rows, dets = [], []
        for st in trk.states:
            t = (st.timestamp - START).total_seconds()
            x = np.asarray(st.state_vector, dtype=float).ravel()
            if t >= released[sid] - 1e-9:
                rows.append((t, x[[0, 2]], x[[1, 3]]))
            meas = _measurement(st)
            if meas is not None and id(meas) in truth_of:
                dets.append(truth_of[id(meas)])
        if sid in deleted:
            rows.append((deleted[sid], None, None))
        # before release the track was the initiator's: estimate from its release on
        first = next((r for r in rows if r[1] is not None), None)
        if first is None and trk.states:
            st = trk.states[-1]
            x = np.asarray(st.state_vector, dtype=float).ravel()
            t = (st.timestamp - START).total_seconds()
            rows.insert(0, (released[sid], x[[0, 2]] + (released[sid] - t) * x[[1, 3]], x[[1, 3]]))
        hists.append(_Hist(tid, rows))
        n_times = len({round(d.time, 9) for d in dets})
        state = TrackState.FULLY_OBSERVED if n_times >= k else TrackState.PARTIALLY_OBSERVED
        t_c = released[sid]
        out.append(Track(tid, state, tuple(dets), n_times, None, t_c, t_c, t_c, deleted.get(sid)))
    return hists, out


def run_stonesoup(stream, kind: str, p: SSParams) -> RunResult:
    """A Stone Soup tracker on a stream (module docstring)."""
    from stonesoup.types.detection import Detection as SSDetection

    tracker, mm = stonesoup_tracker(kind, stream, p)
    truth_of: dict[int, Detection] = {}
    seen: dict[int, object] = {}
    released: dict[int, float] = {}
    deleted: dict[int, float] = {}
    live: set[int] = set()
    spent, n_b = 0.0, 0
    for t, batch in _steps(stream):
        ts = START + timedelta(seconds=float(t))
        dets = set()
        for d in batch:
            sd = SSDetection(
                np.array([[d.position[0]], [d.position[1]]]), timestamp=ts, measurement_model=mm
            )
            truth_of[id(sd)] = d
            dets.add(sd)
        t0 = _time.perf_counter()
        _, tracks = tracker.update_tracker(ts, dets)
        if batch:
            spent += _time.perf_counter() - t0
            n_b += 1
        now = {id(x) for x in tracks}
        for x in tracks:
            if id(x) not in seen:
                seen[id(x)], released[id(x)] = x, float(t)
        for sid in live - now:
            deleted[sid] = float(t)
        live = now
    hists, tracks = stonesoup_result(seen, released, deleted, truth_of, stream.fld.k)
    m = mot_metrics(_frames(stream, hists), tracks, stream.detections, time_tol=1e-6)
    return RunResult(m, 1e3 * spent / max(n_b, 1), n_b)


def run(stream, tracker: str, params: dict[str, SSParams] | None = None) -> RunResult:
    """Tracker ``tracker`` (``assoc``, ``assoc_conf``, ``assoc_noneg``, ``gnn``,
    ``jpda``) on ``stream``."""
    if tracker == "assoc":
        return run_associator(stream, silence=True)
    if tracker == "assoc_conf":
        return run_associator(stream, silence=True, confirmed=True)
    if tracker in ("assoc_bridge", "assoc_conf_bridge"):
        return run_associator(stream, confirmed=tracker == "assoc_conf_bridge", bridge=True)
    if tracker in ("assoc_prov", "assoc_conf_prov"):
        return run_associator(stream, confirmed=tracker == "assoc_conf_prov", provisional=True)
    if tracker in ("assoc_noprov", "assoc_conf_noprov"):
        return run_associator(stream, confirmed=tracker == "assoc_conf_noprov", provisional=False)
    if tracker == "assoc_noneg":
        return run_associator(stream, silence=False)
    p = (params or {}).get(tracker, SSParams())
    return run_stonesoup(stream, tracker, p)
