"""Robustness of the game and of data association (issue 13).

Run from the repository root::

    python benchmarks/robustness.py            # 100 seeds per game setting
    python benchmarks/robustness.py --quick    # 20 seeds per game setting

**Games** (the issue's targets): ``problems/scenario2.toml`` with its own
``[game]`` table (the faithful policy; ``final_rearrangement`` off, which
changes nothing before the last capture), one game per seed
(``GameConfig.seed``: the detections, false alarms and noise), with the
associator (``association = "tracker"``, the default) and, as a reference,
the ground-truth oracle (``"truth"``).  Each setting reports the fraction of
games that terminated (every target captured) with its binomial standard
error, how the games ended, the purity of the tracks pooled over the games
(per detection: detections of each track's majority target over the
detections of the tracks with >= 2 distinct times that hold a target's
detection; per track: the fraction of those tracks whose detections are all
one target's; also over the confirmed tracks alone), false tracks, wasted
deployments and pursuits (for a false track), pursuits given up, and wall
time.  Targets: entry model at 0.02 false alarms per sensor-second >= 95 %
of games terminate, at 0.1 >= 80 %; scan model at 1 Hz with ``p_detect =
0.9`` per scan and no false alarms >= 90 %; purity >= 99 % at 0.02.

**Equivalence**: with noise and false alarms off (``p_detect = 1``), the
game with the associator is event for event the game with ground-truth
association: Scenario 2 and Scenario 1 (deterministic: one game each), and
random games of :func:`mpsensor.sweep.games.make_game` (9 sensors, 3
targets, one per seed).  A departure is classified as an ambiguity when,
at the first update where the two trackers group differently, every
associator track holding detections of several targets is one that a
single straight target could have made (:func:`mpsensor.association.consistent`).

**Streams** (phase A): the associator alone on synthetic Scenario 2
detection streams (``tests/streams.py``, static sensors, written from sec. 2
independently of the game engine), kept for comparison.

Prints tables and writes ``benchmarks/results/robustness.json``
(``robustness_quick.json`` with ``--quick``; ``--out FILE`` elsewhere), with
its provenance (``_bench.provenance``).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # the synthetic streams of the tests

from _bench import finish, provenance  # noqa: E402
from streams import entry_stream, grid, random_lines, scan_stream, scenario2  # noqa: E402

from mpsensor.association import (  # noqa: E402
    AssociationSettings,
    Associator,
    GroundTruthAssociator,
    associate_stream,
    association_metrics,
)
from mpsensor.io import load_scenario, write_json  # noqa: E402
from mpsensor.scenario import GameConfig  # noqa: E402
from mpsensor.stats import proportion  # noqa: E402

GAMES = [
    # name, overrides of the file's [game] table, target (fraction terminated) or None
    ("entry, 0.02 FA/sensor-s", dict(false_alarm_rate=0.02), 0.95),
    ("entry, 0.1 FA/sensor-s", dict(false_alarm_rate=0.1), 0.80),
    ("scan 1 Hz, p = 0.9, no FA", dict(detection_model="scan", p_detect=0.9), 0.90),
    (
        "entry, 0.02 FA/sensor-s, 2 cm noise",
        dict(false_alarm_rate=0.02, measurement_noise=0.02),
        None,
    ),
    (
        "entry, 0.1 FA/sensor-s, 2 cm noise",
        dict(false_alarm_rate=0.1, measurement_noise=0.02),
        None,
    ),
    ("entry, p = 0.8, no FA", dict(p_detect=0.8), None),
    (
        "scan 1 Hz, p = 0.9, 0.02 FA/sensor-s, 2 cm noise",
        dict(detection_model="scan", p_detect=0.9, false_alarm_rate=0.02, measurement_noise=0.02),
        None,
    ),
]

#: The purity target, at 0.02 false alarms per sensor-second (entry model).
PURITY_TARGET = 0.99


def wilson(successes: int, trials: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson's score interval of a binomial proportion (:func:`mpsensor.stats.proportion`)."""
    p = proportion(successes, trials, confidence=confidence)
    return float(p.low), float(p.high)


