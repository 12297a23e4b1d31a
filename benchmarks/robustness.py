"""Robustness of data association (issue 13): synthetic Scenario 2 detection streams.

Run from the repository root::

    python benchmarks/robustness.py            # 100 seeds per setting
    python benchmarks/robustness.py --quick    # 20 seeds per setting

Streams come from ``tests/streams.py`` (the Scenario 2 sensors, static, and
its two targets, plus streams of three random straight targets; the entry
model, or the scan model at 1 Hz; Poisson false alarms uniform in the disks;
Gaussian noise), written from sec. 2 independently of the game engine.  The
"4x4 grid" rows put 16 static disks of 1 m in the same square (three random
targets per stream), where targets are seen often enough to be confirmed.  Each
setting reports the pooled purity of the tracks with at least 2 detection
times that hold a detection of some target (detections of a track's majority
target / its detections; a track of false alarms only is left out), and of
the confirmed ones among them, the metrics of
:func:`mpsensor.association.association_metrics` summed over the streams,
and, without noise and false alarms, in how many streams the association is
the ground truth's at every update.  The games of the issue's targets are
added when the game uses the associator.

Prints a table and writes ``benchmarks/results/robustness.json``
(``robustness_quick.json`` with ``--quick``).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # the synthetic streams of the tests

from streams import entry_stream, grid, random_lines, scan_stream, scenario2  # noqa: E402

from mpsensor.association import (  # noqa: E402
    AssociationSettings,
    Associator,
    GroundTruthAssociator,
    associate_stream,
    association_metrics,
)
from mpsensor.io import write_json  # noqa: E402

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
    settings = AssociationSettings(k=3, side=lay.side, t_start=0.0, noise=noise, **SPEEDS)
    totals = dict(
        num=0, den=0, cnum=0, cden=0, false_tracks=0, duplicate_tracks=0, missed_targets=0
    )
    totals.update(swaps=0, confirmed=0, false_alarms=0, false_alarms_in_confirmed=0)
    same = checked = 0
    t0 = time.perf_counter()
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        pairs = [(lay, s2_targets), (lay, random_lines(rng, 3, lay.side, 0.3, 0.5, 20.0))]
        if model == "grid":  # 16 disks of 1 m: targets are seen often enough to confirm
            pairs = [(grid(), random_lines(rng, 3, lay.side, 0.3, 0.5, 20.0)) for _ in range(2)]
        for layout, targets in pairs:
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
    ap.add_argument("--quick", action="store_true", help="20 seeds per setting")
    ap.add_argument("--seeds", type=int, help="seeds per setting (default 100, 20 with --quick)")
    ap.add_argument("--out", help="JSON output (default benchmarks/results/robustness.json)")
    args = ap.parse_args(argv)
    seeds = args.seeds or (20 if args.quick else 100)
    name = "robustness_quick.json" if args.quick else "robustness.json"
    out = Path(args.out) if args.out else ROOT / "benchmarks" / "results" / name
    rows = [run_setting(*row, seeds) for row in SETTINGS]
    print(f"Association in synthetic Scenario 2 streams ({2 * seeds} streams per setting)")
    head = (
        f"{'setting':46s} {'purity':>8s} {'confirmed':>9s} {'dets':>6s} {'conf':>5s} {'false':>5s}"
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
    write_json(out, {"seeds": seeds, "streams": rows})
    cmd = "python benchmarks/robustness.py" + (" --quick" if args.quick else "")
    print(f"\nwrote {out.relative_to(ROOT) if out.is_relative_to(ROOT) else out}; command: {cmd}")


if __name__ == "__main__":
    main()
