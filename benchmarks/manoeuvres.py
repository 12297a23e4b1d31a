"""Legs of tracks (issue 21, manoeuvres): false splits, manoeuvres found, the pursuit.

Three measurements on the random games of issue 21
(``SweepSpec(n_sensors=9, n_targets=3, t_max=120)``, the entry model):

The detection streams of 1 and 2 are games in which nobody moves or
pursues (:class:`WatchPolicy`: the static ring of 9 sensors watches), so
that tracks are long (straight targets until they leave S, 300 s at most;
reflecting ones 150 s); 3 is the game itself.

1. **False splits**: straight targets (``target_motion="cross"``), noise 0
   and 0.02 m, false alarms 0, 0.02 and 0.1 per sensor-second.  Every
   track that was ever confirmed and whose majority target is a real one
   is a *true track*; a true track with more than one leg is a false
   split (a straight target never changes course).  Also: the fraction
   of all legs that are false (every leg after the first, here).
2. **Manoeuvres found**: reflecting targets (``"reflect"``), same grid.  A
   bounce of target ``j`` at ``t_b`` is *eligible* when ``j`` had a
   confirmed track alive at ``t_b`` (or deleted within 0.5 s of it because
   its line left S) and made at least 2 detections after ``t_b`` before
   its next bounce and the game's end; it is *found* when a track whose
   new leg's detections are mostly ``j``'s has a leg boundary within
   ``TAU_TOL`` of ``t_b``.
3. **The pursuit with and without legs**: reflecting targets, slow
   pursuers (``v_pursuer_max = 0.25`` m/s, so that targets bounce while
   pursued), ``t_max = 300`` s; the same seeds played with
   ``manoeuvres=True`` and ``False`` (paired): captures and end times.

Intervals: Wilson 95 % for fractions; for paired differences the mean
with a normal 95 % interval (1.96 standard errors).

Run: ``PYTHONPATH=$PWD python benchmarks/manoeuvres.py [n] [n_reflect] [n_pursuit]
[noises] [--out FILE]`` (default 200 100 200 0,0.02); writes
``benchmarks/results/manoeuvres.json`` (with its provenance, ``_bench.provenance``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from pathlib import Path

import numpy as np
from _bench import finish, provenance

import mpsensor.sim.network as network
from mpsensor.sim import StaticPolicy, simulate
from mpsensor.stats import proportion
from mpsensor.sweep import SweepSpec
from mpsensor.sweep.games import make_game

TAU_TOL = 1.0  # s: a leg boundary this close to a bounce finds it
T_WATCH = 300.0  # s: straight targets' streams (they end when every target left S)
T_WATCH_REFLECT = 150.0  # s: reflecting targets' streams (they never leave)
NOISES = (0.0, 0.02)
RATES = (0.0, 0.02, 0.1)
OUT = Path(__file__).parent / "results" / "manoeuvres.json"


def wilson(k: int, n: int) -> list[float]:
    """Wilson 95 % interval of a fraction k / n (:func:`mpsensor.stats.proportion`), 4 decimals."""
    if n == 0:
        return [0.0, 1.0]
    p = proportion(k, n)
    return [round(float(p.low), 4), round(float(p.high), 4)]


def games(motion, seeds, *, noise=0.0, rate=0.0, v_pursuer=1.0, t_max=120.0):
    spec = SweepSpec(
        n_sensors=(9,),
        n_targets=(3,),
        seeds=tuple(seeds),
        t_max=(t_max,),
        target_motion=(motion,),
        v_pursuer_max=(v_pursuer,),
    )
    for p in spec.games():
        cfg = dataclasses.replace(p.game_config(), measurement_noise=noise, false_alarm_rate=rate)
        yield p.seed, make_game(p), cfg


class WatchPolicy(StaticPolicy):
    """Sensors stay where they are and nobody pursues: the game as a detection
    stream with long tracks (every target detected as long as it is in S)."""

    def on_fully_observed(self, game, track):
        return True  # handled: watched, not pursued


def play(sc, cfg, *, manoeuvres=True, watch=False):
    """(result, the game's TrackBook)."""
    books = []
    init, plain = network.TrackBook.__init__, network.association_settings

    def spy(self, *a, **kw):
        init(self, *a, **kw)
        books.append(self)

    def settings(scenario, config):
        return dataclasses.replace(plain(scenario, config), manoeuvres=manoeuvres)

    network.TrackBook.__init__, network.association_settings = spy, settings
    try:
        res = simulate(sc, cfg, policy=WatchPolicy() if watch else None)
    finally:
        network.TrackBook.__init__, network.association_settings = init, plain
    return res, books[-1]


def _majority(book, dets):
    counts: dict = {}
    for d in dets:
        j = book.truth(d)
        if j is not None:
            counts[int(j)] = counts.get(int(j), 0) + 1
    return max(counts, key=counts.get) if counts else None


def splits(book) -> tuple[int, int, int, int]:
    """(true tracks, split ones, legs, legs after the first) of a straight game."""
    n = split = legs = extra = 0
    for tr in book.tracker.all_tracks:
        if tr.confirmed is None or _majority(book, tr.detections) is None:
            continue
        n += 1
        k = max(1, len(tr.legs))
        split += k > 1
        legs += k
        extra += k - 1
    return n, split, legs, extra


def wrong_legs(book) -> tuple[int, int]:
    """(new legs, wrong ones) of a game: a new leg is wrong when one of its
    detections is not of the target of the track's first leg."""
    n = bad = 0
    for tr in book.tracker.all_tracks:
        if not tr.legs:
            continue
        j = _majority(book, tr.legs[0].detections)
        for leg in tr.legs[1:]:
            n += 1
            bad += any(book.truth(d) != j for d in leg.detections)
    return n, bad


def found(res, book) -> tuple[int, int, list[float]]:
    """(eligible bounces, found ones, |tau - t_b| of those found) of a reflect game."""
    tracks = [tr for tr in book.tracker.all_tracks if tr.confirmed is not None]
    bounces: dict[int, list[float]] = {}
    for e in res.events_of("bounce"):
        bounces.setdefault(int(e.target), []).append(float(e.time))
    det_times: dict[int, list[float]] = {}
    for e in res.events_of("detect"):
        det_times.setdefault(int(e.target), []).append(float(e.time))
    eligible = hit = 0
    errors = []
    for j, tbs in bounces.items():
        for k, tb in enumerate(tbs):
            nxt = tbs[k + 1] if k + 1 < len(tbs) else math.inf
            after = [t for t in det_times.get(j, []) if tb < t < nxt]
            if len(after) < 2:
                continue
            alive = [
                tr
                for tr in tracks
                if _majority(book, tr.detections) == j
                and tr.confirmed <= tb
                and (tr.deleted is None or tr.deleted >= tb - 0.5)
            ]
            if not alive:
                continue
            eligible += 1
            taus = [
                leg.start
                for tr in tracks
                for leg in tr.legs[1:]
                if _majority(book, leg.detections) == j and abs(leg.start - tb) <= TAU_TOL
            ]
            if taus:
                hit += 1
                errors.append(min(abs(t - tb) for t in taus))
    return eligible, hit, errors


def measure_splits(n: int, n_reflect: int, noises=NOISES) -> list[dict]:
    """Watched streams (:class:`WatchPolicy`): straight targets, ``n`` per
    setting, ``T_WATCH`` s; reflecting ones, ``n_reflect``, ``T_WATCH_REFLECT`` s."""
    rows = []
    for motion in ("cross", "reflect"):
        for noise in noises:
            for rate in RATES:
                t0 = time.perf_counter()
                acc = np.zeros(4, int)
                el = hit = 0
                errs: list[float] = []
                new_legs = np.zeros(2, int)
                m = n if motion == "cross" else n_reflect
                t_max = T_WATCH if motion == "cross" else T_WATCH_REFLECT
                for _, sc, cfg in games(motion, range(m), noise=noise, rate=rate, t_max=t_max):
                    res, book = play(sc, cfg, watch=True)
                    new_legs += wrong_legs(book)
                    if motion == "cross":
                        acc += splits(book)
                    else:
                        e, h, er = found(res, book)
                        el, hit, errs = el + e, hit + h, errs + er
                row = dict(motion=motion, noise=noise, false_alarm_rate=rate, streams=m)
                row["t_max"] = t_max
                if motion == "cross":
                    row |= dict(
                        true_tracks=int(acc[0]),
                        split=int(acc[1]),
                        split_rate=round(float(acc[1] / max(acc[0], 1)), 4),
                        split_ci=wilson(int(acc[1]), int(acc[0])),
                        legs=int(acc[2]),
                        false_legs=int(acc[3]),
                        false_leg_ci=wilson(int(acc[3]), int(acc[2])),
                    )
                else:
                    row |= dict(
                        eligible_bounces=el,
                        found=hit,
                        found_rate=round(hit / max(el, 1), 4),
                        found_ci=wilson(hit, el),
                        tau_error_max=round(max(errs), 6) if errs else None,
                        tau_error_median=round(float(np.median(errs)), 6) if errs else None,
                    )
                row |= dict(
                    new_legs=int(new_legs[0]),
                    wrong_new_legs=int(new_legs[1]),
                    wrong_ci=wilson(int(new_legs[1]), int(new_legs[0])),
                )
                row["wall_s"] = round(time.perf_counter() - t0, 1)
                print(row, flush=True)
                rows.append(row)
    return rows


def measure_pursuit(n: int) -> dict:
    """Paired games with and without legs (reflecting targets, slow pursuers)."""
    t0 = time.perf_counter()
    ends, caps, per = {True: [], False: []}, {True: 0, False: 0}, []
    for seed, sc, cfg in games("reflect", range(n), v_pursuer=0.25, t_max=300.0):
        row = [seed]
        for m in (True, False):
            res, _ = play(sc, cfg, manoeuvres=m)
            c = len(res.events_of("capture"))
            ends[m].append(float(res.end_time))
            caps[m] += c
            row += [round(float(res.end_time), 3), c, len(res.events_of("manoeuvre"))]
        per.append(row)
    d = np.array(ends[True]) - np.array(ends[False])
    se = float(np.std(d, ddof=1) / math.sqrt(len(d))) if len(d) > 1 else math.nan
    out = dict(
        games=n,
        setting="reflect, n_sensors=9, n_targets=3, v_pursuer_max=0.25, t_max=300",
        captures_with=caps[True],
        captures_without=caps[False],
        all_captured_with=sum(r[2] == 3 for r in per),
        all_captured_without=sum(r[5] == 3 for r in per),
        mean_end_with=round(float(np.mean(ends[True])), 3),
        mean_end_without=round(float(np.mean(ends[False])), 3),
        mean_end_difference=round(float(np.mean(d)), 3),
        mean_end_difference_ci=[
            round(float(np.mean(d)) - 1.96 * se, 3),
            round(float(np.mean(d)) + 1.96 * se, 3),
        ],
        earlier=int(np.sum(d < -1e-9)),
        later=int(np.sum(d > 1e-9)),
        same=int(np.sum(np.abs(d) <= 1e-9)),
        games_with_a_new_leg=sum(r[3] > 0 for r in per),
        per_game=per,
        wall_s=round(time.perf_counter() - t0, 1),
    )
    print({k: v for k, v in out.items() if k != "per_game"}, flush=True)
    return out


def main(
    n: int = 200,
    n_reflect: int = 100,
    n_pursuit: int = 200,
    noises=NOISES,
    *,
    out_path: Path = OUT,
    prov: dict | None = None,
) -> dict:
    """All three measurements (``n_pursuit = 0``: no pursuit games; ``noises``:
    the noise levels of 1 and 2), written to ``out_path`` with the provenance
    ``prov`` (default: taken now, ``_bench.provenance``)."""
    prov = provenance() if prov is None else prov
    parts = dict(
        tau_tolerance_s=TAU_TOL,
        splits_and_found=measure_splits(n, n_reflect, noises),
        pursuit=measure_pursuit(n_pursuit) if n_pursuit else None,
    )
    out = {"provenance": finish(prov), **parts}
    out_path.parent.mkdir(parents=True, exist_ok=True)
    out_path.write_text(json.dumps(out, indent=1) + "\n")
    return out


def cli(argv: list[str] | None = None) -> None:
    """The command line (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("n", nargs="?", type=int, default=200)
    ap.add_argument("n_reflect", nargs="?", type=int, default=100)
    ap.add_argument("n_pursuit", nargs="?", type=int, default=200)
    ap.add_argument("noises", nargs="?", default=",".join(map(str, NOISES)), help="comma-separated")
    ap.add_argument("--out", type=Path, default=OUT, help=f"JSON output (default {OUT})")
    a = ap.parse_args(argv)
    prov = provenance(None if argv is None else [__file__, *argv])
    noises = tuple(map(float, a.noises.split(",")))
    main(a.n, a.n_reflect, a.n_pursuit, noises, out_path=a.out, prov=prov)


if __name__ == "__main__":
    cli()