def _pooled(metrics):
    """Pooled purities (per detection, per track), over all and confirmed tracks."""
    den = sum(m.scored_detections for m in metrics)
    num = sum(m.purity * m.scored_detections for m in metrics)
    n = sum(m.n_scored for m in metrics)
    pure = sum(m.track_purity * m.n_scored for m in metrics)
    return (num / den if den else 1.0), (pure / n if n else 1.0), den, n


def run_games(name, overrides, target, seeds, association):
    from mpsensor.sim import simulate

    sc = load_scenario(ROOT / "problems" / "scenario2.toml")
    base = GameConfig.from_scenario(sc, final_rearrangement=False, association=association)
    t0 = time.perf_counter()
    rows = []
    for seed in range(seeds):
        res = simulate(sc, dataclasses.replace(base, seed=seed, **overrides))
        s = res.summary
        rows.append(s)
    wall = time.perf_counter() - t0
    n = len(rows)
    done = sum(s.terminated for s in rows)
    frac = done / n
    se = math.sqrt(frac * (1 - frac) / n)
    low, high = wilson(done, n)
    metrics = [s.association.metrics for s in rows]
    purity, track_purity, dets, tracks = _pooled(metrics)
    reasons = {}
    for s in rows:
        reasons[str(s.end_reason)] = reasons.get(str(s.end_reason), 0) + 1
    out = dict(name=name, association=association, games=n, overrides=overrides)
    out.update(terminated=done, fraction_terminated=frac, standard_error=se, end_reasons=reasons)
    out.update(wilson_95=[low, high])
    out.update(target=target, met=None if target is None else frac >= target)
    out.update(purity_per_detection=purity, purity_per_track=track_purity)
    out.update(scored_detections=dets, scored_tracks=tracks)
    c_purity = sum(m.confirmed_purity for m in metrics) / n if n else 1.0
    out.update(confirmed_purity_mean=c_purity)
    out.update(
        false_tracks=sum(m.false_tracks for m in metrics),
        confirmed_tracks=sum(m.n_confirmed for m in metrics),
        false_alarms=sum(s.false_alarms for s in rows),
        false_alarms_in_confirmed=sum(m.false_alarms_in_confirmed for m in metrics),
        deployments=sum(s.association.deployments for s in rows),
        false_deployments=sum(s.association.false_deployments for s in rows),
        pursuits=sum(s.association.pursuits for s in rows),
        false_pursuits=sum(s.association.false_pursuits for s in rows),
        lost_pursuits=sum(s.association.lost for s in rows),
        cancelled=sum(s.association.cancelled for s in rows),
        mean_end_time=float(np.mean([s.end_time for s in rows])),
        wall_s=wall,
    )
    return out


def _key(e):
    return (str(e.kind), e.time, e.position, e.sensor, e.target, e.sensor_position)


def _first_departure(scenario, config):
    """Play the game with both trackers, recording every grouping: (same
    events, ambiguous departure or None when there is none)."""
    from mpsensor.association import consistent
    from mpsensor.sim import simulate
    from mpsensor.sim.network import TrackBook

    logs = {}
    orig = TrackBook.refresh

    def spy(self, update, now):
        out = orig(self, update, now)
        part = frozenset(
            frozenset((d.time, d.position, d.sensor) for d in rec.track.detections)
            for rec in self.live.values()
        )
        logs.setdefault(id(self), []).append((part, self))
        return out

    TrackBook.refresh = spy
    try:
        a = simulate(scenario, dataclasses.replace(config, association="tracker"))
        b = simulate(scenario, dataclasses.replace(config, association="truth"))
    finally:
        TrackBook.refresh = orig
    same = [_key(e) for e in a.events] == [_key(e) for e in b.events]
    la, lb = list(logs.values())
    for (pa, book), (pb, _) in zip(la, lb, strict=False):
        if pa == pb:
            continue
        ok = True
        for rec in book.live.values():
            targets = {book.truth(d) for d in rec.track.detections}
            if len(targets) > 1 and not consistent(list(rec.track.detections), book.settings):
                ok = False
        return same, ok
    return same, None


def run_equivalence(seeds):
    from mpsensor.sweep import SweepSpec
    from mpsensor.sweep.games import make_game

    out = {}
    for name in ("scenario2", "scenario1"):
        sc = load_scenario(ROOT / "problems" / f"{name}.toml")
        same, _ = _first_departure(sc, GameConfig.from_scenario(sc))
        out[name] = same
    spec = SweepSpec(n_sensors=(9,), n_targets=(3,), seeds=tuple(range(seeds)), t_max=(120.0,))
    t0 = time.perf_counter()
    same = ambiguous = other = 0
    for params in spec.games():
        sc = make_game(params)
        cfg = GameConfig(
            dt=params.dt,
            t_max=params.t_max,
            capture_timeframe=params.capture_timeframe,
            replan_interval=params.replan_interval,
            seed=params.seed,
        )
        s, amb = _first_departure(sc, cfg)
        same += s
        if not s:
            ambiguous += amb is True
            other += amb is not True
    out["random"] = dict(
        games=seeds,
        identical=same,
        ambiguous=ambiguous,
        unexplained=other,
        wall_s=time.perf_counter() - t0,
    )
    return out


SPEEDS = dict(speed_min=0.3, speed_max=0.5)  # bounds of the targets' speeds, m/s

SETTINGS = [
    # name, model, false alarms (per sensor-second, or per scan), noise (m), p_detect
    ("entry, no false alarms, no noise", "entry", 0.0, 0.0, 1.0),
    ("entry, 0.02 FA/sensor-s", "entry", 0.02, 0.0, 1.0),
    ("entry, 0.02 FA/sensor-s, 2 cm noise", "entry", 0.02, 0.02, 1.0),
    ("entry, 0.1 FA/sensor-s", "entry", 0.1, 0.0, 1.0),
    ("entry, 0.1 FA/sensor-s, 2 cm noise", "entry", 0.1, 0.02, 1.0),
    ("scan 1 Hz, p = 0.9, no false alarms", "scan", 0.0, 0.0, 0.9),
    ("scan 1 Hz, p = 0.9, 0.02 FA/scan, 2 cm noise", "scan", 0.02, 0.02, 0.9),
    ("scan 1 Hz, p = 0.9, 0.1 FA/scan, 5 cm noise", "scan", 0.1, 0.05, 0.9),
    ("4x4 grid: entry, no false alarms, no noise", "grid", 0.0, 0.0, 1.0),
    ("4x4 grid: entry, 0.02 FA/sensor-s", "grid", 0.02, 0.0, 1.0),
    ("4x4 grid: entry, 0.02 FA/sensor-s, 2 cm noise", "grid", 0.02, 0.02, 1.0),
    ("4x4 grid: entry, 0.1 FA/sensor-s", "grid", 0.1, 0.0, 1.0),
]


def _stream(model, lay, targets, rng, fa, noise, p):
    if model in ("entry", "grid"):
        return entry_stream(
            lay, targets, rng=rng, t_max=60, p_detect=p, false_alarm_rate=fa, noise=noise
        )
    return scan_stream(
        lay, targets, rng=rng, t_max=60, p_detect=p, false_alarms_per_scan=fa, noise=noise
    )


def _same_as_truth(dets, settings) -> bool:
    a, g = Associator(settings), GroundTruthAssociator(settings)
    order = sorted(dets, key=lambda d: d.time)
    batch = []
    for d in [*order, None]:
        if batch and (d is None or d.time - batch[0].time > settings.time_tol):
            a.update(batch)
            g.update(batch)
            pa = {t.id: (tuple(map(id, t.detections)), t.state) for t in a.final_tracks}
            pg = {t.id: (tuple(map(id, t.detections)), t.state) for t in g.final_tracks}
            if pa != pg:
                return False
            batch = []
        if d is not None:
            batch.append(d)
    return True


def run_setting(name, model, fa, noise, p, seeds):
    lay, s2_targets = scenario2()
    # Scenario 2's targets are inside S at t = 0 (they entered at -0.02 s and
    # -0.05 s): entry gate at t_start = -1 s; the random lines enter at t >= 0
    s2_settings = AssociationSettings(k=3, side=lay.side, t_start=-1.0, noise=noise, **SPEEDS)
    settings = AssociationSettings(k=3, side=lay.side, t_start=0.0, noise=noise, **SPEEDS)
    totals = dict(
        num=0, den=0, cnum=0, cden=0, false_tracks=0, duplicate_tracks=0, missed_targets=0
    )
    totals.update(swaps=0, confirmed=0, false_alarms=0, false_alarms_in_confirmed=0)
    same = checked = 0
    t0 = time.perf_counter()
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        lines = random_lines(rng, 3, lay.side, 0.3, 0.5, 20.0)
        pairs = [(lay, s2_targets, s2_settings), (lay, lines, settings)]
        if model == "grid":  # 16 disks of 1 m: targets are seen often enough to confirm
            pairs = [
                (grid(), random_lines(rng, 3, lay.side, 0.3, 0.5, 20.0), settings) for _ in range(2)
            ]
        for layout, targets, settings in pairs:
            dets = _stream(model, layout, targets, rng, fa, noise, p)
            res = associate_stream(dets, settings)
            m = association_metrics(res.tracks, dets, k=3)
            for tr in res.tracks:
                counts = {}
                for d in tr.detections:
                    if d.target is not None:
                        counts[d.target] = counts.get(d.target, 0) + 1
                best = max(counts.values(), default=0)
                if tr.n_times >= 2 and best > 0:
                    totals["num"] += best
                    totals["den"] += len(tr.detections)
                    if tr.confirmed is not None:
                        totals["cnum"] += best
                        totals["cden"] += len(tr.detections)
            for key in ("false_tracks", "duplicate_tracks", "missed_targets", "swaps"):
                totals[key] += getattr(m, key)
            totals["confirmed"] += m.n_confirmed
            totals["false_alarms"] += m.false_alarms
            totals["false_alarms_in_confirmed"] += m.false_alarms_in_confirmed
            if fa == 0 and noise == 0 and p == 1.0:
                checked += 1
                same += _same_as_truth(dets, settings)
    purity = totals["num"] / totals["den"] if totals["den"] else 1.0
    confirmed_purity = totals["cnum"] / totals["cden"] if totals["cden"] else 1.0
    out = dict(name=name, model=model, false_alarms=fa, noise=noise, p_detect=p, streams=2 * seeds)
    out.update(purity=purity, confirmed_purity=confirmed_purity)
    out.update(detections_in_tracks=totals["den"], wall_s=time.perf_counter() - t0)
    out.update({k: v for k, v in totals.items() if k not in ("num", "den", "cnum", "cden")})
    if checked:
        out.update(same_as_truth=same, checked=checked)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="20 seeds per game setting")
    ap.add_argument("--seeds", type=int, help="seeds per setting (default 100, 20 with --quick)")
    ap.add_argument("--no-truth", action="store_true", help="skip the ground-truth reference games")
    ap.add_argument("--no-streams", action="store_true", help="skip the synthetic streams")
    ap.add_argument("--out", help="JSON output (default benchmarks/results/robustness.json)")
    args = ap.parse_args(argv)
    prov = provenance(None if argv is None else [__file__, *argv])
    seeds = args.seeds or (20 if args.quick else 100)
    name = "robustness_quick.json" if args.quick else "robustness.json"
    out = Path(args.out) if args.out else ROOT / "benchmarks" / "results" / name
    games = []
    for gname, overrides, target in GAMES:
        modes = ["tracker"] if args.no_truth else ["tracker", "truth"]
        for mode in modes:
            games.append(run_games(gname, overrides, target, seeds, mode))
    print(f"Games: problems/scenario2.toml, {seeds} seeds per setting")
    print(
        f"{'setting':50s} {'assoc':7s} {'terminated [Wilson 95%]':>24s} {'target':>7s} "
        f"{'purity/det':>10s} "
        f"{'/track':>7s} {'false':>5s} {'deploy (false)':>14s} {'pursue (false)':>14s} "
        f"{'lost':>4s} {'wall':>6s}"
    )
    for r in games:
        verdict = "" if r["target"] is None else ("PASS" if r["met"] else "MISS")
        tgt = "-" if r["target"] is None else f"{100 * r['target']:.0f}%"
        lo, hi = r["wilson_95"]
        term = f"{r['terminated']}/{r['games']} [{100 * lo:.0f}, {100 * hi:.0f}]%"
        print(
            f"{r['name']:50s} {r['association']:7s} {term:>24s} {tgt:>7s} "
            f"{100 * r['purity_per_detection']:9.2f}% {100 * r['purity_per_track']:6.1f}% "
            f"{r['false_tracks']:5d} {r['deployments']:6d} ({r['false_deployments']:4d}) "
            f"{r['pursuits']:6d} ({r['false_pursuits']:4d}) {r['lost_pursuits']:4d} "
            f"{r['wall_s']:5.0f}s {verdict}"
        )
    first = next(r for r in games if r["association"] == "tracker")
    purity_met = first["purity_per_detection"] >= PURITY_TARGET
    dets = first["scored_detections"]
    p_lo, p_hi = wilson(round(first["purity_per_detection"] * dets), dets) if dets else (1.0, 1.0)
    first["purity_wilson_95"] = [p_lo, p_hi]  # detections of one game are not independent
    print(
        f"purity at 0.02 FA/sensor-s (target {100 * PURITY_TARGET:.0f} %): per detection "
        f"{100 * first['purity_per_detection']:.2f} % [{100 * p_lo:.1f}, {100 * p_hi:.1f}] "
        f"of {dets} detections, "
        f"per track {100 * first['purity_per_track']:.2f} % "
        f"over {first['scored_tracks']} tracks: {'PASS' if purity_met else 'MISS'}"
    )
    eq = run_equivalence(seeds)
    r = eq["random"]
    print(
        f"\nEquivalence (noise and false alarms off): scenario2 identical {eq['scenario2']}, "
        f"scenario1 identical {eq['scenario1']}; random games {r['identical']}/{r['games']} "
        f"identical, {r['ambiguous']} ambiguous departures, {r['unexplained']} unexplained"
    )
    rows = []
    if not args.no_streams:
        rows = [run_setting(*row, seeds) for row in SETTINGS]
        print(f"\nStreams: association in synthetic Scenario 2 streams ({2 * seeds} per setting)")
        head = (
            f"{'setting':46s} {'purity':>8s} {'confirmed':>9s} {'dets':>6s} {'conf':>5s} "
            f"{'false':>5s}"
        )
        print(head + f" {'dup':>4s} {'miss':>4s} {'swaps':>5s} {'FA in conf':>10s} {'= truth':>9s}")
        for r in rows:
            truth = f"{r['same_as_truth']}/{r['checked']}" if "checked" in r else "-"
            print(
                f"{r['name']:46s} {100 * r['purity']:7.2f}% {100 * r['confirmed_purity']:8.2f}% "
                f"{r['detections_in_tracks']:6d} "
                f"{r['confirmed']:5d} {r['false_tracks']:5d} {r['duplicate_tracks']:4d} "
                f"{r['missed_targets']:4d} {r['swaps']:5d} "
                f"{r['false_alarms_in_confirmed']:4d}/{r['false_alarms']:<5d} {truth:>9s}"
            )
    write_json(
        out,
        {
            "provenance": finish(prov),
            "seeds": seeds,
            "games": games,
            "purity_target": PURITY_TARGET,
            "purity_met": purity_met,
            "equivalence": eq,
            "streams": rows,
        },
    )
    print(f"\nwrote {out}; command: {prov['command']}")


if __name__ == "__main__":
    main()
